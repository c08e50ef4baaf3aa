r"""Six-dof rigid GA Urban Maglev vehicle: car body on four corner spring–dampers over a rigid
magnetic frame on eight Halbach force points, LSM guidance, lift and thrust, landing wheels
(GA Urban Maglev §5.3–5.4; PAPERS.md §1b–1d).

Bodies (our reading of GA §5.3, "6800 kg for the car-body, 4840 kg for the car-body base and
4860 for the levitation primary")
-------------------------------------------------------------------------------------------
Two rigid bodies, each with six dofs:

* the **car body** (sprung), m_c = 6 800 kg, carried by the secondary;
* the **magnetic frame** (unsprung), the 4 860 kg levitation primary *with the 4 840 kg car-body
  base rigidly on it*, m_f = 9 700 kg, carrying the pads, the LSM and the wheels.

Why the base goes with the frame (``Params.ga_urban_maglev(base="frame")``, the default): the
paper says the four corner springs (57 600 N/m, 5 500 N·s/m each) give "a nominal natural frequency
of 1 Hz and 30 % damping to the car body". On 6 800 kg they give √(4k/m)/2π = 0.926 Hz and
ζ = 4c/(2√(4k m)) = 0.278; on 6 800 + 4 840 = 11 640 kg only 0.708 Hz and ζ = 0.212. The
alternative ``base="carbody"`` (m_c = 11 640 kg, m_f = 4 860 kg) is available. The paper's
articulated joint between the two half-bodies is not modelled: each body is one rigid 12 m body.

Axes, state and small-angle kinematics
--------------------------------------
Guideway axes: x forward along the track, y to the left, z up (right-handed). Rotations
(roll φ about x, pitch θ about y — positive nose down —, yaw ψ about z) are small: a body point at
``r`` (body axes, from the body's centre of gravity) is displaced by ``q_t + ρ × r`` with
``ρ = (φ, θ, ψ)`` and moves at ``v + Ω × r``, ``Ω = (φ̇, θ̇, ψ̇)``. Forces are resolved in the
guideway axes (lift vertical, drag/thrust along x, guidance along y); their moment arms rotate
with the body, ``r + ρ × r``, which keeps the first-order "gravity stiffness" of forces acting
away from the centre of gravity (e.g. the car body's weight carried by springs 1.2 m below it:
−m_c g h_c in roll and pitch). The rotational equations are I·Ω̇ = M with the principal
inertias (no gyroscopic terms: second order in the small rates).

State ``y`` (24,): ``STATES`` = frame (x, y, z, roll, pitch, yaw), car body (x, y, z, roll,
pitch, yaw), then their rates in the same order [m, rad, m/s, rad/s]. x is the absolute position
along the track of the body's centre of gravity; z = 0 is the design position: the frame's upper
air clearance is the centred 25 mm over a level guideway, the car body sits on its pre-loaded
(levelled) secondary.

Forces
------
*Halbach EDS (frame).* Each of the four pads (front/rear × left/right, centres at
(±``pad_x``, ±``rail_y``), length ``pad_length`` = 3.6 m) carries two force points at 1/3 and 2/3
of its length (GA §5.3), ``magnet_depth`` below the frame's centre of gravity. Point i has the
upper air clearance

.. math:: \mathrm{gap}_i = g_c + \Delta z_i - r_i(x_f + x_i)

(:mod:`maglev_jax.magnets.halbach`; g_c = 25 mm, Δz_i its vertical displacement, r_i the
elevation of its rail under it) and carries **one eighth** of the whole-vehicle force law,
``lift(halbach, gap_i, v_i)/8`` upward and ``drag(halbach, gap_i, v_i)/8`` rearward (v_i its
speed along x) — the paper's "one eighth of the total forces at each of the points"; since the
law is linear in the footprint A_fp this is the same as ``HalbachParams`` with A_fp/8 at every
point. The EDS gives no lateral force here (the LSM guides). No magnetic damping: the force law
depends on the gap, not on its rate.

*LSM (frame), two points* at (±``pad_x``, 0) in the magnet plane, each half of the vehicle's
LSM: lateral offset z_j = Δy_j − a_j(x) from the guideway centreline (a = its alignment
irregularity); guidance −``lsm_lateral(z_j)``/2 along y; lift (``lsm_share``·M·g +
``lsm_lift(z_j)``)/2 upward — the 40 % of the weight the LSM attraction carries at zero offset
(GA §1; independent of the gap, as in :mod:`~maglev_jax.models.eds_takeoff`; the 20 %-at-rest
variation is not modelled) less its loss with lateral offset (GA eq. 12); thrust
``control.propulsion.lsm_thrust(x_f, v_f, x_des, v_des, a, b)``/2 along x (GA eq. 21, fed
back on the frame's position and speed).

*Secondary (between the bodies), four corners* at (±``secondary_x``, ±``secondary_y``), the car
body's centre of gravity ``carbody_height`` above them and the frame's ``frame_to_secondary``
below: per corner a linear spring–damper in x, y, z on the relative displacement of the two
attachment points, ``k_secondary = (k_x, k_y, k_z)``, ``c_secondary``, with a pre-load m_c g/4
(levelled air springs). GA: k_z = 57 600 N/m, c_z = 5 500 N·s/m. Assumed (not in the paper):
k_y = k_z, c_y = c_z (the corner spring–dampers act alike laterally); k_x = 2.5e6 N/m,
c_x = 5 500 N·s/m per corner for the paper's "3 bar linkage" (stiff longitudinal traction links:
the car body surges with the frame).

*Landing wheels (frame), four* at the pad centres: ``guideway.contact.wheel_force`` on the clearance
gap − ``wheel_gap`` (the pad's mean gap; they touch at 5 mm upper clearance, total 1e8 N/m and
1.3e6 N·s/m as in ``eds_takeoff``). In cruise they are 18 mm clear and carry nothing
(< 1e-70 N).

*Gravity* on both bodies.

Inertias (assumed: the paper gives none): uniform boxes (:func:`box_inertia`), the car body
12 × 2.6 × 2.4 m (passenger compartment), the frame 12 × 2.6 × 0.6 m — ``I = m(b² + c²)/12``.
Geometry (assumed): pads centred under the two 6 m half-bodies (``pad_x`` = 3 m, points at
x = ±2.4, ±3.6 m), rails 1.0 m either side of the centreline, secondary corners at
(±5.0, ±1.1) m, car-body CG 1.2 m above the secondary plane, secondary plane 0.3 m above the
frame's CG, magnet/LSM plane 0.3 m below it; cabin centre at the car body's CG.

Excitation, arguments
---------------------
``args = drives.Args(params, drive, guideway)`` (the model contract, docs/contract.md):
:class:`Params`; the LSM's commanded motion, a :class:`maglev_jax.drives.ConstantSpeed` (cruise)
or :class:`~maglev_jax.drives.TakeOff` (``control.propulsion.commanded_motion``), whose
``start`` is the commanded position of the frame's centre of gravity at t = 0 (in a cruise the
frame lags it by drag/a); a :class:`Guideway` (left/right rail elevation profiles and an
optional alignment profile, looked up by interpolation at each point's position x_f + x_i) or
``None`` for a level, straight guideway. :func:`run` simulates it.
:meth:`Guideway.seen_by_pads` averages the rails over half a pad (each force point stands for half
a pad; the paper's pad-averaging reading, GA eq. 7) and the alignment over a pad length.

Validity and errors
-------------------
Concrete bad input raises ``ValueError`` naming the parameter: non-positive masses, inertias,
stiffnesses, negative dampings (``Params``), a pad layout that does not fit the vehicle
(``pad_x``/``pad_length``/``rail_y``/secondary corners), a negative commanded speed
(the drive), a state whose gaps leave the force law's range [0, 2(h − d_tr)] = [0, 50 mm] or
whose LSM offset exceeds the fits' range (``y``), an infeasible equilibrium (``v``). Inside a
solver (traced values) nothing can be raised: where any gap or LSM offset leaves its range (the
arrays touch the track) the vector field returns NaN, the adaptive step cannot pass, and the solve
ends with a failure code — with ``throw=False`` check ``Trajectory.ok``; the states after the
failure are inf (diffrax), never a silent NaN trajectory.

Linearisation: :func:`linearize` (``jax.jacfwd`` about :func:`equilibrium`) gives an
``lti.StateSpace`` from the eight point elevations and two alignments; :func:`rail_responses`
combines them into the responses to the left rail, right rail and alignment profiles (the points'
time delays x_i/V). Measured at 20 m/s (GA preset): with motor damping b = 20 000 N·s/m every
mode is damped, max Re λ = −0.139 1/s (the whole vehicle yawing on the LSM guidance, 1.21 Hz,
ζ = 0.018: nothing but the secondary's relative motion damps it); the surge mode (0.86 Hz) has
ζ = 0.11. With b = 0 the surge is nearly undamped (ζ = 0.010) and is kept stable only by its
coupling to the car body's pitch (CG 1.2 m above the traction links, vertical dampers): with
``carbody_height`` = 0.01 m it grows, Re λ = +0.004 1/s — the surge–heave Hurwitz instability of
GA §5.2, too slow to see in a take-off ("no growth instabilities are observed", GA §5.4).
Take-off (:func:`run` with ``drives.TakeOff()``, 1 m/s² to 9 m/s) lifts off the wheels at
2.93 s (GA: about 2.9 s).

Two-dof equivalence: under the same profile on both rails the cabin's vertical acceleration is
the two-dof heave model's (``heave2dof`` with m1 = m_f, m2 = m_c, k1 =
:func:`magnetic_heave_stiffness`, c1 = 0, k2 = 4k_z, c2 = 4c_z) driven by the mean of the eight
point elevations, to 0.1 % per 1/3-octave band (only the weak surge–heave coupling differs).

GA eq. 21 and the wheel contact are shared with :mod:`~maglev_jax.models.eds_takeoff` through
:mod:`maglev_jax.control.propulsion` and :mod:`maglev_jax.guideway.contact`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives, lti
from .._checks import (
    as_float,
    check_choice,
    check_finite,
    check_positive,
    check_range,
    is_concrete,
)
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..control.propulsion import lsm_thrust
from ..guideway.contact import wheel_force
from ..guideway.profiles import Profile, hermite_lookup, hermite_tangents
from ..magnets import halbach

__all__ = [
    "Params",
    "KIND",
    "OUTPUTS",
    "Guideway",
    "box_inertia",
    "vector_field",
    "outputs",
    "equilibrium",
    "magnetic_heave_stiffness",
    "secondary_frequencies",
    "linearize",
    "cruise_poles",
    "modes",
    "rail_responses",
    "point_positions",
    "initial_state",
    "start_on",
    "run",
    "rest_on_wheels",
    "STATES",
    "PADS",
    "POINTS",
    "INPUTS",
    "LINEAR_OUTPUTS",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
STATES = (
    tuple(f"frame_{d}" for d in _DOFS)
    + tuple(f"carbody_{d}" for d in _DOFS)
    + tuple(f"frame_{d}_rate" for d in _DOFS)
    + tuple(f"carbody_{d}_rate" for d in _DOFS)
)
#: Pads in order (x sign, y sign): front-left, front-right, rear-left, rear-right.
PADS = ("front_left", "front_right", "rear_left", "rear_right")
_PAD_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
#: Force points: two per pad, ``<pad>_1`` at 1/3 of the pad from its front end, ``<pad>_2`` at 2/3.
POINTS = tuple(f"{pad}_{k}" for pad in PADS for k in (1, 2))
_LEFT = np.array([0, 1, 4, 5])  # the points on the left rail
_RIGHT = np.array([2, 3, 6, 7])
#: Inputs of :func:`linearize`: the elevation under each force point [m], then the alignment at
#: the front and rear LSM points [m].
INPUTS = tuple(f"elevation_{p}" for p in POINTS) + ("alignment_front", "alignment_rear")
_CORNERS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
_BASES = ("frame", "carbody")


def box_inertia(mass, length, width, height):
    r"""Principal inertias (I_xx, I_yy, I_zz) [kg·m²] of a uniform box of ``mass`` [kg] and
    edges ``length`` (x), ``width`` (y), ``height`` (z) [m]: I_xx = m(w² + h²)/12, etc. Source:
    assumed — GA gives no inertias (PAPERS.md §1d); the uniform cuboid is our choice."""
    m, a, b, c = mass, length, width, height
    return np.array([m * (b**2 + c**2), m * (a**2 + c**2), m * (a**2 + b**2)]) / 12.0


class Params(ParamModule):
    r"""Parameters of the six-dof vehicle (GA §5.3–5.4, PAPERS.md §1d; assumed values in the module
    docstring and README design notes "Six-dof bodies"), SI units. Float fields are arrays
    (differentiable); ``point_fractions`` is static structure. Concrete values are validated
    (``ValueError`` naming the field), including the pad layout against the vehicle's size."""

    m_carbody: jax.Array = eqx.field(converter=as_float)
    """Sprung car-body mass [kg] (GA §5.3: 6 800; 11 640 with the base, ``base="carbody"``)."""
    m_frame: jax.Array = eqx.field(converter=as_float)
    """Magnetic frame (levitation primary, GA 4 860 kg) plus what rides rigidly on it [kg]
    (9 700 with the car-body base, the default reading)."""
    I_carbody: jax.Array = eqx.field(converter=as_float)
    """Car-body principal inertias (I_xx, I_yy, I_zz) [kg·m²] (assumed: uniform box)."""
    I_frame: jax.Array = eqx.field(converter=as_float)
    """Frame principal inertias (I_xx, I_yy, I_zz) [kg·m²] (assumed: uniform box)."""
    k_secondary: jax.Array = eqx.field(converter=as_float)
    """Per-corner secondary stiffness (k_x, k_y, k_z) [N/m] (GA k_z = 57 600; k_x, k_y
    assumed)."""
    c_secondary: jax.Array = eqx.field(converter=as_float)
    """Per-corner secondary damping (c_x, c_y, c_z) [N·s/m] (GA c_z = 5 500; c_x, c_y
    assumed)."""
    secondary_x: jax.Array = eqx.field(converter=as_float)
    """Half the longitudinal spacing of the secondary corners [m] (assumed 5.0)."""
    secondary_y: jax.Array = eqx.field(converter=as_float)
    """Half the lateral spacing of the secondary corners [m] (assumed 1.1)."""
    carbody_height: jax.Array = eqx.field(converter=as_float)
    """Height of the car body's CG above the secondary plane [m] (assumed 1.2)."""
    frame_to_secondary: jax.Array = eqx.field(converter=as_float)
    """Height of the secondary plane above the frame's CG [m] (assumed 0.3)."""
    magnet_depth: jax.Array = eqx.field(converter=as_float)
    """Depth of the magnet/LSM/wheel force plane below the frame's CG [m] (assumed 0.3)."""
    pad_x: jax.Array = eqx.field(converter=as_float)
    """Distance of the front and rear pad centres from the vehicle centre [m] (assumed 3.0:
    under the two 6 m half-bodies)."""
    pad_length: jax.Array = eqx.field(converter=as_float)
    """Pad length L_p [m] (GA: nine 0.4 m wavelengths, 3.6)."""
    rail_y: jax.Array = eqx.field(converter=as_float)
    """Lateral distance of the pads (levitation rails) from the centreline [m] (assumed 1.0)."""
    length: jax.Array = eqx.field(converter=as_float)
    """Vehicle length [m] (GA: 12)."""
    width: jax.Array = eqx.field(converter=as_float)
    """Vehicle width [m] (GA: 2.6)."""
    lsm_share: jax.Array = eqx.field(converter=as_float)
    """Share of the weight carried by the LSM attraction at zero lateral offset [-] (GA: 0.4)."""
    thrust_a: jax.Array = eqx.field(converter=as_float)
    """LSM position gain a of GA eq. 21 [N/m] (0.5e6)."""
    thrust_b: jax.Array = eqx.field(converter=as_float)
    """LSM motor damping b of GA eq. 21 [N·s/m] (GA: 0 or 20 000; preset 20 000)."""
    wheel_gap: jax.Array = eqx.field(converter=as_float)
    """Upper air clearance at which the landing wheels touch [m] (5 mm, as ``eds_takeoff``)."""
    k_wheel: jax.Array = eqx.field(converter=as_float)
    """Contact stiffness per wheel [N/m] (four wheels; 1e8/4 as ``eds_takeoff``)."""
    c_wheel: jax.Array = eqx.field(converter=as_float)
    """Contact damping per wheel [N·s/m] (1.3e6/4 as ``eds_takeoff``)."""
    wheel_width: jax.Array = eqx.field(converter=as_float)
    """Smoothing length of the wheel contact [m] (1e-4)."""
    cabin_point: jax.Array = eqx.field(converter=as_float)
    """Cabin centre in car-body axes from its CG [m] (default: the CG)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """g [m/s²]."""
    halbach: halbach.HalbachParams
    """Nested structure: the Halbach force law, whole-vehicle footprint (PAPERS.md §1b; units on
    its fields); each point takes 1/8."""
    point_fractions: tuple[float, float] = eqx.field(static=True, default=(1 / 3, 2 / 3))
    """Positions of the two force points along each pad, from its front end, as fractions of the
    pad length [-] (GA: 1/3, 2/3). Static structure."""

    def __check_init__(self):
        for name in ("m_carbody", "m_frame", "gravity", "k_wheel", "wheel_width", "thrust_a"):
            check_positive(name, getattr(self, name))
        for name, unit in (("I_carbody", "kg m^2"), ("I_frame", "kg m^2"),
                           ("k_secondary", "N/m")):  # fmt: skip
            _check_vector3(name, getattr(self, name))
            check_positive(name, getattr(self, name), unit=unit)
        _check_vector3("c_secondary", self.c_secondary)
        _check_vector3("cabin_point", self.cabin_point)
        check_positive("c_secondary", self.c_secondary, allow_zero=True, unit="N s/m")
        check_finite("cabin_point", self.cabin_point)
        for name in ("c_wheel", "thrust_b"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("secondary_x", "secondary_y", "carbody_height", "pad_x", "pad_length",
                     "rail_y", "length", "width"):  # fmt: skip
            check_positive(name, getattr(self, name), unit="m")
        for name in ("frame_to_secondary", "magnet_depth"):
            check_finite(name, getattr(self, name))
        check_range("lsm_share", self.lsm_share, 0.0, 0.99)
        fr = self.point_fractions
        if len(fr) != 2 or not all(0.0 < float(f) < 1.0 for f in fr) or not fr[0] < fr[1]:
            raise ValueError(
                f"point_fractions must be two increasing fractions of the pad length in (0, 1); "
                f"got {fr!r}"
            )
        if is_concrete(self.wheel_gap):
            check_range("wheel_gap", self.wheel_gap, 1e-4, float(self.halbach.gap_max), unit="m")
        self._check_layout()

    def _check_layout(self):
        names = ("pad_x", "pad_length", "rail_y", "length", "width", "secondary_x",
                 "secondary_y")  # fmt: skip
        if not is_concrete(tuple(getattr(self, n) for n in names)):
            return
        v = {n: float(np.asarray(getattr(self, n))) for n in names}
        half_l, half_w = v["length"] / 2, v["width"] / 2
        if v["pad_x"] + v["pad_length"] / 2 > half_l * (1 + 1e-12):
            raise ValueError(
                f"pad_x + pad_length/2 = {v['pad_x'] + v['pad_length'] / 2!r} m must not exceed "
                f"length/2 = {half_l!r} m: the pads (centres at ±pad_x = ±{v['pad_x']!r} m, "
                f"{v['pad_length']!r} m long) do not fit the vehicle length"
            )
        if v["pad_x"] < v["pad_length"] / 2 * (1 - 1e-12):
            raise ValueError(
                f"pad_x = {v['pad_x']!r} m must be >= pad_length/2 = {v['pad_length'] / 2!r} m: "
                "the front and rear pads would overlap"
            )
        for name, limit, what in (
            ("rail_y", half_w, "width/2"),
            ("secondary_x", half_l, "length/2"),
            ("secondary_y", half_w, "width/2"),
        ):
            if v[name] > limit * (1 + 1e-12):
                raise ValueError(
                    f"{name} = {v[name]!r} m must not exceed {what} = {limit!r} m (it must lie "
                    "within the vehicle)"
                )

    @classmethod
    def ga_urban_maglev(cls, base: str = "frame", **overrides) -> Params:
        r"""The GA Urban Maglev six-dof vehicle (module docstring), 16 500 kg (full).

        ``base="frame"`` (default): the 4 840 kg car-body base rides rigidly on the 4 860 kg
        levitation primary (m_f = 9 700 kg) under the 6 800 kg car body — the reading that gives
        the paper's "1 Hz and 30 % damping to the car body" (0.93 Hz, ζ = 0.28).
        ``base="carbody"``: sprung 11 640 kg, unsprung 4 860 kg (0.71 Hz, ζ = 0.21).
        Keyword overrides replace fields (e.g. ``thrust_b=0.0``)."""
        check_choice("base", base, _BASES)
        m_c, m_f = (6800.0, 4840.0 + 4860.0) if base == "frame" else (6800.0 + 4840.0, 4860.0)
        values = dict(
            m_carbody=m_c, m_frame=m_f,
            I_carbody=box_inertia(m_c, 12.0, 2.6, 2.4), I_frame=box_inertia(m_f, 12.0, 2.6, 0.6),
            k_secondary=(2.5e6, 57600.0, 57600.0), c_secondary=(5500.0, 5500.0, 5500.0),
            secondary_x=5.0, secondary_y=1.1, carbody_height=1.2, frame_to_secondary=0.3,
            magnet_depth=0.3, pad_x=3.0, pad_length=3.6, rail_y=1.0, length=12.0, width=2.6,
            lsm_share=0.4, thrust_a=0.5e6, thrust_b=20000.0,
            wheel_gap=5e-3, k_wheel=1e8 / 4, c_wheel=1.3e6 / 4, wheel_width=1e-4,
            cabin_point=(0.0, 0.0, 0.0), gravity=STANDARD_GRAVITY,
            halbach=halbach.HalbachParams.ga_urban_maglev(),
        )  # fmt: skip
        return cls(**{**values, **overrides})

    @property
    def mass(self) -> jax.Array:
        """Total mass m_c + m_f [kg]."""
        return self.m_carbody + self.m_frame


def _check_vector3(name, x):
    if jnp.shape(x) != (3,):
        raise ValueError(
            f"{name} must be a 3-vector (x, y, z components); got shape {jnp.shape(x)}"
        )


# --------------------------------------------------------------------------------------------
# Excitation: guideway
# --------------------------------------------------------------------------------------------


class Guideway(eqx.Module):
    r"""Guideway irregularities under the vehicle: ``left`` and ``right`` rail elevation
    :class:`~maglev_jax.guideway.profiles.Profile`\ s [m] (independent rails; pass the same
    profile twice for symmetric excitation) and an optional ``alignment`` profile [m] (lateral
    offset of the guideway/LSM centreline, positive to the left: its ``alignment`` component if
    it has one, else its samples), looked up at absolute x [m].

    The lookup is the profiles' own C¹ cubic Hermite interpolant (``Profile.value``), with the
    node tangents computed once here instead of at every evaluation of the vector field (they
    are O(n) per call otherwise, which dominated the cost of a solve). Outside a profile's range
    the value is held (clipped), as ``Profile.value`` does under ``jit``.
    """

    left: Profile
    """Nested structure: the left rail's elevation :class:`Profile` [m]."""
    right: Profile
    """Nested structure: the right rail's elevation :class:`Profile` [m]."""
    alignment: Profile | None
    """Nested structure: the alignment :class:`Profile` [m] (positive to the left), or ``None``."""
    samples: tuple
    """Cached (left, right, lateral) sample arrays [m] (lateral ``None`` without alignment)."""
    tangents: tuple
    """Cached Hermite node tangents of ``samples`` [m] (:func:`hermite_tangents`)."""

    def __init__(self, left, right, alignment=None):
        for name, prof in (("left", left), ("right", right)):
            if not isinstance(prof, Profile):
                raise TypeError(f"{name} must be a guideway.profiles.Profile")
        if alignment is not None and not isinstance(alignment, Profile):
            raise TypeError("alignment must be None or a guideway.profiles.Profile")
        self.left, self.right, self.alignment = left, right, alignment
        lateral = None
        if alignment is not None:
            lateral = alignment.elevation if alignment.alignment is None else alignment.alignment
        self.samples = (left.elevation, right.elevation, lateral)
        self.tangents = tuple(None if y is None else hermite_tangents(y) for y in self.samples)

    @classmethod
    def seen_by_pads(cls, params: Params, left, right, alignment=None) -> Guideway:
        r"""The profiles as the force points see them: each rail's elevation moving-averaged over
        half a pad (``pad_length/2``: each of a pad's two points stands for half of it; the
        pad-averaging of GA eq. 7 at the points' resolution) and the alignment over a whole pad
        (each LSM point stands for a pad-length of the LSM array). ``Profile.averaged`` is exact
        for the interpolant; the valid range shrinks by half the window at each end."""
        lp = float(np.asarray(params.pad_length))
        return cls(
            left.averaged(lp / 2),
            right.averaged(lp / 2),
            None if alignment is None else alignment.averaged(lp),
        )

    def span(self):
        """The x range [m] on which every profile is defined."""
        profs = [self.left, self.right] + ([self.alignment] if self.alignment is not None else [])
        lo = max(float(np.asarray(p.x0)) for p in profs)
        hi = min(float(np.asarray(p.x0)) + float(np.asarray(p.length)) for p in profs)
        return lo, hi

    def lookup(self, which: str, x, speed):
        """``(value [m], rate [m/s])`` of profile ``which`` (``"left"``, ``"right"``,
        ``"alignment"``) at ``x`` [m] for a point moving at ``speed`` [m/s] along x."""
        i = ("left", "right", "alignment").index(which)
        prof = (self.left, self.right, self.alignment)[i]
        value, slope = hermite_lookup(self.samples[i], self.tangents[i], prof.x0, prof.dx, x)
        return value, speed * slope


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


