r"""Elastic girders on spring–damper bearings for the Transrapid guideway (issue 20, item 3):
the rigid girders of :class:`~maglev_jax.guideway.girders.RigidGirders` (heave and pitch on two
bearings, 63 / 100 Hz) with their bending added, by mode superposition of the finite-element
beam of :mod:`maglev_jax.guideway.beams` (docs/PAPERS.md §3: the real girder's first bending
mode lies near 20–30 Hz, "not in the rigid model"; design notes:
docs/transrapid-elastic-girders.md).

Model
-----
Each of the ``n_girders`` identical girders (length ℓ, end to end from ``start`` as the rigid
ones) is a uniform Euler–Bernoulli beam (bending stiffness EI, mass per length μ) resting on
one vertical spring–damper bearing (k, d: one girder end's elastomer plates combined, the 2-D
model) at ``x_c ∓ a`` — a beam of three segments (overhang e = ℓ/2 − a, span 2a, overhang e),
free ends, ``"spring"`` supports at the bearings. Its lowest ``n_modes`` modes of the undamped
girder on its bearing springs (:func:`maglev_jax.guideway.beams.modes`: circular frequencies
ω_j, shapes Ψ_j mass-normalised, ∫μΨ_iΨ_j = δ_ij) carry the girder's displacement about its
dead-weight equilibrium, z up:

.. math::

    w(x, t) = \sum_j Ψ_j(x − x_0)\,q_j(t),\qquad
    \ddot q + (C_b + C_s)\dot q + Ω^2 q = Q,\qquad Q_j = −\sum_i F_i Ψ_j(x_i)

with Ω = diag(ω_j), ``x_0`` the girder's rear end, F_i [N] the downward loads at x_i (each
magnet's part on the girder, as two halves about its centroid: "Loads" below,
:func:`modal_loads`), and two damping matrices (the damping is not modal, so the modes couple
through it):

- the bearings' viscous dampers, as in the rigid model: ``C_b = d Σ_b Ψ(x_b) Ψ(x_b)ᵀ``;
- the concrete's structural damping on the *bending* strain energy only, a
  frequency-independent ratio ζ_s: ``C_s = 2ζ_s Ω^{-1/2} B Ω^{-1/2}`` with
  ``B = Ω² − k Σ_b Ψ(x_b)Ψ(x_b)ᵀ`` (ΨᵀK_beamΨ, the beam's stiffness without the bearing
  springs, projected on the modes kept; positive semi-definite), so mode j gets
  ζ_s·B_jj/ω_j² of critical — ζ_s in a pure bending mode, nothing in a rigid-body motion on
  the bearings (a hysteretic material, not Rayleigh damping that grows with ω).

The bearing (compressive) force on the foundation is ``m g/2 − k w_b − d ẇ_b`` (the girder's
dead weight shared equally, a statically determinate beam on two supports), w_b = w(x_b)
(:func:`bearing_forces`); the vehicle model uses its mode-acceleration form, the exact static
reactions of the current load plus the modes' dynamic part
(:func:`bearing_forces_mode_acceleration`: six modes alone miss 0.6 % of a static reaction).
The foundations carry two girders each as in the rigid model
(:func:`maglev_jax.guideway.girders.foundation_loads` takes these girders as well: it uses
``length`` and ``bearing_offset`` only).

The rigid limit: for EI → ∞ the two lowest modes are the rigid heave and pitch on the bearings
(Ψ = 1/√m and (x − x_c)/√I, I = mℓ²/12 for the uniform beam) at √(2k/m) and √(2ka²/I), C_s
vanishes on them and C_b is the rigid model's damping: the model with ``n_modes=2`` tends to
:class:`~maglev_jax.guideway.girders.RigidGirders` (0.08 % off in frequency at EI = 1e13 N·m²;
``tests/test_guideway_elastic.py``).

Loads
-----
A magnet's force on a girder is the part of its line load on it (share φ and first moment μ
about the magnet centre, :func:`maglev_jax.magnets.transrapid.part_share`), centred at its
centroid x̄ = x_m + μ/φ. The vehicle model applies each part as two halves at x̄ ± σ, σ = φσ₀
(σ₀ the whole magnet's standard deviation of its line load, 0.83 m for the 3.1 m magnet; for
a part cut at a joint σ shrinks with its share, as a uniform load's with its length):
:func:`modal_loads`. That matches the part's first three moments, so it is exact for the
rigid-body shapes (the rigid limit holds) and for quadratic ones; against quadrature of the
magnets' line loads over a fully covered girder the first and third (symmetric) modes'
generalized forces are within 1 % (the resultant at x̄ alone: the first mode 4 % off, the
third 7–12 %; ``tests/test_guideway_elastic.py``). Between finite-element nodes Ψ is the
Hermite interpolant of the beam (``beams.shape_at``).
"""

