r"""Horizontal guideway geometry as pure, differentiable functions of the distance ``s`` [m]
travelled along the centreline.

Frame: ``x`` along the entry tangent, ``y`` to its left (horizontal plane), heading ``θ`` from
the x-axis, counter-clockwise positive [rad]; ``s = 0`` at the start of the first element
(:class:`CompoundAlignment`) or at the switch entry (:class:`SegmentedSwitch`). The centreline
obeys

.. math::

    θ(s) = θ(0) + \int_0^s κ(u)\,du, \qquad
    x(s) = \int_0^s \cos θ\,du, \qquad y(s) = \int_0^s \sin θ\,du

with the curvature ``κ`` [1/m] (> 0 turning left). KIMM's guideway frame (docs/PAPERS.md §4, eq. 2)
rotates by this heading ``φ = θ`` about the vertical and then by the cant ``ψ`` about the
tangent.

* :class:`CompoundAlignment` — the alignment type: any sequence of elements of linearly
  varying curvature — tangents, clothoids, circular and compound arcs, with curvature *steps*
  allowed between them and a signed cant ramp; closed-form heading and heading integral, and
  :meth:`CompoundAlignment.tangent_offset` (the centreline's offset from a body's tangent,
  which a vehicle model referenced to the track frame needs). ``dκ/ds`` jumps (or κ steps) at
  :meth:`CompoundAlignment.key_points`, which is where a vehicle's yaw acceleration jumps: pass
  ``key_points`` (divided by the speed) as ``jump_ts``. Builders:
  :meth:`CompoundAlignment.clothoid_curve` (tangent → clothoid → arc → clothoid, with the cant
  ramped along the clothoids; differentiable in its lengths, radius and cant),
  :meth:`CompoundAlignment.curve` (symmetric curves from a radius and an arc length or a
  deflection, with clothoid or easement-arc transitions; a transition longer than the
  deflection allows is an error) and :meth:`CompoundAlignment.kimm_curve` (the KIMM curves,
  the 60 m one entered through a 200 m-radius arc as the paper has it; docs/PAPERS.md §4).
* :class:`SegmentedSwitch` — the Korean segmented switch (docs/PAPERS.md §5): rigid straight
  segments whose joints each turn the heading by a knee angle (2.3°). The heading is piecewise
  constant with *physical* jumps and ``y(s)`` has kinks at the knees (continuous, with a slope
  jump). Nothing is smoothed: a vector field that reads the heading (or the girder deflection,
  whose slope also jumps at the supports) is discontinuous at
  :meth:`SegmentedSwitch.joint_positions`; declare those (as times ``(s_joint − s_0)/V`` for
  every magnet that crosses them) to the step-size controller as ``jump_ts``.
* :func:`chord_offset` — lateral offset between a centreline and the chord of a rigid body
  (bogie, car body) whose two reference points ride on it: the lateral-gap change of a rigid
  bogie spanning a knee or sitting in a curve.

Accuracy of ``x(s)``, ``y(s)`` for :class:`CompoundAlignment`: the heading is exact (closed
form, a piecewise quadratic); the position integrals are evaluated per element with a 20-point
Gauss–Legendre rule on ``[p_k, s]`` — no small-angle approximation. The integrand ``sin θ``
with ``θ`` a polynomial of degree ≤ 2 is entire, and the 20-point rule (exact for polynomials
of degree 39) converges faster than geometrically in the element's heading change ``Δθ``: the
error stays at the rounding level (about 1e-13 m on curves of 100 m scale) for elements turning
up to at least 6π rad (checked against the circle's closed form on the arc, the Fresnel
integrals on the clothoid, and adaptive quadrature; see the tests). For
:class:`SegmentedSwitch` positions are exact sums over straight pieces.

All methods accept ``s`` of any shape (returning that shape), are ``jit``/``vmap``/``grad``
safe in ``s`` and in the parameters, and validate concrete parameter values in
``__check_init__`` (``ValueError`` naming the field).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, Protocol

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax._checks import (
    as_float,
    check_choice,
    check_finite,
    check_positive,
    check_range,
    is_concrete,
)
from maglev_jax._params import ParamModule
from maglev_jax.constants import STANDARD_GRAVITY

__all__ = [
    "CompoundAlignment",
    "SegmentedSwitch",
    "chord_offset",
    "KIMM_TEST_SPEED",
]

KIMM_TEST_SPEED = {60.0: 20.0 / 3.6, 180.0: 40.0 / 3.6}
"""Running speed [m/s] per KIMM curve radius [m] (KIMM Table 1 read column-wise: 60 m with
2° cant at 20 km/h, 180 m with 2.5° cant at 40 km/h)."""

_TURNS = ("left", "right")
# Gauss–Legendre nodes and weights on [-1, 1] for the per-element position integrals.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(20)


def _deg(angle_deg: float) -> float:
    return math.radians(angle_deg)


def _kernel(fn: Callable) -> Callable:
    """A method compiled once per input shape (the Module is a pytree argument), so eager calls
    cost one dispatch instead of one per jnp operation; inside an outer jit/vmap/grad it
    inlines."""
    jitted = jax.jit(fn)

    @functools.wraps(fn)
    def method(self, *args, **kwargs):
        return jitted(self, *args, **kwargs)

    return method


class _Path(Protocol):
    def position(self, s: Any) -> tuple[jax.Array, jax.Array]: ...


# --------------------------------------------------------------------------------------------
# Compound alignment: any sequence of tangents, clothoids and (compound) arcs
# --------------------------------------------------------------------------------------------


class CompoundAlignment(ParamModule):
    r"""A horizontal alignment made of ``n`` elements of linearly varying curvature — tangents,
    clothoids, circular and compound arcs, curvature steps between them — with a cant ramp
    (docs/PAPERS.md §4: the KIMM 60 m curve is entered through a 200 m-radius arc, a compound
    curve).

    Element k spans ``[p_k, p_{k+1}]`` (``p_0 = 0``, ``p_{k+1} = p_k + ℓ_k``); in its coordinate
    ``u = s − p_k ∈ [0, ℓ_k]``

    .. math::

        κ(s) = κ^0_k + (κ^1_k − κ^0_k)\frac{u}{ℓ_k}, \qquad
        φ(s) = φ^0_k + (φ^1_k − φ^0_k)\frac{u}{ℓ_k}

    (a tangent has κ⁰ = κ¹ = 0, an arc κ⁰ = κ¹ = ±1/R, a clothoid κ⁰ ≠ κ¹). Before ``s = 0`` and
    after the last element the alignment continues as a tangent (κ = 0, no cant). κ may *step*
    at an element boundary (an arc entered directly from a tangent or from an arc of another
    radius); the heading θ = ∫κ is then C⁰ with a kink, the centreline C¹. Closed forms (exact):

    .. math::

        θ(s) = \sum_k κ^0_k u_k + (κ^1_k − κ^0_k)\frac{u_k^2}{2ℓ_k}, \qquad
        Θ(s) = \int_0^s θ = \sum_k θ(p_k)\,u_k + κ^0_k\frac{u_k^2}{2}
               + (κ^1_k − κ^0_k)\frac{u_k^3}{6ℓ_k} + θ_{end}\,(s − p_n)^+

    with ``u_k = clip(s − p_k, 0, ℓ_k)``. Positions ``x, y`` use a per-element 20-point
    Gauss–Legendre rule (rounding-level accuracy, module docstring).

    Signs: κ > 0 turns left (towards +y); the cant φ is the signed bank angle of the track plane
    [rad], > 0 when the right side is raised (the bank a left turn wants), so a right turn has
    φ < 0. Build curves with :meth:`clothoid_curve` (tangent, clothoids, arc; traceable),
    :meth:`curve` (radius, deflection, clothoid or easement-arc transitions, cant) or
    :meth:`kimm_curve`.

    Fields (float arrays of shape ``(n,)``, the differentiable leaves; stack several with
    ``jax.tree.map(jnp.stack, ...)`` to ``vmap`` over curves of equal ``n``):
    """

    lengths: jax.Array = eqx.field(converter=as_float)
    """Element lengths ℓ_k [m], shape (n,), each > 0."""
    curvature_start: jax.Array = eqx.field(converter=as_float)
    """Curvature κ⁰_k at each element's start [1/m], shape (n,) (> 0 turning left)."""
    curvature_end: jax.Array = eqx.field(converter=as_float)
    """Curvature κ¹_k at each element's end [1/m], shape (n,)."""
    cant_start: jax.Array = eqx.field(converter=as_float)
    """Signed cant (bank angle) φ⁰_k at each element's start [rad], shape (n,), in
    [-π/4, π/4] (a guard against degrees)."""
    cant_end: jax.Array = eqx.field(converter=as_float)
    """Signed cant φ¹_k at each element's end [rad], shape (n,), in [-π/4, π/4]."""

    def __check_init__(self):
        shape = self.lengths.shape
        if self.lengths.ndim != 1 or shape[0] < 1:
            raise ValueError(f"lengths must be a 1-d array of at least one element; got {shape}")
        for name in ("curvature_start", "curvature_end", "cant_start", "cant_end"):
            if getattr(self, name).shape != shape:
                got = getattr(self, name).shape
                raise ValueError(f"{name} must have the shape of lengths {shape}; got {got}")
        check_positive("lengths", self.lengths, unit="m")
        check_finite("curvature_start", self.curvature_start)
        check_finite("curvature_end", self.curvature_end)
        check_range("cant_start", self.cant_start, -math.pi / 4, math.pi / 4, unit="rad")
        check_range("cant_end", self.cant_end, -math.pi / 4, math.pi / 4, unit="rad")

    # -- builders -----------------------------------------------------------------------------

    @classmethod
    def clothoid_curve(
        cls,
        radius: Any,
        transition_length: Any,
        arc_length: Any,
        entry_tangent: Any = 0.0,
        arc_cant: Any = 0.0,
        turn: str = "left",
    ) -> CompoundAlignment:
        r"""Tangent → clothoid → circular arc → clothoid → tangent, with a cant ramp [m, rad]
        (docs/PAPERS.md §4; the KIMM test track's layout).

        Elements: the entry tangent (length ``entry_tangent``, from s = 0 to TS), a clothoid of
        ``transition_length`` L_t (κ from 0 to ±1/R), the arc of ``radius`` R and
        ``arc_length`` L_a, a clothoid back to κ = 0 (ST); after ST the alignment continues
        straight. With ``u_1 = clip(s − s_TS, 0, L_t)``, ``u_2 = clip(s − s_SC, 0, L_a)``,
        ``u_3 = clip(s − s_CS, 0, L_t)``

        .. math::

            θ(s) = ±\frac{1}{R}\Bigl[\frac{u_1^2}{2L_t} + u_2 + u_3 - \frac{u_3^2}{2L_t}\Bigr],
            \qquad θ_{total} = ±\frac{L_t + L_a}{R}

        (``+`` for ``turn="left"``); κ is continuous and piecewise linear and dκ/ds jumps at
        TS, SC, CS, ST. The cant rises linearly from 0 to ``arc_cant`` [rad] along the entry
        clothoid, stays on the arc and falls along the exit one, ``|φ(s)| = arc_cant·R·|κ(s)|``
        (towards the curve centre for ``arc_cant`` > 0: φ = +arc_cant on a left arc, −arc_cant
        on a right one).

        Unlike :meth:`curve`, the numbers may be traced (``jit``/``vmap``/``grad`` over the
        radius, lengths and cant); only ``turn`` is structure. A *concrete* zero
        ``entry_tangent`` or ``arc_length`` leaves that element out (an element needs ℓ > 0),
        so they must be > 0 when traced. Raises ``ValueError`` naming the argument for concrete
        bad values: ``radius``, ``transition_length`` not finite and > 0; ``arc_length``,
        ``entry_tangent`` < 0; ``arc_cant`` outside [-π/4, π/4] (a guard against degrees);
        ``turn`` not "left"/"right".
        """
        check_positive("radius", radius, unit="m")
        check_positive("transition_length", transition_length, unit="m")
        check_positive("arc_length", arc_length, allow_zero=True, unit="m")
        check_positive("entry_tangent", entry_tangent, allow_zero=True, unit="m")
        check_range("arc_cant", arc_cant, -math.pi / 4, math.pi / 4, unit="rad")
        check_choice("turn", turn, _TURNS)
        sign = 1.0 if turn == "left" else -1.0
        r, lt, la, le, psi = map(
            as_float, (radius, transition_length, arc_length, entry_tangent, arc_cant)
        )
        k, phi, z = sign / r, sign * psi, jnp.zeros_like(r)
        # (length, κ0, κ1, φ0, φ1): entry tangent, clothoid in, arc, clothoid out
        pieces = [(le, z, z, z, z), (lt, z, k, z, phi), (la, k, k, phi, phi), (lt, k, z, phi, z)]
        pieces = [pc for pc in pieces if not (is_concrete(pc[0]) and float(pc[0]) == 0.0)]
        return cls(*(jnp.stack(jnp.broadcast_arrays(*col)) for col in zip(*pieces, strict=True)))

    @classmethod
    def curve(
        cls,
        radius: float,
        *,
        arc_length: float | None = None,
        deflection: float | None = None,
        transition_length: float = 0.0,
        easement_radius: float | None = None,
        easement_length: float = 0.0,
        entry_tangent: float = 0.0,
        exit_tangent: float = 0.0,
        cant: float = 0.0,
        turn: str = "left",
    ) -> CompoundAlignment:
        r"""A symmetric curve [m, rad]: entry tangent → transition → arc of ``radius`` →
        transition → exit tangent (docs/PAPERS.md §4; KIMM §2.1).

        The transition is a clothoid of ``transition_length`` [m] (κ from 0 to 1/R), or an
        easement arc of ``easement_radius`` > ``radius`` [m] and ``easement_length`` [m]
        (compound curve: κ steps 0 → 1/R_e → 1/R), or none (κ steps 0 → 1/R). The cant
        ``cant`` [rad] (≥ 0, towards the curve centre) ramps linearly along the transition
        (steps at the arc ends without one). Give exactly one of ``arc_length`` [m] or the total
        ``deflection`` [rad] (heading change, in (0, 2π)); from the deflection
        ``arc_length = R(Δ − 2θ_t)`` with the transition's turn θ_t = L_t/(2R) (clothoid) or
        L_e/R_e (easement). Builders need concrete numbers; zero-length pieces are left out.

        Raises ``ValueError`` naming the argument: ``radius`` ≤ 0 (a right-hand curve is
        ``turn="right"``, not a negative radius), a transition longer than the deflection
        allows (two transitions turning more than Δ: the arc would be negative), an
        ``easement_radius`` not larger than ``radius``, both transitions at once, negative
        lengths, cant outside [0, π/4].
        """
        check_positive(
            "radius", radius, unit="m (a right-hand curve is turn='right', not radius < 0)"
        )
        check_choice("turn", turn, _TURNS)
        lengths = {"transition_length": transition_length, "easement_length": easement_length,
                   "entry_tangent": entry_tangent, "exit_tangent": exit_tangent}  # fmt: skip
        for name, v in lengths.items():
            check_positive(name, v, allow_zero=True, unit="m")
        check_range("cant", cant, 0.0, math.pi / 4, unit="rad")
        radius, lt, le = float(radius), float(transition_length), float(easement_length)
        if easement_radius is not None:
            check_positive("easement_radius", easement_radius, unit="m")
            if not float(easement_radius) > radius:
                raise ValueError(
                    f"easement_radius must be larger than radius = {radius} m (an easement "
                    f"arc is flatter than the arc it leads into); got {easement_radius!r}"
                )
            check_positive("easement_length", le, unit="m (with an easement_radius)")
            if lt > 0:
                raise ValueError(
                    "give either transition_length (a clothoid) or easement_radius (an "
                    f"easement arc), not both; got transition_length = {lt} m"
                )
        elif le > 0:
            raise ValueError("easement_length needs an easement_radius [m]")
        if easement_radius is not None:
            turn_t = le / float(easement_radius)
        else:
            turn_t = lt / (2 * radius)
        if (arc_length is None) == (deflection is None):
            raise ValueError("give exactly one of arc_length [m] or deflection [rad]")
        if deflection is not None:
            check_range("deflection", deflection, 0.0, 2 * math.pi, unit="rad")
            arc_length = radius * (float(deflection) - 2 * turn_t)
            if arc_length < 0:
                which = (
                    f"easement_length = {le} m" if easement_radius is not None
                    else f"transition_length = {lt} m"
                )  # fmt: skip
                longest = (
                    float(deflection) * float(easement_radius) / 2 if easement_radius is not None
                    else radius * float(deflection)
                )  # fmt: skip
                raise ValueError(
                    f"{which} is longer than the curve allows: the two transitions turn "
                    f"{2 * turn_t:.4g} rad, more than the deflection {float(deflection):.4g} rad "
                    f"(at most {longest:.4g} m for R = {radius} m)"
                )
        check_positive("arc_length", arc_length, allow_zero=True, unit="m")
        sign = 1.0 if turn == "left" else -1.0
        k_arc, phi = sign / radius, sign * float(cant)
        # (length, κ0, κ1, φ0, φ1) per element; zero-length pieces dropped
        pieces = [(float(entry_tangent), 0.0, 0.0, 0.0, 0.0)]
        if easement_radius is not None:
            k_e = sign / float(easement_radius)
            t_in, t_out = (le, k_e, k_e, 0.0, phi), (le, k_e, k_e, phi, 0.0)
        else:
            t_in, t_out = (lt, 0.0, k_arc, 0.0, phi), (lt, k_arc, 0.0, phi, 0.0)
        pieces += [t_in, (float(arc_length), k_arc, k_arc, phi, phi), t_out]
        pieces.append((float(exit_tangent), 0.0, 0.0, 0.0, 0.0))
        pieces = [pc for pc in pieces if pc[0] > 0]
        if not pieces:
            raise ValueError("the curve has no element of positive length")
        cols = list(zip(*pieces, strict=True))
        return cls(*(np.asarray(c, dtype=float) for c in cols))

    @classmethod
    def kimm_curve(cls, radius: float = 180.0, **overrides) -> CompoundAlignment:
        r"""The KIMM test-track curves (docs/PAPERS.md §4; KIMM §2.1 and Table 1) [m, rad].

        ``radius`` 180 m: 30 m clothoids (§2.1) and 2.5° cant (Table 1 read column-wise; the
        §2.1 text's "38 cant angle" is OCR for 3°, the test track's value — Table 1 is the
        simulation's).
        ``radius`` 60 m: entered and left through a **200 m-radius arc** "instead of a
        transition section" (KIMM §2.1): curvature steps 0 → 1/200 → 1/60 m⁻¹, 2° cant.
        Not given by the paper (assumed, override as needed): the easement arcs' length 24 m
        (the 180 m curve's cant gradient, 2.5°/30 m, applied to 2°; the cant ramps along
        them), ``arc_length`` 50 m (about twice a two-car train), ``entry_tangent`` 30 m, no
        exit tangent (the alignment continues straight), a left turn. Both presets have four
        elements, so they stack for ``vmap``. Matching speeds: :data:`KIMM_TEST_SPEED`.
        Keyword overrides replace :meth:`curve`'s arguments.
        """
        table = {
            180.0: dict(transition_length=30.0, cant=_deg(2.5)),
            60.0: dict(easement_radius=200.0, easement_length=24.0, cant=_deg(2.0)),
        }
        key = float(radius)
        if key not in table:
            raise ValueError(
                f"radius must be one of {tuple(table)} m (the KIMM test curves); got {radius!r} "
                "(build CompoundAlignment.curve(...) for other curves)"
            )
        values = dict(arc_length=50.0, entry_tangent=30.0, turn="left", **table[key])
        values.update(overrides)
        if "deflection" in overrides and "arc_length" not in overrides:
            values.pop("arc_length")
        return cls.curve(key, **values)

    @classmethod
    def straight(cls, length: float = 100.0) -> CompoundAlignment:
        """A straight track of ``length`` [m] (one tangent element; a reference for tests:
        no curvature, no cant; Source: assumed — the trivial alignment)."""
        z = np.zeros(1)
        return cls(np.asarray([float(length)]), z, z, z, z)

    # -- structure ----------------------------------------------------------------------------

    @property
    def n_elements(self) -> int:
        """Number of elements n [-] (static structure)."""
        return int(self.lengths.shape[-1])

    def key_points(self) -> jax.Array:
        """Element boundaries p_0 = 0, …, p_n [m], shape (n + 1,): where κ steps or its rate
        (and the cant rate) changes. Pass them (as times) as ``jump_ts``."""
        zero = jnp.zeros(self.lengths.shape[:-1] + (1,), self.lengths.dtype)
        return jnp.concatenate([zero, jnp.cumsum(self.lengths, axis=-1)], axis=-1)

    def curvature_steps(self) -> jax.Array:
        """Jump of κ at each boundary p_0 … p_n [1/m], shape (n + 1,) (κ after − κ before; the
        tangents outside the alignment have κ = 0)."""
        z = jnp.zeros(self.lengths.shape[:-1] + (1,), self.lengths.dtype)
        after = jnp.concatenate([self.curvature_start, z], axis=-1)
        before = jnp.concatenate([z, self.curvature_end], axis=-1)
        return after - before

    @property
    def length(self) -> jax.Array:
        """Total length p_n [m]."""
        return jnp.sum(self.lengths, axis=-1)

    def total_angle(self) -> jax.Array:
        """Heading change over the alignment Σ ℓ_k (κ⁰_k + κ¹_k)/2 [rad]."""
        return jnp.sum(self.lengths * (self.curvature_start + self.curvature_end) / 2, axis=-1)

    def _start_headings(self) -> jax.Array:
        inc = self.lengths * (self.curvature_start + self.curvature_end) / 2
        return jnp.cumsum(inc) - inc

    def _coords(self, s):
        s = as_float(s)
        p = self.key_points()
        u = jnp.clip(s[..., None] - p[:-1], 0.0, self.lengths)  # (..., n)
        inside = ((s[..., None] >= p[:-1]) & (s[..., None] < p[1:])).astype(s.dtype)
        return s, u, inside

    # -- curvature, heading, cant -------------------------------------------------------------

    @_kernel
    def curvature(self, s) -> jax.Array:
        r"""Curvature κ(s) [1/m] (right-continuous at a step; 0 outside the alignment)."""
        _, u, inside = self._coords(s)
        dk = self.curvature_end - self.curvature_start
        return jnp.sum(inside * (self.curvature_start + dk * u / self.lengths), axis=-1)

    @_kernel
    def curvature_rate(self, s) -> jax.Array:
        r"""dκ/ds [1/m²] inside the elements (piecewise constant; the Dirac of a curvature step
        is not included: see :meth:`curvature_steps`)."""
        _, _, inside = self._coords(s)
        return jnp.sum(inside * (self.curvature_end - self.curvature_start) / self.lengths, -1)

    @_kernel
    def heading(self, s) -> jax.Array:
        r"""Heading θ(s) [rad] from the entry tangent (closed form; C⁰, C¹ without κ steps)."""
        _, u, _ = self._coords(s)
        dk = self.curvature_end - self.curvature_start
        return jnp.sum(self.curvature_start * u + dk * u**2 / (2 * self.lengths), axis=-1)

    @_kernel
    def heading_integral(self, s) -> jax.Array:
        r"""Θ(s) = ∫₀ˢ θ du [m·rad] (closed form, piecewise cubic; 0 for s ≤ 0)."""
        s, u, _ = self._coords(s)
        dk = self.curvature_end - self.curvature_start
        inner = (
            self._start_headings() * u
            + self.curvature_start * u**2 / 2
            + dk * u**3 / (6 * self.lengths)
        )
        after = jnp.maximum(s - self.length, 0.0) * self.total_angle()
        return jnp.sum(inner, axis=-1) + after

    @_kernel
    def tangent_offset(self, s, x) -> jax.Array:
        r"""Lateral offset [m] of the centreline at ``s + x`` from the tangent at ``s``, to first
        order in the heading change (x [m] may be negative):

        .. math:: e(s, x) = \int_0^x \bigl(θ(s + u) − θ(s)\bigr)\,du = Θ(s + x) − Θ(s) − x\,θ(s)

        (> 0 when the centreline lies to the left of the tangent; κx²/2 on an arc). The
        magnet–rail and body–body offsets of a rigid body referenced to the track frame at s
        (KIMM eq. 1's r_tm, linearised; docs/PAPERS.md §4); ∂e/∂s = θ(s + x) − θ(s) − xκ(s)."""
        s, x = as_float(s), as_float(x)
        return self.heading_integral(s + x) - self.heading_integral(s) - x * self.heading(s)

    @_kernel
    def cant(self, s) -> jax.Array:
        r"""Signed cant φ(s) [rad] (> 0 right side raised; piecewise linear, 0 outside)."""
        _, u, inside = self._coords(s)
        dphi = self.cant_end - self.cant_start
        return jnp.sum(inside * (self.cant_start + dphi * u / self.lengths), axis=-1)

    @_kernel
    def cant_rate(self, s) -> jax.Array:
        r"""dφ/ds [rad/m] inside the elements (piecewise constant)."""
        _, _, inside = self._coords(s)
        return jnp.sum(inside * (self.cant_end - self.cant_start) / self.lengths, axis=-1)

    @_kernel
    def unbalanced_acceleration(self, s, speed, g: float = STANDARD_GRAVITY) -> jax.Array:
        r"""Signed lateral acceleration not balanced by the cant, in the track plane [m/s²]:
        ``V²κ(s)·cos φ − g·sin φ`` for the speed V [m/s] (docs/PAPERS.md §4). For a left turn it is
        > 0 when the centrifugal force (towards −y, the outside) exceeds the cant's share of
        gravity (for a right turn, < 0 in that case); ``g`` defaults to
        :data:`maglev_jax.constants.STANDARD_GRAVITY`."""
        phi = self.cant(s)
        return as_float(speed) ** 2 * self.curvature(s) * jnp.cos(phi) - g * jnp.sin(phi)

    # -- position -----------------------------------------------------------------------------

    def _coordinate(self, s, fn, before):
        s, u, _ = self._coords(s)
        nodes = jnp.asarray(0.5 * (_GL_NODES + 1.0), dtype=u.dtype)
        weights = jnp.asarray(0.5 * _GL_WEIGHTS, dtype=u.dtype)
        dk = self.curvature_end - self.curvature_start
        v = u[..., None] * nodes  # (..., n, 20)
        theta = (
            self._start_headings()[:, None]
            + self.curvature_start[:, None] * v
            + (dk / (2 * self.lengths))[:, None] * v**2
        )
        inside = jnp.sum(u * jnp.sum(weights * fn(theta), axis=-1), axis=-1)
        after = jnp.maximum(s - self.length, 0.0) * fn(self.total_angle())
        return before + inside + after

    @_kernel
    def x(self, s) -> jax.Array:
        r"""Position along the entry tangent x(s) = ∫₀ˢ cos θ du [m] (x = s before s = 0)."""
        s = as_float(s)
        return self._coordinate(s, jnp.cos, jnp.minimum(s, 0.0))

    @_kernel
    def y(self, s) -> jax.Array:
        r"""Lateral position of the centreline y(s) = ∫₀ˢ sin θ du [m] (> 0 to the left)."""
        s = as_float(s)
        return self._coordinate(s, jnp.sin, jnp.zeros_like(s))

    @_kernel
    def position(self, s) -> tuple[jax.Array, jax.Array]:
        """Centreline point (x(s), y(s)) [m]."""
        return self.x(s), self.y(s)


