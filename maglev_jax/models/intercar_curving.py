r"""Two coupled urban EMS cars running through a curve, with an inter-car yaw damper (KIMM
paper; docs/PAPERS.md §4): lateral, yaw and roll of the car bodies, lateral and yaw of their eight
bogies, the EMS magnets' lateral restoring force (the EMS switch paper's magnet, docs/PAPERS.md §5,
via :mod:`maglev_jax.magnets.ems`), air springs and a saturating damper between the car ends.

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

Bodies and dofs (22 dofs, 44 states)
------------------------------------
- Two car bodies (KIMM Mc1 ahead, Mc2 behind), each lateral y, yaw ψ, roll φ. Mass and
  inertias of the EMS switch paper's cabin (Table 2: 1.8e4 kg, I_xx 3.1e5, I_zz 2.2e5 kg·m²) —
  the same Korean urban vehicle family; KIMM gives none. Car centres ``car_pitch`` = 13 m apart
  (12 m bodies, Table 2 of paper 5 / docs/PAPERS.md §5, and a 1 m gangway; assumed).
- Four bogies under each car (centres ±1.5, ±4.5 m: 2.6 m bogies on a 3 m pitch, as
  :mod:`~maglev_jax.models.ems_switch`; assumed), each lateral y and yaw ψ; 2 400 kg, I_zz
  5 000 kg·m² (paper 5's Table 2 parts; assumed as there).
- **Modules and anti-roll beams** (KIMM §2.2): each bogie's left and right modules are linked
  by four anti-roll beams that are stiff laterally and in roll and let the modules move
  vertically/longitudinally against each other. Here the beams are represented as that
  constraint: the two modules share lateral motion and yaw (one rigid bogie body in the
  lateral plane) and neither rolls — the car's roll moment is carried by the air springs'
  differential vertical stiffness, and each module's magnets hold their gap (vertical dynamics
  and the gap controller are not simulated). With the rails parallel, both modules see the
  same lateral offsets and the same air-spring deflections, so a lateral spring between them
  would never deflect: the rigid bogie is exact in this reduced model, and the left–right load
  transfer of the car's roll changes the *sum* of the two modules' restoring forces not at all
  (the force per magnet is proportional to its load, at the same offset).
- Magnets: eight per bogie (two per module corner, KIMM §2.2), lumped into a front and a rear
  force point at ±``magnet_half_spacing`` = 0.65 m (as paper 5's model), each carrying half the
  bogie's load W_b = (m_bogie + m_car/4)·g. The lateral restoring force is eq. 11 of paper 5 =
  KIMM eq. 10 (:func:`maglev_jax.magnets.ems.split`) at the target gap z0 = 8 mm with the
  current the gap controller keeps so that the vertical force (KIMM eq. 9) carries the load:
  ``F_y = W·F_lat(1, z0, Δy)/F_z(1, z0, Δy)``, i.e. ≈ −2W·Δy/(π w_m + 2z0) for |Δy| ≪ z0.
  Magnet constants: Table 4 of paper 5 (``EMSMagnetParams.korea_urban``) with the pole width
  w_m = 10 mm that the switch model calibrated against paper 5's measured lateral gaps
  (``POLE_WIDTH``): lateral stiffness 2.9 MN/m per bogie (bogie lateral mode ≈ 5.5 Hz).
- Air springs: four per bogie at (±1.0 m, ±1.0 m) between module and car body (the sliding
  tables let the car body slide longitudinally over the bogie; laterally the springs act),
  lateral 3.0e4 N/m and 1.7e3 N·s/m, vertical 6.4e4 N/m and 2.5e3 N·s/m per spring (paper 5's
  Table 3 is missing and KIMM gives none: the switch model's assumed values); the car CG 1.0 m
  above the spring plane. Roll: stiffness 16·k_z·b², damping 16·c_z·b², and the weight's
  destabilising m_car·g·h·φ.
- **Inter-car (yaw) damper** (KIMM §2.2, Fig. 4): a pair of longitudinal dampers between the
  adjacent car ends (car 1 rear, car 2 front) at ±``damper_y`` = 1.0 m from the centreline.
  Relative yaw Δr = r_1 − r_2 stretches one and shortens the other by v = damper_y·Δr; each
  pulls with the saturating law (the paper gives its force–velocity curve only as a figure)

  .. math:: F(v) = F_{max}\tanh\!\Bigl(\frac{c\,v}{F_{max}}\Bigr)

  (linear c·v for small v, levelling at ±F_max, like a relief-valve damper), so the cars get
  the yaw moments ∓2·damper_y·F(damper_y·Δr). ``damper_c`` [N·s/m] and ``damper_force_max``
  [N] are differentiable; ``damper_c = 0`` is the train without damper. Preset (assumed, the
  range of railway yaw dampers): c = 3e5 N·s/m, F_max = 20 kN per damper — in a coarse sweep
  of c ∈ {1e5, 3e5, 6e5, 1e6, 2e6} N·s/m at a 20 kN relief force, the stiffest damper that
  lowers the peak yaw acceleration of both cars on both curves; the study tunes both. The
  coupler (a drawbar, unloaded at constant speed without traction) transmits nothing here.

Not modelled (the paper's full multibody model has them): vertical and pitch dynamics and the
gap controller (the gap is held at z0), guideway irregularities and flexibility (KIMM's
simulation has none either), the left–right load transfer's effect on the lateral forces (zero
to first order, see above), friction of the sliding tables, the damper line's rotation with the
cars' relative yaw (0.2 rad on the 60 m arc: cos 0.98), and the frame terms of second order in
the small relative offsets (κ·y ≈ 1e-4).

Lateral gap: the lateral offset Δy between magnet force point and rail, per bogie the point
with the larger |Δy| (signed). Lateral acceleration felt in a car: ``lateral_acc_floor``, what
a car-fixed accelerometer over an end bogie reads (F_y/m + x·ṙ + g·φ, the quasi-static
curving part included). Allowable range: ±``GAP_LIMIT`` = 13.5 mm, the EMS switch
paper's magnet–rail contact margin (docs/PAPERS.md §5; KIMM gives no number).

State (a dict pytree): ``car`` (2, 6) = (y, ψ, φ, ẏ, r, φ̇); ``bogie`` (8, 4) = (y, ψ, ẏ, r).

Arguments (the model contract, docs/contract.md): ``args = drives.Args(params, drive,
alignment)``: ``drive`` a :class:`maglev_jax.drives.ConstantSpeed` at V > 0 whose ``start`` is
the arc position of car 1's centre at t = 0 (the frame equations above take a constant V: a
``TakeOff`` is refused), ``alignment`` the
:class:`~maglev_jax.guideway.geometry.CompoundAlignment` (the excitation).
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
from ..guideway import geometry
from ..magnets import ems
from ..simulate import Trajectory, simulate

__all__ = [
    "Params",
    "KIND",
    "STATES",
    "OUTPUTS",
    "N_CARS",
    "N_BOGIES",
    "DAMPER_BOGIES",
    "GAP_LIMIT",
    "POLE_WIDTH",
    "damper_force",
    "initial_state",
    "vector_field",
    "outputs",
    "jump_times",
    "run",
    "run_time",
    "quasi_static_state",
    "total_mass",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
#: The state dict's leaves (module docstring): ``car`` (2, 6), ``bogie`` (8, 4).
STATES = ("car", "bogie")
#: Keys of :func:`outputs`.
OUTPUTS = ("car_position", "bogie_position", "yaw_acc", "yaw_rate", "yaw", "roll",
           "bogie_yaw_acc", "lateral_acc", "lateral_acc_floor", "lateral_gap", "magnet_offsets",
           "ems_lateral_force", "damper_rate", "damper_force")  # fmt: skip

N_CARS = 2
"""Number of car bodies [-] (KIMM: two coupled cars Mc1, Mc2; docs/PAPERS.md §4)."""
N_BOGIES = 8
"""Number of bogies [-], four per car (KIMM §2.2), numbered front to back (bogie 1 … 8)."""
DAMPER_BOGIES = (3, 4)
"""Indices of the bogies next to the inter-car damper [-]: car 1's rear bogie (KIMM's
"bogie 4", Figs. 8 and 11) and car 2's front bogie."""
GAP_LIMIT = 13.5e-3
"""Allowable lateral gap |Δy| [m]: the magnet–rail contact margin of the EMS switch paper
(docs/PAPERS.md §5), taken for the same Korean urban vehicle (KIMM gives no number)."""
POLE_WIDTH = 0.010
"""Magnet pole width w_m [m]: the value the EMS switch model calibrated against paper 5's
measured lateral gaps (``ems_switch.CALIBRATED_POLE_WIDTH``; repeated here because a model
never imports another model)."""