# sign patterns of the points (numpy constants: the geometry is a few broadcast operations)
_MAG_SX = np.repeat(_PAD_SIGNS[:, 0], 2)
_MAG_SY = np.repeat(_PAD_SIGNS[:, 1], 2)
_MAG_K = np.tile([0, 1], 4)


def point_positions(params: Params) -> dict:
    r"""Body-axes positions [m] from the respective CG: ``magnet`` (8, 3) force points on the
    frame (order ``POINTS``), ``lsm`` (2, 3) front/rear LSM points, ``wheel`` (4, 3) wheels at
    the pad centres (order ``PADS``), ``secondary_frame`` and ``secondary_carbody`` (4, 3)
    corner attachments (corner order as ``PADS``). Source: the force points at 1/3 and 2/3 of
    each pad are GA §5.3's (PAPERS.md §1d); the rest of the layout is assumed (module
    docstring)."""
    p = params
    frac = np.asarray(p.point_fractions)[_MAG_K]
    one8, one4 = np.ones(8), np.ones(4)
    zm = -p.magnet_depth
    magnet = jnp.stack(
        [_MAG_SX * p.pad_x + (0.5 - frac) * p.pad_length, _MAG_SY * p.rail_y, zm * one8], axis=1
    )
    wheel = jnp.stack([_PAD_SIGNS[:, 0] * p.pad_x, _PAD_SIGNS[:, 1] * p.rail_y, zm * one4], axis=1)
    lsm = jnp.stack([np.array([1.0, -1.0]) * p.pad_x, np.zeros(2) * zm, zm * np.ones(2)], axis=1)
    cx, cy = _CORNERS[:, 0] * p.secondary_x, _CORNERS[:, 1] * p.secondary_y
    return {
        "magnet": magnet,
        "lsm": lsm,
        "wheel": wheel,
        "secondary_frame": jnp.stack([cx, cy, p.frame_to_secondary * one4], axis=1),
        "secondary_carbody": jnp.stack([cx, cy, -p.carbody_height * one4], axis=1),
    }


