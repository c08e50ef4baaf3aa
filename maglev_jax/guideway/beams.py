r"""Girder modes from a finite-element beam model (issue 20, item 1): any span layout of
Euler–Bernoulli segments — mass and bending stiffness per segment, joints rigid or hinged,
supports pinned, clamped, free or on springs (bearings) — reduced to the modes kept, with
their frequencies, mass-normalised shapes and participation; in JAX, differentiable in the
section properties and the bearing stiffnesses.

Model
-----
A beam along x is a chain of ``n`` segments of lengths ℓ_s, each with bending stiffness EI_s
[N·m²] and mass per length μ_s [kg/m], meshed with ``elements_per_segment`` two-node Hermite
elements (deflection w and slope θ = w' per node; cubic shape functions). Euler–Bernoulli, not
Timoshenko: girders are slender (span/depth > 10 for the switch's and the Transrapid's girders,
where shear deformation lowers the first bending frequency by under 1 %), and the closed-form
checks below are the Euler–Bernoulli ones. Element matrices (length h, consistent mass):

.. math::

    K_e = \frac{EI}{h^3}\begin{bmatrix}12 & 6h & -12 & 6h\\ 6h & 4h^2 & -6h & 2h^2\\
    -12 & -6h & 12 & -6h\\ 6h & 2h^2 & -6h & 4h^2\end{bmatrix},\quad
    M_e = \frac{μh}{420}\begin{bmatrix}156 & 22h & 54 & -13h\\ 22h & 4h^2 & 13h & -3h^2\\
    54 & 13h & 156 & -22h\\ -13h & -3h^2 & -22h & 4h^2\end{bmatrix}

(Przemieniecki, Theory of Matrix Structural Analysis, 1968, §5 and §11). Boundary nodes (the
segment ends, ``n + 1`` of them) carry the supports and joints:

- ``supports[i]`` at boundary node i: ``"free"``, ``"pin"`` (w = 0), ``"clamp"`` (w = θ = 0) or
  ``"spring"`` (a vertical spring of ``support_stiffness[i]`` [N/m] to ground: a bearing);
- ``rotational_stiffness[i]`` (optional) a rotational spring to ground at boundary node i
  [N·m/rad] (partial fixity: a pin with a rotational spring lies between pinned and clamped),
  ``point_masses[i]`` (optional) a lumped mass there [kg];
- ``joints[i]`` at the inner boundary node i + 1: ``"rigid"`` (w and θ continuous) or
  ``"hinge"`` (w continuous, θ free on each side: a moment release, the knee of a segmented
  switch or the joint between two simply supported girders on one pier).

Constraints are exact (the constrained degrees of freedom are removed); the reduced problem
K φ = ω² M φ is solved through the Cholesky factor of M (``eigh`` of L⁻¹ K L⁻ᵀ), which JAX
differentiates (distinct eigenvalues; a repeated one, e.g. two identical independent spans, has
an undefined shape derivative).

Outputs (:func:`modes`): circular frequencies ω_j [rad/s] ascending, mass-normalised node
shapes (φᵀ M φ = I: modal mass 1 kg, the shape in m per √kg; the sign such that the first
node from the start that moves noticeably moves positively), the node positions, and per mode
the participation factor Γ_j = φ_jᵀ M r and the effective-mass fraction Γ_j²/m_total for a
uniform vertical translation r of every node, the supports included (base excitation; the
fraction is of the beam's total mass Σ μ_s ℓ_s plus any ``point_masses`` at the segment ends,
which count in the total even where a support holds them still). A uniform simply supported
beam gives 8/(π² n²) for odd n and 0 for even n (the antisymmetric modes; Chopra, Dynamics of
Structures, §16.9); summed over every mode of a free–free beam the fractions add up to 1. Shapes
between nodes: :func:`shape_at` (the Hermite interpolant, exact for the element's cubic).
:func:`unit_amplitude` rescales shapes to max |Ψ| = 1, the normalisation of
:class:`~maglev_jax.guideway.girders.ModalGirders`, with the modal masses that go with it.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float, check_finite, check_positive
from .._params import ParamModule

__all__ = [
    "Beam",
    "BeamModes",
    "SUPPORTS",
    "JOINTS",
    "modes",
    "shape_at",
    "hermite",
    "unit_amplitude",
    "mass_matrix",
    "stiffness_matrix",
]

SUPPORTS = ("free", "pin", "clamp", "spring")
"""Support kinds at a boundary node [-] (module docstring)."""
JOINTS = ("rigid", "hinge")
"""Joint kinds at an inner boundary node [-] (module docstring)."""


class Beam(ParamModule):
    """A chain of Euler–Bernoulli segments with supports and joints at the segment ends (module
    docstring). Concrete values are validated (``ValueError`` naming the field): lengths, EI and
    mass per length finite and > 0, spring stiffness finite and ≥ 0, tuple lengths n + 1
    (supports) and n − 1 (joints), kinds from :data:`SUPPORTS` / :data:`JOINTS`. Source: the
    finite-element beam of Przemieniecki (1968), module docstring."""

    segment_lengths: jax.Array = eqx.field(converter=as_float)
    """Segment lengths ℓ_s [m], shape (n,)."""
    EI: jax.Array = eqx.field(converter=as_float)
    """Bending stiffness per segment [N·m²], shape (n,)."""
    mass_per_length: jax.Array = eqx.field(converter=as_float)
    """Mass per length per segment μ_s [kg/m], shape (n,)."""
    supports: tuple[str, ...] = eqx.field(static=True, converter=tuple)
    """Static structure, no units: the support at each of the n + 1 segment ends."""
    joints: tuple[str, ...] = eqx.field(static=True, converter=tuple, default=())
    """Static structure, no units: the joint at each of the n − 1 inner segment ends (default:
    all rigid)."""
    support_stiffness: jax.Array | None = None
    """Vertical spring stiffness at each segment end [N/m], shape (n + 1,), used where the
    support is ``"spring"`` (``None``: no springs)."""
    elements_per_segment: int = eqx.field(static=True, default=16)
    """Static structure, no units: finite elements per segment (≥ 1)."""
    rotational_stiffness: jax.Array | None = None
    """Rotational springs to ground at the segment ends [N·m/rad], shape (n + 1,) (``None``:
    none): partial fixity of a support (0 pinned, ∞ clamped); at a hinge both sides' slopes get
    one."""
    point_masses: jax.Array | None = None
    """Lumped masses at the segment ends [kg], shape (n + 1,) (``None``: none): equipment,
    cross beams or support saddles. They add to the deflection's mass there and to the total
    mass; at a pinned or clamped end they move with the support and do not participate."""

    def __init__(self, segment_lengths, EI, mass_per_length, supports, joints=None,
                 support_stiffness=None, elements_per_segment=16, point_masses=None,
                 rotational_stiffness=None):  # fmt: skip
        self.segment_lengths = as_float(segment_lengths)
        n = int(np.size(self.segment_lengths))
        self.EI = as_float(EI) * jnp.ones(n) if np.ndim(EI) == 0 else as_float(EI)
        mu = mass_per_length
        self.mass_per_length = as_float(mu) * jnp.ones(n) if np.ndim(mu) == 0 else as_float(mu)
        self.supports = tuple(supports)
        self.joints = tuple(joints) if joints is not None else ("rigid",) * max(n - 1, 0)
        self.support_stiffness = None if support_stiffness is None else as_float(support_stiffness)
        self.elements_per_segment = elements_per_segment
        self.point_masses = None if point_masses is None else as_float(point_masses)
        self.rotational_stiffness = (
            None if rotational_stiffness is None else as_float(rotational_stiffness)
        )

    def __check_init__(self):
        n = self.segment_lengths.size
        if self.segment_lengths.ndim != 1 or n < 1:
            raise ValueError(
                f"segment_lengths must be a 1-D array of at least one length; got shape "
                f"{self.segment_lengths.shape}"
            )
        for name in ("segment_lengths", "EI", "mass_per_length"):
            v = getattr(self, name)
            if v.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},) (one per segment); got {v.shape}")
            check_positive(name, v)
        for name, kinds, allowed, count, where in (
            ("supports", self.supports, SUPPORTS, n + 1, "segment end"),
            ("joints", self.joints, JOINTS, n - 1, "inner segment end"),
        ):
            if len(kinds) != count:
                raise ValueError(
                    f"{name} must name {count} {name} (one per {where}); got {len(kinds)}"
                )
            for k in kinds:
                if k not in allowed:
                    raise ValueError(f"{name} entries must be one of {allowed}; got {k!r}")
        if "spring" in self.supports:
            if self.support_stiffness is None or self.support_stiffness.shape != (n + 1,):
                shape = None if self.support_stiffness is None else self.support_stiffness.shape
                raise ValueError(
                    f"support_stiffness must have shape ({n + 1},) where a support is "
                    f"'spring'; got {shape}"
                )
            check_positive("support_stiffness", self.support_stiffness, allow_zero=True,
                           unit="N/m")  # fmt: skip
        elif self.support_stiffness is not None:
            check_finite("support_stiffness", self.support_stiffness)
        for name, unit in (("point_masses", "kg"), ("rotational_stiffness", "N·m/rad")):
            v = getattr(self, name)
            if v is None:
                continue
            if v.shape != (n + 1,):
                raise ValueError(
                    f"{name} must have shape ({n + 1},) (one per segment end); got {v.shape}"
                )
            check_positive(name, v, allow_zero=True, unit=unit)
        e = self.elements_per_segment
        if not isinstance(e, int | np.integer) or isinstance(e, bool) or e < 1:
            raise ValueError(f"elements_per_segment must be an int >= 1; got {e!r}")

    @property
    def n_segments(self) -> int:
        """Number of segments [-]."""
        return int(self.segment_lengths.size)


class BeamModes(eqx.Module):
    """The modes kept (module docstring): frequencies, mass-normalised node shapes and
    participation [SI units per field]. Source: the eigenproblem of the beam model."""

    omega: jax.Array
    """Circular natural frequencies [rad/s], shape (n_modes,), ascending."""
    node_x: jax.Array
    """Node positions from the beam's start [m], shape (n_nodes,)."""
    w: jax.Array
    """Mass-normalised deflection at the nodes [m/√kg], shape (n_nodes, n_modes)."""
    theta_left: jax.Array
    """Slope at the nodes, from the element on the left [1/√kg], shape (n_nodes, n_modes)."""
    theta_right: jax.Array
    """Slope at the nodes, towards the element on the right [1/√kg] (differs from
    ``theta_left`` at a hinge), shape (n_nodes, n_modes)."""
    participation: jax.Array
    """Participation factor Γ_j = φ_jᵀ M r for a uniform vertical translation [√kg], shape
    (n_modes,)."""
    effective_mass_fraction: jax.Array
    """Γ_j² / total mass [-], shape (n_modes,)."""
    total_mass: jax.Array
    """Σ μ_s ℓ_s plus the point masses [kg]."""

    @property
    def frequencies_hz(self) -> jax.Array:
        """Natural frequencies ω/2π [Hz]."""
        return self.omega / (2 * jnp.pi)


