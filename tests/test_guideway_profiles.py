"""Tests for maglev_jax.guideway.profiles (PSD synthesis, Profile lookup, averaging, sampling)."""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate, signal

from maglev_jax.guideway import profiles as pr
from maglev_jax.guideway import spectra as sp

GERMAN_LOW = partial(sp.german, level="low", direction="vertical")
GERMAN_LOW_ALIGN = partial(sp.german, level="low", direction="alignment")
POWER_LAW = partial(sp.power_law, A=1.5e-6)  # Nagai's A, m·rad
SIGMA = 3e-3  # m, GA joint error
L_MOD = 15.0  # m, GA module length

# Shared grids, so that the jitted kernels compile once per configuration (keeps the file fast)
SMALL_N, SMALL_DX = 256, 0.4  # ifft-vs-sum and band-limit tests
TRACK_LENGTH, TRACK_DX = 400.0, 0.25  # lookup / sampling / averaging tests


@pytest.fixture(scope="module")
def track():
    """A German-low profile with both components on the standard test grid."""
    return pr.synthesize(
        jax.random.key(7), GERMAN_LOW, TRACK_LENGTH, TRACK_DX, alignment=GERMAN_LOW_ALIGN
    )


def quad(f, a, b):
    val, _ = integrate.quad(f, a, b, limit=1000, epsabs=0.0, epsrel=1e-10)
    return val


def welch_per_rad(h, dx, nperseg, detrend="constant"):
    """One-sided Welch PSD per rad/m: with fs = 2π/dx the frequency axis is Ω in rad/m and the
    density integrates over Ω to the variance."""
    return signal.welch(h, fs=2 * np.pi / dx, nperseg=nperseg, detrend=detrend)


def binned_ratio(omega, estimate, target, lo, hi, n_bins):
    """Ratio of bin-averaged estimate to bin-averaged target on log-spaced bins in [lo, hi]."""
    edges = np.geomspace(lo, hi, n_bins + 1)
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        m = (omega >= a) & (omega < b)
        assert m.sum() >= 3, (a, b)
        out.append(estimate[m].mean() / target[m].mean())
    return np.array(out)


# Synthesis: variance, PSD, seeding ----------------------------------------------------------------


