"""EMS gap controller and the single-magnet loop (EMS switch paper §2.3, Table 4; docs/PAPERS.md
§5): observer transfer functions, open/closed-loop poles, margins, nonlinear linearisation,
rail and force steps; the EMSBlock over a moving guideway and under a user's quarter-vehicle."""

import math

import control as ct
import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from maglev_jax import drives, lti
from maglev_jax.control import ems as ce
from maglev_jax.guideway.profiles import Profile
from maglev_jax.magnets import ems as me
from maglev_jax.simulate import simulate

MAG = me.EMSMagnetParams.korea_urban()
CTRL = ce.ControllerParams.korea_urban()
MASS = ce.magnet_mass_share()
W_TEST = np.array([0.3, 3.0, 30.0, 300.0, 3000.0])  # [rad/s]; one array: freqresp compiles once


@eqx.filter_jit
def _loop_jit(ctrl):
    return ce.single_magnet_loop(MAG, ctrl, MASS)


def _loop(ctrl=CTRL):
    # compiled once: eager op-by-op dispatch of the assembly is the slow part on two cores
    return _loop_jit(ctrl)


def test_mass_share_by_hand():
    bogie = 2 * 660 + 4 * 130 + 2 * (11 + 11 + 4.2) + 0.09
    assert ce.magnet_mass_share() == pytest.approx((2 * 1.8e4 + 8 * bogie) / 32, rel=1e-14)
    assert ce.magnet_mass_share() == pytest.approx(1598.12, abs=0.01)
    assert ce.magnet_mass_share(magnets_per_bogie=8) == pytest.approx(
        (2 * 1.8e4 + 8 * (bogie + 4 * 130)) / 64, rel=1e-14
    )


def test_observer_matches_closed_form_transfer_functions():
    p = CTRL
    T1, T3, T4, V1, V2 = (float(getattr(p, n)) for n in ("T1", "T3", "T4", "V1", "V2"))
    obs = ce.observer(p)
    assert obs.inputs == ("gap", "magnet_acc") and obs.outputs == ce.OBSERVER_OUTPUTS
    w = W_TEST
    H = np.asarray(lti.freqresp(obs, jnp.asarray(w)))
    s = 1j * w
    l1, l2 = 2 * V1 / T1, 1 / T1**2
    den1 = s**2 + l1 * s + l2
    hp = T3 * s / (1 + T3 * s)
    lp4 = 1 / (T4**2 * s**2 + 2 * V2 * T4 * s + 1)
    x_g, x_a = -(l1 * s + l2) / den1, hp / den1  # x̂ from (g_m, a_m)
    v_g, v_a = -l2 * s / den1, hp * (s + l1) / den1  # v̂ = s x̂ + l1 (g_m + x̂)
    expected = {
        ("magnet_acc_est", "gap"): 0 * s,
        ("magnet_acc_est", "magnet_acc"): hp,
        ("abs_disp_est", "gap"): x_g,
        ("abs_disp_est", "magnet_acc"): x_a,
        ("abs_vel_est", "gap"): v_g,
        ("abs_vel_est", "magnet_acc"): v_a,
        ("gap_est", "gap"): lp4,
        ("gap_est", "magnet_acc"): 0 * s,
        ("gap_rate_est", "gap"): s * lp4,
        ("gap_rate_est", "magnet_acc"): 0 * s,
    }
    for (o, i), ref in expected.items():
        got = H[obs.outputs.index(o), obs.inputs.index(i)]
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12, err_msg=f"{o}/{i}")
    # complementary: x̂ = −g_m at low frequency, the double integral of a_m at high frequency
    assert abs(x_g[0] + 1) < 0.1 and abs(x_a[-1] * s[-1] ** 2 - 1) < 0.01


def test_controller_is_gain_row_times_observer():
    k = np.asarray(ce.feedback_gains(CTRL))
    G, tau = 1000.0, 0.14
    np.testing.assert_allclose(k, -G * np.array([4 * tau**2, 40 * tau, 7, -40 * tau, -7]))
    K, obs = ce.controller(CTRL), ce.observer(CTRL)
    assert K.outputs == ("voltage",) and K.inputs == ("gap", "magnet_acc")
    w = jnp.asarray(W_TEST)
    np.testing.assert_allclose(
        np.asarray(lti.freqresp(K, w))[0],
        np.einsum("o,oiw->iw", k, np.asarray(lti.freqresp(obs, w))),
        rtol=1e-12,
    )


