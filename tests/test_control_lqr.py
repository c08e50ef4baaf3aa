"""Tests for maglev_jax.control.lqr: CARE/LQR against SciPy and python-control, implicit
derivatives against finite differences, jit/vmap, errors, and a closed-form double integrator."""

import control
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg as sl

from maglev_jax.control import care, lqr

CASES = [(n, m, with_n) for n in (2, 4, 8) for m in (1, 2) for with_n in (False, True)]


def _system(n, m, with_n, seed=0):
    """Random (generically controllable) system; N small enough that [[Q, N], [N^T, R]] > 0."""
    rng = np.random.default_rng(seed + 100 * n + 10 * m + int(with_n))
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    L = rng.standard_normal((n, n))
    Q = L @ L.T / n + 0.5 * np.eye(n)
    M = rng.standard_normal((m, m))
    R = M @ M.T / m + 0.5 * np.eye(m)
    N = None
    if with_n:
        N = rng.standard_normal((n, m))
        # scale so that N R^-1 N^T <= Q / 4  (=> the joint weight is positive definite)
        lam = np.linalg.eigvalsh(Q).min()
        N *= 0.5 * np.sqrt(lam * np.linalg.eigvalsh(R).min()) / np.linalg.norm(N, 2)
        W = np.block([[Q, N], [N.T, R]])
        assert np.linalg.eigvalsh(W).min() > 0
    return A, B, Q, R, N


def _eig_match(E, E_ref):
    """Largest relative distance from each eigenvalue in E to the nearest one in E_ref."""
    E, E_ref = np.asarray(E), np.asarray(E_ref)
    d = np.abs(E[:, None] - E_ref[None, :]).min(axis=1)
    d_ref = np.abs(E_ref[:, None] - E[None, :]).min(axis=1)
    return max(d.max(), d_ref.max()) / np.abs(E_ref).max()


def _rel(x, y):
    return np.max(np.abs(np.asarray(x) - np.asarray(y))) / max(np.max(np.abs(y)), 1e-300)


@pytest.mark.parametrize("n,m,with_n", CASES)
def test_matches_scipy_and_control(n, m, with_n):
    A, B, Q, R, N = _system(n, m, with_n)
    K, S, E = lqr(A, B, Q, R, N)
    S_sp = sl.solve_continuous_are(A, B, Q, R, s=N)
    K_c, S_c, E_c = control.lqr(A, B, Q, R, N) if with_n else control.lqr(A, B, Q, R)
    assert K.shape == (m, n) and S.shape == (n, n) and E.shape == (n,)
    assert jnp.iscomplexobj(E)
    assert _rel(S, S_sp) < 1e-8
    assert _rel(S, S_c) < 1e-8
    assert _rel(K, K_c) < 1e-8
    assert _eig_match(E, E_c) < 1e-8
    assert _rel(care(A, B, Q, R, N), S_sp) < 1e-8
    assert np.all(np.asarray(E).real < 0)
    # Riccati residual at round-off
    Nz = np.zeros((n, m)) if N is None else N
    S_ = np.asarray(S)
    F = A.T @ S_ + S_ @ A - (S_ @ B + Nz) @ np.linalg.solve(R, B.T @ S_ + Nz.T) + Q
    assert np.max(np.abs(F)) < 1e-10 * max(1.0, np.max(np.abs(S_)))


def _objective(A, B, Q, R, N):
    K, S, _ = lqr(A, B, Q, R, N)
    return jnp.sum(K**2) + jnp.trace(S)


@pytest.mark.parametrize("n,m,with_n", [(2, 1, False), (4, 2, True), (3, 1, True)])
def test_gradient_matches_finite_differences(n, m, with_n):
    A, B, Q, R, N = _system(n, m, with_n, seed=7)
    if N is None:
        N = np.zeros((n, m))
    args = [A, B, Q, R, N]
    grads = jax.grad(_objective, argnums=(0, 1, 2, 3, 4))(*map(jnp.asarray, args))
    rng = np.random.default_rng(3)
    h = 1e-5
    for i, g in enumerate(grads):
        assert g.shape == args[i].shape
        for _ in range(3):
            D = rng.standard_normal(args[i].shape)
            if i in (2, 3):
                D = 0.5 * (D + D.T)  # Q and R perturbed symmetrically
            plus = list(args)
            minus = list(args)
            plus[i] = args[i] + h * D
            minus[i] = args[i] - h * D
            fd = (float(_objective(*plus)) - float(_objective(*minus))) / (2 * h)
            ad = float(jnp.sum(g * D))
            assert abs(ad - fd) <= 1e-6 * max(abs(fd), 1.0), (i, ad, fd)
    # Q and R gradients are symmetric (only the symmetric parts enter)
    np.testing.assert_allclose(grads[2], grads[2].T, atol=1e-12)
    np.testing.assert_allclose(grads[3], grads[3].T, atol=1e-12)