@pytest.mark.parametrize(
    "spectrum, omega_min, omega_max, make_key",
    [(GERMAN_LOW, None, None, jax.random.key), (POWER_LAW, 0.1, 2.0, jax.random.PRNGKey)],
    ids=["german_low", "power_law_band_legacy_keys"],
)
def test_ensemble_variance_matches_band_integral(spectrum, omega_min, omega_max, make_key):
    n_fft, dx = 8192, 0.5
    keys = jax.random.split(make_key(11), 256)  # vmap over typed and legacy uint32 keys
    elev = jax.vmap(
        lambda k: (
            pr.synthesize(
                k, spectrum, n_fft * dx, dx, omega_min=omega_min, omega_max=omega_max
            ).elevation
        )
    )(keys)
    elev = np.asarray(elev)[:, :-1]  # the last sample repeats the first
    var = np.var(elev, axis=0, ddof=1).mean()  # ensemble variance over seeds, averaged over x

    d_omega = 2 * np.pi / (n_fft * dx)
    omega_k = d_omega * np.arange(1, n_fft // 2 + 1)
    lo = 0.0 if omega_min is None else omega_min
    hi = np.pi / dx if omega_max is None else omega_max
    band = omega_k[(omega_k >= lo) & (omega_k <= hi)]
    # (a) the exact discrete sum Σ G(Ω_k) ΔΩ over the included bins
    discrete = np.sum(np.asarray(spectrum(band))) * d_omega
    # (b) scipy quad over the band those bins represent (midpoint rule: ±ΔΩ/2 around them)
    continuous = quad(lambda w: float(spectrum(w)), band[0] - d_omega / 2, band[-1] + d_omega / 2)
    assert abs(var / discrete - 1) < 0.03
    assert abs(var / continuous - 1) < 0.03
    assert abs(discrete / continuous - 1) < 0.01
    # a doubled amplitude (missing sqrt, or 2G instead of G) would fail by far
    assert not abs(2 * var / discrete - 1) < 0.5


def test_welch_psd_matches_target_and_seeds():
    n_fft, dx = 2**18, 0.25
    key_a, key_b = jax.random.split(jax.random.key(5))
    prof = pr.synthesize(key_a, GERMAN_LOW, n_fft * dx, dx)
    h = np.asarray(prof.elevation[:-1])
    omega, g = welch_per_rad(h, dx, nperseg=4096)
    target = np.asarray(GERMAN_LOW(omega[1:]))
    ratio = binned_ratio(omega[1:], g[1:], target, 0.03, 0.9 * np.pi / dx, 12)
    assert np.all(np.abs(ratio - 1) < 0.10), ratio
    # the φ-convention (2π·G) or the per-cycle density would be far off
    assert np.all(np.abs(ratio / (2 * np.pi) - 1) > 0.5)

    # same key -> bit-identical; different keys -> uncorrelated
    again = pr.synthesize(key_a, GERMAN_LOW, n_fft * dx, dx)
    assert np.array_equal(np.asarray(again.elevation), np.asarray(prof.elevation))
    other = np.asarray(pr.synthesize(key_b, GERMAN_LOW, n_fft * dx, dx).elevation[:-1])
    assert not np.array_equal(other, h)
    rho = np.corrcoef(h, other)[0, 1]
    assert abs(rho) < 0.1, rho


def test_ifft_equals_explicit_sum_even_and_odd():
    # N even over the full band: includes the Nyquist bin, a real cos(πj + φ) term
    length = SMALL_N * SMALL_DX
    key = jax.random.key(2)
    fast = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, alignment=GERMAN_LOW_ALIGN)
    ref = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, alignment=GERMAN_LOW_ALIGN, method="sum")
    scale = float(np.std(np.asarray(ref.elevation)))
    np.testing.assert_allclose(fast.elevation, ref.elevation, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(fast.alignment, ref.alignment, rtol=0, atol=1e-10 * scale)
    assert not np.allclose(fast.alignment, fast.elevation * np.std(fast.alignment) / scale)
    # N odd, band-limited, legacy key
    key = jax.random.PRNGKey(2)
    kwargs = dict(omega_min=0.05, omega_max=4.0)
    length = (SMALL_N - 1) * SMALL_DX
    fast = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, method="ifft", **kwargs)
    ref = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, method="sum", **kwargs)
    scale = float(np.std(np.asarray(ref.elevation)))
    np.testing.assert_allclose(fast.elevation, ref.elevation, rtol=0, atol=1e-10 * scale)


def test_explicit_sum_is_ride_formula():
    """Independent numpy evaluation of docs/RIDE.md's sum with the phases the key draws."""
    n_fft, dx, x0 = SMALL_N, SMALL_DX, 7.0
    prof = pr.synthesize(
        jax.random.key(4), GERMAN_LOW, n_fft * dx, dx, method="sum", x0=x0, alignment=GERMAN_LOW
    )
    d_omega = 2 * np.pi / (n_fft * dx)
    omega_k = d_omega * np.arange(1, n_fft // 2 + 1)
    k_elev, k_align = jax.random.split(jax.random.key(4))
    amp = np.sqrt(2 * np.asarray(GERMAN_LOW(omega_k)) * d_omega)
    x = x0 + dx * np.arange(n_fft + 1)
    for k, component in ((k_elev, prof.elevation), (k_align, prof.alignment)):
        phase = 2 * np.pi * np.asarray(jax.random.uniform(k, (omega_k.size,)))
        h = np.cos(np.outer(x - x0, omega_k) + phase) @ amp
        np.testing.assert_allclose(np.asarray(component), h, rtol=0, atol=1e-15)
    assert prof.n == n_fft + 1
    assert float(prof.length) == pytest.approx(n_fft * dx)
    assert float(prof.x[0]) == x0
    # periodic with period N·dx
    assert float(prof.elevation[-1]) == float(prof.elevation[0])


def test_band_limits_select_components_and_set_omega_max():
    key = jax.random.key(8)
    length = SMALL_N * SMALL_DX
    full = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, alignment=GERMAN_LOW_ALIGN)
    low = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, omega_max=1.0)
    high = pr.synthesize(key, GERMAN_LOW, length, SMALL_DX, omega_min=1.0 + 1e-9)
    np.testing.assert_allclose(low.elevation + high.elevation, full.elevation, atol=1e-15)
    assert float(full.omega_max) == pytest.approx(np.pi / SMALL_DX)
    assert float(low.omega_max) == 1.0
    # band-limited: no power above omega_max
    spec = np.abs(np.fft.rfft(np.asarray(low.elevation[:-1])))
    omega = 2 * np.pi * np.fft.rfftfreq(SMALL_N, SMALL_DX)
    assert spec[omega > 1.0 + 1e-9].max() < 1e-12 * spec.max()
    assert spec[omega <= 1.0].min() > 0