def test_open_loop_has_one_right_half_plane_pole_closed_form():
    ol, _ = _loop()
    lin = me.linearization(MAG, ce.equilibrium_current(MAG, MASS), MAG.z0)
    R, L0, Kz = float(MAG.R), float(lin["L0"]), float(lin["K_z"])
    ref = np.roots([1.0, R / L0, 0.0, -(R / L0) * Kz / MASS])
    poles = np.asarray(lti.poles(ol))
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref), rtol=1e-9)
    print("open-loop poles [1/s]:", np.round(np.sort_complex(poles), 3))
    assert np.sum(poles.real > 0) == 1
    assert float(np.max(poles.real)) == pytest.approx(18.868, abs=1e-3)
    assert not bool(lti.is_stable(ol))


def test_closed_loop_is_stable_with_sensible_bandwidth():
    _, cl = _loop()
    poles = np.sort_complex(np.asarray(lti.poles(cl)))
    print("closed-loop poles [1/s]:", np.round(poles, 3))
    assert bool(lti.is_stable(cl))
    zeta = -poles.real / np.abs(poles)
    assert zeta.min() > 0.45
    dominant = poles[np.argmax(np.where(np.abs(poles) < 1000, np.abs(poles), 0))]
    print(f"dominant pair {abs(dominant) / (2 * math.pi):.1f} Hz, zeta "
          f"{-dominant.real / abs(dominant):.2f}")  # fmt: skip
    assert 10 < abs(dominant) / (2 * math.pi) < 30
    # loop margins with python-control on the loop broken at the coil voltage
    L = lti.to_control(ce.loop_gain(MAG, CTRL, MASS))
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(L)
    print(f"crossover {wgc / (2 * math.pi):.1f} Hz, phase margin {pm:.1f} deg, "
          f"low-frequency gain margin {gm:.3f} at {wpc:.2g} rad/s")  # fmt: skip
    assert 10 < wgc / (2 * math.pi) < 30
    assert pm > 45
    # the DC gain margin is the static-stability threshold (K_z + K_g)_crit / 14
    lin = me.linearization(MAG, ce.equilibrium_current(MAG, MASS), MAG.z0)
    crit = float(MAG.R * lin["K_z"] / (lin["K_i"] * CTRL.volts_per_metre))
    assert gm == pytest.approx(crit / 14.0, rel=1e-6)
    assert crit == pytest.approx(4.34, abs=0.01)


def test_closed_loop_equals_python_control_feedback_interconnection():
    ol, cl = _loop()
    P = lti.to_control(ol)
    K = lti.to_control(ce.controller(CTRL))
    # feedback from the plant's outputs (gap, acc, current, voltage) to its inputs (v, r, f)
    Kd = np.zeros((3, 4))
    Kext = ct.ss(
        K.A,
        np.hstack([K.B, np.zeros((5, 2))]),
        np.vstack([K.C, np.zeros((2, 5))]),
        np.block([[K.D, np.zeros((1, 2))], [Kd[1:]]]),
    )
    ref = ct.feedback(P, Kext, sign=+1)[:, 1:]
    w = np.logspace(-1, 4, 40)
    H_ref = ref.frequency_response(w).frdata  # (out, in, w)
    H = np.asarray(lti.freqresp(cl, jnp.asarray(w)))
    np.testing.assert_allclose(H, H_ref, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(
        np.sort_complex(np.asarray(lti.poles(cl))), np.sort_complex(ref.poles()), rtol=1e-8
    )


class RailForce(eqx.Module):
    """The constant rail [m] and force [N] as the fields lti.linearize differentiates."""

    rail: jax.Array
    force: jax.Array


def _constant_rail_args(u: RailForce) -> drives.Args:
    return drives.Args(ce.SingleMagnet(MAG, CTRL, MASS, force=u.force), drives.Standing(), u.rail)


def _vf_rail_force(t, y, u):
    return ce.vector_field(t, y, _constant_rail_args(u))


def _out_rail_force(t, y, u):
    return ce.outputs(t, y, _constant_rail_args(u))


def _rel_err(got, ref):
    got, ref = np.asarray(got), np.asarray(ref)
    return float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1.0)))