# --------------------------------------------------------------------------------------------
# Segmented switch
# --------------------------------------------------------------------------------------------


class SegmentedSwitch(ParamModule):
    r"""A segmented switch laid in a curve: rigid straight segments with knees at the joints
    (docs/PAPERS.md §5; Korean switch, paper §1 and Fig. 2).

    Segment k (k = 0..n−1) spans ``[p_k, p_{k+1}]`` with the joint positions
    ``p = (0, ℓ_0, ℓ_0 + ℓ_1, …, L)``. Joint j turns the heading by ``knee_angles[j]``: joint 0 is
    the entry (fixed guideway → segment 0), joints 1..n−1 lie between segments, joint n is the
    exit (last segment → the exit tangent). Pieces: the entry tangent ``s < 0`` (heading 0),
    the segments, and the exit tangent ``s ≥ L``, each straight:

    .. math::

        θ(s) = \sum_{j:\,p_j \le s} Δθ_j, \qquad
        y(s) = \sum_{\text{pieces } k} \sin θ_k\,\bigl(\mathrm{clip}(s, a_k, b_k) - a_k\bigr)

    (exact; ``x`` alike with cos). θ is right-continuous: at a joint it is the heading after
    the knee. ``y`` is continuous with slope jumps at the knees — the physical kink that a
    vehicle model must declare as ``jump_ts`` (module docstring).

    Fields:
    """

    segment_lengths: jax.Array = eqx.field(converter=as_float)
    """Segment lengths ℓ_k along the track [m], shape (n,), each > 0."""
    knee_angles: jax.Array = eqx.field(converter=as_float)
    """Heading change at each joint [rad], shape (n + 1,) (entry, n − 1 knees, exit);
    > 0 turns left."""

    def __check_init__(self):
        if self.segment_lengths.ndim != 1 or self.segment_lengths.shape[0] < 1:
            raise ValueError(
                "segment_lengths must be a 1-d array of at least one length; got shape "
                f"{self.segment_lengths.shape}"
            )
        n = self.segment_lengths.shape[0]
        if self.knee_angles.shape != (n + 1,):
            raise ValueError(
                f"knee_angles must have shape (n_segments + 1,) = ({n + 1},) (entry joint, "
                f"knees between segments, exit joint); got shape {self.knee_angles.shape}"
            )
        check_positive("segment_lengths", self.segment_lengths, unit="m")
        check_finite("knee_angles", self.knee_angles)
        check_range("knee_angles", self.knee_angles, -math.pi / 4, math.pi / 4, unit="rad")

    @classmethod
    def korea_urban(cls, **overrides) -> SegmentedSwitch:
        r"""The Korean urban-maglev segmented switch (docs/PAPERS.md §5; paper §1, §2.4, Fig. 2, 9).

        Segments (4.2, 4.2, 17.5) m — short span #1, short span #2, long span, in the order of
        the paper's eq. 21 (reading: the travel order is not stated; Fig. 13 only shows the
        long span under bogies 1–6). A 2.3° knee at each of the two joints between segments
        (paper: "a 2.3° curve at every segment", "between segments"); no kink at the entry
        and exit joints (reading; set ``knee_angles`` to add them). Total turn 4.6° to the
        left over 25.9 m. Keyword overrides replace fields (keep
        :meth:`ModalGirders.korea_switch <maglev_jax.guideway.girders.ModalGirders.korea_switch>`'s
        segment order in step with ``segment_lengths``).
        """
        knee = _deg(2.3)
        values = dict(segment_lengths=(4.2, 4.2, 17.5), knee_angles=(0.0, knee, knee, 0.0))
        return cls(**{**values, **overrides})

    @property
    def n_segments(self) -> int:
        return int(self.segment_lengths.shape[0])

    @property
    def length(self) -> jax.Array:
        """Total switch length L [m]."""
        return jnp.sum(self.segment_lengths)

    def joint_positions(self) -> jax.Array:
        """Joint (knee) positions p_j [m], shape (n + 1,): 0, the segment ends, L. Pass them
        (as times) as ``jump_ts``."""
        zero = jnp.zeros((1,), self.segment_lengths.dtype)
        return jnp.concatenate([zero, jnp.cumsum(self.segment_lengths)])

    knee_positions = joint_positions

    def piece_headings(self) -> jax.Array:
        """Headings [rad] of the entry tangent, the n segments and the exit tangent, shape
        (n + 2,)."""
        zero = jnp.zeros((1,), self.knee_angles.dtype)
        return jnp.concatenate([zero, jnp.cumsum(self.knee_angles)])

    def _passed(self, s) -> jax.Array:
        """Indicator [s ≥ p_j], shape s.shape + (n + 1,)."""
        s = as_float(s)
        return (s[..., None] >= self.joint_positions()).astype(s.dtype)

    @_kernel
    def heading(self, s) -> jax.Array:
        """Heading θ(s) [rad] (piecewise constant, right-continuous; jumps at the joints)."""
        return self._passed(s) @ self.knee_angles

    @_kernel
    def segment_index(self, s) -> jax.Array:
        """Index of the segment holding s (int32): −1 on the entry tangent (s < 0),
        0..n−1 on the segments (a joint belongs to the segment after it), n on the exit
        tangent (s ≥ L)."""
        return jnp.sum(self._passed(s), axis=-1).astype(jnp.int32) - 1

    @_kernel
    def local_coordinate(self, s) -> jax.Array:
        """Position within the piece holding s [m]: s − p_k on segment k (in [0, ℓ_k)),
        s (< 0) on the entry tangent, s − L (≥ 0) on the exit tangent."""
        s = as_float(s)
        k = self.segment_index(s)
        starts = self.joint_positions()
        start = jnp.where(k < 0, 0.0, starts[jnp.clip(k, 0, self.n_segments)])
        return s - start

    def _coordinate(self, s, fn, entry):
        s = as_float(s)
        p = self.joint_positions()
        theta = self.piece_headings()
        inside = jnp.clip(s[..., None], p[:-1], p[1:]) - p[:-1]  # (..., n)
        exit_run = jnp.maximum(s - p[-1], 0.0)
        return entry + inside @ fn(theta[1:-1]) + exit_run * fn(theta[-1])

    @_kernel
    def x(self, s) -> jax.Array:
        """Position along the entry tangent [m] (x = s on the entry tangent)."""
        s = as_float(s)
        return self._coordinate(s, jnp.cos, jnp.minimum(s, 0.0))

    @_kernel
    def y(self, s) -> jax.Array:
        """Lateral position of the centreline relative to the entry tangent [m] (> 0 left):
        continuous, piecewise linear in s, kinked at the knees."""
        s = as_float(s)
        return self._coordinate(s, jnp.sin, jnp.zeros_like(s))

    @_kernel
    def position(self, s) -> tuple[jax.Array, jax.Array]:
        """Centreline point (x(s), y(s)) [m]."""
        return self.x(s), self.y(s)


