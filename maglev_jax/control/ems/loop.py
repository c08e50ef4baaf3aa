"""The EMS gap controller (observer and state feedback), the single magnet's linear loop, and the
magnet with its controller as a block of a larger model (``maglev_jax.control.ems``, whose
docstring has the equations; EMS switch paper eqs. 3–16, Table 4, docs/PAPERS.md §5)."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ... import lti
from ..._checks import as_float, check_positive
from ..._params import ParamModule
from ...constants import STANDARD_GRAVITY
from ...magnets import ems as magnet_ems
from ...magnets.ems import EMSMagnetParams

__all__ = [
    "BLOCK_STATES",
    "LOOP_INPUTS",
    "LOOP_OUTPUTS",
    "OBSERVER_OUTPUTS",
    "PLANT_STATES",
    "STATES",
    "STATES_CTRL",
    "VEHICLE_MASSES",
    "ControllerParams",
    "EMSBlock",
    "controller",
    "equilibrium_current",
    "feedback_gains",
    "loop_gain",
    "magnet_mass_share",
    "observer",
    "single_magnet_loop",
    "static_stiffness",
]

#: Table 2 masses [kg] of the Korean urban maglev (EMS switch paper).
VEHICLE_MASSES = {
    "cabin": 1.8e4,
    "bogie_side_frame": 6.6e2,
    "electromagnet": 1.3e2,
    "sliding_table": 1.1e1,
    "traction_rod": 1.1e1,
    "anti_roll_beam": 4.2,
    "anti_roll_beam_rod": 9.0e-2,
}

PLANT_STATES = ("magnet_disp", "magnet_vel", "flux_linkage")
STATES_CTRL = ("acc_lowpass", "abs_disp_est", "abs_vel_est", "gap_est", "gap_rate_est")
#: The states an :class:`EMSBlock` owns: the flux linkage ψ [Wb] and the controller's.
BLOCK_STATES = ("flux_linkage",) + STATES_CTRL
#: The states of the single-magnet model (:func:`vector_field`).
STATES = PLANT_STATES + STATES_CTRL
CTRL_INPUTS = ("gap", "magnet_acc")
OBSERVER_OUTPUTS = ("magnet_acc_est", "abs_vel_est", "abs_disp_est", "gap_rate_est", "gap_est")
LOOP_INPUTS = ("rail", "force")
LOOP_OUTPUTS = ("gap", "magnet_acc", "current", "voltage")


class ControllerParams(ParamModule):
    r"""Gains, observer constants and gain scaling of the gap controller (Table 4; module
    docstring). Every field is a float array.

    Concrete values are validated (``ValueError`` naming the field): gains finite and ≥ 0;
    time constants, damping ratios and the two scales > 0. Traced values are not.
    """

    K_zpp: jax.Array = eqx.field(converter=as_float)
    """Absolute-acceleration gain [-] (Table 4: 4)."""
    K_zp: jax.Array = eqx.field(converter=as_float)
    """Absolute-velocity gain [-] (Table 4: 40)."""
    K_z: jax.Array = eqx.field(converter=as_float)
    """Absolute-displacement gain [-] (Table 4: unreadable "7"/"τ"; assumed 7)."""
    K_gp: jax.Array = eqx.field(converter=as_float)
    """Gap-rate gain [-] (Table 4: 40)."""
    K_g: jax.Array = eqx.field(converter=as_float)
    """Gap gain [-] (Table 4: unreadable "7"/"τ"; assumed 7)."""
    T1: jax.Array = eqx.field(converter=as_float)
    """Complementary-filter time constant [s] (Table 4: 0.2)."""
    T2: jax.Array = eqx.field(converter=as_float)
    """Observer time constant [s] (Table 4: 0.01; unused in our reading)."""
    T3: jax.Array = eqx.field(converter=as_float)
    """Accelerometer high-pass time constant [s] (Table 4: 0.3127)."""
    T4: jax.Array = eqx.field(converter=as_float)
    """Gap-filter time constant [s] (Table 4: 0.00022)."""
    T5: jax.Array = eqx.field(converter=as_float)
    """Observer time constant [s] (Table 4: 0.02; unused in our reading)."""
    V1: jax.Array = eqx.field(converter=as_float)
    """Complementary-filter damping ratio [-] (Table 4: 1.3)."""
    V2: jax.Array = eqx.field(converter=as_float)
    """Gap-filter damping ratio [-] (Table 4: 1.0)."""
    V3: jax.Array = eqx.field(converter=as_float)
    """Observer damping ratio [-] (Table 4: 0.2; unused in our reading)."""
    volts_per_metre: jax.Array = eqx.field(converter=as_float)
    """Gain scale G [V/m] (assumed 1000 = 1 V/mm: module docstring)."""
    time_unit: jax.Array = eqx.field(converter=as_float)
    """Gain time scale τ [s] (assumed 0.14: module docstring)."""

    def __check_init__(self):
        for name in ("K_zpp", "K_zp", "K_z", "K_gp", "K_g"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("T1", "T2", "T3", "T4", "T5", "V1", "V2", "V3"):
            check_positive(name, getattr(self, name))
        check_positive("volts_per_metre", self.volts_per_metre, unit="V/m")
        check_positive("time_unit", self.time_unit, unit="s")

    @classmethod
    def korea_urban(cls, **overrides) -> ControllerParams:
        """Table 4's controller (K_z = K_g = 7 and the gain scaling assumed: module docstring);
        keyword overrides replace fields."""
        values = dict(
            K_zpp=4.0, K_zp=40.0, K_z=7.0, K_gp=40.0, K_g=7.0,
            T1=0.2, T2=0.01, T3=0.3127, T4=0.00022, T5=0.02, V1=1.3, V2=1.0, V3=0.2,
            volts_per_metre=1000.0, time_unit=0.14,
        )  # fmt: skip
        return cls(**{**values, **overrides})


def magnet_mass_share(magnets_per_bogie: int = 4, n_bogies: int = 8, n_cabins: int = 2) -> float:
    r"""Vehicle mass carried by one magnet [kg]: the Table 2 vehicle (``n_cabins`` cabins,
    ``n_bogies`` bogies each of two side frames, ``magnets_per_bogie`` electromagnets, two
    sliding tables, two traction rods, two anti-roll beams and their rod) divided by the number
    of magnets. Default (four per bogie, 32 magnets): 1598.1 kg (module docstring)."""
    for name, n in (
        ("magnets_per_bogie", magnets_per_bogie),
        ("n_bogies", n_bogies),
        ("n_cabins", n_cabins),
    ):
        if not isinstance(n, int) or n < 1:
            raise ValueError(f"{name} must be a positive int; got {n!r}")
    m = VEHICLE_MASSES
    bogie = (
        2 * m["bogie_side_frame"]
        + magnets_per_bogie * m["electromagnet"]
        + 2 * (m["sliding_table"] + m["traction_rod"] + m["anti_roll_beam"])
        + m["anti_roll_beam_rod"]
    )
    return (n_cabins * m["cabin"] + n_bogies * bogie) / (n_bogies * magnets_per_bogie)


# --------------------------------------------------------------------------------------------
# Observer and controller
# --------------------------------------------------------------------------------------------


def _observer_matrices(p: ControllerParams):
    T1, T3, T4, V1, V2 = p.T1, p.T3, p.T4, p.V1, p.V2
    z = jnp.zeros_like(T1)
    one = jnp.ones_like(T1)
    l1, l2 = 2 * V1 / T1, 1 / T1**2
    # states (q, x̂, v̂, ĝ, ĝ'), inputs (g_m, a_m)
    A = jnp.stack(
        [
            jnp.stack([-1 / T3, z, z, z, z]),
            jnp.stack([z, -l1, one, z, z]),
            jnp.stack([-one, -l2, z, z, z]),
            jnp.stack([z, z, z, z, one]),
            jnp.stack([z, z, z, -1 / T4**2, -2 * V2 / T4]),
        ]
    )
    B = jnp.stack(
        [
            jnp.stack([z, 1 / T3]),
            jnp.stack([-l1, z]),
            jnp.stack([-l2, one]),
            jnp.stack([z, z]),
            jnp.stack([1 / T4**2, z]),
        ]
    )
    # outputs (â, v̂, x̂, ĝ', ĝ)
    C = jnp.stack(
        [
            jnp.stack([-one, z, z, z, z]),
            jnp.stack([z, z, one, z, z]),
            jnp.stack([z, one, z, z, z]),
            jnp.stack([z, z, z, z, one]),
            jnp.stack([z, z, z, one, z]),
        ]
    )
    D = jnp.stack([jnp.stack([z, one])] + [jnp.stack([z, z])] * 4)
    return A, B, C, D


def observer(p: ControllerParams) -> lti.StateSpace:
    r"""The five-state observer (module docstring): inputs ("gap", "magnet_acc") = (g_m [m],
    a_m [m/s²]), outputs ``OBSERVER_OUTPUTS`` = (â [m/s²], v̂ [m/s], x̂ [m], ĝ' [m/s], ĝ [m]),
    states ``STATES_CTRL``. Source: our reading of the EMS switch paper's eq. 16 (matrices
    unreadable) with Table 4's T1, T3, T4, V1, V2 (docs/PAPERS.md §5; module docstring)."""
    A, B, C, D = _observer_matrices(p)
    return lti.StateSpace(
        A, B, C, D, inputs=CTRL_INPUTS, outputs=OBSERVER_OUTPUTS, states=STATES_CTRL
    )