_CAR_OF_BOGIE = np.repeat(np.arange(N_CARS), 4)


class Params(ParamModule):
    """Vehicle, magnets, air springs and inter-car damper of the KIMM two-car train
    (docs/PAPERS.md §4; masses from Table 2 of paper 5, docs/PAPERS.md §5; the module docstring and
    each
    field give every value's source); SI units. Concrete values are validated (``ValueError``
    naming the field and the allowed range)."""

    magnet: ems.EMSMagnetParams
    """The EMS magnet (Table 4 of paper 5, w_m = :data:`POLE_WIDTH`) [SI units per field]."""
    m_car: jax.Array = eqx.field(converter=as_float)
    """Car-body mass [kg] (Table 2 of paper 5: 1.8e4)."""
    Ixx_car: jax.Array = eqx.field(converter=as_float)
    """Car-body roll inertia [kg·m²] (Table 2 of paper 5: 3.1e5)."""
    Izz_car: jax.Array = eqx.field(converter=as_float)
    """Car-body yaw inertia [kg·m²] (Table 2 of paper 5: 2.2e5)."""
    m_bogie: jax.Array = eqx.field(converter=as_float)
    """Bogie mass with its magnets [kg] (assumed 2 400: paper 5's Table 2 parts)."""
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
    """Air-spring lateral damping per spring [N·s/m] (assumed 1.7e3, ζ ≈ 0.15)."""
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
    """Distance of a bogie's front/rear magnet force points from its centre [m] (assumed 0.65,
    as the EMS switch model)."""
    damper_c: jax.Array = eqx.field(converter=as_float)
    """Inter-car damper coefficient c per damper [N·s/m] (assumed 3e5, a stiff railway yaw
    damper; 0 = no damper; the design parameter, docs/PAPERS.md §4)."""
    damper_force_max: jax.Array = eqx.field(converter=as_float)
    """Saturation force F_max of each damper [N] (assumed 2e4, a relief force typical of
    railway yaw dampers; > 0)."""
    damper_y: jax.Array = eqx.field(converter=as_float)
    """Lateral offset of each of the two longitudinal dampers from the centreline [m]
    (assumed 1.0)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """Gravitational acceleration g [m/s²] (standard gravity, ``constants.STANDARD_GRAVITY``)."""

    def __check_init__(self):
        positive = ("m_car", "Ixx_car", "Izz_car", "m_bogie", "Izz_bogie", "car_pitch",
                    "car_end", "k_air_y", "k_air_z", "air_x", "air_y", "magnet_half_spacing",
                    "damper_force_max", "damper_y", "gravity")  # fmt: skip
        for name in positive:
            check_positive(name, getattr(self, name))
        for name in ("c_air_y", "c_air_z", "car_height", "damper_c"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if self.bogie_offsets.shape != (4,):
            raise ValueError(
                f"bogie_offsets must have shape (4,) (four bogies per car, KIMM §2.2); got "
                f"{self.bogie_offsets.shape}"
            )
        check_finite("bogie_offsets", self.bogie_offsets)
        # numpy, not jnp: inside jit a jnp product of two concrete fields is a tracer
        if is_concrete((self.car_end, self.car_pitch)) and 2 * np.asarray(
            self.car_end
        ) > np.asarray(self.car_pitch):
            raise ValueError(
                f"car_end must be at most car_pitch/2 = {float(self.car_pitch) / 2} m (the car "
                f"bodies would overlap); got {float(self.car_end)}"
            )

    @classmethod
    def kimm_urban(cls, damper: bool = True, **overrides) -> Params:
        """The KIMM two-car urban EMS train (module docstring; docs/PAPERS.md §4 and §5) [SI units];
        ``damper=False`` sets ``damper_c = 0``. Keyword overrides replace fields."""
        values = dict(
            magnet=ems.EMSMagnetParams.korea_urban(w_m=POLE_WIDTH),
            m_car=1.8e4, Ixx_car=3.1e5, Izz_car=2.2e5, m_bogie=2400.0, Izz_bogie=5.0e3,
            bogie_offsets=(4.5, 1.5, -1.5, -4.5), car_pitch=13.0, car_end=6.0,
            k_air_y=3.0e4, c_air_y=1.7e3, k_air_z=6.4e4, c_air_z=2.5e3, air_x=1.0, air_y=1.0,
            car_height=1.0, magnet_half_spacing=0.65,
            damper_c=3.0e5 if damper else 0.0, damper_force_max=2.0e4, damper_y=1.0,
            gravity=STANDARD_GRAVITY,
        )  # fmt: skip
        values.update(overrides)
        return cls(**values)

    @property
    def bogie_load(self) -> jax.Array:
        """Weight one bogie's magnets carry [N]: the bogie plus a quarter car body."""
        return (self.m_bogie + self.m_car / 4) * self.gravity