def _disp(q, r):
    """Displacement of body points r (n, 3): q_t + ρ × r (small angles)."""
    return q[:3] + jnp.cross(q[3:6], r)


def _vel(qd, r):
    return qd[:3] + jnp.cross(qd[3:6], r)


def _arms(q, r):
    """Moment arms in guideway axes, r + ρ × r."""
    return r + jnp.cross(q[3:6], r)


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------


def _flat_inputs(dtype):
    z8, z2 = jnp.zeros(8, dtype), jnp.zeros(2, dtype)
    return z8, z8, z2


def _guideway_inputs(t, y, params, guideway):
    """Elevation (8,) and its rate (8,) under the force points, alignment (2,) at the LSM points,
    at the points' positions x_f + x_i (rates from the frame's speed)."""
    if guideway is None:
        return _flat_inputs(y.dtype)
    return _guideway_samples(y[0], y[12], params, guideway)[:3]


def _guideway_samples(xf, vf, params, guideway):
    pts = point_positions(params)
    xm = xf + pts["magnet"][:, 0]
    rl, rl_dot = guideway.lookup("left", xm[_LEFT], vf)
    rr, rr_dot = guideway.lookup("right", xm[_RIGHT], vf)
    r = jnp.zeros(8, rl.dtype).at[_LEFT].set(rl).at[_RIGHT].set(rr)
    r_dot = jnp.zeros(8, rl.dtype).at[_LEFT].set(rl_dot).at[_RIGHT].set(rr_dot)
    if guideway.alignment is None:
        align = align_dot = jnp.zeros(2, rl.dtype)
    else:
        align, align_dot = guideway.lookup("alignment", xf + pts["lsm"][:, 0], vf)
    return r, r_dot, align, align_dot