def test_jit_vmap_pipeline_equals_single_sample():
    """vmap over keys and speeds through synthesis, averaging and sampling (the sweep pipeline),
    under jit, equals the eager single-sample computation. (vmap over typed and legacy keys of
    the bare synthesis is exercised by the ensemble-variance test.)"""
    keys = jax.random.split(jax.random.key(3), 4)
    speeds = jnp.array([10.0, 20.0, 30.0, 40.0])

    def seen(k, v):
        prof = pr.synthesize(
            k, GERMAN_LOW, SMALL_N * SMALL_DX, SMALL_DX, alignment=GERMAN_LOW_ALIGN
        ).averaged(3.6)
        return prof.sample(v, 0.004, 100, x_start=10.0)[0]

    out = jax.jit(jax.vmap(seen))(keys, speeds)
    assert out.shape == (4, 100)
    for i in (0, 2):
        np.testing.assert_allclose(out[i], seen(keys[i], speeds[i]), rtol=1e-12, atol=1e-15)
    assert not np.allclose(out[0], out[2])


def test_gradient_through_synthesis_wrt_spectrum_parameter():
    """h ∝ sqrt(A) for the power law, so dh/dA = h/(2A)."""
    a0 = 2e-6

    def h_at(a):
        spec = partial(sp.power_law, A=a)
        length = SMALL_N * SMALL_DX
        return pr.synthesize(jax.random.key(1), spec, length, SMALL_DX, omega_min=0.1).value(33.3)

    h, g = jax.jit(jax.value_and_grad(h_at))(a0)
    np.testing.assert_allclose(float(g), float(h) / (2 * a0), rtol=1e-10)
    assert float(h) != 0.0


# Profile lookup -----------------------------------------------------------------------------------


def _sine_profile(omega, dx=0.05, length=200.0, x0=0.0):
    x = x0 + dx * np.arange(int(round(length / dx)) + 1)
    return pr.Profile(np.sin(omega * x), np.cos(omega * x), x0, dx)


def test_value_interpolates_and_slope_is_its_derivative(track):
    prof = pr.Profile(track.elevation, None, -50.0, 0.5)  # same samples on another grid
    # passes through the samples
    np.testing.assert_allclose(prof.value(prof.x), prof.elevation, rtol=0, atol=1e-18)
    # points inside the intervals (a central difference straddling a node sees the jump of the
    # second derivative of a C¹ interpolant)
    t = np.random.default_rng(0).uniform(0.01, 0.99, 1600)
    x = -50.0 + 0.5 * (np.arange(1600) + t)
    h = 1e-6
    fd = (np.asarray(prof.value(x + h)) - np.asarray(prof.value(x - h))) / (2 * h)
    np.testing.assert_allclose(prof.slope(x), fd, rtol=0, atol=1e-7 * np.abs(fd).max())
    # jax.grad(value) is slope (vmap over points), also with the alignment component
    grad_value = jax.vmap(jax.grad(lambda xi: prof.value(xi)))(jnp.asarray(x))
    np.testing.assert_allclose(grad_value, prof.slope(x), rtol=1e-12, atol=1e-12 * np.abs(fd).max())
    # C¹: slope continuous across grid points
    xg = np.asarray(prof.x[1:-1])
    left, right = prof.slope(xg - 1e-9), prof.slope(xg + 1e-9)
    np.testing.assert_allclose(left, right, rtol=0, atol=1e-8 * np.abs(fd).max())
    # any shape
    assert prof.value(np.zeros((2, 3)) + 1.0).shape == (2, 3)