# --------------------------------------------------------------------------------------------
# Chord offsets of rigid bodies
# --------------------------------------------------------------------------------------------


def chord_offset(path: _Path, s, s_rear, s_front) -> jax.Array:
    r"""Signed lateral offset [m] of the centreline point at ``s`` from the chord of a rigid
    body whose rear and front reference points sit on the centreline at ``s_rear`` and
    ``s_front`` [m] (``s_front > s_rear``):

    .. math::

        e(s) = \hat t × (P(s) − P(s_r)), \qquad \hat t = \frac{P(s_f) − P(s_r)}{|P(s_f) − P(s_r)|}

    (2-D cross product; > 0 when the centreline lies to the left of the chord directed rear →
    front). For a body with a magnet at the arc-length position s, e(s) is the lateral-gap
    change the track's geometry imposes on that magnet. A chord inside one straight segment
    gives 0; a chord of length c centred on a knee Δθ gives ``−(c/2)·sin(Δθ/2)`` at the knee
    (2.3°, 2.6 m bogie: −26 mm); a chord centred on an arc of radius R gives the versine
    ``−R(1 − cos(c/2R)) ≈ −c²/(8R)`` at its middle (both negative for a left turn, whose
    centreline bulges to the right of the chord). ``path`` is a :class:`CompoundAlignment` or a
    :class:`SegmentedSwitch` (anything with ``position(s) -> (x, y)``); the arguments broadcast.
    Used for the bogie spanning a knee of the segmented switch (docs/PAPERS.md §5).
    """
    xr, yr = path.position(s_rear)
    xf, yf = path.position(s_front)
    xp, yp = path.position(s)
    dx, dy = xf - xr, yf - yr
    chord = jnp.sqrt(dx**2 + dy**2)
    return (dx * (yp - yr) - dy * (xp - xr)) / chord