def test_nonlinear_vector_field_linearises_to_the_single_magnet_loop():
    params = ce.SingleMagnet(MAG, CTRL, MASS)
    y0 = ce.initial_state(params)
    u0 = RailForce(jnp.asarray(0.0), jnp.asarray(0.0))
    np.testing.assert_allclose(np.asarray(_vf_rail_force(0.0, y0, u0)), 0.0, atol=1e-9)
    out0 = _out_rail_force(0.0, y0, u0)
    assert float(out0["gap"]) == pytest.approx(0.008)
    assert float(out0["current"]) == pytest.approx(float(ce.equilibrium_current(MAG, MASS)))
    assert float(out0["gap_rate"]) == 0.0
    lin = eqx.filter_jit(
        lambda y0, u0: lti.linearize(
            _vf_rail_force, y0, u0, inputs=("rail", "force"), outputs=_out_rail_force,
            states=ce.STATES,
        )
    )(y0, u0)  # fmt: skip
    _, cl = _loop()
    assert lin.inputs == cl.inputs and lin.states == cl.states
    lin = lin.select(outputs=cl.outputs)
    for name in ("A", "B", "C", "D"):
        err = _rel_err(getattr(lin, name), getattr(cl, name))
        print(f"{name}: max |jacfwd - loop| / max(|loop|, 1) = {err:.1e}")
        assert err < (1e-10 if name in ("A", "B") else 1e-9), name
    # the block on its own, linearised by hand, gives the same A: the model is the block
    block = params.block

    def by_block(y):
        gap = MAG.z0 - y[0]
        acc = (block.force(y[2:], gap) - MASS * ce.STANDARD_GRAVITY) / MASS
        return jnp.concatenate([jnp.stack([y[1], acc]), block.rhs(y[2:], gap, acc)])

    assert _rel_err(jax.jacfwd(by_block)(y0), cl.A) < 1e-10


def test_equilibrium_under_a_constant_force_is_exact_and_matches_the_static_stiffness():
    f = 1.0e3  # [N] up: the magnet carries less, the gap closes
    params = ce.SingleMagnet(MAG, CTRL, MASS, force=f)
    y0 = ce.initial_state(params, drives.Standing(), 2e-4)  # on a rail raised by 0.2 mm
    args = drives.Args(params, drives.Standing(), 2e-4)
    dy = np.asarray(ce.vector_field(0.0, y0, args))
    _, cl = _loop()
    scale = np.abs(np.asarray(cl.A)) @ np.maximum(np.abs(np.asarray(y0)), 1e-3)
    assert np.all(np.abs(dy) <= 1e-12 * scale + 1e-12)
    out = ce.outputs(0.0, y0, args)
    d_gap = float(out["gap"]) - float(MAG.z0)
    k_s = float(ce.static_stiffness(MAG, CTRL, MASS))
    print(f"gap change under {f:.0f} N: {d_gap * 1e6:.3f} um (linear: {-f / k_s * 1e6:.3f})")
    # first order in f/(m g_n) = 6.4 %: the linear estimate is off by the second order
    assert d_gap == pytest.approx(-f / k_s, rel=0.01)
    assert float(out["magnet_acc"]) == pytest.approx(0.0, abs=1e-12)
    # the force the block reports carries the weight less f
    assert float(params.block.force(y0[2:], out["gap"])) == pytest.approx(
        MASS * ce.STANDARD_GRAVITY - f, rel=1e-12
    )


