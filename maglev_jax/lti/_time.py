r"""Time domain: exact zero/first-order-hold discretisation (:func:`discretize`,
:class:`DiscreteStateSpace`), simulation of the lifted (blocked) recurrence (:func:`lsim`) and
step-response characteristics (:func:`step_info`)."""

from __future__ import annotations

import functools
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_choice, check_positive, is_concrete
from .._linalg import expm
from ._statespace import StateSpace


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


def lsim(
    sys: StateSpace,
    u,
    dt,
    x0=None,
    *,
    method: Literal["zoh", "foh"] = "foh",
    block: int | None = None,
) -> jax.Array:
    r"""Simulate the response to inputs sampled every ``dt``, exactly, in blocks of samples.

    Exact for inputs that are piecewise linear (``"foh"``, default; the same as
    ``scipy.signal.lsim``) or piecewise constant (``"zoh"``) between samples.

    The recurrence ``ξ[k+1] = A_d ξ[k] + B_d u[k]``, ``y[k] = C_d ξ[k] + D_d u[k]`` is not stepped
    one sample at a time but ``L`` samples at a time (the lifted system): with the block's first
    state ξ₀ and inputs ``U = (u[0] … u[L−1])``,

    .. math:: Y = \mathcal{O}\,ξ_0 + \mathcal{T}\,U,\qquad
        ξ_L = A_d^L ξ_0 + \mathcal{R}\,U,

    with :math:`\mathcal{O}` the rows :math:`C_d A_d^j`, :math:`\mathcal{T}` the lower block
    Toeplitz matrix of the Markov parameters :math:`D_d, C_d B_d, C_d A_d B_d, …` and
    :math:`\mathcal{R} = (A_d^{L-1}B_d … B_d)`. All blocks' ``𝒯 U`` and ``ℛ U`` are then two dense
    matrix products, and only the ``n_steps/L`` block-start states remain sequential. The result
    is the recurrence's, reordered (agreement to rounding, about 1e-14 relative in float64,
    ``tests/test_lti.py``); ``docs/performance.md`` gives the measured speed. A non-finite input
    sample makes its whole block non-finite (``0·inf``), not only the samples after it.

    Arguments:
        sys: unbatched system (``vmap`` this function for batches).
        u: inputs ``(n_steps, n_in)``, or ``(n_steps,)`` for a single-input system.
        dt: sample spacing [s].
        x0: initial state ``(n_states,)`` (default zeros).
        method: ``"foh"`` or ``"zoh"`` (:func:`discretize`).
        block: samples per block ``L`` (no physical units): ``None`` chooses from the system's
            size and the record length (:func:`lsim_block`); ``1`` steps sample by sample.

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
    if block is None:
        block = lsim_block(sys.n_states, sys.n_inputs, sys.n_outputs, u.shape[0])
    elif isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise ValueError(f"block must be an integer >= 1 (samples per block); got {block!r}")
    return _lsim_impl(sys, u, dt, x0, method, int(block))


def lsim_block(n_states: int, n_inputs: int, n_outputs: int, n_steps: int) -> int:
    r"""The block length :func:`lsim` uses by default (no physical units).

    The lifted products cost about ``2·L·n_in·n_out`` FLOP per sample against the recurrence's
    ``2·(n² + n·n_in + n·n_out + n_in·n_out)``, but run as large dense products near the
    machine's peak, while the recurrence runs as tiny products one sample after the other. The
    target is ``L ≈ 4 ×`` the recurrence's cost over ``n_in·n_out``, kept within 16–128; a
    divisor of ``n_steps`` within ±40 % of it is preferred (the inputs then reshape into blocks
    without a padded copy). Records shorter than two blocks are stepped sample by sample.
    Source: the block-length trade-off measured in ``studies/bench_lti.py``
    (``docs/performance.md``), 2026.

    Arguments:
        n_states, n_inputs, n_outputs: the system's sizes.
        n_steps: the record length (samples).
    """
    n, m, p = n_states, n_inputs, n_outputs
    rec = n * n + n * m + n * p + m * p
    target = int(min(128, max(16, round(4 * rec / max(m * p, 1)))))
    if n_steps < 2 * target:
        return 1
    lo, hi = max(8, int(0.6 * target)), int(1.4 * target)
    divisors = [d for d in range(lo, hi + 1) if n_steps % d == 0]
    if divisors:
        return min(divisors, key=lambda d: abs(d - target))
    return target


@functools.partial(jax.jit, static_argnames=("method", "block"))
def _lsim_impl(sys, u, dt, x0, method, block):
    dsys = discretize(sys, dt, method)
    u = u.astype(dsys.Ad.dtype)
    xi0 = dsys.x_to_xi(x0.astype(dsys.Ad.dtype), u[0])
    if block == 1:

        def step(xi, uk):
            return dsys.Ad @ xi + dsys.Bd @ uk, dsys.Cd @ xi + dsys.Dd @ uk

        _, y = jax.lax.scan(step, xi0, u)
        return y
    return _lsim_blocked(dsys, u, xi0, block)


def _lifted(dsys, L):
    """The lifted matrices of :func:`lsim`'s docstring: O (L·p, n), T (L·p, L·m), R (n, L·m)
    and A_d^L."""
    Ad, Bd, Cd, Dd = dsys.Ad, dsys.Bd, dsys.Cd, dsys.Dd
    n, m = Bd.shape
    p = Cd.shape[0]

    def power(P, _):
        return Ad @ P, P

    AL, P = jax.lax.scan(power, jnp.eye(n, dtype=Ad.dtype), None, length=L)  # P[j] = Ad^j
    CP = jnp.einsum("pn,jnk->jpk", Cd, P)  # C Ad^j
    O = CP.reshape(L * p, n)
    markov = jnp.concatenate([Dd[None], jnp.einsum("jpk,km->jpm", CP[: L - 1], Bd)], axis=0)
    lag = jnp.arange(L)[:, None] - jnp.arange(L)[None, :]
    T = jnp.where((lag >= 0)[:, :, None, None], markov[jnp.clip(lag, 0)], 0.0)  # [j, i, p, m]
    T = T.transpose(0, 2, 1, 3).reshape(L * p, L * m)
    R = jnp.einsum("jnk,km->njm", P[::-1], Bd).reshape(n, L * m)  # (Ad^{L-1}B … B)
    return O, T, R, AL


def _lsim_blocked(dsys, u, xi0, L):
    n_steps, m = u.shape
    n, p = dsys.Ad.shape[0], dsys.Cd.shape[0]
    n_blocks = -(-n_steps // L)
    if n_blocks * L != n_steps:  # zero inputs past the end only affect outputs that are dropped
        u = jnp.pad(u, ((0, n_blocks * L - n_steps), (0, 0)))
    U = u.reshape(n_blocks, L * m)
    O, T, R, AL = _lifted(dsys, L)
    # one product reads the inputs once for both the outputs' input part and the block-end states
    W = U @ jnp.concatenate([T.T, R.T], axis=1)
    Y, Z = W[:, : L * p], W[:, L * p :]

    def block_start(xi, z):
        return AL @ xi + z, xi

    _, X = jax.lax.scan(block_start, xi0, Z, unroll=8)
    if n <= 8:  # a few multiply-adds fused into the pass that writes Y, not a K = n product
        for k in range(n):
            Y = Y + X[:, k : k + 1] * O[:, k][None, :]
    else:
        Y = Y + X @ O.T
    return Y.reshape(n_blocks * L, p)[:n_steps]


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
