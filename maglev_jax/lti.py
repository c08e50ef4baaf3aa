r"""Linear time-invariant systems: the state-space pytree, frequency responses, exact
discretisation and simulation.

.. math::

    \dot x = A x + B u, \qquad y = C x + D u

Conventions (python-control's): frequency in rad/s; a frequency response is a complex array shaped
``(n_out, n_in, n_omega)``; time responses use exact zero- or first-order-hold discretisation via
the matrix exponential, stepped with ``lax.scan``.

Every function is pure and jit-, vmap- and grad-safe. A :class:`StateSpace` may carry leading batch
axes (``A`` shaped ``(..., n, n)``), e.g. the result of ``jax.vmap(model.state_space)(params)``;
:func:`freqresp` then returns ``(..., n_out, n_in, n_omega)`` in one call.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from . import _linalg
from ._checks import check_choice, check_positive, is_concrete
from ._linalg import expm

__all__ = [
    "StateSpace",
    "freqresp",
    "freqresp_with_rate",
    "discretize",
    "lsim",
    "step_info",
    "poles",
    "is_stable",
    "linearize",
    "characteristic_polynomial",
    "hurwitz",
    "to_control",
    "MODAL_COND_LIMIT",
]

#: Eigenvector-matrix condition number above which ``freqresp(method="modal")`` refuses at run time.
#: The residue sum's relative error grows like ``eps * cond(V)`` times a problem-dependent factor
#: (up to about 1e2 seen): 1e4 keeps it below about 1e-10 in float64 (tests/test_lti.py's
#: near-defective family). The default Hessenberg path has no such limit.
MODAL_COND_LIMIT = 1e4


def _names(kind: str, names: Sequence[str] | None, n: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{kind[0]}{i}" for i in range(n))
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    if not all(isinstance(s, str) for s in names):
        raise TypeError(f"{kind} names must be strings; got {names!r}")
    if len(names) != n:
        raise ValueError(f"{kind} has {len(names)} names {names!r} but the matrices have {n}")
    if len(set(names)) != n:
        raise ValueError(f"{kind} names must be unique; got {names!r}")
    return names


class StateSpace(eqx.Module):
    r"""A continuous-time state-space system :math:`\dot x = Ax + Bu,\ y = Cx + Du`, in
    python-control's conventions (``control.ss``; fields below). ``D=None`` means zeros; names
    default to ``u0, y0, x0, ...``.

    Shapes are checked at construction: a mismatch raises ``ValueError`` naming the matrix and the
    dimension. Select by name with ``sys["carbody_acc", "guideway"]`` (outputs, inputs; each a name,
    a sequence of names, or ``:``) or :meth:`select`.
    """

    A: jax.Array
    """State matrix ``(..., n, n)``: entry (i, j) in [x_i/(s·x_j)] ([1/s] for like units)."""
    B: jax.Array
    """Input matrix ``(..., n, m)``: entry (i, j) in [x_i/(s·u_j)]."""
    C: jax.Array
    """Output matrix ``(..., p, n)``: entry (i, j) in [y_i/x_j]."""
    D: jax.Array
    """Feedthrough ``(..., p, m)``: entry (i, j) in [y_i/u_j]."""
    inputs: tuple[str, ...] = eqx.field(static=True)
    """Input names (static structure)."""
    outputs: tuple[str, ...] = eqx.field(static=True)
    """Output names (static structure)."""
    states: tuple[str, ...] = eqx.field(static=True)
    """State names (static structure)."""

    def __init__(self, A, B, C, D=None, *, inputs=None, outputs=None, states=None):
        A, B, C = (jnp.asarray(M) for M in (A, B, C))
        for name, M in (("A", A), ("B", B), ("C", C)):
            if M.ndim < 2:
                raise ValueError(f"StateSpace: {name} must be at least 2-D; got shape {M.shape}")
        n = A.shape[-1]
        if A.shape[-2] != n:
            raise ValueError(f"StateSpace: A must be square; got shape {A.shape}")
        if n == 0:
            raise ValueError(
                "StateSpace: A has no states (shape (0, 0)); a static gain needs no state-space "
                "model here — use D directly"
            )
        if B.shape[-2] != n:
            raise ValueError(
                f"StateSpace: B has {B.shape[-2]} rows (dimension -2) but A has {n} states"
            )
        if C.shape[-1] != n:
            raise ValueError(
                f"StateSpace: C has {C.shape[-1]} columns (dimension -1) but A has {n} states"
            )
        m, p = B.shape[-1], C.shape[-2]
        if D is None:
            D = jnp.zeros(jnp.broadcast_shapes(B.shape[:-2], C.shape[:-2]) + (p, m), A.dtype)
        D = jnp.asarray(D)
        if D.ndim < 2 or D.shape[-2:] != (p, m):
            raise ValueError(
                f"StateSpace: D must end in shape ({p}, {m}) = (outputs of C, inputs of B); "
                f"got {D.shape}"
            )
        dtype = jnp.result_type(A, B, C, D, float)
        self.A, self.B, self.C, self.D = (M.astype(dtype) for M in (A, B, C, D))
        self.inputs = _names("inputs", inputs, m)
        self.outputs = _names("outputs", outputs, p)
        self.states = _names("states", states, n)

    @property
    def n_states(self) -> int:
        return self.A.shape[-1]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[-1]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[-2]

    def _index(self, kind: str, which) -> tuple[list[int], tuple[str, ...]]:
        names = self.outputs if kind == "outputs" else self.inputs
        if which is None or (isinstance(which, slice) and which == slice(None)):
            return list(range(len(names))), names
        if isinstance(which, str):
            which = (which,)
        idx = []
        for w in which:
            if w not in names:
                raise ValueError(f"unknown {kind[:-1]} {w!r}; this system has {names!r}")
            idx.append(names.index(w))
        return idx, tuple(names[i] for i in idx)

    def select(self, outputs=None, inputs=None) -> StateSpace:
        """The subsystem from the named ``inputs`` to the named ``outputs`` (``None``: all)."""
        oi, on = self._index("outputs", outputs)
        ii, inn = self._index("inputs", inputs)
        oi, ii = np.asarray(oi), np.asarray(ii)
        return StateSpace(
            self.A,
            self.B[..., :, ii],
            self.C[..., oi, :],
            self.D[..., oi[:, None], ii[None, :]],
            inputs=inn,
            outputs=on,
            states=self.states,
        )

    def __getitem__(self, key) -> StateSpace:
        if isinstance(key, tuple) and len(key) == 2:
            return self.select(outputs=key[0], inputs=key[1])
        return self.select(outputs=key)


# --------------------------------------------------------------------------------------------
# Frequency response
# --------------------------------------------------------------------------------------------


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
    arguments go to :func:`freqresp`. Source: README design notes ("Guideway rate as an input").
    """
    H = freqresp(sys.select(inputs=(value, rate)), omega, **kwargs)
    omega = jnp.asarray(omega)
    return H[..., 0:1, :] + 1j * omega * H[..., 1:2, :]


