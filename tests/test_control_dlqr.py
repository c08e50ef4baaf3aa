"""Tests for maglev_jax.control.dlqr: DARE/DLQR against SciPy and python-control, Van Loan's cost
discretisation against quadrature and simulation, the sampled-data LQR's dt -> 0 limit (with and
without a sample of delay), implicit derivatives against finite differences, jit/vmap, errors, and
a badly scaled state."""

import control
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sl
import scipy.signal as ss

# the continuous test systems (Q, R > 0, [[Q, N], [Nᵀ, R]] > 0) and comparisons of the CARE tests
from test_control_lqr import _eig_match, _jvp_rel_error, _rel
from test_control_lqr import _system as _continuous

from maglev_jax.control import dare, discretize_lq, dlqr, dlqr_continuous_cost, lqr

CASES = [(n, m, with_n) for n in (2, 4, 8) for m in (1, 2) for with_n in (False, True)]


def _system(n, m, with_n, seed=0, dt=0.1):
    """A random continuous system sampled (zero-order hold) at dt: a sensible z-plane spectrum
    (some poles outside the unit circle, none at the origin), generically controllable."""
    Ac, Bc, Q, R, N = _continuous(n, m, with_n, seed)
    Ad, Bd, *_ = ss.cont2discrete((Ac, Bc, np.eye(n), np.zeros((n, m))), dt, method="zoh")
    return Ad, Bd, Q, R, N


# ---------------------------------------------------------------------------------------------
# DARE / DLQR against SciPy and python-control
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n,m,with_n", CASES)
def test_matches_scipy_and_control(n, m, with_n):
    A, B, Q, R, N = _system(n, m, with_n)
    K, S, E = dlqr(A, B, Q, R, N)
    S_sp = sl.solve_discrete_are(A, B, Q, R, s=N)
    K_c, S_c, E_c = control.dlqr(A, B, Q, R, N) if with_n else control.dlqr(A, B, Q, R)
    assert K.shape == (m, n) and S.shape == (n, n) and E.shape == (n,)
    assert jnp.iscomplexobj(E)
    assert _rel(S, S_sp) < 1e-8
    assert _rel(S, S_c) < 1e-8
    assert _rel(K, K_c) < 1e-8
    assert _eig_match(E, E_c) < 1e-8
    assert _rel(dare(A, B, Q, R, N), S_sp) < 1e-8
    assert np.all(np.abs(np.asarray(E)) < 1)
    Nz = np.zeros((n, m)) if N is None else N
    S_ = np.asarray(S)
    F = (
        A.T @ S_ @ A
        - (A.T @ S_ @ B + Nz) @ np.linalg.solve(R + B.T @ S_ @ B, B.T @ S_ @ A + Nz.T)
        + Q
        - S_
    )
    assert np.max(np.abs(F)) < 1e-10 * max(1.0, np.max(np.abs(S_)))


def test_slow_poles_near_the_unit_circle():
    """dt = 1e-4 puts the open-loop poles at |z| ~ 0.9999: the doubling still converges."""
    A, B, Q, R, N = _system(4, 1, True, dt=1e-4)
    K, S, E = dlqr(A, B, Q, R, N)
    assert _rel(S, sl.solve_discrete_are(A, B, Q, R, s=N)) < 1e-8
    assert np.abs(np.asarray(E)).max() > 0.999


def test_scalar_input_and_vector_B():
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    b = np.array([0.005, 0.1])
    K, S, _ = dlqr(A, b, np.eye(2), 0.5)
    K_c, S_c, _ = control.dlqr(A, b[:, None], np.eye(2), 0.5)
    assert _rel(K, K_c) < 1e-10 and _rel(S, S_c) < 1e-10