def test_rail_step_gap_returns_to_target_and_matches_scipy():
    _, cl = _loop()
    A, B, C, D = (np.asarray(M) for M in (cl.A, cl.B, cl.C, cl.D))
    dc = -C @ np.linalg.solve(A, B) + D  # (outputs, inputs)
    gap, cur, acc = (cl.outputs.index(n) for n in ("gap", "current", "magnet_acc"))
    assert abs(dc[gap, 0]) < 1e-12  # a rail step is a translation: the gap returns to z0
    assert abs(dc[acc, 0]) < 1e-9
    k_s = float(ce.static_stiffness(MAG, CTRL, MASS))
    assert k_s == pytest.approx(8.72e6, rel=1e-3)
    assert dc[gap, 1] == pytest.approx(-1.0 / k_s, rel=1e-9)  # force step: Δg = −f/k_s
    lin = me.linearization(MAG, ce.equilibrium_current(MAG, MASS), MAG.z0)
    assert dc[cur, 1] == pytest.approx((float(lin["K_z"]) * dc[gap, 1] - 1) / float(lin["K_i"]))
    # time domain: 1 mm rail step, exact foh lsim vs scipy.signal.lsim of the same matrices
    dt, n = 5e-4, 16001
    t = np.arange(n) * dt
    u = np.zeros((n, 2))
    u[1:, 0] = 1e-3
    y = np.asarray(lti.lsim(cl, jnp.asarray(u), dt))
    _, y_ref, _ = scipy.signal.lsim((A, B, C, D), u, t)
    np.testing.assert_allclose(y[:, gap], y_ref[:, gap], atol=1e-9)
    g = y[:, gap]
    print(f"rail step 1 mm: peak gap deviation {g.max() * 1e3:.3f} mm, "
          f"gap at t = {t[-1]:.0f} s: {g[-1] * 1e3:.2e} mm")  # fmt: skip
    assert g.max() == pytest.approx(1e-3, rel=0.05)  # the rail moves first
    assert abs(g[-1]) < 1e-3 * 1e-3  # back to 8 mm within 1 µm
    assert abs(g[np.searchsorted(t, 0.5) :]).max() < 0.3e-3


def test_nonlinear_simulation_of_a_small_rail_step_matches_the_linear_loop():
    params = ce.SingleMagnet(MAG, CTRL, MASS)
    args = drives.Args(params, drives.Standing(), 1e-4)
    y0 = ce.initial_state(params)  # equilibrium for rail = 0: the rail steps by 0.1 mm at t = 0
    ts = jnp.linspace(0.0, 0.6, 61)
    traj = simulate(
        ce.vector_field, y0, 0.6, args=args, saveat=ts,
        solver=diffrax.Tsit5(), rtol=1e-8, atol=1e-11, dt0=1e-5,
    )  # fmt: skip
    _, cl = _loop()
    u = np.zeros((ts.shape[0], 2))
    u[:, 0] = 1e-4
    x0 = np.zeros(cl.n_states)
    y_lin = np.asarray(lti.lsim(cl, jnp.asarray(u), 0.01, x0=jnp.asarray(x0), method="zoh"))
    gap_nl = 1e-4 - np.asarray(traj.ys[:, 0])  # Δg = r − x
    gap_lin = y_lin[:, cl.outputs.index("gap")]
    # nonlinear effects are second order in the 0.1 mm step (1.25 % of the gap): 0.2 % found
    np.testing.assert_allclose(gap_nl, gap_lin, atol=0.01e-4)
    assert gap_lin.min() < -0.1e-4  # the slow observer mode's undershoot (−18 %) is resolved
    assert abs(gap_nl[-1]) < 0.2e-4


# a sinusoidal guideway r(s) = a sin(2π s/λ) passed at constant speed: 10 Hz
WAVE_AMP, WAVE_LENGTH, WAVE_SPEED, WAVE_DX = 1e-4, 2.0, 20.0, 0.01  # [m], [m], [m/s], [m]
WAVE_T1, WAVE_N_SAVE = 4.0, 801  # [s]: the slowest closed-loop pole is -0.65 1/s


def _wave_profile():
    # from 0.2 m before the start to 0.2 m past the end: the run stays off the end intervals,
    # whose one-sided node slopes are four times less accurate
    s = -0.2 + np.arange(int(round(WAVE_SPEED * WAVE_T1 / WAVE_DX)) + 41) * WAVE_DX
    return Profile(WAVE_AMP * np.sin(2 * np.pi * s / WAVE_LENGTH), x0=-0.2, dx=WAVE_DX)