# --------------------------------------------------------------------------------------------
# Time domain
# --------------------------------------------------------------------------------------------


class DiscreteStateSpace(eqx.Module):
    r"""Exact discretisation ``ξ[k+1] = Ad ξ[k] + Bd u[k]``, ``y[k] = Cd ξ[k] + Dd u[k]``.

    For ``"foh"`` ξ is not the continuous state x but ``x − Γ₂ u`` (see :func:`discretize`);
    ``x_to_xi`` maps an initial continuous state to it.
    """

    Ad: jax.Array
    Bd: jax.Array
    Cd: jax.Array
    Dd: jax.Array
    Gamma2: jax.Array  # the foh state shift (zeros for zoh)
    dt: jax.Array
    method: str = eqx.field(static=True)
    inputs: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)

    def x_to_xi(self, x0, u0):
        return x0 - self.Gamma2 @ u0


def discretize(sys: StateSpace, dt, method: Literal["zoh", "foh"] = "zoh") -> DiscreteStateSpace:
    r"""Exact discretisation by the matrix exponential (as ``scipy.signal.cont2discrete``).

    ``"zoh"`` (input held constant over each step):
    :math:`\exp\left(\begin{bmatrix}A & B\\ 0 & 0\end{bmatrix}\Delta t\right) =
    \begin{bmatrix}A_d & B_d\\ 0 & I\end{bmatrix}`.

    ``"foh"`` (input linear between samples, exact for piecewise-linear input): with
    :math:`\exp\begin{bmatrix}A\Delta t & B\Delta t & 0\\ 0 & 0 & I\\ 0&0&0\end{bmatrix}`
    giving blocks Φ, Γ₁, Γ₂: :math:`A_d = Φ`, :math:`B_d = Γ_1 - Γ_2 + ΦΓ_2`, :math:`C_d = C`,
    :math:`D_d = D + CΓ_2`, on the shifted state :math:`ξ = x - Γ_2 u`.

    Arguments:
        sys: an unbatched system.
        dt: time step [s], > 0.
        method: ``"zoh"`` or ``"foh"``.
    """
    check_choice("method", method, ("zoh", "foh"))
    check_positive("dt", dt, unit="s")
    if sys.A.ndim != 2:
        raise ValueError("discretize takes an unbatched StateSpace; vmap it over batches")
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    n, m = B.shape
    dt = jnp.asarray(dt, A.dtype)
    if not is_concrete(dt):  # the runtime tier (docs/errors.md): a traced dt <= 0 runs backwards
        dt = eqx.error_if(dt, ~(jnp.isfinite(dt) & (dt > 0)), "dt must be finite and > 0 [s]")
    if method == "zoh":
        M = jnp.zeros((n + m, n + m), A.dtype).at[:n, :n].set(A * dt).at[:n, n:].set(B * dt)
        E = expm(M)
        Ad, Bd = E[:n, :n], E[:n, n:]
        G2 = jnp.zeros((n, m), A.dtype)
        Cd, Dd = C, D
    else:
        M = jnp.zeros((n + 2 * m, n + 2 * m), A.dtype)
        M = M.at[:n, :n].set(A * dt).at[:n, n : n + m].set(B * dt)
        M = M.at[n : n + m, n + m :].set(jnp.eye(m, dtype=A.dtype))
        E = expm(M)
        Phi, G1, G2 = E[:n, :n], E[:n, n : n + m], E[:n, n + m :]
        Ad = Phi
        Bd = G1 - G2 + Phi @ G2
        Cd, Dd = C, D + C @ G2
    return DiscreteStateSpace(Ad, Bd, Cd, Dd, G2, dt, method, sys.inputs, sys.outputs)


