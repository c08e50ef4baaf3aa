r"""Guideway girders: flexible girders by mode superposition (the elastic segmented switch of
docs/PAPERS.md §5, EMS segmented-switch paper, §2.4, eqs. 17–21, Tables 5–6), and rigid girders on
spring–damper bearings (the Transrapid guideway of docs/PAPERS.md §3, Hägele & Dignath 2008 §2.2.2),
see :class:`RigidGirders` below.

Modal (flexible) girders
------------------------

The girder displacement field (vertical ``w`` or lateral ``v`` of the neutral axis) at the
position ``x`` [m] along the switch is a sum of modes with modal coordinates ``q`` [m]:

.. math::

    w(x, t) = \sum_j Ψ_j(x)\,q_j(t), \qquad
    \hat M\ddot q + \hat C\dot q + \hat K q = Ψ^T F            \quad\text{(eqs. 18–19)}

with diagonal modal mass, damping and stiffness (one uncoupled oscillator per mode, as the
paper's Table 6 lists them) and point loads ``F`` [N] at positions ``x_F``:
``Q_j = Σ_i Ψ_j(x_{F,i}) F_i``. A mode belongs to one segment (simply supported span of length
``ℓ``, starting at ``a`` = the sum of the lengths of the segments before it) and one direction;
its shape is

.. math::

    Ψ_j(x) = \sin\bigl(n_j π (x − a_j)/ℓ_j\bigr) \quad (a_j < x < a_j + ℓ_j), \qquad 0 \text{ else}

(the paper's ANSYS shapes are not given; docs/PAPERS.md: "use the simply supported beam shapes").
Normalisation: unit amplitude (max |Ψ| = 1, the paper's "normalized mode shape", Fig. 10b), so
``q`` of a first mode is its mid-span deflection and the tabulated modal masses refer to
unit-amplitude shapes. For a uniform beam that implies the mass per length ``2m̂/ℓ``:
2293 kg/m for the long span and 2562 / 1854 kg/m for the short spans #1 / #2 (steel box
girders, plausible). Ψ is continuous in x and differentiable inside each segment; its slope
jumps at the supports (the joints), which a vehicle model declares as ``jump_ts``.

Sign convention: a deflection (and ``q``) is positive in the direction in which a positive
force component acts; the vehicle model picks the axis (e.g. vertical forces positive
downward give downward-positive deflections; the paper plots the long span's static
deflection as −1.7 mm).

:func:`mode_shapes` returns all ``n_modes`` columns for one direction, those of the other
direction being zero, so the generalized forces of vertical and lateral loads simply add:
``Q = Ψ_vᵀ F_v + Ψ_lᵀ F_l`` (the paper's combined Ψ of eq. 21).

Rigid girders on bearings (Transrapid, docs/PAPERS.md §3)
----------------------------------------------------
:class:`RigidGirders`: ``n_girders`` identical rigid girders of length ℓ end to end from
``start`` (joints ``x_j = start + j·ℓ``), each with heave z and pitch β (the paper's eq. 2
y_FW = [z_FW, β]), about the equilibrium under its own weight. Axis z *up*; the girder surface
is ``w(x) = z + β (x − x_c)`` (x_c the girder centre, β > 0 lifts the forward end). Each end
rests on one spring–damper bearing (the paper's two elastomer plates of that end combined: a
2-D model) at ``x_c ∓ a``, a = ``bearing_offset``:

.. math::

    m\ddot z = −F − \sum_b (k w_b + d \dot w_b),\qquad
    I\ddot β = −M − \sum_b (x_b − x_c)(k w_b + d \dot w_b),\qquad w_b = z + β(x_b − x_c)

with F [N] the downward load on the girder and M [N·m] = Σ F_i (x_i − x_c) its moment about the
centre (positive when the load lies ahead of the centre). Undamped eigenfrequencies (the two
dofs decouple): ``f_z = √(2k/m)/2π`` and ``f_β = √(2k a²/I)/2π`` (:func:`rigid_natural_
frequencies_hz`). The bearing (compressive) force on the foundation is
``m g/2 − k w_b − d ẇ_b`` (:func:`rigid_bearing_forces`). Two girders stand on each foundation
(the pier at an internal joint carries the front bearing of the girder behind and the rear
bearing of the girder ahead): :func:`foundation_loads` gives the foundation force (their sum)
and torque (their moment about the joint). The half-infinite guideway beyond the first and last
joint is fixed (no dofs; the vehicle model just puts no load on dynamic girders there), so only
the ``n_girders − 1`` internal foundations are computed.
"""

from __future__ import annotations

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax._checks import as_float, check_choice, check_finite, check_positive, is_concrete
from maglev_jax._params import ParamModule
from maglev_jax.constants import STANDARD_GRAVITY

__all__ = [
    "DIRECTIONS",
    "ModalGirders",
    "natural_frequencies_hz",
    "damping_ratios",
    "mode_shapes",
    "modal_forces",
    "modal_vector_field",
    "deflection",
    "static_deflection",
    "GirderLine",
    "RigidGirders",
    "bearing_stiffness_from_compression",
    "rigid_natural_frequencies_hz",
    "rigid_bearing_deflections",
    "rigid_bearing_forces",
    "rigid_accelerations",
    "rigid_energy",
    "foundation_loads",
]