def _args(args) -> drives.Args:
    args = drives.check_args(args, "intercar_curving", Params, drives=(drives.ConstantSpeed,),
                             excitation=(geometry.CompoundAlignment,))  # fmt: skip
    check_positive("drive.speed", args.drive.speed, unit="m/s (constant-speed run)")
    return args


def total_mass(p: Params) -> jax.Array:
    """Mass of the whole train [kg]: two car bodies and eight bogies (the mass the quasi-static
    lateral balance carries; docs/PAPERS.md §4)."""
    return N_CARS * p.m_car + N_BOGIES * p.m_bogie


def damper_force(p: Params, v) -> jax.Array:
    r"""Force of one inter-car damper [N] at the elongation rate ``v`` [m/s]:
    F = F_max·tanh(c·v/F_max) (tension positive; Source: assumed — the saturating law standing
    in for KIMM Fig. 4's curve, docs/PAPERS.md §4)."""
    return p.damper_force_max * jnp.tanh(p.damper_c * as_float(v) / p.damper_force_max)


def _reference_positions(p: Params, drive: drives.ConstantSpeed, t):
    s_car = drive.start + drive.speed * t - p.car_pitch * jnp.arange(N_CARS)
    s_bogie = s_car[_CAR_OF_BOGIE] + jnp.tile(p.bogie_offsets, N_CARS)
    return s_car, s_bogie