def _layout(beam: Beam):
    """Static mesh and degree-of-freedom map (numpy): per element its segment and its four dof
    indices (w_a, θ_a, w_b, θ_b); per node its w dof and its left and right θ dofs; the free
    dofs; the spring nodes."""
    n, e = beam.n_segments, beam.elements_per_segment
    n_nodes = n * e + 1
    boundary = np.arange(n + 1) * e  # node index of each segment end
    hinge_nodes = {int(boundary[i + 1]) for i, j in enumerate(beam.joints) if j == "hinge"}
    w_dof, th_l, th_r = np.zeros(n_nodes, int), np.zeros(n_nodes, int), np.zeros(n_nodes, int)
    k = 0
    for node in range(n_nodes):
        w_dof[node] = k
        th_l[node] = k + 1
        th_r[node] = k + 2 if node in hinge_nodes else k + 1
        k += 3 if node in hinge_nodes else 2
    n_dof = k
    elem_dofs = np.array([[w_dof[a], th_r[a], w_dof[a + 1], th_l[a + 1]] for a in range(n * e)])
    elem_seg = np.repeat(np.arange(n), e)
    fixed = set()
    for i, s in enumerate(beam.supports):
        node = int(boundary[i])
        if s in ("pin", "clamp"):
            fixed.add(int(w_dof[node]))
        if s == "clamp":
            fixed.update({int(th_l[node]), int(th_r[node])})
    free = np.array([d for d in range(n_dof) if d not in fixed], int)
    springs = [(i, int(w_dof[boundary[i]])) for i, s in enumerate(beam.supports) if s == "spring"]
    return dict(n_nodes=n_nodes, n_dof=n_dof, elem_dofs=elem_dofs, elem_seg=elem_seg,
                w_dof=w_dof, th_l=th_l, th_r=th_r, free=free, springs=springs,
                boundary=boundary)  # fmt: skip