DIRECTIONS = ("vertical", "lateral")

# Table 5's modal masses [kg] (more digits than Table 6's two significant figures), in the
# paper's eq. 21 order: S#1, S#2, L 1st, L 2nd vertical; S#1, S#2, L 1st, L 2nd lateral.
_TABLE5_MASS = (5379.9, 3893.5, 20066.6, 2157.6, 4187.9, 3811.3, 19613.8, 2184.8)
# Table 6's modal stiffness [N/m] and damping [N·s/m], same order.
_TABLE6_STIFFNESS = (1.4e9, 1.5e9, 1.3e8, 4.5e8, 3.9e8, 5.1e8, 7.9e7, 1.3e9)
_TABLE6_DAMPING = (1.1e5, 9.6e4, 6.5e4, 4.0e4, 5.1e4, 5.6e4, 4.9e4, 2.2e5)
# The long span's 2nd lateral mode read with one decade less stiffness and damping (see
# ModalGirders.korea_switch).
_CORRECTED_LONG_LATERAL_2ND = (1.3e8, 2.2e4)
_LONG_LATERAL_2ND = ("as_printed", "corrected")


def _optional_float(x):
    return None if x is None else as_float(x)


def _is_int(v) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


class ModalGirders(ParamModule):
    r"""Modal model of flexible girder segments (docs/PAPERS.md §5, eqs. 17–21). Per mode j: the
    segment it lives on, its direction, its half-wave number n (shape ``sin(nπξ/ℓ)``), and its
    modal mass, stiffness and damping (diagonal M̂, K̂, Ĉ). Units: lengths [m], masses [kg],
    stiffness [N/m], damping [N·s/m]. Source: docs/PAPERS.md §5 (EMS switch paper Tables 5–6).

    Concrete values are validated (``ValueError`` naming the field): segment lengths and modal
    masses and stiffnesses finite and > 0, damping finite and >= 0, per-mode arrays of shape
    (n_modes,), ``segment`` indices in [0, n_segments), ``mode_number`` integers >= 1,
    ``direction`` entries "vertical" or "lateral". Traced values are not checked.

    Fields:
    """

    segment_lengths: jax.Array = eqx.field(converter=as_float)
    """Span lengths ℓ_k of the segments in track order [m], shape (n_segments,); segment k
    starts at x = ℓ_0 + … + ℓ_{k−1} (x = 0 at the switch entry)."""
    modal_mass: jax.Array = eqx.field(converter=as_float)
    """Modal masses m̂_j for unit-amplitude shapes [kg], shape (n_modes,) (Table 5/6)."""
    modal_stiffness: jax.Array = eqx.field(converter=as_float)
    """Modal stiffnesses k̂_j [N/m], shape (n_modes,) (Table 6)."""
    modal_damping: jax.Array = eqx.field(converter=as_float)
    """Modal (viscous) damping ĉ_j [N·s/m], shape (n_modes,) (Table 6)."""
    segment: tuple[int, ...] = eqx.field(static=True, converter=tuple)
    """Segment index of each mode (static structure)."""
    direction: tuple[str, ...] = eqx.field(static=True, converter=tuple)
    """"vertical" or "lateral" for each mode (static structure)."""
    mode_number: tuple[int, ...] = eqx.field(static=True, converter=tuple)
    """Half-wave number n >= 1 of each mode's shape sin(nπξ/ℓ), or the mode's order in its
    segment and direction for tabulated shapes (static structure)."""
    shape_nodes: jax.Array | None = eqx.field(converter=_optional_float, default=None)
    """Tabulated shapes (``None``: the sines): node positions from the mode's segment start [m],
    shape (n_modes, n_nodes), ascending from 0 to the span (:meth:`from_beams`)."""
    shape_values: jax.Array | None = eqx.field(converter=_optional_float, default=None)
    """Tabulated shapes: unit-amplitude deflection at the nodes [-], shape (n_modes, n_nodes)."""
    shape_slopes: jax.Array | None = eqx.field(converter=_optional_float, default=None)
    """Tabulated shapes: slope of the unit-amplitude shape at the nodes [1/m], shape
    (n_modes, n_nodes) (cubic Hermite interpolation between nodes)."""
    end_ramp: jax.Array = eqx.field(converter=as_float, default=0.5)
    """Length over which a tabulated shape whose segment end deflects (an end on a spring
    support) falls linearly to zero beyond that end [m] (assumed 0.5 m: the rail joint bridges
    the step over about a third of a magnet); sines are zero at both ends and ignore it."""

    def __check_init__(self):
        if self.segment_lengths.ndim != 1 or self.segment_lengths.shape[0] < 1:
            raise ValueError(
                "segment_lengths must be a 1-d array of at least one length; got shape "
                f"{self.segment_lengths.shape}"
            )
        n_modes = len(self.segment)
        if n_modes < 1:
            raise ValueError("segment must list the segment of at least one mode; got ()")
        for name in ("direction", "mode_number"):
            if len(getattr(self, name)) != n_modes:
                raise ValueError(
                    f"{name} must have one entry per mode ({n_modes}, as segment); got "
                    f"{len(getattr(self, name))}"
                )
        for name in ("modal_mass", "modal_stiffness", "modal_damping"):
            shape = getattr(self, name).shape
            if shape[-1:] != (n_modes,):
                raise ValueError(
                    f"{name} must have shape (..., n_modes) = (..., {n_modes}); got {shape}"
                )
        n_seg = self.segment_lengths.shape[0]
        for j, k in enumerate(self.segment):
            if not _is_int(k) or not 0 <= k < n_seg:
                raise ValueError(
                    f"segment[{j}] must be an integer segment index in [0, {n_seg}); got {k!r}"
                )
        for j, n in enumerate(self.mode_number):
            if not _is_int(n) or n < 1:
                raise ValueError(f"mode_number[{j}] must be an integer >= 1; got {n!r}")
        for j, d in enumerate(self.direction):
            check_choice(f"direction[{j}]", d, DIRECTIONS)
        check_positive("segment_lengths", self.segment_lengths, unit="m")
        check_positive("modal_mass", self.modal_mass, unit="kg")
        check_positive("modal_stiffness", self.modal_stiffness, unit="N/m")
        check_positive("modal_damping", self.modal_damping, allow_zero=True, unit="N·s/m")
        check_positive("end_ramp", self.end_ramp, unit="m")
        tables = (self.shape_nodes, self.shape_values, self.shape_slopes)
        if any(t is not None for t in tables):
            if any(t is None for t in tables):
                raise ValueError(
                    "shape_nodes, shape_values and shape_slopes must be given together (tabulated "
                    "shapes) or not at all (sines)"
                )
            shape = self.shape_nodes.shape
            if len(shape) != 2 or shape[0] != n_modes or shape[1] < 2:
                raise ValueError(
                    f"shape_nodes must have shape (n_modes, n_nodes) = ({n_modes}, >= 2); got "
                    f"{shape}"
                )
            for name in ("shape_values", "shape_slopes"):
                if getattr(self, name).shape != shape:
                    raise ValueError(
                        f"{name} must have the shape of shape_nodes {shape}; got "
                        f"{getattr(self, name).shape}"
                    )
            check_finite("shape_values", self.shape_values)
            check_finite("shape_slopes", self.shape_slopes)
            if is_concrete((self.shape_nodes, self.segment_lengths)):
                nodes = np.asarray(self.shape_nodes)
                span = np.asarray(self.segment_lengths)[np.asarray(self.segment)]
                if np.any(np.diff(nodes, axis=1) <= 0) or np.any(np.abs(nodes[:, 0]) > 1e-9):
                    raise ValueError("shape_nodes must ascend from 0 (the segment start)")
                if np.any(np.abs(nodes[:, -1] - span) > 1e-9 * np.maximum(span, 1.0)):
                    raise ValueError(
                        "shape_nodes must end at the mode's segment length; got ends "
                        f"{nodes[:, -1].tolist()} for spans {span.tolist()} m"
                    )

    @property
    def tabulated(self) -> bool:
        """Whether the shapes are tabulated (:meth:`from_beams`) rather than sines [-]."""
        return self.shape_values is not None

    @classmethod
    def from_beams(cls, segment_lengths, entries, *, damping_ratio=0.02,
                   end_ramp=0.5) -> ModalGirders:  # fmt: skip
        r"""Modal girders from finite-element beams (:mod:`maglev_jax.guideway.beams`), one beam
        per segment and direction. ``entries``: a sequence of ``(segment, direction, beam,
        n_keep)`` — segment index, "vertical"/"lateral", a :class:`~maglev_jax.guideway.beams.Beam`
        spanning that segment (its length equal to ``segment_lengths[segment]`` [m], no hinges),
        and how many of its lowest modes to keep. Each kept mode becomes a column with its shape
        at unit amplitude (max |Ψ| = 1 at the nodes, :func:`~maglev_jax.guideway.beams.
        unit_amplitude`), the modal mass m̂ that goes with it [kg], k̂ = m̂ω² [N/m] and
        ĉ = 2ζ√(k̂m̂) [N·s/m] for the ``damping_ratio`` ζ [-] (scalar or one per kept mode in
        entry order). Every beam must have the same number of nodes. Differentiable in the
        beams' properties. Source: modal reduction of the beam model (docs/PAPERS.md §5,
        eqs. 17–21 with the beam's shapes in place of the sines)."""
        from . import beams as _beams

        seg_l = as_float(segment_lengths)
        cols = {k: [] for k in ("segment", "direction", "mode_number", "nodes", "values",
                                "slopes", "mass", "omega")}  # fmt: skip
        for j, entry in enumerate(entries):
            seg, direction, beam, n_keep = entry
            check_choice(f"entries[{j}] direction", direction, DIRECTIONS)
            if not isinstance(beam, _beams.Beam):
                raise TypeError(f"entries[{j}] must hold a beams.Beam; got {type(beam).__name__}")
            if beam.joints and "hinge" in beam.joints:
                raise ValueError(f"entries[{j}]: a beam with a hinge has no single slope per node")
            if is_concrete((beam.segment_lengths, seg_l)):
                if not _is_int(seg) or not 0 <= seg < seg_l.shape[0]:
                    raise ValueError(f"entries[{j}] segment must be in [0, {seg_l.shape[0]}); "
                                     f"got {seg!r}")  # fmt: skip
                total = float(np.sum(np.asarray(beam.segment_lengths)))
                if abs(total - float(seg_l[seg])) > 1e-9 * max(total, 1.0):
                    raise ValueError(
                        f"entries[{j}]: the beam spans {total:g} m but segment {seg} is "
                        f"{float(seg_l[seg]):g} m"
                    )
            m = _beams.modes(beam, n_keep)
            scale, mass = _beams.unit_amplitude(m)
            for k in range(n_keep):
                cols["segment"].append(seg)
                cols["direction"].append(direction)
                cols["mode_number"].append(k + 1)
                cols["nodes"].append(m.node_x - m.node_x[0])
                cols["values"].append(m.w[:, k] * scale[k])
                cols["slopes"].append(m.theta_right[:, k] * scale[k])
                cols["mass"].append(mass[k])
                cols["omega"].append(m.omega[k])
        sizes = {int(v.shape[0]) for v in cols["nodes"]}
        if len(sizes) != 1:
            raise ValueError(f"every beam must have the same number of nodes; got {sorted(sizes)}")
        mass = jnp.stack(cols["mass"])
        stiffness = mass * jnp.stack(cols["omega"]) ** 2
        zeta = as_float(damping_ratio) * jnp.ones_like(mass)
        return cls(
            segment_lengths=seg_l,
            modal_mass=mass,
            modal_stiffness=stiffness,
            modal_damping=2.0 * zeta * jnp.sqrt(stiffness * mass),
            segment=tuple(cols["segment"]),
            direction=tuple(cols["direction"]),
            mode_number=tuple(cols["mode_number"]),
            shape_nodes=jnp.stack(cols["nodes"]),
            shape_values=jnp.stack(cols["values"]),
            shape_slopes=jnp.stack(cols["slopes"]),
            end_ramp=end_ramp,
        )

    @classmethod
    def korea_switch(cls, *, long_lateral_2nd: str = "as_printed", **overrides) -> ModalGirders:
        r"""The Korean segmented switch's eight modes (docs/PAPERS.md §5; paper Tables 5–6, eq. 21).

        Segments (4.2, 4.2, 17.5) m = short span #1, short span #2, long span (the order of
        :meth:`SegmentedSwitch.korea_urban
        <maglev_jax.guideway.geometry.SegmentedSwitch.korea_urban>`). Modes in eq. 21's order:
        1st vertical of S#1 and S#2, 1st and 2nd vertical of the long span, then the same four
        lateral. Modal masses from Table 5 (its 4–5 digits; Table 6 rounds them to two), modal
        stiffness and damping from Table 6. Then √(k̂/m̂)/2π reproduces Table 5's frequencies
        81.1, 98.0, 12.9, 72.9, 48.7, 58.2, 10.1 Hz within 0.8 % (Table 6's rounded masses
        would put the long span's 2nd vertical mode 1.3 % off), and every one of those seven
        modes has the damping ratio ĉ/(2√(k̂m̂)) = 2.0 %.

        The long span's 2nd lateral mode (``long_lateral_2nd``):

        * ``"as_printed"`` (default): Table 6 as printed, k̂ = 1.3e9 N/m, ĉ = 2.2e5 N·s/m, with
          Table 5's 2184.8 kg: 122.7 Hz, damping ratio 6.5 %. (docs/PAPERS.md lists its frequency as
          "–".)
        * ``"corrected"``: k̂ = 1.3e8 N/m, ĉ = 2.2e4 N·s/m (one decade less each): 38.8 Hz,
          damping ratio 2.1 %. Table 5 of the raw paper text does give this mode, at 39.4 Hz
          (close to 4× the 1st lateral mode's 10.1 Hz, as a beam's n² law predicts), and the
          paper's other seven modes all have 2 % damping; so the printed exponents look
          like typos. Offered as a reading, not the default.

        Note: with sine shapes the two 2nd modes have a node at mid-span, so forces at the
        segment centres (the paper's case 1) do not excite them. Keyword overrides replace
        fields.
        """
        check_choice("long_lateral_2nd", long_lateral_2nd, _LONG_LATERAL_2ND)
        stiffness = list(_TABLE6_STIFFNESS)
        damping = list(_TABLE6_DAMPING)
        if long_lateral_2nd == "corrected":
            stiffness[-1], damping[-1] = _CORRECTED_LONG_LATERAL_2ND
        values = dict(
            segment_lengths=(4.2, 4.2, 17.5),
            modal_mass=_TABLE5_MASS,
            modal_stiffness=tuple(stiffness),
            modal_damping=tuple(damping),
            segment=(0, 1, 2, 2, 0, 1, 2, 2),
            direction=("vertical",) * 4 + ("lateral",) * 4,
            mode_number=(1, 1, 1, 2, 1, 1, 1, 2),
        )
        return cls(**{**values, **overrides})

    @property
    def n_modes(self) -> int:
        return len(self.segment)

    @property
    def n_segments(self) -> int:
        return int(self.segment_lengths.shape[0])

    @property
    def names(self) -> tuple[str, ...]:
        """Mode labels ``"seg{k}_{direction}_{n}"`` (e.g. "seg2_vertical_1")."""
        return tuple(
            f"seg{k}_{d}_{n}"
            for k, d, n in zip(self.segment, self.direction, self.mode_number, strict=True)
        )

    def segment_starts(self) -> jax.Array:
        """Start positions a_k of the segments along x [m], shape (n_segments,)."""
        zero = jnp.zeros((1,), self.segment_lengths.dtype)
        return jnp.concatenate([zero, jnp.cumsum(self.segment_lengths)[:-1]])