def _wave_rail(t):
    """The same rail in closed form: t -> (r, ṙ) [m, m/s]."""
    k = 2 * np.pi / WAVE_LENGTH
    return (WAVE_AMP * jnp.sin(k * WAVE_SPEED * t),
            WAVE_AMP * k * WAVE_SPEED * jnp.cos(k * WAVE_SPEED * t))  # fmt: skip


@pytest.fixture(scope="module")
def wave_runs():
    params, drive = ce.SingleMagnet(MAG, CTRL, MASS), drives.ConstantSpeed(WAVE_SPEED)
    opts = dict(t1=WAVE_T1, n_save=WAVE_N_SAVE, rtol=1e-7, atol=1e-10, dt0=1e-5, max_steps=100_000)
    profile_run = eqx.filter_jit(lambda p, d, e: ce.run(p, d, e, **opts))
    by_profile = profile_run(params, drive, _wave_profile())
    by_callable = ce.run(params, drive, _wave_rail, **opts)
    return by_profile, by_callable


def test_moving_guideway_profile_equals_the_equivalent_callable(wave_runs):
    by_profile, by_callable = wave_runs
    assert bool(by_profile.ok) and bool(by_callable.ok)
    wavenumber = 2 * np.pi / WAVE_LENGTH
    slope_err = (wavenumber * WAVE_DX) ** 2 / 6  # relative, of the Hermite slope: 1.6e-4
    for name in ("gap", "current", "voltage", "magnet_acc"):
        a, b = np.asarray(by_profile.outputs[name]), np.asarray(by_callable.outputs[name])
        if name == "gap":
            a, b = a - float(MAG.z0), b - float(MAG.z0)
        # the loop sees the rail's value, whose Hermite error is (Ω dx)³/60 = 5e-7 of it; the
        # voltage (7e-6 found) has the acceleration feedback's share of the solver's error
        err = np.max(np.abs(a - b)) / np.max(np.abs(b))
        print(f"{name}: profile vs callable, max difference / max = {err:.1e}")
        assert err < (1e-6 if name == "gap" else 3e-5), name
    # the gap rate carries the slope's error, relative to the rail rate's amplitude a Ω v
    a, b = (np.asarray(r.outputs["gap_rate"]) for r in (by_profile, by_callable))
    err = np.max(np.abs(a - b)) / (WAVE_AMP * wavenumber * WAVE_SPEED)
    print(f"gap_rate: profile vs callable, max difference / (a Ω v) = {err:.1e} "
          f"(Hermite slope error {slope_err:.1e})")  # fmt: skip
    assert slope_err / 3 < err < 1.1 * slope_err


def test_gap_amplitude_over_a_sinusoidal_guideway_matches_the_closed_loop_freqresp(wave_runs):
    _, by_callable = wave_runs
    t = np.asarray(by_callable.ts)
    gap = np.asarray(by_callable.outputs["gap"]) - float(MAG.z0)
    omega = 2 * np.pi * WAVE_SPEED / WAVE_LENGTH
    # least-squares fundamental over the last 2 s (20 periods); the transient of the start is
    # small (the slow modes are barely excited): 6e-7 of the amplitude found
    keep = t >= WAVE_T1 - 2.0
    basis = np.stack([np.sin(omega * t[keep]), np.cos(omega * t[keep]), np.ones(keep.sum())], 1)
    coef, *_ = np.linalg.lstsq(basis, gap[keep], rcond=None)
    amp = np.hypot(coef[0], coef[1]) / WAVE_AMP
    _, cl = _loop()
    H = complex(np.asarray(lti.freqresp(cl, jnp.asarray([omega])))[0, 0, 0])
    print(f"|gap/rail| at {omega / 2 / np.pi:.1f} Hz: simulated {amp:.5f}, freqresp {abs(H):.5f}")
    assert amp == pytest.approx(abs(H), rel=0.01)
    # the phase too (sin basis: the rail is a sin(ω t))
    assert np.angle(coef[0] + 1j * coef[1]) == pytest.approx(np.angle(H), abs=0.01)


