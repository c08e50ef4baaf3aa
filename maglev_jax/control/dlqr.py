r"""Discrete-time linear-quadratic regulator, discrete algebraic Riccati equation, and the exact
sampled-data (zero-order-hold) discretisation of a continuous plant *and* its quadratic cost, in
pure JAX.

Problem (python-control's :func:`control.dlqr` conventions): for
:math:`x_{k+1} = A x_k + B u_k` minimise

.. math::

    J = \sum_{k=0}^\infty \left( x_k^\top Q x_k + u_k^\top R u_k + 2 x_k^\top N u_k \right)

with state feedback :math:`u_k = -K x_k`,

.. math::

    K = (R + B^\top S B)^{-1} (B^\top S A + N^\top),

where :math:`S = S^\top` is the *stabilising* solution of the discrete algebraic Riccati
equation (DARE; ``scipy.linalg.solve_discrete_are(A, B, Q, R, s=N)``)

.. math::

    D(S) \equiv A^\top S A - (A^\top S B + N)(R + B^\top S B)^{-1}(B^\top S A + N^\top) + Q - S = 0,

i.e. the one for which every eigenvalue :math:`E` of :math:`A - B K` has :math:`|E| < 1`. Shapes
as in :mod:`~maglev_jax.control.lqr`; only the symmetric parts of ``Q`` and ``R`` are used.

Method (forward).

1. Cross term removed: :math:`\tilde A = A - B R^{-1} N^\top`,
   :math:`\tilde Q = Q - N R^{-1} N^\top`, :math:`G = B R^{-1} B^\top`.
2. Structure-preserving doubling algorithm (SDA; Chu, Fan & Lin 2005):
   :math:`A_0 = \tilde A`, :math:`G_0 = G`, :math:`H_0 = \tilde Q`, and with
   :math:`W_k = I + G_k H_k`

   .. math::

       A_{k+1} = A_k W_k^{-1} A_k, \quad
       G_{k+1} = G_k + A_k W_k^{-1} G_k A_k^\top, \quad
       H_{k+1} = H_k + A_k^\top H_k W_k^{-1} A_k,

   so :math:`H_k \to S` quadratically (:math:`H_k` is the cost of a :math:`2^k`-step horizon; the
   error falls like :math:`|z|^{2^{k+1}}` for the slowest closed-loop pole :math:`z`, so a pole
   at :math:`|z| = 0.999` needs about 15 doublings). It needs no inverse of :math:`A` (the
   delay-augmented plant below has a singular one). Run in a bounded ``lax.while_loop`` (at most
   :data:`SDA_MAX_ITER`) until the relative 1-norm change of :math:`H` is below
   :math:`10\,n\,\varepsilon`.
3. Two Newton steps (Hewer 1971) polish it to round-off: with :math:`K` from :math:`S` and
   :math:`A_{cl} = A - B K`, solve the Stein equation
   :math:`\Delta S - A_{cl}^\top \Delta S A_{cl} = D(S)` in Kronecker form,
   :math:`(I - A_{cl}^\top \otimes A_{cl}^\top)\,\mathrm{vec}\,\Delta S = \mathrm{vec}\,D(S)`
   (column-major vec), and keep :math:`S + \Delta S` only if it is finite and does not increase
   the residual. The n² × n² solve limits n to :data:`~maglev_jax.control.lqr.MAX_STATES`.

The state is balanced first (Osborne's diagonal scaling of ``A``, powers of two, as
:func:`~maglev_jax.control.lqr.lqr` does): the DARE is exactly covariant under
:math:`x = D\tilde x` (:math:`\tilde A = D^{-1} A D`, :math:`\tilde B = D^{-1} B`,
:math:`\tilde Q = D Q D`, :math:`\tilde N = D N`, :math:`S = D^{-1}\tilde S D^{-1}`), and for a
discrete :math:`A \approx I + A_c\,dt` the off-diagonal part that balancing looks at is that of
:math:`A_c\,dt`, so it scales a pressure state in Pa beside displacements in m just as in
continuous time.

Derivatives. The core carries a ``jax.custom_jvp`` from the implicit function theorem on
:math:`D(S; A, B, Q, R, N) = 0`. Differentiating, with :math:`A_{cl} = A - B K`,

.. math::

    dS = A_{cl}^\top dS\, A_{cl} + dQ + dA^\top S A_{cl} + A_{cl}^\top S\, dA
    - K^\top dB^\top S A_{cl} - A_{cl}^\top S\, dB\, K - dN\, K - K^\top dN^\top
    + K^\top dR\, K,

a Stein equation for :math:`dS` (solvable because :math:`A_{cl}` is Schur stable). The SDA is
never differentiated. :func:`discretize_lq` differentiates through the matrix exponential
(``jax.scipy.linalg.expm`` on the balanced matrix), so gains are differentiable in ``dt`` too.

Sampled-data cost (:func:`discretize_lq`, Van Loan 1978). With the input held over
:math:`[k\,dt, (k+1)\,dt)`, the continuous cost :math:`\int (x^\top Q x + u^\top R u
+ 2 x^\top N u)\,dt` over that interval is exactly
:math:`x_k^\top Q_d x_k + u_k^\top R_d u_k + 2 x_k^\top N_d u_k`, with
:math:`F = \begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix}`,
:math:`W = \begin{bmatrix} Q & N \\ N^\top & R \end{bmatrix}` and

.. math::

    \begin{bmatrix} Q_d & N_d \\ N_d^\top & R_d \end{bmatrix}
    = \int_0^{dt} e^{F^\top t} W e^{F t}\, dt = E_{22}^\top E_{12}, \qquad
    \exp\left(\begin{bmatrix} -F^\top & W \\ 0 & F \end{bmatrix} dt\right)
    = \begin{bmatrix} E_{11} & E_{12} \\ 0 & E_{22} \end{bmatrix},

and :math:`E_{22} = e^{F dt}` holds the plant's :math:`A_d, B_d` (``scipy.signal.cont2discrete``
zero-order hold). :func:`dlqr_continuous_cost` is the resulting sampled-data LQR; it tends to the
continuous :func:`~maglev_jax.control.lqr.lqr` gain as :math:`dt \to 0` (difference O(dt)).

Errors. As :mod:`~maglev_jax.control.lqr`: bad shapes, n = 0, m = 0 or more than ``MAX_STATES``
states raise ``ValueError`` always; with concrete inputs a non-symmetric ``Q``/``R``, ``R`` not
positive definite, ``dt <= 0`` or a result that is not stabilising (some :math:`|E| \ge 1`, or a
non-finite ``S``) raise ``ValueError``. Under ``jit``/``vmap``/``grad`` only the shape checks run
(a traced ``dt <= 0`` raises at run time, as :func:`maglev_jax.lti.discretize`): a failed solve
then shows in ``E`` (``jnp.all(jnp.abs(E) < 1)``) or in a non-finite ``S``.

References:
    G. A. Hewer, "An iterative technique for the computation of the steady state gains for the
    discrete optimal regulator", IEEE TAC 16 (1971) 382–384.
    C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23 (1978)
    395–404.
    E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, "A structure-preserving doubling algorithm for
    discrete-time algebraic Riccati equations", Linear Algebra Appl. 396 (2005) 55–80.
    K. J. Åström, B. Wittenmark, *Computer-Controlled Systems*, 3rd ed. (1997), §11.2 (sampling
    the loss function).
"""