# ---------------------------------------------------------------------------------------------
# Van Loan's discretisation of plant and cost
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n,m,with_n", [(2, 1, False), (4, 2, True), (8, 1, True)])
def test_discretize_lq_matches_cont2discrete_and_quadrature(n, m, with_n):
    A, B, Q, R, N = _continuous(n, m, with_n, seed=1)
    dt = 0.05
    Ad, Bd, Qd, Rd, Nd = discretize_lq(A, B, Q, R, N, dt)
    Ad_s, Bd_s, *_ = ss.cont2discrete((A, B, np.eye(n), np.zeros((n, m))), dt, method="zoh")
    assert _rel(Ad, Ad_s) < 1e-10 and _rel(Bd, Bd_s) < 1e-10
    Nz = np.zeros((n, m)) if N is None else N
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W = np.block([[Q, Nz], [Nz.T, R]])

    def integrand(t):
        E = sl.expm(F * t)
        return E.T @ W @ E

    Wd, _ = si.quad_vec(integrand, 0.0, dt, epsabs=1e-15, epsrel=1e-13)
    assert _rel(Qd, Wd[:n, :n]) < 1e-8
    assert _rel(Rd, Wd[n:, n:]) < 1e-8
    assert _rel(Nd, Wd[:n, n:]) < 1e-8
    np.testing.assert_array_equal(Qd, np.asarray(Qd).T)
    np.testing.assert_array_equal(Rd, np.asarray(Rd).T)


def test_discretized_cost_equals_continuous_cost_along_a_trajectory():
    """Sum of the stage costs = the continuous cost of a piecewise-constant input, integrated
    independently (solve_ivp with the cost as an extra state)."""
    n, m = 3, 2
    A, B, Q, R, N = _continuous(n, m, True, seed=2)
    dt, steps = 0.1, 12
    Ad, Bd, Qd, Rd, Nd = (np.asarray(X) for X in discretize_lq(A, B, Q, R, N, dt))
    rng = np.random.default_rng(4)
    u = rng.standard_normal((steps, m))
    x0 = rng.standard_normal(n)
    x, J_d = x0.copy(), 0.0
    for k in range(steps):
        J_d += x @ Qd @ x + u[k] @ Rd @ u[k] + 2 * x @ Nd @ u[k]
        x = Ad @ x + Bd @ u[k]
    z, J_c = x0.copy(), 0.0
    for k in range(steps):
        uk = u[k]

        def rhs(_, y, uk=uk):
            xx = y[:n]
            return np.concatenate([A @ xx + B @ uk, [xx @ Q @ xx + uk @ R @ uk + 2 * xx @ N @ uk]])

        sol = si.solve_ivp(
            rhs, (0.0, dt), np.concatenate([z, [0.0]]), method="DOP853", rtol=1e-12, atol=1e-14
        )
        z, J_c = sol.y[:n, -1], J_c + sol.y[n, -1]
    assert abs(J_d - J_c) < 1e-9 * abs(J_c)
    assert _rel(x, z) < 1e-9


def test_discretize_lq_without_N_and_dt_validation():
    A, B, Q, R, _ = _continuous(2, 1, False)
    out = discretize_lq(A, B, Q, R, None, 0.01)
    out0 = discretize_lq(A, B, Q, R, np.zeros((2, 1)), 0.01)
    for X, Y in zip(out, out0, strict=True):
        np.testing.assert_array_equal(X, Y)
    for bad in (0.0, -0.1, np.nan):
        with pytest.raises(ValueError, match=r"^dt\b"):
            discretize_lq(A, B, Q, R, None, bad)
        with pytest.raises(ValueError, match=r"^dt\b"):
            dlqr_continuous_cost(A, B, Q, R, None, bad)
    with pytest.raises(ValueError, match=r"^dt must be a scalar"):
        discretize_lq(A, B, Q, R, None, np.array([0.1, 0.2]))


