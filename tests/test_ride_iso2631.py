"""Tests for maglev_jax.ride.iso2631: weightings, weighted RMS, 1978 boundaries, labels."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import signal

from maglev_jax.ride import iso2631

# (f1, f2, f3, f4, Q4, f5, Q5, f6, Q6, K), typed from docs/RIDE.md's table; None = stage absent.
PARAMS = {
    "Wk": (0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0),
    "Wd": (0.4, 100.0, 2.0, 2.0, 0.63, None, None, None, None, 1.0),
    "Wb": (0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95, 1.024),
}
Q12 = 1 / math.sqrt(2)


def hand_cascade(name, f_hz):
    """W(j 2 pi f) from the polynomial form of each stage, evaluated with scipy.signal.freqs.

    H_t = K (w4^2/w3) (s + w3) / (s^2 + s w4/Q4 + w4^2) and
    H_s = (s^2 + s w5/Q5 + w5^2) / (s^2 + s w6/Q6 + w6^2) (the (w5/w6)^2 factor of the
    normalised form cancels), a different code path from the package's normalised ratios."""
    f1, f2, f3, f4, q4, f5, q5, f6, q6, k = PARAMS[name]
    w1, w2, w3, w4 = (2 * np.pi * x for x in (f1, f2, f3, f4))
    num, den = [1.0, 0.0, 0.0], [1.0, w1 / Q12, w1**2]  # high-pass
    num, den = np.polymul(num, [w2**2]), np.polymul(den, [1.0, w2 / Q12, w2**2])  # low-pass
    num = np.polymul(num, [k * w4**2 / w3, k * w4**2])  # transition
    den = np.polymul(den, [1.0, w4 / q4, w4**2])
    if f5 is not None:
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        num, den = np.polymul(num, [1.0, w5 / q5, w5**2]), np.polymul(den, [1.0, w6 / q6, w6**2])
    _, h = signal.freqs(num, den, worN=2 * np.pi * np.atleast_1d(f_hz))
    return h


MID_F = np.array([0.1, 0.5, 1.0, 2.0, 100 / (2 * np.pi), 5.0, 8.0, 31.5, 100.0, 400.0])


@pytest.mark.parametrize("name", ["Wk", "Wd", "Wb"])
def test_weighting_matches_hand_cascade(name):
    w = iso2631.weighting(MID_F, name)
    np.testing.assert_allclose(w, hand_cascade(name, MID_F), rtol=1e-10)
    np.testing.assert_allclose(iso2631.weighting_magnitude(MID_F, name), np.abs(w), rtol=1e-15)


def test_weighting_gain_at_100_rad_s():
    f = 100 / (2 * np.pi)  # 15.92 Hz
    for name in ("Wk", "Wd"):
        np.testing.assert_allclose(iso2631.weighting(f, name), hand_cascade(name, f)[0], rtol=1e-10)


# ISO 2631-1:1997 Table 3 (weighting factors at the nominal band frequencies), the values we
# are confident of; the table rounds to 3 digits, allow 1.5 %.
WK_TABLE = {1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 6.3: 1.054, 8.0: 1.036, 16.0: 0.768,
            31.5: 0.405, 63.0: 0.186}  # fmt: skip
WD_TABLE = {0.5: 0.853, 1.0: 1.011, 2.0: 0.890, 4.0: 0.512, 8.0: 0.253, 16.0: 0.125}


@pytest.mark.parametrize(("name", "table"), [("Wk", WK_TABLE), ("Wd", WD_TABLE)])
def test_weighting_against_iso_table(name, table):
    f = np.array(list(table))
    np.testing.assert_allclose(
        iso2631.weighting_magnitude(f, name), np.array(list(table.values())), rtol=0.015
    )


def test_wd_plateau_near_1hz():
    # |Wd(1 Hz)| = |H_h| |H_t| = 0.9875 * 1.0238 = 1.011 (|H_l| = 1 - 5e-9): within 1.5 % of 1.
    assert abs(float(iso2631.weighting_magnitude(1.0, "Wd")) - 1.0) < 0.015
    f = np.geomspace(0.5, 2.0, 200)
    mag = np.asarray(iso2631.weighting_magnitude(f, "Wd"))
    assert 1.0 < mag.max() < 1.03


