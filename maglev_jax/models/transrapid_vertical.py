r"""Transrapid vertical dynamics over rigid girders on elastomer bearings (Hägele & Dignath 2008;
docs/PAPERS.md §3): a three-section train at constant speed crosses ``n_girders`` (≥ 3) dynamic
girders between fixed half-infinite guideway parts; the foundation force and torque under the
girder joints.

Bodies and dofs (paper §2.2, eqs. 1–2)
---------------------------------------
- Middle section, in detail (6 dofs, eq. 1 order): four levitation chassis heave z_SG1…4 (front
  first), car body heave z_WK and pitch δ (δ > 0 lifts the front). Nine levitation magnets
  m = 0…8 (front first) on the magnet pitch L (the magnet length, 3.1 m) at
  x_c + (4 − m)L, x_c the section centre: the odd ones (m = 1, 3, 5, 7) sit in chassis 1…4 and
  move rigidly with it; the even ones sit between two chassis at the mean of their neighbours'
  heave (magnets 0 and 8 between a chassis and the end section, whose magnets do not move:
  z = z_SG/2), the paper's kinematics. One air spring–damper per chassis between chassis and
  car body at the chassis position.
- End sections (0 dofs): seven magnets each, continuing the magnet pitch ahead of and behind
  the middle section (23 magnets in all), each a nominal load.
- Girders: :class:`maglev_jax.guideway.girders.RigidGirders` (heave z and pitch β each, on a
  spring–damper bearing at each end; the default), or
  :class:`maglev_jax.guideway.elastic.ElasticGirders` (the same girders and bearings with their
  bending: ``n_modes`` modal coordinates q each, the first mode at 25.6 Hz; docs/PAPERS.md §3:
  the real girder's first bending mode lies near 20–30 Hz; docs/transrapid-elastic-girders.md);
  fixed guideway before joint 0 and after the last joint.

State ``y`` (flat, 2·(6 + n·n_g), n_g = 2 rigid or ``n_modes`` elastic): positions
``[z_SG1..4, z_WK, δ, z_1, β_1, …, z_n, β_n]`` (elastic: ``q_1,1 … q_1,n_g, q_2,1, …``) then their
rates (:func:`state_names`), all deviations from the static equilibrium of the
unloaded guideway and the levitated vehicle (z up [m], angles [rad], modal coordinates [√kg·m]).

Magnet force (paper eq. 3, §2.2.4, §4.3)
----------------------------------------
Magnet i with centre x_i carries the force ``T_i·F_i`` (up on the magnet, down on the guideway),
``F_i = F̄ + c(w̄_i − z_i) + d(ẇ̄_i − ż_i)`` for the middle section's magnets (c = 0.14 kN/mm,
d = 25.98 N·s/mm, the paper's replacement of the gap control) and ``F_i = F̄_end`` for the end
sections' magnets. ``T_i = total_factor(x_i)`` and the shares φ_ig, moment arms μ_ig on each
girder come from :mod:`maglev_jax.magnets.transrapid` (12 poles against the stator slots,
run-on/run-off over one magnet length); Σ_parts φ = T, so a magnet's force passes from girder
to girder continuously and the vector field is C¹ in time — no solver events needed, and the
gradients are those of a smooth ODE. The stator displacement seen by the magnet is the
force-weighted mean ``w̄_i = Σ_g [φ_ig z_g + (φ_ig (x_i − x_cg) + μ_ig) β_g] / T_i`` (so the
force on girder g, ``F_i φ_ig``, is the generalized force of ``T_i F_i`` through w̄: the
coupling is energy-consistent), and ``ẇ̄`` the surface velocity under the moving magnet
(girder rates plus the convective ``v β_g``). The load on girder g is ``Σ_i F_i φ_ig``, its
moment about the girder centre ``Σ_i F_i (φ_ig (x_i − x_cg) + μ_ig)``. Elastic girders: the part
``F_i φ_ig`` acts as two halves at ``x̄ ± σ`` about its centroid ``x̄ = x_i + μ_ig/φ_ig``
(σ = φ_ig σ₀, σ₀ the magnet line load's standard deviation) on the mode shapes Ψ: the same
force-weighted mean ``w̄_i = Σ_g P_ig q_g / T_i``, rate ``Σ_g [P_ig q̇_g + v P'_ig q_g] / T_i``,
which for the rigid shapes (1 and x − x_c) is the rigid model's coupling exactly
(:func:`maglev_jax.guideway.elastic.modal_loads`).

Values (paper / docs/PAPERS.md §3 or assumed; the paper gives no masses or inertias)
-------------------------------------------------------------------------------
- c_magnet = 1.4e5 N/m, d_magnet = 2.598e4 N·s/m per magnet: paper §2.2.4.
- Middle section 60 t (docs/PAPERS.md §3: max 65 t; 60 t makes the bearing stiffness from the
  40 µm compression give 63 Hz): car body 42 t, four chassis of 2.5 t, magnets (a left–right
  pair in the 2-D model) 1.0 t each, eight magnet masses counted to the section (the outer
  two magnets are half the end sections'). F̄ = 60 t·g/8 = 73.6 kN per magnet (all nine: the
  two shared magnets' middle half carries F̄/2, as for any between-magnet).
- End-section magnets: F̄_end = 0.9 F̄ (assumed: the paper's Fig. 12 shows the heavier middle
  section).
- Car body pitch inertia m_WK·ℓ_s²/12 with the section length ℓ_s = 24.8 m = 8 L (uniform box,
  assumed).
- Air springs: k = 2.65e5 N/m, d = 2.1e4 N·s/m per chassis (assumed: the car body alone on
  its four air springs at 0.8 Hz, ζ = 0.2; with the soft magnet law in series the car body's
  heave and pitch modes are at 0.50 and 0.54 Hz, "below 1 Hz" as §2.1.1, and the chassis
  modes at 1.7–1.8 Hz, 64–72 % damped by the magnet law).
- Girders: :meth:`RigidGirders.transrapid <maglev_jax.guideway.girders.RigidGirders.transrapid>`
  (9.3 m, 35 t, k from 40 µm under the middle section's 3 magnet loads, 63.2 / 100.0 Hz, 5 %
  bearing damping).
- Magnet geometry and force tables: :meth:`MagnetGeometry.transrapid
  <maglev_jax.magnets.transrapid.MagnetGeometry.transrapid>`.

Foundation loads (paper §2.2.3, §4.4, §5.2)
-------------------------------------------
Foundation j (under internal joint j) carries girder j−1's front and girder j's rear bearing:
force = their compressive forces' sum (girder dead weight included) and torque = their moment
about the joint (:func:`maglev_jax.guideway.girders.foundation_loads`). Normalisation
(:func:`reference_loads`): F0 = the foundation force in the static equilibrium of the
unloaded guideway (two half girders, m_g·g), M0 = the torque when the train's middle section
covers one girder of the pair and the other carries nothing, e·F̄ℓ/(2L) (e = ℓ/2 − a).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives
from .._checks import as_float, check_positive, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..guideway import elastic as el
from ..guideway import girders as gi
from ..magnets import transrapid as mt
from ..simulate import simulate

__all__ = [
    "Params",
    "KIND",
    "OUTPUTS",
    "state_names",
    "vector_field",
    "outputs",
    "initial_state",
    "magnet_positions",
    "static_state",
    "pass_span",
    "crossing",
    "run",
    "reference_loads",
    "band_rms",
    "vibration_amplitudes",
    "heave_frequency_hz",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
#: Keys of :func:`outputs`.
OUTPUTS = ("foundation_force", "foundation_torque", "bearing_forces", "bearing_deflection",
           "girder_heave", "girder_pitch", "girder_load", "girder_moment", "magnet_force",
           "gap_change", "chassis_heave", "carbody_heave", "carbody_pitch", "position")  # fmt: skip
N_FRONT_END = 7
N_MIDDLE = 9
N_REAR_END = 7
N_CHASSIS = 4
N_VEHICLE_DOFS = 6
#: Magnet offsets from the middle section's centre in magnet lengths, front first (23).
MAGNET_OFFSETS = tuple(float(n) for n in range(11, -12, -1))
_MIDDLE = slice(N_FRONT_END, N_FRONT_END + N_MIDDLE)
#: Chassis offsets from the section centre in magnet lengths (chassis k holds magnet 2k+1).
CHASSIS_OFFSETS = (3.0, 1.0, -1.0, -3.0)

# Kinematics of the nine middle magnets on the four chassis heaves: z_mag = J z_SG.
_J = np.zeros((N_MIDDLE, N_CHASSIS))
for _k in range(N_CHASSIS):
    _J[2 * _k + 1, _k] = 1.0
    _J[2 * _k, _k] = 0.5
    _J[2 * _k + 2, _k] = 0.5
# the chassis mass matrix m_SG·I + m_TM·JᵀJ is diagonalised once: JᵀJ = V Λ Vᵀ
_JTJ_EIG, _JTJ_VEC = np.linalg.eigh(_J.T @ _J)


def _elastic(g) -> bool:
    return isinstance(g, el.ElasticGirders)


def _girder_dofs(g) -> int:
    """Degrees of freedom per girder: heave and pitch (rigid) or the modes kept (elastic)."""
    return g.n_modes if _elastic(g) else 2


def state_names(params=3) -> tuple[str, ...]:
    r"""Names of the state entries for the girders of ``params`` (a :class:`Params`, or the
    number of rigid girders, default 3): positions ``z_SG1..4, z_WK`` [m],
    ``delta`` [rad], ``z_FW1, beta1, …`` [m, rad] (elastic girders: ``q1_1, …, q1_n, q2_1, …``
    [√kg·m], girder then mode), then the rates ``…_dot`` [m/s, rad/s]. Source:
    paper eqs. 1–2 (y_FZ, y_FW)."""
    g = None if isinstance(params, int) else params.girders
    n_girders = params if g is None else g.n_girders
    pos = ["z_SG1", "z_SG2", "z_SG3", "z_SG4", "z_WK", "delta"]
    for i in range(1, n_girders + 1):
        if g is not None and _elastic(g):
            pos += [f"q{i}_{j}" for j in range(1, g.n_modes + 1)]
        else:
            pos += [f"z_FW{i}", f"beta{i}"]
    return tuple(pos) + tuple(f"{n}_dot" for n in pos)


#: State names for three girders (positions then rates): z_SG1..4, z_WK, delta [m, rad], the
#: girders' z_FW1, beta1, ... and the rates "..._dot".
STATE_NAMES = state_names(3)


class Params(ParamModule):
    r"""Middle section, end-section loads, magnets, air springs and girders. Source: docs/PAPERS.md
    §3 and paper §2.2.4 where given, otherwise assumed (module docstring, per value). Masses
    [kg], inertia [kg·m²], stiffness [N/m], damping [N·s/m], forces [N], lengths [m].

    Concrete values are validated (``ValueError`` naming the field and its range): masses,
    inertia, stiffnesses, ``end_magnet_load``, ``section_length`` and ``gravity`` finite and
    > 0; damping ≥ 0; and the middle section's magnet layout (eight magnet lengths) must fit in
    ``section_length``.

    Fields:
    """

    tables: mt.ForceTables
    """Force/torque tables of one magnet (:func:`maglev_jax.magnets.transrapid.build_tables`),
    factors [-] and moment arms [m]."""
    girders: gi.RigidGirders | el.ElasticGirders
    """The dynamic girders on their bearings (lengths [m], mass [kg], bearings [N/m, N·s/m]):
    rigid (default) or elastic (``ElasticGirders.transrapid()``)."""
    m_carbody: jax.Array = eqx.field(converter=as_float)
    """Car body mass of the middle section [kg] (assumed: 42 t)."""
    I_carbody: jax.Array = eqx.field(converter=as_float)
    """Car body pitch inertia [kg·m²] (assumed: uniform 24.8 m box, m ℓ_s²/12)."""
    m_chassis: jax.Array = eqx.field(converter=as_float)
    """Mass of one levitation chassis, left and right [kg] (assumed: 2.5 t)."""
    m_magnet: jax.Array = eqx.field(converter=as_float)
    """Mass of one levitation magnet pair [kg] (assumed: 1.0 t)."""
    k_air: jax.Array = eqx.field(converter=as_float)
    """Air-spring stiffness per chassis [N/m] (assumed: car body on air springs at 0.8 Hz)."""
    d_air: jax.Array = eqx.field(converter=as_float)
    """Air-spring damping per chassis [N·s/m] (assumed: ζ = 0.2)."""
    c_magnet: jax.Array = eqx.field(converter=as_float)
    """Magnet spring constant c [N/m] (paper §2.2.4: 0.14 kN/mm)."""
    d_magnet: jax.Array = eqx.field(converter=as_float)
    """Magnet damping constant d [N·s/m] (paper §2.2.4: 25.98 N·s/mm)."""
    end_magnet_load: jax.Array = eqx.field(converter=as_float)
    """Nominal force of an end-section magnet [N] (assumed: 0.9 × the middle's)."""
    section_length: jax.Array = eqx.field(converter=as_float)
    """Middle-section length [m] (assumed: eight magnet lengths, 24.8 m; docs/PAPERS.md §3)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """Gravitational acceleration g [m/s²] (standard)."""

    def __check_init__(self):
        for name, unit in (("m_carbody", "kg"), ("I_carbody", "kg·m²"), ("m_chassis", "kg"),
                           ("m_magnet", "kg"), ("k_air", "N/m"), ("c_magnet", "N/m"),
                           ("end_magnet_load", "N"), ("section_length", "m"),
                           ("gravity", "m/s²")):  # fmt: skip
            check_positive(name, getattr(self, name), unit=unit)
        check_positive("d_air", self.d_air, allow_zero=True, unit="N·s/m")
        check_positive("d_magnet", self.d_magnet, allow_zero=True, unit="N·s/m")
        if is_concrete((self.tables.length, self.section_length)):
            layout = 8.0 * float(np.max(np.asarray(self.tables.length)))
            sec = float(np.min(np.asarray(self.section_length)))
            if layout > sec * (1 + 1e-9):
                raise ValueError(
                    f"section_length must be >= the middle section's magnet layout, eight "
                    f"magnet lengths = {layout:g} m; got {sec:g} m (magnet layout longer than "
                    "the section)"
                )

    @classmethod
    def transrapid(cls, *, geometry: mt.MagnetGeometry | None = None, **overrides) -> Params:
        """The paper's vehicle and guideway with our assumed values (module docstring): a 60 t
        middle section over three 9.3 m girders on 40 µm bearings. ``geometry`` sets the magnet
        geometry of the force tables. Keyword overrides replace fields (e.g. ``girders=``)."""
        geometry = mt.MagnetGeometry.transrapid() if geometry is None else geometry
        tables = mt.build_tables(geometry)
        m_carbody, m_chassis, m_magnet, g = 42e3, 2.5e3, 1.0e3, STANDARD_GRAVITY
        f_bar = (m_carbody + 4 * m_chassis + 8 * m_magnet) * g / 8
        f_car_hz, zeta_air = 0.8, 0.2
        k_air = m_carbody * (2 * np.pi * f_car_hz) ** 2 / 4
        d_air = 2 * zeta_air * np.sqrt(k_air * m_carbody / 4)
        length = 8 * float(geometry.length)
        values = dict(
            tables=tables,
            girders=gi.RigidGirders.transrapid(full_load=3 * f_bar),
            m_carbody=m_carbody,
            I_carbody=m_carbody * length**2 / 12,
            m_chassis=m_chassis,
            m_magnet=m_magnet,
            k_air=k_air,
            d_air=d_air,
            c_magnet=0.14e6,
            d_magnet=25.98e3,
            end_magnet_load=0.9 * f_bar,
            section_length=length,
            gravity=g,
        )
        return cls(**{**values, **overrides})

    @property
    def nominal_magnet_force(self) -> jax.Array:
        """F̄ [N]: the middle section's weight over its eight magnet-equivalents."""
        return (self.m_carbody + 4 * self.m_chassis + 8 * self.m_magnet) * self.gravity / 8

    @property
    def middle_section_mass(self) -> jax.Array:
        """Middle-section mass counted to its eight magnet lengths [kg]."""
        return self.m_carbody + 4 * self.m_chassis + 8 * self.m_magnet


def _args(args) -> drives.Args:
    return drives.check_args(args, "transrapid_vertical", Params, drives=(drives.ConstantSpeed,))


def magnet_positions(p: Params, x_centre) -> jax.Array:
    r"""Centres of the 23 magnets [m], front first, for the middle section's centre at
    ``x_centre`` [m] (the magnets on the magnet pitch L, the middle section's nine at offsets
    4L … −4L). Source: paper §2.2.1 and §4.4 (23 magnets; docs/PAPERS.md §3)."""
    return as_float(x_centre) + p.tables.length * jnp.asarray(MAGNET_OFFSETS)


def _kinematic_shares(p: Params, x_centre):
    """Magnet positions, total factors T (23,), shares φ (23, n) and moment arms about the
    girder centres (23, n)."""
    g = p.girders
    x_i = magnet_positions(p, x_centre)
    joints = g.joint_positions()
    A, B = mt.joint_share(p.tables, x_i[:, None], joints[None, :])
    phi = A[:, :-1] - A[:, 1:]
    mu = B[:, :-1] - B[:, 1:]
    arm = phi * (x_i[:, None] - g.centres()[None, :]) + mu
    T = mt.total_factor(p.tables, x_i)
    return x_i, T, phi, arm, mu


def _load_spread(tables: mt.ForceTables) -> jax.Array:
    """Standard deviation σ₀ [m] of one magnet's line load about its centre, from the first-moment
    table R₀(s) = ∫_{−s}^∞ q₀ξ dξ: σ₀² = −∫ s dR₀ (trapezoidal on the table grid)."""
    s = tables.s0 + tables.ds * jnp.arange(tables.values.shape[0])
    r0 = tables.values[:, 3]
    s_mid = 0.5 * (s[1:] + s[:-1])
    return jnp.sqrt(-jnp.sum(s_mid * jnp.diff(r0)))


def _n_pos(p: Params) -> int:
    return N_VEHICLE_DOFS + p.girders.n_girders * _girder_dofs(p.girders)


def _unpack(p: Params, y):
    """Positions, rates and the girder blocks (n_girders, dofs) of positions and rates."""
    g = p.girders
    npos = _n_pos(p)
    pos, vel = y[:npos], y[npos:]
    shape = (g.n_girders, _girder_dofs(g))
    return pos, vel, pos[N_VEHICLE_DOFS:].reshape(shape), vel[N_VEHICLE_DOFS:].reshape(shape)


def _forces(p: Params, x_centre, speed, y):
    """Everything the vector field and the outputs need."""
    pos, vel, G, Gd = _unpack(p, y)
    x_i, T, phi, arm, mu = _kinematic_shares(p, x_centre)
    J = jnp.asarray(_J)
    z_sg, zd_sg = pos[:N_CHASSIS], vel[:N_CHASSIS]
    T_mid, phi_mid, arm_mid = T[_MIDDLE], phi[_MIDDLE], arm[_MIDDLE]
    if _elastic(p.girders):
        spread = jnp.abs(phi) * _load_spread(p.tables)
        x_b = jnp.broadcast_to(x_i[:, None], phi.shape)
        P, dP = el.modal_loads(p.girders, x_b, phi, mu, spread)
        P_mid, dP_mid = P[_MIDDLE], dP[_MIDDLE]
        w_bar = jnp.einsum("igj,gj->i", P_mid, G) / T_mid
        w_bar_dot = (jnp.einsum("igj,gj->i", P_mid, Gd)
                     + speed * jnp.einsum("igj,gj->i", dP_mid, G)) / T_mid  # fmt: skip
        z_g = b_g = zd_g = bd_g = None
    else:
        z_g, b_g, zd_g, bd_g = G[:, 0], G[:, 1], Gd[:, 0], Gd[:, 1]
        w_bar = (phi_mid @ z_g + arm_mid @ b_g) / T_mid
        w_bar_dot = (phi_mid @ (zd_g + speed * b_g) + arm_mid @ bd_g) / T_mid
    gap_change = w_bar - J @ z_sg
    gap_rate = w_bar_dot - J @ zd_sg
    f_bar = p.nominal_magnet_force
    base_mid = f_bar + p.c_magnet * gap_change + p.d_magnet * gap_rate
    end = jnp.full((N_FRONT_END,), 1.0) * p.end_magnet_load
    base = jnp.concatenate([end, base_mid, end])  # (23,) before the position factor
    load = base @ phi  # downward load on each girder
    moment = base @ arm
    modal = -jnp.einsum("i,igj->gj", base, P) if _elastic(p.girders) else None
    return {
        "G": G,
        "Gd": Gd,
        "modal_force": modal,
        "x_i": x_i,
        "T": T,
        "base_mid": base_mid,
        "magnet_force": T_mid * base_mid,
        "gap_change": gap_change,
        "load": load,
        "moment": moment,
        "z_g": z_g,
        "b_g": b_g,
        "zd_g": zd_g,
        "bd_g": bd_g,
    }


def _rhs(p: Params, x_centre, speed, y):
    pos, vel = _unpack(p, y)[:2]
    f = _forces(p, x_centre, speed, y)
    g = p.girders
    J = jnp.asarray(_J)
    # air springs at the chassis positions (upward on the car body)
    x_k = p.tables.length * jnp.asarray(CHASSIS_OFFSETS)
    z_sg, z_wk, delta = pos[:N_CHASSIS], pos[4], pos[5]
    zd_sg, zd_wk, deltad = vel[:N_CHASSIS], vel[4], vel[5]
    air = p.k_air * (z_sg - z_wk - x_k * delta) + p.d_air * (zd_sg - zd_wk - x_k * deltad)
    # chassis: magnet forces through the kinematics, minus their nominal (the weights cancel)
    q_sg = J.T @ (f["magnet_force"] - p.nominal_magnet_force) - air
    lam = jnp.asarray(_JTJ_EIG)
    V = jnp.asarray(_JTJ_VEC)
    acc_sg = V @ ((V.T @ q_sg) / (p.m_chassis + p.m_magnet * lam))
    acc_wk = jnp.sum(air) / p.m_carbody
    acc_delta = jnp.sum(x_k * air) / p.I_carbody
    if _elastic(g):
        acc_g = el.accelerations(g, f["G"], f["Gd"], f["modal_force"]).reshape(-1)
    else:
        zdd, bdd = gi.rigid_accelerations(
            g, f["z_g"], f["b_g"], f["zd_g"], f["bd_g"], f["load"], f["moment"]
        )
        acc_g = jnp.stack([zdd, bdd], axis=1).reshape(-1)
    acc = jnp.concatenate([acc_sg, jnp.stack([acc_wk, acc_delta]), acc_g])
    return jnp.concatenate([vel, acc])


def vector_field(t, y, args):
    r"""dy/dt [m/s, m/s², rad/s, rad/s²] of the coupled train–girder model (module docstring)
    at time ``t`` [s]; ``args = drives.Args(params, drive, None)`` (a 3-tuple is converted;
    else ``TypeError``), ``drive`` a ``drives.ConstantSpeed`` whose ``start`` is the middle
    section's centre at t = 0 (the paper's constant speed: a ``TakeOff`` is refused). Source:
    paper eqs. 3, 13–14 (Newton–Euler of the middle section, rigid girders; elastic girders by
    mode superposition), docs/PAPERS.md §3."""
    p, drive, _ = _args(args)
    return _rhs(p, drive.position(t), drive.speed, y)


def outputs(t, y, args) -> dict:
    r"""Named outputs at time ``t`` [s]: ``foundation_force`` [N] and ``foundation_torque``
    [N·m] (n−1 internal foundations), ``bearing_forces`` [N] and ``bearing_deflection`` [m]
    (upward, n × 2: rear, front; elastic girders: by the mode-acceleration method,
    :func:`maglev_jax.guideway.elastic.bearing_forces_mode_acceleration`), ``girder_heave`` [m]
    and ``girder_pitch`` [rad] (the girder
    centre's displacement and slope: z and β of a rigid girder; with bending for an elastic
    one), ``girder_load`` [N] and ``girder_moment`` [N·m] (n,), ``magnet_force``
    [N] and ``gap_change`` [m] of the nine middle magnets, ``chassis_heave`` [m] (4,),
    ``carbody_heave`` [m], ``carbody_pitch`` [rad], ``position`` [m] (middle-section centre).
    ``args`` as :func:`vector_field`. Source: paper §2.2.3, §4.4 (docs/PAPERS.md §3)."""
    p, drive, _ = _args(args)
    x_c = drive.position(t)
    f = _forces(p, x_c, drive.speed, y)
    g = p.girders
    pos = y[: _n_pos(p)]
    if _elastic(g):
        fb = el.bearing_forces_mode_acceleration(g, f["G"], f["Gd"], f["modal_force"],
                                                 f["load"], f["moment"])  # fmt: skip
        wb = (0.5 * g.mass * g.gravity - fb - g.bearing_damping
              * el.bearing_deflections(g, f["Gd"])) / g.bearing_stiffness  # fmt: skip
        psi, dpsi = el.shapes(g, 0.5 * g.length)
        heave, pitch = f["G"] @ psi, f["G"] @ dpsi
    else:
        fb = gi.rigid_bearing_forces(g, f["z_g"], f["b_g"], f["zd_g"], f["bd_g"])
        wb = gi.rigid_bearing_deflections(g, f["z_g"], f["b_g"])
        heave, pitch = f["z_g"], f["b_g"]
    force, torque = gi.foundation_loads(g, fb)  # uses length and bearing_offset only
    return {
        "foundation_force": force,
        "foundation_torque": torque,
        "bearing_forces": fb,
        "bearing_deflection": wb,
        "girder_heave": heave,
        "girder_pitch": pitch,
        "girder_load": f["load"],
        "girder_moment": f["moment"],
        "magnet_force": f["magnet_force"],
        "gap_change": f["gap_change"],
        "chassis_heave": pos[:N_CHASSIS],
        "carbody_heave": pos[4],
        "carbody_pitch": pos[5],
        "position": x_c,
    }


def initial_state(params: Params, drive, excitation=None) -> jax.Array:
    r"""The static equilibrium of the unloaded guideway and the levitated vehicle: zeros
    [m, rad, m/s, rad/s], shape (2·(6 + n·n_g),) (module docstring), whatever the drive (the
    train starts off the dynamic girders: :func:`crossing`, :func:`pass_span`). Source: the
    coordinates' definition (paper §3.3)."""
    p = params
    _args((p, drive, excitation))
    return jnp.zeros(2 * _n_pos(p))


@jax.jit
def static_state(p: Params, x_centre) -> jax.Array:
    r"""Static equilibrium state [m, rad] (rates zero) with the middle section's centre frozen
    at ``x_centre`` [m]: the vector field is affine in the state at a fixed position, so the
    positions solve K q = f (its Jacobian by ``jax.jacfwd``). Source: paper eq. 14 with
    η̈ = η̇ = 0."""
    n = _n_pos(p)

    def acc(q):
        return _rhs(p, x_centre, 0.0, jnp.concatenate([q, jnp.zeros(n)]))[n:]

    q0 = jnp.zeros(n)
    K = jax.jacfwd(acc)(q0)
    q = jnp.linalg.solve(K, -acc(q0))
    q = q - jnp.linalg.solve(K, acc(q))  # one refinement: the rows' scales differ by 1e4
    return jnp.concatenate([q, jnp.zeros(n)])


def pass_span(p: Params) -> tuple[jax.Array, jax.Array]:
    r"""Middle-section centre positions [m] at the start and the end of a full pass: from the
    front magnet one table half-width (L/2 + margin) before joint 0 (no load on the dynamic
    girders) to the rear magnet the same distance past the last joint. Source: paper §4.4
    (the train crosses all dynamic girders from and onto the fixed parts)."""
    joints = p.girders.joint_positions()
    reach = -as_float(p.tables.s0)  # a magnet's influence ends this far from its centre
    front = p.tables.length * MAGNET_OFFSETS[0]
    return joints[0] - front - reach, joints[-1] + front + reach


def crossing(p: Params, speed) -> drives.ConstantSpeed:
    r"""The drive of one full pass (:func:`pass_span`) at constant ``speed`` [m/s] > 0: the
    middle section's centre starts where the front magnet is still off the dynamic girders.
    Source: paper §4.4 (the train crosses all dynamic girders from and onto the fixed parts)."""
    check_positive("speed", speed, unit="m/s")  # skipped for traced speeds (vmap)
    return drives.ConstantSpeed(speed, start=pass_span(p)[0])


def run(params: Params, drive, excitation=None, *, t1=None, n_save: int = 4096, settle=None,
        **simulate_kwargs):  # fmt: skip
    r"""Simulate the train along ``drive`` (a ``ConstantSpeed`` at v > 0; :func:`crossing`
    gives one full pass) from :func:`initial_state` to ``t1`` [s]. ``t1=None``: until the
    rear magnet has left the last girder (the end of :func:`pass_span`), followed by
    ``settle`` [s] more (the last girder's free vibration decays; ``None``: 0.3 s for rigid
    girders, six heave time constants 1/(ζω) at 5 % damping, and 1.0 s for elastic ones, three
    time constants of the Transrapid preset's first mode, 25.6 Hz at 2 %). Saved at ``n_save``
    equally spaced times; returns a :class:`~maglev_jax.simulate.Trajectory` with
    :func:`outputs`. Explicit Tsit5 with the PID controller (rtol 1e-6, atol 1e-12 by default:
    the state is µm-sized; keyword arguments go to :func:`~maglev_jax.simulate.simulate`;
    ``drive.jump_times``, none at constant speed, to ``jump_ts``). ``vmap``-able over the speed
    and the parameters. Source: paper §4.4, §5 (one transfer of the train)."""
    p = params
    args = _args((p, drive, excitation))
    check_positive("drive.speed", drive.speed, unit="m/s")  # skipped for traced speeds (vmap)
    if t1 is None:
        if settle is None:
            settle = 1.0 if _elastic(p.girders) else 0.3
        check_positive("settle", settle, allow_zero=True, unit="s")
        t1 = (pass_span(p)[1] - drive.start) / drive.speed + settle
    kw = dict(rtol=1e-6, atol=1e-12, max_steps=200_000)
    if drive.jump_times:
        kw["jump_ts"] = jnp.asarray(drive.jump_times)
    kw.update(simulate_kwargs)
    return simulate(vector_field, initial_state(p, drive), t1, args=args, n_save=n_save,
                    outputs=outputs, **kw)  # fmt: skip


def reference_loads(p: Params) -> tuple[jax.Array, jax.Array]:
    r"""The paper's normalisation (§5.2) ``(F0 [N], M0 [N·m])``: F0 = the foundation force in the
    static equilibrium of the unloaded guideway (two half girders: m_g g); M0 = the torque with
    the middle section covering one girder of the pair and the other unloaded,
    e·F̄ℓ/(2L) (e = ℓ/2 − a the bearing lever about the joint, F̄ℓ/L the section's load on a
    girder). Source: paper §5.2 (definitions of F0 and M0; the values are ours)."""
    g = p.girders
    lever = 0.5 * g.length - g.bearing_offset
    load = p.nominal_magnet_force * g.length / p.tables.length
    return g.mass * g.gravity, lever * load / 2


def band_rms(signal, sample_rate, f_low, f_high) -> jax.Array:
    r"""RMS of ``signal`` (any unit; returned in the same unit) over its record after an ideal
    FFT band-pass to [``f_low``, ``f_high``] [Hz], for samples at ``sample_rate`` [Hz]:
    ``sqrt(2 Σ_band |X_k|²)/N`` with X the DFT of the mean-free record (Parseval). No window: a
    full pass starts and ends at rest, so the record's periodic extension is continuous.
    Differentiable in ``signal`` (jnp). Source: Parseval's theorem for the DFT (our measure of
    the paper's band-filtered amplitudes, Figs. 10–11 and 14)."""
    x = as_float(signal)
    X = jnp.fft.rfft(x - jnp.mean(x))
    f = jnp.fft.rfftfreq(x.shape[0]) * sample_rate
    inband = (f >= f_low) & (f <= f_high)
    return jnp.sqrt(2.0 * jnp.sum(jnp.where(inband, jnp.abs(X) ** 2, 0.0))) / x.shape[0]


def vibration_amplitudes(p: Params, traj, speed, *, band: float = 0.1, foundation: int = 0):
    r"""Band RMS amplitudes (:func:`band_rms`) of a pass ``traj`` (from :func:`run` at
    ``speed`` [m/s]) at the magnet period (λ = L, band ±``band`` [-] relative around v/λ), the
    pole period (λ = τ_p, same band) and the magnet period's harmonic nearest the girders' heave
    eigenfrequency (n·v/L with n = round(f_heave·L/v), f_heave = :func:`heave_frequency_hz`,
    25.6 Hz for the elastic preset, band (n ± ½)·v/L): ``force_*`` [N] and
    ``torque_*`` [N·m] of internal foundation ``foundation``, ``pitch_*`` [rad] and ``heave_*``
    [m] of the middle girder. Returns a dict with keys ``{force, torque, pitch, heave}_{magnet,
    pole, magnet_harmonic}``. The magnet period's fundamental (7–11 Hz at 80–120 km/h) reaches
    the 63/100 Hz girders quasi-statically, so bearing damping hardly changes it; its harmonic
    near the heave mode is where the damping acts. Source: paper §5.4, Figs. 13–14 (amplitudes
    at the magnet and pole periods and their multiples, larger near the rigid eigenfrequencies).
    """
    fs = (traj.ts.shape[0] - 1) / (traj.ts[-1] - traj.ts[0])
    mid = p.girders.n_girders // 2
    signals = {
        "force": traj.outputs["foundation_force"][:, foundation],
        "torque": traj.outputs["foundation_torque"][:, foundation],
        "pitch": traj.outputs["girder_pitch"][:, mid],
        "heave": traj.outputs["girder_heave"][:, mid],
    }
    out = {}
    for period, lam in (("magnet", p.tables.length), ("pole", p.tables.pole_pitch)):
        f0 = speed / lam
        for name, x in signals.items():
            out[f"{name}_{period}"] = band_rms(x, fs, (1 - band) * f0, (1 + band) * f0)
    f_m = speed / p.tables.length
    n = jnp.maximum(jnp.round(heave_frequency_hz(p.girders) / f_m), 1.0)
    for name, x in signals.items():
        out[f"{name}_magnet_harmonic"] = band_rms(x, fs, (n - 0.5) * f_m, (n + 0.5) * f_m)
    return out


def heave_frequency_hz(girders) -> jax.Array:
    r"""The girders' heave eigenfrequency [Hz]: √(2k/m)/2π of rigid girders, or the frequency
    of the elastic girder's mode with the largest effective mass (its first bending mode for the
    Transrapid preset, :func:`maglev_jax.guideway.elastic.heave_mode`). Source: docs/PAPERS.md
    §3 (63 Hz rigid; 20–30 Hz bending)."""
    if _elastic(girders):
        return el.natural_frequencies_hz(girders)[el.heave_mode(girders)]
    return gi.rigid_natural_frequencies_hz(girders)[0]
