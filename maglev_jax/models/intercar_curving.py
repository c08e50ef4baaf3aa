r"""Two coupled urban EMS cars running through a curve, with an inter-car yaw damper (KIMM
paper; docs/PAPERS.md §4): lateral, yaw, roll, heave and pitch of the car bodies, lateral and yaw
of their eight bogies, the vertical motion of each bogie's two magnet modules levitated by EMS
magnets under their gap controllers (KIMM eqs. 8–14; the EMS switch paper's magnet and
controller, docs/PAPERS.md §5, through :class:`maglev_jax.control.ems.EMSBlock`), air springs
and a damper between the car ends shaped like KIMM Fig. 4.

Frame and kinematics (our linearisation of KIMM eqs. 1–3)
---------------------------------------------------------
The train runs at constant speed V [m/s] along a
:class:`~maglev_jax.guideway.geometry.CompoundAlignment`. Every body b has a reference point
on the centreline at ``s_b(t) = s_b(0) + V t`` [m] (car centre, bogie centre) and is described
*relative to the track frame there* (x along the tangent, y in the canted track plane to the
left, KIMM eq. 2's frame rotated by the heading θ and the cant φ): lateral offset ``y_b`` [m],
yaw ``ψ_b`` relative to the tangent [rad] and the *absolute* yaw rate ``r_b = θ̇ + ψ̇_b``
[rad/s] (so that a curvature step — the 200 m-radius easement of the 60 m curve — only kinks
ψ_b instead of kicking it with a Dirac):

.. math::

    \dot ψ_b = r_b − V κ(s_b), \qquad
    m_b\bigl(\ddot y_b + a_u(s_b)\bigr) = F_{y,b}, \qquad I_{zz,b}\,\dot r_b = M_{z,b},

with the unbalanced acceleration a_u = V²κ cos φ − g sin φ (centrifugal minus the cant's share
of gravity, :meth:`CompoundAlignment.unbalanced_acceleration`). The yaw acceleration the study
reports is the absolute one, ṙ. A point at body coordinate x has the lateral offset from the
centreline *at its own arc position* s_b + x (to first order in the small relative angles)

.. math::

    δ_b(x) = y_b + x ψ_b − e(s_b, x), \qquad
    \dot δ_b(x) = \dot y_b + x r_b − V\bigl(θ(s_b + x) − θ(s_b)\bigr),

e = :meth:`~maglev_jax.guideway.geometry.CompoundAlignment.tangent_offset` (κx²/2 on an arc:
a straight car body over a 60 m curve has its end bogies 0.17 m inside its tangent). The car's
roll φ_c tilts its air-spring plane, ``car_height`` below the CG: δ_c = y_c + xψ_c + hφ_c − e.
The rails are taken as parallel offsets of the centreline (their own radii R ∓ b change e by
b/R ≈ 1.5 % of a millimetre-size quantity: neglected).

Bodies and dofs
---------------
- Two car bodies (KIMM Mc1 ahead, Mc2 behind), each lateral y, yaw ψ, roll φ and — with
  levitation — heave z and pitch θ. Mass and inertias of the EMS switch paper's cabin (Table 2:
  1.8e4 kg, I_xx 3.1e5, I_yy 2.2e5, I_zz 2.2e5 kg·m²) — the same Korean urban vehicle family;
  KIMM gives none. Car centres ``car_pitch`` = 13 m apart (12 m bodies, Table 2 of paper 5 /
  docs/PAPERS.md §5, and a 1 m gangway; assumed).
- Four bogies under each car (centres ±1.5, ±4.5 m: 2.6 m bogies on a 3 m pitch, as
  :mod:`~maglev_jax.models.ems_switch`; assumed), each lateral y and yaw ψ; 2 400 kg, I_zz
  5 000 kg·m² (paper 5's Table 2 parts; assumed as there).
- **Modules and anti-roll beams** (KIMM §2.2): each bogie's left and right modules are linked
  by four anti-roll beams that are stiff laterally and in roll and let the modules move
  vertically/longitudinally against each other. Here the beams are that constraint: the two
  modules share lateral motion and yaw (one rigid bogie body in the lateral plane), neither
  rolls, and each moves vertically on its own — heave z and pitch θ per module, 1 200 kg
  (half a bogie: a side frame and its four magnets) and I_yy = 1 000 kg·m² (Table 2 of paper
  5: the side frame's 7.1e2 plus four magnets' 2.3e1 each and 1.3e2 kg at ±0.65 m). With the
  rails parallel both modules see the same lateral offsets and the same air-spring
  deflections, so the rigid bogie is exact in the lateral plane.
- **Levitation** (``levitation=True``, the default; KIMM eqs. 8–14). Eight magnets per bogie,
  two per module corner (KIMM §2.2): per module a front and a rear *magnet point* at
  ±``magnet_half_spacing`` = 0.65 m (as paper 5's model), 32 points in all, each holding the
  two magnets of its corner, which see the same gap and offset and are lumped exactly as two
  identical magnets on one gap controller. Each point is one
  :class:`~maglev_jax.control.ems.EMSBlock` — the coil's flux linkage (KIMM eq. 11 in flux
  form), the five-state observer fed by the gap sensor and the magnet accelerometer (eqs.
  13–14, our reading) and the voltage law (eq. 12) — with the Table 4 magnet and controller of
  the EMS switch paper (``control.ems``: gains, observer constants and the assumed gain scale
  G = 1 V/mm, τ = 0.14 s). Per point the vertical gap g = z0 + r(s) − (z_m + x_p θ_m) (r the
  rail's elevation irregularity, up positive), the attraction of both magnets
  F_em = 2·:meth:`EMSBlock.force`, and KIMM eqs. 9–10 (:func:`maglev_jax.magnets.ems.split`) at
  the actual gap g and lateral offset Δy give the vertical force F_z (on the module) and the
  lateral force F_y (on the bogie). Each block's bias is set for its share of the weight at rest
  on the level tangent, F_z = (m_module/2 + m_car/16)·g at g = z0, Δy = 0 (so a block's
  ``mass`` is that load over 2·g·(1 + 2z0/(π w_m)), the eq. 10 fringe factor); curving loads
  (cant, roll load transfer, the F_z loss with Δy) are the controller's to carry, without integral
  action (a small static gap offset). Why per module corner, not per bogie: the car's roll moves
  load between the left and right modules, which the anti-roll beams let move vertically, so
  the two sides' loops carry different loads and currents; the front and rear points let the
  modules pitch.
- ``levitation=False`` is the held-gap reduction: every gap at z0, each bogie carrying its
  track-normal load W_b = (m_bogie + m_car/4)·a_n (a_n = g cos φ + V²κ sin φ at the bogie) at
  the current that keeps it there, so the lateral force of a point is
  ``F_y = (W_b/2)·F_lat(1, z0, Δy)/F_z(1, z0, Δy)`` (≈ −W_b·Δy/(π w_m + 2z0) for
  |Δy| ≪ z0), no heave or pitch dofs. It is the limit of stiff gap loops
  (tests/test_models_intercar_curving.py shows the convergence).
- Magnet constants: Table 4 of paper 5 (``EMSMagnetParams.korea_urban``) with the pole width
  w_m = 10 mm that the switch model calibrated against paper 5's measured lateral gaps
  (``POLE_WIDTH``): lateral stiffness 2.9 MN/m per bogie (bogie lateral mode ≈ 5.5 Hz).
- Air springs: four per bogie at (±1.0 m, ±1.0 m) between module and car body (the sliding
  tables let the car body slide longitudinally over the bogie; laterally the springs act),
  lateral 3.0e4 N/m per spring, vertical 6.4e4 N/m and 2.5e3 N·s/m per spring (paper 5's
  Table 3 is missing and KIMM gives none: the switch model's assumed values); the car CG 1.0 m
  above the spring plane. KIMM gives the springs lateral *stiffness* only, so the lateral
  damping ``c_air_y`` is 0 by default; the study shows what an assumed 1.7e3 N·s/m (ζ ≈ 0.15,
  the switch model's value) changes. Roll: the springs' vertical forces at ±air_y (with
  levitation, against the modules' own heave), and the weight's destabilising m_car·g·h·φ.
- **Inter-car (yaw) damper** (KIMM §2.2, Fig. 4): a pair of longitudinal dampers between the
  adjacent car ends (car 1 rear, car 2 front) at ±``damper_y`` = 1.0 m from the centreline.
  Relative yaw Δr = r_1 − r_2 stretches one and shortens the other by v = damper_y·Δr; each
  pulls with the force–velocity curve of a hydraulic damper with a relief valve, the shape of
  KIMM Fig. 4 (its numbers are not in the text): slope c1 (``damper_c``) up to the knee
  velocity v_k (``damper_knee_velocity``), slope c2 (``damper_c_blowoff``) beyond,

  .. math:: F(v) = c_2 v + (c_1 - c_2)\, v_k\, \mathrm{clip}_δ(v / v_k)

  with clip_δ the clip to ±1 rounded over ±δ = ``KNEE_ROUNDING`` (5 %) of the knee (softplus
  blend, smooth for the solver: at the knee it lies ln 2·δ·(c1 − c2)·v_k below the corner,
  3.1 % of the preset's knee force, and within 1e-4 of the two lines beyond ±0.5 v_k), so
  the cars get the yaw moments ∓2·damper_y·F(damper_y·Δr). All three coefficients are
  differentiable; ``damper_c = damper_c_blowoff = 0`` is the train without damper. Preset
  (assumed, the range of railway yaw dampers): c1 = 3e5 N·s/m, a knee at 0.067 m/s (20 kN) and
  c2 = 3e4 N·s/m (a tenth of c1). The coupler (a drawbar, unloaded at constant speed without
  traction) transmits nothing here.

Not modelled (the paper's full multibody model has them): guideway flexibility, friction of the
sliding tables, the damper line's rotation with the cars' relative yaw (0.2 rad on the 60 m
arc: cos 0.98), the frame terms of second order in the small relative offsets (κ·y ≈ 1e-4), the
modules' longitudinal motion, and the bogie's roll (the anti-roll beams).

Excitation: the alignment (a :class:`~maglev_jax.guideway.geometry.CompoundAlignment`) or a
:class:`Track` — the alignment with a seeded irregularity
:class:`~maglev_jax.guideway.profiles.Profile` at arc position s: its ``alignment`` component
shifts both rails laterally (to the left, +y), its ``elevation`` raises them (in the gaps;
ignored by the held-gap reduction).

Lateral gap: the lateral offset Δy between magnet force point and rail, per bogie the point
with the larger |Δy| (signed). Lateral acceleration felt in a car: ``lateral_acc_floor``, what
a car-fixed accelerometer over an end bogie reads (F_y/m + x·ṙ + g·φ, the quasi-static
curving part included; the study weights it with ISO 2631 Wd to remove that part).
Allowable range: ±``GAP_LIMIT`` = 13.5 mm, the EMS switch paper's magnet–rail contact margin
(docs/PAPERS.md §5; KIMM gives no number).

State (a dict pytree, :func:`state_names`): ``car`` (2, 6) = (y, ψ, φ, ẏ, r, φ̇); ``bogie``
(8, 4) = (y, ψ, ẏ, r); with levitation also ``car_vertical`` (2, 4) = (z, θ, ż, θ̇) of the car
bodies, ``module`` (16, 4) = (z, θ, ż, θ̇) of the modules (bogie k's left module is row 2k, its
right 2k + 1; z up, θ nose up, deviations from the rest position on the level tangent) and
``ems`` (16, 2, 6) the blocks' states (``control.ems.BLOCK_STATES``: ψ [Wb], then the
observer's) of each module's front and rear magnet point.

Arguments (the model contract, docs/contract.md): ``args = drives.Args(params, drive,
track)``: ``drive`` a :class:`maglev_jax.drives.ConstantSpeed` at V > 0 whose ``start`` is
the arc position of car 1's centre at t = 0 (the frame equations above take a constant V: a
``TakeOff`` is refused), ``track`` the
:class:`~maglev_jax.guideway.geometry.CompoundAlignment` or a :class:`Track` (the excitation).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives
from .._checks import as_float, check_finite, check_positive, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..control import ems as ems_control
from ..guideway import geometry
from ..guideway.profiles import Profile
from ..magnets import ems
from ..simulate import Trajectory, simulate

__all__ = [
    "Params",
    "Track",
    "KIND",
    "OUTPUTS",
    "N_CARS",
    "N_BOGIES",
    "N_MODULES",
    "MAGNETS_PER_POINT",
    "DAMPER_BOGIES",
    "GAP_LIMIT",
    "VERTICAL_GAP_BAND",
    "POLE_WIDTH",
    "KNEE_ROUNDING",
    "state_names",
    "damper_force",
    "initial_state",
    "vector_field",
    "outputs",
    "jump_times",
    "run",
    "run_time",
    "quasi_static_state",
    "total_mass",
    "ems_block",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
#: Keys of :func:`outputs`.
OUTPUTS = ("car_position", "bogie_position", "yaw_acc", "yaw_rate", "yaw", "roll",
           "bogie_yaw_acc", "lateral_acc", "lateral_acc_floor", "lateral_gap", "magnet_offsets",
           "ems_lateral_force", "damper_rate", "damper_force", "vertical_gap", "current",
           "ems_vertical_force")  # fmt: skip

N_CARS = 2
"""Number of car bodies [-] (KIMM: two coupled cars Mc1, Mc2; docs/PAPERS.md §4)."""
N_BOGIES = 8
"""Number of bogies [-], four per car (KIMM §2.2), numbered front to back (bogie 1 … 8)."""
N_MODULES = 2 * N_BOGIES
"""Number of magnet modules [-], a left and a right one per bogie (KIMM §2.2)."""
MAGNETS_PER_POINT = 2
"""Magnets per magnet point [-]: KIMM's eight per bogie are two per module corner (§2.2)."""
DAMPER_BOGIES = (3, 4)
"""Indices of the bogies next to the inter-car damper [-]: car 1's rear bogie (KIMM's
"bogie 4", Figs. 8 and 11) and car 2's front bogie."""
GAP_LIMIT = 13.5e-3
"""Allowable lateral gap |Δy| [m]: the magnet–rail contact margin of the EMS switch paper
(docs/PAPERS.md §5), taken for the same Korean urban vehicle (KIMM gives no number)."""
VERTICAL_GAP_BAND = 2.0e-3
"""Band of the vertical gap around its 8 mm target [m] within which the gap controller's
linearisation holds (assumed: a quarter of z0; the force law's second-order term is then
below 20 %): the acceptance band of the steady-arc gap (docs/PAPERS.md §4)."""
POLE_WIDTH = 0.010
"""Magnet pole width w_m [m]: the value the EMS switch model calibrated against paper 5's
measured lateral gaps (``ems_switch.CALIBRATED_POLE_WIDTH``; repeated here because a model
never imports another model)."""
KNEE_ROUNDING = 0.05
"""Half-width of the rounded knee of the damper curve, as a fraction of the knee velocity
[-] (assumed: smooth enough for the solver's error control; the corner is cut by
ln 2·δ·(c1 − c2)·v_k, 3.1 % of the preset's knee force)."""