def test_rail_lookup_of_each_excitation_kind():
    params = ce.SingleMagnet(MAG, CTRL, MASS)
    k = 2 * np.pi / WAVE_LENGTH
    prof = _wave_profile()
    drive = drives.TakeOff(accel=1.0, v_cruise=9.0, start=1.0)
    for t, s, v in ((2.0, 3.0, 2.0), (12.0, 1.0 + 40.5 + 9.0 * 3.0, 9.0)):  # accelerating, cruise
        r, r_rate = ce.rail(t, drives.Args(params, drive, prof))
        assert float(r) == pytest.approx(WAVE_AMP * np.sin(k * s), abs=1e-6 * WAVE_AMP)
        assert float(r_rate) == pytest.approx(v * WAVE_AMP * k * np.cos(k * s),
                                              abs=2e-4 * v * WAVE_AMP * k)  # fmt: skip
    r, r_rate = ce.rail(0.3, drives.Args(params, drives.Standing(), 3e-4))
    assert (float(r), float(r_rate)) == (3e-4, 0.0)
    r, r_rate = ce.rail(0.3, drives.Args(params, drives.Standing(), None))
    assert (float(r), float(r_rate)) == (0.0, 0.0)
    r, r_rate = ce.rail(0.01, drives.Args(params, drives.Standing(), _wave_rail))
    assert (float(r), float(r_rate)) == tuple(float(a) for a in _wave_rail(0.01))
    # a take-off over the profile runs, its kink (t = v_cruise/accel = 0.1 s) declared
    traj = ce.run(params, drives.TakeOff(accel=10.0, v_cruise=1.0), prof, t1=0.2, n_save=5,
                  rtol=1e-7, atol=1e-10, dt0=1e-5)  # fmt: skip
    assert bool(traj.ok) and abs(float(traj.outputs["gap"][-1]) - float(MAG.z0)) < WAVE_AMP


def test_user_quarter_vehicle_built_from_the_block_holds_its_equilibrium():
    # a car body (m_c) on a spring-damper (k, c) over the magnet (m_m), on a constant rail: the
    # host owns (z_c, ż_c, x, ẋ), the block (ψ, ξ), and the magnet carries (m_c + m_m) g_n
    m_c, m_m, k, c = 1400.0, 200.0, 1.2e5, 6.0e3  # [kg], [kg], [N/m], [N s/m]
    block = ce.EMSBlock(MAG, CTRL, m_c + m_m)
    g_n = ce.STANDARD_GRAVITY

    def quarter_vehicle(t, y, rail):
        z_c, v_c, x, v_m, yb = y[0], y[1], y[2], y[3], y[4:]
        gap = MAG.z0 + rail - x
        f_susp = m_c * g_n - k * (z_c - x) - c * (v_c - v_m)  # up on the body, preloaded
        acc_m = (block.force(yb, gap) - m_m * g_n - f_susp) / m_m
        acc_c = f_susp / m_c - g_n
        return jnp.concatenate([jnp.stack([v_c, acc_c, v_m, acc_m]),
                                block.rhs(yb, gap, acc_m)])  # fmt: skip

    gap0, yb0 = block.equilibrium()
    assert float(gap0) == float(MAG.z0)
    y0 = jnp.concatenate([jnp.zeros(4), yb0])
    assert np.max(np.abs(np.asarray(quarter_vehicle(0.0, y0, 0.0)))) < 1e-9
    # and it is a stable rest point, which follows a rail step of 1 mm in body and magnet
    A = np.asarray(jax.jacfwd(quarter_vehicle, argnums=1)(0.0, y0, 0.0))
    b = np.asarray(jax.jacfwd(quarter_vehicle, argnums=2)(0.0, y0, 0.0))
    assert np.max(np.linalg.eigvals(A).real) < -0.1
    x_dc = -np.linalg.solve(A, b) * 1e-3
    np.testing.assert_allclose(x_dc[[0, 2]], 1e-3, rtol=1e-9)  # no integral action needed
    np.testing.assert_allclose(x_dc[4:], 0.0, atol=1e-9)