def natural_frequencies_hz(g: ModalGirders) -> jax.Array:
    r"""Undamped modal frequencies √(k̂/m̂)/2π [Hz], shape (n_modes,). Source: docs/PAPERS.md §5
    (EMS switch paper eq. 19, Table 5)."""
    return jnp.sqrt(g.modal_stiffness / g.modal_mass) / (2 * math.pi)


def damping_ratios(g: ModalGirders) -> jax.Array:
    r"""Modal damping ratios ζ = ĉ/(2√(k̂ m̂)) [-], shape (n_modes,). Source: docs/PAPERS.md §5
    (EMS switch paper eq. 19, Table 6)."""
    return g.modal_damping / (2 * jnp.sqrt(g.modal_stiffness * g.modal_mass))


@functools.partial(jax.jit, static_argnames=("direction",))
def mode_shapes(g: ModalGirders, x, direction: str) -> jax.Array:
    r"""Mode-shape matrix Ψ(x) [-] for ``direction`` ("vertical"/"lateral"), shape
    ``x.shape + (n_modes,)`` ((n_points, n_modes) for 1-d x).

    Column j is ``sin(n_j π (x − a_j)/ℓ_j)`` for ``a_j < x < a_j + ℓ_j`` and exactly 0 at and
    beyond the supports, or everywhere if mode j has the other direction. With tabulated shapes
    (:meth:`ModalGirders.from_beams`) it is the beam's unit-amplitude shape inside the segment
    (cubic Hermite between nodes) and, beyond an end that deflects (a spring support), a linear
    ramp to zero over ``end_ramp``. ``x`` [m] is the position along the switch from its entry;
    differentiable in x (and in the segment lengths) inside the segments. Source:
    docs/PAPERS.md §5 (simply supported beam shapes, EMS switch paper eqs. 17–18), or the beam
    model (:mod:`maglev_jax.guideway.beams`).
    """
    check_choice("direction", direction, DIRECTIONS)
    x = as_float(x)
    seg = np.asarray(g.segment)
    start = g.segment_starts()[seg]
    span = g.segment_lengths[seg]
    in_direction = jnp.asarray(np.asarray(g.direction) == direction)
    xi = x[..., None] - start
    if g.tabulated:
        return jnp.where(in_direction, _tabulated(g, xi, span), 0.0)
    n = jnp.asarray(np.asarray(g.mode_number, dtype=float), dtype=x.dtype)
    inside = (xi > 0.0) & (xi < span) & in_direction
    # the where keeps exact zeros (sin(nπ) is ~1e-16 in floating point) and finite gradients
    return jnp.where(inside, jnp.sin(n * jnp.pi * jnp.clip(xi, 0.0, span) / span), 0.0)


