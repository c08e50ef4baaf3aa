r"""Frequency responses :math:`H(j\omega) = C (j\omega I - A)^{-1} B + D`: the Hessenberg
(default), modal and solve paths of :func:`freqresp`, and :func:`freqresp_with_rate`."""

from __future__ import annotations

import functools
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import _linalg
from .._checks import check_choice
from ._statespace import StateSpace

#: Eigenvector-matrix condition number above which ``freqresp(method="modal")`` refuses at run time.
#: The residue sum's relative error grows like ``eps * cond(V)`` times a problem-dependent factor
#: (up to about 1e2 seen): 1e4 keeps it below about 1e-10 in float64 (tests/test_lti.py's
#: near-defective family). The default Hessenberg path has no such limit.
MODAL_COND_LIMIT = 1e4

def _freqresp_solve(A, B, C, D, omega):
    """Reference path: solve (jωI − A) X = B for every ω (no explicit inverse)."""
    n = A.shape[-1]
    eye = jnp.eye(n, dtype=A.dtype)
    ctype = jnp.result_type(A.dtype, jnp.complex64)

    def one(w):
        X = jnp.linalg.solve((1j * w) * eye - A.astype(ctype), B.astype(ctype))
        return C @ X + D

    H = jax.vmap(one)(omega)  # (n_omega, p, m)
    return jnp.moveaxis(H, 0, -1)


def _modal_parts(A, B, C):
    lam, V = jnp.linalg.eig(A)
    Bt = jnp.linalg.solve(V, B.astype(V.dtype))  # V⁻¹ B
    Ct = C @ V
    return lam, V, Bt, Ct


@jax.custom_jvp
def _freqresp_modal(A, B, C, D, omega):
    r"""Modal path: A = V Λ V⁻¹, H(jω) = (C V) diag(1/(jω − λ)) (V⁻¹ B) + D.

    Differentiated by the resolvent identity (:func:`_freqresp_modal_jvp`), not through the
    eigenvectors (whose derivatives JAX does not define for non-symmetric matrices)."""
    lam, _, Bt, Ct = _modal_parts(A, B, C)
    d = 1.0 / (1j * omega[None, :] - lam[:, None])  # (n, n_omega)
    return jnp.einsum("pk,kw,km->pmw", Ct, d, Bt) + D[..., None]


@_freqresp_modal.defjvp
def _freqresp_modal_jvp(primals, tangents):
    r"""With R(ω) = (jωI − A)⁻¹ = V diag(d) V⁻¹:

    dH = dC R B + C R dB + C R dA R B − j dω C R² B + dD.
    """
    A, B, C, D, omega = primals
    dA, dB, dC, dD, domega = tangents
    lam, V, Bt, Ct = _modal_parts(A, B, C)
    d = 1.0 / (1j * omega[None, :] - lam[:, None])
    H = jnp.einsum("pk,kw,km->pmw", Ct, d, Bt) + D[..., None]
    cdt = V.dtype
    Vinv_dA_V = jnp.linalg.solve(V, dA.astype(cdt) @ V)
    dBt = jnp.linalg.solve(V, dB.astype(cdt))
    dCt = dC.astype(cdt) @ V
    dH = (
        jnp.einsum("pk,kw,km->pmw", dCt, d, Bt)
        + jnp.einsum("pk,kw,km->pmw", Ct, d, dBt)
        + jnp.einsum("pk,kw,kl,lw,lm->pmw", Ct, d, Vinv_dA_V, d, Bt)
        - 1j * jnp.einsum("pk,kw,km,w->pmw", Ct, d * d, Bt, domega.astype(cdt))
        + dD[..., None]
    )
    return H, dH


