"""Sweep cases shared by tests/test_sweep.py and its subprocesses (run_sweep.py).

They live in an importable module so that the parent test and the subprocess hand `sweep` the
same function (same module, qualname and source), i.e. the same store identity.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

#: speed in m/s x roughness seed: 12 cases; CHUNK=3 gives blocks of (1 speed, 3 seeds): 6 chunks,
#: every second one an edge block of 1 case (padded to the batch of 3).
AXES = {"speed": np.array([20.0, 35.0, 50.0]), "seed": np.arange(4)}
CHUNK = 3
UNITS = {"speed": "m/s", "rms": "m/s^2", "curve": "m/s^2"}


def ride_case(speed, seed):
    """A stand-in ride case: a seeded random amplitude times a speed-dependent waveform."""
    amplitude = jax.random.normal(jax.random.key(seed))
    curve = jnp.sin(speed * jnp.arange(5) / 7.0) * amplitude
    return {"rms": jnp.sqrt(jnp.mean(curve**2)) + 1e-3 * speed, "curve": curve}


def other_case(speed, seed):
    """Same outputs as ride_case, different function: its store must not be reused."""
    return {"rms": 0.0 * speed + seed, "curve": jnp.zeros(5) + speed}


# ---- closures and globals for the store-identity tests (tests/test_sweep_store.py)

#: A module global read by ``global_case``: changing it must change the store identity.
GAIN = 1.0


def global_case(speed, seed):
    """ride_case scaled by the module global GAIN."""
    out = ride_case(speed, seed)
    return {"rms": GAIN * out["rms"], "curve": GAIN * out["curve"]}


def keyword_case(speed, seed, gain=1.0):
    """ride_case scaled by a keyword, for functools.partial(keyword_case, gain=...)."""
    out = ride_case(speed, seed)
    return {"rms": gain * out["rms"], "curve": gain * out["curve"]}


class Weights(eqx.Module):
    """A tiny equinox Module held by a closure: array leaves and a static label."""

    w: jax.Array
    label: str = eqx.field(static=True)


def _make_base(weights):
    def base(speed, seed):
        out = ride_case(speed, seed)
        return {"rms": out["rms"], "curve": out["curve"] * weights}

    return base


def make_scaled_case(gain, weights=(0.5, 1.0, 2.0, 1.0, 0.5)):
    """A factory: the same source, other closure values (a float, a dict of arrays, an equinox
    Module, numpy arrays and a nested closure over a numpy array)."""
    settings = {"gain": gain, "shape": jnp.asarray(weights), "tag": "scaled", "n": len(weights)}
    module = Weights(jnp.asarray(weights) ** 2, label="squared")
    base = _make_base(np.asarray(weights))

    def scaled_case(speed, seed):
        out = base(speed, seed)
        curve = out["curve"] * settings["shape"] + 0.0 * module.w
        return {"rms": settings["gain"] * out["rms"], "curve": curve}

    return scaled_case