from __future__ import annotations

from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .._checks import check_positive, is_concrete
from .._linalg import balance, expm
from .lqr import _polish, _prepare, _sym

__all__ = ["dare", "dlqr", "discretize_lq", "dlqr_continuous_cost", "SDA_MAX_ITER", "HEWER_STEPS"]

#: Upper bound on the doubling iterations (quadratic convergence: ~5–25 in practice).
SDA_MAX_ITER = 100
#: Newton (Hewer) refinement steps after the doubling solution.
HEWER_STEPS = 2

_WHO = "dlqr/dare"
_ALTERNATIVE = "scipy.linalg.solve_discrete_are(A, B, Q, R, s=N) (or control.dlqr)"


# ---------------------------------------------------------------------------------------------
# numerical core
# ---------------------------------------------------------------------------------------------


def _stein(Acl: jax.Array, C: jax.Array) -> jax.Array:
    r"""Solve :math:`X = A_{cl}^\top X A_{cl} + C` in Kronecker form (column-major vec:
    :math:`\mathrm{vec}(A_{cl}^\top X A_{cl})
    = (A_{cl}^\top \otimes A_{cl}^\top)\,\mathrm{vec} X`)."""
    n = Acl.shape[0]
    M = jnp.eye(n * n, dtype=Acl.dtype) - jnp.kron(Acl.T, Acl.T)
    x = jnp.linalg.solve(M, C.T.reshape(-1))
    return x.reshape(n, n).T