def _freqresp_hessenberg(A, B, C, D, omega):
    r"""Hessenberg path (Laub 1981; SLICOT TB05AD) for a batch of systems ``A`` ``(N, n, n)``:
    reduce :math:`A = Q H Q^H` once per system, then per frequency solve the Hessenberg system
    :math:`(j\omega I - H)\,Z = Q^H B` in :math:`O(n^2 m)`; :math:`H(j\omega) = (CQ) Z + D`.
    Backward stable for every A (no eigenvectors), one path for every system (no branch, so
    nothing doubles under ``vmap``), and no LAPACK call.

    Works batch-last (``(n, m, N, n_omega)``), where the unrolled small-matrix arithmetic runs over
    contiguous batches. A is balanced first (:math:`D^{-1} A D`, D diagonal powers of two, as
    TB05AD does). Derivatives: D and Q are held constant (for any fixed invertible T = DQ the
    transfer function :math:`CT\,(j\omega I - T^{-1} A T)^{-1} T^{-1} B` is exactly H), and the
    solve is a :func:`jax.lax.custom_linear_solve` on :math:`j\omega I - T^{-1} A T` — implicit
    differentiation through the full matrix, to any order, not through the reduction."""
    ctype = jnp.result_type(A.dtype, jnp.complex64)
    N, n, m, W = A.shape[0], A.shape[-1], B.shape[-1], omega.shape[0]
    # balance first (as TB05AD does): the suspension models mix units (Pa beside m), and the
    # reduction is only backward stable relative to ‖A‖, which an unbalanced A makes huge
    d = jax.vmap(_linalg.balance)(A)  # (N, n), powers of two, without derivatives
    Ab = (A * d[:, None, :] / d[:, :, None]).astype(ctype)
    Bb, Cb = (B / d[:, :, None]).astype(ctype), (C * d[:, None, :]).astype(ctype)
    H0, Q = jax.vmap(_linalg.hessenberg)(Ab)  # both without derivatives
    Qh = jnp.conj(jnp.swapaxes(Q, -1, -2))
    Hd = Qh @ Ab @ Q  # = H0 to round-off, and differentiable in A (full, not only Hessenberg)
    Bt, Ct = Qh @ Bb, Cb @ Q

    def last(M):  # (N, i, j) -> (i, j, N, 1)
        return jnp.moveaxis(M, 0, -1)[..., None]

    Hd_t, H0_t = last(Hd), last(H0)
    H0_rev = jnp.swapaxes(H0_t, 0, 1)[::-1, ::-1]  # Hᵀ reversed: upper Hessenberg again
    s = (1j * omega.astype(ctype))[None, :]  # (1, n_omega): broadcasts against (N, 1)
    s0 = jax.lax.stop_gradient(s)

    def matvec(Z):  # (jωI − QᴴAQ) Z
        return s * Z - _linalg.small_matmul(Hd_t, Z)

    def solve(_, b):
        return _linalg.hessenberg_shift_solve(H0_t, s0, b)

    def transpose_solve(_, b):  # (jωI − Hᵀ) z = b: lower Hessenberg, solved reversed
        return _linalg.hessenberg_shift_solve(H0_rev, s0, b[::-1])[::-1]

    Bw = jnp.broadcast_to(last(Bt), (n, m, N, W))
    Z = jax.lax.custom_linear_solve(matvec, Bw, solve, transpose_solve)  # (n, m, N, n_omega)
    C_t = last(Ct)  # (p, n, N, 1)
    Y = sum(C_t[:, k, None] * Z[k][None] for k in range(n)) + last(D.astype(ctype))
    return jnp.moveaxis(Y, (2, 3), (0, 3))  # (N, p, m, n_omega)


def _eigvec_condition(A):
    _, V = jnp.linalg.eig(jax.lax.stop_gradient(A))
    s = jnp.linalg.svd(V, compute_uv=False)
    return s[..., 0] / s[..., -1]