def _forces(t, y, params, command, inputs):
    """Every force of the model (module docstring) for state y and point inputs."""
    p = params
    r, r_dot, align = inputs
    pts = point_positions(p)
    qf, qc, vf, vc = y[0:6], y[6:12], y[12:18], y[18:24]
    hb = p.halbach
    g_c = hb.centred_gap
    weight = p.mass * p.gravity

    # Halbach EDS at the eight points: 1/8 of the whole-vehicle law each
    rm = pts["magnet"]
    gap = g_c + _disp(qf, rm)[:, 2] - r
    rl = pts["lsm"]
    offset = _disp(qf, rl)[:, 1] - align
    _check_state(p, gap, offset)  # concrete states only: before the force laws' own checks
    v_pts = _vel(vf, rm)[:, 0]
    lift = halbach.lift(hb, gap, v_pts) / 8.0
    drag = halbach.drag(hb, gap, v_pts) / 8.0
    f_mag = jnp.stack([-drag, jnp.zeros_like(lift), lift], axis=1)

    # LSM: guidance, lift (share of the weight + offset loss), thrust; half at each point
    x_des, v_des = command(t)
    thrust = lsm_thrust(qf[0], vf[0], x_des, v_des, p.thrust_a, p.thrust_b)
    guidance = -halbach.lsm_lateral(offset) / 2.0
    lsm_up = (p.lsm_share * weight + halbach.lsm_lift(offset)) / 2.0
    f_lsm = jnp.stack([jnp.full_like(guidance, thrust / 2.0), guidance, lsm_up], axis=1)

    # secondary: per corner spring-damper on the relative displacement, pre-loaded by m_c g/4
    rsf, rsc = pts["secondary_frame"], pts["secondary_carbody"]
    rel = _disp(qc, rsc) - _disp(qf, rsf)
    rel_v = _vel(vc, rsc) - _vel(vf, rsf)
    preload = jnp.stack([0.0, 0.0, 1.0]) * (p.m_carbody * p.gravity / 4.0)
    f_sec = preload - p.k_secondary * rel - p.c_secondary * rel_v  # on the car body

    # wheels at the pad centres: the pad's mean gap and its rate
    rw = pts["wheel"]
    pad_gap = 0.5 * (gap[0::2] + gap[1::2])
    pad_rate = _vel(vf, rw)[:, 2] - 0.5 * (r_dot[0::2] + r_dot[1::2])
    f_wz = wheel_force(pad_gap - p.wheel_gap, pad_rate, p.k_wheel, p.c_wheel, p.wheel_width)
    f_wheel = jnp.stack([jnp.zeros_like(f_wz), jnp.zeros_like(f_wz), f_wz], axis=1)

    return {
        "gap": gap,
        "lift": lift,
        "drag": drag,
        "lsm_offset": offset,
        "thrust": thrust,
        "guidance": guidance,
        "lsm_lift": lsm_up,
        "wheel": f_wz,
        "secondary": f_sec,
        "x_des": x_des,
        "_frame": (
            jnp.concatenate([f_mag, f_lsm, -f_sec, f_wheel]),
            jnp.concatenate([rm, rl, rsf, rw]),
        ),
        "_carbody": (f_sec, rsc),
    }