def _dgain(S, A, B, R, N):
    return jnp.linalg.solve(R + B.T @ S @ B, B.T @ S @ A + N.T)


def _dresidual(S, A, B, Q, R, N):
    K = _dgain(S, A, B, R, N)
    return A.T @ S @ A - (A.T @ S @ B + N) @ K + Q - S


def _norm1(X):
    return jnp.max(jnp.sum(jnp.abs(X), axis=0))


def _sda(A0, G0, H0):
    """Structure-preserving doubling (bounded while_loop); returns H -> S."""
    n = A0.shape[0]
    eps = jnp.finfo(A0.dtype).eps
    tol = 10.0 * n * eps
    eye = jnp.eye(n, dtype=A0.dtype)

    def cond(state):
        *_, k, delta = state
        return (k < SDA_MAX_ITER) & (delta > tol)

    def body(state):
        Ak, Gk, Hk, k, _ = state
        W = eye + Gk @ Hk
        WiA = jnp.linalg.solve(W, Ak)
        WiG = jnp.linalg.solve(W, Gk)
        Anew = Ak @ WiA
        Gnew = _sym(Gk + Ak @ WiG @ Ak.T)
        Hnew = _sym(Hk + Ak.T @ Hk @ WiA)
        delta = _norm1(Hnew - Hk) / jnp.maximum(_norm1(Hnew), jnp.finfo(A0.dtype).tiny)
        delta = jnp.where(jnp.isfinite(delta), delta, 0.0)  # broke down: stop, report via E
        return Anew, Gnew, Hnew, k + 1, delta

    init = (A0, G0, H0, jnp.asarray(0), jnp.asarray(jnp.inf, A0.dtype))
    return lax.while_loop(cond, body, init)[2]


def _dare_solve(A, B, Q, R, N):
    """Forward solve (never differentiated): doubling + Hewer's Newton steps."""
    Rinv_Nt = jnp.linalg.solve(R, N.T)
    At = A - B @ Rinv_Nt
    Qt = _sym(Q - N @ Rinv_Nt)
    G = _sym(B @ jnp.linalg.solve(R, B.T))
    S = _sda(At, G, Qt)

    return _polish(
        S,
        lambda S: _dresidual(S, A, B, Q, R, N),
        lambda S, F: _stein(A - B @ _dgain(S, A, B, R, N), F),
        HEWER_STEPS,
    )


# jitted so that eager calls compile the while_loop once per shape instead of on every call
_dare_solve_jit = jax.jit(_dare_solve)


@jax.custom_jvp
def _dare_core(A, B, Q, R, N):
    return _dare_solve_jit(A, B, Q, R, N)


@_dare_core.defjvp
def _dare_core_jvp(primals, tangents):
    A, B, Q, R, N = primals
    dA, dB, dQ, dR, dN = tangents
    dQ, dR = _sym(dQ), _sym(dR)
    S = _dare_core(A, B, Q, R, N)
    K = _dgain(S, A, B, R, N)
    Acl = A - B @ K
    SAcl = S @ Acl
    SdBK = S @ dB @ K
    C = (
        dQ
        + dA.T @ SAcl
        + SAcl.T @ dA
        - SdBK.T @ Acl
        - Acl.T @ SdBK
        - dN @ K
        - K.T @ dN.T
        + K.T @ dR @ K
    )
    dS = _sym(_stein(Acl, _sym(C)))
    return S, dS


def _dlqr_impl(A, B, Q, R, N):
    Q, R = _sym(Q), _sym(R)
    # balanced coordinates x = D x~ (see the module docstring); d carries no gradient
    d = balance(A)
    At = A * d[None, :] / d[:, None]
    St = _dare_core(At, B / d[:, None], Q * d[:, None] * d[None, :], R, N * d[:, None])
    S = St / d[:, None] / d[None, :]
    K = _dgain(S, A, B, R, N)
    E = jnp.linalg.eigvals(A - B @ K)
    return K, S, E


