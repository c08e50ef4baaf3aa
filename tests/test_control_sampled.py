"""Tests for maglev_jax.control.sampled and the Nagai rig as built (active_heave.as_built):
the hybrid simulation against an independent scipy integration, the discrete-equivalent poles
against the simulation's own decay, the lifted spectrum against the continuous one (T → 0) and
against the time domain, the sampled LQR's limit, gradients against finite differences, errors."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.signal as ss

from maglev_jax import lti
from maglev_jax.control.sampled import SampledLoop
from maglev_jax.models import active_heave as ah

LAB = ah.Params.nagai_lab()
MLU = ah.Params.mlu001()


def _reference_hybrid(params, loop, x0, n_periods, u_max):
    """The rig's loop written out by hand: scipy's DOP853 between samples, the controller in
    Python (trapezoidal velocity integrators with washout, one sample of delay, saturation)."""
    sys = ah.state_space(params)
    A, B = np.asarray(sys.A), np.asarray(sys.B)[:, 0]
    Cy, Ac, Bc = np.asarray(loop.Cy), np.asarray(loop.Ac), np.asarray(loop.Bc)
    Cc, Dc, Eu = np.asarray(loop.Cc), np.asarray(loop.Dc), np.asarray(loop.Eu)
    T = float(loop.period)
    x, c, vprev = np.asarray(x0, float), np.zeros(Ac.shape[0]), np.zeros(1)
    samples = []
    for _ in range(n_periods):
        samples.append(x.copy())
        y = Cy @ x
        u = np.clip(Cc @ c + Dc @ y + Eu @ vprev, -u_max, u_max)
        v = vprev.copy()
        c = Ac @ c + Bc @ y
        sol = si.solve_ivp(lambda t, z, v=v: A @ z + B * v[0], (0, T), x, method="DOP853",
                           rtol=1e-12, atol=1e-15)  # fmt: skip
        x = sol.y[:, -1]
        vprev = u
    return np.array(samples)


def test_hybrid_simulation_matches_scipy_with_saturation():
    K = ah.sampled_gain(LAB, 3.2e12, delay=True)
    u_max = 2e4
    loop = ah.as_built(LAB, K, u_max=u_max, substeps=5)
    x0 = 0.005 * np.asarray(ah.state_space(LAB).B[:, 1])
    n = 60
    r = loop.simulate(n, x0=x0)
    assert np.any(np.abs(np.asarray(r["u"])) >= u_max * (1 - 1e-12))  # the limit is active
    ours = np.asarray(r["x"])[:: loop.substeps]
    ref = _reference_hybrid(LAB, loop, x0, n, u_max)
    scale = np.abs(ref).max(axis=0)
    np.testing.assert_allclose(ours / scale, ref / scale, atol=1e-9)


def test_period_map_poles_are_the_simulations_decay():
    """Fit x_{k+1} = Φ x_k to the simulated samples (linear loop, several random starts) and
    compare Φ's eigenvalues with the period map's."""
    K = ah.sampled_gain(MLU, 1e11, 0.5, delay=True)
    loop = ah.as_built(MLU, K)
    rng = np.random.default_rng(0)
    nz = loop.period_map()[0].shape[0]
    n = 5
    X, Y = [], []
    for _ in range(4):
        # plant states only are set; the controller states start at zero, so use samples k >= 1
        x0 = rng.standard_normal(n) * np.array([1e-3, 1e-3, 1e-2, 1e-2, 1e2])
        r = loop.simulate(12, x0=x0)
        xs = np.asarray(r["x"])[:: loop.substeps]
        # the loop state z = [x; c; v_prev] rebuilt by replaying the controller on the samples
        z = _loop_states(loop, xs)
        X.append(z[1:-1])
        Y.append(z[2:])
    X, Y = np.concatenate(X), np.concatenate(Y)
    Phi = np.linalg.lstsq(X, Y, rcond=None)[0].T
    assert Phi.shape == (nz, nz)
    z_fit = np.sort_complex(np.linalg.eigvals(Phi))
    z_map = np.sort_complex(np.asarray(loop.poles()))
    d = np.abs(z_fit[:, None] - z_map[None, :]).min(axis=1)
    assert d.max() < 1e-6
    assert np.abs(z_map).max() < 1.0


def _loop_states(loop, xs):
    Cy, Ac, Bc = (np.asarray(m) for m in (loop.Cy, loop.Ac, loop.Bc))
    Cc, Dc, Eu = (np.asarray(m) for m in (loop.Cc, loop.Dc, loop.Eu))
    c, v = np.zeros(Ac.shape[0]), np.zeros(1)
    zs = []
    for x in xs:
        zs.append(np.concatenate([x, c, v]))
        y = Cy @ x
        u = Cc @ c + Dc @ y + Eu @ v
        c = Ac @ c + Bc @ y
        v = u
    return np.array(zs)


def test_sampled_gain_tends_to_the_continuous_lqr():
    Kc = np.asarray(ah.lqr_gain(LAB, 3.2e12))
    errs = [
        np.abs(np.asarray(ah.sampled_gain(LAB, 3.2e12, period=T, delay=False)) - Kc).max()
        / np.abs(Kc).max()
        for T in (1e-3, 1e-4)
    ]
    assert errs[1] < 0.2 * errs[0] and errs[1] < 1e-2  # first order in T


def test_lifted_psd_tends_to_the_continuous_psd():
    """With T → 0, no delay and the exact state read, the sampled loop's spectrum is the
    continuous closed loop's |G(jω)|²."""
    K = ah.lqr_gain(MLU, 7e10, 0.5)
    f = np.geomspace(0.2, 50, 40)
    w = jnp.asarray(2 * np.pi * f)
    G = lti.freqresp(ah.closed_loop(MLU, K).select(outputs=("carbody_acc", "gap")), w,
                     method="solve")[:, 0]  # fmt: skip
    ref = np.abs(np.asarray(G)) ** 2
    loop = ah.as_built(MLU, K, period=1e-4, delay=False, velocity="true", substeps=4)
    S = np.asarray(loop.psd(w))
    idx = [loop.outputs.index("carbody_acc"), loop.outputs.index("gap")]
    np.testing.assert_allclose(S[idx], ref, rtol=3e-3)