def _dynamics(t, y, p: Params, al: geometry.CompoundAlignment, drive: drives.ConstantSpeed):
    """Derivatives and diagnostics (one pass, shared by vector_field and outputs)."""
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
    # air springs: two (left, right) per station, force on the car
    d_car = yc[ci][:, None] + x_spr_car * psc[ci][:, None] + h * phc[ci][:, None] - e_spr_c
    d_bog = yb[:, None] + x_spr * psb[:, None] - e_spr_b
    v_car = (ydc[ci][:, None] + x_spr_car * rc[ci][:, None] + h * phdc[ci][:, None]
             - V * (th_s - th_c[ci][:, None]))  # fmt: skip
    v_bog = ydb[:, None] + x_spr * rb[:, None] - V * (th_s - th_b[:, None])
    F_spr = -2.0 * (p.k_air_y * (d_car - d_bog) + p.c_air_y * (v_car - v_bog))  # (8, 2)
    # magnets: lateral offset from the rail and the restoring force at the load's current
    dy_mag = yb[:, None] + x_mag * psb[:, None] - e_mag
    Fz_unit, Fy_unit = ems.split(p.magnet, 1.0, p.magnet.z0, dy_mag)
    F_mag = 0.5 * p.bogie_load * Fy_unit / Fz_unit  # (8, 2)
    # inter-car damper pair
    dv = p.damper_y * (rc[0] - rc[1])
    F_d = damper_force(p, dv)  # the stretched (right-hand) damper's tension
    M_d = -2.0 * p.damper_y * F_d
    seg = lambda v: jax.ops.segment_sum(v, ci, num_segments=nc)  # noqa: E731
    Fy_car = seg(F_spr.sum(1))
    Mz_car = seg((x_spr_car * F_spr).sum(1)) + jnp.stack([M_d, -M_d])
    n_spr = 4 * 4  # air springs per car
    Mx_car = (h * Fy_car - n_spr * p.air_y**2 * (p.k_air_z * phc + p.c_air_z * phdc)
              + p.m_car * p.gravity * h * phc)  # fmt: skip
    Fy_bog = F_mag.sum(1) - F_spr.sum(1)
    Mz_bog = (x_mag * F_mag).sum(1) - (x_spr * F_spr).sum(1)
    # track: curvature and unbalanced acceleration at the reference points
    s_ref = jnp.concatenate([s_car, s_bog])
    kap = al.curvature(s_ref)
    a_u = al.unbalanced_acceleration(s_ref, V, p.gravity)
    ydd_c = Fy_car / p.m_car - a_u[:nc]
    ydd_b = Fy_bog / p.m_bogie - a_u[nc:]
    rd_c, rd_b = Mz_car / p.Izz_car, Mz_bog / p.Izz_bogie
    phdd = Mx_car / p.Ixx_car
    d_car_state = jnp.stack([ydc, rc - V * kap[:nc], phdc, ydd_c, rd_c, phdd], axis=1)
    d_bog_state = jnp.stack([ydb, rb - V * kap[nc:], ydd_b, rd_b], axis=1)
    # floor lateral acceleration over the end bogies, as a car-fixed accelerometer reads it
    x_floor = jnp.stack([p.bogie_offsets[0], p.bogie_offsets[-1]])
    a_floor = (Fy_car / p.m_car + p.gravity * phc)[:, None] + x_floor * rd_c[:, None]
    diag = {
        "s_car": s_car, "s_bogie": s_bog, "yaw_acc": rd_c, "bogie_yaw_acc": rd_b,
        "lateral_acc": Fy_car / p.m_car, "lateral_acc_floor": a_floor, "dy_mag": dy_mag,
        "F_mag": F_mag, "damper_rate": dv, "damper_force": F_d, "a_u": a_u,
    }  # fmt: skip
    return {"car": d_car_state, "bogie": d_bog_state}, diag