_dlqr_core = jax.jit(_dlqr_impl)


def _van_loan(A, B, Q, R, N, dt):
    n, m = B.shape
    p = n + m
    dtype = A.dtype
    F = jnp.zeros((p, p), dtype).at[:n, :n].set(A).at[:n, n:].set(B)
    W = jnp.block([[_sym(Q), N], [N.T, _sym(R)]])
    M = jnp.block([[-F.T, W], [jnp.zeros((p, p), dtype), F]]) * dt
    E = expm(M)
    E12, E22 = E[:p, p:], E[p:, p:]
    Wd = _sym(E22.T @ E12)
    Ad, Bd = E22[:n, :n], E22[:n, n:]
    return Ad, Bd, Wd[:n, :n], Wd[n:, n:], Wd[:n, n:]


def _augment_delay(Ad, Bd, Qd, Rd, Nd):
    """The one-sample-delay design problem on xi = [x; u_prev] (see dlqr_continuous_cost)."""
    n, m = Bd.shape
    dtype = Ad.dtype
    Aa = jnp.zeros((n + m, n + m), dtype).at[:n, :n].set(Ad).at[:n, n:].set(Bd)
    Ba = jnp.zeros((n + m, m), dtype).at[n:, :].set(jnp.eye(m, dtype=dtype))
    Wa = jnp.block([[Qd, Nd], [Nd.T, Rd]])
    Qa = _sym(Aa.T @ Wa @ Aa)
    Na = Aa.T @ Wa @ Ba
    Ra = _sym(Ba.T @ Wa @ Ba)
    return Aa, Ba, Qa, Ra, Na


_van_loan_jit = jax.jit(_van_loan)
_augment_delay_jit = jax.jit(_augment_delay)


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------


def _prep(A, B, Q, R, N):
    return _prepare(A, B, Q, R, N, who=_WHO, alternative=_ALTERNATIVE)


def _prep_dt(dt, dtype):
    check_positive("dt", dt, unit="s")
    dt = jnp.asarray(dt, dtype)
    if dt.ndim != 0:
        raise ValueError(f"dt must be a scalar time step [s]; got shape {dt.shape}")
    if not is_concrete(dt):  # the runtime tier (docs/errors.md), as lti.discretize
        dt = eqx.error_if(dt, ~(jnp.isfinite(dt) & (dt > 0)), "dt must be finite and > 0 [s]")
    return dt


def _check_result(K, S, E):
    if is_concrete((S, K, E)):
        if not (np.all(np.isfinite(np.asarray(S))) and np.all(np.isfinite(np.asarray(K)))):
            raise ValueError(
                "no stabilising solution of the discrete Riccati equation: the iteration broke "
                "down ((A, B) not stabilisable, or the symplectic pencil has eigenvalues on the "
                "unit circle)"
            )
        mag = np.abs(np.asarray(E))
        if not np.all(mag < 1.0):
            raise ValueError(
                "the discrete Riccati solution is not stabilising (closed-loop eigenvalues with "
                f"|E| >= 1: {np.asarray(E)[~(mag < 1.0)]}): (A, B) is not stabilisable, or the "
                "symplectic pencil has eigenvalues on the unit circle (e.g. an undamped mode "
                "unobservable through Q)"
            )
    return K, S, E


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------


def dare(A: Any, B: Any, Q: Any, R: Any, N: Any = None) -> jax.Array:
    r"""Stabilising solution ``S`` (n, n) of the discrete algebraic Riccati equation

    .. math::

        S = A^\top S A - (A^\top S B + N)(R + B^\top S B)^{-1}(B^\top S A + N^\top) + Q,

    the one making :math:`A - B (R + B^\top S B)^{-1}(B^\top S A + N^\top)` Schur stable (all
    eigenvalues inside the unit circle). ``N`` defaults to zero. Solved by the structure-preserving
    doubling algorithm plus Hewer's Newton refinement; differentiable by implicit
    differentiation (module docstring). Raises ``ValueError`` on bad shapes, n = 0 or m = 0, more
    than ``MAX_STATES`` = 50 states, non-symmetric ``Q``/``R``, ``R`` not positive definite, or
    (concrete inputs) no stabilising solution.

    Units follow the model: with x in [x] and u in [u], Q is in [cost/x²] and R in [cost/u²]
    per sample, N in [cost/(x·u)], and S in [cost/x²] (xᵀ S x is the optimal cost-to-go).

    Source: scipy.linalg.solve_discrete_are(A, B, Q, R, s=N) convention; Chu, Fan & Lin 2005
    (doubling); Hewer 1971 (Newton).
    """
    A, B, Q, R, N = _prep(A, B, Q, R, N)
    return _check_result(*_dlqr_core(A, B, Q, R, N))[1]


