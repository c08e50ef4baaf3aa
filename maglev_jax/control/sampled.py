r"""Sampled-data loops: a continuous linear plant under a discrete (microcomputer) controller —
hybrid time-domain simulation, the exact discrete equivalent (closed-loop poles) and the
time-averaged output spectrum by fast-rate lifting. Pure JAX, differentiable in every matrix
and in the sampling period.

The loop (:class:`SampledLoop`). Plant, continuous:

.. math::

    \dot x = A x + B_u v + b_w\,w(t), \qquad o = C_o x + D_o v,

with the applied (held) input v, a scalar disturbance w (e.g. the guideway velocity) entering
through the column b_w, and analysis outputs o. The controller runs at the sampling instants
t_k = kT: it reads y_k = C_y x(t_k), and

.. math::

    u_k = C_c c_k + D_c y_k + E_u v_{k-1}, \qquad c_{k+1} = A_c c_k + B_c y_k,

clipped to |u_k| ≤ u_max (valve saturation; :meth:`SampledLoop.simulate` only — the linear
analyses ignore it). Without delay the command is held at once, v = u_k on [t_k, t_{k+1}); with
one sample of computation delay (``delay=True``) it is held one period later, v = u_{k−1} — the
command computed from the sample at t_k reaches the valve at t_{k+1}. The previous command is a
loop state whenever ``delay`` is set (``E_u`` may feed it back, as a delay-aware LQR does).

Between samples the plant is integrated exactly by the zero-order-hold matrix exponential on
``substeps`` equal sub-steps dt = T/m (Φ = e^{A dt}, γ = ∫₀^{dt} e^{As} ds B_u), so
:meth:`SampledLoop.simulate` is the exact hybrid (continuous plant, discrete controller) response
at the sub-step instants; the disturbance enters as impulses of area w_i·dt at the sub-step
instants (w_i ≈ the mean of w over the sub-step).

The discrete equivalent (:meth:`SampledLoop.period_map`): the loop state z_k = [x(t_k); c_k;
v_{k−1}] evolves as z_{k+1} = A_L z_k. Its eigenvalues (:meth:`SampledLoop.poles`, |z| < 1:
stable) are the hybrid loop's decay per period; s = ln(z)/T are the equivalent continuous rates.

Spectrum (:meth:`SampledLoop.psd`). A sampled-data loop is periodically time-varying, so its
response to stationary white w is cyclostationary. Its time-averaged one-sided PSD is (e.g.
Bamieh & Pearson 1992; Araki & Ito's frequency-response gain of the lifted system)

.. math::

    S_o(ω) = Φ_w \frac{1}{T} \int_0^T \left| Y_σ(ω) \right|^2 dσ,
    \qquad Y_σ(ω) = \int o_σ(t) e^{-jω(t-σ)}\,dt,

with o_σ the response to a unit impulse of w at the time σ within a period, Φ_w the one-sided
PSD of w. We evaluate it on the fast grid (σ = j·dt, outputs sampled at dt, the sample at the
impulse instant half-weighted — impulse-invariant, trapezoidal): with the lifted system over one
period (state z, m outputs per period, the impulse at sub-step j entering as B_L^{(j)},
D_L^{(j)}), Y_j(ω) = dt·Σ_i e^{−jω(i−j)dt} [D_L^{(j)} + C_L (e^{jωT} I − A_L)^{-1} B_L^{(j)}]_i,
exact up to the aliasing of the fast rate (1/dt; the half-weight makes the error O(dt²)). For an
LTI loop (T → 0, a static controller) S_o → |G(jω)|² Φ_w (tested).

Units follow the model: x, u, y, o, w in the plant's units, ``period`` T [s], ``u_max`` in [u].

References:
    B. A. Bamieh, J. B. Pearson, "A general framework for linear periodic systems with
    applications to H∞ sampled-data control", IEEE TAC 37 (1992) 418–435.
    T. Chen, B. Francis, *Optimal Sampled-Data Control Systems*, Springer 1995 (lifting).
    G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*, 3rd ed. 1998
    (zero-order hold, computation delay).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .._checks import as_float, check_positive, is_concrete
from .._linalg import expm

__all__ = ["SampledLoop", "PSD_CHUNK"]

#: Frequencies per batched LU solve in :meth:`SampledLoop.psd` (below jaxlib 0.10's threshold for
#: splitting a LAPACK batch over its CPU thread pool; docs/known-issues.md). Under a ``vmap`` of
#: your own the batch multiplies: map over designs with ``jax.lax.map`` instead.
PSD_CHUNK = 16


def _mat(x, rows, cols, name):
    x = as_float(x)
    if x.ndim == 1 and rows == 1 and x.shape[0] == cols:
        x = x[None, :]
    if x.ndim == 1 and cols == 1 and x.shape[0] == rows:
        x = x[:, None]
    if x.shape != (rows, cols):
        raise ValueError(f"{name} must have shape ({rows}, {cols}); got {tuple(x.shape)}")
    return x


class SampledLoop(eqx.Module):
    r"""A continuous plant under a discrete controller (module docstring for the equations).

    Shapes: ``A`` (n, n), ``Bu`` (n, p), ``bw`` (n,), ``Cy`` (q, n), ``Co`` (r, n), ``Do``
    (r, p), ``Ac`` (nc, nc), ``Bc`` (nc, q), ``Cc`` (p, nc), ``Dc`` (p, q), ``Eu`` (p, p) (used
    only with ``delay``); nc may be 0 (a static controller: pass ``Ac`` of shape (0, 0) etc.).
    ``period`` T [s] > 0, ``u_max`` [u] > 0 (``inf``: no saturation), ``substeps`` m ≥ 1 sub-steps
    per period for the simulation and the spectrum. Units follow the model. Source: the
    zero-order-hold sampled-data loop (Franklin, Powell & Workman 1998).
    """

    A: jax.Array
    """Plant state matrix (n, n) [1/s]."""
    Bu: jax.Array
    """Plant input matrix (n, p) [state units/(s·u)]."""
    bw: jax.Array
    """Disturbance column (n,) [state units/(s·w)]."""
    Cy: jax.Array
    """Measurement matrix (q, n) [y/state units]: what the controller samples."""
    Co: jax.Array
    """Analysis outputs (r, n) [o/state units]."""
    Do: jax.Array
    """Analysis feedthrough of the applied input (r, p) [o/u]."""
    Ac: jax.Array
    """Controller state update (nc, nc) [-] (dimensionless, per sample)."""
    Bc: jax.Array
    """Controller input matrix (nc, q) [c/y]."""
    Cc: jax.Array
    """Command from the controller state (p, nc) [u/c]."""
    Dc: jax.Array
    """Command from the measurement (p, q) [u/y]."""
    Eu: jax.Array
    """Command from the previous command (p, p) [-] (with ``delay`` only)."""
    period: jax.Array
    """Sampling period T [s]."""
    u_max: jax.Array
    """Command saturation [u] (inf: none; simulation only)."""
    delay: bool = eqx.field(static=True)
    """One sample of computation delay (static structure)."""
    substeps: int = eqx.field(static=True)
    """Plant sub-steps per period (static structure)."""
    outputs: tuple[str, ...] = eqx.field(static=True)
    """Names of the rows of ``Co`` (static structure)."""

    def __init__(self, A, Bu, bw, Cy, Co, Do, Ac, Bc, Cc, Dc, Eu=None, *, period, u_max=jnp.inf,
                 delay=False, substeps=20, outputs=None):  # fmt: skip
        A = as_float(A)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square (n, n); got shape {tuple(A.shape)}")
        n = A.shape[0]
        Bu = as_float(Bu)
        Bu = Bu[:, None] if Bu.ndim == 1 else Bu
        p = Bu.shape[1]
        self.A = A
        self.Bu = _mat(Bu, n, p, "Bu")
        self.bw = _mat(bw, n, 1, "bw")[:, 0]
        Cy = as_float(Cy)
        q = Cy.shape[0]
        self.Cy = _mat(Cy, q, n, "Cy")
        Co = as_float(Co)
        r = Co.shape[0] if Co.ndim == 2 else 1
        self.Co = _mat(Co, r, n, "Co")
        self.Do = _mat(Do, r, p, "Do")
        Ac = as_float(Ac)
        nc = Ac.shape[0] if Ac.ndim == 2 else 0
        self.Ac = _mat(Ac, nc, nc, "Ac")
        self.Bc = _mat(Bc, nc, q, "Bc")
        self.Cc = _mat(Cc, p, nc, "Cc")
        self.Dc = _mat(Dc, p, q, "Dc")
        self.Eu = jnp.zeros((p, p)) if Eu is None else _mat(Eu, p, p, "Eu")
        check_positive("period", period, unit="s")
        check_positive("u_max", u_max, unit="[u]", allow_inf=True)
        self.period = as_float(period)
        self.u_max = as_float(u_max)
        if not isinstance(substeps, int) or isinstance(substeps, bool) or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1; got {substeps!r}")
        self.delay = bool(delay)
        self.substeps = substeps
        names = tuple(f"o{i}" for i in range(r)) if outputs is None else tuple(outputs)
        if len(names) != r:
            raise ValueError(f"outputs must name the {r} rows of Co; got {names}")
        self.outputs = names

    # ----------------------------------------------------------------------------- pieces

    @property
    def dt(self):
        """The sub-step T/m [s]."""
        return self.period / self.substeps

    def _fast(self):
        """Φ = e^{A dt} and γ = ∫₀^{dt} e^{As} ds B_u (exact zero-order hold)."""
        n, p = self.Bu.shape
        M = jnp.zeros((n + p, n + p)).at[:n, :n].set(self.A).at[:n, n:].set(self.Bu)
        E = expm(M * self.dt)
        return E[:n, :n], E[:n, n:]

    def _sizes(self):
        n, p = self.Bu.shape
        return n, p, self.Ac.shape[0], p if self.delay else 0

    def _law(self):
        """The command u_k = Ux x_k + Uz ζ_k and the applied input v_k = Vx x_k + Vz ζ_k over the
        loop's non-plant states ζ = [c; v_prev]."""
        n, p, nc, nd = self._sizes()
        Ux = self.Dc @ self.Cy
        Uz = jnp.concatenate([self.Cc, self.Eu[:, :nd]], axis=1)
        if self.delay:
            Vx = jnp.zeros((p, n))
            Vz = jnp.concatenate([jnp.zeros((p, nc)), jnp.eye(p)], axis=1)
        else:
            Vx, Vz = Ux, Uz
        return Ux, Uz, Vx, Vz

    def period_map(self):
        r"""The discrete equivalent over one period: ``(A_L, Phis, Gammas)`` with ``A_L`` the map
        z_k → z_{k+1} of the loop state z = [x; c; v_prev] (delay only), and the sub-step powers
        Φ^i, Γ_i = Σ_{l<i} Φ^l γ for i = 0..m (stacked, for the lifting). Units follow the
        model. Source: zero-order-hold lifting (Chen & Francis 1995)."""
        n, p, nc, nd = self._sizes()
        Phi, gam = self._fast()

        def step(carry, _):
            P, G = carry
            return (Phi @ P, Phi @ G + gam), (P, G)

        (Pm, Gm), (Ps, Gs) = jax.lax.scan(
            step, (jnp.eye(n), jnp.zeros((n, p))), None, length=self.substeps
        )
        Ux, Uz, Vx, Vz = self._law()
        top = jnp.concatenate([Pm + Gm @ Vx, Gm @ Vz], axis=1)
        ctrl = jnp.concatenate([self.Bc @ self.Cy, self.Ac, jnp.zeros((nc, nd))], axis=1)
        rows = [top, ctrl]
        if self.delay:
            rows.append(jnp.concatenate([Ux, Uz], axis=1))
        A_L = jnp.concatenate(rows, axis=0)
        return A_L, (Ps, Gs, Pm, Gm)

    @eqx.filter_jit
    def poles(self) -> jax.Array:
        """Eigenvalues of the period map z_{k+1} = A_L z_k (complex, dimensionless; |z| < 1:
        stable). ``jnp.log(z) / period`` gives the equivalent continuous rates [1/s]. Source:
        the discrete equivalent of a zero-order-hold loop (Franklin, Powell & Workman 1998)."""
        return jnp.linalg.eigvals(self.period_map()[0])

    # ----------------------------------------------------------------------------- analyses

    @eqx.filter_jit
    def psd(self, omega, w_psd=1.0, outputs=None) -> jax.Array:
        r"""Time-averaged one-sided PSD of the outputs (all, or the names in ``outputs``), shape
        (r, len(omega)), for a white disturbance w of one-sided PSD ``w_psd`` Φ_w
        [w²/(rad/s)] (module docstring): [o²/(rad/s)]; ``omega`` [rad/s]. Ignores the saturation
        (the linear loop). The resolvent is an LU solve per frequency in chunks of
        :data:`PSD_CHUNK` (docs/known-issues.md).
        Source: fast-rate lifting (Bamieh & Pearson 1992; Chen & Francis 1995)."""
        names = self.outputs if outputs is None else tuple(outputs)
        unknown = [o for o in names if o not in self.outputs]
        if unknown:
            raise ValueError(f"unknown outputs {unknown}; the loop's are {self.outputs}")
        rows = jnp.asarray([self.outputs.index(o) for o in names])
        Co, Do = self.Co[rows], self.Do[rows]
        n, p, nc, nd = self._sizes()
        m = self.substeps
        dt = self.dt
        A_L, (Ps, Gs, Pm, _) = self.period_map()
        _, _, Vx, Vz = self._law()
        # outputs at sub-step i from the loop state at the period start: C_L (m, r, nz)
        C_x = (
            jnp.einsum("rn,inm->irm", Co, Ps)
            + jnp.einsum("rn,inp,pm->irm", Co, Gs, Vx)
            + (Do @ Vx)[None]
        )
        C_z = jnp.einsum("rn,inp,pm->irm", Co, Gs, Vz) + (Do @ Vz)[None]
        C_L = jnp.concatenate([C_x, C_z], axis=2)
        nz = A_L.shape[0]
        # impulse at sub-step j: plant state Φ^{m−j} b at the period end (B_L, (nz, m)) and the
        # outputs C Φ^{i−j} b for i ≥ j inside the period (D_L, (m, r, m)), half at i = j
        Pb = jnp.einsum("inm,m->in", Ps, self.bw)  # Φ^i b, i = 0..m−1
        PbAll = jnp.concatenate([Pb, (Pm @ self.bw)[None]], axis=0)  # i = 0..m
        j = jnp.arange(m)
        B_L = jnp.zeros((nz, m), A_L.dtype).at[:n, :].set(PbAll[m - j].T)
        lag = j[:, None] - j[None, :]  # (i, j)
        OPb = jnp.einsum("rn,in->ir", Co, Pb)  # C Φ^l b, l = 0..m−1
        D_L = (
            jnp.where(
                (lag >= 0)[:, None, :],
                jnp.transpose(OPb[jnp.clip(lag, 0, m - 1)], (0, 2, 1)),
                0.0,
            )
            * jnp.where(lag == 0, 0.5, 1.0)[:, None, :]
        )
        omega = jnp.atleast_1d(as_float(omega))
        z = jnp.exp(1j * omega * self.period)
        # (zI − A_L) X = B_L per frequency: LU solves in chunks of PSD_CHUNK frequencies, each
        # below jaxlib 0.10's batch-parallel threshold, so that no two split LAPACK kernels can
        # meet in its CPU thread pool (docs/known-issues.md); a tenth of the Hessenberg path's
        # compile time under grad (0.8 s against 9 s for this loop)
        eye = jnp.eye(nz, dtype=complex)
        Bc = B_L.astype(complex)
        X = jax.lax.map(lambda zk: jnp.linalg.solve(zk * eye - A_L, Bc), z, batch_size=PSD_CHUNK)
        Y = D_L[None] + jnp.einsum("irz,wzj->wirj", C_L, X)  # (ω, i, r, j)
        ph = jnp.exp(-1j * dt * lag[None, :, :] * omega[:, None, None])  # (ω, i, j)
        Yj = dt * jnp.einsum("wij,wirj->rjw", ph, Y)
        return jnp.mean(jnp.abs(Yj) ** 2, axis=1) * as_float(w_psd)

    @eqx.filter_jit
    def simulate(self, n_periods: int, x0=None, w=None) -> dict[str, jax.Array]:
        r"""Hybrid time-domain response over ``n_periods`` sampling periods, exact at the
        sub-step instants (module docstring), with the valve saturation.

        ``x0`` (n,) the plant state at t = 0⁺ (read by the first sample; default zero),
        ``w`` (n_periods·m,) the disturbance per sub-step [w] (mean over the sub-step; default
        zero). Returns ``{"t": (N,), "x": (N, n), "o": (N, r), "v": (N, p), "u": (n_periods,
        p)}`` with N = n_periods·m, ``t`` [s], the plant state, the outputs, the applied input at
        every sub-step and the saturated commands per sample. Units follow the model. Source:
        the zero-order-hold hybrid loop (Franklin, Powell & Workman 1998).
        """
        n, p, nc, nd = self._sizes()
        m = self.substeps
        if not isinstance(n_periods, int) or n_periods < 1:
            raise ValueError(f"n_periods must be an integer >= 1; got {n_periods!r}")
        x0 = jnp.zeros(n) if x0 is None else _mat(x0, n, 1, "x0")[:, 0]
        w = jnp.zeros(n_periods * m) if w is None else as_float(w)
        if w.shape != (n_periods * m,):
            raise ValueError(
                f"w must have shape ({n_periods * m},) (n_periods·substeps); got {w.shape}"
            )
        Phi, gam = self._fast()
        dt = self.dt
        umax = self.u_max

        def sample(carry, wk):
            x, c, vprev = carry
            y = self.Cy @ x
            u = self.Cc @ c + self.Dc @ y + (self.Eu @ vprev if self.delay else 0.0)
            u = jnp.clip(u, -umax, umax)
            v = vprev if self.delay else u
            c = self.Ac @ c + self.Bc @ y

            def sub(x, wi):
                imp = self.bw * (wi * dt)
                o = self.Co @ (x + 0.5 * imp) + self.Do @ v
                return Phi @ (x + imp) + gam @ v, (x, o)

            x, (xs, os) = jax.lax.scan(sub, x, wk)
            return (x, c, u if self.delay else v), (xs, os, jnp.broadcast_to(v, (m, p)), u)

        init = (x0, jnp.zeros(nc), jnp.zeros(p))
        _, (xs, os, vs, us) = jax.lax.scan(sample, init, w.reshape(n_periods, m))
        N = n_periods * m
        return {
            "t": jnp.arange(N) * dt,
            "x": xs.reshape(N, n),
            "o": os.reshape(N, -1),
            "v": vs.reshape(N, p),
            "u": us,
        }

    def check(self) -> None:
        """Raise ``ValueError`` if a concrete loop is unstable (a period-map eigenvalue with
        |z| ≥ 1; dimensionless). Source: the discrete equivalent (:meth:`poles`)."""
        z = self.poles()
        if is_concrete(z):
            r = float(jnp.max(jnp.abs(z)))
            if not r < 1.0:
                raise ValueError(f"the sampled-data loop is unstable: max |z| = {r:.6g} >= 1")