def vector_field(t, y, args):
    """dy/dt of the two-car curving model (module docstring; KIMM eqs. 1–4 and 8–10,
    docs/PAPERS.md §4); ``args = drives.Args(params, drive, alignment)`` (a 3-tuple is converted;
    else ``TypeError``); state units [m, rad, m/s, rad/s]."""
    p, drive, al = _args(args)
    return _dynamics(t, y, p, al, drive)[0]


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
      rate and tension (the other one's are opposite).

    ``args`` as :func:`vector_field`.
    """
    p, drive, al = _args(args)
    _, d = _dynamics(t, y, p, al, drive)
    dy = d["dy_mag"]
    pick = jnp.argmax(jnp.abs(dy), axis=1)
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
    }


def initial_state(params: Params, drive, excitation=None) -> dict:
    """Every body centred on the track, aligned with its tangent and turning with it (yaw rate
    V·κ at its reference point) at t = 0; all other rates zero [m, rad, m/s, rad/s]. On a
    tangent this is the exact equilibrium (Source: assumed — the runs start on the entry
    tangent, docs/PAPERS.md §4). ``excitation`` is the alignment (:func:`vector_field`)."""
    p = params
    p, drive, al = _args((p, drive, excitation))
    s_car, s_bog = _reference_positions(p, drive, 0.0)
    z = 0.0 * drive.speed
    r_c = drive.speed * al.curvature(s_car)
    r_b = drive.speed * al.curvature(s_bog)
    car = jnp.zeros((N_CARS, 6)).at[:, 4].set(r_c) + z
    bogie = jnp.zeros((N_BOGIES, 4)).at[:, 3].set(r_b) + z
    return {"car": car, "bogie": bogie}


def jump_times(p: Params, drive, al: geometry.CompoundAlignment) -> jax.Array:
    """Times [s] at which a body's reference point crosses an element boundary of the
    alignment (where a_u and κ at that body step or kink), shape (10·(n + 1),): the
    ``jump_ts`` for the step-size controller (diffrax ``ClipStepSizeController``)."""
    s_car, s_bog = _reference_positions(p, drive, 0.0)
    s0 = jnp.concatenate([s_car, s_bog])
    return ((al.key_points()[None, :] - s0[:, None]) / drive.speed).ravel()


def run_time(p: Params, drive, al: geometry.CompoundAlignment, tail=20.0) -> jax.Array:
    """Duration [s] of a run that ends when car 2's centre is ``tail`` [m] past the alignment's
    last element boundary (Source: assumed — long enough for the exit transients to decay)."""
    return (al.length + tail - drive.start + p.car_pitch) / drive.speed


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
    max_steps: int = 20_000,
    throw: bool = True,
    adjoint=None,
    **simulate_kwargs,
) -> Trajectory:
    r"""A constant-speed run along ``drive`` (a ``drives.ConstantSpeed`` at V > 0; car 1's
    centre at ``drive.start`` [m] at t = 0, e.g. 0, the start of the entry tangent) through the
    alignment ``excitation``, from :func:`initial_state` (at rest on the track) to ``t1`` [s]
    (``None``: until car 2's centre is ``tail`` [m] past the curve, :func:`run_time`);
    ``n_save`` equally spaced saves with :func:`outputs`. Tsit5 with the PID controller and
    :func:`jump_times` plus ``drive.jump_times`` as ``jump_ts`` (diffrax; KIMM curving runs,
    docs/PAPERS.md §4). Traceable in ``p``, the alignment and the speed (``vmap`` over curves,
    damper settings, speeds; ``grad`` through the solve with the default reverse-mode adjoint,
    ``jacfwd`` with ``adjoint=diffrax.ForwardMode()``). Further keyword arguments go to
    :func:`maglev_jax.simulate.simulate`. The speed must be > 0 (``ValueError``, for concrete
    values)."""
    p = params
    args = _args((p, drive, excitation))
    al = args.excitation
    t1 = run_time(p, drive, al, tail) if t1 is None else t1
    jumps = jump_times(p, drive, al)
    if drive.jump_times:
        jumps = jnp.concatenate([jumps, jnp.asarray(drive.jump_times, jumps.dtype)])
    return simulate(
        vector_field,
        initial_state(p, drive, al),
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


def _rest_state(q, p: Params, drive: drives.ConstantSpeed, al, t) -> dict:
    """Positions q (cars' y, ψ, φ; bogies' y, ψ) with the rates of rest in the track frame."""
    s_car, s_bog = _reference_positions(p, drive, t)
    car = jnp.zeros((N_CARS, 6)).at[:, :3].set(q[: 3 * N_CARS].reshape(N_CARS, 3))
    bog = jnp.zeros((N_BOGIES, 4)).at[:, :2].set(q[3 * N_CARS :].reshape(N_BOGIES, 2))
    car = car.at[:, 4].set(drive.speed * al.curvature(s_car))
    bog = bog.at[:, 3].set(drive.speed * al.curvature(s_bog))
    return {"car": car, "bogie": bog}


@jax.jit
def _newton_step(q, p: Params, drive: drives.ConstantSpeed, al, t):
    def accelerations(q):
        f = vector_field(t, _rest_state(q, p, drive, al, t), drives.Args(p, drive, al))
        return jnp.concatenate([f["car"][:, 3:].ravel(), f["bogie"][:, 2:].ravel()])

    return q - jnp.linalg.solve(jax.jacfwd(accelerations)(q), accelerations(q))


def quasi_static_state(
    p: Params, drive, al: geometry.CompoundAlignment, t, iterations: int = 12
) -> dict:
    r"""The quasi-static state at time ``t`` [s] (bodies at rest relative to the track frame:
    ẏ = 0, r = Vκ, φ̇ = 0), positions from Newton's method on the accelerations [m, rad]. In a
    steady arc (every body inside it) this is the train's steady curving equilibrium, where the
    EMS restoring forces carry the whole unbalanced force: Σ F_ems = m_total·a_u
    (docs/PAPERS.md §4, the acceptance balance). ``iterations`` Newton steps (a Python loop over one
    compiled step)."""
    q = jnp.zeros(3 * N_CARS + 2 * N_BOGIES)
    t = as_float(t)
    for _ in range(iterations):
        q = _newton_step(q, p, drive, al, t)
    return _rest_state(q, p, drive, al, t)
