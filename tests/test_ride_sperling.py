"""Tests for maglev_jax.ride.sperling: Sperling weighting, Wz and the rating scale."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.ride import sperling


def b_z_hand(f):
    """B_z as the magnitude of a rational function of x = j f (a different code path):
    B_z = 0.588 |sqrt(1.911) x + 0.25 x^2| / |1 + 1.563 x + 0.277 x^2 + 0.0368 x^3|,
    whose squared real/imaginary parts reproduce docs/RIDE.md's formula."""
    x = 1j * np.asarray(f, dtype=float)
    num = np.polyval([0.25, math.sqrt(1.911), 0.0], x)
    den = np.polyval([0.0368, 0.277, 1.563, 1.0], x)
    return 0.588 * np.abs(num) / np.abs(den)


def test_weighting_matches_hand_evaluation():
    f = np.array([0.5, 1.0, 2.0, 4.0, 5.9, 10.0, 20.0, 30.0])
    np.testing.assert_allclose(sperling.weighting(f), b_z_hand(f), rtol=1e-12)
    # one value written out by hand: f = 4 Hz -> 0.588 sqrt(46.576 / 26.9696) = 0.77275
    num = 1.911 * 16 + 16.0
    den = (1 - 0.277 * 16) ** 2 + (1.563 * 4 - 0.0368 * 64) ** 2
    assert float(sperling.weighting(4.0)) == pytest.approx(0.588 * math.sqrt(num / den), rel=1e-12)
    np.testing.assert_allclose(sperling.weighting(f, "lateral"), 1.25 * b_z_hand(f), rtol=1e-12)
    assert float(sperling.weighting(0.0)) == 0.0


def test_constants_of_the_two_wz_forms():
    # docs/RIDE.md's 4.42 is (2e4)^0.15 = 4.41728 rounded: the two forms differ by 0.062 %.
    assert (2e4) ** 0.15 == pytest.approx(4.41728, rel=1e-5)
    assert 4.42 / (2e4) ** 0.15 - 1 == pytest.approx(6.16e-4, rel=1e-2)


@pytest.mark.parametrize(("axis", "f0", "amplitude"), [("vertical", 3.0, 0.5),
                                                       ("lateral", 1.2, 0.2)])  # fmt: skip
def test_wz_of_a_sinusoid(axis, f0, amplitude):
    a_rms = amplitude / math.sqrt(2)
    f = np.linspace(0.1, 30.0, 29901)  # step 0.001 Hz
    psd = np.where(np.abs(f - f0) <= 0.005, 1.0, 0.0)
    psd *= a_rms**2 / np.trapezoid(psd, f)  # mean square exactly a_rms^2 on this grid
    wz = float(sperling.wz(f, psd, axis))
    b0 = float(b_z_hand(f0)) * (1.25 if axis == "lateral" else 1.0)
    assert wz == pytest.approx((2e4 * b0**2 * a_rms**2) ** 0.15, rel=1e-4)
    assert wz == pytest.approx(4.42 * (b0 * a_rms) ** 0.3, rel=1e-3)
    assert abs(wz / (4.42 * (b0 * a_rms) ** 0.3) - 1) > 5e-4  # the 4.42 rounding is visible


def test_wz_grad_and_batching():
    f = jnp.linspace(0.2, 30.0, 300)
    base = 0.01 / (1.0 + (f / 5.0) ** 2)

    @jax.jit
    def wz_of_scale(s):
        return sperling.wz(f, s * base)

    s0 = 2.0
    # Wz is proportional to s^0.15, so dWz/ds = 0.15 Wz / s
    assert float(jax.grad(wz_of_scale)(s0)) == pytest.approx(
        0.15 * float(wz_of_scale(s0)) / s0, rel=1e-10
    )
    scales = jnp.array([0.5, 1.0, 3.0])
    batched = sperling.wz(f, scales[:, None] * base)
    vmapped = jax.vmap(wz_of_scale)(scales)
    loop = np.array([float(wz_of_scale(s)) for s in scales])
    np.testing.assert_allclose(batched, loop, rtol=1e-13)
    np.testing.assert_allclose(vmapped, loop, rtol=1e-13)


@pytest.mark.parametrize(
    ("wz", "label"),
    [(0.8, "very good"), (1.0, "very good"), (1.5, "good"), (2.0, "good"), (2.2, "fairly good"),
     (2.8, "satisfactory"), (3.2, "acceptable"), (3.9, "just fit to run"),
     (4.2, "not fit to run"), (5.0, "not fit to run")],
)  # fmt: skip
def test_rating_label(wz, label):
    assert sperling.rating_label(wz) == label


def test_bad_input():
    f = np.linspace(0.5, 20.0, 50)
    with pytest.raises(ValueError, match="axis"):
        sperling.weighting(f, "horizontal")
    with pytest.raises(ValueError, match="axis"):
        sperling.wz(f, np.ones(50), axis="z")
    with pytest.raises(ValueError, match="acc_psd_hz"):
        sperling.wz(f, np.ones(49))
    with pytest.raises(ValueError, match="f_hz"):
        sperling.weighting(-1.0)
    with pytest.raises(ValueError, match="wz"):
        sperling.rating_label(-1.0)
