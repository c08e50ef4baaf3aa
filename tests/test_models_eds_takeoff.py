"""GA Urban Maglev surge-heave take-off: Hurwitz polynomial against the eigenvalues and a
closed form, stability on both sides of the boundary by simulation, lift-off, oscillation growth
and decay, the work-energy balance, and bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives
from maglev_jax.control.propulsion import commanded_motion
from maglev_jax.magnets import halbach
from maglev_jax.models import eds_takeoff as et
from maglev_jax.simulate import simulate

P = et.Params.ga_urban_maglev()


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
    L = lambda g, v: float(halbach.lift(m, g, v))  # noqa: E731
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
    assert 2.0 < t_lo < 3.5  # paper: about 2.9 s (our wheel clearance 5 mm, module docs)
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
    with pytest.raises(ValueError, match="lsm_share"):
        et.Params.ga_urban_maglev(lsm_share=1.5)
    with pytest.raises(ValueError, match="drop"):
        et.initial_state(P, drives.TakeOff(), drop=-1.0)
    with pytest.raises(TypeError, match="args"):
        et.vector_field(0.0, jnp.zeros(4), P)  # a bare Params is no longer the args
    with pytest.raises(ValueError, match="load|v"):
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
