r"""Equilibrium, stiffness, natural frequencies and the Jacobian linearisation of the six-dof
vehicle in cruise, and its frequency responses to the rail profiles (package docstring; GA
eqs. 9–10, 21 and GA eq. 1's transfer functions; docs/PAPERS.md §1a–1d)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ... import drives, lti
from ..._checks import as_float, is_concrete
from ...magnets import halbach
from .dynamics import _outputs_from, _rhs
from .forces import _accelerations, _flat_inputs, point_positions
from .params import _LEFT, _RIGHT, INPUTS, POINTS, STATES, Params

__all__ = [
    "equilibrium",
    "magnetic_heave_stiffness",
    "matched_heave",
    "secondary_frequencies",
    "linearize",
    "cruise_poles",
    "modes",
    "rail_responses",
    "LINEAR_OUTPUTS",
]


def _check_speed(v):
    if not is_concrete(v):
        return
    vv = np.asarray(v, dtype=float)
    if vv.ndim != 0 or not np.isfinite(vv) or not vv > 0:
        raise ValueError(f"v must be a finite scalar > 0 m/s (forward cruise speed); got {vv!r}")


@jax.jit
def _equilibrium_kernel(params, v, x_start):
    p = params
    weight = p.mass * p.gravity
    gap = halbach.levitated_gap_unchecked(p.halbach, p.lsm, v, weight)  # checked below
    z = gap - p.halbach.centred_gap
    lag = halbach.drag(p.halbach, gap, v) / p.thrust_a  # thrust a·lag balances the drag
    y = jnp.zeros(24, dtype=jnp.result_type(float))
    y = y.at[0].set(x_start - lag).at[6].set(x_start - lag)
    y = y.at[2].set(z).at[8].set(z)
    k_m = -jax.grad(lambda g: halbach.levitation_lift(p.halbach, p.lsm, g, v))(gap)
    return y.at[12].set(v).at[18].set(v), k_m


def _closed_form_equilibrium(params, v, x_start=0.0):
    """(state, levitation heave stiffness) of the cruise at v; ValueError naming ``v`` where
    Halbach lift and LSM attraction cannot carry the weight at any valid gap, or only at a
    statically unstable one (concrete values)."""
    y, k_m = _equilibrium_kernel(params, as_float(v), as_float(x_start))
    if is_concrete((y, k_m, params.halbach.gap_max)):
        gap = float(np.asarray(params.halbach.centred_gap + y[2]))
        gmax = float(np.asarray(params.halbach.gap_max))
        if not 0.0 <= gap <= gmax or not float(np.asarray(k_m)) > 0:
            weight = float(np.asarray(params.mass * params.gravity))
            hi = float(np.asarray(halbach.levitation_lift(params.halbach, params.lsm, 0.0, v)))
            raise ValueError(
                f"v = {float(np.asarray(v))!r} m/s: no levitated equilibrium, Halbach lift and "
                f"LSM attraction cannot carry M·g = {weight:.6g} N at a stable gap in "
                f"[0, {gmax!r}] m (at most {hi:.6g} N at gap 0 at this speed)"
            )
    return y, k_m


def equilibrium(params: Params, v, x_start=0.0) -> jax.Array:
    r"""The levitated steady cruise at ``v`` [m/s] over a level guideway: the state at t = 0 for
    the drive ``drives.ConstantSpeed(v, start=x_start)``.

    Closed form (the layout is symmetric): all eight points at the gap where the Halbach lift
    and the LSM attraction together carry M·g (``halbach.levitated_gap``; the LSM attraction at
    each end is taken at that end's mean gap, here the common gap), both bodies at that heave
    (the secondary's pre-load carries the car body), no rotation, both bodies lagging x_start
    by drag/a (the thrust's position error balances the drag). This is exact for every
    parameter set of the model (the layout is symmetric fore–aft and left–right, thrust and
    drag act in the same plane): the accelerations vanish to rounding (tested).
    ``ValueError`` naming ``v`` for v ≤ 0 or where no gap in [0, 50 mm] carries the weight.
    Source: GA eqs. 9–10 and GA §2's LSM attraction solved for the gap (docs/PAPERS.md §1b;
    docs/design-notes.md "One GA vehicle") and GA eq. 21's thrust.
    """
    _check_speed(v)
    return _closed_form_equilibrium(params, v, x_start)[0]


def magnetic_heave_stiffness(params: Params, v) -> jax.Array:
    r"""Linearised levitation heave stiffness of the frame at the cruise equilibrium [N/m]:
    k_m = −∂(F_lift + F_LSM)/∂gap of the whole-vehicle Halbach law plus the LSM attraction at the
    equilibrium gap (``halbach.levitation_stiffness``: the Halbach stiffness less the LSM's
    negative stiffness κ·F_LSM; the wheels are clear). The six-dof model's frame heave stiffness
    is exactly this sum over the eight points and the two LSM points; it is the k1 of the
    matched two-dof model. Source: the gap derivative of GA eqs. 9–10 and of GA §2's LSM
    attraction (docs/PAPERS.md §1b; docs/design-notes.md "One GA vehicle"), by JAX autodiff."""
    _check_speed(v)
    return _closed_form_equilibrium(params, v)[1]


def matched_heave(params: Params, v) -> dict:
    r"""The two-dof heave model matched to the six-dof vehicle at speed ``v`` [m/s], as the
    field values of ``models.heave2dof.Params``: the frame mass m1 [kg], the car body m2 [kg],
    the linearised levitation heave stiffness k1 = :func:`magnetic_heave_stiffness` [N/m] with
    no magnetic damping (c1 = 0 N·s/m), and the four corners' vertical secondary, k2 = 4 k_z
    [N/m], c2 = 4 c_z [N·s/m] (for the GA preset the paper's eight springs and dampers:
    4.61e5 N/m, 4.4e4 N·s/m) (``heave2dof.Params(**matched_heave(p, v))``; a model never imports
    another, so this returns the values). Source: GA §5.3 (the six-dof vehicle against the
    two-dof of GA eq. 8, docs/PAPERS.md §1d)."""
    return {
        "m1": params.m_frame,
        "m2": params.m_carbody,
        "k1": magnetic_heave_stiffness(params, v),
        "c1": jnp.zeros_like(params.m_frame),
        "k2": 4 * params.k_secondary[2],
        "c2": 4 * params.c_secondary[2],
    }


@jax.jit
def _carbody_matrices(params):
    """Car-body mass, stiffness and damping matrices (6 × 6, dofs x, y, z, roll, pitch, yaw)
    on the secondary with the frame held at its design position (jacfwd of the model's forces)."""
    p = params
    cmd = drives.ConstantSpeed(1.0)
    inputs = _flat_inputs(jnp.result_type(float))
    z = jnp.zeros(6, dtype=jnp.result_type(float))
    q0 = jnp.zeros(24, dtype=z.dtype)
    M = jnp.concatenate([jnp.full(3, p.m_carbody), p.I_carbody])

    def gen_force(qc, vc):
        y = q0.at[6:12].set(qc).at[18:24].set(vc)
        acc, _ = _accelerations(0.0, y, p, cmd, inputs)
        return acc[6:12] * M

    K = -jax.jacfwd(gen_force, argnums=0)(z, z)
    C = -jax.jacfwd(gen_force, argnums=1)(z, z)
    return jnp.diag(M), K, C


_SECONDARY_MODES = ("surge_pitch_1", "surge_pitch_2", "sway_roll_1", "sway_roll_2", "bounce", "yaw")


def secondary_frequencies(params: Params) -> dict:
    r"""Undamped natural frequencies [Hz] of the car body on the secondary with the frame held
    still (the "secondary" modes, GA §5.3: ≈ 1 Hz).

    From the 6 × 6 stiffness and mass matrices of the model (jacfwd): bounce, yaw, and the two
    coupled pairs (surge, pitch) and (sway, roll) — coupled because the springs act
    ``carbody_height`` below the car body's CG, which also gives the −m_c g h_c gravity
    stiffness in pitch and roll. Closed forms (the test reference): bounce √(4k_z/m_c)/2π; yaw
    √(4(k_y a² + k_x b²)/I_zz)/2π; each pair the eigenvalues of M⁻¹K with
    K = 4[[k, ±k h], [±k h, k h² + k_z s²]] − m_c g h e₂e₂ᵀ (s = a for pitch, b for roll).

    Returns ``{name: Hz}`` with names ``bounce``, ``yaw``, ``surge_pitch_1``/``_2``,
    ``sway_roll_1``/``_2`` (lower first), and ``"damping_ratio"`` ``{name: ζ}`` of the damped
    clamped-frame modes (from the 12 × 12 first-order system).
    """
    M, K, C = (np.asarray(a) for a in _carbody_matrices(params))
    out, zeta = {}, {}
    groups = {"surge_pitch": [0, 4], "sway_roll": [1, 3], "bounce": [2], "yaw": [5]}
    for name, idx in groups.items():
        Mi, Ki, Ci = M[np.ix_(idx, idx)], K[np.ix_(idx, idx)], C[np.ix_(idx, idx)]
        w2 = np.sort(np.linalg.eigvals(np.linalg.solve(Mi, Ki)).real)
        n = len(idx)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(Mi, Ki),
                                                       -np.linalg.solve(Mi, Ci)]])  # fmt: skip
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(np.abs(lam))]
        labels = [name] if n == 1 else [f"{name}_1", f"{name}_2"]
        for k, lab in enumerate(labels):
            out[lab] = float(np.sqrt(w2[k]) / (2 * np.pi))
            zeta[lab] = float(-lam[k].real / abs(lam[k])) if k < lam.size else float("nan")
    out = {k: out[k] for k in _SECONDARY_MODES}
    out["damping_ratio"] = {k: zeta[k] for k in _SECONDARY_MODES}
    return out