def _tabulated(g: ModalGirders, xi, span):
    """Tabulated unit-amplitude shapes at the distances ``xi`` (..., n_modes) from each mode's
    segment start [m]: Hermite inside the segment, a linear ramp to zero over ``end_ramp``
    beyond an end that deflects."""
    from .beams import hermite

    def one(nodes, values, slopes, x):
        return hermite(nodes, values[:, None], slopes[:, None], slopes[:, None], x)[..., 0]

    inside = jax.vmap(one, in_axes=(0, 0, 0, -1), out_axes=-1)(
        g.shape_nodes, g.shape_values, g.shape_slopes, xi
    )
    before = g.shape_values[:, 0] * jnp.clip(1.0 + xi / g.end_ramp, 0.0, 1.0)
    after = g.shape_values[:, -1] * jnp.clip(1.0 - (xi - span) / g.end_ramp, 0.0, 1.0)
    return jnp.where(xi < 0.0, before, jnp.where(xi > span, after, inside))


@functools.partial(jax.jit, static_argnames=("direction",))
def modal_forces(g: ModalGirders, x, forces, direction: str) -> jax.Array:
    r"""Generalized (modal) forces ``Q = Ψ(x)ᵀ F`` [N], shape (n_modes,), of point loads
    ``forces`` [N] acting in ``direction`` at the positions ``x`` [m] (same shape as ``forces``;
    all of its axes are summed). Source: docs/PAPERS.md §5 (EMS switch paper eq. 19)."""
    x = as_float(x)
    forces = as_float(forces)
    if forces.shape != x.shape:
        raise ValueError(
            f"forces must have the shape of x {x.shape} (one load per position); got {forces.shape}"
        )
    psi = mode_shapes(g, x, direction)
    return jnp.tensordot(forces, psi, axes=forces.ndim)