def feedback_gains(p: ControllerParams) -> jax.Array:
    r"""The SI gain row k (5,) with Δv = k · (â, v̂, x̂, ĝ', ĝ) [V per unit of each estimate]:
    k = −G (K_zpp τ², K_zp τ, K_z, −K_gp τ, −K_g): [V/(m/s²)], [V/(m/s)], [V/m], [V/(m/s)],
    [V/m]. Source: Table 4's dimensionless gains (docs/PAPERS.md §5); the scales G, τ are assumed
    (module docstring)."""
    G, tau = p.volts_per_metre, p.time_unit
    return -G * jnp.stack([p.K_zpp * tau**2, p.K_zp * tau, p.K_z, -p.K_gp * tau, -p.K_g])


def controller(p: ControllerParams) -> lti.StateSpace:
    r"""The gap controller: inputs ("gap", "magnet_acc") = (measured gap deviation Δg [m],
    measured magnet acceleration ẍ [m/s²], up positive), output ("voltage",) = the coil voltage
    deviation Δv [V]; states ``STATES_CTRL`` (the observer's). Source: state feedback on the
    :func:`observer` estimates with :func:`feedback_gains` (EMS switch paper eqs. 15–16,
    Table 4; docs/PAPERS.md §5)."""
    A, B, C, D = _observer_matrices(p)
    k = feedback_gains(p)[None, :]
    return lti.StateSpace(
        A, B, k @ C, k @ D, inputs=CTRL_INPUTS, outputs=("voltage",), states=STATES_CTRL
    )