@pytest.mark.parametrize("name", ["Wk", "Wd", "Wb"])
def test_weighting_asymptotes(name):
    f1, f2, f3, f4, _, f5, _, f6, _, k = PARAMS[name]
    step_dc = 1.0 if f5 is None else (f5 / f6) ** 2
    # low frequencies: |W| -> K (f5/f6)^2 (f/f1)^2, +40 dB/decade
    f_lo = np.array([1e-4, 1e-3])
    mag = np.asarray(iso2631.weighting_magnitude(f_lo, name))
    np.testing.assert_allclose(mag, k * step_dc * (f_lo / f1) ** 2, rtol=1e-3)
    assert 20 * np.log10(mag[1] / mag[0]) == pytest.approx(40.0, abs=0.01)
    # high frequencies: low-pass (-40) and transition (-20) give -60 dB/decade,
    # |W| -> K f2^2 f4^2 / (f3 f^3)
    f_hi = np.array([1e5, 1e6])
    mag = np.asarray(iso2631.weighting_magnitude(f_hi, name))
    np.testing.assert_allclose(mag, k * f2**2 * f4**2 / (f3 * f_hi**3), rtol=1e-3)
    assert 20 * np.log10(mag[1] / mag[0]) == pytest.approx(-60.0, abs=0.01)


def test_wb_variants_differ_by_less_than_15_percent():
    f = np.geomspace(0.5, 80.0, 400)
    iso = np.asarray(iso2631.weighting_magnitude(f, "Wb"))
    np.testing.assert_array_equal(iso, iso2631.weighting_magnitude(f, "Wb", variant="iso2631-4"))
    en = np.asarray(iso2631.weighting_magnitude(f, "Wb", variant="en12299"))
    rel = np.max(np.abs(en / iso - 1.0))
    assert 0.05 < rel < 0.15


def test_weighting_grad_matches_finite_differences():
    def mag(f):
        return iso2631.weighting_magnitude(f, "Wk")

    f0, h = 3.0, 1e-6
    g = jax.grad(mag)(f0)
    assert float(g) == pytest.approx(float(mag(f0 + h) - mag(f0 - h)) / (2 * h), rel=1e-6)


def test_weighting_bad_input():
    with pytest.raises(ValueError, match="name"):
        iso2631.weighting(1.0, "Wz")
    with pytest.raises(ValueError, match="variant"):
        iso2631.weighting(1.0, "Wb", variant="bs6841")
    with pytest.raises(ValueError, match="variant"):
        iso2631.weighting(1.0, "Wk", variant="en12299")
    with pytest.raises(ValueError, match="f_hz"):
        iso2631.weighting(np.array([1.0, 0.0]), "Wd")
    with pytest.raises(ValueError, match="f_hz"):
        iso2631.weighting(-2.0, "Wk")


# --- weighted RMS --------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "f0"), [("Wk", 5.0), ("Wd", 1.6), ("Wb", 12.0)])
def test_weighted_rms_narrow_band(name, f0):
    a_rms, width = 0.3, 0.02
    f = np.linspace(0.2, 40.0, 20001)  # grid step 0.00199 Hz
    psd = np.where(np.abs(f - f0) <= width / 2, 1.0, 0.0)
    psd *= a_rms**2 / np.trapezoid(psd, f)  # exactly a_rms^2 on this grid
    a_w = iso2631.weighted_rms(f, psd, name)
    expected = float(iso2631.weighting_magnitude(f0, name)) * a_rms
    assert float(a_w) == pytest.approx(expected, rel=1e-3)
    # batched PSDs give one value each
    both = iso2631.weighted_rms(f, np.stack([psd, 4 * psd]), name)
    np.testing.assert_allclose(both, [float(a_w), 2 * float(a_w)], rtol=1e-12)


def test_weighted_rms_shape_error():
    with pytest.raises(ValueError, match="acc_psd_hz"):
        iso2631.weighted_rms(np.linspace(1, 10, 10), np.ones(9), "Wk")


