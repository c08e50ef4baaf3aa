r"""Six-dof rigid GA Urban Maglev vehicle: car body on four corner spring–dampers over a rigid
magnetic frame on eight Halbach force points, LSM guidance, lift and thrust, landing wheels
(GA Urban Maglev §5.3–5.4; docs/PAPERS.md §1b–1d).

Bodies: the one GA vehicle (GA §2, §5.3; :mod:`maglev_jax.vehicles.ga_urban_maglev`)
---------------------------------------------------------------------------------------
Two rigid bodies, each with six dofs:

* the **car body** (sprung), m_c = ``vehicles.ga_urban_maglev.sprung_mass(load)``: GA §5.3's
  6 800 kg car body *with* its 4 840 kg car-body base (and the payload): 11 640 kg full (the
  default, the paper's 16 500 kg six-dof vehicle), 8 140 half full, 4 640 empty
  (``Params.ga_urban_maglev(load)``);
* the **magnetic frame** (unsprung), the 4 860 kg levitation primary, carrying the pads, the LSM
  and the wheels.

Secondary as GA §5.3's NASTRAN model has it: two half-vehicles, each on four corner springs
57 600 N/m and dampers 5 500 N·s/m, i.e. **eight** of each on the whole vehicle. Our single rigid
body has four corners, so each carries two: k_z = 115 200 N/m, c_z = 11 000 N·s/m per corner,
which on 11 640 kg give √(4k_z/m_c)/2π = 1.00 Hz and ζ = 4c_z/(2√(4k_z m_c)) = 0.30 — the
paper's "nominal natural frequency of 1 Hz and 30 % damping to the car body" (with four springs
on 6 800 kg, the earlier ``base="frame"`` reading, 0.93 Hz and 0.28; that reading is gone). For
the lighter loads k_z (and k_y) is levelled ∝ m_c, the dampers kept (as
``vehicles.ga_urban_maglev.secondary``). The paper's articulated joint between the two
half-bodies is not modelled: each body is one rigid 12 m body.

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
irregularity); guidance −``lsm_lateral(z_j)``/2 along y; lift
(``lsm_attraction(lsm, gap_j)`` + ``lsm_lift(z_j)``)/2 upward — the attraction of the LSM's iron
on its arrays, which grows with the upper clearance (GA §2: 20 % of the full vehicle's weight at
rest, 40 % at 25 mm; :class:`~maglev_jax.magnets.halbach.LSMLift`), taken at gap_j, **the mean
of the gaps of the four force points at that end** (front: the front pads' points, rear: the
rear pads'), less its loss with lateral offset (GA eq. 12); thrust
``control.propulsion.lsm_thrust(x_f, v_f, x_des, v_des, a, b)``/2 along x (GA eq. 21, fed
back on the frame's position and speed).

*Secondary (between the bodies), four corners* at (±``secondary_x``, ±``secondary_y``), the car
body's centre of gravity ``carbody_height`` above them and the frame's ``frame_to_secondary``
below: per corner a linear spring–damper in x, y, z on the relative displacement of the two
attachment points, ``k_secondary = (k_x, k_y, k_z)``, ``c_secondary``, with a pre-load m_c g/4
(levelled air springs). GA: two of the paper's springs and dampers per corner (Bodies, above):
k_z = 2 × 57 600 N/m, c_z = 2 × 5 500 N·s/m (full load). Assumed (not in the paper):
k_y = k_z, c_y = c_z (the corner spring–dampers act alike laterally); k_x = 2.5e6 N/m,
c_x = 5 500 N·s/m per corner for the paper's "3 bar linkage" (stiff longitudinal traction links:
the car body surges with the frame).

*Landing wheels (frame), four* at the pad centres: ``guideway.contact.wheel_force`` on the clearance
gap − ``wheel_gap`` (the pad's mean gap; total 1e8 N/m and 1.3e6 N·s/m as in ``eds_takeoff``).
They touch at ``wheel_gap`` = ``halbach.lsm_rest_gap(lsm)`` = 2.94 mm upper clearance, the gap
at which the LSM attraction is GA §2's 20 % "at rest" (not a further assumption). In cruise at
20 m/s they are 20 mm clear and carry nothing (< 1e-70 N).

*Gravity* on both bodies.

Inertias (assumed: the paper gives none): uniform boxes (:func:`box_inertia`), the car body
(sprung mass) 12 × 2.6 × 2.4 m, the frame 12 × 2.6 × 0.6 m — ``I = m(b² + c²)/12``.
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
time delays x_i/V). Measured at 20 m/s (GA preset, full): with motor damping
b = 20 000 N·s/m every mode is damped, max Re λ = −0.297 1/s (the car body yawing on the
secondary over the LSM-guided frame, 1.14 Hz, ζ = 0.041); the whole vehicle's surge on the
LSM (0.84 Hz, labelled ``carbody_x`` by :func:`modes`: the heavier body) has ζ = 0.11; the
frame heave (the primary) is at 8.35 Hz, ζ = 0.088, within 1 % of the ride model's primary
(``heave2dof.Params.ga_urban_maglev("full", speed=20)``: 8.40 Hz undamped), the car-body bounce
at 0.99 Hz, ζ = 0.29. With b = 0 the surge is nearly undamped (ζ = 0.013; 0.0065 at 9 m/s,
Re λ = −0.035 1/s) and is kept stable only by its coupling to the car body's pitch (CG 1.2 m
above the traction links, vertical dampers): with ``carbody_height`` = 0.01 m it grows,
Re λ = +0.0038 1/s at 20 m/s, +0.043 1/s at 9 m/s — the surge–heave Hurwitz instability of
GA §5.2 (studies/ga_six_dof_takeoff.py compares the take-off). Take-off (:func:`run` with
``drives.TakeOff()``, 1 m/s² to 9 m/s) lifts off the wheels at 3.23 s — all four pads' gaps
above the contact by its smoothing length; the wheel force is below 1 N from 3.30 s — (GA: about
2.9 s; the quasi-static lift-off speed, Halbach lift plus LSM attraction at the wheels' 2.94 mm
carrying the weight, is 3.13 m/s, reached late because the LSM "rocks back" at the start).
Without motor damping the surge oscillation it leaves decays at 0.034 1/s at 9 m/s, the
surge mode's Re λ (studies/ga_six_dof_takeoff.py).

Two-dof equivalence: under the same profile on both rails the cabin's vertical acceleration is
the two-dof heave model's (``heave2dof`` with m1 = m_f, m2 = m_c, k1 =
:func:`magnetic_heave_stiffness` (Halbach and LSM), c1 = 0, k2 = 4k_z, c2 = 4c_z) driven by the
mean of the eight point elevations, to 0.2 % per 1/3-octave band (only the weak surge–heave
coupling differs).

GA eq. 21 and the wheel contact are shared with :mod:`~maglev_jax.models.eds_takeoff` through
:mod:`maglev_jax.control.propulsion` and :mod:`maglev_jax.guideway.contact`.
"""

from __future__ import annotations

from .dynamics import OUTPUTS, outputs, vector_field
from .forces import point_positions
from .guideway import Guideway
from .linear import (
    LINEAR_OUTPUTS,
    cruise_poles,
    equilibrium,
    linearize,
    magnetic_heave_stiffness,
    matched_heave,
    modes,
    rail_responses,
    secondary_frequencies,
)
from .params import INPUTS, KIND, PADS, POINTS, STATES, Params, box_inertia
from .run import TAKEOFF_T1, initial_state, rest_on_wheels, run, start_on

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
    "matched_heave",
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
    "TAKEOFF_T1",
]
