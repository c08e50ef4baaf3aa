r"""Force and torque of one Transrapid levitation magnet against its longitudinal position: the
12 poles against the stator slots and the run-on/run-off ramps at girder joints, as smooth
precomputed tables with a differentiable lookup (Hägele & Dignath 2008, §2.2.4, eq. 3, §4.3,
Fig. 8; docs/PAPERS.md §3).

The paper's model (eq. 3 and §4.3): a magnet's controlled force is a nominal force from a
spring–damper law times a *factor* that depends only on the magnet's longitudinal position,
precomputed offline from the geometry of poles and slots; its run-on/run-off onto a girder makes
the force on the girder rise and fall continuously. The paper's Fig. 3 geometry (measures in mm)
and the exact force-variation profile are not given (docs/PAPERS.md §3: "choose and document"); the
construction below is ours.

Line load of one magnet (per unit nominal force)
------------------------------------------------
In the magnet frame ξ ∈ [−L/2, L/2] (ξ forward, L the magnet length) the attraction is carried
by ``n_poles`` = 12 pole faces on the pole pitch τ_p = L/12 (centres ξ_k = (k − 5.5)τ_p): 10 main
poles of face width ``main_pole_width`` and the 2 end poles (half poles, they close the flux of
the alternating N–S sequence) of ``end_pole_width``. Each face carries a uniform force density
with raised-cosine edges of width ``edge_width`` (fringing and chamfers: the density is C¹), so
a face's force is proportional to its width (full width at half density). The force density
does not change sign between N and S poles (attraction ∝ B²), so its pattern repeats with τ_p:
the *pole period*. The stator's slots (``n_slots`` = 36 per magnet length: slot pitch
τ_s = L/36, three slots per pole, the three-phase long-stator winding) modulate the permeance of
the guideway; at the absolute guideway position x a pole face sees
``1 + ε cos(2π(x − x_s)/τ_s)`` (ε = ``slot_modulation``, x_s = ``slot_origin`` a tooth
centre). So, for the magnet centre at x_m,

.. math::

    q(ξ; x_m) = q_0(ξ)\,\bigl[1 + ε\cos k_s(x_m + ξ − x_s)\bigr],\qquad
    q_0 = \frac{\sum_k b_k(ξ)}{\int \sum_k b_k\,dξ},\qquad k_s = 2π/τ_s

[1/m], with ∫q₀ = 1. The faces are *detuned* from the slots (§2.1.2): a main face 165 mm wide is
a little less than two slot pitches (172 mm), an end face 85 mm a little less than one, so the
slot modulation nearly averages out over each face and a small slot-period ripple remains.
The magnets of a train sit end to end on the magnet length; their end (half) poles make the
train's line load dip at every magnet junction: the *magnet period* L.

The tables
----------
The force on a guideway part is the part of q that lies on it. For a cut at x_j (a girder
joint) and the magnet centre at s = x_m − x_j ahead of it, the force fraction ahead of the cut
and its first moment about the magnet centre are, expanding the cosine of the absolute slot
phase ψ = k_s(x_m − x_s),

.. math::

    A(s) = Q_0(s) + ε\,[\cos ψ\, P_c(s) − \sin ψ\, P_s(s)],\qquad
    B(s) = R_0(s) + ε\,[\cos ψ\, R_c(s) − \sin ψ\, R_s(s)]

with the six tables ``(Q_0, P_c, P_s)(s) = ∫_{−s}^{∞} q_0(ξ)(1, \cos k_sξ, \sin k_sξ)\,dξ``
[-] and ``(R_0, R_c, R_s)(s)`` the same with an extra factor ξ [m]. They depend on s alone
(the slot phase ψ enters analytically), are zero for s ≤ −L/2 and constant for s ≥ L/2 (so
a table on [−L/2 − margin, L/2 + margin] clipped at its ends is exact everywhere), and are C²
(q₀ is C¹). The whole magnet's factor is ``T(x_m) = 1 + ε[cos ψ C − sin ψ S]`` with
``(C, S) = (P_c, P_s)(∞)``. A part between the cuts x_a < x_b carries the force factor
``A(x_m − x_a) − A(x_m − x_b)`` and the moment arm (force factor × lever about the magnet
centre) ``B(x_m − x_a) − B(x_m − x_b)``: the shares of all parts of a guideway add up to T
exactly, whatever the positions of the cuts, so a magnet passes from girder to girder with
continuous force and torque — the run-on/run-off is the ramp of Q₀ (a staircase of pole
steps over one magnet length, the pole-period excitation at a joint).

Construction: the six integrands are sampled on a fine grid (``table_dx / refine``) and
integrated from the front by the cumulative trapezoidal rule (error below 1e-9 of the nominal
force for the defaults), normalised by the same rule's ∫q₀; the tables keep every ``refine``-th
value on the grid of spacing ``table_dx`` (1 mm). :func:`joint_share` interpolates them with the
C¹ cubic Hermite interpolant of ``maglev_jax._interp.hermite_lookup``
(central-difference tangents, computed once), differentiable in the positions; its error is
below 1e-6 of the nominal force for the defaults (tests check it against direct quadrature of
q).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax._checks import as_float, check_positive, check_range, is_concrete
from maglev_jax._interp import hermite_lookup, hermite_tangents
from maglev_jax._params import ParamModule

__all__ = [
    "MagnetGeometry",
    "ForceTables",
    "build_tables",
    "line_load",
    "joint_share",
    "part_share",
    "total_factor",
    "girder_factors",
]

_TABLE_NAMES = ("Q0", "Pc", "Ps", "R0", "Rc", "Rs")


class MagnetGeometry(ParamModule):
    r"""Geometry of one levitation magnet and the stator slots (module docstring for the
    construction). Lengths [m], ``slot_modulation`` [-]; pole and slot counts are static.

    Source: docs/PAPERS.md §3 (12 poles, 10 main + 2 end; 36 slots per magnet length; magnet about
    3.1 m, pole pitch about 0.258 m); face widths, edge width, slot modulation and slot origin
    assumed (the paper's Fig. 3 measures are not given), see the fields.

    Concrete values are validated (``ValueError`` naming the field): lengths finite and > 0, a
    main or end face (plus its edge) wider than the pole pitch, an edge wider than a face, or
    ``slot_modulation`` outside [0, 1) fail.

    Fields:
    """

    length: jax.Array = eqx.field(converter=as_float)
    """Magnet length L [m] (docs/PAPERS.md §3: about 3.1 m; 3.1 m makes a 9.3 m girder three magnet
    lengths). Also the magnet spacing along the train (magnets end to end)."""
    main_pole_width: jax.Array = eqx.field(converter=as_float)
    """Main pole face width (full width at half force density) [m] (assumed: 165 mm, a little
    under two slot pitches, the detuning of §2.1.2)."""
    end_pole_width: jax.Array = eqx.field(converter=as_float)
    """End (half) pole face width [m] (assumed: 85 mm, a little under one slot pitch)."""
    edge_width: jax.Array = eqx.field(converter=as_float)
    """Width of the raised-cosine edge of a face's force density [m] (assumed: 25 mm, about
    the 10 mm air gap's fringing plus chamfers)."""
    slot_modulation: jax.Array = eqx.field(converter=as_float)
    """Relative permeance modulation ε of the slotted stator [-] (assumed: 0.1)."""
    slot_origin: jax.Array = eqx.field(converter=as_float)
    """Guideway position of a stator tooth centre x_s [m] (assumed: 0, the first girder's
    start)."""
    n_poles: int = eqx.field(static=True, default=12)
    """Number of poles (10 main + 2 end) [-] (docs/PAPERS.md §3)."""
    n_slots: int = eqx.field(static=True, default=36)
    """Stator slots per magnet length [-] (docs/PAPERS.md §3)."""

    def __check_init__(self):
        for name in ("length", "main_pole_width", "end_pole_width", "edge_width"):
            check_positive(name, getattr(self, name), unit="m")
        check_range("slot_modulation", self.slot_modulation, 0.0, 0.999999)
        if not (isinstance(self.n_poles, int) and self.n_poles >= 3):
            raise ValueError(f"n_poles must be an integer >= 3; got {self.n_poles!r}")
        if not (isinstance(self.n_slots, int) and self.n_slots >= 1):
            raise ValueError(f"n_slots must be an integer >= 1; got {self.n_slots!r}")
        if is_concrete((self.length, self.main_pole_width, self.end_pole_width, self.edge_width)):
            pitch = float(self.length) / self.n_poles
            e = float(self.edge_width)
            for name in ("main_pole_width", "end_pole_width"):
                w = float(getattr(self, name))
                if w + e > pitch:
                    raise ValueError(
                        f"{name} + edge_width must not exceed the pole pitch length/n_poles = "
                        f"{pitch:.4g} m (faces would overlap); got {w:.4g} + {e:.4g} m"
                    )
                if e > w:
                    raise ValueError(
                        f"edge_width must not exceed {name} = {w:.4g} m; got {e:.4g} m"
                    )

    @classmethod
    def transrapid(cls, **overrides) -> MagnetGeometry:
        """The Transrapid levitation magnet of docs/PAPERS.md §3 with our assumed face geometry
        (3.1 m, 12 poles on 258.3 mm, 36 slots on 86.1 mm; faces 165/85 mm, 25 mm edges,
        ε = 0.1). Lengths [m]. Keyword overrides replace fields."""
        values = dict(
            length=3.1,
            main_pole_width=0.165,
            end_pole_width=0.085,
            edge_width=0.025,
            slot_modulation=0.1,
            slot_origin=0.0,
        )
        return cls(**{**values, **overrides})

    @property
    def pole_pitch(self) -> jax.Array:
        """Pole pitch τ_p = L/n_poles [m]."""
        return self.length / self.n_poles

    @property
    def slot_pitch(self) -> jax.Array:
        """Slot pitch τ_s = L/n_slots [m]."""
        return self.length / self.n_slots


def _faces(geom: MagnetGeometry):
    """Pole-face centres and widths [m] (numpy)."""
    n = geom.n_poles
    pitch = float(geom.length) / n
    centres = (np.arange(n) - 0.5 * (n - 1)) * pitch
    widths = np.full(n, float(geom.main_pole_width))
    widths[[0, -1]] = float(geom.end_pole_width)
    return centres, widths


def _density(geom: MagnetGeometry, xi):
    """Un-normalised face force density sum_k b_k(ξ) [-] (numpy or jax by input type)."""
    xp = jnp if isinstance(xi, jax.Array) else np
    centres, widths = _faces(geom)
    e = float(geom.edge_width)
    d = xp.abs(xi[..., None] - centres) - 0.5 * (widths - e)  # distance into the edge
    u = xp.clip(d / e, 0.0, 1.0)
    return xp.sum(0.5 * (1.0 + xp.cos(math.pi * u)), axis=-1)


def _norm(geom: MagnetGeometry) -> float:
    """∫ Σ_k b_k dξ [m] by a fine trapezoid (400 000 intervals), cached per geometry."""
    key = (float(geom.length), float(geom.main_pole_width), float(geom.end_pole_width),
           float(geom.edge_width), geom.n_poles)  # fmt: skip
    if key not in _NORMS:
        h = 0.5 * key[0] + key[3]
        fine = np.linspace(-h, h, 400_001)
        dens = _density(geom, fine)
        _NORMS[key] = float(np.sum(0.5 * (dens[1:] + dens[:-1]) * np.diff(fine)))
    return _NORMS[key]


_NORMS: dict = {}


def line_load(geom: MagnetGeometry, xi, x_magnet=None):
    r"""The magnet's line load per unit nominal force q(ξ; x_m) [1/m] at the magnet-frame
    positions ``xi`` [m] (module docstring); ∫q₀ dξ = 1. With ``x_magnet`` [m] (the magnet
    centre on the guideway) the slot modulation ``1 + ε cos k_s(x_m + ξ − x_s)`` is included,
    without it q₀ is returned. numpy in, numpy out (a reference for tests and plots; the model
    uses the tables). Source: the construction of the module docstring (assumed profile;
    docs/PAPERS.md §3)."""
    xi = np.asarray(xi, dtype=float)
    q = _density(geom, xi) / _norm(geom)
    if x_magnet is not None:
        ks = 2 * math.pi / float(geom.slot_pitch)
        eps = float(geom.slot_modulation)
        x = np.asarray(x_magnet, dtype=float)[..., None] + xi
        q = q * (1.0 + eps * np.cos(ks * (x - float(geom.slot_origin))))
    return q


class ForceTables(eqx.Module):
    r"""The six precomputed tables of one magnet (module docstring) on the grid
    ``s_j = s0 + j·ds`` [m] with their Hermite tangents, and the slot constants.

    Columns of ``values`` (n, 6): Q₀, P_c, P_s [-] and R₀, R_c, R_s [m]. Build with
    :func:`build_tables`. Source: the construction of the module docstring (docs/PAPERS.md §3).

    Fields:
    """

    values: jax.Array
    """Table values (n, 6): Q₀, P_c, P_s [-], R₀, R_c, R_s [m]."""
    tangents: jax.Array
    """Hermite tangents of ``values`` per grid step (n, 6): Q₀, P_c, P_s [-], R₀, R_c, R_s [m]."""
    s0: np.ndarray
    """First grid point [m] (= −L/2 − margin), a concrete scalar."""
    ds: np.ndarray
    """Grid spacing [m], a concrete scalar."""
    full: jax.Array
    """The tables' values beyond the magnet's front end, (6,) [-] and [m] (C = P_c(∞),
    S = P_s(∞), ...)."""
    length: jax.Array
    """Magnet length L [m] (the magnet spacing along a train)."""
    slot_pitch: jax.Array
    """Slot pitch τ_s [m]."""
    slot_modulation: jax.Array
    """Slot permeance modulation ε [-]."""
    slot_origin: jax.Array
    """Tooth-centre position x_s of the slot grid [m]."""
    pole_pitch: jax.Array
    """Pole pitch τ_p [m]."""


def build_tables(
    geom: MagnetGeometry | None = None, *, table_dx: float = 1e-3, refine: int = 40
) -> ForceTables:
    r"""Precompute the magnet's six tables (module docstring, "The tables") on a grid of spacing
    ``table_dx`` [m] over [−L/2 − margin, L/2 + margin] (margin = 2 edge widths), by cumulative
    trapezoidal quadrature on a ``refine``-times finer grid. ``geom`` defaults to
    :meth:`MagnetGeometry.transrapid`. Runs in numpy (the tables are data, not traced).
    Source: docs/PAPERS.md §3 (the paper precomputes its factors offline, §4.3)."""
    geom = MagnetGeometry.transrapid() if geom is None else geom
    if not is_concrete(geom):
        raise TypeError("build_tables needs a concrete MagnetGeometry (it runs in numpy)")
    check_positive("table_dx", table_dx, unit="m")
    if not (isinstance(refine, int) and refine >= 1):
        raise ValueError(f"refine must be an integer >= 1; got {refine!r}")
    L = float(geom.length)
    margin = 2.0 * float(geom.edge_width)
    h = 0.5 * L + margin
    n = int(math.ceil(2 * h / table_dx)) + 1
    ds = 2 * h / (n - 1)
    s_grid = -h + ds * np.arange(n)
    # fine grid over xi from +h down to -h: the cumulative integral from the front
    m = (n - 1) * refine + 1
    xi = h - (2 * h / (m - 1)) * np.arange(m)
    ks = 2 * math.pi / float(geom.slot_pitch)
    q0 = _density(geom, xi)
    c, s = np.cos(ks * xi), np.sin(ks * xi)
    f = np.stack([q0, q0 * c, q0 * s, q0 * xi, q0 * xi * c, q0 * xi * s], axis=1)
    dxi = 2 * h / (m - 1)
    cum = np.concatenate([np.zeros((1, 6)), np.cumsum(0.5 * (f[1:] + f[:-1]) * dxi, axis=0)])
    cum = cum / cum[-1, 0]  # normalise: ∫q0 = 1
    # cum[i] = ∫_{xi_i}^{h}; table node s_j has lower limit xi = -s_j = h - (2h - j ds) ...
    # xi_i = h - i·dxi, and -s_j = h - j·ds  =>  i = j·refine.
    vals = cum[::refine][:n]
    vals[0] = 0.0  # exactly nothing ahead of a cut in front of the magnet (rounding)
    values = jnp.asarray(vals)
    tangents = jax.vmap(hermite_tangents, in_axes=1, out_axes=1)(values)
    return ForceTables(
        values=values,
        tangents=tangents,
        s0=np.asarray(float(s_grid[0])),
        ds=np.asarray(ds),
        full=jnp.asarray(vals[-1]),
        length=as_float(L),
        slot_pitch=as_float(geom.slot_pitch),
        slot_modulation=as_float(geom.slot_modulation),
        slot_origin=as_float(geom.slot_origin),
        pole_pitch=as_float(geom.pole_pitch),
    )


def _slot_phase(tables: ForceTables, x_magnet):
    return 2 * jnp.pi * (x_magnet - tables.slot_origin) / tables.slot_pitch


def _lookup(tables: ForceTables, s):
    """The six table values at s (shape s.shape + (6,))."""
    look = jax.vmap(lambda y, d: hermite_lookup(y, d, tables.s0, tables.ds, s)[0], (1, 1), -1)
    return look(tables.values, tables.tangents)


@jax.jit
def total_factor(tables: ForceTables, x_magnet) -> jax.Array:
    r"""Force factor T(x_m) = 1 + ε[cos ψ·C − sin ψ·S] [-] of the whole magnet with its centre at
    ``x_magnet`` [m] on the slotted guideway (the slot-period ripple; module docstring).
    Source: the construction of the module docstring (docs/PAPERS.md §3, paper eq. 3)."""
    x = as_float(x_magnet)
    psi = _slot_phase(tables, x)
    eps = tables.slot_modulation
    return 1.0 + eps * (jnp.cos(psi) * tables.full[1] - jnp.sin(psi) * tables.full[2])


@jax.jit
def joint_share(tables: ForceTables, x_magnet, x_joint):
    r"""The part of a magnet's force ahead of a cut (girder joint) at ``x_joint`` [m] for the
    magnet centre at ``x_magnet`` [m] (broadcast together): returns ``(A, B)`` — the force factor
    A [-] (0 with the magnet wholly behind the cut, T(x_m) wholly ahead) and the first moment
    B [m] of that part about the magnet centre. C¹ and differentiable in both positions
    (module docstring, "The tables"). Source: docs/PAPERS.md §3 (paper §4.3, Fig. 8)."""
    x_m = as_float(x_magnet)
    x_j = as_float(x_joint)
    x_m, x_j = jnp.broadcast_arrays(x_m, x_j)
    t = _lookup(tables, x_m - x_j)
    psi = _slot_phase(tables, x_m)
    eps = tables.slot_modulation
    c, s = jnp.cos(psi), jnp.sin(psi)
    A = t[..., 0] + eps * (c * t[..., 1] - s * t[..., 2])
    B = t[..., 3] + eps * (c * t[..., 4] - s * t[..., 5])
    return A, B


@jax.jit
def part_share(tables: ForceTables, x_magnet, x_start, x_end):
    r"""Force factor φ [-] and moment arm μ [m] (first moment about the magnet centre, per unit
    nominal force) of the part of a magnet's force on the guideway part [``x_start``,
    ``x_end``] [m], for the magnet centre at ``x_magnet`` [m]: the difference of
    :func:`joint_share` at the two cuts. Source: docs/PAPERS.md §3 (paper §4.3)."""
    a0, b0 = joint_share(tables, x_magnet, x_start)
    a1, b1 = joint_share(tables, x_magnet, x_end)
    return a0 - a1, b0 - b1


@jax.jit
def girder_factors(tables: ForceTables, x_magnet, x_start, girder_length):
    r"""The paper's Fig. 8 factors of one magnet travelling over a girder [``x_start``,
    ``x_start + girder_length``] [m]: returns ``(force_factor, torque_factor)`` [-], the force on
    the girder per unit nominal magnet force and its moment about the girder centre per unit
    nominal force and half girder length (so ±1 for a point load at either end). ``x_magnet``
    [m] is the magnet centre. Source: docs/PAPERS.md §3 (paper Fig. 8, §4.3)."""
    x_m = as_float(x_magnet)
    half = 0.5 * as_float(girder_length)
    phi, mu = part_share(tables, x_m, x_start, as_float(x_start) + 2 * half)
    centre = as_float(x_start) + half
    return phi, (phi * (x_m - centre) + mu) / half