def test_hermite_accuracy_on_a_smooth_profile():
    omega = 2 * np.pi / 10.0  # Ω·dx = 0.0314
    prof = _sine_profile(omega)
    x = np.linspace(0.0, 200.0, 4001) + 0.0123
    x = x[x <= 200.0]
    np.testing.assert_allclose(prof.value(x), np.sin(omega * x), atol=2e-5)
    np.testing.assert_allclose(prof.slope(x), omega * np.cos(omega * x), atol=2e-3 * omega)
    np.testing.assert_allclose(prof.value(x, "alignment"), np.cos(omega * x), atol=2e-5)


def test_shared_hermite_numerics_match_numpy_and_scipy():
    """maglev_jax._interp (shared with the magnet force tables) against independent references:
    the tangents are numpy's second-order gradient (central inside, one-sided at the ends), the
    lookup is scipy's cubic Hermite spline through the samples with those slopes."""
    from scipy.interpolate import CubicHermiteSpline

    from maglev_jax import _interp

    x0, dx, n = -1.5, 0.25, 23
    y = np.random.default_rng(3).standard_normal(n)
    d = _interp.hermite_tangents(jnp.asarray(y))
    np.testing.assert_allclose(d, np.gradient(y, edge_order=2), rtol=1e-14, atol=1e-14)
    xg = x0 + dx * np.arange(n)
    spline = CubicHermiteSpline(xg, y, np.asarray(d) / dx)
    x = np.linspace(xg[0], xg[-1], 301)
    value, slope = _interp.hermite_lookup(jnp.asarray(y), d, x0, dx, jnp.asarray(x))
    np.testing.assert_allclose(value, spline(x), rtol=0, atol=1e-12)
    np.testing.assert_allclose(slope, spline(x, 1), rtol=0, atol=1e-11)
    # outside the grid the lookup holds the end values (documented: clipped)
    ends, _ = _interp.hermite_lookup(jnp.asarray(y), d, x0, dx, jnp.asarray([x0 - 1, xg[-1] + 1]))
    np.testing.assert_allclose(ends, [y[0], y[-1]], rtol=0, atol=1e-15)
    # two samples: linear interpolation
    np.testing.assert_allclose(_interp.hermite_tangents(jnp.asarray([1.0, 3.0])), [2.0, 2.0])


def test_gradient_wrt_samples():
    prof = _sine_profile(0.7, dx=0.5, length=20.0)
    x = jnp.array([1.3, 7.77, 19.9])

    def f(y):
        return jnp.sum(pr.Profile(y, None, 0.0, 0.5).value(x) ** 2)

    y0 = prof.elevation
    g = jax.grad(f)(y0)
    e = np.zeros(y0.shape)
    for j in (2, 15, 16, 39):
        e[:] = 0
        e[j] = 1e-6
        fd = (float(f(y0 + e)) - float(f(y0 - e))) / 2e-6
        assert float(g[j]) == pytest.approx(fd, rel=1e-6, abs=1e-10)


def test_out_of_range_raises_when_concrete_and_clips_when_traced():
    prof = _sine_profile(0.5, dx=0.5, length=20.0, x0=5.0)
    with pytest.raises(ValueError, match=r"x must lie in .*\[5\.0, 25\.0\]"):
        prof.value(25.5)
    with pytest.raises(ValueError, match="x must lie"):
        prof.slope(np.array([6.0, 4.9]))
    # the end points themselves are fine
    prof.value(np.array([5.0, 25.0]))
    clipped = jax.jit(lambda x: prof.value(x))(jnp.array([30.0, 0.0]))
    np.testing.assert_allclose(clipped, prof.elevation[np.array([-1, 0])], atol=1e-15)
    with pytest.raises(ValueError, match="component"):
        prof.value(6.0, component="lateral")
    with pytest.raises(ValueError, match="alignment"):
        pr.Profile(np.zeros(5), None, 0.0, 1.0).value(1.0, component="alignment")


# Pad averaging ------------------------------------------------------------------------------------