#: Scalar outputs of :func:`linearize` (plus ``gap_<point>`` for the eight points).
LINEAR_OUTPUTS = (
    "cabin_vert_acc",
    "cabin_lat_acc",
    "cabin_lat_acc_inertial",
    "cabin_long_acc",
    "carbody_heave",
    "carbody_pitch",
    "carbody_roll",
    "carbody_sway",
    "carbody_yaw",
) + tuple(f"gap_{pt}" for pt in POINTS)


def _scalar_outputs(out):
    d = {k: out[k] for k in LINEAR_OUTPUTS if not k.startswith("gap_")}
    for i, pt in enumerate(POINTS):
        d[f"gap_{pt}"] = out["gap"][i]
    return jnp.stack([d[k] for k in LINEAR_OUTPUTS])


@jax.jit
def _jacobians(params, y0, command):
    dtype = y0.dtype

    def split(u):
        return u[:8], jnp.zeros(8, dtype), u[8:]

    def f(y, u):
        return _rhs(0.0, y, params, command, split(u))[0]

    def g(y, u):
        return _scalar_outputs(_outputs_from(0.0, y, params, command, split(u)))

    u0 = jnp.zeros(10, dtype)
    A, B = jax.jacfwd(f, argnums=(0, 1))(y0, u0)
    C, D = jax.jacfwd(g, argnums=(0, 1))(y0, u0)
    return A, B, C, D


