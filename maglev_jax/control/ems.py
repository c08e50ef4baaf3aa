r"""The gap controller of the Korean urban EMS maglev: a five-state observer fed by the gap sensor
and the magnet accelerometer, a state-feedback voltage law, and the linear and nonlinear loop of
one magnet carrying its share of the vehicle (EMS switch paper §2.3, eqs. 14–16, Table 4;
PAPERS.md §5).

Coordinates and signs
---------------------
x [m] is the magnet's absolute vertical displacement from its equilibrium, **positive up**
(towards the rail); r [m] the rail's (guideway's) vertical displacement, positive up; the gap is
g = z0 + r − x, so Δg = r − x. The attraction F (:func:`maglev_jax.magnets.ems.force`) acts
upwards on the magnet: m ẍ = F(i, g) − m g_n + f, f [N] an external upward force disturbance.
The accelerometer signal a is ẍ [m/s²] (its 1 g reading at rest removed; the observer's
high-pass would remove it anyway).

Observer (our reading of eq. 16)
--------------------------------
The paper's observer matrices (eq. 16) are unreadable in the source. Its text: the gap sensor
and the accelerometer feed "five states estimated through an observer"; the observer "restores
the hidden low frequencies by using the measured gap signal and a high-pass filter for the
acceleration measurements" (low-frequency accelerations are corrupted by guideway deflection
and by gravity on slopes); T1–T5 are time constants setting the cut-offs of the high- and
low-pass filters and V1–V3 damping ratios. We implement the standard structure that matches
this, with inputs the measured gap deviation g_m = Δg and the acceleration a_m:

.. math::

    \dot q &= (a_m - q)/T_3, & a_{hp} &= a_m - q
        \quad\text{(accelerometer high-pass, corner } 1/(2πT_3) = 0.51\text{ Hz)}\\
    \dot{\hat x} &= \hat v + \tfrac{2V_1}{T_1}(-g_m - \hat x), &
    \dot{\hat v} &= a_{hp} + \tfrac{1}{T_1^2}(-g_m - \hat x)
        \quad\text{(complementary filter, } 1/(2πT_1) = 0.8\text{ Hz, damping } V_1)\\
    \dot{\hat g} &= \hat g', &
    T_4^2\,\dot{\hat g}' &= g_m - \hat g - 2 V_2 T_4\, \hat g'
        \quad\text{(gap state-variable filter, } 1/(2πT_4) = 720\text{ Hz, damping } V_2)

with the states ``STATES_CTRL`` = (q, x̂, v̂, ĝ, ĝ'). x̂ and v̂ are the magnet's *absolute*
displacement and velocity: below ≈ 1/T1 they follow −g_m (the rail is taken as still at low
frequency), above it the double integral of the high-passed acceleration:
x̂ = [(2V1/T1 s + 1/T1²)(−g_m) + a_hp] / (s² + 2V1/T1 s + 1/T1²). ĝ and ĝ' are the filtered gap
and gap rate. The observer outputs (``OBSERVER_OUTPUTS``) are â = a_hp, v̂, x̂, ĝ', ĝ: one per
feedback gain. T2 = 0.01 s, T5 = 0.02 s and V3 = 0.2 have no place in this reading: they are
kept as fields with the paper's values but unused. (The obvious candidate, a 16 Hz or 8 Hz
low-pass on the acceleration feedback, cuts the phase margin from 52° to 11° or 4°; on the gap
rate it would be tolerable, 51°/59°, but would need a sixth state.)

Voltage law, gains and their scaling
------------------------------------
State feedback on the estimates (K_zpp, K_zp, K_z on the absolute acceleration, velocity and
displacement; K_gp, K_g on the gap rate and gap):

.. math::

    Δv = -G\,\big[K_{zpp} τ^2 \hat a + K_{zp} τ \hat v + K_z \hat x
                  - K_{gp} τ \hat g' - K_g \hat g\big]

(an opening gap or a falling magnet raises the voltage). The paper's gains are dimensionless;
we read them as volts per normalised signal: displacements in units of 1 V/G, velocities in
(1 V/G)/τ, accelerations in (1 V/G)/τ², with G = 1000 V/m (**1 V per mm** of displacement) and
τ = 0.14 s (``volts_per_metre``, ``time_unit``; assumed). Nothing in the paper fixes these two
scales; they were chosen so that the loop of one magnet (:func:`loop_gain`) crosses over at
28 Hz with 52° phase margin, its dominant closed-loop pair at 22 Hz with damping 0.50 (SI gains:
78.4 V/(m/s²) on â, 5.6 kV/(m/s) on v̂ and ĝ', 7 kV/m on x̂ and ĝ). *Unreadable gains*: K_z and
K_g print as "7"/"τ" in both OCR copies; we take **K_z = K_g = 7**. With this scaling the static
(DC) loop needs K_z + K_g > R K_z,mag / (K_i G) ≈ 4.3 (:func:`static_stiffness` > 0), so 7 + 7
gives a stable loop with a static stiffness of 8.7e6 N/m (2.2 × the magnet's negative stiffness
K_z,mag = 3.9e6 N/m).

There is no integral action. A rail step is a pure translation of the unique equilibrium, so the
gap returns to z0 exactly (DC gain gap/rail = 0); a constant force f leaves
Δg = −f / :func:`static_stiffness`.

Magnet model and mass share
---------------------------
The coil state is the flux-linkage deviation Δψ = L0 Δi − K_i Δg [Wb] rather than Δi (the
paper's eq. 14 integrates Δi, which needs the gap *rate* and so the rail velocity as an
input); with ψ the rail enters as a displacement only, and exactly: ψ̇ = v − R i,
i = ψ g / c, F = ψ²/(2c). The linearisation is taken at the equilibrium current
i_eq = :func:`~maglev_jax.magnets.ems.nominal_current` (m g_n, z0), with the bias voltage R i_eq,
not at the paper's i0 = 24 A (F0(24 A) = 16.85 kN is 1.075 × the weight carried).

``mass`` is the vehicle mass carried by one magnet, the rest of the vehicle moving rigidly with
it (secondary suspension not modelled). :func:`magnet_mass_share` divides the Table 2 vehicle
(two 1.8e4 kg cabins, eight bogies of two side frames, magnets, sliding tables, traction rods,
anti-roll beams) by the number of magnets. We read the vehicle as having **four magnets per
bogie, 32 in all** (1598 kg, 15.67 kN each): this is the only count consistent with Table 4's
i0 = 24 A being the operating current (F0/weight = 1.075). The paper's "eight electromagnets
… (four pairs on each side)" per bogie would give 64 magnets of 864 kg (F0/weight = 1.99),
PAPERS.md's "four magnet pairs per bogie side" 128 (3.5): pass ``magnets_per_bogie``.

The magnet and its controller as a block; the single-magnet model
------------------------------------------------------------------
:class:`EMSBlock` (magnet, controller, carried mass) is the nonlinear magnet-plus-controller that
a host model composes: it owns ψ and the five controller states (``BLOCK_STATES``); the host owns
the mechanics, computes the gap g = z0 + r − x from its own magnet position and its rail, adds
:meth:`EMSBlock.force` to its force balance and feeds the magnet's acceleration back to
:meth:`EMSBlock.rhs`. The single magnet of this module is such a host, following the models'
contract (:mod:`maglev_jax.drives`): ``args = drives.Args(SingleMagnet(magnet, ctrl, mass,
force), drive, rail)`` with the rail ``None``/a constant [m], a callable ``t -> (r, ṙ)`` or a
``guideway.profiles.Profile`` looked up at ``drive.position(t)``; :func:`vector_field`,
:func:`outputs`, :func:`initial_state` (the exact rest state, force included) and :func:`run`.
"""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives, lti
from .._checks import as_float, check_finite, check_positive, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..guideway.profiles import Profile
from ..magnets import ems as magnet_ems
from ..magnets.ems import EMSMagnetParams
from ..simulate import simulate