def dlqr(A: Any, B: Any, Q: Any, R: Any, N: Any = None) -> tuple[jax.Array, jax.Array, jax.Array]:
    r"""Discrete-time LQR design, python-control's ``K, S, E = control.dlqr(A, B, Q, R, N)``.

    Minimises :math:`\sum_k (x_k^\top Q x_k + u_k^\top R u_k + 2 x_k^\top N u_k)` for
    :math:`x_{k+1} = A x_k + B u_k` over :math:`u_k = -K x_k`. Returns

    - ``K`` (m, n): :math:`K = (R + B^\top S B)^{-1}(B^\top S A + N^\top)`;
    - ``S`` (n, n): the stabilising DARE solution (:func:`dare`);
    - ``E`` (n,), complex: the closed-loop eigenvalues of :math:`A - B K` (unordered; all
      :math:`|E| < 1`).

    ``B`` may be a vector (m = 1) and ``R`` a scalar when m = 1. Pure, jit-, vmap- and grad-safe;
    under tracing the stabilising check is skipped, so inspect ``E``. Errors as :func:`dare`.

    Units follow the model: ``K`` maps the state's units to the input's ([u/x] per entry);
    ``E`` is dimensionless (z-plane eigenvalues); ``S`` as in :func:`dare`.

    Source: python-control ``control.dlqr`` convention; Chu, Fan & Lin 2005; Hewer 1971.
    """
    A, B, Q, R, N = _prep(A, B, Q, R, N)
    return _check_result(*_dlqr_core(A, B, Q, R, N))


def discretize_lq(
    A: Any, B: Any, Q: Any, R: Any, N: Any, dt: Any
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array, jax.Array]:
    r"""Exact zero-order-hold discretisation of the plant :math:`\dot x = A x + B u` and of the
    cost :math:`\int (x^\top Q x + u^\top R u + 2 x^\top N u)\,dt`, with ``u`` held constant on
    each interval :math:`[k\,dt, (k+1)\,dt)`.

    Returns ``(Ad, Bd, Qd, Rd, Nd)``: :math:`x_{k+1} = A_d x_k + B_d u_k` (as
    ``scipy.signal.cont2discrete(..., method="zoh")``), and the cost over interval k is exactly
    :math:`x_k^\top Q_d x_k + u_k^\top R_d u_k + 2 x_k^\top N_d u_k`. Van Loan's method: with
    :math:`F = [[A, B], [0, 0]]`, :math:`W = [[Q, N], [N^\top, R]]`,
    :math:`\exp([[-F^\top, W], [0, F]]\,dt) = [[E_{11}, E_{12}], [0, E_{22}]]` gives
    :math:`e^{F dt} = E_{22}` and :math:`\int_0^{dt} e^{F^\top t} W e^{F t} dt = E_{22}^\top E_{12}
    = [[Q_d, N_d], [N_d^\top, R_d]]` (``Qd``, ``Rd`` symmetrised). ``N`` may be ``None`` (zero).
    Differentiable in every argument, ``dt`` included. Raises ``ValueError`` on bad shapes,
    non-symmetric ``Q``/``R``, ``R`` not positive definite, or ``dt <= 0`` (naming ``dt``; a
    traced ``dt`` is checked at run time).

    Units follow the model: dt in [s]; A in [1/s], B in [x/(u·s)]; Q in [cost/(s·x²)], R in
    [cost/(s·u²)], N in [cost/(s·x·u)] (a cost rate); Ad is dimensionless, Bd in [x/u], and
    Qd, Rd, Nd in [cost/x²], [cost/u²], [cost/(x·u)] (a cost per sample).

    Source: Van Loan 1978, "Computing integrals involving the matrix exponential"; Åström &
    Wittenmark 1997 §11.2.
    """
    A, B, Q, R, N = _prep(A, B, Q, R, N)
    dt = _prep_dt(dt, A.dtype)
    return _van_loan_jit(A, B, Q, R, N, dt)