def linearize(params: Params, v) -> lti.StateSpace:
    r"""Jacobian linearisation (``jax.jacfwd``) about the cruise :func:`equilibrium` at ``v``
    [m/s] over a level guideway: states ``STATES``, inputs ``INPUTS`` (the eight point
    elevations and the two LSM-point alignments [m]), outputs ``LINEAR_OUTPUTS``.

    The elevation *rates* enter only the wheel damper, which is 20 mm clear in cruise (its
    gradient < 1e-70): they are left out. The surge position is absolute (x_des = V t): the
    linear model describes deviations from the steady cruise. Source: first-order Taylor
    (Jacobian) expansion of the model of docs/PAPERS.md §1d (module docstring).
    """
    y0 = equilibrium(params, v)
    A, B, C, D = _jacobians(params, y0, drives.ConstantSpeed(v))
    return lti.StateSpace(A, B, C, D, inputs=INPUTS, outputs=LINEAR_OUTPUTS, states=STATES)


def cruise_poles(params: Params, v) -> jax.Array:
    """Eigenvalues [1/s] of the cruise linearisation at ``v`` [m/s] (24, complex): the modal
    stability check of GA §5.2 (Hurwitz: all Re λ < 0) on the six-dof model."""
    return lti.poles(linearize(params, v))