def _element_matrices(h, EI, mu):
    """Hermite beam element stiffness and consistent mass [N/m …], (n_el, 4, 4) each."""
    h = h[:, None, None]
    o = jnp.ones_like(h)
    k = jnp.concatenate([
        jnp.concatenate([12 * o, 6 * h, -12 * o, 6 * h], axis=2),
        jnp.concatenate([6 * h, 4 * h**2, -6 * h, 2 * h**2], axis=2),
        jnp.concatenate([-12 * o, -6 * h, 12 * o, -6 * h], axis=2),
        jnp.concatenate([6 * h, 2 * h**2, -6 * h, 4 * h**2], axis=2),
    ], axis=1) * (EI[:, None, None] / h**3)  # fmt: skip
    m = jnp.concatenate([
        jnp.concatenate([156 * o, 22 * h, 54 * o, -13 * h], axis=2),
        jnp.concatenate([22 * h, 4 * h**2, 13 * h, -3 * h**2], axis=2),
        jnp.concatenate([54 * o, 13 * h, 156 * o, -22 * h], axis=2),
        jnp.concatenate([-13 * h, -3 * h**2, -22 * h, 4 * h**2], axis=2),
    ], axis=1) * (mu[:, None, None] * h / 420)  # fmt: skip
    return k, m