def _jvp_rel_error(solve, A, B, Q, R, N):
    """Relative difference between jax.jvp of a Riccati solver and the central difference along
    one random direction (symmetric dQ, dR)."""
    rng = np.random.default_rng(5)
    dA, dB, dN = (rng.standard_normal(x.shape) for x in (A, B, N))
    dQ, dR = (0.5 * (D + D.T) for D in (rng.standard_normal(Q.shape), rng.standard_normal(R.shape)))
    S, dS = jax.jvp(solve, (A, B, Q, R, N), (dA, dB, dQ, dR, dN))
    h = 1e-6
    S_p = solve(A + h * dA, B + h * dB, Q + h * dQ, R + h * dR, N + h * dN)
    S_m = solve(A - h * dA, B - h * dB, Q - h * dQ, R - h * dR, N - h * dN)
    return _rel(dS, (S_p - S_m) / (2 * h))


def test_care_jvp_solves_linearised_riccati():
    """jvp of care is the dS of the linearised residual: F(S + h dS; p + h dp) = O(h^2)."""
    assert _jvp_rel_error(care, *_system(4, 2, True, seed=11)) < 1e-6


def test_jit_and_vmap_match_loop():
    n, m = 4, 2
    systems = [_system(n, m, True, seed=s) for s in range(5)]
    A, B, Q, R, N = (np.stack([s[i] for s in systems]) for i in range(5))
    Kb, Sb, Eb = jax.jit(jax.vmap(lqr))(A, B, Q, R, N)
    assert Kb.shape == (5, m, n) and Sb.shape == (5, n, n) and Eb.shape == (5, n)
    for j, sysj in enumerate(systems):
        K, S, E = lqr(*sysj)
        np.testing.assert_allclose(Kb[j], K, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(Sb[j], S, rtol=1e-10, atol=1e-12)
        assert _eig_match(Eb[j], E) < 1e-9
    Kj, Sj, _ = jax.jit(lqr)(*systems[0])
    np.testing.assert_allclose(Kj, lqr(*systems[0])[0], rtol=1e-12, atol=1e-13)
    # gradients vmap too
    g = jax.vmap(jax.grad(_objective))(A, B, Q, R, N)
    np.testing.assert_allclose(g[1], jax.grad(_objective)(*systems[1]), rtol=1e-9, atol=1e-12)


def test_not_stabilisable_raises():
    A = np.array([[1.0, 0.0], [0.0, -1.0]])  # unstable mode x1 not reached by the input
    B = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="not stabilis"):
        lqr(A, B, np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match="not stabilis"):
        care(A, B, np.eye(2), np.eye(1))
    # under jit no error, but E shows the unstable closed loop
    _, _, E = jax.jit(lqr)(A, B, jnp.eye(2), jnp.eye(1))
    assert np.any(np.asarray(E).real >= 0) or not np.all(np.isfinite(np.asarray(E)))


def test_imaginary_axis_hamiltonian_raises():
    # undamped oscillator, not weighted by Q at all and with no input: eigenvalues +-i stay
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    B = np.zeros((2, 1))
    with pytest.raises(ValueError, match="stabilis"):
        lqr(A, B, np.zeros((2, 2)), np.eye(1))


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
        (dict(A=np.array([[np.nan, 0.0], [0.0, 1.0]])), "A"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, name):
    args = dict(A=np.eye(2), B=np.ones((2, 1)), Q=np.eye(2), R=np.eye(1), N=None)
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        lqr(**args)


def test_no_state_or_no_input_raises_naming_it():
    with pytest.raises(ValueError, match=r"^A must have at least one state \(n >= 1\)"):
        care(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((0, 0)), np.eye(1))
    with pytest.raises(ValueError, match=r"^A must have at least one state"):
        lqr(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)))
    with pytest.raises(ValueError, match=r"^B must have at least one input column \(m >= 1\)"):
        care(-np.eye(2), np.zeros((2, 0)), np.eye(2), np.zeros((0, 0)))
    with pytest.raises(ValueError, match=r"^B must have at least one input column"):
        lqr(-np.eye(2), np.zeros((2, 0)), np.eye(2), np.zeros((0, 0)))


