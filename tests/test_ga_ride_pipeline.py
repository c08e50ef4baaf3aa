"""End-to-end differentiability of the GA ride pipeline: params -> freqresp -> PSD -> band RMS."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, ride
from maglev_jax.models import heave2dof

BANDS = ride.third_octave_bands(1.0, 80.0)
OMEGA = jnp.asarray(2 * np.pi * np.geomspace(0.8, 100.0, 1200))
BASE = heave2dof.Params.ga_urban_maglev()


def band_rms_carbody(params, speed):
    """Pad-averaged random-walk guideway (GA eqs. 2, 7) -> car-body acceleration band RMS."""
    g = guideway.spectra.random_walk_modules(OMEGA, speed, 3e-3, 15.0)
    g = g * guideway.spectra.pad_averaging(OMEGA, speed, 3.6)
    H = heave2dof.freqresp_guideway(params, OMEGA, outputs=("carbody_acc",))
    return ride.band_rms(OMEGA, ride.response_psd(H, g)[0], BANDS)


@jax.jit
def total_rms(k2, c2):
    p = eqx.tree_at(lambda q: (q.k2, q.c2), BASE, (k2, c2))
    return jnp.sqrt(jnp.sum(band_rms_carbody(p, 20.0) ** 2))


def test_grad_total_rms_wrt_secondary_matches_central_differences():
    k2, c2 = 3.317e5, 2.8e4
    g = jax.grad(total_rms, argnums=(0, 1))(k2, c2)
    for i, x in enumerate((k2, c2)):
        h = 1e-5 * x
        xp = [k2, c2]
        xm = [k2, c2]
        xp[i] += h
        xm[i] -= h
        fd = (total_rms(*xp) - total_rms(*xm)) / (2 * h)
        assert abs(g[i]) > 0
        np.testing.assert_allclose(g[i], fd, rtol=1e-6)


def test_vmap_over_speed_equals_python_loop():
    speeds = jnp.array([10.0, 20.0, 30.0, 45.0])
    batched = jax.jit(jax.vmap(band_rms_carbody, in_axes=(None, 0)))(BASE, speeds)
    loop = np.stack([band_rms_carbody(BASE, float(v)) for v in speeds])
    assert batched.shape == (4, len(BANDS.center_hz))
    np.testing.assert_allclose(batched, loop, rtol=1e-12)
    # a faster vehicle sees the guideway's long waves at higher frequencies: more 1-80 Hz energy
    assert np.all(np.diff(np.sum(loop**2, axis=1)) > 0)