__all__ = [
    "ControllerParams",
    "EMSBlock",
    "SingleMagnet",
    "observer",
    "controller",
    "feedback_gains",
    "single_magnet_loop",
    "loop_gain",
    "static_stiffness",
    "equilibrium_current",
    "magnet_mass_share",
    "rail",
    "vector_field",
    "outputs",
    "initial_state",
    "run",
    "VEHICLE_MASSES",
    "STANDARD_GRAVITY",
    "PLANT_STATES",
    "STATES_CTRL",
    "BLOCK_STATES",
    "STATES",
    "OBSERVER_OUTPUTS",
    "LOOP_INPUTS",
    "LOOP_OUTPUTS",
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
    unreadable) with Table 4's T1, T3, T4, V1, V2 (PAPERS.md §5; module docstring)."""
    A, B, C, D = _observer_matrices(p)
    return lti.StateSpace(
        A, B, C, D, inputs=CTRL_INPUTS, outputs=OBSERVER_OUTPUTS, states=STATES_CTRL
    )


def feedback_gains(p: ControllerParams) -> jax.Array:
    r"""The SI gain row k (5,) with Δv = k · (â, v̂, x̂, ĝ', ĝ) [V per unit of each estimate]:
    k = −G (K_zpp τ², K_zp τ, K_z, −K_gp τ, −K_g): [V/(m/s²)], [V/(m/s)], [V/m], [V/(m/s)],
    [V/m]. Source: Table 4's dimensionless gains (PAPERS.md §5); the scales G, τ are assumed
    (module docstring)."""
    G, tau = p.volts_per_metre, p.time_unit
    return -G * jnp.stack([p.K_zpp * tau**2, p.K_zp * tau, p.K_z, -p.K_gp * tau, -p.K_g])