def dlqr_continuous_cost(
    A: Any, B: Any, Q: Any, R: Any, N: Any, dt: Any, delay: bool = False
) -> tuple[jax.Array, jax.Array, jax.Array]:
    r"""Sampled-data LQR: the discrete gain that minimises the *continuous* cost
    :math:`\int_0^\infty (x^\top Q x + u^\top R u + 2 x^\top N u)\,dt` of
    :math:`\dot x = A x + B u` under a zero-order hold of period ``dt``.

    ``delay=False``: :func:`discretize_lq` then :func:`dlqr`; ``K`` (m, n), ``u_k = -K x_k``,
    ``S`` (n, n), ``E`` (n,). As :math:`dt \to 0`, ``K`` tends to the continuous
    :func:`~maglev_jax.control.lqr.lqr` gain (difference O(dt)) and ``E`` to
    :math:`e^{E_c\,dt}`.

    ``delay=True``: one sample of computation delay, the command computed at sample k is applied
    over :math:`[(k+1)\,dt, (k+2)\,dt)`. The design state is :math:`\xi_k = [x_k; u_{k-1}]`
    (n + m), with

    .. math::

        \xi_{k+1} = A_a \xi_k + B_a u_k, \qquad
        A_a = \begin{bmatrix} A_d & B_d \\ 0 & 0 \end{bmatrix}, \qquad
        B_a = \begin{bmatrix} 0 \\ I \end{bmatrix}.

    The input applied during interval k is :math:`u_{k-1}`, so that interval costs
    :math:`\xi_k^\top W_a \xi_k` with :math:`W_a = [[Q_d, N_d], [N_d^\top, R_d]]` — no
    :math:`u_k` term, hence a singular input weight. The cost of the *next* stage is used
    instead: :math:`\sum_{k \ge 0} \xi_{k+1}^\top W_a \xi_{k+1}` differs from the total only by
    the k = 0 stage, which no choice of control changes, and
    :math:`\xi_{k+1}^\top W_a \xi_{k+1} = (A_a \xi_k + B_a u_k)^\top W_a (A_a \xi_k + B_a u_k)`
    is a standard stage cost with :math:`Q' = A_a^\top W_a A_a`, :math:`N' = A_a^\top W_a B_a`,
    :math:`R' = B_a^\top W_a B_a = R_d > 0`. The DARE for :math:`(A_a, B_a, Q', R', N')` gives
    ``K`` (m, n + m), the gain on :math:`[x_k; u_{k-1}]` (``u_k = -K @ [x_k, u_prev]``), ``S``
    (n + m, n + m) and ``E`` the n + m eigenvalues of :math:`A_a - B_a K`. As :math:`dt \to 0`
    the x-part ``K[:, :n]`` tends to the continuous gain too.

    Pure, jit-, vmap- and grad-safe (``dt`` included; ``delay`` is static). Errors as
    :func:`discretize_lq` and :func:`dlqr`.

    Units follow the model: dt in [s]; Q, R, N as in :func:`discretize_lq` (cost rates);
    ``K[:, :n]`` in [u/x], ``K[:, n:]`` dimensionless [u/u]; ``S`` in [cost/x²] (the
    cost-to-go, in the continuous cost's units); ``E`` dimensionless (z-plane).

    Source: Van Loan 1978; Åström & Wittenmark 1997 §11.2 (sampled loss, computational delay);
    python-control ``control.dlqr`` convention.
    """
    A, B, Q, R, N = _prep(A, B, Q, R, N)
    dt = _prep_dt(dt, A.dtype)
    discrete = _van_loan_jit(A, B, Q, R, N, dt)
    if delay:
        discrete = _augment_delay_jit(*discrete)
    # shape (n + m <= MAX_STATES with delay) and value (Rd > 0) checks of the discrete problem
    return _check_result(*_dlqr_core(*_prep(*discrete)))