def test_lifted_psd_matches_the_time_domain():
    """Welch PSD of a long hybrid simulation under white guideway velocity against the lifted
    spectrum (as built: 50 Hz, delay, integrated velocities), band-averaged."""
    K = ah.sampled_gain(MLU, 7e10, 0.5, delay=True)
    loop = ah.as_built(MLU, K, substeps=10)
    dt = float(loop.dt)
    n_periods = 6000  # 120 s
    rng = np.random.default_rng(1)
    psd_w = 1.0  # one-sided per rad/s: sample variance of the sub-step mean = π·Φ/dt
    w = rng.standard_normal(n_periods * loop.substeps) * np.sqrt(np.pi * psd_w / dt)
    r = loop.simulate(n_periods, w=jnp.asarray(w))
    acc = np.asarray(r["o"])[:, loop.outputs.index("carbody_acc")]
    fw, Pw = ss.welch(acc, fs=1 / dt, nperseg=4096)  # one-sided per Hz
    sel = (fw > 0.3) & (fw < 20)
    fw, Pw = fw[sel], Pw[sel]
    S = np.asarray(loop.psd(jnp.asarray(2 * np.pi * fw), psd_w))[loop.outputs.index("carbody_acc")]
    S_hz = 2 * np.pi * S
    bands = np.array_split(np.arange(fw.size), 8)
    ratio = np.array([Pw[b].mean() / S_hz[b].mean() for b in bands])
    assert np.all(np.abs(ratio - 1) < 0.15), ratio


def test_gradients_in_weight_and_period_match_finite_differences():
    f = np.geomspace(0.3, 30, 60)
    w = jnp.asarray(2 * np.pi * f)

    def measure(log10_h, period):
        K = ah.sampled_gain(MLU, 10.0**log10_h, 0.5, period=period, delay=True)
        S = ah.as_built(MLU, K, period=period, substeps=8).psd(w)[0]
        return jnp.log(jnp.trapezoid(S, w))

    x = (11.0, 0.02)
    g = jax.jit(jax.grad(measure, argnums=(0, 1)))(*x)
    measure = jax.jit(measure)
    for i, h in ((0, 1e-4), (1, 1e-6)):
        xp, xm = list(x), list(x)
        xp[i] += h
        xm[i] -= h
        fd = (float(measure(*xp)) - float(measure(*xm))) / (2 * h)
        np.testing.assert_allclose(float(g[i]), fd, rtol=1e-4)