def controller(p: ControllerParams) -> lti.StateSpace:
    r"""The gap controller: inputs ("gap", "magnet_acc") = (measured gap deviation Δg [m],
    measured magnet acceleration ẍ [m/s²], up positive), output ("voltage",) = the coil voltage
    deviation Δv [V]; states ``STATES_CTRL`` (the observer's). Source: state feedback on the
    :func:`observer` estimates with :func:`feedback_gains` (EMS switch paper eqs. 15–16,
    Table 4; PAPERS.md §5)."""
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
    force law F = (μ0N²A/4)(i/z)² of the EMS switch paper's eq. 3 (PAPERS.md §5;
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
    :func:`controller` (PAPERS.md §5; module docstring).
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
    construction on :func:`single_magnet_loop`'s plant and :func:`controller` (PAPERS.md §5)."""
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
    eqs. 8–9 and Table 4; PAPERS.md §5)."""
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

    Equations (module docstring; EMS switch paper eqs. 3, 7, 14–16, Table 4; PAPERS.md §5):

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

    def voltage(self, y_block, gap, magnet_acc) -> jax.Array:
        r"""Coil voltage v = R i_eq + Δv [V], Δv = C_k ξ + D_k (g − z0, ẍ) the :func:`controller`
        fed by the gap ``gap`` [m] and the magnet's acceleration ``magnet_acc`` [m/s², up]."""
        k = controller(self.ctrl)
        dv = (k.C @ y_block[1:] + k.D @ self._measured(gap, magnet_acc))[0]
        return self.magnet.R * equilibrium_current(self.magnet, self.mass) + dv

    def rhs(self, y_block, gap, magnet_acc) -> jax.Array:
        r"""The block's derivatives (6,) = (ψ̇ [V = Wb/s], ξ̇): ψ̇ = v − R i (eq. 7 in flux form),
        ξ̇ = A_k ξ + B_k (g − z0, ẍ) (the observer, eq. 16 as read in the module docstring), for
        the gap ``gap`` [m] and the magnet's acceleration ``magnet_acc`` [m/s², up]."""
        k = controller(self.ctrl)
        u = self._measured(gap, magnet_acc)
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


# --------------------------------------------------------------------------------------------
# One magnet: nonlinear time-domain model (diffrax), on the block
# --------------------------------------------------------------------------------------------