@functools.partial(jax.jit, static_argnames="method")
def _freqresp_impl(A, B, C, D, omega, method):
    batch = jnp.broadcast_shapes(A.shape[:-2], B.shape[:-2], C.shape[:-2], D.shape[:-2])
    m, p = B.shape[-1], C.shape[-2]
    A, B, C, D = (
        jnp.broadcast_to(M, batch + M.shape[-2:]).reshape((-1,) + M.shape[-2:])
        for M in (A, B, C, D)
    )

    def per_system(fn, *mats):
        return jax.vmap(fn, in_axes=(0, 0, 0, 0, None))(*mats, omega)

    if method == "solve":
        H = per_system(_freqresp_solve, A, B, C, D)
    elif method == "modal":
        cond = _eigvec_condition(A)  # (N,)
        # the residue sum's own eig must not run beside this one: two batched LAPACK kernels at
        # once can wedge jaxlib 0.10's CPU pool (docs/known-issues.md); the barrier orders them
        A_after, cond = jax.lax.optimization_barrier((A, cond))
        H = per_system(_freqresp_modal, A_after, B, C, D)
        # a defective or nearly defective A makes the residue sum wrong, not inaccurate by a
        # little: never hand that back as a number (docs/errors.md, the runtime tier)
        H = eqx.error_if(
            H,
            jnp.any(cond > MODAL_COND_LIMIT),
            "freqresp(method='modal'): the eigenvector matrix of A is too ill-conditioned "
            f"(cond(V) > MODAL_COND_LIMIT = {MODAL_COND_LIMIT:g}) for the residue expansion; "
            "use method='auto' (Hessenberg, exact for any A)",
        )
    else:
        H = _freqresp_hessenberg(A, B, C, D, omega)
    return H.reshape(batch + (p, m, omega.shape[0]))


def freqresp(
    sys: StateSpace, omega, *, method: Literal["auto", "modal", "solve"] = "auto"
) -> jax.Array:
    r"""Frequency response :math:`H(j\omega) = C (j\omega I - A)^{-1} B + D`.

    Arguments:
        sys: the system, optionally with leading batch axes.
        omega: 1-D array of angular frequencies [rad/s].
        method: ``"auto"`` (default) reduces A to Hessenberg form once per system
            (:math:`A = Q H Q^H`) and solves one Hessenberg system per frequency (Laub 1981, the
            algorithm of SLICOT TB05AD behind python-control and MATLAB): backward stable for any
            A, defective or not, one path for every system, pure ``jax.numpy`` (no LAPACK call,
            so it may be ``vmap``-ed, swept and run on GPU freely; see docs/known-issues.md).
            ``"solve"`` solves :math:`(j\omega I - A) X = B` per frequency with LAPACK (the
            reference). ``"modal"`` diagonalises A once per system and sums residues per frequency
            (cheapest for very many frequencies); it refuses at run time (``equinox.error_if``)
            an A whose eigenvector matrix has a condition number above :data:`MODAL_COND_LIMIT`.

    Returns:
        complex array ``(..., n_out, n_in, n_omega)``, entry (i, j) in [y_i/u_j] (python-control's
        ``frequency_response`` layout).
    """
    check_choice("method", method, ("auto", "modal", "solve"))
    omega = jnp.asarray(omega)
    if omega.ndim != 1 or omega.shape[0] == 0:
        raise ValueError(
            f"omega must be a non-empty 1-D array of frequencies in rad/s; got {omega.shape}"
        )
    omega = omega.astype(jnp.result_type(omega, float))
    if sys.n_inputs == 0 or sys.n_outputs == 0:
        raise ValueError(
            f"freqresp needs at least one input and one output; this system has "
            f"{sys.n_inputs} inputs and {sys.n_outputs} outputs"
        )
    return _freqresp_impl(sys.A, sys.B, sys.C, sys.D, omega, method)


def freqresp_with_rate(sys: StateSpace, omega, value: str, rate: str, **kwargs) -> jax.Array:
    r"""Frequency response to one signal that enters a model both as itself and as its rate.

    Models whose excitation enters through a damper (e.g. a guideway elevation r under a damped
    primary suspension) take ``value`` = r and ``rate`` = ṙ as two inputs; for a harmonic
    excitation ṙ = jω r, so

    .. math:: H_r(j\omega) = H_{y,\mathrm{value}}(j\omega) + j\omega\, H_{y,\mathrm{rate}}(j\omega).

    Returns ``(..., n_out, 1, n_omega)`` (the input named ``value``), so it composes with
    ``ride.response_psd``; entries in [output unit / value unit], ``omega`` in [rad/s]. Keyword
    arguments go to :func:`freqresp`. Source: docs/design-notes.md ("Guideway rate as an input").
    """
    H = freqresp(sys.select(inputs=(value, rate)), omega, **kwargs)
    omega = jnp.asarray(omega)
    return H[..., 0:1, :] + 1j * omega * H[..., 1:2, :]
