"""GA dual-Halbach EDS force law and LSM fits against independent references and invariants."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.optimize import brentq

from maglev_jax.magnets import halbach as hb

P = hb.HalbachParams.ga_urban_maglev()
WEIGHT = 16_500.0 * 9.81  # full GA vehicle [N]
HALBACH_LOAD = 0.6 * WEIGHT  # the arrays' share at cruise (the LSM carries 40 %)
GAPS = np.array([0.0, 0.005, 0.015, 0.025, 0.035, 0.05])
SPEEDS = np.array([0.5, 3.0, 5.0, 9.0, 20.0, 44.4])


def ref_forces(gap, v, *, B02=0.591, printed_drag=False):
    """Numpy transcription of GA eqs. 9-10 as printed (with 1/(1+(vt/v)^2), so v != 0 only),
    written from the paper's constants, with the paper's y' = h - gap_paper and
    gap_paper = gap + d_tr (face to track mid-plane)."""
    a, A, f, c, d, h, lam, L, R, B01 = (
        0.25,
        2.19,
        0.5,
        0.02,
        0.010,
        0.035,
        0.4,
        0.24e-6,
        1.92e-5,
        0.689,
    )
    k = 2 * np.pi / lam
    vt = lam / (2 * np.pi * (L / R))
    y = h - (gap + d)
    pre = a * A * f * np.exp(-2 * k * h) / (L * c * (2 * k) ** 3 * d**2)
    x = vt / v
    F_lift = (
        pre
        * (np.exp(2 * k * d) - 1) ** 2
        * (B01**2 * np.exp(2 * k * (y - d)) - B02**2 * np.exp(-2 * k * (y + d)))
        / (1 + x**2)
    )
    thick = np.exp(-2 * k * d) - 1 if printed_drag else np.exp(2 * k * d) - 1
    F_drag = (
        pre
        * thick**2
        * (B01 * np.exp(k * (y - d)) - B02 * np.exp(-k * (y + d))) ** 2
        * x
        / (1 + x**2)
    )
    return F_lift, F_drag


# ------------------------------------------------------------------------------ constants


def test_preset_constants_and_transition_speed():
    assert float(P.k) == pytest.approx(15.708, abs=1e-3)
    assert float(P.tau) == pytest.approx(0.0125, rel=1e-12)
    assert float(P.v_t) == pytest.approx(5.093, abs=1e-3)  # tau = L/R, not the printed 5.305
    assert float(P.centred_gap) == pytest.approx(0.025)
    assert float(P.gap_max) == pytest.approx(0.050)
    # the paper's printed v_t = 5.305 m/s is tau = 0.012 s
    assert float(hb.HalbachParams.ga_urban_maglev(R=2.0e-5).v_t) == pytest.approx(5.305, abs=1e-3)


def test_forces_equal_independent_transcription_of_the_paper():
    g, v = np.meshgrid(GAPS, SPEEDS, indexing="ij")
    for printed in (False, True):
        p = hb.HalbachParams.ga_urban_maglev(drag_reading="printed" if printed else "circuit")
        F_lift, F_drag = ref_forces(g, v, printed_drag=printed)
        np.testing.assert_allclose(hb.lift(p, g, v), F_lift, rtol=1e-12)
        np.testing.assert_allclose(hb.drag(p, g, v), F_drag, rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------------------------ speed law


def test_no_lift_at_rest_and_smooth_gradients_at_zero_speed():
    g = jnp.asarray(GAPS)
    assert np.all(np.asarray(hb.lift(P, g, 0.0)) == 0.0)
    assert np.all(np.asarray(hb.drag(P, g, 0.0)) == 0.0)
    # lift -> 0 like v^2: lift(v)/v^2 -> lift(v -> inf)/v_t^2
    lift_inf = ref_forces(GAPS, 1e12)[0]
    for v in (1e-2, 1e-4):
        np.testing.assert_allclose(hb.lift(P, g, v) / v**2, lift_inf / float(P.v_t) ** 2, rtol=1e-3)
    for gap in (0.01, 0.025):
        dl_dgap, dl_dv = jax.grad(hb.lift, argnums=(1, 2))(P, gap, 0.0)
        dd_dgap, dd_dv = jax.grad(hb.drag, argnums=(1, 2))(P, gap, 0.0)
        assert float(dl_dgap) == 0.0 and float(dl_dv) == 0.0 and float(dd_dgap) == 0.0
        # drag ~ F_inf * v / v_t near rest: slope F_inf / v_t, finite and nonzero
        drag_slope = ref_forces(gap, 1e-9)[1] / 1e-9
        assert float(dd_dv) == pytest.approx(drag_slope, rel=1e-6)
        d2 = jax.grad(jax.grad(hb.lift, argnums=2), argnums=2)(P, gap, 0.0)
        assert np.isfinite(float(d2)) and float(d2) > 0


@pytest.mark.parametrize("gap", [0.0, 0.012, 0.025, 0.045])
def test_drag_peaks_at_transition_speed(gap):
    vt = float(P.v_t)
    slope = jax.grad(hb.drag, argnums=2)(P, gap, vt)
    assert abs(float(slope)) < 1e-12 * float(hb.drag(P, gap, vt))
    v = np.linspace(0.0, 30.0, 30_001)  # 1 mm/s spacing
    assert v[int(np.argmax(np.asarray(hb.drag(P, gap, v))))] == pytest.approx(vt, abs=1e-3)


def test_lift_over_drag_is_inductrack_v_over_vt_for_a_single_array():
    single = hb.HalbachParams.ga_urban_maglev(B02=0.0)
    g, v = np.meshgrid(GAPS, SPEEDS, indexing="ij")
    ratio = hb.lift(single, g, v) / hb.drag(single, g, v)
    np.testing.assert_allclose(ratio, v / float(P.v_t), rtol=1e-12)


def test_lift_over_drag_of_the_dual_array_is_v_over_vt_times_the_flux_ratio():
    g, v = np.meshgrid(np.array([0.0, 0.01, 0.02, 0.025, 0.04]), SPEEDS, indexing="ij")
    k, y = float(P.k), 0.025 - g
    upper, lower = 0.689 * np.exp(k * y), 0.591 * np.exp(-k * y)
    geometric = (upper + lower) / (upper - lower)
    expected = v / float(P.v_t) * geometric
    np.testing.assert_allclose(hb.lift(P, g, v) / hb.drag(P, g, v), expected, rtol=1e-12)
    printed = hb.HalbachParams.ga_urban_maglev(drag_reading="printed")
    np.testing.assert_allclose(
        hb.lift(printed, g, v) / hb.drag(printed, g, v),
        expected * np.exp(4 * k * 0.010),
        rtol=1e-12,
    )


def test_negative_speed_lift_even_drag_odd():
    g, v = np.meshgrid(GAPS, SPEEDS, indexing="ij")
    np.testing.assert_array_equal(hb.lift(P, g, -v), hb.lift(P, g, v))
    np.testing.assert_array_equal(hb.drag(P, g, -v), -hb.drag(P, g, v))
    assert np.all(np.asarray(hb.drag(P, g, v)) > 0)  # positive (rearward) when moving forward


# ------------------------------------------------------------------------------ gap law


def test_lift_falls_monotonically_with_gap_and_vanishes_at_null_flux():
    gaps = np.linspace(0.0, 0.05, 2001)
    for v in (0.3, 5.0, 9.0, 20.0, -20.0):
        F = np.asarray(hb.lift(P, gaps, v))
        assert np.all(np.diff(F) < 0)
    null_gap = 0.025 - np.log(0.591 / 0.689) / (2 * float(P.k))
    assert float(hb.lift(P, null_gap, 20.0)) == pytest.approx(0.0, abs=1e-6)
    assert float(hb.drag(P, null_gap, 20.0)) == pytest.approx(0.0, abs=1e-12)
    assert float(hb.lift(P, 0.04, 20.0)) < 0  # beyond the null the lower array wins


def test_autodiff_matches_finite_differences():
    eps_g, eps_v = 1e-7, 1e-5
    for fn in (hb.lift, hb.drag):
        for gap, v in [(0.005, 3.0), (0.022, 9.0), (0.031, 20.0), (0.045, -12.0)]:
            dg, dv = jax.grad(fn, argnums=(1, 2))(P, gap, v)
            fd_g = (fn(P, gap + eps_g, v) - fn(P, gap - eps_g, v)) / (2 * eps_g)
            fd_v = (fn(P, gap, v + eps_v) - fn(P, gap, v - eps_v)) / (2 * eps_v)
            np.testing.assert_allclose(dg, fd_g, rtol=1e-6)
            np.testing.assert_allclose(dv, fd_v, rtol=1e-6)
            # and w.r.t. a parameter (R sets v_t)
            dR = jax.grad(
                lambda R, fn=fn, gap=gap, v=v: fn(eqx.tree_at(lambda q: q.R, P, R), gap, v)
            )(P.R)
            h = 1e-6 * float(P.R)
            fd_R = (
                fn(hb.HalbachParams.ga_urban_maglev(R=float(P.R) + h), gap, v)
                - fn(hb.HalbachParams.ga_urban_maglev(R=float(P.R) - h), gap, v)
            ) / (2 * h)
            np.testing.assert_allclose(dR, fd_R, rtol=1e-6)


# ------------------------------------------------------------------------------ equilibrium


@pytest.mark.parametrize("v, expected_mm", [(9.0, 21.75), (20.0, 23.30)])
def test_equilibrium_gap_at_cruise(v, expected_mm):
    gap = float(hb.equilibrium_gap(P, v, HALBACH_LOAD))
    # documented band: within 3.5 mm of the nominal 25 mm (whole-vehicle A_fp reading)
    assert abs(gap - 0.025) < 3.5e-3
    assert gap * 1e3 == pytest.approx(expected_mm, abs=0.01)
    # independent: bracketing root of the numpy transcription
    ref = brentq(lambda g: ref_forces(g, v)[0] - HALBACH_LOAD, 0.0, 0.05, xtol=1e-15)
    assert gap == pytest.approx(ref, abs=1e-12)
    assert float(hb.lift(P, gap, v)) == pytest.approx(HALBACH_LOAD, rel=1e-12)


def test_equilibrium_gap_inverts_lift_everywhere_including_negative_loads():
    v = jnp.asarray([-20.0, 1.0, 5.0, 9.0, 44.0])[:, None]
    gaps = jnp.asarray([0.0, 0.01, 0.025, 0.0299, 0.035, 0.05])[None, :]
    loads = hb.lift(P, gaps, v)
    back = hb.equilibrium_gap(P, v, loads)
    np.testing.assert_allclose(back, np.broadcast_to(gaps, back.shape), atol=1e-12)
    np.testing.assert_allclose(
        hb.lift(P, jnp.clip(back, 0.0, 0.05), v), loads, rtol=1e-10, atol=1e-6
    )


def test_equilibrium_gap_gradients_follow_implicit_function_theorem():
    v, load = 9.0, HALBACH_LOAD
    gap = hb.equilibrium_gap(P, v, load)
    dgap_dv, dgap_dload = jax.grad(hb.equilibrium_gap, argnums=(1, 2))(P, v, load)
    dl_dgap, dl_dv = jax.grad(hb.lift, argnums=(1, 2))(P, gap, v)
    np.testing.assert_allclose(dgap_dload, 1.0 / dl_dgap, rtol=1e-10)
    np.testing.assert_allclose(dgap_dv, -dl_dv / dl_dgap, rtol=1e-10)
    assert float(dgap_dv) > 0  # faster -> more lift -> rides higher (larger gap)


def test_equilibrium_gap_reports_infeasible_loads():
    with pytest.raises(ValueError, match="load"):
        hb.equilibrium_gap(P, 9.0, 1.01 * float(hb.lift(P, 0.0, 9.0)))
    with pytest.raises(ValueError, match="load"):
        hb.equilibrium_gap(P, 9.0, 1.01 * float(hb.lift(P, 0.05, 9.0)))  # below the min (< 0)
    with pytest.raises(ValueError, match="v must be nonzero"):
        hb.equilibrium_gap(P, 0.0, HALBACH_LOAD)
    # traced: no exception; the gap leaves the valid range (< 0: stays on the wheels), NaN at rest
    too_heavy = jax.jit(hb.equilibrium_gap)(P, 2.0, 3 * HALBACH_LOAD)
    assert float(too_heavy) < 0
    assert np.isnan(float(jax.jit(hb.equilibrium_gap)(P, 0.0, HALBACH_LOAD)))


# ------------------------------------------------------------------------------ LSM fits


def test_lsm_fits_equal_the_printed_polynomials():
    z = np.linspace(-hb.LSM_Z_MAX, hb.LSM_Z_MAX, 401)
    lateral = Polynomial([0.0, 1.53e6, 0.0, -8.89e8, 0.0, 1.412e11])
    lsm_lift = Polynomial([0.0, 0.0, -4.87e7, 0.0, 1.087e10])
    np.testing.assert_allclose(hb.lsm_lateral(z), lateral(z), rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(hb.lsm_lift(z), lsm_lift(z), rtol=1e-12, atol=1e-8)
    # the range limits are the extrema of the fits
    lift_ext = lsm_lift.deriv().roots()
    assert hb.LSM_Z_MAX == pytest.approx(np.max(lift_ext.real), rel=1e-12)
    lat_ext = np.sort(np.abs(lateral.deriv().roots().real))
    assert hb.LSM_Z_PEAK_LATERAL == pytest.approx(lat_ext[0], rel=1e-10)
    # restoring guidance inside the range, lift loss never a gain
    inside = z[z != 0]
    assert np.all(np.sign(np.asarray(hb.lsm_lateral(inside))) == np.sign(inside))
    assert np.all(np.asarray(hb.lsm_lift(z)) <= 0)


@pytest.mark.parametrize("z", [0.048, -0.06, np.nan, [0.0, 0.05]])
def test_lsm_fits_reject_offsets_outside_the_fit_range(z):
    with pytest.raises(ValueError, match="z must lie"):
        hb.lsm_lateral(z)
    with pytest.raises(ValueError, match="z must lie"):
        hb.lsm_lift(z)


# ------------------------------------------------------------------------------ validation


@pytest.mark.parametrize("gap", [-1e-4, 0.0501, np.nan, [0.01, 0.06]])
def test_gap_out_of_range_raises(gap):
    with pytest.raises(ValueError, match=r"gap .*\[0, 2\(h - d_tr\)\]"):
        hb.lift(P, gap, 10.0)
    with pytest.raises(ValueError, match="gap"):
        hb.drag(P, gap, 10.0)


def test_non_finite_speed_raises():
    with pytest.raises(ValueError, match="v must be finite"):
        hb.lift(P, 0.02, np.inf)
    with pytest.raises(ValueError, match="v must be finite"):
        hb.drag(P, 0.02, np.nan)


@pytest.mark.parametrize(
    "override, name",
    [
        ({"L": -0.24e-6}, "L"),
        ({"R": 0.0}, "R"),
        ({"d_tr": -0.01}, "d_tr"),
        ({"B01": np.nan}, "B01"),
        ({"B02": -0.1}, "B02"),
        ({"f": 1.5}, "f"),
        ({"h": 0.01}, "h"),
        ({"A_fp": 0.0}, "A_fp"),
        ({"drag_reading": "garbled"}, "drag_reading"),
    ],
)
def test_bad_parameters_raise_naming_the_field(override, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        hb.HalbachParams.ga_urban_maglev(**override)


# ------------------------------------------------------------------------------ transforms


def test_jit_and_vmap_match_eager_and_loops():
    gaps = jnp.linspace(0.002, 0.048, 7)
    speeds = jnp.asarray([-3.0, 0.0, 5.0, 9.0, 20.0])
    for fn in (hb.lift, hb.drag):
        eager = np.asarray(fn(P, gaps[:, None], speeds[None, :]))
        jitted = jax.jit(fn)(P, gaps[:, None], speeds[None, :])
        np.testing.assert_allclose(jitted, eager, rtol=1e-14)
        vm = jax.vmap(jax.vmap(fn, in_axes=(None, None, 0)), in_axes=(None, 0, None))(
            P, gaps, speeds
        )
        loop = np.array([[float(fn(P, float(g), float(v))) for v in speeds] for g in gaps])
        np.testing.assert_allclose(vm, loop, rtol=1e-14)
    # batched parameters: vmap over a stacked footprint area (forces are linear in A_fp)
    areas = jnp.asarray([1.0, 2.19, 8.76])
    F = jax.vmap(lambda A: hb.lift(hb.HalbachParams.ga_urban_maglev(A_fp=A), 0.02, 9.0))(areas)
    np.testing.assert_allclose(F, areas / 2.19 * float(hb.lift(P, 0.02, 9.0)), rtol=1e-13)
    gaps_eq = jax.jit(jax.vmap(hb.equilibrium_gap, in_axes=(None, 0, None)))(
        P, jnp.asarray([9.0, 20.0]), HALBACH_LOAD
    )
    np.testing.assert_allclose(
        gaps_eq, [float(hb.equilibrium_gap(P, v, HALBACH_LOAD)) for v in (9.0, 20.0)], rtol=1e-13
    )
    z = jnp.linspace(-0.04, 0.04, 9)
    np.testing.assert_allclose(jax.vmap(hb.lsm_lateral)(z), jax.jit(hb.lsm_lateral)(z), rtol=1e-14)