# ---------------------------------------------------------------------------------------------
# the sampled-data LQR
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n,m,with_n", [(2, 1, False), (4, 2, True)])
def test_sampled_data_lqr_tends_to_continuous_lqr(n, m, with_n):
    A, B, Q, R, N = _continuous(n, m, with_n, seed=3)
    K_c, S_c, E_c = lqr(A, B, Q, R, N)
    diffs, diffs_delay = [], []
    for dt in (1e-2, 1e-3, 1e-4):
        K, S, E = dlqr_continuous_cost(A, B, Q, R, N, dt)
        assert K.shape == (m, n) and np.all(np.abs(np.asarray(E)) < 1)
        diffs.append(_rel(K, K_c))
        Kd, Sd, Ed = dlqr_continuous_cost(A, B, Q, R, N, dt, delay=True)
        assert Kd.shape == (m, n + m) and Sd.shape == (n + m, n + m) and Ed.shape == (n + m,)
        assert np.all(np.abs(np.asarray(Ed)) < 1)
        diffs_delay.append(_rel(Kd[:, :n], K_c))
    # O(dt): each tenfold smaller step brings the gain ~tenfold closer
    for d in (diffs, diffs_delay):
        assert d[0] < 0.1
        assert 7 < d[0] / d[1] < 14 and 7 < d[1] / d[2] < 14, d
    # the cost-to-go tends to the continuous one, the poles to exp(E_c dt)
    K, S, E = dlqr_continuous_cost(A, B, Q, R, N, 1e-4)
    assert _rel(S, S_c) < 1e-3
    assert _eig_match(np.log(np.asarray(E)) / 1e-4, E_c) < 1e-3


def _augmented_reference(A, B, Q, R, N, dt):
    """The delay design, built independently with SciPy (expm, cont2discrete, quad_vec,
    solve_discrete_are)."""
    n, m = B.shape
    Nz = np.zeros((n, m)) if N is None else N
    Ad, Bd, *_ = ss.cont2discrete((A, B, np.eye(n), np.zeros((n, m))), dt, method="zoh")
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W = np.block([[Q, Nz], [Nz.T, R]])
    Wa, _ = si.quad_vec(lambda t: sl.expm(F.T * t) @ W @ sl.expm(F * t), 0.0, dt, epsrel=1e-13)
    Wa = 0.5 * (Wa + Wa.T)
    Aa = np.block([[Ad, Bd], [np.zeros((m, n + m))]])
    Ba = np.vstack([np.zeros((n, m)), np.eye(m)])
    Qa, Na, Ra = Aa.T @ Wa @ Aa, Aa.T @ Wa @ Ba, Ba.T @ Wa @ Ba
    Qa = 0.5 * (Qa + Qa.T)
    S = sl.solve_discrete_are(Aa, Ba, Qa, Ra, s=Na)
    K = np.linalg.solve(Ra + Ba.T @ S @ Ba, Ba.T @ S @ Aa + Na.T)
    return K, S, np.linalg.eigvals(Aa - Ba @ K)


@pytest.mark.parametrize("n,m,with_n", [(2, 1, False), (4, 2, True)])
def test_delay_design_matches_scipy_construction(n, m, with_n):
    A, B, Q, R, N = _continuous(n, m, with_n, seed=5)
    dt = 0.02
    K, S, E = dlqr_continuous_cost(A, B, Q, R, N, dt, delay=True)
    K_ref, S_ref, E_ref = _augmented_reference(A, B, Q, R, N, dt)
    assert _rel(K, K_ref) < 1e-8
    assert _rel(S, S_ref) < 1e-8
    assert _eig_match(E, E_ref) < 1e-8
    # the delay costs something: the predicted cost from [x0; 0] exceeds the delay-free one
    # (S_delay also counts the fixed first stage, which equals x0' Qd x0 here)
    _, S0, _ = dlqr_continuous_cost(A, B, Q, R, N, dt)
    x0 = np.ones(n)
    xi0 = np.concatenate([x0, np.zeros(m)])
    Qd = np.asarray(discretize_lq(A, B, Q, R, N, dt)[2])
    assert xi0 @ np.asarray(S) @ xi0 + x0 @ Qd @ x0 > x0 @ np.asarray(S0) @ x0


# ---------------------------------------------------------------------------------------------
# derivatives, jit, vmap
# ---------------------------------------------------------------------------------------------