class SingleMagnet(ParamModule):
    r"""Parameters of the single-magnet model (:func:`vector_field`): the magnet, the controller,
    the carried ``mass`` [kg] and a constant upward external ``force`` [N] on the magnet. The
    rail is the excitation: ``drives.Args(SingleMagnet(...), drive, rail)`` (:func:`vector_field`).
    Source: EMS switch paper eqs. 3–9, 14–16 and Table 4 (PAPERS.md §5; module docstring)."""

    magnet: EMSMagnetParams
    """Nested structure: the electromagnet (:class:`EMSMagnetParams`; units on its fields)."""
    ctrl: ControllerParams
    """Nested structure: the gap controller (:class:`ControllerParams`; units on its fields)."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Vehicle mass carried by the magnet [kg] (e.g. :func:`magnet_mass_share`)."""
    force: jax.Array = eqx.field(converter=as_float, default=0.0)
    """Constant external force f on the magnet [N], positive up."""

    def __check_init__(self):
        check_positive("mass", self.mass, unit="kg")
        check_finite("force", self.force)

    @property
    def block(self) -> EMSBlock:
        """The magnet and its controller as an :class:`EMSBlock` carrying ``mass``."""
        return EMSBlock(self.magnet, self.ctrl, self.mass)


_MODEL = "control.ems single magnet"
_RAILS = (type(None), float, int, np.ndarray, jax.Array, Profile, Callable)


def _check(args) -> drives.Args:
    args = drives.check_args(args, _MODEL, SingleMagnet, excitation=_RAILS)
    rail = args.excitation
    if isinstance(args.excitation, Profile) or not (
        isinstance(rail, (float, int, np.ndarray, jax.Array))
    ):
        return args
    if np.ndim(rail) != 0:
        raise ValueError(
            f"{_MODEL}: args.excitation, a constant rail displacement [m], must be a scalar; "
            f"got shape {np.shape(rail)}"
        )
    check_finite("excitation (rail displacement)", rail)
    return args


def rail(t, args) -> tuple[jax.Array, jax.Array]:
    r"""The rail displacement r [m] (up) and its rate ṙ [m/s] at time ``t`` [s] from
    ``args.excitation``:

    - ``None`` or a scalar r0: (0 or r0, 0), a rail that does not move;
    - a callable ``t -> (r, ṙ)`` (e.g. a ``guideway.profiles.Traverse``): its value;
    - a ``guideway.profiles.Profile`` h(s): the elevation under the magnet at
      s = ``args.drive.position(t)``, r = h(s), ṙ = h'(s) v with v = ``args.drive.velocity(t)``
      (the Hermite lookup of ``Profile.value``/``Profile.slope``; clipped past the profile's
      ends when traced: size it for the run).
    """
    args = _check(args)
    exc, dtype = args.excitation, jnp.result_type(float)
    if exc is None:
        zero = jnp.zeros((), dtype)
        return zero, zero
    if isinstance(exc, Profile):
        s, v = args.drive.position(t), args.drive.velocity(t)
        return exc.value(s), v * exc.slope(s)
    if callable(exc):
        r, r_rate = exc(t)
        return jnp.asarray(r, dtype), jnp.asarray(r_rate, dtype)
    r = jnp.asarray(exc, dtype)
    return r, jnp.zeros_like(r)


def _signals(t, y, args):
    args = _check(args)
    p: SingleMagnet = args.params
    block = p.block
    r, r_rate = rail(t, args)
    gap = p.magnet.z0 + r - y[0]
    acc = (block.force(y[2:], gap) - p.mass * STANDARD_GRAVITY + p.force) / p.mass
    return block, gap, r_rate - y[1], acc


def vector_field(t, y, args: drives.Args) -> jax.Array:
    r"""Nonlinear dynamics of one magnet under the gap controller, for diffrax: the
    :class:`EMSBlock` of ``args.params`` over a rail (``args = drives.Args(SingleMagnet(magnet,
    ctrl, mass, force), drive, rail)``; the rail as in :func:`rail`: ``None`` or a constant
    [m], a callable ``t -> (r, ṙ)``, or a ``guideway.profiles.Profile`` looked up at
    ``drive.position(t)``).

    State y = ``STATES`` = (x [m], ẋ [m/s], ψ [Wb], the five controller states ``STATES_CTRL``):

    .. math::

        g = z_0 + r(t) - x,\quad
        m\ddot x = F(ψ, g) - m g_n + f,\quad
        (\dot ψ, \dot ξ) = \text{EMSBlock.rhs}(ψ, ξ;\ g, \ddot x)

    (eq. 3 force, eq. 7 voltage equation in flux form, :func:`controller`). Equilibrium:
    :func:`initial_state`.

    Linearising. On a constant rail its ``jax.jacfwd`` linearisation at :func:`initial_state` is
    :func:`single_magnet_loop`'s closed loop. ``lti.linearize`` takes its inputs from fields of
    ``args``; put the rail and the force in one small Module and wrap the vector field::

        class RailForce(eqx.Module):
            rail: jax.Array
            force: jax.Array

        def f(t, y, u):
            return vector_field(t, y, Args(SingleMagnet(magnet, ctrl, mass, force=u.force),
                                           Standing(), u.rail))

        lti.linearize(f, y0, RailForce(0.0, 0.0), inputs=("rail", "force"), outputs=...)

    (with ``outputs`` wrapped the same way; tests/test_control_ems.py does this).
    """
    block, gap, _, acc = _signals(t, y, args)
    return jnp.concatenate([jnp.stack([y[1], acc]), block.rhs(y[2:], gap, acc)])


