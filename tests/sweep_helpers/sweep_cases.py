"""Sweep cases shared by tests/test_sweep.py and its subprocesses (run_sweep.py).

They live in an importable module so that the parent test and the subprocess hand `sweep` the
same function (same module, qualname and source), i.e. the same store identity.
"""

import jax
import jax.numpy as jnp
import numpy as np

#: speed in m/s x roughness seed: 12 cases; CHUNK=5 gives 3 chunks, the last one padded.
AXES = {"speed": np.array([20.0, 35.0, 50.0]), "seed": np.arange(4)}
CHUNK = 5
UNITS = {"speed": "m/s", "rms": "m/s^2", "curve": "m/s^2"}


def ride_case(speed, seed):
    """A stand-in ride case: a seeded random amplitude times a speed-dependent waveform."""
    amplitude = jax.random.normal(jax.random.key(seed))
    curve = jnp.sin(speed * jnp.arange(5) / 7.0) * amplitude
    return {"rms": jnp.sqrt(jnp.mean(curve**2)) + 1e-3 * speed, "curve": curve}


def other_case(speed, seed):
    """Same outputs as ride_case, different function: its store must not be reused."""
    return {"rms": 0.0 * speed + seed, "curve": jnp.zeros(5) + speed}
