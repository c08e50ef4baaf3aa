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
    "enable_compilation_cache",
    "__version__",
]


def enable_x64(enabled: bool = True) -> None:
    """Turn JAX's float64 mode on (or off). Call before any array is created.

    It carries no physical units. Source: JAX's documented ``jax_enable_x64`` configuration flag
    (``jax.config.update``).
    """
    import jax

    jax.config.update("jax_enable_x64", bool(enabled))


def enable_compilation_cache(path=None, *, min_compile_time_s: float = 0.2):
    """Keep JAX's compiled programs on disk so that later runs load instead of compiling.

    ``path``: the directory (default ``$MAGLEV_JAX_CACHE``, else ``~/.cache/maglev_jax/jax``);
    ``MAGLEV_JAX_CACHE=off`` (or ``0``, ``none``) turns it off. Programs that compiled in less
    than ``min_compile_time_s`` [s] are not stored. JAX keys every entry on the program, its
    version and its flags, so a stale entry is never used (``docs/performance.md``). Returns the
    directory used, or ``None`` when off. Call before the first compilation.
    Source: JAX's persistent compilation cache (``jax_compilation_cache_dir``), 2024.
    """
    import os
    from pathlib import Path

    import jax

    if min_compile_time_s < 0:
        raise ValueError(f"min_compile_time_s must be >= 0 [s]; got {min_compile_time_s!r}")
    env = os.environ.get("MAGLEV_JAX_CACHE", "")
    if path is None and env.strip().lower() in ("off", "0", "none", "false"):
        return None
    where = Path(path if path is not None else (env or Path.home() / ".cache/maglev_jax/jax"))
    where.expanduser().mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(where.expanduser()))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(min_compile_time_s))
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return where.expanduser()