def test_state_count_above_the_limit_raises_before_allocating():
    import importlib

    # the package's ``lqr`` attribute is the function; the module holds the limit
    lqr_module = importlib.import_module("maglev_jax.control.lqr")
    limit = lqr_module.MAX_STATES
    assert limit == 50
    n = limit + 1
    A, B, Q, R = -np.eye(n), np.ones((n, 1)), np.eye(n), np.eye(1)
    msg = (
        rf"^A has n = {n} states, above MAX_STATES = {limit}.*{n * n} × {n * n}.*"
        r"solve_continuous_are"
    )
    with pytest.raises(ValueError, match=msg):
        care(A, B, Q, R)
    with pytest.raises(ValueError, match=msg):
        lqr(A, B, Q, R)
    # a shape check: also under jit, where value checks are skipped
    with pytest.raises(ValueError, match=msg):
        jax.jit(care)(A, B, Q, R)
    # n = 421 (a 250 GB Kronecker matrix) is refused at once, not attempted
    big = 421
    with pytest.raises(ValueError, match=r"n = 421 states.*177241 × 177241"):
        care(np.eye(big), np.ones((big, 1)), np.eye(big), np.eye(1))
    # at the limit it still solves (against SciPy)
    rng = np.random.default_rng(3)
    A = rng.standard_normal((limit, limit)) - 8.0 * np.eye(limit)
    B = rng.standard_normal((limit, 2))
    S = care(A, B, np.eye(limit), np.eye(2))
    assert _rel(S, sl.solve_continuous_are(A, B, np.eye(limit), np.eye(2))) < 1e-8


def test_non_symmetric_R_raises():
    with pytest.raises(ValueError, match=r"^R must be symmetric"):
        lqr(np.eye(2), np.eye(2), np.eye(2), np.array([[1.0, 0.3], [0.0, 1.0]]))


@pytest.mark.parametrize("q,r", [(1.0, 1.0), (4.0, 0.25), (100.0, 2.0)])
def test_double_integrator_closed_form(q, r):
    """x'' = u, Q = diag(q, 0), R = r:  K = [sqrt(q/r), sqrt(2 sqrt(q/r))]."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K, S, E = lqr(A, B, np.diag([q, 0.0]), np.array([[r]]))
    w = np.sqrt(q / r)
    np.testing.assert_allclose(K, [[w, np.sqrt(2 * w)]], rtol=1e-10)
    # S = r [[w sqrt(2w), w], [w, sqrt(2w)]]
    np.testing.assert_allclose(
        S, r * np.array([[w * np.sqrt(2 * w), w], [w, np.sqrt(2 * w)]]), rtol=1e-10
    )
    # closed-loop poles: s^2 + sqrt(2w) s + w = 0  (damping ratio 1/sqrt 2)
    zeta = -np.asarray(E).real / np.abs(np.asarray(E))
    np.testing.assert_allclose(zeta, 1 / np.sqrt(2), rtol=1e-10)
    np.testing.assert_allclose(np.abs(np.asarray(E)), np.sqrt(w), rtol=1e-10)


def test_mass_spring_scalar_inputs():
    """m x'' + k x = u with scalar R and vector B (m = 1); matches python-control."""
    mass, k = 2.0, 50.0
    A = np.array([[0.0, 1.0], [-k / mass, 0.0]])
    b = np.array([0.0, 1.0 / mass])
    K, S, E = lqr(A, b, np.diag([10.0, 1.0]), 0.1)
    K_c, S_c, _ = control.lqr(A, b[:, None], np.diag([10.0, 1.0]), 0.1)
    assert _rel(K, K_c) < 1e-10 and _rel(S, S_c) < 1e-10


def test_badly_scaled_system_is_balanced_internally():
    # Nagai's MLU001 in raw SI units: A spans ~1e-6 (A0/m) to ~1e8 (A0/Cs); without balancing
    # the sign-function iteration reports "not stabilising"
    from maglev_jax.models import active_heave

    p = active_heave.Params.mlu001()
    sys = active_heave.state_space(p)
    A, Bu = np.asarray(sys.A), np.asarray(sys.B[:, :1])
    for H in (1e12, 1e14):
        Q, R, _ = (np.asarray(M) for M in active_heave.performance_weights(p, H))
        K, S, E = lqr(A, Bu, Q, R)
        K_ref, S_ref, _ = control.lqr(A, Bu, Q, R)
        np.testing.assert_allclose(K, K_ref, rtol=1e-7)
        np.testing.assert_allclose(S, S_ref, rtol=1e-6, atol=1e-9 * np.max(np.abs(S_ref)))
        assert np.all(np.real(E) < 0)
    # a random system made badly scaled by a similarity transform gives the same gain
    rng = np.random.default_rng(3)
    A0 = rng.normal(size=(4, 4)) - 2 * np.eye(4)
    B0 = rng.normal(size=(4, 1))
    d = np.array([1e-5, 1.0, 1e4, 1e7])
    A1, B1 = A0 * d[None, :] / d[:, None], B0 / d[:, None]
    Q1 = np.diag(d**2)  # x = D x~: the same cost in the new coordinates
    K0, *_ = lqr(A0, B0, np.eye(4), np.eye(1))
    K1, *_ = lqr(A1, B1, Q1, np.eye(1))
    np.testing.assert_allclose(K1 / d[None, :], K0, rtol=1e-8)
