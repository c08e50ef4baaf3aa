"""GA Urban Maglev surge-heave take-off: Hurwitz polynomial against the eigenvalues and a
closed form (with the LSM attraction's negative stiffness), stability on both sides of the
boundary by simulation, lift-off (against the quasi-static lift-off speed, and the constant-LSM
model against an independent re-implementation of the earlier model), oscillation growth and
decay, the work-energy balance, and bad input."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from maglev_jax import drives
from maglev_jax.constants import STANDARD_GRAVITY
from maglev_jax.control.propulsion import commanded_motion
from maglev_jax.guideway.contact import wheel_force
from maglev_jax.magnets import halbach
from maglev_jax.models import eds_takeoff as et
from maglev_jax.simulate import simulate

P = et.Params.ga_urban_maglev()
M_FULL = 16500.0  # kg, GA §2
W_FULL = M_FULL * STANDARD_GRAVITY
KAPPA = 4 * math.pi / 0.4  # 1/m: 2k for the GA wavelength (GA §2's law, docs/PAPERS.md §1c)


def _lsm_gap_law(gap):
    """The LSM attraction written out independently: 40 % of the full weight at 25 mm, growing
    as e^{κ(gap − 25 mm)}."""
    return 0.4 * W_FULL * math.exp(KAPPA * (gap - 0.025))


def test_preset_wheel_gap_is_the_lsm_rest_gap():
    """GA §2: the LSM carries 20 % of the weight at rest, 40 % at 25 mm: with the e^{κ gap} law
    the wheels touch at 25 mm − ln 2/κ (2.94 mm); the constant law keeps the earlier 5 mm."""
    assert float(P.mass) == M_FULL
    want = 0.025 - math.log(2.0) / KAPPA
    assert abs(want - 2.94e-3) < 5e-6
    np.testing.assert_allclose(float(P.wheel_gap), want, rtol=1e-12)
    np.testing.assert_allclose(float(halbach.lsm_attraction(P.lsm, P.wheel_gap)), 0.2 * W_FULL,
                               rtol=1e-12)  # fmt: skip
    pc = et.Params.ga_urban_maglev(lsm=halbach.LSMLift.ga_urban_maglev("constant"))
    assert float(pc.wheel_gap) == 5e-3
    assert float(et.Params.ga_urban_maglev(wheel_gap=4e-3).wheel_gap) == 4e-3


@pytest.mark.parametrize("v0", [6.0, 9.0, 15.0])
@pytest.mark.parametrize("b", [0.0, 800.0, 2e4])
def test_hurwitz_roots_equal_eigenvalues_and_closed_form(v0, b):
    h = et.hurwitz(P, v0, b)
    eig = np.sort_complex(np.asarray(h["eigenvalues"]))
    np.testing.assert_allclose(np.sort_complex(np.asarray(h["roots"])), eig, rtol=1e-8, atol=1e-8)
    # the cubic from partial derivatives by central finite differences (independent of jacfwd)
    gap = float(h["gap"])
    m, M = P.magnets, float(P.mass)
    d = 1e-6
    D = lambda g, v: float(halbach.drag(m, g, v))  # noqa: E731
    L = lambda g, v: float(halbach.lift(m, g, v)) + _lsm_gap_law(g)  # noqa: E731
    D_v, D_g = (
        (D(gap, v0 + d) - D(gap, v0 - d)) / (2 * d),
        (D(gap + d, v0) - D(gap - d, v0)) / (2 * d),
    )
    L_v, L_g = (
        (L(gap, v0 + d) - L(gap, v0 - d)) / (2 * d),
        (L(gap + d, v0) - L(gap - d, v0)) / (2 * d),
    )
    want = [1.0, (D_v + b) / M, -L_g / M, ((D_v + b) * (-L_g) + D_g * L_v) / M**2]
    np.testing.assert_allclose(h["coeffs"], want, rtol=1e-5)
    assert bool(h["stable"]) == bool(np.all(eig.real < 0))
    # the heave stiffness in the cubic is the Halbach one less the LSM's κ·F_LSM
    k_halbach = -(L(gap + d, v0) - L(gap - d, v0)) / (2 * d) + KAPPA * _lsm_gap_law(gap)
    hb_lift = lambda g: float(halbach.lift(m, g, v0))  # noqa: E731
    np.testing.assert_allclose(-(hb_lift(gap + d) - hb_lift(gap - d)) / (2 * d), k_halbach,
                               rtol=1e-5)  # fmt: skip
    np.testing.assert_allclose(float(h["coeffs"][2]) * M, k_halbach - KAPPA * _lsm_gap_law(gap),
                               rtol=1e-5)  # fmt: skip
    # the equilibrium: Halbach lift + LSM attraction carry the weight
    np.testing.assert_allclose(L(gap, v0), W_FULL, rtol=1e-10)


def _growth_rate(v0, b, t1=120.0):
    """Fit of log |v − v0| envelope growth of the nonlinear reduced model from a small kick."""
    gap0 = float(et.levitated_gap(P, v0))
    f = et.cruise_vector_field(P, v0, b, gap0)
    y0 = jnp.array([v0 + 0.01, gap0 - float(P.magnets.centred_gap), 0.0])
    tr = simulate(f, y0, t1, n_save=4001, rtol=1e-9, atol=1e-12)
    t, dv = np.asarray(tr.ts), np.abs(np.asarray(tr.ys)[:, 0] - v0)
    first, last = dv[t < 20].max(), dv[t > t1 - 20].max()
    return np.log(last / first) / (t1 - 20.0)


def test_stability_boundary_confirmed_by_simulation():
    """Constant thrust is unstable at 9 m/s (drag falls with speed); the exact boundary b_crit
    (stricter than eq. 20's partial form) separates growth from decay in the nonlinear model."""
    crit = et.critical_damping(P, 9.0)
    b_crit = float(crit["b_critical"])
    assert float(crit["dD_dv"]) < 0 and b_crit > float(crit["b_eq20_partial"]) > 0
    for b, stable in ((0.0, False), (0.5 * b_crit, False), (2.0 * b_crit, True), (2e4, True)):
        h = et.hurwitz(P, 9.0, b)
        assert bool(h["stable"]) is stable
        rate = _growth_rate(9.0, b)
        predicted = float(np.max(np.real(h["eigenvalues"])))
        assert bool(rate > 0) == (not stable), (b, rate, predicted)
        if b == 0.0:
            assert 0.5 * predicted < rate < 1.5 * predicted
    # the closed-form boundary is where the Hurwitz test flips, at low and high speed (below v_t
    # too: the drag still falls along the levitated equilibrium, as the gap opens with speed)
    for v0 in (3.0, 6.0, 20.0):
        bc = float(et.critical_damping(P, v0)["b_critical"])
        assert not bool(et.hurwitz(P, v0, 0.95 * bc)["stable"])
        assert bool(et.hurwitz(P, v0, 1.05 * bc)["stable"])
    # the minors on a batched grid agree with the per-point call
    vs, bs = jnp.meshgrid(jnp.array([6.0, 9.0]), jnp.array([0.0, 5e3]), indexing="ij")
    st = jax.vmap(lambda v, b: et.hurwitz(P, v, b)["stable"])(vs.ravel(), bs.ravel())
    pairs = zip(vs.ravel(), bs.ravel(), strict=True)
    assert [bool(s) for s in st] == [
        bool(et.hurwitz(P, float(v), float(b))["stable"]) for v, b in pairs
    ]


@pytest.fixture(scope="module")
def runs():
    return {b: et.run(et.Params.ga_urban_maglev(b=b), drives.TakeOff(), t1=16.0, n_save=3201)
            for b in (0.0, 2e4)}  # fmt: skip


def test_takeoff_lifts_off_and_b_decides_oscillation(runs):
    t_lo = float(et.liftoff_time(P, t1=8.0))
    assert 2.0 < t_lo < 3.5  # paper: about 2.9 s (our wheel clearance 2.94 mm, module docs)
    amp = {}
    for b, tr in runs.items():
        assert bool(tr.ok)
        t, v = np.asarray(tr.ts), np.asarray(tr.outputs["vx"])
        amp[b] = [np.ptp(v[(t >= lo) & (t < lo + 3)]) for lo in (10.0, 13.0)]
    assert amp[0.0][1] >= amp[0.0][0] > 0.5  # persists / grows without motor damping
    assert amp[2e4][1] < 0.3 * amp[2e4][0] and amp[2e4][1] < 0.05  # decays with b = 20 000
    z = np.asarray(runs[2e4].outputs["gap"])
    np.testing.assert_allclose(z[-1], float(et.levitated_gap(P, 9.0)), atol=2e-4)


def test_work_energy_balance(runs):
    for b, tr in runs.items():
        e = et.energy_balance(tr, et.Params.ga_urban_maglev(b=b))
        assert e["residual_rel"] < 1e-2
        assert e["dissipated_drag"] > 0 and e["work_thrust"] > e["delta_kinetic"] > 0
        # the LSM attraction is conservative: its work is the fall of F_n e^{κ(g − g_n)}/κ
        o = tr.outputs
        g0, g1 = float(o["gap"][0]), float(o["gap"][-1])
        exact = (_lsm_gap_law(g1) - _lsm_gap_law(g0)) / KAPPA
        assert abs(exact) > 100.0  # J: the vehicle rises, the LSM does work on it
        np.testing.assert_allclose(e["work_lsm"], exact, rtol=1e-2)
        np.testing.assert_allclose(e["work_lsm_exact"], exact, rtol=1e-9)


def test_gradients_through_wheel_contact_are_finite_and_match_fd():
    def x_end(k_wheel):
        p = et.Params.ga_urban_maglev(k_wheel=k_wheel)
        return et.run(p, drives.TakeOff(), t1=3.5, n_save=2).ys[-1, 2]

    g = float(jax.grad(x_end)(1e8))
    fd = (float(x_end(1.01e8)) - float(x_end(0.99e8))) / 2e6
    assert np.isfinite(g)
    np.testing.assert_allclose(g, fd, rtol=2e-2, atol=1e-14)


def test_bad_input_and_reported_failure():
    with pytest.raises(ValueError, match="v_cruise"):
        drives.TakeOff(v_cruise=-9.0)
    with pytest.raises(ValueError, match="wheel_gap"):
        et.Params.ga_urban_maglev(wheel_gap=0.08)
    with pytest.raises(ValueError, match="decay"):
        et.Params.ga_urban_maglev(lsm=halbach.LSMLift.ga_urban_maglev(decay=-1.0))
    with pytest.raises(ValueError, match="drop"):
        et.initial_state(P, drives.TakeOff(), drop=-1.0)
    with pytest.raises(TypeError, match="args"):
        et.vector_field(0.0, jnp.zeros(4), P)  # a bare Params is no longer the args
    with pytest.raises(ValueError, match="weight must lie"):
        et.levitated_gap(P, 0.5)  # too slow to levitate
    tr = et.run(P, drives.TakeOff(), t1=5.0, n_save=11, max_steps=20, throw=False)
    assert not bool(tr.ok)
    assert not np.any(np.isnan(np.asarray(tr.ys)))


def test_takeoff_drive_is_the_ga_command():
    """The drive the vector field sees is GA eq. 21's command (control.propulsion), bit for
    bit, at times before, at and after the kink; its kink is the one jump time."""
    t = jnp.asarray([-1.0, 0.0, 0.3, 4.5, 9.0, 9.0 + 1e-9, 12.0])
    x, v = drives.TakeOff()(t)
    x_ref, v_ref = commanded_motion(t, 1.0, 9.0)
    np.testing.assert_array_equal(np.asarray(x), np.asarray(x_ref))
    np.testing.assert_array_equal(np.asarray(v), np.asarray(v_ref))
    assert [float(j) for j in drives.TakeOff().jump_times] == [9.0]


def test_cruise_drive_starts_in_the_levitated_equilibrium():
    """A ConstantSpeed drive starts at the levitated equilibrium (lift + LSM carry the weight,
    the thrust's lag balances the drag): the accelerations vanish, and a short run stays there.
    """
    drive = drives.ConstantSpeed(9.0, start=5.0)
    y0 = et.initial_state(P, drive)
    dy = np.asarray(et.vector_field(0.0, y0, (P, drive, None)))
    assert abs(dy[1]) < 1e-9 and abs(dy[3]) < 1e-9 and dy[0] == pytest.approx(9.0)
    tr = et.run(P, drive, t1=1.0, n_save=3)
    np.testing.assert_allclose(np.asarray(tr.ys[-1, 2]), float(y0[2]), atol=1e-9)
    np.testing.assert_allclose(np.asarray(tr.ys[-1, 0]), float(y0[0]) + 9.0, atol=1e-6)


def test_liftoff_at_the_quasi_static_liftoff_speed(runs):
    """Lift-off where Halbach lift + LSM attraction at the wheel clearance carry the weight
    (brentq on the force law; the heave on the stiff contact is quasi-static): the vehicle's
    speed at the event is that speed, and the time is that speed over the commanded 1 m/s² plus
    the start-up lag of eq. 21's position loop (a fraction of a second)."""
    g = float(P.wheel_gap)
    v_qs = brentq(lambda v: float(halbach.lift(P.magnets, g, v)) + _lsm_gap_law(g) - W_FULL,
                  0.1, 20.0, xtol=1e-12)  # fmt: skip
    t_lo = float(et.liftoff_time(P, t1=8.0))
    tr = runs[0.0]
    vx_lo = float(np.interp(t_lo, np.asarray(tr.ts), np.asarray(tr.outputs["vx"])))
    assert abs(vx_lo / v_qs - 1.0) < 0.03, (vx_lo, v_qs)
    assert abs(t_lo - v_qs / 1.0) < 0.25, (t_lo, v_qs)


def _old_constant_lsm_model():
    """The earlier model (LSM carrying 40 % of the weight at every gap, wheels touching at 5 mm,
    M = 16 500 kg) written out independently: its vector field on (x, v, z, ż)."""
    m = halbach.HalbachParams.ga_urban_maglev()
    drive = drives.TakeOff()

    def f(t, y, args):
        x, v, z, vz = y
        gap = 0.025 + z
        x_des, _ = drive(t)
        thrust = 0.5e6 * (x_des - x)
        ax = (thrust - halbach.drag(m, gap, v)) / M_FULL
        lsm = 0.4 * M_FULL * STANDARD_GRAVITY
        wheel = wheel_force(gap - 5e-3, vz, 1e8, 1.3e6, 1e-4)
        az = (halbach.lift(m, gap, v) + lsm + wheel) / M_FULL - STANDARD_GRAVITY
        return jnp.stack([v, ax, vz, az])

    return f


def test_constant_lsm_law_reproduces_the_earlier_model():
    """``lsm=LSMLift.ga_urban_maglev("constant")`` with the 5 mm wheels is the earlier
    constant-40 % model: the same vector field, and the same lift-off time as an independent
    re-implementation solved with the same settle-then-event recipe (and a different one from
    the gap law's)."""
    pc = et.Params.ga_urban_maglev(lsm=halbach.LSMLift.ga_urban_maglev("constant"), wheel_gap=5e-3)
    f_old = _old_constant_lsm_model()
    drive = drives.TakeOff()
    rng = np.random.default_rng(0)
    for _ in range(5):
        y = jnp.asarray([rng.uniform(0, 5), rng.uniform(0, 9), rng.uniform(-0.022, -0.002),
                         rng.uniform(-0.1, 0.1)])  # fmt: skip
        t = rng.uniform(0, 12)
        np.testing.assert_allclose(et.vector_field(t, y, (pc, drive, None)), f_old(t, y, None),
                                   rtol=1e-12, atol=1e-12)  # fmt: skip
    y0 = jnp.asarray([0.0, 0.0, 5e-3 - 0.025 + 1e-3, 0.0])  # 1 mm above the wheels, at rest
    settled = simulate(f_old, y0, 0.5, n_save=2, rtol=1e-8, atol=1e-10, max_steps=200_000)
    ev = lambda t, y, args: (0.025 + y[2] - 5e-3) - 1e-4  # noqa: E731
    tr = simulate(f_old, settled.ys[-1], 10.0, t0=0.5, n_save=2, event=ev, rtol=1e-8,
                  atol=1e-10, max_steps=200_000)  # fmt: skip
    t_old = float(tr.event_time)
    assert 2.0 < t_old < 3.5
    t_new = float(et.liftoff_time(pc, t1=10.0))
    np.testing.assert_allclose(t_new, t_old, rtol=1e-6)
    assert abs(float(et.liftoff_time(P, t1=10.0)) - t_old) > 0.1  # the gap law differs