from __future__ import annotations

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float, check_positive, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from . import beams as bm
from . import girders as gi

__all__ = [
    "ElasticGirders",
    "TRANSRAPID_EI",
    "TRANSRAPID_STRUCTURAL_DAMPING",
    "beam",
    "natural_frequencies_hz",
    "heave_mode",
    "shapes",
    "modal_loads",
    "bearing_deflections",
    "bearing_forces",
    "bearing_forces_mode_acceleration",
    "accelerations",
    "deflection",
    "energy",
    "rigid_equivalent",
]

#: Bending stiffness of the Transrapid girder [N·m²] (assumed, docs/PAPERS.md §3 gives none): a
#: concrete section with E = 35 GPa (C40/50, EN 1992-1-1 Table 3.1) and I = 0.17 m⁴ (with the
#: 35 t / 9.3 m mass, A = 1.5 m² of reinforced concrete at 2500 kg/m³: e.g. a solid 1.29 m wide,
#: 1.16 m deep section), chosen so that the first mode on the bearings lies inside the paper's
#: 20–30 Hz (25.6 Hz on the bearings; 27.3 Hz pinned at the bearings).
TRANSRAPID_EI = 35e9 * 0.17
#: Structural damping ratio of the concrete girder in bending [-] (assumed: EN 1991-2 Table 6.6
#: lower limits for a 9.3 m span are 1.75 % prestressed and 2.25 % reinforced concrete).
TRANSRAPID_STRUCTURAL_DAMPING = 0.02


_INPUTS = ("length", "bearing_offset", "EI", "mass_per_length", "bearing_stiffness",
           "bearing_damping", "structural_damping_ratio", "start", "gravity", "n_girders",
           "n_modes", "elements_per_segment")  # fmt: skip


def _validate(length, bearing_offset, EI, mass_per_length, k, d, zeta, gravity, n_girders,
              n_modes, elements_per_segment):  # fmt: skip
    positive = (("length", length, "m"), ("EI", EI, "N·m²"),
                ("mass_per_length", mass_per_length, "kg/m"), ("bearing_stiffness", k, "N/m"),
                ("gravity", gravity, "m/s²"))  # fmt: skip
    for name, v, unit in positive:
        check_positive(name, v, unit=unit)
    check_positive("bearing_damping", d, allow_zero=True, unit="N·s/m")
    check_positive("structural_damping_ratio", zeta, allow_zero=True, unit="[-]")
    check_positive("bearing_offset", bearing_offset, unit="m")
    if is_concrete((bearing_offset, length)):
        a, half = float(np.max(np.asarray(bearing_offset))), 0.5 * float(np.min(np.asarray(length)))
        if a >= half:
            raise ValueError(
                f"bearing_offset must lie in (0, length/2 = {half:g}) m (the bearings sit "
                f"under the girder, with an overhang beyond each); got {a:g} m"
            )
    for name, v, lo in (("n_girders", n_girders, 1), ("n_modes", n_modes, 1),
                        ("elements_per_segment", elements_per_segment, 2)):  # fmt: skip
        if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}; got {v!r}")
    n_dof = 2 * (3 * elements_per_segment + 1)
    if n_modes > n_dof:
        raise ValueError(f"n_modes must be <= {n_dof} (the beam's dofs); got {n_modes}")


