"""Physical constants used across maglev_jax, in SI units, defined once.

Source: the SI (BIPM SI Brochure, 9th ed., 2019) for the conventional values."""

__all__ = ["STANDARD_GRAVITY"]

__all__ = ["STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity g_n [m/s²] (3rd CGPM, 1901; exact by definition)."""