# --------------------------------------------------------------------------------------------
# One magnet: linear loop
# --------------------------------------------------------------------------------------------


def equilibrium_current(magnet: EMSMagnetParams, mass) -> jax.Array:
    """The current [A] that carries ``mass`` [kg] × g_n at the target gap z0 [m], from the
    force law F = (μ0N²A/4)(i/z)² of the EMS switch paper's eq. 3 (docs/PAPERS.md §5;
    :func:`maglev_jax.magnets.ems.nominal_current`)."""
    check_positive("mass", mass, unit="kg")
    return magnet_ems.nominal_current(magnet, as_float(mass) * STANDARD_GRAVITY, magnet.z0)


def _plant(magnet: EMSMagnetParams, mass):
    """Open-loop matrices, states (x, ẋ, Δψ), inputs (Δv, r, f), outputs LOOP_OUTPUTS."""
    m = as_float(mass)
    lin = magnet_ems.linearization(magnet, equilibrium_current(magnet, m), magnet.z0)
    L0, Ki, Kz, R = lin["L0"], lin["K_i"], lin["K_z"], magnet.R
    z = jnp.zeros_like(m)
    one = jnp.ones_like(m)
    # Δi = (Δψ + K_i Δg)/L0, ΔF = K_i Δi − K_z Δg = (K_i/L0) Δψ + (K_i²/L0 − K_z) Δg, Δg = r − x
    kg = Ki**2 / L0 - Kz  # zero for this force law (K_i² = L0 K_z); kept for clarity
    acc_x = jnp.stack([-kg / m, z, Ki / (L0 * m)])  # ẍ over the states
    acc_u = jnp.stack([z, kg / m, 1 / m])  # ẍ over (Δv, r, f)
    cur_x = jnp.stack([-Ki / L0, z, 1 / L0])
    cur_u = jnp.stack([z, Ki / L0, z])
    A = jnp.stack([jnp.stack([z, one, z]), acc_x, -R * cur_x])
    B = jnp.stack([jnp.stack([z, z, z]), acc_u, jnp.stack([one, z, z]) - R * cur_u])
    C = jnp.stack([jnp.stack([-one, z, z]), acc_x, cur_x, jnp.stack([z, z, z])])
    D = jnp.stack([jnp.stack([z, one, z]), acc_u, cur_u, jnp.stack([one, z, z])])
    return A, B, C, D


