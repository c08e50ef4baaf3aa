"""maglev_jax.simulate on the GA heave model: against lsim, scipy solve_ivp and conservation."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate

from maglev_jax import lti
from maglev_jax.models import heave2dof
from maglev_jax.simulate import simulate


class Sine(eqx.Module):
    amplitude: jax.Array
    omega: jax.Array

    def __call__(self, t):
        return (
            self.amplitude * jnp.sin(self.omega * t),
            self.amplitude * self.omega * jnp.cos(self.omega * t),
        )


class Sampled(eqx.Module):
    """Piecewise-linear input through the samples (what lsim's first-order hold assumes)."""

    interp: diffrax.LinearInterpolation

    def __call__(self, t):
        return self.interp.evaluate(t), self.interp.derivative(t)


class Still(eqx.Module):
    def __call__(self, t):
        return jnp.zeros(()), jnp.zeros(())


def test_lsim_agrees_with_diffrax_on_same_input():
    p = heave2dof.Params.ga_urban_maglev()
    dt = 2e-3
    t = jnp.arange(1500) * dt
    rng = np.random.default_rng(0)
    r = jnp.asarray(np.convolve(rng.normal(size=1500), np.ones(25) / 25, mode="same") * 1e-3)
    rdot = jnp.gradient(r, dt)  # unused (c1 = 0) but fed consistently to both
    y_lsim = np.asarray(lti.lsim(heave2dof.state_space(p), jnp.stack([r, rdot], 1), dt))
    guideway = Sampled(diffrax.LinearInterpolation(t, r))
    traj = simulate(
        heave2dof.vector_field,
        jnp.zeros(4),
        t[-1],
        args=(p, None, guideway),
        saveat=t,
        outputs=heave2dof.outputs,
        rtol=1e-11,
        atol=1e-14,
        jump_ts=t,
    )
    for i, name in enumerate(heave2dof.OUTPUTS):
        ref = y_lsim[:, i]
        err = np.max(np.abs(np.asarray(traj.outputs[name]) - ref)) / np.max(np.abs(ref))
        assert err < 1e-6, (name, err)
    assert bool(traj.ok)


def cubic_rhs_numpy(p, guideway_amp, guideway_omega):
    m1, m2, k1, c1, k2, c2, a2, a3 = (
        float(getattr(p, f)) for f in ("m1", "m2", "k1", "c1", "k2", "c2", "k1_2", "k1_3")
    )

    def f(t, y):
        z1, z2, v1, v2 = y
        r = guideway_amp * np.sin(guideway_omega * t)
        rd = guideway_amp * guideway_omega * np.cos(guideway_omega * t)
        d = z1 - r
        f1 = -(k1 * d + a2 * d**2 + a3 * d**3) - c1 * (v1 - rd)
        f2 = k2 * (z1 - z2) + c2 * (v1 - v2)
        return [v1, v2, (f1 - f2) / m1, f2 / m2]

    return f


def test_cubic_model_matches_scipy_solve_ivp():
    p = heave2dof.Params.ga_urban_maglev(primary="cubic")
    amp, w = 5e-3, 2 * np.pi * 9.0
    ts = np.linspace(0, 3.0, 601)
    traj = simulate(
        heave2dof.vector_field,
        jnp.zeros(4),
        3.0,
        args=(p, None, Sine(amp, w)),
        saveat=ts,
        rtol=1e-10,
        atol=1e-13,
    )
    ref = scipy.integrate.solve_ivp(
        cubic_rhs_numpy(p, amp, w),
        (0, 3.0),
        np.zeros(4),
        t_eval=ts,
        method="DOP853",
        rtol=1e-12,
        atol=1e-15,
    )
    err = np.max(np.abs(np.asarray(traj.ys) - ref.y.T), axis=0) / np.max(np.abs(ref.y), axis=1)
    assert np.all(err < 1e-6), err


def test_cubic_model_conserves_energy_without_damping():
    p = heave2dof.Params.ga_urban_maglev(primary="cubic")
    p = eqx.tree_at(lambda q: q.c2, p, 0.0)

    def energy(y):
        z1, z2, v1, v2 = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
        u1 = p.k1 * z1**2 / 2 + p.k1_2 * z1**3 / 3 + p.k1_3 * z1**4 / 4
        return 0.5 * p.m1 * v1**2 + 0.5 * p.m2 * v2**2 + 0.5 * p.k2 * (z1 - z2) ** 2 + u1

    y0 = jnp.array([4e-3, -2e-3, 0.0, 0.05])
    traj = simulate(
        heave2dof.vector_field, y0, 2.0, args=(p, None, Still()), n_save=201, rtol=1e-11, atol=1e-14
    )
    e = np.asarray(energy(traj.ys))
    np.testing.assert_allclose(e, e[0], rtol=1e-8)
    # and the cubic terms matter at this amplitude: the linear model's energy is not conserved
    # along the cubic trajectory
    lin = (
        0.5 * p.m1 * traj.ys[:, 2] ** 2
        + 0.5 * p.m2 * traj.ys[:, 3] ** 2
        + 0.5 * p.k2 * (traj.ys[:, 0] - traj.ys[:, 1]) ** 2
        + 0.5 * p.k1 * traj.ys[:, 0] ** 2
    )
    assert np.ptp(np.asarray(lin)) / e[0] > 1e-3


def test_cubic_tends_to_linear_at_small_amplitude():
    lin = heave2dof.Params.ga_urban_maglev()
    cub = heave2dof.Params.ga_urban_maglev(primary="cubic")
    ts = np.linspace(0, 2.0, 401)

    def run(p, amp):
        tr = simulate(
            heave2dof.vector_field,
            jnp.zeros(4),
            2.0,
            args=(p, None, Sine(amp, 30.0)),
            saveat=ts,
            outputs=heave2dof.outputs,
            rtol=1e-10,
            atol=1e-15,
        )
        return np.asarray(tr.outputs["gap"]) / amp

    d1 = np.max(np.abs(run(cub, 1e-3) - run(lin, 1e-3)))
    d2 = np.max(np.abs(run(cub, 1e-4) - run(lin, 1e-4)))
    assert d1 > 1e-3  # the quadratic term acts
    np.testing.assert_allclose(d1 / d2, 10.0, rtol=0.1)  # first order in amplitude


def test_new_tolerances_and_parameters_do_not_recompile():
    traces = []

    def vf(t, y, args):
        traces.append(1)
        return heave2dof.vector_field(t, y, args)

    ts = jnp.linspace(0, 0.5, 11)
    for rtol, k2 in ((1e-6, 3.3e5), (1e-8, 3.0e5), (1e-7, 2.0e5)):
        p = eqx.tree_at(lambda q: q.k2, heave2dof.Params.ga_urban_maglev(), k2)
        simulate(vf, jnp.zeros(4), 0.5, args=(p, None, Sine(1e-3, 10.0)), saveat=ts, rtol=rtol)
    n_first = len(traces)
    assert n_first > 0
    p = heave2dof.Params.ga_urban_maglev()
    simulate(vf, jnp.zeros(4), 0.7, args=(p, None, Sine(2e-3, 12.0)), saveat=ts, rtol=3e-7,
             atol=1e-8)  # fmt: skip
    assert len(traces) == n_first  # no new trace after the first call


def test_solver_failure_reported_or_raised():
    p = heave2dof.Params.ga_urban_maglev()
    kw = dict(args=(p, None, Sine(1e-3, 50.0)), n_save=5, max_steps=3)
    traj = simulate(heave2dof.vector_field, jnp.zeros(4), 1.0, throw=False, **kw)
    assert not bool(traj.ok)
    with pytest.raises(Exception, match="max_steps|maximum number of solver steps"):
        jax.block_until_ready(simulate(heave2dof.vector_field, jnp.zeros(4), 1.0, **kw).ys)


def test_vmap_over_amplitudes_equals_loop():
    p = heave2dof.Params.ga_urban_maglev(primary="cubic")
    ts = jnp.linspace(0, 1.0, 51)

    def gap_rms(amp):
        tr = simulate(
            heave2dof.vector_field,
            jnp.zeros(4),
            1.0,
            args=(p, None, Sine(amp, 40.0)),
            saveat=ts,
            outputs=heave2dof.outputs,
            throw=False,
        )
        return jnp.sqrt(jnp.mean(tr.outputs["gap"] ** 2))

    amps = jnp.array([1e-3, 2e-3, 4e-3])
    np.testing.assert_allclose(jax.vmap(gap_rms)(amps), [gap_rms(a) for a in amps], rtol=1e-10)


def test_bad_input():
    p = heave2dof.Params.ga_urban_maglev()
    args = (p, None, Still())
    with pytest.raises(ValueError, match="t1"):
        simulate(heave2dof.vector_field, jnp.zeros(4), 0.0, args=args, n_save=3)
    with pytest.raises(ValueError, match="rtol"):
        simulate(heave2dof.vector_field, jnp.zeros(4), 1.0, args=args, n_save=3, rtol=0.0)
    with pytest.raises(ValueError, match="saveat"):
        simulate(heave2dof.vector_field, jnp.zeros(4), 1.0, args=args)
    with pytest.raises(TypeError, match="vector_field"):
        simulate(None, jnp.zeros(4), 1.0, args=args, n_save=3)
    with pytest.raises(ValueError, match="primary"):
        heave2dof.Params.ga_urban_maglev(primary="quartic")


def test_event_stops_at_root_of_falling_body():
    """A body dropped from 10 m: the event z = 0 at t = √(2h/g), the state there, inf after."""
    import jax.numpy as jnp

    def fall(t, y, args):
        return jnp.stack([y[1], -args])

    traj = simulate(fall, jnp.array([10.0, 0.0]), 5.0, args=9.81, n_save=11,
                    event=lambda t, y, a: y[0], rtol=1e-10, atol=1e-12)  # fmt: skip
    t_hit = np.sqrt(2 * 10.0 / 9.81)
    np.testing.assert_allclose(traj.event_time, t_hit, rtol=1e-9)
    np.testing.assert_allclose(traj.event_state, [0.0, -9.81 * t_hit], atol=1e-8)
    assert bool(traj.ok)
    ts = np.asarray(traj.ts)
    before = ts < t_hit
    np.testing.assert_allclose(np.asarray(traj.ys)[before, 0], 10.0 - 0.5 * 9.81 * ts[before] ** 2)
    assert np.all(np.isinf(np.asarray(traj.ys)[~before]))
    # no crossing: NaN event time, a full trajectory
    traj = simulate(fall, jnp.array([100.0, 0.0]), 1.0, args=9.81, n_save=5,
                    event=lambda t, y, a: y[0])  # fmt: skip
    assert np.isnan(traj.event_time) and np.all(np.isfinite(np.asarray(traj.ys)))


def test_traced_bad_time_arguments_raise_at_run_time():
    # the runtime tier (docs/errors.md): a NaN t1 under jit used to report ok=True with every
    # state inf; a traced t1 <= t0 or a bad step must not run either
    def decay(t, y, args):
        return -y

    run = jax.jit(lambda t1: simulate(decay, jnp.ones(2), t1, n_save=5, throw=False))
    good = run(1.0)
    assert bool(good.ok)
    np.testing.assert_allclose(good.ys[-1], np.exp(-1.0), rtol=1e-4)
    for t1 in (jnp.nan, 0.0, -1.0, jnp.inf):
        with pytest.raises(Exception, match="t1 must be finite with t1 > t0"):
            jax.block_until_ready(run(t1).ys)
    step = jax.jit(lambda dt0: simulate(decay, jnp.ones(2), 1.0, n_save=3, dt0=dt0).ys)
    with pytest.raises(Exception, match="dt0 must be finite and > 0"):
        jax.block_until_ready(step(-0.1))
    saves = jax.jit(lambda ts: simulate(decay, jnp.ones(2), 1.0, saveat=ts).ys)
    with pytest.raises(Exception, match="save times"):
        jax.block_until_ready(saves(jnp.array([0.5, 0.2, 0.9])))