def lsim(sys: StateSpace, u, dt, x0=None, *, method: Literal["zoh", "foh"] = "foh") -> jax.Array:
    r"""Simulate the response to inputs sampled every ``dt`` with ``lax.scan``.

    Exact for inputs that are piecewise linear (``"foh"``, default; the same as
    ``scipy.signal.lsim``) or piecewise constant (``"zoh"``) between samples.

    Arguments:
        sys: unbatched system (``vmap`` this function for batches).
        u: inputs ``(n_steps, n_in)``, or ``(n_steps,)`` for a single-input system.
        dt: sample spacing [s].
        x0: initial state ``(n_states,)`` (default zeros).

    Returns:
        outputs ``(n_steps, n_out)`` at the sample times ``k·dt``.
    """
    u = jnp.asarray(u)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape[1] != sys.n_inputs or u.shape[0] == 0:
        raise ValueError(
            f"u must be shaped (n_steps, {sys.n_inputs}) with n_steps >= 1 for inputs "
            f"{sys.inputs!r}; got {u.shape}"
        )
    check_choice("method", method, ("zoh", "foh"))
    check_positive("dt", dt, unit="s")
    x0 = jnp.zeros(sys.n_states) if x0 is None else jnp.asarray(x0)
    if x0.shape != (sys.n_states,):
        raise ValueError(f"x0 must be shaped ({sys.n_states},); got {x0.shape}")
    return _lsim_impl(sys, u, dt, x0, method)