def single_magnet_loop(
    magnet: EMSMagnetParams, ctrl: ControllerParams, mass
) -> tuple[lti.StateSpace, lti.StateSpace]:
    r"""The linearised loop of one magnet carrying ``mass`` [kg] (e.g.
    :func:`magnet_mass_share`) about the equilibrium (z0, i_eq) (module docstring).

    Returns ``(open_loop, closed_loop)``:

    - ``open_loop``: states ``PLANT_STATES`` = (x [m], ẋ [m/s], Δψ [Wb]); inputs ("voltage",
      "rail", "force") = (Δv [V], r [m], f [N]); outputs ``LOOP_OUTPUTS`` = (Δg [m], ẍ [m/s²],
      Δi [A], Δv [V]). One pole in the right half-plane: det(sI − A) =
      s³ + (R/L0) s² − (R/L0)(K_z/m) (the s term vanishes since K_i² = L0 K_z).
    - ``closed_loop``: the plant with :func:`controller` fed by the plant's gap and acceleration
      outputs; states ``PLANT_STATES + STATES_CTRL``, inputs ("rail", "force"), outputs
      ``LOOP_OUTPUTS`` (the voltage is now the controller's).

    Source: the linearised magnet of the EMS switch paper's eqs. 3–9 in flux form and the
    :func:`controller` (docs/PAPERS.md §5; module docstring).
    """
    Ap, Bp, Cp, Dp = _plant(magnet, mass)
    ol = lti.StateSpace(
        Ap, Bp, Cp, Dp, inputs=("voltage",) + LOOP_INPUTS, outputs=LOOP_OUTPUTS,
        states=PLANT_STATES,
    )  # fmt: skip
    k = controller(ctrl)
    Ak, Bk, Ck, Dk = k.A, k.B, k.C, k.D
    Bv, Bw = Bp[:, :1], Bp[:, 1:]
    Cm, Dmw = Cp[:2], Dp[:2, 1:]  # the measured (gap, acceleration); no Δv feedthrough
    Dv, Dw = Dp[:, :1], Dp[:, 1:]
    A = jnp.block([[Ap + Bv @ Dk @ Cm, Bv @ Ck], [Bk @ Cm, Ak]])
    B = jnp.concatenate([Bw + Bv @ Dk @ Dmw, Bk @ Dmw], axis=0)
    C = jnp.concatenate([Cp + Dv @ Dk @ Cm, Dv @ Ck], axis=1)
    D = Dw + Dv @ Dk @ Dmw
    cl = lti.StateSpace(
        A, B, C, D, inputs=LOOP_INPUTS, outputs=LOOP_OUTPUTS, states=PLANT_STATES + STATES_CTRL
    )
    return ol, cl


def loop_gain(magnet: EMSMagnetParams, ctrl: ControllerParams, mass) -> lti.StateSpace:
    r"""The loop broken at the coil voltage, L(s) = −K(s) P(s) (P from Δv to the measured gap and
    acceleration, K the :func:`controller`), so the closed loop's characteristic equation is
    1 + L(s) = 0; input ("voltage",) [V], output ("loop_return",) [V], so L is dimensionless
    [V/V]. Its crossover is the loop's bandwidth. Source: the standard broken-loop (Nyquist)
    construction on :func:`single_magnet_loop`'s plant and :func:`controller` (docs/PAPERS.md
    §5)."""
    Ap, Bp, Cp, _ = _plant(magnet, mass)
    k = controller(ctrl)
    Bv, Cm = Bp[:, :1], Cp[:2]
    n, nk = Ap.shape[0], k.A.shape[0]
    A = jnp.block([[Ap, jnp.zeros((n, nk), Ap.dtype)], [k.B @ Cm, k.A]])
    B = jnp.concatenate([Bv, jnp.zeros((nk, 1), Ap.dtype)], axis=0)
    C = -jnp.concatenate([k.D @ Cm, k.C], axis=1)
    return lti.StateSpace(
        A, B, C, jnp.zeros((1, 1), Ap.dtype), inputs=("voltage",), outputs=("loop_return",),
        states=PLANT_STATES + STATES_CTRL,
    )  # fmt: skip