@pytest.mark.parametrize("n_f", [0, 1])
def test_weighted_rms_empty_or_one_point_grid_raises(n_f):
    # the trapezoid rule over fewer than 2 frequencies is 0, which used to come back as a_w = 0
    f = np.linspace(1.0, 10.0, n_f)
    with pytest.raises(ValueError, match=rf"^f_hz must hold at least 2 frequencies.*got {n_f}"):
        iso2631.weighted_rms(f, np.ones(n_f), "Wk")
    with pytest.raises(ValueError, match=r"^f_hz must hold at least 2"):
        iso2631.weighted_rms(f, np.ones((3, n_f)), "Wb")  # batched PSDs too
    with pytest.raises(ValueError, match=r"^f_hz must be a 1-D"):
        iso2631.weighted_rms(np.ones((2, 2)), np.ones((2, 2)), "Wk")


def test_elementwise_functions_map_empty_to_empty():
    # weighting, boundary and vibration_total are elementwise: an empty input is an empty
    # answer, not a misleading number (unlike a 0 from an integral over an empty grid)
    for out in (
        iso2631.weighting(np.zeros(0), "Wk"),
        iso2631.weighting_magnitude(np.zeros(0), "Wd"),
        iso2631.boundary(np.zeros(0)),
        iso2631.vibration_total(np.zeros(0), np.zeros(0), np.zeros(0)),
    ):
        assert out.shape == (0,)
    with pytest.raises(ValueError, match="^acc must hold at least 2 samples"):
        iso2631.weighted_rms_series(np.zeros(0), 0.01, "Wk")
    with pytest.raises(ValueError, match="^a_w must be a single value"):
        iso2631.comfort_label(np.zeros(0))


# --- ISO 2631 (1978) boundaries -----------------------------------------------------------

T_H = [24, 16, 8, 4, 2.5, 1, 25 / 60, 16 / 60, 1 / 60]
A_Z0 = [0.14, 0.212, 0.315, 0.53, 0.71, 1.18, 1.80, 2.12, 2.80]
A_H0 = [0.10, 0.15, 0.224, 0.355, 0.50, 0.85, 1.25, 1.50, 2.0]


@pytest.mark.parametrize(("t", "az0", "ah0"), list(zip(T_H, A_Z0, A_H0, strict=True)))
def test_boundary_tabulated_levels(t, az0, ah0):
    f_flat = np.array([4.0, 5.0, 6.3, 8.0])
    np.testing.assert_allclose(iso2631.boundary(f_flat, "vertical", t), az0, rtol=1e-12)
    np.testing.assert_allclose(iso2631.boundary([1.0, 1.6, 2.0], "horizontal", t), ah0,
                               rtol=1e-12)  # fmt: skip


def test_boundary_frequency_dependence():
    az0, ah0 = 1.18, 0.85  # T = 1 h
    f = np.array([1.0, 2.0, 3.15, 16.0, 31.5, 80.0])
    vert = np.asarray(iso2631.boundary(f, "vertical", 1.0))
    expected = np.where(f < 4, az0 * np.sqrt(4 / f), az0 * f / 8)
    np.testing.assert_allclose(vert, expected, rtol=1e-12)
    assert vert[0] == pytest.approx(2 * az0)  # 1/sqrt(f): a factor 2 from 4 Hz down to 1 Hz
    horiz = np.asarray(iso2631.boundary(f, "horizontal", 1.0))
    np.testing.assert_allclose(horiz, np.where(f <= 2, ah0, ah0 * f / 2), rtol=1e-12)
    assert horiz[-1] == pytest.approx(40 * ah0)


def test_boundary_kinds():
    f = np.array([1.0, 5.0, 20.0])
    fdp = np.asarray(iso2631.boundary(f, "vertical", 8.0, "fdp"))
    np.testing.assert_allclose(iso2631.boundary(f, "vertical", 8.0, "reduced_comfort"),
                               fdp / 3.15, rtol=1e-14)  # fmt: skip
    np.testing.assert_allclose(iso2631.boundary(f, "vertical", 8.0, "exposure_limit"),
                               2 * fdp, rtol=1e-14)  # fmt: skip
    assert float(iso2631.boundary(5.0, "vertical", 8.0, "reduced_comfort")) == pytest.approx(0.1)


