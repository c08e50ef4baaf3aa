r"""maglev_jax: differentiable maglev vehicle/guideway dynamics and ride quality in JAX.

Float64: JAX computes in float32 unless told otherwise. Studies and tests turn float64 on with
:func:`enable_x64` (equivalently ``jax.config.update("jax_enable_x64", True)`` or the environment
variable ``JAX_ENABLE_X64=1``) *before* creating any array. Importing the package does not change
JAX's global configuration.
"""

__version__ = "0.1.0"

from . import (
    control,
    distributed,
    drives,
    guideway,
    losses,
    lti,
    magnets,
    models,
    plotting,
    ride,
    simulate,
    sweep,
    tune,
    vehicles,
)
from .lti import StateSpace, freqresp

__all__ = [
    "control",
    "distributed",
    "drives",
    "guideway",
    "losses",
    "lti",
    "magnets",
    "models",
    "plotting",
    "ride",
    "simulate",
    "sweep",
    "tune",
    "vehicles",
    "StateSpace",
    "freqresp",
    "enable_x64",
    "__version__",
]


def enable_x64(enabled: bool = True) -> None:
    """Turn JAX's float64 mode on (or off). Call before any array is created.

    It carries no physical units. Source: JAX's documented ``jax_enable_x64`` configuration flag
    (``jax.config.update``).
    """
    import jax

    jax.config.update("jax_enable_x64", bool(enabled))