def _accelerations(t, y, params, command, inputs):
    p = params
    f = _forces(t, y, p, command, inputs)
    ez = jnp.stack([0.0, 0.0, 1.0])
    out = []
    for (forces, arms), q, m, inertia in (
        (f["_frame"], y[0:6], p.m_frame, p.I_frame),
        (f["_carbody"], y[6:12], p.m_carbody, p.I_carbody),
    ):
        lin = (jnp.sum(forces, axis=0) - m * p.gravity * ez) / m
        ang = jnp.sum(jnp.cross(_arms(q, arms), forces), axis=0) / inertia
        out.append(jnp.concatenate([lin, ang]))
    return jnp.concatenate(out), f


def _valid(params, f):
    gap, off = f["gap"], f["lsm_offset"]
    gap_ok = jnp.all((gap >= 0) & (gap <= params.halbach.gap_max))
    return gap_ok & jnp.all(jnp.abs(off) <= halbach.LSM_Z_MAX)


def _check_state(params, gap, offset):
    """ValueError naming ``y`` for a concrete state outside the force laws' ranges."""
    if not is_concrete((gap, offset, params.halbach.gap_max)):
        return
    gap = np.asarray(gap)
    gmax = float(np.asarray(params.halbach.gap_max))
    bad = np.flatnonzero(~np.isfinite(gap) | (gap < 0) | (gap > gmax))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"y: the gap (upper air clearance) at force point {POINTS[i]} is {gap[i]!r} m, outside "
            f"the Halbach force law's range [0, 2(h - d_tr)] = [0, {gmax!r}] m"
        )
    off = np.asarray(offset)
    bad = np.flatnonzero(~np.isfinite(off) | (np.abs(off) > halbach.LSM_Z_MAX))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"y: the lateral LSM offset at the {('front', 'rear')[i]} LSM point is {off[i]!r} m, "
            f"outside the LSM fits' range |z| <= {halbach.LSM_Z_MAX!r} m"
        )