def test_boundary_log_log_interpolation():
    t = 2.0  # between 1 h (1.18) and 2.5 h (0.71)
    x = (math.log(2.0) - math.log(1.0)) / (math.log(2.5) - math.log(1.0))
    expected = math.exp(math.log(1.18) + x * (math.log(0.71) - math.log(1.18)))
    assert float(iso2631.boundary(6.0, "vertical", t)) == pytest.approx(expected, rel=1e-12)
    t = 12.0  # between 8 h (0.224) and 16 h (0.15), horizontal
    x = (math.log(12.0) - math.log(8.0)) / (math.log(16.0) - math.log(8.0))
    expected = math.exp(math.log(0.224) + x * (math.log(0.15) - math.log(0.224)))
    assert float(iso2631.boundary(1.5, "horizontal", t)) == pytest.approx(expected, rel=1e-12)
    # differentiable in the exposure time: d ln a / d ln T is the local log-log slope
    slope = jax.grad(lambda lt: jnp.log(iso2631.boundary(6.0, "vertical", jnp.exp(lt))))(
        math.log(2.0)
    )
    assert float(slope) == pytest.approx(math.log(0.71 / 1.18) / math.log(2.5), rel=1e-10)


def test_boundary_bad_input():
    with pytest.raises(ValueError, match="exposure_h"):
        iso2631.boundary(5.0, "vertical", 30.0)
    with pytest.raises(ValueError, match="exposure_h"):
        iso2631.boundary(5.0, "vertical", 0.001)
    with pytest.raises(ValueError, match="f_hz"):
        iso2631.boundary([0.5, 5.0], "vertical", 1.0)
    with pytest.raises(ValueError, match="f_hz"):
        iso2631.boundary(100.0, "horizontal", 1.0)
    with pytest.raises(ValueError, match="axis"):
        iso2631.boundary(5.0, "lateral", 1.0)
    with pytest.raises(ValueError, match="kind"):
        iso2631.boundary(5.0, "vertical", 1.0, "comfort")


# --- labels and totals ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a_w", "label"),
    [(0.0, "not uncomfortable"), (0.2, "not uncomfortable"), (0.315, "a little uncomfortable"),
     (0.55, "a little uncomfortable"),  # overlap 0.5-0.63: the lower (milder) phrase
     (0.7, "fairly uncomfortable"), (0.9, "fairly uncomfortable"), (1.2, "uncomfortable"),
     (1.5, "uncomfortable"), (2.2, "very uncomfortable"), (3.0, "extremely uncomfortable")],
)  # fmt: skip
def test_comfort_label(a_w, label):
    assert iso2631.comfort_label(a_w) == label


def test_comfort_label_bad_input():
    with pytest.raises(ValueError, match="a_w"):
        iso2631.comfort_label(-0.1)
    with pytest.raises(ValueError, match="a_w"):
        iso2631.comfort_label(np.array([0.1, 0.2]))


def test_vibration_total():
    assert float(iso2631.vibration_total(1.0, 1.0, 1.0)) == pytest.approx(math.sqrt(4.92))
    assert float(iso2631.vibration_total(0.3, 0.4, 0.5, k=(1.0, 1.0, 1.0))) == pytest.approx(
        math.sqrt(0.5)
    )
    with pytest.raises(ValueError, match="k"):
        iso2631.vibration_total(1.0, 1.0, 1.0, k=(1.0, -1.0, 1.0))


def test_weighted_rms_series_matches_frequency_domain_for_sinusoids():
    import jax.numpy as jnp

    from maglev_jax.ride import iso2631 as iso

    dt, n = 1e-3, 40_000  # 40 s: whole periods of every tone below
    t = jnp.arange(n) * dt
    tones = ((1.0, 0.3), (5.0, 0.2), (12.5, 0.1))
    acc = sum(a * jnp.sin(2 * jnp.pi * f * t + f) for f, a in tones)
    expected = np.sqrt(
        sum((a**2 / 2) * float(iso.weighting_magnitude(f, "Wk")) ** 2 for f, a in tones)
    )
    np.testing.assert_allclose(iso.weighted_rms_series(acc, dt, "Wk"), expected, rtol=1e-10)
    batch = jnp.stack([acc, 2 * acc])
    np.testing.assert_allclose(
        iso.weighted_rms_series(batch, dt, "Wk"), [expected, 2 * expected], rtol=1e-10
    )
    with pytest.raises(ValueError, match="dt"):
        iso.weighted_rms_series(acc, 0.0, "Wk")