def _assemble(beam: Beam, lay):
    seg = lay["elem_seg"]
    h = (beam.segment_lengths / beam.elements_per_segment)[seg]
    ke, me = _element_matrices(h, beam.EI[seg], beam.mass_per_length[seg])
    d = lay["elem_dofs"]
    rows = np.repeat(d, 4, axis=1).ravel()
    cols = np.tile(d, (1, 4)).ravel()
    n = lay["n_dof"]
    K = jnp.zeros((n, n)).at[rows, cols].add(ke.ravel())
    M = jnp.zeros((n, n)).at[rows, cols].add(me.ravel())
    for i, dof in lay["springs"]:
        K = K.at[dof, dof].add(beam.support_stiffness[i])
    if beam.rotational_stiffness is not None:
        b = lay["boundary"]
        th_l, th_r = lay["th_l"][b], lay["th_r"][b]
        K = K.at[th_l, th_l].add(beam.rotational_stiffness)
        hinge = th_r != th_l  # a hinge node: the right-hand slope gets its own spring
        K = K.at[th_r, th_r].add(jnp.where(hinge, beam.rotational_stiffness, 0.0))
    if beam.point_masses is not None:
        ends = lay["w_dof"][lay["boundary"]]
        M = M.at[ends, ends].add(beam.point_masses)
    return K, M


def stiffness_matrix(beam: Beam) -> jax.Array:
    """The assembled stiffness matrix [N/m, N, N·m] over every dof (constraints not applied; dof
    order per node w, θ (and θ_right at a hinge)). Source: module docstring."""
    return _assemble(beam, _layout(beam))[0]


def mass_matrix(beam: Beam) -> jax.Array:
    """The assembled consistent mass matrix [kg, kg·m, kg·m²] over every dof (as
    :func:`stiffness_matrix`). Source: module docstring."""
    return _assemble(beam, _layout(beam))[1]


def _total_mass(beam: Beam) -> jax.Array:
    total = jnp.sum(beam.segment_lengths * beam.mass_per_length)
    return total if beam.point_masses is None else total + jnp.sum(beam.point_masses)