@jax.jit
def modal_vector_field(g: ModalGirders, q, qdot, generalized_force) -> jax.Array:
    r"""Modal accelerations ``q̈ = M̂⁻¹(Q − Ĉ q̇ − K̂ q)`` [m/s²] (eq. 19, diagonal), for modal
    displacements ``q`` [m], velocities ``qdot`` [m/s] and generalized forces
    ``generalized_force`` [N], each of shape (..., n_modes). Source: docs/PAPERS.md §5 (EMS switch
    paper eq. 19)."""
    q, qdot, force = as_float(q), as_float(qdot), as_float(generalized_force)
    return (force - g.modal_damping * qdot - g.modal_stiffness * q) / g.modal_mass


@functools.partial(jax.jit, static_argnames=("direction",))
def deflection(g: ModalGirders, q, x, direction: str) -> jax.Array:
    r"""Girder deflection ``Ψ(x) q`` [m] in ``direction`` at positions ``x`` [m] (shape of x)
    for modal coordinates ``q`` [m], shape (n_modes,). Source: docs/PAPERS.md §5 (EMS switch paper
    eq. 18)."""
    return mode_shapes(g, x, direction) @ as_float(q)


@functools.partial(jax.jit, static_argnames=("direction",))
def static_deflection(g: ModalGirders, x_load, forces, x_eval, direction: str) -> jax.Array:
    r"""Static deflection [m] at ``x_eval`` under point loads ``forces`` [N] at ``x_load`` [m]
    acting in ``direction``: ``q = K̂⁻¹ Ψ(x_load)ᵀ F``, then ``w = Ψ(x_eval) q``.

    Only the modes kept contribute: for a uniform simply supported beam under a point load at
    mid-span, the 1st mode's ``F/k̂_1`` is ``96/π⁴ ≈ 0.986`` of the beam's ``Fℓ³/(48EI)``
    (the higher odd modes hold the rest; the 2nd has a node there).
    """
    q = modal_forces(g, x_load, forces, direction) / g.modal_stiffness
    return deflection(g, q, x_eval, direction)