def test_averaged_sinusoid_has_pad_averaging_power_ratio():
    for pad_length in (2.43, 3.6):  # not a multiple of dx, and one
        for omega in (2 * np.pi / 25.0, 2 * np.pi / 10.0, 1.3, 2 * np.pi / 3.6):
            prof = _sine_profile(omega)
            avg = prof.averaged(pad_length)
            x = np.asarray(avg.x)
            assert float(avg.x0) == pytest.approx(pad_length / 2)
            assert 200.0 - pad_length / 2 - 0.05 < x[-1] <= 200.0 - pad_length / 2 + 1e-9
            assert float(avg.dx) == 0.05
            # least-squares amplitude of the averaged sinusoid
            basis = np.stack([np.sin(omega * x), np.cos(omega * x)], axis=1)
            coef, *_ = np.linalg.lstsq(basis, np.asarray(avg.elevation), rcond=None)
            power_ratio = coef[0] ** 2 + coef[1] ** 2
            speed = 17.3  # any V: the factor depends on ω/V = Ω only
            expected = float(sp.pad_averaging(omega * speed, speed, pad_length))
            assert abs(power_ratio - expected) < 1e-4, (pad_length, omega)
            # pointwise: the moving average of sin(Ωx) is sinc(ΩLp/2)·sin(Ωx)
            sinc = np.sinc(omega * pad_length / (2 * np.pi))  # sin(ΩLp/2)/(ΩLp/2)
            np.testing.assert_allclose(avg.elevation, sinc * np.sin(omega * x), atol=1e-4)
            np.testing.assert_allclose(avg.alignment, sinc * np.cos(omega * x), atol=1e-4)
    # at Ω·Lp = 2π the pad sees no irregularity at all
    assert pad_length == 3.6 and expected < 1e-20 and np.abs(np.asarray(avg.elevation)).max() < 1e-4


def test_averaged_is_moving_average_of_the_interpolant(track):
    prof = track
    lp = 3.3
    avg = prof.averaged(lp)
    assert avg.alignment is not None
    value = jax.jit(lambda s: prof.value(s))  # one compiled call per quad node
    for xi in np.asarray(avg.x)[[0, 7, 50, -1]]:
        ref = quad(lambda s: float(value(s)), xi - lp / 2, xi + lp / 2) / lp
        assert float(avg.value(xi)) == pytest.approx(ref, abs=1e-12)


# Time series --------------------------------------------------------------------------------------


def test_sample_value_and_rate(track):
    prof = track
    speed, dt, n_steps, x_start = 20.0, 0.01, 1500, 12.5
    value, rate = prof.sample(speed, dt, n_steps, x_start=x_start)
    x = x_start + speed * dt * np.arange(n_steps)
    np.testing.assert_allclose(value, prof.value(x), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rate, speed * np.asarray(prof.slope(x)), rtol=1e-12, atol=1e-13)
    lat, lat_rate = prof.sample(speed, dt, n_steps, x_start=x_start, component="alignment")
    np.testing.assert_allclose(lat, prof.value(x, "alignment"), rtol=1e-12, atol=1e-15)
    # default start: x0
    v0, _ = prof.sample(speed, dt, 3)
    np.testing.assert_allclose(v0, prof.value(speed * dt * np.arange(3)), rtol=1e-12)


def test_sample_checks_time_step_and_span(track):
    prof = track
    # omega_max = π/dx: dt <= dx/V = 0.0125 s at 20 m/s
    prof.sample(20.0, 0.0125, 10)
    with pytest.raises(ValueError, match=r"dt must be <= .*0\.0125"):
        prof.sample(20.0, 0.02, 10)
    # a band-limited profile allows a coarser step
    coarse = pr.Profile(prof.elevation, None, prof.x0, prof.dx, omega_max=2.0)
    coarse.sample(20.0, 0.05, 10)
    with pytest.raises(ValueError, match="dt must be"):
        coarse.sample(20.0, 0.08, 10)
    with pytest.raises(ValueError, match="n_steps/speed"):
        prof.sample(20.0, 0.01, 2002)  # reaches 400.2 m > x0 + length = 400 m
    prof.sample(20.0, 0.01, 2001)  # ends exactly at 400 m
    with pytest.raises(ValueError, match="x_start"):
        prof.sample(20.0, 0.01, 10, x_start=-1.0)
    with pytest.raises(ValueError, match="speed"):
        prof.sample(0.0, 0.01, 10)
    with pytest.raises(ValueError, match="speed"):
        prof.sample(-3.0, 0.01, 10)
    with pytest.raises(ValueError, match="dt"):
        prof.sample(10.0, 0.0, 10)
    with pytest.raises(ValueError, match="n_steps"):
        prof.sample(10.0, 0.01, 0)