@functools.partial(jax.jit, static_argnames="method")
def _lsim_impl(sys, u, dt, x0, method):
    dsys = discretize(sys, dt, method)
    u = u.astype(dsys.Ad.dtype)
    xi0 = dsys.x_to_xi(x0.astype(dsys.Ad.dtype), u[0])

    def step(xi, uk):
        return dsys.Ad @ xi + dsys.Bd @ uk, dsys.Cd @ xi + dsys.Dd @ uk

    _, y = jax.lax.scan(step, xi0, u)
    return y


def _first_true(mask, t):
    """t at the first True along the last axis (NaN where none is)."""
    i = jnp.argmax(mask, axis=-1)
    return jnp.where(jnp.any(mask, axis=-1), jnp.take(t, i), jnp.nan)


def step_info(
    t, y, yfinal, *, settling_threshold=0.02, rise_limits=(0.1, 0.9)
) -> dict[str, jax.Array]:
    r"""Step-response characteristics of sampled responses, with python-control's
    :func:`control.step_info` definitions (the response is taken to start from 0).

    - ``rise_time_s``: from the first sample at ``rise_limits[0]·yfinal`` to the first at
      ``rise_limits[1]·yfinal``;
    - ``settling_time_s``: the first sample after which ``|y/yfinal − 1| < settling_threshold``
      holds to the end of the record (NaN when the last sample is still outside: lengthen it);
    - ``overshoot_pct``: ``100·(max y − yfinal)/yfinal`` (0 when the response never passes
      yfinal);
    - ``undershoot_pct``: ``−100·min y / yfinal`` (0 when y never goes the wrong way);
    - ``peak``, ``peak_time_s``: the largest |y| and when.

    Signs are handled as python-control does (a negative ``yfinal`` flips the comparisons).
    Pure ``jnp``: batch over leading axes of ``y`` (the time axis is last), ``jit``/``vmap``-safe.
    A response with a non-finite sample, or a traced ``yfinal`` that is zero or not finite, gives
    NaN for every metric (never "settled at t = 0").

    Arguments:
        t: sample times ``(n,)`` [s], ascending.
        y: responses ``(..., n)``.
        yfinal: the steady-state value(s), broadcast against ``y[..., 0]``; nonzero.
        settling_threshold: relative band for the settling time (python-control's default 2 %).
        rise_limits: fractions of ``yfinal`` that bound the rise time.
    """
    if not 0.0 < float(settling_threshold) < 1.0:
        raise ValueError(f"settling_threshold must lie in (0, 1); got {settling_threshold!r}")
    lo, hi = rise_limits
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"rise_limits must satisfy 0 <= lo < hi <= 1; got {rise_limits!r}")
    t = jnp.asarray(t)
    y = jnp.asarray(y)
    if t.ndim != 1 or y.shape[-1:] != t.shape:
        raise ValueError(
            f"y must be shaped (..., n) with n = len(t) and t 1-D; got t {t.shape}, y {y.shape}"
        )
    yf = jnp.broadcast_to(jnp.asarray(yfinal, y.dtype), y.shape[:-1])
    if is_concrete(yf) and np.any(np.asarray(yf) == 0):
        raise ValueError("yfinal must be nonzero (the overshoot and bands are relative to it)")
    sgn = jnp.sign(yf)[..., None]
    yf_ = yf[..., None]
    rise = _first_true(sgn * (y - hi * yf_) >= 0, t) - _first_true(sgn * (y - lo * yf_) >= 0, t)
    outside = jnp.abs(y / yf_ - 1.0) >= settling_threshold
    n = t.shape[0]
    last_out = n - 1 - jnp.argmax(outside[..., ::-1], axis=-1)
    settled = jnp.where(jnp.any(outside, axis=-1), last_out + 1, 0)
    settling = jnp.where(settled < n, jnp.take(t, jnp.minimum(settled, n - 1)), jnp.nan)
    y_os = jnp.max(sgn * y, axis=-1)
    overshoot = jnp.maximum(100.0 * (jnp.abs(y_os) - jnp.abs(yf)) / jnp.abs(yf), 0.0)
    overshoot = jnp.where(y_os > 0, overshoot, 0.0)
    y_us = jnp.take_along_axis(y, jnp.argmin(sgn * y, axis=-1)[..., None], axis=-1)[..., 0]
    undershoot = jnp.where(sgn[..., 0] * y_us < 0, -100.0 * y_us / yf, 0.0)
    ipk = jnp.argmax(jnp.abs(y), axis=-1)
    out = {
        "rise_time_s": rise,
        "settling_time_s": settling,
        "overshoot_pct": overshoot,
        "undershoot_pct": undershoot,
        "peak": jnp.max(jnp.abs(y), axis=-1),
        "peak_time_s": jnp.take(t, ipk),
    }
    # NaN comparisons are False, so a NaN final value would read "never outside the band"
    meaningless = ~jnp.all(jnp.isfinite(y), axis=-1) | ~jnp.isfinite(yf) | (yf == 0)
    return {k: jnp.where(meaningless, jnp.nan, v) for k, v in out.items()}


