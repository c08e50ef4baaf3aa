"""EMS electromagnet (EMS switch paper eqs. 3–11; docs/PAPERS.md §5): force, inductance, voltage
equation, linearisation signs, vertical/lateral split."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.control.ems import STANDARD_GRAVITY, magnet_mass_share
from maglev_jax.magnets import ems

P = ems.EMSMagnetParams.korea_urban()
MU0N2A = 4e-7 * math.pi * 396**2 * 0.038  # μ0 N² A of Table 4 [H·m]


def test_preset_values_and_force_law_closed_form():
    assert float(P.z0) == 0.008 and float(P.i0) == 24.0 and float(P.N) == 396.0
    # F = μ0N²A/4 (i/z)², L = μ0N²A/(2z): by hand from Table 4
    assert float(ems.force(P, 24.0, 0.008)) == pytest.approx(MU0N2A / 4 * (24 / 0.008) ** 2)
    assert float(ems.force(P, 24.0, 0.008)) == pytest.approx(16848.7, rel=1e-5)
    assert float(ems.inductance(P, 0.008)) == pytest.approx(MU0N2A / (2 * 0.008))
    # even in i, falls as 1/z²
    assert float(ems.force(P, -10.0, 0.01)) == pytest.approx(float(ems.force(P, 10.0, 0.01)))
    assert float(ems.force(P, 10.0, 0.02)) == pytest.approx(float(ems.force(P, 10.0, 0.01)) / 4)


def test_linearization_equals_jacfwd_and_printed_signs():
    lin = ems.linearization(P)
    dF_di, dF_dz = jax.jacfwd(lambda i, z: ems.force(P, i, z), argnums=(0, 1))(24.0, 0.008)
    assert float(lin["F0"]) == pytest.approx(float(ems.force(P, 24.0, 0.008)), rel=1e-13)
    assert float(lin["K_i"]) == pytest.approx(float(dF_di), rel=1e-13)
    assert float(lin["K_z"]) == pytest.approx(-float(dF_dz), rel=1e-13)  # gap growth lowers F
    assert float(lin["K_i"]) > 0 and float(lin["K_z"]) > 0
    assert float(lin["L0"]) == pytest.approx(float(ems.inductance(P, 0.008)), rel=1e-14)
    assert float(lin["v0"]) == pytest.approx(1.5 * 24.0)
    # closed forms of docs/PAPERS.md §5
    assert float(lin["K_i"]) == pytest.approx(MU0N2A * 24 / (2 * 0.008**2))
    assert float(lin["K_z"]) == pytest.approx(MU0N2A * 24**2 / (2 * 0.008**3))
    # motional coefficient of the voltage equation ∂ψ/∂z is −K_i; K_i² = L0 K_z
    dpsi_dz = jax.grad(lambda z: ems.flux_linkage(P, 24.0, z))(0.008)
    assert float(dpsi_dz) == pytest.approx(-float(lin["K_i"]), rel=1e-13)
    assert float(lin["K_i"]) ** 2 == pytest.approx(float(lin["L0"] * lin["K_z"]), rel=1e-13)
    # the first-order change is +K_i Δi − K_z Δz: the paper's bracket (−K_iΔi + K_zΔz) is its
    # negative (change of the force along increasing gap)
    di, dz = 0.01, 1e-6
    change = float(ems.force(P, 24.0 + di, 0.008 + dz) - lin["F0"])
    printed_bracket = float(-lin["K_i"] * di + lin["K_z"] * dz)
    assert change == pytest.approx(float(lin["K_i"] * di - lin["K_z"] * dz), rel=1e-3)
    assert change == pytest.approx(-printed_bracket, rel=1e-3)


def test_F0_against_the_weight_one_magnet_carries():
    lin = ems.linearization(P)
    F0 = float(lin["F0"])
    for per_bogie, ratio in ((4, 1.0751), (8, 1.99), (16, 3.46)):
        weight = magnet_mass_share(magnets_per_bogie=per_bogie) * STANDARD_GRAVITY
        print(f"{per_bogie} magnets/bogie: F0 = {F0:.0f} N, weight = {weight:.0f} N, "
              f"F0/weight = {F0 / weight:.3f}")  # fmt: skip
        assert F0 / weight == pytest.approx(ratio, rel=2e-3)
    # the equilibrium current for the 32-magnet reading, and nominal_current inverts force
    weight = magnet_mass_share() * STANDARD_GRAVITY
    i_eq = float(ems.nominal_current(P, weight))
    assert i_eq == pytest.approx(24.0 / math.sqrt(F0 / weight), rel=1e-12)
    assert i_eq == pytest.approx(23.147, abs=1e-3)
    assert float(ems.force(P, i_eq, P.z0)) == pytest.approx(weight, rel=1e-12)
    assert float(ems.nominal_current(P, 1e4, 0.01)) == pytest.approx(
        0.01 * math.sqrt(1e4 / (MU0N2A / 4)), rel=1e-12
    )


def test_current_rate_against_finite_differences_of_the_flux_equation():
    # along a smooth path i(t), z(t): v = R i + dψ/dt (ψ by finite differences) must make
    # current_rate return i'(t)
    def i_of(t):
        return 23.0 + 2.0 * np.sin(7.0 * t)

    def z_of(t):
        return 0.008 + 0.001 * np.cos(11.0 * t)

    h = 1e-6
    for t in (0.0, 0.1, 0.37):
        dpsi = (
            float(ems.flux_linkage(P, i_of(t + h), z_of(t + h)))
            - float(ems.flux_linkage(P, i_of(t - h), z_of(t - h)))
        ) / (2 * h)
        v = float(P.R) * i_of(t) + dpsi
        z_rate = (z_of(t + h) - z_of(t - h)) / (2 * h)
        di_dt = float(ems.current_rate(P, v, i_of(t), z_of(t), z_rate))
        assert di_dt == pytest.approx(14.0 * np.cos(7.0 * t), rel=1e-7, abs=1e-6)
    # static coil: di/dt = (v − R i)/L
    assert float(ems.current_rate(P, 40.0, 24.0, 0.008, 0.0)) == pytest.approx(
        (40.0 - 36.0) / float(ems.inductance(P, 0.008))
    )


@pytest.mark.parametrize("reading", ["coenergy", "printed"])
def test_split_limit_at_zero_lateral_offset(reading):
    p = ems.EMSMagnetParams.korea_urban(split_reading=reading)
    F_em, w = 1.6e4, float(p.w_m)
    for dz in (0.0, 0.004, 0.008, 0.02):
        F_z, F_lat = ems.split(p, F_em, dz, 0.0)
        assert float(F_z) == pytest.approx(F_em * (1 + 2 * dz / (math.pi * w)), rel=1e-14)
        assert float(F_lat) == 0.0


def test_split_printed_reading_is_the_printed_formula():
    p = ems.EMSMagnetParams.korea_urban(split_reading="printed")
    F_em, w = 1.6e4, float(p.w_m)
    for dz, dy in ((0.008, 0.003), (0.008, -0.003), (0.005, 0.02), (0.01, -1e-5)):
        F_z, F_lat = ems.split(p, F_em, dz, dy)
        k = 2 / (math.pi * w)
        assert float(F_z) == pytest.approx(
            F_em * (1 + k * dz + k * dy * math.atan(dz / dy)), rel=1e-13
        )
        assert float(F_lat) == pytest.approx(F_em * (-k * dz * math.atan(dy / dz)), rel=1e-13)


def test_split_coenergy_reading_is_conservative_and_physical():
    p = ems.EMSMagnetParams.korea_urban()
    w = float(p.w_m)

    def forces(i, z, y):
        return ems.split(p, ems.force(p, i, z), z, y)

    # curl-free at constant current: ∂F_lat/∂z = −∂F_z/∂y (F_z attracts, i.e. acts along −z)
    dFlat_dz = jax.grad(lambda z, y: forces(24.0, z, y)[1], argnums=0)
    dFz_dy = jax.grad(lambda z, y: forces(24.0, z, y)[0], argnums=1)
    for z, y in ((0.008, 0.002), (0.006, -0.01), (0.012, 0.0005)):
        assert float(dFlat_dz(z, y)) == pytest.approx(-float(dFz_dy(z, y)), rel=1e-10)
    # the printed reading is not (its |Δy|/w_m term breaks the symmetry)
    pp = ems.EMSMagnetParams.korea_urban(split_reading="printed")
    z, y = 0.008, 0.002
    a = jax.grad(lambda z: ems.split(pp, ems.force(pp, 24.0, z), z, y)[1])(z)
    b = jax.grad(lambda y: ems.split(pp, ems.force(pp, 24.0, z), z, y)[0])(y)
    assert abs(float(a) + float(b)) > 0.1 * abs(float(b))
    # vertical force falls with lateral offset; at zero gap it is the overlap fraction
    F_em = 1.6e4
    Fz = [float(ems.split(p, F_em, 0.008, y)[0]) for y in (0.0, 0.002, 0.005, 0.01)]
    assert all(np.diff(Fz) < 0)
    assert float(ems.split(p, F_em, 0.0, 0.006)[0]) == pytest.approx(F_em * (1 - 0.006 / w))
    # lateral force restoring, stiffness 2 F_em/(π w_m) at small offset, saturating at F_em z/w
    assert float(ems.split(p, F_em, 0.008, 1e-7)[1]) == pytest.approx(
        -F_em * 2 / (math.pi * w) * 1e-7, rel=1e-9
    )
    assert float(ems.split(p, F_em, 0.008, 10.0)[1]) == pytest.approx(-F_em * 0.008 / w, rel=1e-3)


@pytest.mark.parametrize("reading", ["coenergy", "printed"])
def test_split_gradients_finite_at_zero_offset_and_zero_gap(reading):
    p = ems.EMSMagnetParams.korea_urban(split_reading=reading)
    F_em, w = 1.6e4, float(p.w_m)
    jac = jax.jacfwd(lambda v: jnp.stack(ems.split(p, v[0], v[1], v[2])))
    jac_rev = jax.jacrev(lambda v: jnp.stack(ems.split(p, v[0], v[1], v[2])))
    for dz, dy in ((0.008, 0.0), (0.0, 0.0), (0.0, 0.003), (0.0, -0.003), (1e-12, 1e-12)):
        v = jnp.array([F_em, dz, dy])
        for J in (jac(v), jac_rev(v)):
            assert np.all(np.isfinite(np.asarray(J))), (dz, dy, J)
        F_z, F_lat = ems.split(p, F_em, dz, dy)
        assert np.isfinite(float(F_z)) and np.isfinite(float(F_lat))
    # at Δy = 0 (Δz > 0): lateral stiffness −2F_em/(π w_m) from both sides (smooth)
    J = jac(jnp.array([F_em, 0.008, 0.0]))
    assert float(J[1, 2]) == pytest.approx(-2 * F_em / (math.pi * w), rel=1e-12)
    h = 1e-7
    for sgn in (1.0, -1.0):
        F1, F0 = ems.split(p, F_em, 0.008, sgn * h)[1], ems.split(p, F_em, 0.008, 0.0)[1]
        assert float(F1 - F0) / (sgn * h) == pytest.approx(float(J[1, 2]), rel=1e-4)
    if reading == "coenergy":
        assert float(J[0, 2]) == 0.0  # F_z even and smooth in Δy
        fd = [
            (float(ems.split(p, F_em, 0.008, s * h)[0]) - float(ems.split(p, F_em, 0.008, 0.0)[0]))
            / (s * h)
            for s in (1.0, -1.0)
        ]
        assert fd[0] == pytest.approx(fd[1], abs=1e-3 * F_em / w)
        # gradient continuity as Δz → 0 along Δy ≠ 0
        g0 = jac(jnp.array([F_em, 0.0, 0.003]))
        g1 = jac(jnp.array([F_em, 1e-9, 0.003]))
        np.testing.assert_allclose(np.asarray(g0), np.asarray(g1), rtol=1e-5, atol=1e-6 * F_em)


def test_traced_gaps_are_not_checked_and_vmap_matches_loop():
    f = jax.jit(lambda i, z: ems.force(P, i, z))
    zs = jnp.array([0.006, 0.008, 0.012])
    np.testing.assert_allclose(
        jax.vmap(f, in_axes=(None, 0))(24.0, zs),
        [float(ems.force(P, 24.0, float(z))) for z in zs],
        rtol=1e-14,
    )
    # deliberately unguarded when traced (docs/errors.md): the law runs at every solver step, a
    # rejected trial step may visit a closed gap, and a NaN there would poison reverse-mode
    # gradients through diffrax; so a traced closed gap gives the |z| force, finite
    assert float(f(24.0, -0.008)) > 0
    dF = float(jax.grad(lambda z: ems.force(P, 24.0, z))(0.008))
    np.testing.assert_allclose(dF, -2 * float(ems.force(P, 24.0, 0.008)) / 0.008, rtol=1e-12)


def test_linearization_refuses_a_traced_closed_operating_gap_at_run_time():
    lin = jax.jit(lambda z0: ems.linearization(P, 24.0, z0)["K_z"])
    np.testing.assert_allclose(float(lin(0.008)), float(ems.linearization(P)["K_z"]), rtol=1e-14)
    with pytest.raises(Exception, match="z0 must be finite and > 0"):
        lin(-0.008)
    with pytest.raises(Exception, match="i0 must be finite and > 0"):
        jax.jit(lambda i0: ems.linearization(P, i0, 0.008)["K_i"])(-24.0)


def test_bad_inputs_raise_naming_the_argument():
    with pytest.raises(ValueError, match=r"\bz\b"):
        ems.force(P, 24.0, 0.0)
    with pytest.raises(ValueError, match=r"\bz\b"):
        ems.force(P, 24.0, -0.008)
    with pytest.raises(ValueError, match=r"\bz\b"):
        ems.inductance(P, jnp.array([0.008, -1e-3]))
    with pytest.raises(ValueError, match=r"\bz\b"):
        ems.current_rate(P, 1.0, 24.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"\bz\b"):
        ems.force(P, 24.0, float("nan"))
    with pytest.raises(ValueError, match=r"\bi\b"):
        ems.force(P, float("inf"), 0.008)
    with pytest.raises(ValueError, match="dz"):
        ems.split(P, 1e4, -1e-3, 0.0)
    with pytest.raises(ValueError, match="dy"):
        ems.split(P, 1e4, 8e-3, float("nan"))
    with pytest.raises(ValueError, match="load"):
        ems.nominal_current(P, -1.0)
    with pytest.raises(ValueError, match="z0"):
        ems.linearization(P, 24.0, 0.0)
    for field, value in (("N", 0.0), ("A", -0.038), ("mu0", float("nan")), ("z0", 0.0),
                         ("w_m", 0.0), ("R", -1.0), ("i0", 0.0)):  # fmt: skip
        with pytest.raises(ValueError, match=field):
            ems.EMSMagnetParams.korea_urban(**{field: value})
    with pytest.raises(ValueError, match="split_reading"):
        ems.EMSMagnetParams.korea_urban(split_reading="exact")
    ems.EMSMagnetParams.korea_urban(R=0.0)  # a superconducting coil is allowed