def test_sample_concrete_numbers_are_checked_eagerly_inside_jit_too(track):
    """A Python number passed inside a jit trace is concrete: the eager ValueError (with the
    limit) fires at trace time, not the run-time check (docs/errors.md, tier 1)."""
    prof = track
    with pytest.raises(ValueError, match=r"dt must be <= .*0\.0125"):
        jax.jit(lambda e: pr.Profile(e, None, prof.x0, prof.dx).sample(20.0, 0.02, 10))(
            prof.elevation
        )
    with pytest.raises(ValueError, match="n_steps/speed"):
        jax.jit(lambda e: pr.Profile(e, None, prof.x0, prof.dx).sample(20.0, 0.01, 2002))(
            prof.elevation
        )
    with pytest.raises(ValueError, match="t_end/speed"):
        jax.jit(lambda e: pr.Traverse(pr.Profile(e, None, prof.x0, prof.dx), 20.0, t_end=21.0))(
            prof.elevation
        )


# Random-walk modules ------------------------------------------------------------------------------


def _independent_joints_psd(omega, sigma, module_length):
    """σ²L/π·sinc⁴(ΩL/2): hat functions with iid weights (derived in the docstring)."""
    return sigma**2 * module_length / np.pi * np.sinc(omega * module_length / (2 * np.pi)) ** 4


def test_random_walk_modules_psd_matches_ga_eq2():
    dx, length = 0.25, 8192.0
    keys = jax.random.split(jax.random.key(21), 8)

    def walk(sigma):
        return np.asarray(
            jax.vmap(lambda k: pr.random_walk_modules(k, length, dx, sigma, L_MOD).elevation)(keys)
        )

    elev = walk(SIGMA)
    assert elev.shape == (8, 32769)
    # same keys -> bit-identical; the profile is linear in sigma
    assert np.array_equal(walk(SIGMA), elev)
    np.testing.assert_allclose(walk(2 * SIGMA), 2 * elev, rtol=1e-14, atol=1e-18)
    assert not np.allclose(elev[0], elev[1])
    # mean removed: the values stay near 0
    np.testing.assert_allclose(elev.mean(axis=1), 0.0, atol=1e-15)
    omega, g = welch_per_rad(elev, dx, nperseg=2048, detrend="linear")
    g = g.mean(axis=0)
    target = np.asarray(sp.random_walk_modules_spatial(omega[1:], SIGMA, L_MOD))
    ratio = binned_ratio(omega[1:], g[1:], target, 0.06, 2.0, 8)
    assert np.all(np.abs(ratio - 1) < 0.15), ratio

    # joints are straight-line connected: second differences vanish away from joints
    curvature = np.abs(np.diff(elev[0], 2))
    assert np.mean(curvature < 1e-15) > 0.95


def test_independent_joints_variance_and_psd():
    dx, length = 0.5, 6000.0
    keys = jax.random.split(jax.random.key(22), 64)
    elev = jax.vmap(
        lambda k: (
            pr.random_walk_modules(k, length, dx, SIGMA, L_MOD, joints="independent").elevation
        )
    )(keys)
    elev = np.asarray(elev)
    var = np.mean(elev**2)  # zero-mean process, no mean removal
    assert abs(var / (2 * SIGMA**2 / 3) - 1) < 0.05  # ~1 % statistical std (25600 joints)
    # stationary thanks to the random joint phase: at x = m·L (a joint for every profile if
    # the joints were not shifted, variance σ²) the ensemble variance is also 2σ²/3
    every_module = elev[:, :: int(round(L_MOD / dx))]
    assert abs(np.mean(every_module**2) / (2 * SIGMA**2 / 3) - 1) < 0.1  # u=0 would give 0.5
    # the derived PSD integrates to 2σ²/3 ...
    total = quad(lambda w: _independent_joints_psd(w, SIGMA, L_MOD), 0.0, 50.0)
    assert total == pytest.approx(2 * SIGMA**2 / 3, rel=1e-3)
    # ... and matches a Welch estimate of the synthesised joints
    omega, g = welch_per_rad(elev, dx, nperseg=4096)
    g = g.mean(axis=0)
    target = _independent_joints_psd(omega[1:], SIGMA, L_MOD)
    ratio = binned_ratio(omega[1:], g[1:], target, 0.02, 0.35, 5)
    assert np.all(np.abs(ratio - 1) < 0.15), ratio
    # the random-walk PSD (GA eq. 2) is a different process: far off at low wavenumber
    walk = np.asarray(sp.random_walk_modules_spatial(omega[1:], SIGMA, L_MOD))
    assert binned_ratio(omega[1:], g[1:], walk, 0.02, 0.04, 1)[0] < 0.5