# --------------------------------------------------------------------------------------------
# Rigid girders on spring–damper bearings (docs/PAPERS.md §3)
# --------------------------------------------------------------------------------------------

# The load that compresses the Transrapid girder's bearings by 40 µm (docs/PAPERS.md §3, "fully
# loaded by the vehicle"): the middle section (60 t on eight magnet lengths, assumed, see
# models.transrapid_vertical) fully covering a 9.3 m girder = three 7.5 t magnet loads [N].
TRANSRAPID_FULL_LOAD = 3 * 7500.0 * STANDARD_GRAVITY
TRANSRAPID_COMPRESSION = 40e-6  # [m], docs/PAPERS.md §3
# pitch/heave frequency ratio of docs/PAPERS.md §3 (100 Hz / 63 Hz) fixes the bearing offset a:
# f_β/f_z = a/r_g with r_g = √(I/m) = ℓ/√12 for a uniform girder: a = 4.25 m (4.248 m exactly).
TRANSRAPID_BEARING_OFFSET = 4.25


def bearing_stiffness_from_compression(load, compression) -> jax.Array:
    r"""Stiffness per girder end [N/m] of two equal end bearings that compress by
    ``compression`` [m] under a centred ``load`` [N] on the girder: k = load / (2·compression).

    Source: docs/PAPERS.md §3 (paper §2.2.2: the elastomer plates compress about 40 µm under the
    full vehicle load)."""
    check_positive("load", load, unit="N")
    check_positive("compression", compression, unit="m")
    return as_float(load) / (2.0 * as_float(compression))


class GirderLine(eqx.Module):
    """The layout shared by girders laid end to end from ``start`` [m] (rigid or elastic): each
    ``length`` [m] long, on a bearing ``bearing_offset`` [m] either side of its centre,
    ``n_girders`` of them. Source: docs/PAPERS.md §3 (the Transrapid guideway's girder line)."""

    def joint_positions(self) -> jax.Array:
        """Joint positions x_j = start + j·ℓ, j = 0 … n_girders [m], shape (n_girders + 1,)."""
        return self.start + self.length * jnp.arange(self.n_girders + 1, dtype=self.length.dtype)

    def centres(self) -> jax.Array:
        """Girder centres [m], shape (n_girders,)."""
        return self.joint_positions()[:-1] + 0.5 * self.length

    def bearing_positions(self) -> jax.Array:
        """Bearing positions [m], shape (n_girders, 2): rear (x_c − a), front (x_c + a)."""
        a = self.bearing_offset
        return self.centres()[:, None] + jnp.stack([-a, a])