_CAR_OF_BOGIE = np.repeat(np.arange(N_CARS), 4)


class Track(eqx.Module):
    """The curve and its irregularities, the excitation of a run [m, rad] (module docstring;
    Source: KIMM's test curves, docs/PAPERS.md §4, and a seeded spectrum, docs/RIDE.md)."""

    alignment: geometry.CompoundAlignment
    """Nested structure: the curved centreline (tangent, transitions, arc, cant) [m, rad]."""
    irregularity: Profile | None = None
    """Nested structure: the seeded irregularity on the arc position s [m] — its
    ``alignment`` component (if any) shifts the rails to the left, its ``elevation`` raises
    them — or ``None`` (a smooth track) [m]."""


class Params(ParamModule):
    """Vehicle, magnets, levitation control, air springs and inter-car damper of the KIMM
    two-car train (docs/PAPERS.md §4; masses from Table 2 of paper 5, docs/PAPERS.md §5; the
    module docstring and each field give every value's source); SI units. Concrete values are
    validated (``ValueError`` naming the field and the allowed range)."""

    magnet: ems.EMSMagnetParams
    """The EMS magnet (Table 4 of paper 5, w_m = :data:`POLE_WIDTH`) [SI units per field]."""
    controller: ems_control.ControllerParams
    """Nested structure: the gap controller of every magnet point (Table 4 of paper 5;
    ``control.ems``) [SI units per field]."""
    m_car: jax.Array = eqx.field(converter=as_float)
    """Car-body mass [kg] (Table 2 of paper 5: 1.8e4)."""
    Ixx_car: jax.Array = eqx.field(converter=as_float)
    """Car-body roll inertia [kg·m²] (Table 2 of paper 5: 3.1e5)."""
    Iyy_car: jax.Array = eqx.field(converter=as_float)
    """Car-body pitch inertia [kg·m²] (Table 2 of paper 5: 2.2e5)."""
    Izz_car: jax.Array = eqx.field(converter=as_float)
    """Car-body yaw inertia [kg·m²] (Table 2 of paper 5: 2.2e5)."""
    m_bogie: jax.Array = eqx.field(converter=as_float)
    """Bogie mass with its magnets [kg] (assumed 2 400: paper 5's Table 2 parts); each of its
    two modules is half of it."""
    Iyy_module: jax.Array = eqx.field(converter=as_float)
    """Pitch inertia of one module [kg·m²] (1.0e3: Table 2 of paper 5, module docstring)."""
    Izz_bogie: jax.Array = eqx.field(converter=as_float)
    """Bogie yaw inertia [kg·m²] (assumed 5 000: side frames and magnets at ±1.25 m)."""
    bogie_offsets: jax.Array = eqx.field(converter=as_float)
    """Bogie centres from the car centre [m], shape (4,), front first (assumed ±1.5, ±4.5:
    2.6 m bogies on a 3 m pitch under a 12 m body, as the EMS switch model)."""
    car_pitch: jax.Array = eqx.field(converter=as_float)
    """Distance between the two car centres [m] (assumed 13.0: 12 m bodies + 1 m gangway)."""
    car_end: jax.Array = eqx.field(converter=as_float)
    """Distance from a car centre to its end, where the damper is attached [m] (assumed 6.0:
    half the 12 m body of paper 5)."""
    k_air_y: jax.Array = eqx.field(converter=as_float)
    """Air-spring lateral stiffness per spring [N/m] (assumed 3.0e4; 4 springs per bogie)."""
    c_air_y: jax.Array = eqx.field(converter=as_float)
    """Air-spring lateral damping per spring [N·s/m] (0: KIMM gives lateral stiffness only;
    the switch model assumed 1.7e3, ζ ≈ 0.15)."""
    k_air_z: jax.Array = eqx.field(converter=as_float)
    """Air-spring vertical stiffness per spring [N/m] (assumed 6.4e4: bounce ≈ 1.2 Hz)."""
    c_air_z: jax.Array = eqx.field(converter=as_float)
    """Air-spring vertical damping per spring [N·s/m] (assumed 2.5e3)."""
    air_x: jax.Array = eqx.field(converter=as_float)
    """Half longitudinal spacing of a bogie's air springs [m] (assumed 1.0)."""
    air_y: jax.Array = eqx.field(converter=as_float)
    """Half lateral spacing of the air springs [m] (assumed 1.0)."""
    car_height: jax.Array = eqx.field(converter=as_float)
    """Car CG height above the air-spring plane [m] (assumed 1.0)."""
    magnet_half_spacing: jax.Array = eqx.field(converter=as_float)
    """Distance of a module's front/rear magnet points from its centre [m] (assumed 0.65, as
    the EMS switch model)."""
    damper_c: jax.Array = eqx.field(converter=as_float)
    """Inter-car damper slope c1 below the knee, per damper [N·s/m] (assumed 3e5, a stiff
    railway yaw damper; 0 with ``damper_c_blowoff`` 0 = no damper; KIMM Fig. 4's shape)."""
    damper_c_blowoff: jax.Array = eqx.field(converter=as_float)
    """Slope c2 of the damper curve above the knee (relief valve open) [N·s/m], 0 ≤ c2 ≤ c1
    (assumed 3e4, a tenth of c1)."""
    damper_knee_velocity: jax.Array = eqx.field(converter=as_float)
    """Knee velocity v_k of the damper curve [m/s], > 0 (assumed 0.0667: a 20 kN knee force
    at c1 = 3e5 N·s/m)."""
    damper_y: jax.Array = eqx.field(converter=as_float)
    """Lateral offset of each of the two longitudinal dampers from the centreline [m]
    (assumed 1.0)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """Gravitational acceleration g [m/s²] (standard gravity, ``constants.STANDARD_GRAVITY``)."""
    levitation: bool = eqx.field(static=True, default=True)
    """Static structure, no units: the magnet points' gap loops in the model (``True``) or the
    held-gap reduction (``False``; module docstring)."""

    def __check_init__(self):
        positive = ("m_car", "Ixx_car", "Iyy_car", "Izz_car", "m_bogie", "Iyy_module",
                    "Izz_bogie", "car_pitch", "car_end", "k_air_y", "k_air_z", "air_x", "air_y",
                    "magnet_half_spacing", "damper_knee_velocity", "damper_y",
                    "gravity")  # fmt: skip
        for name in positive:
            check_positive(name, getattr(self, name))
        for name in ("c_air_y", "c_air_z", "car_height", "damper_c", "damper_c_blowoff"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if self.bogie_offsets.shape != (4,):
            raise ValueError(
                f"bogie_offsets must have shape (4,) (four bogies per car, KIMM §2.2); got "
                f"{self.bogie_offsets.shape}"
            )
        check_finite("bogie_offsets", self.bogie_offsets)
        if not isinstance(self.levitation, bool):
            raise TypeError(f"levitation must be a bool; got {self.levitation!r}")
        # numpy, not jnp: inside jit a jnp product of two concrete fields is a tracer
        if is_concrete((self.car_end, self.car_pitch)) and 2 * np.asarray(
            self.car_end
        ) > np.asarray(self.car_pitch):
            raise ValueError(
                f"car_end must be at most car_pitch/2 = {float(self.car_pitch) / 2} m (the car "
                f"bodies would overlap); got {float(self.car_end)}"
            )
        if is_concrete((self.damper_c, self.damper_c_blowoff)) and np.asarray(
            self.damper_c_blowoff
        ) > np.asarray(self.damper_c):
            raise ValueError(
                f"damper_c_blowoff must be at most damper_c = {float(self.damper_c)} N·s/m (a "
                f"relief valve lowers the slope); got {float(self.damper_c_blowoff)}"
            )

    @classmethod
    def kimm_urban(cls, damper: bool = True, **overrides) -> Params:
        """The KIMM two-car urban EMS train (module docstring; docs/PAPERS.md §4 and §5) [SI units];
        ``damper=False`` sets ``damper_c = damper_c_blowoff = 0``. Keyword overrides replace
        fields (``levitation=False``: the held-gap reduction)."""
        values = dict(
            magnet=ems.EMSMagnetParams.korea_urban(w_m=POLE_WIDTH),
            controller=ems_control.ControllerParams.korea_urban(),
            m_car=1.8e4, Ixx_car=3.1e5, Iyy_car=2.2e5, Izz_car=2.2e5, m_bogie=2400.0,
            Iyy_module=1.0e3, Izz_bogie=5.0e3, bogie_offsets=(4.5, 1.5, -1.5, -4.5),
            car_pitch=13.0, car_end=6.0, k_air_y=3.0e4, c_air_y=0.0, k_air_z=6.4e4,
            c_air_z=2.5e3, air_x=1.0, air_y=1.0, car_height=1.0, magnet_half_spacing=0.65,
            damper_c=3.0e5 if damper else 0.0, damper_c_blowoff=3.0e4 if damper else 0.0,
            damper_knee_velocity=2.0e4 / 3.0e5, damper_y=1.0, gravity=STANDARD_GRAVITY,
        )  # fmt: skip
        values.update(overrides)
        return cls(**values)

    @property
    def bogie_load(self) -> jax.Array:
        """Weight one bogie's magnets carry on the level tangent [N]: the bogie plus a quarter
        car body (times g)."""
        return (self.m_bogie + self.m_car / 4) * self.gravity

    @property
    def point_load(self) -> jax.Array:
        """Weight one magnet point (two magnets) carries at rest on the level tangent [N]: half a
        module plus a sixteenth of the car body (one air spring's share)."""
        return (self.m_bogie / 4 + self.m_car / 16) * self.gravity


def _args(args) -> drives.Args:
    args = drives.check_args(args, "intercar_curving", Params, drives=(drives.ConstantSpeed,),
                             excitation=(geometry.CompoundAlignment, Track))  # fmt: skip
    check_positive("drive.speed", args.drive.speed, unit="m/s (constant-speed run)")
    if isinstance(args.excitation, geometry.CompoundAlignment):
        args = drives.Args(args.params, args.drive, Track(args.excitation))
    return args


def state_names(params: Params) -> dict:
    """The state's layout ``{leaf: shape}`` (module docstring; shapes in entries [-], the
    leaves' units there); the levitation leaves exist with ``params.levitation`` only. Source:
    our reduction of KIMM's multibody model (docs/PAPERS.md §4)."""
    names = {"car": (N_CARS, 6), "bogie": (N_BOGIES, 4)}
    if params.levitation:
        nb = len(ems_control.BLOCK_STATES)
        names.update(car_vertical=(N_CARS, 4), module=(N_MODULES, 4), ems=(N_MODULES, 2, nb))
    return names


def total_mass(p: Params) -> jax.Array:
    """Mass of the whole train [kg]: two car bodies and eight bogies (the mass the quasi-static
    lateral balance carries; docs/PAPERS.md §4)."""
    return N_CARS * p.m_car + N_BOGIES * p.m_bogie


def _fringe(p: Params, gap, dy):
    """F_z/F_em and F_y/F_em of eqs. 9–10 at the gap and offset [-]."""
    return ems.split(p.magnet, 1.0, gap, dy)


def ems_block(p: Params) -> ems_control.EMSBlock:
    """The :class:`~maglev_jax.control.ems.EMSBlock` of one magnet of a magnet point: the
    magnet, the controller, and the carried mass [kg] whose attraction, times the eq. 10 fringe
    factor and the :data:`MAGNETS_PER_POINT` magnets, carries :attr:`Params.point_load` at z0
    (module docstring; KIMM eqs. 8–14, docs/PAPERS.md §4)."""
    fz0 = _fringe(p, p.magnet.z0, 0.0)[0]
    mass = p.point_load / (MAGNETS_PER_POINT * fz0 * STANDARD_GRAVITY)
    return ems_control.EMSBlock(p.magnet, p.controller, mass)


def damper_force(p: Params, v) -> jax.Array:
    r"""Force of one inter-car damper [N] at the elongation rate ``v`` [m/s] (tension
    positive): the Fig. 4-shaped curve F = c2·v + (c1 − c2)·v_k·clip_δ(v/v_k) of the module
    docstring, slope ``damper_c`` below the knee velocity ``damper_knee_velocity`` and
    ``damper_c_blowoff`` above, the knee rounded over ±:data:`KNEE_ROUNDING`·v_k (Source:
    assumed — a relief-valve damper of the shape of KIMM Fig. 4, docs/PAPERS.md §4)."""
    v = as_float(v)
    vk = p.damper_knee_velocity
    beta = 1.0 / KNEE_ROUNDING
    x = v / vk
    # (softplus(β(x+1)) − softplus(β(x−1)))/β − 1 written so that it is exactly odd and 0 at 0
    clip = x + (jax.nn.softplus(-beta * (x + 1)) - jax.nn.softplus(beta * (x - 1))) / beta
    return p.damper_c_blowoff * v + (p.damper_c - p.damper_c_blowoff) * vk * clip


def _reference_positions(p: Params, drive: drives.ConstantSpeed, t):
    s_car = drive.start + drive.speed * t - p.car_pitch * jnp.arange(N_CARS)
    s_bogie = s_car[_CAR_OF_BOGIE] + jnp.tile(p.bogie_offsets, N_CARS)
    return s_car, s_bogie


def _irregularity(track: Track, s, component: str):
    irr = track.irregularity
    if irr is None or (component == "alignment" and irr.alignment is None):
        return jnp.zeros_like(s)
    return irr.value(s, component)


def _dynamics(t, y, p: Params, track: Track, drive: drives.ConstantSpeed):
    """Derivatives and diagnostics (one pass, shared by vector_field and outputs)."""
    al = track.alignment
    V = drive.speed
    car, bog = y["car"], y["bogie"]
    s_car, s_bog = _reference_positions(p, drive, t)
    ci = jnp.asarray(_CAR_OF_BOGIE)
    # magnet points and air-spring stations (8, 2): front then rear, in bogie coordinates
    x_mag = jnp.stack([p.magnet_half_spacing, -p.magnet_half_spacing])
    x_spr = jnp.stack([p.air_x, -p.air_x])
    x_spr_car = jnp.tile(p.bogie_offsets, N_CARS)[:, None] + x_spr  # in car coordinates
    s_mag = s_bog[:, None] + x_mag
    s_spr = s_bog[:, None] + x_spr
    # heading and its integral at every point in one evaluation each
    pts = jnp.concatenate([s_car, s_bog, s_mag.ravel(), s_spr.ravel()])
    th, big = al.heading(pts), al.heading_integral(pts)
    nc, nb = N_CARS, N_BOGIES
    th_c, th_b = th[:nc], th[nc : nc + nb]
    th_s = th[nc + 3 * nb :].reshape(nb, 2)
    big_c, big_b = big[:nc], big[nc : nc + nb]
    big_m = big[nc + nb : nc + 3 * nb].reshape(nb, 2)
    big_s = big[nc + 3 * nb :].reshape(nb, 2)
    e_mag = big_m - big_b[:, None] - x_mag * th_b[:, None]
    e_spr_b = big_s - big_b[:, None] - x_spr * th_b[:, None]
    e_spr_c = big_s - big_c[ci][:, None] - x_spr_car * th_c[ci][:, None]

    yc, psc, phc, ydc, rc, phdc = (car[:, i] for i in range(6))
    yb, psb, ydb, rb = (bog[:, i] for i in range(4))
    h = p.car_height
    # air springs, lateral: two (left, right) per station, force on the car
    d_car = yc[ci][:, None] + x_spr_car * psc[ci][:, None] + h * phc[ci][:, None] - e_spr_c
    d_bog = yb[:, None] + x_spr * psb[:, None] - e_spr_b
    v_car = (ydc[ci][:, None] + x_spr_car * rc[ci][:, None] + h * phdc[ci][:, None]
             - V * (th_s - th_c[ci][:, None]))  # fmt: skip
    v_bog = ydb[:, None] + x_spr * rb[:, None] - V * (th_s - th_b[:, None])
    F_spr = -2.0 * (p.k_air_y * (d_car - d_bog) + p.c_air_y * (v_car - v_bog))  # (8, 2)
    # magnets: lateral offset from the (irregular) rail
    dy_mag = yb[:, None] + x_mag * psb[:, None] - e_mag - _irregularity(track, s_mag, "alignment")
    # track: curvature, unbalanced and track-normal accelerations at the reference points
    s_ref = jnp.concatenate([s_car, s_bog])
    kap = al.curvature(s_ref)
    a_u = al.unbalanced_acceleration(s_ref, V, p.gravity)
    cant = al.cant(s_ref)
    a_n = p.gravity * jnp.cos(cant) + V**2 * kap * jnp.sin(cant)
    n_spr = 4 * 4  # air springs per car
    sides = jnp.stack([p.air_y, -p.air_y])  # left, right
    deriv, diag = {}, {}
    if p.levitation:
        cv, mod, blk = y["car_vertical"], y["module"], y["ems"]
        block = ems_block(p)
        zc, thc, zdc, thdc = (cv[:, i] for i in range(4))
        zm, thm, zdm, thdm = (mod[:, i] for i in range(4))
        bi = jnp.repeat(jnp.arange(nb), 2)  # bogie of each module
        # magnet points (16, 2): gap at the actual rail elevation, forces of both magnets
        r_pt = _irregularity(track, s_mag, "elevation")[bi]
        gap = p.magnet.z0 + r_pt - (zm[:, None] + x_mag * thm[:, None])
        F_em = MAGNETS_PER_POINT * jax.vmap(jax.vmap(block.force))(blk, gap)
        Fz_pt, Fy_pt = ems.split(p.magnet, F_em, gap, dy_mag[bi])
        F_mag = Fy_pt.reshape(nb, 2, 2).sum(1)  # (8, 2): both sides' lateral force
        # air springs, vertical (16 modules, 2 stations): deviation force on the car, up
        ym = jnp.tile(sides, nb)  # lateral position of each module's springs
        cm = ci[bi]
        xc = x_spr_car[bi]
        dz = (zc[cm][:, None] + xc * thc[cm][:, None] + ym[:, None] * phc[cm][:, None]
              - zm[:, None] - x_spr * thm[:, None])  # fmt: skip
        dzd = (zdc[cm][:, None] + xc * thdc[cm][:, None] + ym[:, None] * phdc[cm][:, None]
               - zdm[:, None] - x_spr * thdm[:, None])  # fmt: skip
        Fs = -(p.k_air_z * dz + p.c_air_z * dzd)  # (16, 2)
        seg_c = lambda v: jax.ops.segment_sum(v, cm, num_segments=nc)  # noqa: E731
        Mx_spr = seg_c(ym * Fs.sum(1))
        zdd_c = seg_c(Fs.sum(1)) / p.m_car - (a_n[:nc] - p.gravity)
        thdd_c = seg_c((xc * Fs).sum(1)) / p.Iyy_car
        preload = p.m_car * p.gravity / n_spr
        m_mod = p.m_bogie / 2
        a_n_mod = a_n[nc:][bi]
        zdd_m = (Fz_pt.sum(1) - (2 * preload + Fs.sum(1))) / m_mod - a_n_mod
        thdd_m = ((x_mag * Fz_pt).sum(1) - (x_spr * (preload + Fs)).sum(1)) / p.Iyy_module
        acc_pt = zdd_m[:, None] + x_mag * thdd_m[:, None]  # the magnet accelerometers, up
        dblk = jax.vmap(jax.vmap(block.rhs))(blk, gap, acc_pt)
        deriv["car_vertical"] = jnp.stack([zdc, thdc, zdd_c, thdd_c], axis=1)
        deriv["module"] = jnp.stack([zdm, thdm, zdd_m, thdd_m], axis=1)
        deriv["ems"] = dblk
        diag.update(gap=gap, current=jax.vmap(jax.vmap(block.current))(blk, gap), Fz=Fz_pt)
    else:
        # each bogie's magnets carry its track-normal load, (m_bogie + m_car/4)·a_n
        w_b = p.bogie_load / p.gravity * a_n[nc:]
        Fz_unit, Fy_unit = _fringe(p, p.magnet.z0, dy_mag)
        F_mag = 0.5 * w_b[:, None] * Fy_unit / Fz_unit  # (8, 2)
        Mx_spr = -n_spr * p.air_y**2 * (p.k_air_z * phc + p.c_air_z * phdc)
        # the held gaps and the current that holds them (both sides alike)
        point = 0.25 * w_b[:, None] + 0.0 * Fz_unit
        i_hold = ems.nominal_current(p.magnet, point / Fz_unit / MAGNETS_PER_POINT, p.magnet.z0)
        gap = jnp.full((N_MODULES, 2), p.magnet.z0) + 0.0 * dy_mag[0, 0]
        diag.update(gap=gap, current=jnp.repeat(i_hold, 2, axis=0), Fz=jnp.repeat(point, 2, axis=0))
    # inter-car damper pair
    dv = p.damper_y * (rc[0] - rc[1])
    F_d = damper_force(p, dv)  # the stretched (right-hand) damper's tension
    M_d = -2.0 * p.damper_y * F_d
    seg = lambda v: jax.ops.segment_sum(v, ci, num_segments=nc)  # noqa: E731
    Fy_car = seg(F_spr.sum(1))
    Mz_car = seg((x_spr_car * F_spr).sum(1)) + jnp.stack([M_d, -M_d])
    Mx_car = h * Fy_car + Mx_spr + p.m_car * p.gravity * h * phc
    Fy_bog = F_mag.sum(1) - F_spr.sum(1)
    Mz_bog = (x_mag * F_mag).sum(1) - (x_spr * F_spr).sum(1)
    ydd_c = Fy_car / p.m_car - a_u[:nc]
    ydd_b = Fy_bog / p.m_bogie - a_u[nc:]
    rd_c, rd_b = Mz_car / p.Izz_car, Mz_bog / p.Izz_bogie
    phdd = Mx_car / p.Ixx_car
    deriv["car"] = jnp.stack([ydc, rc - V * kap[:nc], phdc, ydd_c, rd_c, phdd], axis=1)
    deriv["bogie"] = jnp.stack([ydb, rb - V * kap[nc:], ydd_b, rd_b], axis=1)
    # floor lateral acceleration over the end bogies, as a car-fixed accelerometer reads it
    x_floor = jnp.stack([p.bogie_offsets[0], p.bogie_offsets[-1]])
    a_floor = (Fy_car / p.m_car + p.gravity * phc)[:, None] + x_floor * rd_c[:, None]
    diag.update({
        "s_car": s_car, "s_bogie": s_bog, "yaw_acc": rd_c, "bogie_yaw_acc": rd_b,
        "lateral_acc": Fy_car / p.m_car, "lateral_acc_floor": a_floor, "dy_mag": dy_mag,
        "F_mag": F_mag, "damper_rate": dv, "damper_force": F_d, "a_u": a_u,
    })  # fmt: skip
    return deriv, diag


def vector_field(t, y, args):
    """dy/dt of the two-car curving model (module docstring; KIMM eqs. 1–4 and 8–14,
    docs/PAPERS.md §4); ``args = drives.Args(params, drive, track)`` (a 3-tuple is converted;
    else ``TypeError``); state units [m, rad, m/s, rad/s, Wb]."""
    p, drive, track = _args(args)
    return _dynamics(t, y, p, track, drive)[0]


def outputs(t, y, args) -> dict:
    r"""Named outputs (docs/PAPERS.md §4), per car (2,) unless noted:

    - ``car_position`` [m]: arc position of the car centre; ``bogie_position`` (8,) [m];
    - ``yaw_acc`` [rad/s²]: absolute yaw acceleration ṙ (KIMM Figs. 6, 7, 9, 10);
      ``yaw_rate`` [rad/s]; ``yaw`` (relative to the tangent) [rad]; ``roll`` [rad];
      ``bogie_yaw_acc`` (8,) [rad/s²];
    - ``lateral_acc`` [m/s²]: the car CG's lateral specific force in the track plane (air-spring
      force / m_car; = a_u in a steady arc); ``lateral_acc_floor`` (2, 2) [m/s²]: what a
      car-fixed lateral accelerometer over the front and rear end bogie (x = ±4.5 m) reads,
      F_y/m_car + x·ṙ + g·φ (yaw acceleration's lever and the roll tilt; Source: assumed —
      ride measurements sit over the bogie centres, EN 12299 practice);
    - ``lateral_gap`` (8,) [m]: per bogie the magnet–rail lateral offset with the larger
      magnitude (signed); ``magnet_offsets`` (8, 2) [m] front, rear;
      ``ems_lateral_force`` (8,) [N]: each bogie's EMS restoring force;
    - ``damper_rate`` [m/s], ``damper_force`` [N] (scalars): the stretched damper's elongation
      rate and tension (the other one's are opposite);
    - ``vertical_gap`` (8, 4) [m], ``current`` (8, 4) [A] (one magnet's coil current) and
      ``ems_vertical_force`` (8, 4) [N] (both magnets' F_z) of each bogie's magnet points, in
      the order left front, left rear, right front, right rear (held-gap reduction: z0 and the
      current that carries the load there).

    ``args`` as :func:`vector_field`.
    """
    p, drive, track = _args(args)
    _, d = _dynamics(t, y, p, track, drive)
    dy = d["dy_mag"]
    pick = jnp.argmax(jnp.abs(dy), axis=1)
    per_bogie = lambda a: a.reshape(N_BOGIES, 4)  # noqa: E731
    return {
        "car_position": d["s_car"],
        "bogie_position": d["s_bogie"],
        "yaw_acc": d["yaw_acc"],
        "yaw_rate": y["car"][:, 4],
        "yaw": y["car"][:, 1],
        "roll": y["car"][:, 2],
        "bogie_yaw_acc": d["bogie_yaw_acc"],
        "lateral_acc": d["lateral_acc"],
        "lateral_acc_floor": d["lateral_acc_floor"],
        "lateral_gap": jnp.take_along_axis(dy, pick[:, None], axis=1)[:, 0],
        "magnet_offsets": dy,
        "ems_lateral_force": d["F_mag"].sum(1),
        "damper_rate": d["damper_rate"],
        "damper_force": d["damper_force"],
        "vertical_gap": per_bogie(d["gap"]),
        "current": per_bogie(d["current"]),
        "ems_vertical_force": per_bogie(d["Fz"]),
    }


def initial_state(params: Params, drive, excitation=None) -> dict:
    """Every body centred on the track, aligned with its tangent and turning with it (yaw rate
    V·κ at its reference point) at t = 0, levitated at rest (gap z0, each block at its rest
    state, :meth:`~maglev_jax.control.ems.EMSBlock.equilibrium`); all other rates zero
    [m, rad, m/s, rad/s, Wb]. On a level tangent without irregularity this is the exact
    equilibrium (Source: assumed — the runs start on the entry tangent, docs/PAPERS.md §4).
    ``excitation`` is the track (:func:`vector_field`)."""
    p, drive, track = _args((params, drive, excitation))
    al = track.alignment
    s_car, s_bog = _reference_positions(p, drive, 0.0)
    z = 0.0 * drive.speed
    r_c = drive.speed * al.curvature(s_car)
    r_b = drive.speed * al.curvature(s_bog)
    car = jnp.zeros((N_CARS, 6)).at[:, 4].set(r_c) + z
    bogie = jnp.zeros((N_BOGIES, 4)).at[:, 3].set(r_b) + z
    y0 = {"car": car, "bogie": bogie}
    if p.levitation:
        _, yb = ems_block(p).equilibrium()
        y0["car_vertical"] = jnp.zeros((N_CARS, 4)) + z
        y0["module"] = jnp.zeros((N_MODULES, 4)) + z
        y0["ems"] = jnp.broadcast_to(yb, (N_MODULES, 2, yb.shape[0])) + z
    return y0


def jump_times(p: Params, drive, al: geometry.CompoundAlignment) -> jax.Array:
    """Times [s] at which a body's reference point crosses an element boundary of the
    alignment (where a_u and κ at that body step or kink), shape (10·(n + 1),): the
    ``jump_ts`` for the step-size controller (diffrax ``ClipStepSizeController``)."""
    if isinstance(al, Track):
        al = al.alignment
    s_car, s_bog = _reference_positions(p, drive, 0.0)
    s0 = jnp.concatenate([s_car, s_bog])
    return ((al.key_points()[None, :] - s0[:, None]) / drive.speed).ravel()


def run_time(p: Params, drive, al: geometry.CompoundAlignment, tail=20.0) -> jax.Array:
    """Duration [s] of a run that ends when car 2's centre is ``tail`` [m] past the alignment's
    last element boundary (Source: assumed — long enough for the exit transients to decay)."""
    if isinstance(al, Track):
        al = al.alignment
    return (al.length + tail - drive.start + p.car_pitch) / drive.speed


def _check_coverage(p: Params, drive, track: Track, t1) -> None:
    """``ValueError`` unless the irregularity profile covers every magnet point over [0, t1]
    (concrete values only: traced ones are clipped by ``Profile.value``, docs/errors.md)."""
    irr = track.irregularity
    if irr is None or not is_concrete((irr.x0, irr.dx, drive.start, drive.speed, t1, p.car_pitch)):
        return
    reach = float(np.max(np.abs(np.asarray(p.bogie_offsets)))) + float(p.magnet_half_spacing)
    lo = float(drive.start) - float(p.car_pitch) - reach
    hi = float(drive.start) + float(drive.speed) * float(t1) + reach
    x0, end = float(irr.x0), float(irr.x0) + float(irr.length)
    if lo < x0 or hi > end:
        raise ValueError(
            f"excitation.irregularity must cover the magnets' arc positions over the run, "
            f"[{lo:.2f}, {hi:.2f}] m; it covers [{x0:.2f}, {end:.2f}] m"
        )


def run(
    params: Params,
    drive,
    excitation=None,
    *,
    t1=None,
    n_save: int = 1001,
    tail=20.0,
    rtol=1e-7,
    atol=1e-9,
    max_steps: int = 100_000,
    throw: bool = True,
    adjoint=None,
    **simulate_kwargs,
) -> Trajectory:
    r"""A constant-speed run along ``drive`` (a ``drives.ConstantSpeed`` at V > 0; car 1's
    centre at ``drive.start`` [m] at t = 0, e.g. 0, the start of the entry tangent) through the
    track ``excitation`` (an alignment or a :class:`Track`), from :func:`initial_state` (at rest
    on the track) to ``t1`` [s] (``None``: until car 2's centre is ``tail`` [m] past the curve,
    :func:`run_time`); ``n_save`` equally spaced saves with :func:`outputs`. Tsit5 with the PID
    controller and :func:`jump_times` plus ``drive.jump_times`` as ``jump_ts`` (diffrax; KIMM
    curving runs, docs/PAPERS.md §4). Traceable in ``p``, the track and the speed (``vmap``
    over curves, seeds, damper settings, speeds; ``grad`` through the solve with the default
    reverse-mode adjoint, ``jacfwd`` with ``adjoint=diffrax.ForwardMode()``). Further keyword
    arguments go to :func:`maglev_jax.simulate.simulate`. The speed must be > 0 and a
    :class:`Track`'s irregularity must cover the magnets' arc positions over the run
    (``ValueError``, for concrete values)."""
    p = params
    args = _args((p, drive, excitation))
    track = args.excitation
    t1 = run_time(p, drive, track, tail) if t1 is None else t1
    _check_coverage(p, drive, track, t1)
    jumps = jump_times(p, drive, track)
    if drive.jump_times:
        jumps = jnp.concatenate([jumps, jnp.asarray(drive.jump_times, jumps.dtype)])
    return simulate(
        vector_field,
        initial_state(p, drive, track),
        t1,
        args=args,
        n_save=n_save,
        outputs=outputs,
        rtol=rtol,
        atol=atol,
        max_steps=max_steps,
        jump_ts=jumps,
        throw=throw,
        adjoint=adjoint,
        **simulate_kwargs,
    )


def _pack(y: dict) -> jax.Array:
    """The unknowns of the rest state: positions of every body and the block states."""
    parts = [y["car"][:, :3].ravel(), y["bogie"][:, :2].ravel()]
    if "ems" in y:
        parts += [y["car_vertical"][:, :2].ravel(), y["module"][:, :2].ravel(), y["ems"].ravel()]
    return jnp.concatenate(parts)


def _rest_state(u, p: Params, drive: drives.ConstantSpeed, al, t) -> dict:
    """Unknowns u (positions; block states) with the rates of rest in the track frame."""
    s_car, s_bog = _reference_positions(p, drive, t)
    i = 0

    def take(n):
        nonlocal i
        i += n
        return u[i - n : i]

    car = jnp.zeros((N_CARS, 6)).at[:, :3].set(take(3 * N_CARS).reshape(N_CARS, 3))
    bog = jnp.zeros((N_BOGIES, 4)).at[:, :2].set(take(2 * N_BOGIES).reshape(N_BOGIES, 2))
    car = car.at[:, 4].set(drive.speed * al.curvature(s_car))
    bog = bog.at[:, 3].set(drive.speed * al.curvature(s_bog))
    y = {"car": car, "bogie": bog}
    if p.levitation:
        nb = len(ems_control.BLOCK_STATES)
        y["car_vertical"] = jnp.zeros((N_CARS, 4)).at[:, :2].set(take(2 * N_CARS).reshape(-1, 2))
        y["module"] = jnp.zeros((N_MODULES, 4)).at[:, :2].set(take(2 * N_MODULES).reshape(-1, 2))
        y["ems"] = take(N_MODULES * 2 * nb).reshape(N_MODULES, 2, nb)
    return y


@jax.jit
def _newton_step(u, p: Params, drive: drives.ConstantSpeed, track: Track, t):
    def residual(u):
        f = vector_field(t, _rest_state(u, p, drive, track.alignment, t),
                         drives.Args(p, drive, track))  # fmt: skip
        parts = [f["car"][:, 3:].ravel(), f["bogie"][:, 2:].ravel()]
        if p.levitation:
            parts += [f["car_vertical"][:, 2:].ravel(), f["module"][:, 2:].ravel(),
                      f["ems"].ravel()]  # fmt: skip
        return jnp.concatenate(parts)

    return u - jnp.linalg.solve(jax.jacfwd(residual)(u), residual(u))


def quasi_static_state(p: Params, drive, al, t, iterations: int = 12) -> dict:
    r"""The quasi-static state at time ``t`` [s] (bodies at rest relative to the track frame:
    ẏ = 0, r = Vκ, φ̇ = 0, no vertical motion), positions [m, rad] and the blocks' states [Wb,
    observer units] from Newton's method on the accelerations and the block derivatives. In a
    steady arc (every body inside it) this is the train's steady curving equilibrium, where the
    EMS lateral forces carry the whole unbalanced force, Σ F_ems = m_total·a_u, and the gap
    loops carry the track-normal load (docs/PAPERS.md §4, the acceptance balance). ``al`` the
    alignment or a :class:`Track`; ``iterations`` Newton steps (a Python loop over one compiled
    step), from the rest state of :func:`initial_state`."""
    p, drive, track = _args((p, drive, al))
    t = as_float(t)
    u = _pack(initial_state(p, drive, track))
    for _ in range(iterations):
        u = _newton_step(u, p, drive, track, t)
    return _rest_state(u, p, drive, track.alignment, t)