class ElasticGirders(gi.GirderLine, ParamModule):
    r"""Elastic girders on a spring–damper bearing at each end, by mode superposition of the
    finite-element beam (module docstring). Source: docs/PAPERS.md §3 (Hägele & Dignath 2008
    §2.2.2 and §5.3: 9.3 m, 35 t, 40 µm bearings, first bending mode 20–30 Hz); the beam of
    :mod:`maglev_jax.guideway.beams`. Lengths [m], EI [N·m²], mass per length [kg/m], stiffness
    [N/m], damping [N·s/m].

    The modes are computed at construction (``eigh``, differentiable in the fields, also inside
    ``jit``/``vmap``) and stored in the derived fields; :meth:`replace` rebuilds them. Concrete
    values are validated (``ValueError`` naming the field and its range): length, EI, mass per
    length, bearing stiffness and gravity finite and > 0, damping and ζ_s ≥ 0,
    ``bearing_offset`` in (0, length/2), integers ≥ 1 (``elements_per_segment`` ≥ 2).

    Fields:
    """

    length: jax.Array = eqx.field(converter=as_float)
    """Girder length ℓ [m] (docs/PAPERS.md §3: 9.3 m)."""
    bearing_offset: jax.Array = eqx.field(converter=as_float)
    """Distance a of each bearing from the girder centre [m] (as RigidGirders: 4.25 m)."""
    EI: jax.Array = eqx.field(converter=as_float)
    """Bending stiffness [N·m²] (assumed, :data:`TRANSRAPID_EI`)."""
    mass_per_length: jax.Array = eqx.field(converter=as_float)
    """Mass per length μ [kg/m] (docs/PAPERS.md §3: 35 t over 9.3 m)."""
    bearing_stiffness: jax.Array = eqx.field(converter=as_float)
    """Stiffness k of one girder end's bearing [N/m] (as RigidGirders: 40 µm under the load)."""
    bearing_damping: jax.Array = eqx.field(converter=as_float)
    """Viscous damping d of one end's bearing [N·s/m] (as RigidGirders: 5 % in rigid heave)."""
    structural_damping_ratio: jax.Array = eqx.field(converter=as_float)
    """Structural damping ζ_s of the bending [-] (assumed, 2 %: module docstring)."""
    start: jax.Array = eqx.field(converter=as_float)
    """Position of the first dynamic girder's rear end (joint 0) [m] (assumed: 0)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """Gravitational acceleration g [m/s²] (standard)."""
    n_girders: int = eqx.field(static=True)
    """Number of dynamic girders [-] (docs/PAPERS.md §3: at least three)."""
    n_modes: int = eqx.field(static=True)
    """Modes kept per girder [-] (default 6: up to about 470 Hz, above the slot period's
    322 Hz at 100 km/h)."""
    elements_per_segment: int = eqx.field(static=True)
    """Static structure, no units: finite elements per beam segment (overhang, span, overhang)."""
    omega: jax.Array
    """Derived: circular frequencies ω_j of the undamped girder on its bearings [rad/s],
    (n_modes,)."""
    node_x: jax.Array
    """Derived: finite-element node positions from the girder's rear end [m], (n_nodes,)."""
    node_w: jax.Array
    """Derived: mass-normalised shapes at the nodes [1/√kg] (w = Ψ q, q in √kg·m), (n_nodes,
    n_modes)."""
    node_slope: jax.Array
    """Derived: their slopes at the nodes [1/(√kg·m)], (n_nodes, n_modes)."""
    bearing_shapes: jax.Array
    """Derived: the shapes at the rear and front bearing [1/√kg], (2, n_modes)."""
    modal_damping: jax.Array
    """Derived: the modal damping matrix C_b + C_s [1/s], (n_modes, n_modes) (module
    docstring)."""
    effective_mass_fraction: jax.Array
    """Derived: each mode's effective-mass fraction for a uniform vertical translation [-]."""

    def __init__(self, length, bearing_offset, EI, mass_per_length, bearing_stiffness,
                 bearing_damping, structural_damping_ratio=TRANSRAPID_STRUCTURAL_DAMPING,
                 start=0.0, gravity=STANDARD_GRAVITY, n_girders=3, n_modes=6,
                 elements_per_segment=16):  # fmt: skip
        _validate(length, bearing_offset, EI, mass_per_length, bearing_stiffness,
                  bearing_damping, structural_damping_ratio, gravity, n_girders, n_modes,
                  elements_per_segment)  # fmt: skip
        self.length = as_float(length)
        self.bearing_offset = as_float(bearing_offset)
        self.EI = as_float(EI)
        self.mass_per_length = as_float(mass_per_length)
        self.bearing_stiffness = as_float(bearing_stiffness)
        self.bearing_damping = as_float(bearing_damping)
        self.structural_damping_ratio = as_float(structural_damping_ratio)
        self.start = as_float(start)
        self.gravity = as_float(gravity)
        self.n_girders = int(n_girders)
        self.n_modes = int(n_modes)
        self.elements_per_segment = int(elements_per_segment)
        (self.omega, self.node_x, self.node_w, self.node_slope, self.bearing_shapes,
         self.modal_damping, self.effective_mass_fraction) = _modal_data(
            self.length, self.bearing_offset, self.EI, self.mass_per_length,
            self.bearing_stiffness, self.bearing_damping, self.structural_damping_ratio,
            n_modes=self.n_modes, elements_per_segment=self.elements_per_segment)  # fmt: skip

    def replace(self, **changes) -> ElasticGirders:
        """A copy with the named input fields changed (each in its field's unit, e.g. [N/m]),
        rebuilt through the constructor: the checks run and the modes are recomputed. The
        derived fields (``omega`` …) cannot be set (``TypeError`` listing the valid names).
        Source: equinox Module construction (``maglev_jax._params``)."""
        unknown = [n for n in changes if n not in _INPUTS]
        if unknown:
            raise TypeError(f"ElasticGirders.replace: unknown field(s) {unknown}; valid fields: "
                            f"{', '.join(_INPUTS)}")  # fmt: skip
        return type(self)(**{**{n: getattr(self, n) for n in _INPUTS}, **changes})

    @classmethod
    def transrapid(
        cls,
        *,
        full_load=gi.TRANSRAPID_FULL_LOAD,
        compression=gi.TRANSRAPID_COMPRESSION,
        damping_ratio=0.05,
        EI=TRANSRAPID_EI,
        n_girders: int = 3,
        n_modes: int = 6,
        **overrides,
    ) -> ElasticGirders:
        r"""The Transrapid girders of docs/PAPERS.md §3 made elastic: ℓ = 9.3 m, μ = 35 t / 9.3 m,
        bearings at a = 4.25 m from the centre with k per end from ``compression`` [m] (40 µm)
        under ``full_load`` [N] and d for ``damping_ratio`` [-] of critical in rigid heave —
        the bearings of :meth:`RigidGirders.transrapid
        <maglev_jax.guideway.girders.RigidGirders.transrapid>` — and the bending stiffness
        ``EI`` [N·m²] (:data:`TRANSRAPID_EI`: first mode 25.6 Hz), ζ_s = 2 %. Keyword
        overrides replace fields (after the derivation)."""
        rigid = gi.RigidGirders.transrapid(full_load=full_load, compression=compression,
                                           damping_ratio=damping_ratio)  # fmt: skip
        values = dict(
            length=rigid.length,
            bearing_offset=rigid.bearing_offset,
            EI=EI,
            mass_per_length=rigid.mass / rigid.length,
            bearing_stiffness=rigid.bearing_stiffness,
            bearing_damping=rigid.bearing_damping,
            structural_damping_ratio=TRANSRAPID_STRUCTURAL_DAMPING,
            n_girders=n_girders,
            n_modes=n_modes,
        )
        return cls(**{**values, **overrides})

    @property
    def mass(self) -> jax.Array:
        """Girder mass μℓ [kg]."""
        return self.mass_per_length * self.length

    @property
    def pitch_inertia(self) -> jax.Array:
        """Pitch inertia of the uniform girder about its centre, μℓ³/12 [kg·m²]."""
        return self.mass_per_length * self.length**3 / 12.0


