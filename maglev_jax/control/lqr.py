r"""Continuous-time linear-quadratic regulator and algebraic Riccati equation, in pure JAX.

Problem (python-control's :func:`control.lqr` conventions): for :math:`\dot x = A x + B u`
minimise

.. math::

    J = \int_0^\infty \left( x^\top Q x + u^\top R u + 2 x^\top N u \right) dt

with state feedback :math:`u = -K x`,

.. math::

    K = R^{-1} (B^\top S + N^\top),

where :math:`S = S^\top` is the *stabilising* solution of the continuous algebraic Riccati
equation (CARE)

.. math::

    F(S) \equiv A^\top S + S A - (S B + N) R^{-1} (B^\top S + N^\top) + Q = 0,

i.e. the one for which every eigenvalue :math:`E` of :math:`A - B K` has :math:`\mathrm{Re}\,E < 0`.
Shapes: ``A`` (n, n), ``B`` (n, m), ``Q`` (n, n), ``R`` (m, m), ``N`` (n, m); units are whatever
the model's state and input use (``K`` maps state units to input units). Only the symmetric parts
of ``Q`` and ``R`` are used (the cost sees nothing else), so gradients with respect to them are
symmetric.

Method (forward).

1. Cross term removed: with :math:`\tilde A = A - B R^{-1} N^\top`,
   :math:`\tilde Q = Q - N R^{-1} N^\top` the CARE becomes
   :math:`\tilde A^\top S + S \tilde A - S G S + \tilde Q = 0`, :math:`G = B R^{-1} B^\top`.
2. Hamiltonian :math:`H = \begin{bmatrix} \tilde A & -G \\ -\tilde Q & -\tilde A^\top
   \end{bmatrix}`; its stable invariant subspace is :math:`\mathrm{span}[I; S]`. That subspace is
   the null space of :math:`W + I` with :math:`W = \mathrm{sign}(H)`, computed by the Newton
   iteration with determinant scaling (Byers 1987)

   .. math::

       Z_0 = H, \qquad c_k = |\det Z_k|^{1/(2n)}, \qquad
       Z_{k+1} = \tfrac12 \left( Z_k / c_k + c_k Z_k^{-1} \right),

   run in a bounded ``lax.while_loop``. Then :math:`S` is the least-squares solution of
   :math:`\begin{bmatrix} W_{12} \\ W_{22} + I \end{bmatrix} S
   = -\begin{bmatrix} W_{11} + I \\ W_{21} \end{bmatrix}`, symmetrised (Roberts 1980;
   Gardiner & Laub 1986).
3. Two Newton–Kleinman steps (Kleinman 1968) polish it to round-off:
   :math:`A_{cl}^\top \Delta S + \Delta S A_{cl} = -F(S)`, :math:`S \leftarrow S + \Delta S`, each
   Lyapunov equation solved in Kronecker form
   :math:`(I \otimes A_{cl}^\top + A_{cl}^\top \otimes I)\,\mathrm{vec}\,\Delta S
   = -\mathrm{vec}\,F(S)` — an :math:`n^2 \times n^2` dense solve, intended for n ≲ 10 (the
   size of the suspension/levitation models here) and refused above :data:`MAX_STATES` = 50
   states (its memory grows as n⁴: 50 MB at n = 50, 800 MB at n = 100; use
   ``scipy.linalg.solve_continuous_are`` outside jit for large models). A step is kept only if
   it is finite and does not increase the residual.

Why not Laub's Schur method (what SciPy and SLICOT use)? JAX has no *ordered* real Schur
decomposition, and ``eig``-based subspace selection is neither jit/vmap-friendly on every backend
nor well conditioned. The sign-function iteration uses only matrix inverses and products, so it
is pure, jit-, vmap- and (through the rule below) grad-safe on CPU and GPU; its accuracy loss on
ill-conditioned Hamiltonians is repaired by the Newton–Kleinman steps.

Derivatives. :func:`care` carries a ``jax.custom_jvp`` from the implicit function theorem on
:math:`F(S; A, B, Q, R, N) = 0`. Differentiating, with :math:`A_{cl} = A - B K`,

.. math::

    A_{cl}^\top dS + dS\, A_{cl} + dA^\top S + S\, dA - (S\, dB + dN) K
    - K^\top (dB^\top S + dN^\top) + K^\top dR\, K + dQ = 0,

a Lyapunov equation for :math:`dS` (solvable because :math:`A_{cl}` is Hurwitz). ``K`` and ``E``
then differentiate through ordinary JAX operations (``E`` through ``jnp.linalg.eigvals``, whose
JVP assumes distinct eigenvalues). The forward iteration is never differentiated.

Errors. Bad shapes, no state (n = 0), no input (m = 0) or more than :data:`MAX_STATES` states
raise ``ValueError`` always (shapes are static, so also under ``jit``). With concrete inputs,
a non-symmetric ``Q`` or ``R``, a ``R`` that is not positive definite, or a result that is not
stabilising (``(A, B)`` not stabilisable, or ``H``
with eigenvalues on the imaginary axis) raise ``ValueError`` naming the argument or the cause.
Under ``jit``/``vmap``/``grad`` only the shape checks run: a failed problem then returns a ``K``
and ``S`` that may be non-finite or non-stabilising, and ``E`` (or ``S``'s finiteness) shows it —
check ``jnp.all(E.real < 0)`` downstream.

References:
    D. L. Kleinman, "On an iterative technique for Riccati equation computations", IEEE TAC 13
    (1968) 114–115.
    J. D. Roberts, "Linear model reduction and solution of the algebraic Riccati equation by use
    of the sign function", Int. J. Control 32 (1980) 677–687.
    J. D. Gardiner, A. J. Laub, "A generalization of the matrix-sign-function solution for
    algebraic Riccati equations", Int. J. Control 44 (1986) 823–832.
    R. Byers, "Solving the algebraic Riccati equation with the matrix sign function", Linear
    Algebra Appl. 85 (1987) 267–279.
    C. Kenney, A. J. Laub, "The matrix sign function", IEEE TAC 40 (1995) 1330–1348.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .._checks import check_finite, is_concrete
from .._linalg import balance

__all__ = ["lqr", "care", "SIGN_MAX_ITER", "NEWTON_KLEINMAN_STEPS", "MAX_STATES"]

#: Upper bound on the sign-function Newton iterations (they converge in ~10–20 when scaled).
SIGN_MAX_ITER = 100
#: Newton–Kleinman refinement steps after the sign-function solution.
NEWTON_KLEINMAN_STEPS = 2
#: Largest state count n that :func:`care` / :func:`lqr` accept. The Lyapunov solves of the
#: Newton–Kleinman steps and of the derivative rule (``_lyap``) build the dense n² × n² Kronecker
#: matrix, n⁴ float64 entries: 50 MB at n = 50 (measured on CPU, one ``care`` call: peak memory
#: about 135 MB above that of an n = 4 call; n = 64: 134 MB matrix, about 290 MB above; n = 100:
#: 800 MB, about 2 GB; n = 421 would need a 250 GB matrix). ``vmap`` multiplies it by the batch.
MAX_STATES = 50
# Relative tolerance for the symmetry checks of Q and R.
_SYM_RTOL = 1e-8
# The out-of-jit solver that the MAX_STATES message points to.
_CARE_ALTERNATIVE = "scipy.linalg.solve_continuous_are(A, B, Q, R, s=N) (or control.lqr)"


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------


def _prepare(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    N: Any,
    *,
    who: str = "lqr/care",
    alternative: str = _CARE_ALTERNATIVE,
):
    """Convert to a common float dtype, check shapes (always) and values (when concrete).

    ``who`` names the caller and ``alternative`` the out-of-jit solver in the messages (the
    discrete-time :mod:`~maglev_jax.control.dlqr` passes its own)."""
    arrays = [jnp.asarray(x) for x in (A, B, Q, R) + (() if N is None else (N,))]
    dt = jnp.result_type(*arrays, float)
    if jnp.issubdtype(dt, jnp.complexfloating):
        raise TypeError(f"{who} support real matrices only")
    A, B, Q, R = (x.astype(dt) for x in arrays[:4])
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square (n, n) matrix; got shape {A.shape}")
    n = A.shape[0]
    if n == 0:
        raise ValueError("A must have at least one state (n >= 1); got shape (0, 0)")
    if n > MAX_STATES:
        raise ValueError(
            f"A has n = {n} states, above MAX_STATES = {MAX_STATES} for {who}: its Lyapunov "
            f"solves build a dense n² × n² = {n * n} × {n * n} matrix ({n**4 * 8 / 1e9:.3g} GB "
            f"in float64, several times that at peak). Outside jit use {alternative}, or reduce "
            "the model"
        )
    if B.ndim == 1 and B.shape[0] == n:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(
            f"B must have shape (n, m) with n = {n} rows (A is {n}x{n}); got {B.shape}"
        )
    m = B.shape[1]
    if m == 0:
        raise ValueError(
            f"B must have at least one input column (m >= 1); got shape {B.shape} (no input: "
            "there is nothing to design, and R would be 0 × 0)"
        )
    if Q.shape != (n, n):
        raise ValueError(f"Q must have shape ({n}, {n}); got {Q.shape}")
    if R.ndim == 0 and m == 1:
        R = R.reshape(1, 1)
    if R.shape != (m, m):
        raise ValueError(f"R must have shape ({m}, {m}); got {R.shape}")
    if N is None:
        N = jnp.zeros((n, m), dt)
    else:
        N = arrays[4].astype(dt)
        if N.ndim == 1 and m == 1 and N.shape[0] == n:
            N = N[:, None]
        if N.shape != (n, m):
            raise ValueError(f"N must have shape ({n}, {m}); got {N.shape}")
    for name, x in (("A", A), ("B", B), ("Q", Q), ("R", R), ("N", N)):
        check_finite(name, x)
    for name, x in (("Q", Q), ("R", R)):
        if is_concrete(x):
            v = np.asarray(x, float)
            if np.max(np.abs(v - v.T), initial=0.0) > _SYM_RTOL * max(1.0, np.max(np.abs(v))):
                raise ValueError(f"{name} must be symmetric; got {np.array2string(v)}")
    if is_concrete(R):
        r = np.asarray(R, float)
        lam = np.linalg.eigvalsh(0.5 * (r + r.T))
        if lam.min() <= 0.0:
            raise ValueError(
                f"R must be symmetric positive definite; its smallest eigenvalue is {lam.min()!r}"
            )
    return A, B, Q, R, N


# ---------------------------------------------------------------------------------------------
# numerical core
# ---------------------------------------------------------------------------------------------


def _lyap(Acl: jax.Array, C: jax.Array) -> jax.Array:
    r"""Solve :math:`A_{cl}^\top X + X A_{cl} + C = 0` by the Kronecker form (column-major vec)."""
    n = Acl.shape[0]
    eye = jnp.eye(n, dtype=Acl.dtype)
    M = jnp.kron(eye, Acl.T) + jnp.kron(Acl.T, eye)
    x = jnp.linalg.solve(M, -C.T.reshape(-1))
    return x.reshape(n, n).T


def _gain(S, B, R, N):
    return jnp.linalg.solve(R, B.T @ S + N.T)


def _residual(S, A, B, Q, R, N):
    K = _gain(S, B, R, N)
    return A.T @ S + S @ A - (S @ B + N) @ K + Q


def _sym(X):
    return 0.5 * (X + X.T)


def _sign(H: jax.Array) -> jax.Array:
    """Matrix sign function by the determinant-scaled Newton iteration (bounded while_loop)."""
    k2n = H.shape[0]
    eps = jnp.finfo(H.dtype).eps
    tol = 10.0 * k2n * eps

    def cond(state):
        _, k, delta = state
        return (k < SIGN_MAX_ITER) & (delta > tol)

    def body(state):
        Z, k, _ = state
        _, logdet = jnp.linalg.slogdet(Z)
        c = jnp.exp(logdet / k2n)
        c = jnp.where(jnp.isfinite(c) & (c > 0), c, 1.0)
        Znew = 0.5 * (Z / c + c * jnp.linalg.inv(Z))
        delta = jnp.max(jnp.sum(jnp.abs(Znew - Z), axis=0)) / jnp.maximum(
            jnp.max(jnp.sum(jnp.abs(Znew), axis=0)), eps
        )
        delta = jnp.where(jnp.isfinite(delta), delta, 0.0)  # a singular Z: stop, report via E
        return Znew, k + 1, delta

    Z, _, _ = lax.while_loop(cond, body, (H, jnp.asarray(0), jnp.asarray(jnp.inf, H.dtype)))
    return Z


def _care_solve(A, B, Q, R, N):
    """Forward solve (never differentiated): sign function + Newton–Kleinman."""
    n = A.shape[0]
    Rinv_Nt = jnp.linalg.solve(R, N.T)
    At = A - B @ Rinv_Nt
    Qt = _sym(Q - N @ Rinv_Nt)
    G = _sym(B @ jnp.linalg.solve(R, B.T))
    H = jnp.block([[At, -G], [-Qt, -At.T]])
    W = _sign(H)
    eye = jnp.eye(n, dtype=A.dtype)
    lhs = jnp.concatenate([W[:n, n:], W[n:, n:] + eye], axis=0)
    rhs = -jnp.concatenate([W[:n, :n] + eye, W[n:, :n]], axis=0)
    S = _sym(jnp.linalg.lstsq(lhs, rhs)[0])

    return _polish(
        S,
        lambda S: _residual(S, A, B, Q, R, N),
        lambda S, F: _lyap(A - B @ _gain(S, B, R, N), F),
        NEWTON_KLEINMAN_STEPS,
    )


def _polish(S, residual, correction, steps):
    """Newton refinement of a Riccati solution (Newton–Kleinman for the CARE, Hewer for the
    DARE): ``S + correction(S, F(S))``, kept only if finite and not increasing the residual."""

    def res_norm(S):
        return jnp.max(jnp.abs(residual(S)))

    for _ in range(steps):
        Snew = _sym(S + correction(S, _sym(residual(S))))
        ok = jnp.all(jnp.isfinite(Snew)) & (res_norm(Snew) <= res_norm(S))
        ok = ok | ~jnp.all(jnp.isfinite(S))
        S = jnp.where(ok, Snew, S)
    return S


# jitted so that eager calls compile the while_loop once per shape instead of on every call
_care_solve_jit = jax.jit(_care_solve)


@jax.custom_jvp
def _care_core(A, B, Q, R, N):
    return _care_solve_jit(A, B, Q, R, N)


@_care_core.defjvp
def _care_core_jvp(primals, tangents):
    A, B, Q, R, N = primals
    dA, dB, dQ, dR, dN = tangents
    dQ, dR = _sym(dQ), _sym(dR)
    S = _care_core(A, B, Q, R, N)
    K = _gain(S, B, R, N)
    Acl = A - B @ K
    C = dA.T @ S + S @ dA - (S @ dB + dN) @ K - K.T @ (dB.T @ S + dN.T) + K.T @ dR @ K + dQ
    dS = _sym(_lyap(Acl, _sym(C)))
    return S, dS


@jax.jit
def _lqr_core(A, B, Q, R, N):
    Q, R = _sym(Q), _sym(R)
    # solve in balanced coordinates x = D x~: A~ = D^-1 A D, B~ = D^-1 B, Q~ = D Q D, N~ = D N,
    # then S = D^-1 S~ D^-1
    d = balance(A)  # x = D x~; S is invariant, so d carries no gradient
    At = A * d[None, :] / d[:, None]
    St = _care_core(At, B / d[:, None], Q * d[:, None] * d[None, :], R, N * d[:, None])
    S = St / d[:, None] / d[None, :]
    K = _gain(S, B, R, N)
    E = jnp.linalg.eigvals(A - B @ K)
    return K, S, E


def _solve(A, B, Q, R, N):
    A, B, Q, R, N = _prepare(A, B, Q, R, N)
    K, S, E = _lqr_core(A, B, Q, R, N)
    if is_concrete((S, K)):
        if not (np.all(np.isfinite(np.asarray(S))) and np.all(np.isfinite(np.asarray(K)))):
            raise ValueError(
                "no stabilising solution of the Riccati equation: the iteration broke down "
                "((A, B) not stabilisable, or the Hamiltonian has imaginary-axis eigenvalues)"
            )
        re = np.asarray(E).real
        if np.any(re >= 0.0):
            raise ValueError(
                "the Riccati solution is not stabilising (closed-loop eigenvalues with Re >= 0: "
                f"{np.asarray(E)[re >= 0.0]}): (A, B) is not stabilisable, or the Hamiltonian has "
                "eigenvalues on the imaginary axis (e.g. an undamped mode unobservable through Q)"
            )
    return K, S, E


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------


def care(A: Any, B: Any, Q: Any, R: Any, N: Any = None) -> jax.Array:
    r"""Stabilising solution ``S`` (n, n) of the continuous algebraic Riccati equation

    .. math::

        A^\top S + S A - (S B + N) R^{-1} (B^\top S + N^\top) + Q = 0,

    the one making :math:`A - B R^{-1}(B^\top S + N^\top)` Hurwitz (``scipy.linalg.
    solve_continuous_are(A, B, Q, R, s=N)``). ``N`` defaults to zero. Solved by the matrix sign
    function of the Hamiltonian plus Newton–Kleinman refinement; differentiable by implicit
    differentiation (see the module docstring). Raises ``ValueError`` on bad shapes, no state or
    no input (n = 0 or m = 0), more than :data:`MAX_STATES` = 50 states (the n² × n² Lyapunov
    solve; use ``scipy.linalg.solve_continuous_are`` outside jit), non-symmetric ``Q``/``R``,
    ``R`` not positive definite, or (concrete inputs) no stabilising solution.

    Units follow the model: with x in [x] and u in [u], Q is in [cost/(s·x²)], R in
    [cost/(s·u²)] and S in [cost/x²] (xᵀ S x is the optimal cost-to-go).
    """
    return _solve(A, B, Q, R, N)[1]


def lqr(A: Any, B: Any, Q: Any, R: Any, N: Any = None) -> tuple[jax.Array, jax.Array, jax.Array]:
    r"""Continuous-time LQR design, python-control's ``K, S, E = control.lqr(A, B, Q, R, N)``.

    Minimises :math:`\int_0^\infty (x^\top Q x + u^\top R u + 2 x^\top N u)\,dt` over
    :math:`u = -K x`. Returns

    - ``K`` (m, n): :math:`K = R^{-1}(B^\top S + N^\top)`;
    - ``S`` (n, n): the stabilising CARE solution (:func:`care`);
    - ``E`` (n,), complex: the closed-loop eigenvalues of :math:`A - B K` (unordered).

    ``B`` may be given as a vector (m = 1) and ``R`` as a scalar when m = 1. Pure, jit-, vmap- and
    grad-safe; under tracing the stabilisability check is skipped, so inspect ``E``. Errors as
    :func:`care` (at most :data:`MAX_STATES` states, n ≥ 1, m ≥ 1).

    Units follow the model: ``K`` maps the state's units to the input's ([u/x] per entry, e.g.
    [Pa/m]); ``E`` is in [1/s] (rad/s for its imaginary parts); ``S`` as in :func:`care`.
    """
    return _solve(A, B, Q, R, N)