def test_static_stability_threshold_of_the_unreadable_gains():
    lin = me.linearization(MAG, ce.equilibrium_current(MAG, MASS), MAG.z0)
    crit = float(MAG.R * lin["K_z"] / (lin["K_i"] * CTRL.volts_per_metre))
    for factor, stable_dc in ((0.9, False), (1.1, True)):
        K = factor * crit / 2
        _, cl = _loop(ce.ControllerParams.korea_urban(K_z=K, K_g=K))
        poles = np.asarray(lti.poles(cl))
        has_rhp_real = bool(np.any((np.abs(poles.imag) < 1e-9) & (poles.real > 0)))
        assert has_rhp_real != stable_dc
        assert (float(ce.static_stiffness(MAG, ce.ControllerParams.korea_urban(K_z=K, K_g=K),
                                          MASS)) > 0) == stable_dc  # fmt: skip


def test_gradients_through_the_loop_are_finite():
    # |gap/rail| at the long span's 12.9 Hz mode, differentiated w.r.t. the gain time scale
    w = jnp.array([2 * math.pi * 12.9])
    assert _loop()[1].outputs[0] == "gap" and _loop()[1].inputs[0] == "rail"

    @jax.jit
    def transmissibility(tau):
        _, cl = _loop(ce.ControllerParams.korea_urban(time_unit=tau))
        s = 1j * w[0]
        x = jnp.linalg.solve(s * jnp.eye(cl.n_states) - cl.A, cl.B[:, 0].astype(complex))
        return jnp.abs(cl.C[0] @ x + cl.D[0, 0])

    g = jax.grad(transmissibility)(0.14)
    h = 1e-6
    fd = (transmissibility(0.14 + h) - transmissibility(0.14 - h)) / (2 * h)
    print(f"|gap/rail| at 12.9 Hz = {float(transmissibility(0.14)):.3f}")
    assert np.isfinite(float(g)) and float(g) == pytest.approx(float(fd), rel=1e-5)


def test_bad_inputs_raise_naming_the_argument():
    with pytest.raises(ValueError, match="mass"):
        ce.single_magnet_loop(MAG, CTRL, 0.0)
    with pytest.raises(ValueError, match="mass"):
        ce.SingleMagnet(MAG, CTRL, -1.0)
    with pytest.raises(ValueError, match="mass"):
        ce.EMSBlock(MAG, CTRL, 0.0)
    with pytest.raises(ValueError, match="force"):
        ce.SingleMagnet(MAG, CTRL, MASS, force=float("nan"))
    params = ce.SingleMagnet(MAG, CTRL, MASS)
    y0 = ce.initial_state(params)
    with pytest.raises(ValueError, match="excitation"):
        ce.vector_field(0.0, y0, drives.Args(params, drives.Standing(), float("nan")))
    with pytest.raises(ValueError, match="excitation.*scalar"):
        ce.initial_state(params, drives.Standing(), np.zeros(3))
    with pytest.raises(TypeError, match="excitation"):
        ce.vector_field(0.0, y0, drives.Args(params, drives.Standing(), "rail"))
    with pytest.raises(TypeError, match="args.params"):
        ce.vector_field(0.0, y0, drives.Args(params.block, drives.Standing(), None))
    with pytest.raises(TypeError, match="args.drive"):
        ce.vector_field(0.0, y0, drives.Args(params, None, None))
    with pytest.raises(ValueError, match="load"):
        params.block.equilibrium(-1.0)
    with pytest.raises(ValueError, match="force must be < mass"):
        ce.initial_state(params.replace(force=MASS * ce.STANDARD_GRAVITY))
    for field, value in (("T1", 0.0), ("T4", -1e-4), ("V1", 0.0), ("K_g", -7.0),
                         ("K_zpp", float("nan")), ("volts_per_metre", 0.0),
                         ("time_unit", -0.1)):  # fmt: skip
        with pytest.raises(ValueError, match=field):
            ce.ControllerParams.korea_urban(**{field: value})
    with pytest.raises(ValueError, match="magnets_per_bogie"):
        ce.magnet_mass_share(magnets_per_bogie=0)
    with pytest.raises(ValueError, match="R"):
        ce.static_stiffness(me.EMSMagnetParams.korea_urban(R=0.0), CTRL, MASS)