def _beam(length, a, EI, mu, k, elements_per_segment) -> bm.Beam:
    e = 0.5 * length - a
    z = jnp.zeros_like(k)
    return bm.Beam(jnp.stack([e, 2 * a, e]), EI, mu, ("free", "spring", "spring", "free"),
                   support_stiffness=jnp.stack([z, k, k, z]),
                   elements_per_segment=elements_per_segment)  # fmt: skip


@functools.partial(jax.jit, static_argnames=("n_modes", "elements_per_segment"))
def _modal_data(length, a, EI, mu, k, d, zeta, *, n_modes, elements_per_segment):
    """The derived fields of ElasticGirders (module docstring), compiled once per layout."""
    m = bm.modes(_beam(length, a, EI, mu, k, elements_per_segment), n_modes)
    e = elements_per_segment
    shapes_b = m.w[jnp.array([e, 2 * e])]
    pb = shapes_b.T @ shapes_b  # Σ_b Ψ(x_b)Ψ(x_b)ᵀ
    bending = jnp.diag(m.omega**2) - k * pb  # ΨᵀK_beamΨ: the bending strain energy
    r = 1.0 / jnp.sqrt(m.omega)
    damping = d * pb + 2 * zeta * (r[:, None] * bending * r[None, :])
    # no hinges: the left and right slopes agree
    return m.omega, m.node_x, m.w, m.theta_right, shapes_b, damping, m.effective_mass_fraction