def modes(beam: Beam, n_modes: int | None = None) -> BeamModes:
    """The lowest ``n_modes`` modes of the beam (all when ``None``) [rad/s, m/√kg] (module
    docstring). Differentiable in the segment lengths, EI, mass per length and spring
    stiffnesses (distinct eigenvalues). Source: the generalized eigenproblem K φ = ω² M φ of
    the assembled finite-element model (module docstring)."""
    lay = _layout(beam)
    free = lay["free"]
    if n_modes is not None and not (isinstance(n_modes, int) and 1 <= n_modes <= free.size):
        raise ValueError(f"n_modes must be an int in [1, {free.size}] (the free dofs); got "
                         f"{n_modes!r}")  # fmt: skip
    K, M = _assemble(beam, lay)
    Kf, Mf = K[np.ix_(free, free)], M[np.ix_(free, free)]
    L = jnp.linalg.cholesky(Mf)
    Linv = jax.scipy.linalg.solve_triangular(L, jnp.eye(free.size), lower=True)
    A = Linv @ Kf @ Linv.T
    lam, y = jnp.linalg.eigh(0.5 * (A + A.T))
    phi_f = Linv.T @ y
    k = free.size if n_modes is None else n_modes
    lam, phi_f = lam[:k], phi_f[:, :k]
    # a fixed sign: the first node (from the start) that moves noticeably (1e-3 of the mode's
    # largest deflection) moves positively, as sin(nπx/ℓ) does
    phi = jnp.zeros((lay["n_dof"], k)).at[free].set(phi_f)
    w = phi[lay["w_dof"]]
    first = jnp.argmax(jnp.abs(w) > 1e-3 * jnp.max(jnp.abs(w), axis=0), axis=0)
    sign = jnp.sign(w[first, jnp.arange(k)])
    sign = jnp.where(sign == 0, 1.0, sign)
    phi = phi * sign
    # the base translation moves the constrained nodes too: φᵀ M r over every dof
    r = jnp.zeros(lay["n_dof"]).at[lay["w_dof"]].set(1.0)
    gamma = phi.T @ (M @ r)
    total = _total_mass(beam)
    starts = jnp.concatenate([jnp.zeros(1), jnp.cumsum(beam.segment_lengths)])
    e = beam.elements_per_segment
    frac = np.arange(e) / e
    node_x = jnp.concatenate([
        (starts[:-1, None] + beam.segment_lengths[:, None] * frac[None, :]).ravel(),
        starts[-1:],
    ])  # fmt: skip
    omega = jnp.sqrt(jnp.maximum(lam, 0.0))
    return BeamModes(omega, node_x, phi[lay["w_dof"]], phi[lay["th_l"]], phi[lay["th_r"]],
                     gamma, gamma**2 / total, total)  # fmt: skip


def shape_at(m: BeamModes, x) -> jax.Array:
    """Mode shapes at positions ``x`` [m] (any shape; clipped to the beam), shape
    ``x.shape + (n_modes,)`` [m/√kg]: the cubic Hermite interpolant of the element holding x,
    exact for the finite-element solution. Source: the element's shape functions (module
    docstring)."""
    return hermite(m.node_x, m.w, m.theta_right, m.theta_left, x)


def hermite(node_x, w, slope_right, slope_left, x) -> jax.Array:
    """Cubic Hermite interpolation of node values ``w`` (n_nodes, k) [any unit u] with the slopes
    ``slope_right`` (towards the next node) and ``slope_left`` (from the previous node)
    (n_nodes, k) [u/m] at the ascending node positions ``node_x`` (n_nodes,) [m], evaluated at
    ``x`` [m] (any shape, clipped to the nodes): shape ``x.shape + (k,)`` [u]. Source: the
    Hermite beam element's shape functions (module docstring)."""
    x = as_float(x)
    xs = node_x
    i = jnp.clip(jnp.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
    h = xs[i + 1] - xs[i]
    s = jnp.clip((x - xs[i]) / h, 0.0, 1.0)[..., None]
    n1, n2 = 1 - 3 * s**2 + 2 * s**3, h[..., None] * (s - 2 * s**2 + s**3)
    n3, n4 = 3 * s**2 - 2 * s**3, h[..., None] * (-(s**2) + s**3)
    return n1 * w[i] + n2 * slope_right[i] + n3 * w[i + 1] + n4 * slope_left[i + 1]


def unit_amplitude(m: BeamModes) -> tuple[jax.Array, jax.Array]:
    """(scale, modal mass): the factor that makes each shape's largest node deflection 1 (the
    normalisation of :class:`~maglev_jax.guideway.girders.ModalGirders`) [√kg/m], and the modal
    mass that goes with the rescaled shape, 1/scale² [kg] (modal stiffness = mass·ω²). Source:
    mass normalisation φᵀMφ = 1 (module docstring)."""
    amp = jnp.max(jnp.abs(m.w), axis=0)
    scale = 1.0 / amp
    return scale, scale**2