def _unpack(args):
    return drives.check_args(args, "eds_rigid6dof", Params, excitation=(Guideway, None))


def _check_y(y):
    y = jnp.asarray(y)
    if y.shape != (24,):
        raise ValueError(f"y must be the 24-state vector of STATES; got shape {y.shape}")
    return y


def _rhs(t, y, params, command, inputs):
    acc, f = _accelerations(t, y, params, command, inputs)
    return jnp.concatenate([y[12:24], acc]), f


def vector_field(t, y, args):
    r"""dy/dt for diffrax at time t [s]; ``y`` = ``STATES`` (24,) [m, rad, m/s, rad/s],
    ``args = drives.Args(params, drive, guideway)`` (a 3-tuple is converted; else
    ``TypeError``; module docstring). Returns NaN where a gap or LSM offset leaves its force
    law's range (the solve then fails: check ``Trajectory.ok``); for a concrete ``y`` that
    raises ``ValueError`` naming ``y`` instead."""
    params, command, guideway = _unpack(args)
    y = _check_y(y)
    inputs = _guideway_inputs(t, y, params, guideway)
    dy, f = _rhs(t, y, params, command, inputs)
    return jnp.where(_valid(params, f), dy, jnp.nan)


#: Keys of :func:`outputs`.
OUTPUTS = (
    "cabin_vert_acc", "cabin_lat_acc", "cabin_lat_acc_inertial", "cabin_long_acc",
    "carbody_heave", "carbody_pitch", "carbody_roll", "carbody_sway", "carbody_yaw",
    "frame_heave", "frame_pitch", "frame_roll", "frame_sway", "frame_yaw",
    "speed", "surge_error", "gap", "lsm_offset", "lift", "drag", "thrust", "wheel",
)  # fmt: skip


def _outputs_from(t, y, params, command, inputs):
    acc, f = _accelerations(t, y, params, command, inputs)
    a_c, alpha = acc[6:9], acc[9:12]
    r = params.cabin_point
    a_cab = a_c + jnp.cross(alpha, r)
    roll = y[9]
    return {
        "cabin_vert_acc": a_cab[2],
        # a floor accelerometer's lateral reading: the kinematic acceleration plus the tilt of
        # gravity into the rolled car body's y axis (first order: + g φ)
        "cabin_lat_acc": a_cab[1] + params.gravity * roll,
        "cabin_lat_acc_inertial": a_cab[1],
        "cabin_long_acc": a_cab[0],
        "carbody_heave": y[8],
        "carbody_pitch": y[10],
        "carbody_roll": roll,
        "carbody_sway": y[7],
        "carbody_yaw": y[11],
        "frame_heave": y[2],
        "frame_pitch": y[4],
        "frame_roll": y[3],
        "frame_sway": y[1],
        "frame_yaw": y[5],
        "speed": y[12],
        "surge_error": f["x_des"] - y[0],
        "gap": f["gap"],
        "lsm_offset": f["lsm_offset"],
        "lift": jnp.sum(f["lift"]),
        "drag": jnp.sum(f["drag"]),
        "thrust": f["thrust"],
        "wheel": jnp.sum(f["wheel"]),
    }