def beam(g: ElasticGirders) -> bm.Beam:
    """One girder as a :class:`~maglev_jax.guideway.beams.Beam` (lengths [m], EI [N·m²], μ
    [kg/m], bearing springs [N/m]): overhang, span 2a, overhang; free ends, springs at the
    bearings. Source: the module docstring (docs/PAPERS.md §3 girder on two bearings)."""
    return _beam(g.length, g.bearing_offset, g.EI, g.mass_per_length, g.bearing_stiffness,
                 g.elements_per_segment)  # fmt: skip


def natural_frequencies_hz(g: ElasticGirders) -> jax.Array:
    """Undamped frequencies ω_j/2π of one girder on its bearings [Hz], (n_modes,). Source: the
    finite-element beam (module docstring; docs/PAPERS.md §3: first bending 20–30 Hz)."""
    return g.omega / (2 * math.pi)


def heave_mode(g: ElasticGirders) -> jax.Array:
    """Index [-] of the kept mode with the largest effective mass for a vertical translation
    of the girder (its 'heave' mode: the rigid heave for a stiff girder, the first bending
    mode for the Transrapid's). Source: the participation of ``beams.modes``."""
    return jnp.argmax(g.effective_mass_fraction)


def shapes(g: ElasticGirders, s):
    r"""Mode shapes and their slopes at the girder-local positions ``s`` [m] from the girder's
    rear end (clipped to [0, ℓ]): ``(Ψ [1/√kg], Ψ' [1/(√kg·m)])``, each ``s.shape + (n_modes,)``;
    the cubic Hermite interpolant of the finite-element nodes (C¹ in s). Source: the Hermite
    shape functions of ``beams.shape_at`` (Przemieniecki 1968)."""
    s = jnp.clip(as_float(s), 0.0, g.length)
    xs = g.node_x
    i = jnp.clip(jnp.searchsorted(xs, s, side="right") - 1, 0, xs.size - 2)
    h = (xs[i + 1] - xs[i])[..., None]
    t = jnp.clip((s - xs[i])[..., None] / h, 0.0, 1.0)
    w0, w1 = g.node_w[i], g.node_w[i + 1]
    t0, t1 = g.node_slope[i], g.node_slope[i + 1]
    val = ((1 - 3 * t**2 + 2 * t**3) * w0 + h * (t - 2 * t**2 + t**3) * t0
           + (3 * t**2 - 2 * t**3) * w1 + h * (t**3 - t**2) * t1)  # fmt: skip
    slope = ((6 * t**2 - 6 * t) / h * w0 + (1 - 4 * t + 3 * t**2) * t0
             + (6 * t - 6 * t**2) / h * w1 + (3 * t**2 - 2 * t) * t1)  # fmt: skip
    return val, slope


