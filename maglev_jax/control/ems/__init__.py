r"""The gap controller of the Korean urban EMS maglev: a five-state observer fed by the gap sensor
and the magnet accelerometer, a state-feedback voltage law, and the linear and nonlinear loop of
one magnet carrying its share of the vehicle (EMS switch paper §2.3, eqs. 14–16, Table 4;
docs/PAPERS.md §5).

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
docs/PAPERS.md's "four magnet pairs per bogie side" 128 (3.5): pass ``magnets_per_bogie``.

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

from ...constants import STANDARD_GRAVITY
from .loop import (
    BLOCK_STATES,
    LOOP_INPUTS,
    LOOP_OUTPUTS,
    OBSERVER_OUTPUTS,
    PLANT_STATES,
    STATES,
    STATES_CTRL,
    VEHICLE_MASSES,
    ControllerParams,
    EMSBlock,
    controller,
    equilibrium_current,
    feedback_gains,
    loop_gain,
    magnet_mass_share,
    observer,
    single_magnet_loop,
    static_stiffness,
)
from .single import (
    SingleMagnet,
    initial_state,
    outputs,
    rail,
    run,
    vector_field,
)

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