def _fd_check(f, args, argnums, rng, h=1e-6, rtol=1e-5, symmetric=()):
    grads = jax.jit(jax.grad(f, argnums=argnums))(*map(jnp.asarray, args))
    for i, g in zip(argnums, grads, strict=True):
        assert np.shape(g) == np.shape(args[i])
        for _ in range(2):
            D = rng.standard_normal(np.shape(args[i]))
            if i in symmetric:
                D = 0.5 * (D + D.T)
            plus, minus = list(args), list(args)
            plus[i] = args[i] + h * D
            minus[i] = args[i] - h * D
            fd = (float(f(*plus)) - float(f(*minus))) / (2 * h)
            ad = float(jnp.sum(g * D))
            assert abs(ad - fd) <= rtol * max(abs(fd), 1e-3), (i, ad, fd)
    return grads


def test_dlqr_gradient_matches_finite_differences():
    A, B, Q, R, N = _system(4, 2, True, seed=7)

    def f(A, B, Q, R, N):
        K, S, _ = dlqr(A, B, Q, R, N)
        return jnp.sum(K**2) + jnp.trace(S)

    grads = _fd_check(
        f, [A, B, Q, R, N], (0, 1, 2, 3, 4), np.random.default_rng(3), symmetric=(2, 3)
    )
    np.testing.assert_allclose(grads[2], grads[2].T, atol=1e-12)
    np.testing.assert_allclose(grads[3], grads[3].T, atol=1e-12)


def test_dare_jvp_solves_linearised_riccati():
    """The Stein-equation JVP (the derivation in the module docstring) against central FD."""
    assert _jvp_rel_error(dare, *_system(4, 2, True, seed=11)) < 1e-6


@pytest.mark.parametrize("delay", [False, True])
def test_sampled_data_gradient_incl_dt_matches_finite_differences(delay):
    A, B, Q, R, N = _continuous(3, 1, True, seed=9)
    dt = 0.05

    def f(A, B, Q, R, N, dt):
        K, S, _ = dlqr_continuous_cost(A, B, Q, R, N, dt, delay=delay)
        return jnp.sum(K**2) + jnp.trace(S)

    # h = 1e-5: the delay design's S is ill-conditioned (cond ~ 1e20, a zero closed-loop pole),
    # so f carries ~1e-13 relative round-off, which h = 1e-6 would amplify to ~1e-6
    _fd_check(
        f,
        [A, B, Q, R, N, dt],
        (0, 1, 2, 3, 4, 5),
        np.random.default_rng(8),
        h=1e-5,
        symmetric=(2, 3),
    )