def modal_loads(g: ElasticGirders, x_part, share, moment, spread=None):
    r"""Influence of distributed load parts on the modes (module docstring, "Loads"): for parts
    of force factor ``share`` φ [-] and first moment ``moment`` μ [m] about the load point
    ``x_part`` [m] (global), each of shape (n_loads, n_girders) (the part on girder g), returns
    ``(P, P')`` of shape (n_loads, n_girders, n_modes): P [1/√kg] and its slope term P'
    [1/(√kg·m)], so that a downward force F·φ gives the generalized forces −F P and a surface
    moving with the load is seen through P q (rates P q̇ + v P' q).

    The part acts at its centroid x̄ = x + μ/φ: with ``spread`` σ [m] (the part's standard
    deviation about x̄, same shape) as two halves at x̄ ± σ, P = φ[Ψ(x̄ − σ) + Ψ(x̄ + σ)]/2 —
    the two-point rule that matches the part's zeroth, first and second moments, exact for
    quadratic shapes — else as its resultant at x̄, P = φΨ(x̄) (points clipped to the girder,
    x_0g its rear end). Both are exact for the rigid-body shapes. Source: the moments of a
    line load (Gauss-type quadrature; docs/PAPERS.md §3 magnet forces)."""
    x, phi, mu = as_float(x_part), as_float(share), as_float(moment)
    safe = jnp.where(jnp.abs(phi) > 1e-12, phi, 1.0)
    centroid = x + jnp.where(jnp.abs(phi) > 1e-12, mu / safe, 0.0)
    local = centroid - g.joint_positions()[:-1]
    if spread is None:
        psi, dpsi = shapes(g, local)
    else:
        sigma = as_float(spread)
        (p0, d0), (p1, d1) = shapes(g, local - sigma), shapes(g, local + sigma)
        psi, dpsi = 0.5 * (p0 + p1), 0.5 * (d0 + d1)
    return phi[..., None] * psi, phi[..., None] * dpsi


def bearing_deflections(g: ElasticGirders, q) -> jax.Array:
    """Upward displacement of each girder at its rear and front bearing [m], (n_girders, 2),
    for modal coordinates ``q`` [√kg·m] (n_girders, n_modes). Source: mode superposition
    (module docstring)."""
    return as_float(q) @ g.bearing_shapes.T


def bearing_forces(g: ElasticGirders, q, qdot) -> jax.Array:
    """Compressive bearing forces on the foundations [N], (n_girders, 2) (rear, front):
    ``m g/2 − k w_b − d ẇ_b`` (dead weight included) for modal coordinates ``q`` [√kg·m] and
    rates ``qdot`` [√kg·m/s] (n_girders, n_modes). Source: the spring–damper bearing of
    docs/PAPERS.md §3 (paper §2.2.2)."""
    w, wd = bearing_deflections(g, q), bearing_deflections(g, qdot)
    return 0.5 * g.mass * g.gravity - g.bearing_stiffness * w - g.bearing_damping * wd


