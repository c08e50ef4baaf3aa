r"""Urban EMS vehicle over the elastic segmented switch (EMS switch paper; docs/PAPERS.md §5): a
reduced model of the paper's 240-dof multibody vehicle coupled to the switch's girder modes.

Bodies and dofs (our reduction; the paper's bogie has 31 dofs)
---------------------------------------------------------------
- Two cabins (18 000 kg, I_xx = 3.1e5, I_zz = 2.2e5 kg·m², Table 2), each with lateral y,
  vertical z, roll φ and yaw ψ (pitch left out: the cabins' four bogies each carry a quarter
  of the cabin's weight whatever its pitch).
- Eight bogies, four under each cabin (centres 1.6, 4.6, 7.6, 10.6 m from the vehicle centre:
  2.6 m bogies on a 3 m pitch under each 12 m cabin; assumed), each a rigid body with lateral
  y, vertical z and yaw ψ. Mass 2 400 kg: two side frames (2 × 660 kg), the two side magnets
  (2 × 4 × 130 kg) and the small parts (Table 2); I_zz = 5 000 kg·m² (the side frames' own
  6.7e2 each plus the magnets and frames at ±1.25 m; assumed).
- Four magnets per bogie, a front and a rear one on each side (the Table 4 magnet: F0 =
  16.8 kN at 24 A, 8 mm; a quarter of a bogie's share of the vehicle is 16.9 kN, so the
  nominal current is 24.1 A), all on one current i and one gap controller per bogie
  (``control.ems``; ``loops="bogie"``, the default), or one current and controller per magnet
  point (``loops="magnet"``: the front and rear magnet pairs of a bogie each on their own loop,
  each measuring its own gap). The front and rear magnets sit at x = ±``magnet_half_spacing``
  (0.65 m) from the bogie centre; each point carries the left and right magnet (the two sides
  see the same gap: no bogie roll), 2·:func:`maglev_jax.magnets.ems.force` at its own vertical gap,
  split into vertical and lateral parts (:func:`~maglev_jax.magnets.ems.split`) by its own
  lateral offset.
- The lateral restoring force is eq. 11's, with the pole width w_m calibrated to the paper's
  measured lateral gaps in the crossings (``CALIBRATED_POLE_WIDTH`` = 10 mm). No other number
  fixes it: the geometric reading of Table 4 (pole area over magnet length, 30 mm,
  :meth:`EMSMagnetParams.korea_urban <maglev_jax.magnets.ems.EMSMagnetParams.korea_urban>`)
  gives crossings with 2.5 × the measured lateral gaps, and the standing case's lateral gap
  swing hardly depends on it (3.85 mm at 10 mm, 3.66 mm at 30 mm, with the earlier gains).
- Operating point (``operating_point``): ``"table4"`` (default) reads Table 4's force constant
  as the vertical force at the nominal gap, i.e. eq. 10's factors are taken relative to their
  value 1 + 2z0/(π w_m) at (z0, Δy = 0), so that 24.1 A carries the bogie, as Table 4 says;
  ``"fringe"`` applies eq. 10 to Table 4's attraction as printed, and the fringing then lowers
  the carrying current (19.6 A at w_m = 10 mm). The ratio of lateral to vertical force, and so
  the lateral stiffness per newton carried, is the same in both.
- Air springs at the four bogie corners (±1.0 m, ±1.0 m; assumed), between bogie and cabin,
  vertical and lateral spring–dampers. Table 3 (air-spring data) is missing: k_z = 6.4e4 N/m
  (cabin bounce ≈ 1.2 Hz), k_y = 3.0e4 N/m, c_z = 2.5e3, c_y = 1.7e3 N·s/m per spring
  (ζ ≈ 0.15; assumed). The cabin CG is ``cabin_height`` = 1.0 m above the spring plane.
- The switch: :class:`maglev_jax.guideway.geometry.SegmentedSwitch` (4.2, 4.2, 17.5 m, 2.3°
  knees) for the rails' lateral line and :class:`maglev_jax.guideway.girders.ModalGirders`
  for their elastic deflection, loaded by every magnet point through the mode shapes
  (vertical loads downward-positive, lateral loads along +y). Default: the eight modes of the
  segment beams of :mod:`maglev_jax.guideway.switch_girders`, calibrated to Table 5's
  frequencies and participations (the long span's 2nd modes are asymmetric, so a shaker at
  mid-span excites them); ``girders=ModalGirders.korea_switch(long_lateral_2nd="corrected")``
  is the earlier sine-shape model with Table 6's masses (its 2nd modes have a node at
  mid-span).

Gaps and signs
--------------
Bodies move in the guideway frame of the entry tangent (x forward, y left, z up; small angles).
A magnet point at track position s has the vertical gap ``z0 − z_b − w(s)`` (w the downward
girder deflection, z_b the bogie's upward displacement from its levitated position) and the
lateral offset ``Δy = y_b + x_p ψ_b − y_rail(s)``, y_rail = the switch's line plus the lateral
girder deflection. The "lateral gap change" of the paper (the clearance between bogie side
frame and rail, contact at 13.5 mm) is |Δy| at the bogie ends.

State (a dict pytree): ``bogie`` (8, 6) = (y, ψ, z, ẏ, ψ̇, ż); ``cabin`` (2, 8) = (y, z, φ, ψ
and rates); ``current`` (n_l,) [A]; ``ctrl`` (n_l, n_c) controller states, n_l = 8 loops (per
bogie) or 16 (per magnet point); ``q``, ``qdot`` modal coordinates of the switch.

Arguments (the model contract, docs/contract.md): ``args = drives.Args(params, drive,
excitation)``. ``drive`` is a :class:`maglev_jax.drives.ConstantSpeed` (the paper's case 2
crossings) or :class:`~maglev_jax.drives.Standing`; ``drive.start`` locates the vehicle's front
(the front end of bogie 1, 12.2 m ahead of the vehicle centre) along the track from the switch
entry at t = 0. The model's kinematics take a constant speed (the girders' convective terms
v·∂w/∂s), so a ``TakeOff`` is refused. ``excitation`` is a :class:`Shaker` — external forces on
the girders (the paper's case 1 shaker: F = F_a sin(ω(t)·t) at each segment centre) — or
``None`` (no shaker).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives, lti
from .._checks import as_float, check_choice, check_finite, check_positive, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..control import ems as ems_control
from ..guideway import geometry, girders, switch_girders
from ..magnets import ems
from ..simulate import simulate

__all__ = [
    "Params",
    "Shaker",
    "KIND",
    "OUTPUTS",
    "BOGIE_OFFSETS",
    "state_names",
    "vector_field",
    "outputs",
    "initial_state",
    "static_loads",
    "crossing",
    "run",
    "contact_margin",
    "equilibrium",
    "linearize",
    "shaker_response",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
#: Keys of :func:`outputs`.
OUTPUTS = ("vertical_gap", "lateral_gap_change", "lateral_offset_front", "lateral_offsets",
           "vertical_gaps", "current", "deflection_vertical", "deflection_lateral",
           "q")  # fmt: skip

#: Bogie centres along the vehicle from its centre [m], front first (bogie 1 … 8).
BOGIE_OFFSETS = (10.6, 7.6, 4.6, 1.6, -1.6, -4.6, -7.6, -10.6)
#: Cabin centres [m] (cabin 1 front) and which cabin each bogie carries.
CABIN_OFFSETS = (6.1, -6.1)
BOGIE_CABIN = (0, 0, 0, 0, 1, 1, 1, 1)
VEHICLE_HALF_LENGTH = 12.2
#: The magnets' pole width w_m of eqs. 10–11 [m], calibrated (the paper gives none): the value
#: whose crossings of the switch at 5, 15 and 25 km/h give maximum lateral gap changes nearest,
#: in least squares over {10, 15, 30} mm × k_y {1e4, 3e4} N/m, the paper's measured 6.4, 9.8
#: and 18.6 mm (its Fig. 20): 6.5, 10.9 and 21.1 mm.
CALIBRATED_POLE_WIDTH = 0.010
#: The gap controller's unknowns (Table 4 leaves the scales G, τ and two gains unreadable),
#: calibrated on the standing case (case 1): the values for which the linearised coupled model's
#: steady resonance under the 1e4 N shaker gives the paper's ±2.2 mm at mid long span (its 1st
#: vertical mode) and ±1.2 mm vertical gap swing (bogies 1–6), least squares with a weak pull
#: towards the earlier assumption (G = 1000 V/m, τ = 0.14 s, K_z = K_g = 7); made and checked by
#: ``studies/ems_switch_resonance.py`` (``fit_controller``). G [V/m], τ [s], gains [-].
CASE1_CONTROLLER = {"volts_per_metre": 1769.35, "time_unit": 0.026804, "K_z": 40.572,
                    "K_g": 6.0833}  # fmt: skip
N_BOGIES = 8
N_POINTS = 2 * N_BOGIES
OPERATING_POINTS = ("table4", "fringe")
LOOPS = ("bogie", "magnet")


class Params(ParamModule):
    """Vehicle, magnets, controller and switch of the EMS switch paper (Tables 2, 4–6;
    docs/PAPERS.md
    §5); assumed values and the w_m calibration: module docstring and docs/design-notes.md ("EMS
    switch calibration")."""

    magnet: ems.EMSMagnetParams
    """Nested structure: the Table 4 magnet with the calibrated w_m (units on its fields)."""
    controller: ems_control.ControllerParams
    """Nested structure: the gap controller of ``control.ems`` (units on its fields)."""
    switch: geometry.SegmentedSwitch
    """Nested structure: the switch's rail line (``guideway.geometry``; units on its fields)."""
    girders: girders.ModalGirders
    """Nested structure: the switch's girder modes (Tables 5–6; units on its fields)."""
    m_cabin: jax.Array = eqx.field(converter=as_float)
    """Cabin mass [kg] (Table 2)."""
    Ixx_cabin: jax.Array = eqx.field(converter=as_float)
    """Cabin roll inertia [kg·m²] (Table 2)."""
    Izz_cabin: jax.Array = eqx.field(converter=as_float)
    """Cabin yaw inertia [kg·m²] (Table 2)."""
    m_bogie: jax.Array = eqx.field(converter=as_float)
    """Bogie mass with its magnets [kg] (Table 2 parts; module docstring)."""
    Izz_bogie: jax.Array = eqx.field(converter=as_float)
    """Bogie yaw inertia [kg·m²] (assumed)."""
    k_air_z: jax.Array = eqx.field(converter=as_float)
    """Air-spring vertical stiffness per spring [N/m] (assumed: Table 3 missing)."""
    c_air_z: jax.Array = eqx.field(converter=as_float)
    """Air-spring vertical damping per spring [N·s/m] (assumed)."""
    k_air_y: jax.Array = eqx.field(converter=as_float)
    """Air-spring lateral stiffness per spring [N/m] (assumed)."""
    c_air_y: jax.Array = eqx.field(converter=as_float)
    """Air-spring lateral damping per spring [N·s/m] (assumed)."""
    air_x: jax.Array = eqx.field(converter=as_float)
    """Half longitudinal spacing of a bogie's air springs [m] (assumed)."""
    air_y: jax.Array = eqx.field(converter=as_float)
    """Half lateral spacing of a bogie's air springs [m] (assumed)."""
    cabin_height: jax.Array = eqx.field(converter=as_float)
    """Cabin CG height above the air-spring plane [m] (assumed)."""
    magnet_half_spacing: jax.Array = eqx.field(converter=as_float)
    """Distance of a magnet's front/rear force points from the bogie centre [m] (assumed)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """g [m/s²]."""
    operating_point: str = eqx.field(static=True, default="table4")
    """Static structure, no units: ``"table4"`` or ``"fringe"`` (module docstring)."""
    loops: str = eqx.field(static=True, default="bogie")
    """Static structure, no units: ``"bogie"`` (one current and gap controller per bogie) or
    ``"magnet"`` (one per magnet point; module docstring)."""

    def __check_init__(self):
        check_choice("operating_point", self.operating_point, OPERATING_POINTS)
        check_choice("loops", self.loops, LOOPS)
        for name in ("m_cabin", "Ixx_cabin", "Izz_cabin", "m_bogie", "Izz_bogie", "k_air_z",
                     "k_air_y", "air_x", "air_y", "magnet_half_spacing", "gravity"):  # fmt: skip
            check_positive(name, getattr(self, name))
        for name in ("c_air_z", "c_air_y", "cabin_height"):
            check_positive(name, getattr(self, name), allow_zero=True)

    @classmethod
    def korea_urban(cls, **overrides) -> Params:
        """The Korean urban vehicle on the segmented switch (module docstring)."""
        values = dict(
            magnet=ems.EMSMagnetParams.korea_urban(w_m=CALIBRATED_POLE_WIDTH),
            controller=ems_control.ControllerParams.korea_urban(**CASE1_CONTROLLER),
            switch=geometry.SegmentedSwitch.korea_urban(),
            girders=switch_girders.korea_switch_girders(),
            m_cabin=1.8e4, Ixx_cabin=3.1e5, Izz_cabin=2.2e5, m_bogie=2400.0, Izz_bogie=5.0e3,
            k_air_z=6.4e4, c_air_z=2.5e3, k_air_y=3.0e4, c_air_y=1.7e3, air_x=1.0, air_y=1.0,
            cabin_height=1.0, magnet_half_spacing=0.65, gravity=STANDARD_GRAVITY,
        )  # fmt: skip
        return cls(**{**values, **overrides})

    @property
    def bogie_load(self) -> jax.Array:
        """Weight one bogie's magnets carry [N]: the bogie plus a quarter cabin."""
        return (self.m_bogie + self.m_cabin / 4) * self.gravity

    @property
    def fringe_at_nominal(self) -> jax.Array:
        """Eq. 10's vertical factor 1 + 2z0/(π w_m) at the nominal gap and no offset [-]."""
        return 1.0 + 2.0 * self.magnet.z0 / (jnp.pi * self.magnet.w_m)

    @property
    def nominal_current(self) -> jax.Array:
        """The current [A] at which the bogie's four magnets carry ``bogie_load`` at z0:
        Table 4's force law (``operating_point="table4"``: 24.1 A), or with eq. 10's vertical
        fringing on top of it (``"fringe"``)."""
        fringe = self.fringe_at_nominal if self.operating_point == "fringe" else 1.0
        return ems.nominal_current(self.magnet, self.bogie_load / (4 * fringe))

    @property
    def n_loops(self) -> int:
        """Number of current/controller loops [-]: 8 (per bogie) or 16 (per magnet point)."""
        return N_BOGIES if self.loops == "bogie" else N_POINTS


class Shaker(ParamModule):
    """The swept sine F_a sin(2π(f0 t + ½ r t²)) applied vertically and laterally at each
    segment centre of the switch (the paper's case 1, F_a = 1e4 N; docs/PAPERS.md §5; amplitude 0
    disables it): the model's ``excitation``."""

    amplitude: jax.Array = eqx.field(converter=as_float, default=0.0)
    """Shaker force amplitude F_a [N] (0: no shaker)."""
    f0_hz: jax.Array = eqx.field(converter=as_float, default=5.0)
    """Sweep start frequency f0 [Hz]."""
    rate_hz_s: jax.Array = eqx.field(converter=as_float, default=10.0)
    """Sweep rate r [Hz/s]."""

    def __check_init__(self):
        check_positive("amplitude", self.amplitude, allow_zero=True, unit="N")
        check_finite("f0_hz", self.f0_hz)
        check_finite("rate_hz_s", self.rate_hz_s)


def _args(args) -> drives.Args:
    args = drives.check_args(args, "ems_switch", Params, drives=(drives.ConstantSpeed,),
                             excitation=(Shaker, None))  # fmt: skip
    if args.excitation is None:
        # no shaker: the amplitude-0 shaker, so that both take the same arithmetic
        args = args._replace(excitation=Shaker())
    return args


def state_names(params: Params) -> dict:
    """The state's layout: ``{leaf: shape}`` of the state dict (module docstring; shapes in
    entries [-], the leaves' units there); the girder modes and the controller's order depend
    on ``params``. Source: our reduction of the paper's model (docs/PAPERS.md §5)."""
    nc = _controller(params).n_states
    nm = params.girders.n_modes
    nl = params.n_loops
    return {"bogie": (N_BOGIES, 6), "cabin": (2, 8), "current": (nl,),
            "ctrl": (nl, nc), "q": (nm,), "qdot": (nm,)}  # fmt: skip


def _points(p: Params):
    """Magnet force points: (bogie index, x offset from the bogie centre), 16 of them."""
    h = p.magnet_half_spacing
    xs = jnp.stack([h, -h])
    return jnp.repeat(jnp.arange(N_BOGIES), 2), jnp.tile(xs, N_BOGIES)


def _controller(p: Params) -> lti.StateSpace:
    return ems_control.controller(p.controller)


def _loop_of_point(p: Params) -> np.ndarray:
    """Static: the loop (current and controller) each of the 16 magnet points is on."""
    return np.repeat(np.arange(N_BOGIES), 2) if p.loops == "bogie" else np.arange(N_POINTS)


def static_loads(p: Params, drive: drives.ConstantSpeed):
    """Positions [m] and downward loads [N] of the 16 magnet points of the levitated vehicle at
    t = 0: each point (a left and a right magnet) carries half of ``Params.bogie_load``, so the
    16 carry the whole vehicle (Table 2 masses; docs/PAPERS.md §5)."""
    ib, xp = _points(p)
    s_pt = drive.start - VEHICLE_HALF_LENGTH + jnp.asarray(BOGIE_OFFSETS)[ib] + xp
    return s_pt, jnp.full(s_pt.shape, p.bogie_load / 2)


def initial_state(params: Params, drive, excitation=None, *, settled: bool = True) -> dict:
    """Levitated at rest at the target gap on the rails where the vehicle stands at t = 0: each
    bogie on the chord of its two magnet points (lateral position, yaw) and lowered with the
    girders' deflection, each cabin on the mean line of its bogies. With ``settled`` the girders
    start in their static deflection under the vehicle's weight (modal K⁻¹Ψᵀ F), so a standing
    vehicle starts (nearly) in equilibrium; rates and controller states zero. Returns the state
    dict of the module docstring: displacements [m], angles [rad], their rates [m/s], [rad/s],
    ``current`` [A] (:attr:`Params.nominal_current`), modal coordinates ``q`` [m] (unit modal
    amplitude: max |Ψ| = 1, docs/PAPERS.md §5, eqs. 17–21). ``drive`` as in
    :func:`vector_field`; the shaker (``excitation``) is off at t = 0."""
    p = params
    _args((p, drive, excitation))
    nc = _controller(p).n_states
    z = jnp.zeros(()) + 0.0 * drive.speed
    q0 = jnp.zeros((p.girders.n_modes,)) + z
    s_pt, f = static_loads(p, drive)
    if settled:
        Q = girders.modal_forces(p.girders, s_pt, f, "vertical")
        q0 = Q / p.girders.modal_stiffness
    y_pt = (p.switch.y(s_pt)).reshape(N_BOGIES, 2)  # front, rear point of each bogie
    w_pt = (girders.mode_shapes(p.girders, s_pt, "vertical") @ q0).reshape(N_BOGIES, 2)
    h = p.magnet_half_spacing
    y_b = y_pt.mean(axis=1)
    psi_b = (y_pt[:, 0] - y_pt[:, 1]) / (2 * h)
    z_b = -w_pt.mean(axis=1)
    bogie = jnp.stack([y_b, psi_b, z_b] + [jnp.zeros(N_BOGIES) + z] * 3, axis=1)
    ci = jnp.asarray(BOGIE_CABIN)
    xb = jnp.asarray(BOGIE_OFFSETS) - jnp.asarray(CABIN_OFFSETS)[ci]
    cab = []
    for c in range(2):
        m = np.nonzero(np.asarray(BOGIE_CABIN) == c)[0]  # static: the cabin's bogies
        xs, ys, zs = xb[m], y_b[m], z_b[m]
        slope = jnp.sum((xs - xs.mean()) * (ys - ys.mean())) / jnp.sum((xs - xs.mean()) ** 2)
        cab.append(jnp.stack([ys.mean(), zs.mean(), 0.0 * z, slope] + [z] * 4))
    return {
        "bogie": bogie,
        "cabin": jnp.stack(cab),
        "current": jnp.full((p.n_loops,), p.nominal_current) + z,
        "ctrl": jnp.zeros((p.n_loops, nc)) + z,
        "q": q0,
        "qdot": jnp.zeros((p.girders.n_modes,)) + z,
    }


def _kinematics(t, y, p: Params, drive: drives.ConstantSpeed):
    bog = y["bogie"]
    centre = drive.start - VEHICLE_HALF_LENGTH + drive.speed * t
    s_bogie = centre + jnp.asarray(BOGIE_OFFSETS)
    ib, xp = _points(p)
    s_pt = s_bogie[ib] + xp
    # rails: the switch line plus the girders' elastic deflection
    psi_v = girders.mode_shapes(p.girders, s_pt, "vertical")  # (16, n_modes)
    psi_l = girders.mode_shapes(p.girders, s_pt, "lateral")
    w_down = psi_v @ y["q"]
    w_down_rate = psi_v @ y["qdot"] + drive.speed * (
        jax.vmap(jax.grad(lambda s: girders.mode_shapes(p.girders, s, "vertical") @ y["q"]))(s_pt)
    )
    y_rail = p.switch.y(s_pt) + psi_l @ y["q"]
    gap = p.magnet.z0 - bog[ib, 2] - w_down
    gap_rate = -bog[ib, 5] - w_down_rate
    dy = bog[ib, 0] + xp * bog[ib, 1] - y_rail
    return {"s_pt": s_pt, "ib": ib, "xp": xp, "psi_v": psi_v, "psi_l": psi_l, "gap": gap,
            "gap_rate": gap_rate, "dy": dy}  # fmt: skip


def _forces(t, y, p: Params, drive: drives.ConstantSpeed):
    k = _kinematics(t, y, p, drive)
    i_pt = y["current"][_loop_of_point(p)]
    F_em = 2.0 * ems.force(p.magnet, i_pt, k["gap"])  # one magnet on each side
    if p.operating_point == "table4":  # Table 4's force is the vertical one at (z0, Δy = 0)
        F_em = F_em / p.fringe_at_nominal
    F_z, F_lat = ems.split(p.magnet, F_em, k["gap"], k["dy"])
    return k, F_z, F_lat


def _air_springs(y, p: Params):
    """Forces of the 32 air springs on bogies and cabins: returns per-bogie (Fy, Mz, Fz) and
    per-cabin (Fy, Fz, Mx, Mz)."""
    bog, cab = y["bogie"], y["cabin"]
    ci = jnp.asarray(BOGIE_CABIN)
    xb = jnp.asarray(BOGIE_OFFSETS) - jnp.asarray(CABIN_OFFSETS)[ci]  # bogie in cabin frame
    sx = jnp.array([1.0, 1.0, -1.0, -1.0]) * p.air_x
    sy = jnp.array([1.0, -1.0, 1.0, -1.0]) * p.air_y
    c = cab[ci]  # (8, 8)
    yc, zc, phc, psc = c[:, 0:1], c[:, 1:2], c[:, 2:3], c[:, 3:4]
    yd_c, zd_c, phd_c, psd_c = c[:, 4:5], c[:, 5:6], c[:, 6:7], c[:, 7:8]
    x_c = xb[:, None] + sx[None, :]  # spring x in the cabin frame (8, 4)
    h = p.cabin_height
    cab_y = yc + x_c * psc + h * phc
    cab_yd = yd_c + x_c * psd_c + h * phd_c
    cab_z = zc + sy[None, :] * phc
    cab_zd = zd_c + sy[None, :] * phd_c
    bog_y = bog[:, 0:1] + sx[None, :] * bog[:, 1:2]
    bog_yd = bog[:, 3:4] + sx[None, :] * bog[:, 4:5]
    bog_z, bog_zd = bog[:, 2:3], bog[:, 5:6]
    Fy = -p.k_air_y * (cab_y - bog_y) - p.c_air_y * (cab_yd - bog_yd)  # on the cabin
    Fz = -p.k_air_z * (cab_z - bog_z) - p.c_air_z * (cab_zd - bog_zd)  # on the cabin (deviation)
    bogie = jnp.stack([-Fy.sum(1), -(sx[None, :] * Fy).sum(1), -Fz.sum(1)], axis=1)
    per_b = jnp.stack([Fy.sum(1), Fz.sum(1), (sy[None, :] * Fz + h * Fy).sum(1),
                       (x_c * Fy).sum(1)], axis=1)  # fmt: skip
    cabin = jax.ops.segment_sum(per_b, ci, num_segments=2)
    return bogie, cabin


def _shaker(t, p: Params, shaker: Shaker):
    centres = p.switch.joint_positions()[:-1] + p.switch.segment_lengths / 2
    phase = 2 * jnp.pi * (shaker.f0_hz * t + 0.5 * shaker.rate_hz_s * t**2)
    return centres, shaker.amplitude * jnp.sin(phase) * jnp.ones_like(centres)


def vector_field(t, y, args):
    """dy/dt of the coupled vehicle–switch model at time t [s] (module docstring); ``args =
    drives.Args(params, drive, shaker)`` (a 3-tuple is converted; else ``TypeError``; shaker
    ``None``: none); ``y`` the state dict of the module docstring ([m], [rad], [A], modal [m]
    and rates per second). Source: EMS switch paper eqs. 3–16 (magnets, controller) and
    eqs. 17–21 (modal girders), docs/PAPERS.md §5; the reduced bodies are ours."""
    p, drive, shaker = _args(args)
    k, F_z, F_lat = _forces(t, y, p, drive)
    ib, xp = k["ib"], k["xp"]
    air_b, air_c = _air_springs(y, p)
    seg = lambda v: jax.ops.segment_sum(v, ib, num_segments=N_BOGIES)  # noqa: E731
    Fy_b = seg(F_lat) + air_b[:, 0]
    Mz_b = seg(xp * F_lat) + air_b[:, 1]
    Fz_b = seg(F_z) + air_b[:, 2] - p.bogie_load  # preload of the springs: a quarter cabin
    bog = y["bogie"]
    acc_b = jnp.stack([Fy_b / p.m_bogie, Mz_b / p.Izz_bogie, Fz_b / p.m_bogie], axis=1)
    cab = y["cabin"]
    acc_c = jnp.stack([air_c[:, 0] / p.m_cabin, air_c[:, 1] / p.m_cabin,
                       air_c[:, 2] / p.Ixx_cabin, air_c[:, 3] / p.Izz_cabin], axis=1)  # fmt: skip
    # gap controller per loop: measured gap deviation (mean of its points) and the bogie's
    # vertical acceleration
    ctrl = _controller(p)
    loop = _loop_of_point(p)
    per_loop = N_POINTS // p.n_loops
    gap_l = jax.ops.segment_sum(k["gap"], loop, num_segments=p.n_loops) / per_loop
    gap_rate_l = jax.ops.segment_sum(k["gap_rate"], loop, num_segments=p.n_loops) / per_loop
    bogie_of_loop = np.arange(p.n_loops) // (p.n_loops // N_BOGIES)
    u = jnp.stack([gap_l - p.magnet.z0, acc_b[bogie_of_loop, 2]], axis=1)  # (n_loops, 2)
    xc = y["ctrl"]
    dxc = xc @ ctrl.A.T + u @ ctrl.B.T
    dv = (xc @ ctrl.C.T + u @ ctrl.D.T)[:, 0]
    v = p.magnet.R * p.nominal_current + dv
    di = ems.current_rate(p.magnet, v, y["current"], gap_l, gap_rate_l)
    # girders: magnet reactions (vertical down = +F_z, lateral −F_lat) and the shaker
    Q = k["psi_v"].T @ F_z + k["psi_l"].T @ (-F_lat)
    xs, Fs = _shaker(t, p, shaker)
    Q = Q + girders.modal_forces(p.girders, xs, Fs, "vertical")
    Q = Q + girders.modal_forces(p.girders, xs, Fs, "lateral")
    qdd = girders.modal_vector_field(p.girders, y["q"], y["qdot"], Q)
    return {
        "bogie": jnp.concatenate([bog[:, 3:], acc_b], axis=1),
        "cabin": jnp.concatenate([cab[:, 4:], acc_c], axis=1),
        "current": di,
        "ctrl": dxc,
        "q": y["qdot"],
        "qdot": qdd,
    }


def outputs(t, y, args) -> dict:
    """Per bogie (8,): ``vertical_gap`` (mean of its magnet points) [m], ``lateral_gap_change``
    (the larger |Δy| of its front and rear points, signed) [m], ``lateral_offset_front`` [m],
    ``lateral_offsets`` (8, 2) front and rear [m], ``vertical_gaps`` (8, 2) front and rear [m];
    ``current`` per loop [A] (8 or 16, :attr:`Params.n_loops`); the switch's
    ``deflection_vertical`` / ``deflection_lateral`` at each segment centre [m] and the modal
    coordinates ``q`` [m]. Source: the paper's measured quantities (docs/PAPERS.md §5: vertical
    gap around 8 mm, lateral gap change, switch deflection). ``args`` as :func:`vector_field`."""
    p, drive, _ = _args(args)
    k = _kinematics(t, y, p, drive)
    gap_b = jax.ops.segment_sum(k["gap"], k["ib"], num_segments=N_BOGIES) / 2.0
    dy = k["dy"].reshape(N_BOGIES, 2)
    pick = jnp.argmax(jnp.abs(dy), axis=1)
    centres = p.switch.joint_positions()[:-1] + p.switch.segment_lengths / 2
    return {
        "vertical_gap": gap_b,
        "lateral_gap_change": jnp.take_along_axis(dy, pick[:, None], axis=1)[:, 0],
        "lateral_offset_front": dy[:, 0],
        "lateral_offsets": dy,
        "vertical_gaps": k["gap"].reshape(N_BOGIES, 2),
        "current": y["current"],
        "deflection_vertical": girders.deflection(p.girders, y["q"], centres, "vertical"),
        "deflection_lateral": girders.deflection(p.girders, y["q"], centres, "lateral"),
        "q": y["q"],
    }


def contact_margin(t, y, args):
    """min over all magnet points of (gap − 1 mm, 13.5 mm − |Δy|) [m]: < 0 means magnet–rail
    contact (a ``simulate`` event function). Source: the 13.5 mm lateral contact limit of
    docs/PAPERS.md §5; the 1 mm vertical margin is assumed. ``args`` as :func:`vector_field`."""
    p, drive, _ = _args(args)
    k = _kinematics(t, y, p, drive)
    return jnp.minimum(jnp.min(k["gap"] - 1e-3), jnp.min(13.5e-3 - jnp.abs(k["dy"])))


def crossing(speed, lead=3.0) -> drives.ConstantSpeed:
    """The drive of a crossing (the paper's case 2, 5–25 km/h; docs/PAPERS.md §5): constant
    ``speed`` [m/s] > 0 with the vehicle's front ``lead`` [m] before the switch entry at
    t = 0."""
    check_positive("speed", speed, unit="m/s")  # skipped for traced speeds (vmap)
    return drives.ConstantSpeed(speed, start=-as_float(lead))


def _standing(drive) -> bool:
    if isinstance(drive, drives.Standing):
        return True
    return is_concrete(drive.speed) and float(drive.speed) == 0.0


def run(params: Params, drive, excitation=None, *, t1=None, n_save: int = 801, **simulate_kwargs):
    r"""Simulate the vehicle along ``drive`` with the shaker ``excitation`` (or none) from
    :func:`initial_state`, integrated with diffrax (``simulate``); ``n_save`` saved times,
    outputs of :func:`outputs`.

    - ``t1`` [s]: ``None`` is the natural horizon of a crossing (speed V > 0): until the rear
      has left the switch by 1 m, (−start + 2·12.2 m + switch length + 1 m)/V (the paper's
      case 2, docs/PAPERS.md §5; :func:`crossing` builds the drive). A standing vehicle (e.g. under
      the case-1 shaker) needs ``t1``.
    - Defaults rtol = 1e-5, atol = 1e-8 when moving; rtol = 1e-6, atol = 1e-9 standing (the
      shaker's sweep resolves the girder resonances); max_steps = 400 000. Keyword arguments go
      to :func:`maglev_jax.simulate.simulate`. ``drive.jump_times`` (none at constant speed)
      go to ``jump_ts``.
    """
    p = params
    args = _args((p, drive, excitation))
    standing = _standing(drive)
    if t1 is None:
        if standing:
            raise ValueError("t1 must be given for a standing vehicle (no natural horizon)")
        t1 = (-drive.start + 2 * VEHICLE_HALF_LENGTH + p.switch.length + 1.0) / drive.speed
    kw = dict(rtol=1e-6, atol=1e-9) if standing else dict(rtol=1e-5, atol=1e-8)
    kw["max_steps"] = 400_000
    if drive.jump_times:
        kw["jump_ts"] = jnp.asarray(drive.jump_times)
    kw.update(simulate_kwargs)
    return simulate(vector_field, initial_state(p, drive), t1, args=args, n_save=n_save,
                    outputs=outputs, **kw)  # fmt: skip


def equilibrium(params: Params, drive, *, newton_steps: int = 12) -> dict:
    """The standing vehicle's equilibrium on the (deflected) switch: Newton's method
    (optimistix) on the vector field from :func:`initial_state`, a fixed ``newton_steps``
    iterations (quadratic convergence: the residual is ~1e-11 after 6). Returns the state dict
    ([m], [rad], [A], modal [m] and rates, as :func:`initial_state`); differentiable in
    ``params`` (implicit function theorem).
    Source: our model's statics (docs/PAPERS.md §5)."""
    import optimistix as optx
    from jax.flatten_util import ravel_pytree

    if not _standing(drive):
        raise ValueError("equilibrium needs a standing vehicle (drives.Standing or speed 0)")
    y0 = initial_state(params, drive)
    flat, unravel = ravel_pytree(y0)

    def residual(x, _):
        return ravel_pytree(vector_field(0.0, unravel(x), (params, drive, None)))[0]

    solver = optx.Newton(rtol=0.0, atol=0.0)  # a fixed number of steps, no tolerance test
    sol = optx.root_find(residual, solver, flat, max_steps=newton_steps, throw=False)
    return unravel(sol.value)


def linearize(params: Params, drive, y) -> dict:
    """The standing vehicle's linearisation about the state ``y`` (e.g. :func:`equilibrium`):
    ``A`` = ∂f/∂y [1/s …], ``B`` = ∂f/∂F_a for the shaker's unit pattern (1 N vertically and
    laterally at each segment centre), ``C`` = ∂(outputs)/∂y for the flattened outputs of
    :func:`outputs` (``output_slices`` maps each key to its slice and shape), the ``unravel``
    of the flat state. Forward-mode Jacobians (``jax.jacfwd``). Source: our model (module
    docstring)."""
    from jax.flatten_util import ravel_pytree

    flat, unravel = ravel_pytree(y)

    def f(x, amplitude):
        shaker = Shaker(amplitude=amplitude, f0_hz=0.25, rate_hz_s=0.0)  # sin(2π·0.25·1) = 1
        return ravel_pytree(vector_field(1.0, unravel(x), (params, drive, shaker)))[0]

    o0 = outputs(0.0, y, (params, drive, None))
    slices, start = {}, 0
    for key in OUTPUTS:
        size = int(np.prod(np.shape(o0[key])))
        slices[key] = (slice(start, start + size), tuple(np.shape(o0[key])))
        start += size

    def g(x):
        o = outputs(0.0, unravel(x), (params, drive, None))
        return jnp.concatenate([jnp.ravel(o[key]) for key in OUTPUTS])

    zero = jnp.zeros(())
    return {"A": jax.jacfwd(f, 0)(flat, zero), "B": jax.jacfwd(f, 1)(flat, zero),
            "C": jax.jacfwd(g)(flat), "output_slices": slices, "unravel": unravel}  # fmt: skip


def shaker_response(lin: dict, freqs_hz, amplitude=1e4) -> dict:
    """Steady-state amplitudes of the outputs under the shaker ``amplitude`` [N] at
    ``freqs_hz`` [Hz] from a :func:`linearize` result: |C (jωI − A)⁻¹ B|·F_a per output key,
    each of shape ``(n_freqs,) + output shape`` [output units]: what a slow sweep settles to.
    Source: the linear frequency response of our model (module docstring)."""
    A, B, C = lin["A"], lin["B"].astype(complex), lin["C"]
    eye = jnp.eye(A.shape[0])

    def one(f):  # one LU per frequency in a loop: no batched LAPACK (docs/known-issues.md)
        return jnp.abs(C @ jnp.linalg.solve(2j * jnp.pi * f * eye - A, B))

    H = jax.lax.map(one, jnp.atleast_1d(as_float(freqs_hz))) * as_float(amplitude)
    return {k: H[:, sl].reshape((-1,) + shape) for k, (sl, shape) in lin["output_slices"].items()}