# --------------------------------------------------------------------------------------------
# Analysis and interop
# --------------------------------------------------------------------------------------------


def poles(sys: StateSpace) -> jax.Array:
    """Eigenvalues of A [1/s], complex, shaped ``(..., n)`` (``jnp.linalg.eigvals``, JAX's numpy
    API; python-control's ``poles``)."""
    return jnp.linalg.eigvals(sys.A)


def is_stable(sys: StateSpace, margin=0.0) -> jax.Array:
    """True where every pole has real part < −margin [1/s] (asymptotic stability: A is Hurwitz),
    shaped like the batch axes."""
    return jnp.all(jnp.real(poles(sys)) < -margin, axis=-1)


def to_control(sys: StateSpace):
    """The same system as a ``control.StateSpace`` (python-control), names included. It adds
    no physical units of its own: the matrices keep the system's units."""
    try:
        import control
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "to_control needs python-control: pip install control "
            "(or install maglev_jax's test extra: pip install 'maglev_jax[test]')"
        ) from e
    if sys.A.ndim != 2:
        raise ValueError("to_control takes an unbatched StateSpace")
    return control.ss(
        np.asarray(sys.A),
        np.asarray(sys.B),
        np.asarray(sys.C),
        np.asarray(sys.D),
        inputs=list(sys.inputs),
        outputs=list(sys.outputs),
        states=list(sys.states),
    )


def linearize(
    vector_field,
    y0,
    args,
    *,
    t=0.0,
    inputs: Sequence[str] = (),
    outputs=None,
    states: Sequence[str] | None = None,
) -> StateSpace:
    r"""The Jacobian linearisation of ``ẏ = f(t, y, args)`` about ``y0`` (forward-mode,
    ``jax.jacfwd``): :math:`A = ∂f/∂y`, the columns of B are ∂f/∂(args.name) for each scalar field
    named in ``inputs`` (an ``equinox.Module`` of parameters: e.g. a thrust or a command), and
    C, D are ∂outputs/∂y, ∂outputs/∂(args.name) when ``outputs(t, y, args) -> dict`` of scalars
    is given (C = I, the states, otherwise).

    ``y0`` need not be an equilibrium (f(y0) is not subtracted: the result describes deviations
    from the trajectory through y0 to first order only where f(y0) = 0 on the states kept).
    Units follow the model's: A (i, j) in [y_i/(s·y_j)], B in [y_i/(s·u_j)], C in [out_i/y_j],
    D in [out_i/u_j], ``t`` in [s].
    """
    if not callable(vector_field):
        raise TypeError(f"vector_field must be callable f(t, y, args); got {vector_field!r}")
    y0 = jnp.asarray(y0, dtype=jnp.result_type(float))
    if y0.ndim != 1:
        raise ValueError(f"y0 must be a 1-D state vector; got shape {y0.shape}")
    inputs = tuple(inputs)
    for name in inputs:
        if not hasattr(args, name):
            raise ValueError(f"inputs: args has no field {name!r}")
        if jnp.ndim(getattr(args, name)) != 0:
            raise ValueError(f"inputs: field {name!r} must be a scalar")

    def with_inputs(u):
        if not inputs:
            return args
        return eqx.tree_at(lambda a: tuple(getattr(a, n) for n in inputs), args, tuple(u))

    u0 = jnp.asarray([getattr(args, n) for n in inputs], dtype=y0.dtype).reshape(len(inputs))
    f = lambda y, u: jnp.asarray(vector_field(t, y, with_inputs(u)))  # noqa: E731
    A, B = jax.jacfwd(f, argnums=(0, 1))(y0, u0)
    if outputs is None:
        C, D = jnp.eye(y0.shape[0], dtype=A.dtype), jnp.zeros((y0.shape[0], len(inputs)), A.dtype)
        out_names = states
    else:
        out0 = outputs(t, y0, args)
        out_names = tuple(out0)

        def g(y, u):
            o = outputs(t, y, with_inputs(u))
            return jnp.stack([jnp.asarray(o[k]) for k in out_names])

        C, D = jax.jacfwd(g, argnums=(0, 1))(y0, u0)
    return StateSpace(A, B, C, D, inputs=inputs or None, outputs=out_names, states=states)