def test_paper_gains_round_trip_and_table3_layout():
    K = ah.lqr_gain(MLU, 7e10, 0.5)
    F = np.asarray(ah.paper_gains(MLU, K))
    M = np.asarray(ah.measured_state_matrix(MLU))
    np.testing.assert_allclose(F @ M, np.asarray(K)[0], rtol=1e-12)
    paper = np.asarray(ah.TABLE3_GAINS)
    assert paper.shape == (5, 4) and np.isnan(paper).sum() == 1
    legible = paper[np.isfinite(paper)]
    assert legible.size == 19
    # the sign pattern read from the text: f1–f3 positive, f4, f5 negative
    assert np.all(paper[:3][np.isfinite(paper[:3])] > 0) and np.all(paper[3:] < 0)
    assert float(ah.default_washout(LAB)) == pytest.approx(10 / (2 * np.pi * 1.4783), rel=1e-3)


def test_true_velocity_loop_equals_the_state_feedback():
    """velocity="true" reads (Δx2, ẋ2, ẍ2, Δx1, ẋ1) exactly: the command is −K x."""
    K = ah.sampled_gain(LAB, 3.2e12, delay=False)
    loop = ah.as_built(LAB, K, delay=False, velocity="true", substeps=2)
    x0 = np.asarray(ah.state_space(LAB).B[:, 1]) * 1e-3
    r = loop.simulate(5, x0=x0)
    xs = np.asarray(r["x"])[:: loop.substeps]
    np.testing.assert_allclose(np.asarray(r["u"])[:, 0], -(xs @ np.asarray(K)[0]), rtol=1e-10)


def test_errors():
    K = ah.lqr_gain(LAB, 3.2e12)
    with pytest.raises(ValueError, match="period"):
        ah.as_built(LAB, K, period=0.0, delay=False)
    with pytest.raises(ValueError, match="velocity"):
        ah.as_built(LAB, K, delay=False, velocity="observer")
    with pytest.raises(ValueError, match="delay"):
        ah.as_built(LAB, jnp.zeros((1, 6)), delay=False)
    with pytest.raises(ValueError, match="u_max"):
        ah.as_built(LAB, K, delay=False, u_max=-1.0)
    with pytest.raises(ValueError, match="washout"):
        ah.as_built(LAB, K, delay=False, washout=0.0)
    loop = ah.as_built(LAB, K, delay=False)
    with pytest.raises(ValueError, match="w must have shape"):
        loop.simulate(3, w=jnp.zeros(5))
    with pytest.raises(ValueError, match="substeps"):
        SampledLoop(np.eye(2), np.ones(2), np.ones(2), np.eye(2), np.eye(2), np.zeros((2, 1)),
                    np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2)),
                    period=0.01, substeps=0)  # fmt: skip
    unstable = ah.as_built(LAB, -50 * np.asarray(K), delay=False)
    with pytest.raises(ValueError, match="unstable"):
        unstable.check()


def test_step_phase_matters_only_with_integrated_velocities():
    """A step just after a sample and one just before differ little with exact velocities and a
    lot with trapezoid-integrated ones (the sampled acceleration jump); bad phases are refused."""
    K = ah.sampled_gain(LAB, 3.2e12, delay=True)
    spread = {}
    for vel in ("true", "integrated"):
        loop = ah.as_built(LAB, K, velocity=vel)
        os_ = []
        for phase in (0.0, 0.95):
            r = ah.as_built_step(LAB, loop, duration=4.0, phase=phase)
            assert float(r["truck"][0]) == pytest.approx(0.0, abs=1e-12)  # t = 0⁺
            os_.append(float(lti.step_info(r["t"], r["carbody"], 1.0)["overshoot_pct"]))
        spread[vel] = abs(os_[1] - os_[0])
    assert spread["true"] < 3.0 and spread["integrated"] > 20.0
    with pytest.raises(ValueError, match="phase"):
        ah.as_built_step(LAB, ah.as_built(LAB, K), phase=1.0)
