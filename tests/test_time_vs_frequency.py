"""Time domain against frequency domain on the GA heave model (same PSD, same band)."""

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, lti, ride
from maglev_jax.models import heave2dof

SIGMA, MODULE, PAD, DX = 3e-3, 15.0, 3.6, 0.05
# dt ≤ dx/V at the fastest speed (0.05 m at 40 m/s): a coarser step aliases the profile
DT, T_END, T_SETTLE, N_SEEDS = 1e-3, 24.0, 4.0, 32
SPEEDS = (12.0, 25.0, 40.0)


def time_domain_mean_squares(speed):
    n_steps = int(round(T_END / DT)) + 1
    length = speed * T_END + PAD + 4 * DX
    sys = heave2dof.state_space(heave2dof.Params.ga_urban_maglev()).select(outputs="carbody_acc")
    i0 = int(round(T_SETTLE / DT))

    def one(key):
        prof = guideway.profiles.random_walk_modules(key, length, DX, SIGMA, MODULE)
        r, rdot = prof.averaged(PAD).sample(speed, DT, n_steps)
        x0 = jnp.stack([r[0], r[0], rdot[0], rdot[0]])
        acc = lti.lsim(sys, jnp.stack([r, rdot], 1), DT, x0)[i0:, 0]
        return jnp.mean(acc**2)

    keys = jax.random.split(jax.random.key(1234), N_SEEDS)
    return np.asarray(jax.jit(jax.vmap(one))(keys))


def frequency_domain_mean_square(speed):
    f_hz = np.geomspace(0.01, 0.5 / DT, 8000)
    omega = jnp.asarray(2 * np.pi * f_hz)
    g = guideway.spectra.random_walk_modules(omega, speed, SIGMA, MODULE)
    g = g * guideway.spectra.pad_averaging(omega, speed, PAD)
    H = heave2dof.freqresp_guideway(heave2dof.Params.ga_urban_maglev(), omega, "carbody_acc")
    return float(ride.rms(omega, ride.response_psd(H, g)[0]) ** 2)


def test_mean_over_seeds_matches_frequency_domain_within_three_standard_errors():
    for v in SPEEDS:
        ms = time_domain_mean_squares(v)
        se = ms.std(ddof=1) / np.sqrt(ms.size)
        fd = frequency_domain_mean_square(v)
        assert abs(ms.mean() - fd) < 3 * se, (v, ms.mean(), fd, se)
        # and the test has teeth: the standard error is a few per cent of the value
        assert se < 0.1 * fd