def static_stiffness(magnet: EMSMagnetParams, ctrl: ControllerParams, mass) -> jax.Array:
    r"""The closed loop's static stiffness k_s = K_i G (K_z + K_g)/R − K_z,mag [N/m]: a constant
    upward force f gives Δg = −f/k_s; k_s > 0 is the static stability condition (module
    docstring). Needs R > 0 [Ω]. Source: the DC limit of the linearised loop (EMS switch paper
    eqs. 8–9 and Table 4; docs/PAPERS.md §5)."""
    check_positive("R", magnet.R, unit="Ω (static_stiffness needs a resistive coil)")
    lin = magnet_ems.linearization(magnet, equilibrium_current(magnet, mass), magnet.z0)
    return lin["K_i"] * ctrl.volts_per_metre * (ctrl.K_z + ctrl.K_g) / magnet.R - lin["K_z"]


# --------------------------------------------------------------------------------------------
# One magnet and its controller as a block of a larger model
# --------------------------------------------------------------------------------------------


class EMSBlock(ParamModule):
    r"""One electromagnet under the gap controller, as a block that a host model composes: the
    block owns the coil's flux linkage ψ [Wb] and the five controller states ξ (``BLOCK_STATES``),
    the host owns the mechanics.

    The host computes, from its own states and its excitation, the gap g [m] = z0 + r − x (x [m]
    the magnet's absolute displacement up, r [m] the rail's) and the magnet's absolute
    acceleration ẍ [m/s²] (up; the accelerometer's signal), and calls

    - :meth:`force` ``(y_block, gap) -> F`` [N], the attraction on the magnet (upwards), to add
      to its force balance; F depends on ψ and g only, not on ẍ, so the host evaluates it first,
      solves its force balance for ẍ, then calls
    - :meth:`rhs` ``(y_block, gap, magnet_acc) -> dy_block`` for the block's derivatives;
    - :meth:`equilibrium` for its rest state, :meth:`current` and :meth:`voltage` for outputs.

    Equations (module docstring; EMS switch paper eqs. 3, 7, 14–16, Table 4; docs/PAPERS.md §5):

    .. math::

        i = ψ g / c,\quad F = ψ^2/(2c) = (c/2)(i/g)^2,\quad
        \dot ψ = R i_{eq} + Δv - R i,\quad
        \dot ξ = A_k ξ + B_k (g - z_0, \ddot x),\quad Δv = C_k ξ + D_k (g - z_0, \ddot x)

    with c = μ0N²A/2 [H·m] (:attr:`EMSMagnetParams.coil_constant`), (A_k, B_k, C_k, D_k) the
    :func:`controller` and the bias voltage R i_eq [V] of the equilibrium current
    i_eq = :func:`equilibrium_current` ``(magnet, mass)`` [A]: the current that carries
    ``mass`` × g_n at the target gap z0. The gap rate is not an input: in flux form the rail
    enters as a displacement only (module docstring).

    ``mass`` [kg] is the mass whose weight the magnet carries at rest (a quarter-vehicle: car
    body plus magnet; the single magnet of :class:`SingleMagnet`: its share of the vehicle). It
    sets only the bias voltage and the rest flux; the host's own force balance decides the
    motion.
    """

    magnet: EMSMagnetParams
    """Nested structure: the electromagnet (:class:`EMSMagnetParams`; units on its fields)."""
    ctrl: ControllerParams
    """Nested structure: the gap controller (:class:`ControllerParams`; units on its fields)."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Mass whose weight the magnet carries at rest [kg], > 0 (e.g. :func:`magnet_mass_share`)."""

    def __check_init__(self):
        check_positive("mass", self.mass, unit="kg")

    def current(self, y_block, gap) -> jax.Array:
        """Coil current i = ψ g / c [A] from the block state ``y_block`` (``BLOCK_STATES``) and
        the gap ``gap`` [m] (eq. 6 in flux form, ψ = L(g) i, L = c/g)."""
        return y_block[0] * gap / self.magnet.coil_constant

    def force(self, y_block, gap) -> jax.Array:
        """Attraction F = (c/2)(i/g)² = ψ²/(2c) [N] on the magnet, upwards, at the gap ``gap``
        [m] (EMS switch paper eq. 3; :func:`maglev_jax.magnets.ems.force`)."""
        return magnet_ems.force(self.magnet, self.current(y_block, gap), gap)

    def _measured(self, gap, magnet_acc) -> jax.Array:
        return jnp.stack([gap - self.magnet.z0, magnet_acc])

    def voltage(self, y_block, gap, magnet_acc, measured_gap=None) -> jax.Array:
        r"""Coil voltage v = R i_eq + Δv [V], Δv = C_k ξ + D_k (g − z0, ẍ) the :func:`controller`
        fed by the gap ``gap`` [m] (or the sensor's ``measured_gap`` [m], e.g. delayed, where
        given) and the magnet's acceleration ``magnet_acc`` [m/s², up]."""
        k = controller(self.ctrl)
        sensed = gap if measured_gap is None else measured_gap
        dv = (k.C @ y_block[1:] + k.D @ self._measured(sensed, magnet_acc))[0]
        return self.magnet.R * equilibrium_current(self.magnet, self.mass) + dv

    def rhs(self, y_block, gap, magnet_acc, measured_gap=None) -> jax.Array:
        r"""The block's derivatives (6,) = (ψ̇ [V = Wb/s], ξ̇): ψ̇ = v − R i (eq. 7 in flux form),
        ξ̇ = A_k ξ + B_k (g − z0, ẍ) (the observer, eq. 16 as read in the module docstring), for
        the gap ``gap`` [m] and the magnet's acceleration ``magnet_acc`` [m/s², up]. The
        controller reads ``measured_gap`` [m] where given (a sensor with its own dynamics, e.g.
        a delay; the coil current still follows the true gap), else ``gap``."""
        k = controller(self.ctrl)
        u = self._measured(gap if measured_gap is None else measured_gap, magnet_acc)
        dv = (k.C @ y_block[1:] + k.D @ u)[0]
        voltage = self.magnet.R * equilibrium_current(self.magnet, self.mass) + dv
        dxi = k.A @ y_block[1:] + k.B @ u
        dpsi = voltage - self.magnet.R * self.current(y_block, gap)
        return jnp.concatenate([dpsi[None], dxi])

    def equilibrium(self, load=None) -> tuple[jax.Array, jax.Array]:
        r"""The rest state of the block carrying the constant upward ``load`` [N] (default
        ``mass`` × g_n) with ẍ = 0: returns ``(gap [m], y_block (6,))``.

        With ẍ = 0 the controller settles at ξ = −A_k⁻¹ B_k (Δg, 0) and gives
        Δv = K_dc Δg, K_dc = (D_k − C_k A_k⁻¹ B_k)[0, 0] [V/m]; the force balance F = load fixes
        ψ = √(2 c load), and ψ̇ = 0, R ψ g/c = R i_eq + K_dc (g − z0), is linear in g:

        .. math:: g = \frac{R i_{eq} - K_{dc} z_0}{R ψ / c - K_{dc}}

        (for load = mass × g_n: g = z0, ψ = c i_eq/z0, ξ = 0 exactly). No integral action, so a
        load other than the weight the bias was set for leaves a gap offset, to first order
        −(load − mass g_n)/:func:`static_stiffness`. Needs load > 0 (the magnet only attracts)
        and a statically stable loop (:func:`static_stiffness` > 0) for the result to be the
        loop's rest point. Source: the steady state of :meth:`rhs` (EMS switch paper eqs. 3, 7,
        16; module docstring).
        """
        mg = self.magnet
        c = mg.coil_constant
        i_eq = equilibrium_current(mg, self.mass)
        weight = self.mass * STANDARD_GRAVITY
        if load is None:
            load = weight
        check_positive("load", load, unit="N (the magnet only attracts)")
        k = controller(self.ctrl)
        gain = -jnp.linalg.solve(k.A, k.B[:, :1])  # ξ per unit Δg at rest
        k_dc = k.D[0, 0] + (k.C @ gain)[0, 0]
        # ψ = √(2 c load) written as the rest flux c i_eq/z0 times √(load/weight), and the gap
        # as z0 + Δg with Δg ∝ (1 − that ratio): both exact (ξ = 0, g = z0) at load = weight
        ratio = jnp.sqrt(as_float(load) / weight)
        psi = c * i_eq * ratio / mg.z0
        d_gap = mg.R * i_eq * (1 - ratio) / (mg.R * i_eq * ratio / mg.z0 - k_dc)
        gap = mg.z0 + d_gap
        xi = gain[:, 0] * d_gap
        return gap, jnp.concatenate([psi[None], xi])
