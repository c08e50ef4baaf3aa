r"""Small dense linear-algebra helpers shared by :mod:`maglev_jax.lti` and
:mod:`maglev_jax.control.lqr`.

The suspension models mix units — a pneumatic pressure in Pa beside displacements in m — so
their matrices have entries spanning twenty decades (A0/Cs ~ 1e8 1/s next to A0/m ~ 1e-6). Both
the sign-function Riccati iteration and the scaling-and-squaring matrix exponential lose all
accuracy on such matrices unless the state is rescaled first; :func:`balance` finds the scaling.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

#: Scaling-and-squaring bound of the matrix exponential. JAX's default (16) returns NaN once
#: ‖A·dt‖ exceeds about 2^16·5 — a stiff pneumatic actuator (‖A‖ ~ 1e8 1/s) at dt = 10 ms does —
#: so allow up to 2^64.
MAX_SQUARINGS = 64


def balance(A: jax.Array, sweeps: int = 40) -> jax.Array:
    r"""Diagonal scaling ``d`` (powers of two, so exact in floating point) that balances the row
    and column norms of the off-diagonal part of A (Osborne's iteration, as LAPACK's ``gebal``):
    :math:`D^{-1} A D` with D = diag(d) has comparable row and column sums.

    A row or column that is entirely zero off the diagonal is left unscaled. ``d`` is returned
    under ``stop_gradient``: every use below is exactly invariant under the choice of D, so its
    derivative does not enter."""
    A = jax.lax.stop_gradient(jnp.abs(A))
    off = A * (1.0 - jnp.eye(A.shape[0], dtype=A.dtype))

    def sweep(_, log2d):
        d = jnp.exp2(log2d)
        M = off * d[None, :] / d[:, None]
        r, c = jnp.sum(M, axis=1), jnp.sum(M, axis=0)
        ok = (r > 0) & (c > 0)
        step = jnp.where(ok, jnp.round(0.5 * jnp.log2(jnp.where(ok, r / c, 1.0))), 0.0)
        return log2d + step

    log2d = jax.lax.fori_loop(0, sweeps, sweep, jnp.zeros(A.shape[0], A.dtype))
    return jnp.exp2(log2d)


def expm(M: jax.Array) -> jax.Array:
    r"""Matrix exponential computed on the balanced matrix:
    :math:`e^{M} = D\, e^{D^{-1} M D}\, D^{-1}`.

    Padé scaling-and-squaring (``jax.scipy.linalg.expm``) bounds its error by ‖M‖, so on a
    badly scaled matrix (a closed loop with gains ~1e10 Pa/m beside 1e8 1/s pressure dynamics) the
    raw exponential is garbage — the discrete step it gives can even be unstable for a stable
    system — while the balanced one is accurate to round-off."""
    d = balance(M)
    E = jax.scipy.linalg.expm(M * d[None, :] / d[:, None], max_squarings=MAX_SQUARINGS)
    return E * d[:, None] / d[None, :]


# --------------------------------------------------------------------------------------------
# Hessenberg frequency-response kernels (Laub 1981; SLICOT TB05AD, which python-control's and
# MATLAB's freqresp use). Pure jax.numpy: no LAPACK custom call, so they run inside any vmap or
# sweep without the batch-parallel LAPACK thread-pool wedge of jaxlib 0.10 (docs/known-issues.md),
# and unchanged on GPU.
# --------------------------------------------------------------------------------------------


def hessenberg(A: jax.Array) -> tuple[jax.Array, jax.Array]:
    r"""Unitary Hessenberg reduction by Householder reflections: :math:`A = Q H Q^H` with H upper
    Hessenberg (zero below the first subdiagonal) and Q unitary (orthogonal for real A).

    Backward stable whatever the eigenvector conditioning of A (defective or repeated eigenvalues
    included). ``A`` is one ``(n, n)`` matrix (vmap for batches); the returned factors are not
    differentiated (callers use them inside :func:`jax.lax.custom_linear_solve`, whose
    derivatives come from the matrix itself)."""
    A = jax.lax.stop_gradient(A)
    n = A.shape[-1]
    Q = jnp.eye(n, dtype=A.dtype)
    idx = jnp.arange(n)
    for k in range(n - 2):
        x = jnp.where(idx > k, A[:, k], 0)  # the part of column k below the diagonal
        alpha = x[k + 1]
        norm = jnp.sqrt(jnp.sum(jnp.abs(x) ** 2))
        ok = norm > 0
        # reflect onto beta e_{k+1} with beta = -phase(alpha) ||x||: no cancellation in alpha - beta
        phase = jnp.where(jnp.abs(alpha) > 0, alpha / jnp.where(ok, jnp.abs(alpha), 1), 1)
        v = x.at[k + 1].add(phase * norm)
        vnorm = jnp.sqrt(jnp.sum(jnp.abs(v) ** 2))
        u = jnp.where(ok, v / jnp.where(ok, vnorm, 1), 0)
        uc = jnp.conj(u)
        A = A - 2 * jnp.outer(u, uc @ A)  # P A with P = I - 2 u u^H
        A = A - 2 * jnp.outer(A @ u, uc)  # (P A) P
        Q = Q - 2 * jnp.outer(Q @ u, uc)
    # the reflections leave round-off below the subdiagonal: the solver never reads it
    H = jnp.where(idx[:, None] <= idx[None, :] + 1, A, 0)
    return H, Q


def hessenberg_shift_solve(H: jax.Array, s: jax.Array, b: jax.Array) -> jax.Array:
    r"""Solve :math:`(sI - H)\,z = b` for an upper Hessenberg ``H`` by Gaussian elimination with
    partial pivoting between adjacent rows (the only choice a Hessenberg matrix leaves), then back
    substitution: :math:`O(n^2 k)` per shift instead of a dense LU's :math:`O(n^3)`.

    Batch-last layout, so that every operation runs over contiguous batches (tiny n × n matrices
    with the batch in front vectorise badly on CPU): ``H`` is ``(n, n, *batch)``, ``s`` broadcasts
    against ``batch``, ``b`` is ``(n, k, *batch)``; returns ``z`` shaped like ``b``. The code is
    unrolled over the n² entries (n is static and small here); entries of H below the first
    subdiagonal are not read. A zero pivot (s an eigenvalue of H) gives inf/NaN, as any solver."""
    n = H.shape[0]
    shape = jnp.broadcast_shapes(H.shape[2:], jnp.shape(s), b.shape[2:])
    M = [[(s if i == j else 0) - H[i, j] for j in range(n)] for i in range(n)]
    rhs = [b[i] for i in range(n)]
    for k in range(n - 1):
        top, low = M[k], M[k + 1]
        swap = jnp.abs(low[k]) > jnp.abs(top[k])
        # columns left of k are already eliminated (zero) in row k and never read again
        new_top = [0 if j < k else jnp.where(swap, low[j], top[j]) for j in range(n)]
        new_low = [0 if j < k else jnp.where(swap, top[j], low[j]) for j in range(n)]
        btop = jnp.where(swap, rhs[k + 1], rhs[k])
        blow = jnp.where(swap, rhs[k], rhs[k + 1])
        piv = new_top[k]
        factor = new_low[k] / jnp.where(piv == 0, 1, piv)  # a zero column: singular, see above
        M[k] = new_top
        M[k + 1] = [0 if j <= k else new_low[j] - factor * new_top[j] for j in range(n)]
        rhs[k], rhs[k + 1] = btop, blow - factor * btop
    z = [None] * n
    for k in range(n - 1, -1, -1):
        acc = rhs[k]
        for j in range(k + 1, n):
            acc = acc - M[k][j] * z[j]
        z[k] = acc / M[k][k]
    return jnp.stack([jnp.broadcast_to(zk, (b.shape[1],) + shape) for zk in z])


def small_matmul(A: jax.Array, X: jax.Array, *, conj_transpose: bool = False) -> jax.Array:
    r""":math:`A X` (or :math:`A^H X`) in the batch-last layout of :func:`hessenberg_shift_solve`:
    ``A`` ``(n, n, *batch)``, ``X`` ``(n, k, *batch)``, unrolled over n (a batched ``dot`` of
    tiny matrices is several times slower on CPU)."""
    n = A.shape[0]
    if conj_transpose:
        A = jnp.conj(jnp.swapaxes(A, 0, 1))
    return jnp.stack([sum(A[i, j] * X[j] for j in range(n)) for i in range(n)])