class RigidGirders(GirderLine, ParamModule):
    r"""Rigid girders (heave, pitch) on a spring–damper bearing at each end (module docstring,
    "Rigid girders on bearings"). Source: docs/PAPERS.md §3 (Hägele & Dignath 2008 §2.2.2).
    Lengths [m], mass [kg], inertia [kg·m²], stiffness [N/m], damping [N·s/m].

    Concrete values are validated (``ValueError`` naming the field and the allowed range):
    length, mass, inertia, bearing stiffness and gravity finite and > 0, damping finite and
    ≥ 0, ``bearing_offset`` in (0, length/2], ``n_girders`` an integer ≥ 1.

    Fields:
    """

    length: jax.Array = eqx.field(converter=as_float)
    """Girder length ℓ [m] (docs/PAPERS.md §3: 9.3 m)."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Girder mass m [kg] (docs/PAPERS.md §3: about 35 t)."""
    pitch_inertia: jax.Array = eqx.field(converter=as_float)
    """Pitch inertia I about the girder centre [kg·m²] (assumed: uniform girder, m ℓ²/12)."""
    bearing_offset: jax.Array = eqx.field(converter=as_float)
    """Distance a of each end bearing from the girder centre [m] (assumed: 4.25 m, chosen so
    that the pitch/heave frequency ratio is 100/63, docs/PAPERS.md §3)."""
    bearing_stiffness: jax.Array = eqx.field(converter=as_float)
    """Stiffness k of one girder end's bearing (its two plates combined) [N/m] (derived: 40 µm
    compression under the full vehicle load, docs/PAPERS.md §3)."""
    bearing_damping: jax.Array = eqx.field(converter=as_float)
    """Viscous damping d of one end's bearing [N·s/m] (assumed: 5 % of critical in heave, an
    elastomer loss factor of 0.1)."""
    start: jax.Array = eqx.field(converter=as_float, default=0.0)
    """Position of the first dynamic girder's rear end (joint 0) [m] (assumed: 0)."""
    gravity: jax.Array = eqx.field(converter=as_float, default=STANDARD_GRAVITY)
    """Gravitational acceleration g [m/s²] (standard)."""
    n_girders: int = eqx.field(static=True, default=3)
    """Number of dynamic girders [-] (docs/PAPERS.md §3: at least three)."""

    def __check_init__(self):
        for name, unit in (("length", "m"), ("mass", "kg"), ("pitch_inertia", "kg·m²"),
                           ("bearing_stiffness", "N/m"), ("gravity", "m/s²")):  # fmt: skip
            check_positive(name, getattr(self, name), unit=unit)
        check_positive("bearing_damping", self.bearing_damping, allow_zero=True, unit="N·s/m")
        check_positive("bearing_offset", self.bearing_offset, unit="m")
        if is_concrete((self.bearing_offset, self.length)):
            a, half = np.asarray(self.bearing_offset), 0.5 * np.asarray(self.length)
            if np.any(a > half * (1 + 1e-12)):
                raise ValueError(
                    f"bearing_offset must lie in (0, length/2 = {float(np.max(half)):g}] m "
                    f"(the bearings sit under the girder); got {float(np.max(a)):g} m"
                )
        if not _is_int(self.n_girders) or self.n_girders < 1:
            raise ValueError(f"n_girders must be an integer >= 1; got {self.n_girders!r}")

    @classmethod
    def transrapid(
        cls,
        *,
        full_load=TRANSRAPID_FULL_LOAD,
        compression=TRANSRAPID_COMPRESSION,
        damping_ratio=0.05,
        n_girders: int = 3,
        **overrides,
    ) -> RigidGirders:
        r"""The Transrapid girders of docs/PAPERS.md §3: ℓ = 9.3 m, m = 35 t, I = mℓ²/12, bearings
        at
        a = 4.25 m from the centre; the bearing stiffness per end from the compression
        ``compression`` [m] (40 µm) under ``full_load`` [N] (the assumed 60 t middle section
        covering the girder: 3 × 7.5 t × g = 220.7 kN): k = 2.759e9 N/m; the damping per end
        for ``damping_ratio`` [-] of critical in heave, d = 2ζ√(2k m)/2. Then f_heave = 63.2 Hz
        and f_pitch = 100.0 Hz. Keyword overrides replace fields (after the derivation)."""
        length, mass = 9.3, 35e3
        k = bearing_stiffness_from_compression(full_load, compression)
        check_positive("damping_ratio", damping_ratio, allow_zero=True)
        d = damping_ratio * jnp.sqrt(2.0 * k * mass)  # 2ζ√(k_tot m) shared by two ends
        values = dict(
            length=length,
            mass=mass,
            pitch_inertia=mass * length**2 / 12.0,
            bearing_offset=TRANSRAPID_BEARING_OFFSET,
            bearing_stiffness=k,
            bearing_damping=d,
            n_girders=n_girders,
        )
        return cls(**{**values, **overrides})