def outputs(t, y, args) -> dict:
    r"""Named outputs at time t for :func:`maglev_jax.simulate.simulate`.

    - at ``params.cabin_point`` [m/s²]: ``cabin_vert_acc``, ``cabin_lat_acc`` (a floor
      accelerometer's reading, including g·φ), ``cabin_lat_acc_inertial``, ``cabin_long_acc``;
    - car body: ``carbody_heave``, ``carbody_sway`` [m], ``carbody_roll``, ``carbody_pitch``,
      ``carbody_yaw`` [rad]; the same for the frame (``frame_*``);
    - ``speed`` [m/s], ``surge_error`` x_des − x_f [m];
    - ``gap`` (8,) [m] in ``POINTS`` order, ``lsm_offset`` (2,) [m];
    - totals [N]: ``lift`` (Halbach), ``drag``, ``thrust``, ``wheel``.

    ``args`` as :func:`vector_field`. Source: the force laws of the module docstring (GA
    eqs. 9–12, 21; PAPERS.md §1b–1d).
    """
    params, command, guideway = _unpack(args)
    y = _check_y(y)
    inputs = _guideway_inputs(t, y, params, guideway)
    return _outputs_from(t, y, params, command, inputs)


# --------------------------------------------------------------------------------------------
# Equilibrium, stiffness, natural frequencies, linearisation
# --------------------------------------------------------------------------------------------


def _check_speed(v):
    if not is_concrete(v):
        return
    vv = np.asarray(v, dtype=float)
    if vv.ndim != 0 or not np.isfinite(vv) or not vv > 0:
        raise ValueError(f"v must be a finite scalar > 0 m/s (forward cruise speed); got {vv!r}")


@jax.jit
def _equilibrium_kernel(params, v, x_start):
    p = params
    load = (1.0 - p.lsm_share) * p.mass * p.gravity
    gap = halbach.equilibrium_gap(p.halbach, v, load)  # traced: out of range when infeasible
    z = gap - p.halbach.centred_gap
    lag = halbach.drag(p.halbach, gap, v) / p.thrust_a  # thrust a·lag balances the drag
    y = jnp.zeros(24, dtype=jnp.result_type(float))
    y = y.at[0].set(x_start - lag).at[6].set(x_start - lag)
    y = y.at[2].set(z).at[8].set(z)
    k_m = -jax.grad(lambda g: halbach.lift(p.halbach, g, v))(gap)
    return y.at[12].set(v).at[18].set(v), k_m


def _closed_form_equilibrium(params, v, x_start=0.0):
    """(state, magnetic heave stiffness) of the cruise at v; ValueError naming ``v`` where the
    arrays cannot carry the load at any valid gap (concrete values)."""
    y, k_m = _equilibrium_kernel(params, as_float(v), as_float(x_start))
    if is_concrete((y, params.halbach.gap_max)):
        gap = float(np.asarray(params.halbach.centred_gap + y[2]))
        gmax = float(np.asarray(params.halbach.gap_max))
        if not 0.0 <= gap <= gmax:
            load = float(np.asarray((1.0 - params.lsm_share) * params.mass * params.gravity))
            hi = float(np.asarray(halbach.lift(params.halbach, 0.0, v)))
            raise ValueError(
                f"v = {float(np.asarray(v))!r} m/s: no levitated equilibrium, the Halbach arrays "
                f"cannot carry (1 - lsm_share)·M·g = {load:.6g} N at any gap in [0, {gmax!r}] m "
                f"(at most {hi:.6g} N at this speed)"
            )
    return y, k_m


def equilibrium(params: Params, v, x_start=0.0) -> jax.Array:
    r"""The levitated steady cruise at ``v`` [m/s] over a level guideway: the state at t = 0 for
    the drive ``drives.ConstantSpeed(v, start=x_start)``.

    Closed form (the layout is symmetric): all eight points at the gap where the Halbach lift
    carries (1 − lsm_share)·M·g (``halbach.equilibrium_gap``; the LSM carries the rest), both
    bodies at that heave (the secondary's pre-load carries the car body), no rotation, both
    bodies lagging x_start by drag/a (the thrust's position error balances the drag). This is
    exact for every parameter set of the model (the layout is symmetric fore–aft and left–right,
    thrust and drag act in the same plane): the accelerations vanish to rounding (tested).
    ``ValueError`` naming ``v`` for v ≤ 0 or where no gap in [0, 50 mm] carries the load.
    Source: GA eqs. 9–10 solved for the gap (PAPERS.md §1b) and GA eq. 21's thrust.
    """
    _check_speed(v)
    return _closed_form_equilibrium(params, v, x_start)[0]


