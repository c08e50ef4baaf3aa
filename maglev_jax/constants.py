"""Physical constants used across maglev_jax, in SI units, defined once."""

__all__ = ["STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity g_n [m/s²] (3rd CGPM, 1901; exact by definition)."""