# Bad input ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad_key",
    [42, 1.5, np.array([0.0, 1.0]), jnp.zeros(3, jnp.uint32), jax.random.split(jax.random.key(0))],
    ids=["int", "float", "float_array", "uint32_shape3", "key_array"],
)
def test_not_a_key_raises_type_error(bad_key):
    with pytest.raises(TypeError, match="key"):
        pr.synthesize(bad_key, GERMAN_LOW, 100.0, 0.5)
    with pytest.raises(TypeError, match="key"):
        pr.random_walk_modules(bad_key, 100.0, 0.5, SIGMA, L_MOD)


def test_bad_arguments_name_themselves():
    key = jax.random.key(0)
    for dx in (0.0, -0.5):
        with pytest.raises(ValueError, match="dx"):
            pr.synthesize(key, GERMAN_LOW, 100.0, dx)
        with pytest.raises(ValueError, match="dx"):
            pr.random_walk_modules(key, 100.0, dx, SIGMA, L_MOD)
    with pytest.raises(ValueError, match="dx"):
        pr.synthesize(key, GERMAN_LOW, 100.0, 200.0)
    for length in (0.0, -1.0):
        with pytest.raises(ValueError, match="length"):
            pr.synthesize(key, GERMAN_LOW, length, 0.5)
        with pytest.raises(ValueError, match="length"):
            pr.random_walk_modules(key, length, 0.5, SIGMA, L_MOD)
    with pytest.raises(ValueError, match="method"):
        pr.synthesize(key, GERMAN_LOW, 100.0, 0.5, method="fft")
    with pytest.raises(ValueError, match="joints"):
        pr.random_walk_modules(key, 100.0, 0.5, SIGMA, L_MOD, joints="walk")
    with pytest.raises(ValueError, match="sigma"):
        pr.random_walk_modules(key, 100.0, 0.5, 0.0, L_MOD)
    with pytest.raises(ValueError, match="module_length"):
        pr.random_walk_modules(key, 100.0, 0.5, SIGMA, -15.0)
    with pytest.raises(ValueError, match="omega_max"):
        pr.synthesize(key, GERMAN_LOW, 100.0, 0.5, omega_max=7.0)  # > π/dx
    with pytest.raises(ValueError, match="omega_min"):
        pr.synthesize(key, GERMAN_LOW, 100.0, 0.5, omega_min=3.0, omega_max=2.0)
    with pytest.raises(TypeError, match="spectrum"):
        pr.synthesize(key, 4e-7, 100.0, 0.5)
    with pytest.raises(ValueError, match="spectrum"):
        pr.synthesize(key, lambda w: -w, 100.0, 0.5)

    prof = pr.Profile(np.zeros(201), None, 0.0, 0.5)  # length 100 m
    for lp in (0.0, -3.6, 100.0, 150.0):
        with pytest.raises(ValueError, match="pad_length"):
            prof.averaged(lp)
    with pytest.raises(ValueError, match="dx"):
        pr.Profile(np.zeros(4), None, 0.0, 0.0)
    with pytest.raises(ValueError, match="elevation"):
        pr.Profile(np.zeros(1), None, 0.0, 0.1)
    with pytest.raises(ValueError, match="alignment"):
        pr.Profile(np.zeros(4), np.zeros(3), 0.0, 0.1)


def test_traverse_matches_sample_and_rejects_bad_speed():
    prof = pr.random_walk_modules(jax.random.key(3), 120.0, 0.05, 3e-3, 15.0).averaged(3.6)
    road = pr.Traverse(prof, 20.0, x_start=float(prof.x0) + 1.0)
    v, r = prof.sample(20.0, 0.002, 101, x_start=float(prof.x0) + 1.0)
    tv, tr = jax.vmap(road)(0.002 * jnp.arange(101))
    np.testing.assert_allclose(tv, v, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(tr, r, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="speed"):
        pr.Traverse(prof, 0.0)