def magnetic_heave_stiffness(params: Params, v) -> jax.Array:
    r"""Linearised magnetic heave stiffness of the frame at the cruise equilibrium [N/m]:
    k_m = −∂F_lift/∂gap of the whole-vehicle Halbach law at the equilibrium gap (the LSM lift
    does not depend on the gap; the wheels are clear). The six-dof model's frame heave stiffness
    is exactly this sum over the eight points; it is the k1 of the matched two-dof model.
    Source: the gap derivative of GA eqs. 9–10 (PAPERS.md §1b), by JAX autodiff."""
    _check_speed(v)
    return _closed_form_equilibrium(params, v)[1]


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

    The elevation *rates* enter only the wheel damper, which is 18 mm clear in cruise (its
    gradient < 1e-70): they are left out. The surge position is absolute (x_des = V t): the
    linear model describes deviations from the steady cruise. Source: first-order Taylor
    (Jacobian) expansion of the model of PAPERS.md §1d (module docstring).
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
    point inputs (GA eq. 1's transfer-function approach, PAPERS.md §1a).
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


# --------------------------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------------------------


def _extent(params):
    """Rearmost and foremost x of the force and LSM points from the frame's CG [m] (numpy, so
    that it stays concrete under an outer jit; ``None`` for traced parameters)."""
    if not is_concrete((params.pad_x, params.pad_length)):
        return None
    xc, lp = float(np.asarray(params.pad_x)), float(np.asarray(params.pad_length))
    reach = max(xc, xc + lp / 2 - params.point_fractions[0] * lp)
    return -reach, reach


def _cruise_state(params: Params, v, guideway, x_start) -> jax.Array:
    """The cruise equilibrium riding the local level of ``guideway`` (:func:`initial_state`)."""
    y = equilibrium(params, v, x_start)
    if guideway is None:
        return y
    r, r_dot, a, a_dot = _guideway_samples(y[0], y[12], params, guideway)
    pts = point_positions(params)
    rm = pts["magnet"]
    plane = jnp.linalg.pinv(jnp.stack([jnp.ones(8), rm[:, 1], -rm[:, 0]], axis=1))
    xl, hm = params.pad_x, params.magnet_depth
    height = params.frame_to_secondary + params.carbody_height

    def rigid(r, a):
        z, roll, pitch = plane @ r
        yaw = (a[0] - a[1]) / (2 * xl)
        sway = 0.5 * (a[0] + a[1]) - roll * hm
        frame = jnp.stack([0.0 * z, sway, z, roll, pitch, yaw])
        carbody = frame + jnp.stack([pitch * height, -roll * height, 0.0 * z, 0.0 * z, 0.0 * z,
                                     0.0 * z])  # fmt: skip
        return jnp.concatenate([frame, carbody])

    return y + jnp.concatenate([rigid(r, a), rigid(r_dot, a_dot)])


def _rests(drive) -> bool:
    """True for a drive that starts from rest (a take-off, or standing)."""
    if isinstance(drive, drives.TakeOff):
        return True
    return is_concrete(drive.speed) and float(drive.speed) == 0.0


def initial_state(params: Params, drive, excitation=None, *, drop=1e-3) -> jax.Array:
    r"""The state at t = 0 for ``drive`` over the guideway ``excitation`` (a :class:`Guideway`
    or ``None``): y (24,) [m, rad, m/s, rad/s].

    - A cruise (``drives.ConstantSpeed`` at V > 0): the cruise :func:`equilibrium` at V riding
      the local level of the guideway at ``drive.start`` [m]: both bodies displaced rigidly (no
      secondary deflection) by the heave, roll and pitch of the least-squares plane through the
      eight point elevations, and by the sway and yaw that centre the two LSM points on the
      alignment; the rates those give at speed V. Starts a rough-guideway run without the
      transient of a vehicle placed level on an uneven guideway (``None``: the level
      equilibrium). Source: assumed — our start-up choice (a least-squares rigid fit).
    - A take-off (``drives.TakeOff``) or standing: :func:`rest_on_wheels` (``drop`` [m]) at
      ``drive.start``.
    """
    _, drive, guideway = _unpack((params, drive, excitation))
    if _rests(drive):
        return rest_on_wheels(params, drop, x=drive.start)
    _check_speed(drive.speed)
    return _cruise_state(params, drive.speed, guideway, drive.start)


def start_on(params: Params, guideway: Guideway) -> float:
    """The first commanded start position [m] (``drive.start``) with every force and LSM point
    on every profile of ``guideway`` (5 cm inside its start): the start of a cruise over the
    whole of a guideway. ``ValueError`` for a traced pad layout."""
    extent = _extent(params)
    if extent is None:
        raise ValueError("start_on: the pad layout (pad_x, pad_length) must be concrete")
    return guideway.span()[0] - extent[0] + 0.05


def _check_cover(params, guideway, x0, v, t1):
    """ValueError naming ``t1`` where the points run off the profiles (concrete values)."""
    extent = _extent(params)
    if extent is None or not is_concrete((x0, v, t1)):
        return
    lo, hi = extent
    g_lo, g_hi = guideway.span()
    x_end = float(x0) + float(v) * float(t1) + hi + 0.05
    if float(x0) + lo < g_lo - 1e-9 or x_end > g_hi:
        raise ValueError(
            f"t1: the force points run over x in [{float(x0) + lo!r}, {x_end!r}] m but "
            f"the guideway profiles cover [{g_lo!r}, {g_hi!r}] m (lengthen the profiles, "
            "or shorten t1)"
        )


def rest_on_wheels(params: Params, drop=1e-3, *, x=0.0) -> jax.Array:
    """At rest, ``drop`` [m] above the wheels' contact, both bodies level at ``x`` [m] along
    the track (GA §5.3: "dropped slightly onto the wheels at time zero"): y (24,) [m, rad, m/s,
    rad/s]."""
    check_positive("drop", drop, allow_zero=True, unit="m")
    z = params.wheel_gap - params.halbach.centred_gap + drop
    y = jnp.zeros(24, dtype=jnp.result_type(float)).at[2].set(z).at[8].set(z)
    return y.at[0].add(x).at[6].add(x)


#: The take-off's natural horizon [s] (GA Fig. 6: lift-off at about 2.9 s, cruise by 9 s).
TAKEOFF_T1 = 8.0


def run(params: Params, drive, excitation=None, *, t1=None, n_save: int = 801, drop=1e-3,
        **simulate_kwargs):  # fmt: skip
    r"""Simulate the six-dof vehicle along ``drive`` over the guideway ``excitation`` (a
    :class:`Guideway` or ``None``: level) from :func:`initial_state` (``simulate`` with
    :func:`vector_field`, :func:`outputs`; GA §5.3–5.4, PAPERS.md §1d).

    - A cruise (``drives.ConstantSpeed`` at V > 0) starts at the equilibrium riding the local
      level of the guideway at ``drive.start`` (:func:`start_on` gives the first start on the
      profiles). ``t1=None``: to the end of the profiles (a ``ValueError`` on a level guideway,
      which has no end). The profiles must cover every point from drive.start to
      drive.start + V·t1 (``ValueError`` naming ``t1`` otherwise, when concrete). Defaults
      rtol = 1e-7, atol = 1e-10, max_steps = 100 000.
    - A take-off (``drives.TakeOff``, e.g. GA's 1 m/s² to 9 m/s) starts at rest on the wheels
      (``drop`` [m] above them); ``t1=None`` is 8 s; max_steps = 200 000.

    ``n_save`` equally spaced saves (or ``saveat=`` times); ``drive.jump_times`` (the
    take-off's kink) go to ``jump_ts``. Keyword arguments go to ``simulate`` (``throw`` as
    there).
    """
    from ..simulate import simulate

    args = _unpack((params, drive, excitation))
    guideway = args.excitation
    rests = _rests(drive)
    if t1 is None:
        if rests:
            t1 = TAKEOFF_T1
        elif guideway is None:
            raise ValueError("t1 must be given for a cruise over a level guideway (no end)")
        else:
            extent = _extent(params)
            t1 = (guideway.span()[1] - extent[1] - 0.05 - drive.start) / drive.speed
    check_positive("t1", t1, unit="s")
    if not rests:
        _check_speed(drive.speed)
        if guideway is not None:
            _check_cover(params, guideway, drive.start, drive.speed, t1)
    kw = dict(rtol=1e-7, atol=1e-10, max_steps=200_000 if rests else 100_000)
    if drive.jump_times:
        kw["jump_ts"] = jnp.atleast_1d(jnp.stack(drive.jump_times))
    kw.update(simulate_kwargs)
    if "saveat" in kw:
        n_save = None
    y0 = initial_state(params, drive, guideway, drop=drop)
    return simulate(vector_field, y0, t1, args=args, n_save=n_save, outputs=outputs, **kw)