def outputs(t, y, args: drives.Args) -> dict[str, jax.Array]:
    """Named outputs of :func:`vector_field`: absolute ``gap`` [m], ``magnet_acc`` [m/s²],
    ``current`` [A], ``voltage`` [V] (the linear loop's ``LOOP_OUTPUTS`` are their deviations)
    and ``gap_rate`` [m/s] = ṙ − ẋ. Source: EMS switch paper eqs. 3 and 7 (PAPERS.md §5), as in
    :func:`vector_field`."""
    block, gap, gap_rate, acc = _signals(t, y, args)
    yb = y[2:]
    return {
        "gap": gap,
        "magnet_acc": acc,
        "current": block.current(yb, gap),
        "voltage": block.voltage(yb, gap, acc),
        "gap_rate": gap_rate,
    }


def initial_state(params: SingleMagnet, drive=None, excitation=None) -> jax.Array:
    r"""The rest state (8,) = ``STATES`` over the rail held at its value at t = 0, r0 [m]
    (:func:`rail`; ``drive`` defaults to ``drives.Standing()``): the magnet at rest (ẋ = 0)
    carrying its weight less the external force, m g_n − f [N]
    (:meth:`EMSBlock.equilibrium`), so x = r0 + z0 − g [m] and, for f = 0, the gap is z0,
    ψ = L0 i_eq [Wb] (L0 = μ0N²A/(2 z0), EMS switch paper eqs. 8–9, PAPERS.md §5) and the
    controller states are zero. A moving rail (ṙ(0) ≠ 0) starts from this state with a
    transient."""
    drive = drives.Standing() if drive is None else drive
    args = _check(drives.Args(params, drive, excitation))
    r0, _ = rail(0.0, args)
    weight = params.mass * STANDARD_GRAVITY
    if is_concrete((weight, params.force)) and not float(params.force) < float(weight):
        raise ValueError(
            f"{_MODEL}: force must be < mass * g_n = {float(weight)!r} N for a rest state (the "
            f"magnet only attracts); got {float(params.force)!r}"
        )
    gap, yb = params.block.equilibrium(weight - params.force)
    x = r0 - (gap - params.magnet.z0)  # exactly r0 when the gap is z0
    return jnp.concatenate([jnp.stack([x, jnp.zeros_like(x)]), yb])


def run(params: SingleMagnet, drive, excitation=None, *, t1, n_save: int, **kwargs):
    r"""Simulate the single magnet from :func:`initial_state` to ``t1`` [s] with ``n_save``
    equally spaced saves of :func:`outputs`: :func:`maglev_jax.simulate.simulate` of
    :func:`vector_field` with ``args = drives.Args(params, drive, excitation)``; the drive's
    kinks are declared (``jump_ts``) unless given. ``kwargs`` go to ``simulate`` (``solver``,
    ``rtol``, ``atol``, ``dt0``, ``max_steps``, ``throw``, ``adjoint``, ...; diffrax's Tsit5 by
    default). Returns the ``Trajectory``."""
    args = _check(drives.Args(params, drive, excitation))
    if "jump_ts" not in kwargs and drive.jump_times:
        kwargs["jump_ts"] = jnp.stack([jnp.asarray(tj) for tj in drive.jump_times])
    return simulate(
        vector_field, initial_state(params, drive, excitation), t1, args=args, n_save=n_save,
        outputs=outputs, **kwargs,
    )  # fmt: skip