def modes(params: Params, v) -> list[dict]:
    r"""The cruise linearisation's modes at ``v``: one dict per oscillatory (or real) mode with
    ``hz`` (undamped |λ|/2π), ``damping_ratio`` −Re λ/|λ|, ``real`` Re λ [1/s] and ``dof`` (the
    state with the largest share of the eigenvector's mass-weighted position part), sorted by
    frequency; ``v`` [m/s], ``hz`` [Hz], ``damping_ratio`` [-]. Source: eigen-decomposition
    (``numpy.linalg.eig``) of :func:`linearize`'s A."""
    sys = linearize(params, v)
    lam, vec = np.linalg.eig(np.asarray(sys.A))
    p = params
    mf, mc = np.full(3, float(p.m_frame)), np.full(3, float(p.m_carbody))
    w = np.sqrt(np.concatenate([mf, np.asarray(p.I_frame), mc, np.asarray(p.I_carbody)]))
    out = []
    for k in np.argsort(np.abs(lam)):
        if lam[k].imag < 0:
            continue
        share = np.abs(vec[:12, k]) * w
        out.append(
            {
                "hz": float(abs(lam[k]) / (2 * np.pi)),
                "damping_ratio": float(-lam[k].real / abs(lam[k])) if lam[k] != 0 else 0.0,
                "real": float(lam[k].real),
                "dof": STATES[int(np.argmax(share))],
            }
        )
    return out


def rail_responses(params: Params, v, omega, outputs=LINEAR_OUTPUTS) -> jax.Array:
    r"""Frequency responses of ``outputs`` to the three guideway profiles, complex
    ``(n_out, 3, n_omega)``: columns (left rail elevation, right rail elevation, alignment).

    Point i, x_i ahead of the frame's CG, sees the profile at x_f + x_i = V t + x_i, i.e. the
    profile's harmonic e^{jΩx} (Ω = ω/V) with the lead e^{jωx_i/V}; the rail's response is
    Σ_{i∈rail} H_i(jω) e^{jωx_i/V}. Multiply the output PSD by a window's
    ``guideway.spectra.pad_averaging`` factor for profiles averaged as in
    :meth:`Guideway.seen_by_pads`. Symmetric excitation (one profile under both rails): add the
    first two columns. ``omega`` ω [rad/s], ``v`` [m/s]; entries in [output unit/m] (e.g.
    [(m/s²)/m] for ``cabin_vert_acc``). Source: the Fourier shift theorem on :func:`linearize`'s
    point inputs (GA eq. 1's transfer-function approach, docs/PAPERS.md §1a).
    """
    _check_speed(v)
    sys = linearize(params, v).select(outputs=outputs)
    omega = jnp.asarray(omega, dtype=jnp.result_type(float))
    if omega.ndim != 1:
        raise ValueError(f"omega must be a 1-D array of frequencies in rad/s; got {omega.shape}")
    return _rail_kernel(params, sys, as_float(v), omega)


@jax.jit
def _rail_kernel(params, sys, v, omega):
    H = lti.freqresp(sys, omega)  # (n_out, 10, n_omega)
    pts = point_positions(params)
    lead_m = jnp.exp(1j * omega[None, :] * pts["magnet"][:, 0:1] / v)  # (8, n_omega)
    lead_l = jnp.exp(1j * omega[None, :] * pts["lsm"][:, 0:1] / v)  # (2, n_omega)
    left = jnp.sum(H[:, _LEFT, :] * lead_m[_LEFT], axis=1)
    right = jnp.sum(H[:, _RIGHT, :] * lead_m[_RIGHT], axis=1)
    align = jnp.sum(H[:, 8:10, :] * lead_l, axis=1)
    return jnp.stack([left, right, align], axis=1)