def rigid_natural_frequencies_hz(g: RigidGirders) -> jax.Array:
    r"""Undamped heave and pitch eigenfrequencies of one rigid girder on its two bearings,
    ``(√(2k/m), √(2k a²/I)) / 2π`` [Hz], shape (2,). Source: closed form of the module
    docstring's equations (docs/PAPERS.md §3: about 63 and 100 Hz)."""
    k = g.bearing_stiffness
    heave = jnp.sqrt(2.0 * k / g.mass)
    pitch = jnp.sqrt(2.0 * k * g.bearing_offset**2 / g.pitch_inertia)
    return jnp.stack([heave, pitch]) / (2 * math.pi)


def _levers(g: RigidGirders) -> jax.Array:
    return jnp.stack([-g.bearing_offset, g.bearing_offset])


def rigid_bearing_deflections(g: RigidGirders, z, beta) -> jax.Array:
    r"""Upward displacement w_b = z + β(x_b − x_c) [m] of each girder at its rear and front
    bearing, shape (n_girders, 2), for heave ``z`` [m] and pitch ``beta`` [rad] (n_girders,).
    Source: rigid-body kinematics (module docstring, docs/PAPERS.md §3)."""
    return as_float(z)[..., None] + as_float(beta)[..., None] * _levers(g)


def rigid_bearing_forces(g: RigidGirders, z, beta, zdot, betadot) -> jax.Array:
    r"""Compressive bearing forces on the foundations [N], shape (n_girders, 2) (rear, front):
    ``m g/2 − k w_b − d ẇ_b`` (the girder's dead weight included), for heave ``z`` [m], pitch
    ``beta`` [rad] and their rates ``zdot`` [m/s], ``betadot`` [rad/s] (each (n_girders,)).
    Source: the spring–damper bearing of docs/PAPERS.md §3 (paper §2.2.2)."""
    w = rigid_bearing_deflections(g, z, beta)
    wd = rigid_bearing_deflections(g, zdot, betadot)
    return 0.5 * g.mass * g.gravity - g.bearing_stiffness * w - g.bearing_damping * wd


def rigid_accelerations(g: RigidGirders, z, beta, zdot, betadot, load, moment):
    r"""Heave and pitch accelerations ``(z̈ [m/s²], β̈ [rad/s²])`` of the girders (module
    docstring's equations) under the downward ``load`` [N] on each girder and its ``moment``
    [N·m] about the girder centre (positive for load ahead of the centre); all arguments
    (n_girders,), the state about the dead-weight equilibrium (heave ``z`` [m], pitch ``beta``
    [rad], rates [m/s], [rad/s]). Source: Newton–Euler for a rigid girder on two
    spring–dampers (paper eq. 14 for the guideway; docs/PAPERS.md §3)."""
    w = rigid_bearing_deflections(g, z, beta)
    wd = rigid_bearing_deflections(g, zdot, betadot)
    spring = g.bearing_stiffness * w + g.bearing_damping * wd  # upward deviation force lost
    zdd = (-as_float(load) - spring.sum(-1)) / g.mass
    bdd = (-as_float(moment) - (spring * _levers(g)).sum(-1)) / g.pitch_inertia
    return zdd, bdd


def rigid_energy(g: RigidGirders, z, beta, zdot, betadot) -> jax.Array:
    r"""Mechanical energy of the girders about their dead-weight equilibrium [J], shape
    (n_girders,): ½mż² + ½Iβ̇² + ½k Σ_b w_b² (gravity and the bearings' preload cancel).
    Conserved by :func:`rigid_accelerations` without load and damping. Source: the module
    docstring's equations (docs/PAPERS.md §3)."""
    w = rigid_bearing_deflections(g, z, beta)
    zdot, betadot = as_float(zdot), as_float(betadot)
    kinetic = 0.5 * g.mass * zdot**2 + 0.5 * g.pitch_inertia * betadot**2
    return kinetic + 0.5 * g.bearing_stiffness * jnp.sum(w**2, axis=-1)


def foundation_loads(g: RigidGirders, bearing_forces):
    r"""Force [N] and torque [N·m] on each internal foundation (the pier under joint j = 1 …
    n_girders − 1, carrying girder j−1's front and girder j's rear bearing), from the
    compressive ``bearing_forces`` [N] (n_girders, 2) of :func:`rigid_bearing_forces`: the
    force is their sum, the torque their moment about the joint, ``e (F_rear,j − F_front,j−1)``
    with the lever e = ℓ/2 − a (positive when the girder ahead presses harder). Returns two
    arrays of shape (n_girders − 1,). Source: docs/PAPERS.md §3 (paper §2.2.3 and §4.4: forces
    added up, torque with the lever arms)."""
    f = as_float(bearing_forces)
    behind, ahead = f[:-1, 1], f[1:, 0]
    lever = 0.5 * g.length - g.bearing_offset
    return behind + ahead, lever * (ahead - behind)