def test_jit_and_vmap_match_loop():
    A, B, Q, R, N = _continuous(4, 2, True, seed=13)
    dts = jnp.array([1e-3, 1e-2, 5e-2])
    f = jax.jit(jax.vmap(lambda dt: dlqr_continuous_cost(A, B, Q, R, N, dt)))
    Kb, Sb, Eb = f(dts)
    assert Kb.shape == (3, 2, 4) and Sb.shape == (3, 4, 4) and Eb.shape == (3, 4)
    for j, dt in enumerate(np.asarray(dts)):
        K, S, E = dlqr_continuous_cost(A, B, Q, R, N, float(dt))
        np.testing.assert_allclose(Kb[j], K, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(Sb[j], S, rtol=1e-9, atol=1e-12)
    # vmap over a Q scale, delay design, and gradients under vmap
    scales = jnp.array([0.5, 1.0, 4.0])
    g = jax.jit(jax.vmap(lambda s: dlqr_continuous_cost(A, B, s * Q, R, N, 0.01, delay=True)[0]))
    Kd = g(scales)
    np.testing.assert_allclose(
        Kd[2], dlqr_continuous_cost(A, B, 4.0 * Q, R, N, 0.01, delay=True)[0], rtol=1e-9
    )
    dK = jax.jit(
        jax.vmap(jax.grad(lambda dt: jnp.sum(dlqr_continuous_cost(A, B, Q, R, N, dt)[0])))
    )(dts)
    assert dK.shape == (3,) and np.all(np.isfinite(dK))


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------


def test_not_stabilisable_raises():
    A = np.array([[1.2, 0.0], [0.0, 0.5]])  # unstable mode x1 not reached by the input
    B = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="not stabilis"):
        dlqr(A, B, np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match="not stabilis"):
        dare(A, B, np.eye(2), np.eye(1))
    Ac = np.array([[1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(ValueError, match="not stabilis"):
        dlqr_continuous_cost(Ac, B, np.eye(2), np.eye(1), None, 0.1)
    # under jit no error, but E (or S) shows it
    _, S, E = jax.jit(dlqr)(A, B, jnp.eye(2), jnp.eye(1))
    assert np.any(np.abs(np.asarray(E)) >= 1) or not np.all(np.isfinite(np.asarray(S)))


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(A=np.ones((2, 3))), "A"),
        (dict(B=np.ones((3, 1))), "B"),
        (dict(Q=np.eye(3)), "Q"),
        (dict(Q=np.array([[1.0, 0.5], [0.0, 1.0]])), "Q"),
        (dict(R=np.eye(2)), "R"),
        (dict(R=np.array([[-1.0]])), "R"),
        (dict(R=np.array([[0.0]])), "R"),
        (dict(N=np.ones((2, 2))), "N"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, name):
    args = dict(A=0.9 * np.eye(2), B=np.ones((2, 1)), Q=np.eye(2), R=np.eye(1), N=None)
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        dlqr(**args)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        dlqr_continuous_cost(**args, dt=0.1)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        discretize_lq(**args, dt=0.1)
    if kwargs.get("A") is not None:  # shape errors also under jit
        with pytest.raises(ValueError, match=rf"^{name}\b"):
            jax.jit(dlqr)(args["A"], args["B"], args["Q"], args["R"])


def test_state_count_limit_names_the_discrete_solver():
    n = 51
    with pytest.raises(ValueError, match=r"^A has n = 51 states.*dlqr/dare.*solve_discrete_are"):
        dare(0.5 * np.eye(n), np.ones((n, 1)), np.eye(n), np.eye(1))
    # the delay design's augmented state counts: 49 states + 2 inputs = 51
    with pytest.raises(ValueError, match=r"^A has n = 51 states"):
        dlqr_continuous_cost(
            -np.eye(49), np.ones((49, 2)), np.eye(49), np.eye(2), None, 0.1, delay=True
        )


# ---------------------------------------------------------------------------------------------
# badly scaled states
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("delay", [False, True])
def test_badly_scaled_state_agrees_with_scipy(delay):
    """One state in units 1e8 times smaller (a pneumatic pressure in Pa beside metres): the same
    problem in scaled coordinates x = D x~ gives the same gain, K1 = K0 D, and matches SciPy on
    the well-scaled problem."""
    A0, B0, Q0, R0, N0 = _continuous(4, 1, True, seed=17)
    d = np.array([1.0, 1.0, 1.0, 1e8])
    A1, B1 = A0 * d[None, :] / d[:, None], B0 / d[:, None]
    Q1, N1 = Q0 * d[:, None] * d[None, :], N0 * d[:, None]
    dt = 0.01
    K1, S1, E1 = dlqr_continuous_cost(A1, B1, Q1, R0, N1, dt, delay=delay)
    if delay:
        K_ref, S_ref, E_ref = _augmented_reference(A0, B0, Q0, R0, N0, dt)
        da = np.concatenate([d, np.ones(1)])
    else:
        Ad, Bd, Qd, Rd, Nd = (np.asarray(X) for X in discretize_lq(A0, B0, Q0, R0, N0, dt))
        K_ref, S_ref, E_ref = control.dlqr(Ad, Bd, Qd, Rd, Nd)
        assert _rel(S_ref, sl.solve_discrete_are(Ad, Bd, Qd, Rd, s=Nd)) < 1e-10
        da = d
    np.testing.assert_allclose(np.asarray(K1) / da[None, :], K_ref, rtol=1e-8)
    assert _rel(np.asarray(S1) / da[:, None] / da[None, :], S_ref) < 1e-8
    assert _eig_match(E1, E_ref) < 1e-8
    # and directly on the badly scaled discrete problem
    if not delay:
        Ad1, Bd1, Qd1, Rd1, Nd1 = discretize_lq(A1, B1, Q1, R0, N1, dt)
        K2, _, _ = dlqr(Ad1, Bd1, Qd1, Rd1, Nd1)
        np.testing.assert_allclose(np.asarray(K2) / d[None, :], K_ref, rtol=1e-8)