def bearing_forces_mode_acceleration(g: ElasticGirders, q, qdot, generalized_force, load, moment):
    r"""Compressive bearing forces [N], (n_girders, 2), by the mode-acceleration method: the exact
    static reactions of the current load on the statically determinate girder,
    ``load/2 ∓ moment/(2a)`` (``load`` [N] downward and ``moment`` [N·m] about the centre, as for
    RigidGirders), plus the modes' dynamic part ``−k Σ_j Ψ_j(x_b)(q_j − Q_j/ω_j²) − d ẇ_b``
    (``q`` [√kg·m], ``qdot`` [√kg·m/s], ``generalized_force`` Q [√kg·m/s²], (n_girders, n_modes)),
    the dead weight m g/2 included. The truncated modes' static share is replaced by the exact
    statics, so the reactions do not carry the truncation error of :func:`bearing_forces` (0.6 %
    of a static load with six modes); equal to it when all modes are kept. Source: the
    mode-acceleration method (Craig & Kurdila, Fundamentals of Structural Dynamics, 2006,
    §14.4)."""
    q, qdot, Q = as_float(q), as_float(qdot), as_float(generalized_force)
    half, arm = 0.5 * as_float(load), as_float(moment) / (2 * g.bearing_offset)
    static = jnp.stack([half - arm, half + arm], axis=-1)
    dynamic = (q - Q / g.omega**2) @ g.bearing_shapes.T
    wd = bearing_deflections(g, qdot)
    return (0.5 * g.mass * g.gravity + static - g.bearing_stiffness * dynamic
            - g.bearing_damping * wd)  # fmt: skip


def accelerations(g: ElasticGirders, q, qdot, generalized_force) -> jax.Array:
    """Modal accelerations ``Q − C q̇ − Ω² q`` [√kg·m/s²], (n_girders, n_modes), for modal
    coordinates ``q`` [√kg·m], rates ``qdot`` [√kg·m/s] and generalized forces
    ``generalized_force`` [√kg·m/s²] (= [N/√kg]: Ψ F for mass-normalised shapes Ψ [1/√kg]).
    Source: the modal equations of the module docstring (Lagrange's equations of the beam)."""
    q, qdot = as_float(q), as_float(qdot)
    return as_float(generalized_force) - qdot @ g.modal_damping.T - g.omega**2 * q


def deflection(g: ElasticGirders, q, x) -> jax.Array:
    """Girder surface displacement w (up) [m] at global positions ``x`` [m] (any shape; 0 off
    the dynamic girders) for modal coordinates ``q`` [√kg·m] (n_girders, n_modes). Source: mode
    superposition (module docstring)."""
    x = as_float(x)
    joints = g.joint_positions()
    gidx = jnp.clip(jnp.searchsorted(joints, x, side="right") - 1, 0, g.n_girders - 1)
    psi, _ = shapes(g, x - joints[gidx])
    on = (x >= joints[0]) & (x <= joints[-1])
    return jnp.where(on, jnp.sum(psi * as_float(q)[gidx], axis=-1), 0.0)


def energy(g: ElasticGirders, q, qdot) -> jax.Array:
    """Mechanical energy of each girder about its dead-weight equilibrium [J], (n_girders,):
    ½q̇ᵀq̇ + ½qᵀΩ²q (kinetic, bending and bearing springs), conserved without load and damping.
    Source: the modal equations of the module docstring."""
    q, qdot = as_float(q), as_float(qdot)
    return 0.5 * jnp.sum(qdot**2, -1) + 0.5 * jnp.sum(g.omega**2 * q**2, -1)


def rigid_equivalent(g: ElasticGirders) -> gi.RigidGirders:
    """The :class:`~maglev_jax.guideway.girders.RigidGirders` of the same length [m], mass μℓ
    [kg], inertia μℓ³/12 [kg·m²], bearings and layout (the EI → ∞ limit). Source: the rigid
    limit of the module docstring (docs/PAPERS.md §3)."""
    return gi.RigidGirders(length=g.length, mass=g.mass, pitch_inertia=g.pitch_inertia,
                           bearing_offset=g.bearing_offset,
                           bearing_stiffness=g.bearing_stiffness,
                           bearing_damping=g.bearing_damping, start=g.start, gravity=g.gravity,
                           n_girders=g.n_girders)  # fmt: skip
