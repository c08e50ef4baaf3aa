"""Tests for maglev_jax.ride.spectra: bands, band RMS, RMS, response PSDs, unit conversions."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import ride
from maglev_jax.ride import spectra

# ISO 266 nominal one-third-octave labels, 1 ... 80 Hz (typed from the standard's series).
ISO266_1_TO_80 = (
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0,
    10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
)  # fmt: skip


# --- bands ---------------------------------------------------------------------------------


def test_third_octave_bands_1_to_80():
    b = ride.third_octave_bands(1, 80)
    assert len(b.nominal_hz) == 20
    assert b.nominal_hz == ISO266_1_TO_80
    n = np.arange(20)
    np.testing.assert_allclose(b.center_hz, 10.0 ** (n / 10.0), rtol=1e-14)
    np.testing.assert_array_equal(b.upper_hz[:-1], b.lower_hz[1:])  # contiguous, bit for bit
    np.testing.assert_allclose(b.upper_hz / b.lower_hz, 10.0**0.1, rtol=1e-14)
    np.testing.assert_allclose(np.sqrt(b.lower_hz * b.upper_hz), b.center_hz, rtol=1e-14)
    # nominal labels are within the ISO 266 rounding (< 2 %) of the exact centres
    assert np.max(np.abs(np.asarray(b.nominal_hz) / b.center_hz - 1.0)) < 0.02


def test_third_octave_bands_nominal_limits_and_extension():
    b = ride.third_octave_bands(0.5, 80)
    assert len(b.nominal_hz) == 23
    assert b.nominal_hz[:3] == (0.5, 0.63, 0.8)
    wide = ride.third_octave_bands(0.1, 1000)
    assert wide.nominal_hz[:3] == (0.1, 0.125, 0.16)
    assert wide.nominal_hz[-7:] == (250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0)
    # a limit between two centres excludes the bands beyond it
    assert ride.third_octave_bands(1.1, 9.0).nominal_hz == (1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0,
                                                             6.3, 8.0)  # fmt: skip
    assert isinstance(b, ride.Bands)


@pytest.mark.parametrize(
    ("lo", "hi", "match"),
    [(0.0, 80.0, "f_min_hz"), (-1.0, 80.0, "f_min_hz"), (1.0, -5.0, "f_max_hz"),
     (80.0, 1.0, "f_max_hz"), (1.05, 1.15, "f_min_hz")],
)  # fmt: skip
def test_third_octave_bands_bad_limits(lo, hi, match):
    with pytest.raises(ValueError, match=match):
        ride.third_octave_bands(lo, hi)


# --- band_rms / rms ------------------------------------------------------------------------

BANDS = ride.third_octave_bands(1, 80)
# log-spaced grid whose points do not coincide with the band edges
OMEGA = 2 * np.pi * np.geomspace(0.8, 100.0, 700)


def test_band_rms_flat_psd_exact():
    g = 3.7
    out = ride.band_rms(OMEGA, np.full(OMEGA.shape, g), BANDS)
    expected = np.sqrt(g * 2 * np.pi * (BANDS.upper_hz - BANDS.lower_hz))
    np.testing.assert_allclose(out, expected, rtol=1e-12)


def test_band_rms_linear_psd_exact_at_partial_intervals():
    # A PSD linear in omega is its own piecewise-linear interpolant, so the band integrals are
    # exact even though the edges fall inside grid intervals (a linear interpolation of the
    # cumulative integral would not be).
    omega = 2 * np.pi * np.geomspace(0.8, 100.0, 37)  # coarse on purpose
    a, b = 2.0, 0.05
    lo, up = 2 * np.pi * BANDS.lower_hz, 2 * np.pi * BANDS.upper_hz
    expected = a * (up - lo) + 0.5 * b * (up**2 - lo**2)
    out = ride.band_rms(omega, a + b * omega, BANDS)
    np.testing.assert_allclose(out**2, expected, rtol=1e-12)


def test_band_rms_inverse_square_psd_on_log_grid():
    # G = c / omega^2 has the closed-form band integral c (1/lo - 1/up).
    c = 5.0
    lo, up = 2 * np.pi * BANDS.lower_hz, 2 * np.pi * BANDS.upper_hz
    expected = np.sqrt(c * (1 / lo - 1 / up))
    out = ride.band_rms(OMEGA, c / OMEGA**2, BANDS)
    np.testing.assert_allclose(out, expected, rtol=1e-4)


def test_band_mean_squares_add_up_to_total():
    rng = np.random.default_rng(0)
    omega = 2 * np.pi * np.geomspace(BANDS.lower_hz[0], BANDS.upper_hz[-1], 300)
    psd = rng.uniform(0.1, 2.0, size=omega.shape)
    total = ride.rms(omega, psd) ** 2
    np.testing.assert_allclose(np.sum(ride.band_rms(omega, psd, BANDS) ** 2), total, rtol=1e-12)
    # and the total is the numpy trapezoid integral
    np.testing.assert_allclose(total, np.trapezoid(psd, omega), rtol=1e-12)


def test_band_rms_accepts_edge_pair_and_batches():
    psd = np.stack([1 / (1 + (OMEGA / 30.0) ** 2), np.exp(-OMEGA / 200.0)])
    by_bands = ride.band_rms(OMEGA, psd, BANDS)
    by_pair = ride.band_rms(OMEGA, psd, (BANDS.lower_hz, BANDS.upper_hz))
    assert by_bands.shape == (2, 20)
    np.testing.assert_allclose(by_pair, by_bands, rtol=1e-14)
    loop = np.stack([ride.band_rms(OMEGA, p, BANDS) for p in psd])
    np.testing.assert_allclose(by_bands, loop, rtol=1e-14)


def test_band_rms_vmap_and_jit_equal_loop():
    speeds = jnp.linspace(0.5, 2.0, 5)

    def psd_at(v):
        return v / (1.0 + (OMEGA / (20.0 * v)) ** 2)

    f = jax.jit(jax.vmap(lambda v: ride.band_rms(OMEGA, psd_at(v), BANDS)))
    batched = f(speeds)
    loop = np.stack([np.asarray(ride.band_rms(OMEGA, psd_at(v), BANDS)) for v in speeds])
    np.testing.assert_allclose(batched, loop, rtol=1e-13)


def test_band_rms_grad_matches_finite_differences():
    omega = jnp.asarray(OMEGA)
    weights = jnp.linspace(1.0, 2.0, 20)

    @jax.jit
    def objective(p):
        damping, corner = p
        psd = 1.0 / ((1 - (omega / corner) ** 2) ** 2 + (2 * damping * omega / corner) ** 2)
        return jnp.sum(weights * ride.band_rms(omega, psd, BANDS))

    p0 = jnp.array([0.3, 40.0])
    g = jax.grad(objective)(p0)
    h = np.array([1e-6, 1e-4])
    fd = [(objective(p0.at[i].add(h[i])) - objective(p0.at[i].add(-h[i]))) / (2 * h[i])
          for i in range(2)]  # fmt: skip
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    assert np.all(np.isfinite(g))


def test_band_rms_grid_must_cover_edges():
    omega = 2 * np.pi * np.geomspace(1.0, 100.0, 200)  # starts above the 1 Hz lower edge
    with pytest.raises(ValueError, match="omega must cover"):
        ride.band_rms(omega, np.ones_like(omega), BANDS)
    with pytest.raises(ValueError, match="psd"):
        ride.band_rms(OMEGA, np.ones(OMEGA.size - 1), BANDS)
    with pytest.raises(ValueError, match="bands"):
        ride.band_rms(OMEGA, np.ones_like(OMEGA), (1.0, 2.0, 3.0))


def test_rms_flat_and_batched():
    omega = np.linspace(1.0, 11.0, 51)
    out = ride.rms(omega, np.stack([np.full(51, 4.0), np.full(51, 9.0)]))
    np.testing.assert_allclose(out, [np.sqrt(40.0), np.sqrt(90.0)], rtol=1e-14)


# --- response_psd --------------------------------------------------------------------------

N_OMEGA = 17
RNG = np.random.default_rng(42)


def _complex(*shape):
    return RNG.normal(size=shape) + 1j * RNG.normal(size=shape)


def test_response_psd_single_input():
    H = _complex(N_OMEGA)
    G = RNG.uniform(0.5, 2.0, N_OMEGA)
    np.testing.assert_allclose(ride.response_psd(H, G), np.abs(H) ** 2 * G, rtol=1e-13)
    # a one-input freqresp array (n_out, 1, n_omega) gives (n_out, n_omega)
    H3 = _complex(3, 1, N_OMEGA)
    out = ride.response_psd(H3, G)
    assert out.shape == (3, N_OMEGA)
    np.testing.assert_allclose(out, np.abs(H3[:, 0]) ** 2 * G, rtol=1e-13)


def test_response_psd_cross_spectral_matrix_matches_numpy():
    H = _complex(3, 2, N_OMEGA)
    A = _complex(2, 2, N_OMEGA)
    G = np.einsum("ikw,jkw->ijw", A, A.conj())  # Hermitian positive semi-definite per frequency
    expected = np.stack([H[:, :, k] @ G[:, :, k] @ H[:, :, k].conj().T for k in range(N_OMEGA)],
                        axis=-1)  # fmt: skip
    full = ride.response_psd(H, G, full=True)
    assert full.shape == (3, 3, N_OMEGA)
    np.testing.assert_allclose(full, expected, rtol=1e-12)
    auto = ride.response_psd(H, G)
    assert auto.shape == (3, N_OMEGA) and not np.iscomplexobj(auto)
    np.testing.assert_allclose(auto, np.real(np.einsum("iiw->iw", expected)), rtol=1e-12)


def test_response_psd_uncorrelated_equals_diagonal_matrix():
    H = _complex(3, 2, N_OMEGA)
    g = RNG.uniform(0.5, 2.0, (2, N_OMEGA))
    diag = np.zeros((2, 2, N_OMEGA))
    diag[0, 0], diag[1, 1] = g[0], g[1]
    np.testing.assert_allclose(ride.response_psd(H, g), ride.response_psd(H, diag), rtol=1e-13)
    np.testing.assert_allclose(
        ride.response_psd(H, g, full=True), ride.response_psd(H, diag, full=True), rtol=1e-13
    )


def test_response_psd_shape_errors():
    H = _complex(3, 2, N_OMEGA)
    with pytest.raises(ValueError, match="input_psd"):
        ride.response_psd(H, np.ones((3, N_OMEGA)))  # n_in mismatch
    with pytest.raises(ValueError, match="input_psd"):
        ride.response_psd(H, np.ones((2, 3, N_OMEGA)))
    with pytest.raises(ValueError, match="H"):
        ride.response_psd(H, np.ones((2, N_OMEGA + 1)))  # n_omega mismatch
    with pytest.raises(ValueError, match="H"):
        ride.response_psd(_complex(3, N_OMEGA), np.ones((2, N_OMEGA)))  # H not (n_out, n_in, .)
    with pytest.raises(ValueError, match="input_psd"):
        ride.response_psd(H, np.ones((1, 2, 2, N_OMEGA)))


# --- unit conversions ----------------------------------------------------------------------


def test_psd_unit_conversions_preserve_variance():
    omega = np.linspace(0.1, 50.0, 400)
    g_omega = 1.0 / (1.0 + omega**2)
    g_hz = ride.psd_per_hz(g_omega)
    np.testing.assert_allclose(g_hz, 2 * np.pi * g_omega, rtol=1e-15)
    f = omega / (2 * np.pi)
    np.testing.assert_allclose(np.trapezoid(g_hz, f), np.trapezoid(g_omega, omega), rtol=1e-12)
    np.testing.assert_allclose(ride.psd_per_rad_s(g_hz), g_omega, rtol=1e-15)


def test_public_reexports():
    for name in ("third_octave_bands", "band_rms", "rms", "response_psd", "psd_per_hz",
                 "psd_per_rad_s", "Bands"):  # fmt: skip
        assert getattr(ride, name) is getattr(spectra, name)


def test_peak_frequency_hz_locates_a_sine_below_the_bin_spacing():
    """A 37.31 Hz sine (plus a trend, a weaker neighbour and noise), 2 s at 1 kHz: the DFT bins
    are 0.5 Hz apart; the interpolated peak is within 5e-3 Hz, and the search window picks the
    line it is asked for."""
    rng = np.random.default_rng(0)
    t = np.arange(2000) * 1e-3
    x = (np.sin(2 * np.pi * 37.31 * t + 0.3) + 0.3 * np.sin(2 * np.pi * 52.0 * t) + 4.0 * t
         + 0.05 * rng.standard_normal(t.size))  # fmt: skip
    assert abs(float(spectra.peak_frequency_hz(t, x, 36.0)) - 37.31) < 5e-3
    assert abs(float(spectra.peak_frequency_hz(t, x, 50.0)) - 52.0) < 5e-3
    with pytest.raises(ValueError, match="window"):
        spectra.peak_frequency_hz(t, x, 36.0, window=1.5)


def test_ga_rms_at_is_sqrt_omega_phi_and_5_2_times_the_band_rms_of_a_flat_psd():
    """GA §3.1's RMS a2 = (ω·a22)^½ with a22 = 2π·G (its φ convention): for a flat one-sided PSD
    G0 the third-octave band RMS is √(G0·Δω), Δω = ω_c(10^0.05 − 10^−0.05), so the ratio is
    √(2π/(10^0.05 − 10^−0.05)) ≈ 5.218 in every band."""
    import jax.numpy as jnp
    import numpy as np

    from maglev_jax import ride

    bands = ride.third_octave_bands(1.0, 80.0)
    w = jnp.asarray(np.geomspace(2 * np.pi * 0.8, 2 * np.pi * 100, 4000))
    g0 = 3.0e-4
    band = np.asarray(ride.band_rms(w, jnp.full(w.shape, g0), bands))
    wc = 2 * np.pi * bands.center_hz
    point = np.asarray(ride.ga_rms_at(wc, jnp.full(wc.shape, g0)))
    np.testing.assert_allclose(point, np.sqrt(2 * np.pi * wc * g0), rtol=1e-14)
    np.testing.assert_allclose(point / band, np.sqrt(2 * np.pi / (10**0.05 - 10**-0.05)),
                               rtol=1e-6)  # fmt: skip