def characteristic_polynomial(A) -> jax.Array:
    r"""Coefficients ``[1, c_{n-1}, …, c_0]`` (highest power first, as ``numpy.roots``) of
    det(sI − A), by the Faddeev–LeVerrier recursion

    .. math:: M_0 = 0,\; c_n = 1,\quad M_k = A M_{k-1} + c_{n-k+1} I,\quad
              c_{n-k} = -\frac1k \operatorname{tr}(A M_k),

    which uses only products and traces (no eigenvalues): exact in exact arithmetic, well
    conditioned for the small (n ≲ 6) stability problems here, and differentiable."""
    A = jnp.asarray(A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {A.shape}")
    n = A.shape[0]
    eye = jnp.eye(n, dtype=A.dtype)
    coeffs = [jnp.ones((), A.dtype)]
    M = jnp.zeros_like(A)
    for k in range(1, n + 1):
        M = A @ M + coeffs[-1] * eye
        coeffs.append(-jnp.trace(A @ M) / k)
    return jnp.stack(coeffs)


def hurwitz(coeffs) -> tuple[jax.Array, jax.Array]:
    r"""Routh–Hurwitz test of the polynomial ``coeffs`` (highest power first, leading > 0).

    Returns ``(minors, stable)``: the n leading principal minors Δ1…Δn of the Hurwitz matrix
    :math:`H_{ij} = a_{2j-i}` (a_k the coefficient of s^{n-k}, zero outside 0…n), and whether all
    are positive (every root in the open left half-plane). For the cubic
    s³ + a1 s² + a2 s + a3: Δ1 = a1, Δ2 = a1 a2 − a3, Δ3 = a3 Δ2.

    Units: for a characteristic polynomial in s [1/s] the coefficient a_k is in [1/s^k] and the
    minors carry the matching products; ``stable`` is a bool (no physical units).
    """
    a = jnp.asarray(coeffs)
    if a.ndim != 1 or a.shape[0] < 2:
        raise ValueError(f"coeffs must be 1-D with degree >= 1; got shape {a.shape}")
    if is_concrete(a) and not float(a[0]) > 0:
        raise ValueError(f"coeffs[0] (leading coefficient) must be > 0; got {float(a[0])}")
    n = a.shape[0] - 1
    rows = []
    for i in range(1, n + 1):
        row = []
        for j in range(1, n + 1):
            k = 2 * j - i
            row.append(a[k] if 0 <= k <= n else jnp.zeros((), a.dtype))
        rows.append(jnp.stack(row))
    H = jnp.stack(rows)
    minors = jnp.stack([jnp.linalg.det(H[:k, :k]) for k in range(1, n + 1)])
    return minors, jnp.all(minors > 0)
