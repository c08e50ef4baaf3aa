r"""The nonlinear EMS (attractive, U-core) electromagnet of the Korean urban maglev: force,
inductance, coil voltage equation, linearisation and the vertical/lateral force split
(EMS switch paper eqs. 3–11, Table 4; docs/PAPERS.md §5).

Force, flux and voltage (eqs. 3–7)
----------------------------------
With the lumped constant :math:`c = \mu_0 N^2 A / 2` [H·m] and the vertical airgap z [m],

.. math::

    F(i, z) = \frac{\mu_0 N^2 A}{4}\Big(\frac{i}{z}\Big)^2 = \frac{c}{2}\frac{i^2}{z^2},\qquad
    L(z) = \frac{\mu_0 N^2 A}{2z} = \frac{c}{z},\qquad
    \psi = L(z)\, i = c\,\frac{i}{z},\qquad
    v = R i + \frac{d\psi}{dt}.

F [N] is the magnitude of the attraction (it pulls the magnet *up* towards the rail, i.e. it
tends to *close* the gap); i [A] the coil current; ψ [Wb] the flux linkage; v [V] the coil
voltage; R [Ω] the coil resistance. Solving the voltage equation for the current rate gives
:func:`current_rate`,

.. math:: \frac{di}{dt} = \frac{v - R i}{L(z)} + \frac{i}{z}\,\frac{dz}{dt}.

At constant flux linkage the force F = ψ²/(2c) does not depend on the gap (no fringing); the
instability of the suspended magnet comes from the coil resistance driving it towards constant
*current*.

Linearisation (eqs. 8–9) and its signs
--------------------------------------
:func:`linearization` returns the paper's coefficients, all positive:

.. math::

    F_0 = \frac{\mu_0 N^2 A}{4}\frac{i_0^2}{z_0^2},\quad
    L_0 = \frac{\mu_0 N^2 A}{2 z_0},\quad
    K_i = \frac{\mu_0 N^2 A\, i_0}{2 z_0^2} = +\frac{\partial F}{\partial i},\quad
    K_z = \frac{\mu_0 N^2 A\, i_0^2}{2 z_0^3} = -\frac{\partial F}{\partial z},\quad
    v_0 = R i_0.

So the attraction *rises* with current and *falls* with gap:

.. math:: F(i_0 + Δi, z_0 + Δz) ≈ F_0 + K_i\,Δi - K_z\,Δz .

The paper prints eq. 8 as F = F0 + (−K_i Δi + K_z Δz): the bracket has both signs flipped. It is
the first-order change of the force on the magnet counted positive *along increasing gap*
(downwards, away from the rail) — the negative of the change of the attraction — added to F0
counted as an attraction. docs/PAPERS.md's note "(gap growth lowers the force)" is the physics
above; we implement the physics and keep K_i, K_z positive as printed. (The paper's L0 is
printed with 1/z0²; dimensionally and by eq. 6 it is 1/z0, as here.)

The voltage equation linearises to v = v0 + R Δi + L0 dΔi/dt − K_i dΔz/dt: the motional
coefficient ∂ψ/∂z = −c i0/z0² is −K_i, the same K_i as the force (energy conservation), and
:math:`K_i^2 = L_0 K_z` exactly. Eq. 9/14 of the paper omit the R Δi term (their eq. 14,
Δi̇ = (v − v0)/L0 + (K_i/L0) Δż, has no resistive decay); we keep it.

Vertical/lateral split (eqs. 10–11) — reading
---------------------------------------------
The paper's Δz and Δy are the vertical and lateral components of the airgap vector r_ge
(Fig. 8): Δz is the *vertical airgap itself* (≈ 8 mm, not a deviation) and Δy the lateral
offset between the magnet and the rail centre lines. Printed:

.. math::

    F_z = F_{em}\Big(1 + \frac{2Δz}{π w_m} + \frac{2Δy}{π w_m}\tan^{-1}\frac{Δz}{Δy}\Big),\qquad
    F_{res} = F_{em}\Big(-\frac{2Δz}{π w_m}\tan^{-1}\frac{Δy}{Δz}\Big)

with w_m the pole width. For Δz > 0 the identity atan(Δz/Δy) = (π/2) sgn Δy − atan(Δy/Δz) turns
the printed F_z into

.. math::

    F_z^{printed} = F_{em}\Big(1 + \frac{2Δz}{π w_m} + \frac{|Δy|}{w_m}
        - \frac{2Δy}{π w_m}\tan^{-1}\frac{Δy}{Δz}\Big),

which *rises* with |Δy| and has a |Δy| kink at Δy = 0 (the function is even in Δy but not
differentiable there). Both forces derive from one co-energy (fringing permeance) only without
the |Δy|/w_m term: a co-energy at constant current :math:`W ∝ (Ni)^2\, g(Δy, Δz)`
(a fringing permeance per unit magnet length, normalised so that −∂W/∂Δz = F_em at Δy = 0
without fringing) with

.. math:: g = \frac{w_m}{Δz} - \frac{2}{π}\ln Δz - \frac{2Δy}{π Δz}\tan^{-1}\frac{Δy}{Δz}
          + \frac1π \ln\Big(1 + \frac{Δy^2}{Δz^2}\Big)

gives exactly F_res as printed and F_z = F_em (1 + 2Δz/(π w_m) − (2Δy/(π w_m)) atan(Δy/Δz)),
which is smooth, falls with |Δy|, and at Δz → 0 tends to F_em (1 − |Δy|/w_m) (the pole overlap
fraction, as it must). ``split_reading="coenergy"`` (default) uses this form;
``split_reading="printed"`` the printed one. Both give F_z = F_em (1 + 2Δz/(π w_m)) and
F_res = 0 at Δy = 0, and F_res ≈ −F_em · 2Δy/(π w_m) for |Δy| ≪ Δz (lateral stiffness
2F_em/(π w_m)). F_res is the lateral force on the magnet along +Δy: *restoring* (opposite to the
offset Δy of the magnet from the rail).

Numerics: the quotients are written with ``atan2(Δy, Δz)`` (equal to atan(Δy/Δz) for Δz > 0 and
±π/2 at Δz = 0, no division), and the single point Δy = Δz = 0, where atan2's derivative is 0/0,
is guarded with the double-``where`` trick, so values and gradients are finite everywhere on
Δz ≥ 0. Note that Δy·atan2(Δz, Δy) is *not* equivalent to the printed Δy·atan(Δz/Δy) for Δy < 0
(it differs by πΔy and is odd in Δy).

Parameters not in the paper
---------------------------
* R = 1.5 Ω (assumed): N = 396 turns of ≈ 2.7 m (a turn round a 1.27 m × ~0.06 m core) of
  ≈ 10 mm² copper (24 A at 2.4 A/mm²) give ρℓ/a ≈ 1.8 Ω; we take 1.5 Ω because it makes the
  coil time constant L0/R = 0.312 s equal to the paper's observer constant T3 = 0.3127 s (a
  coincidence we use to fix the value, not a documented identity). v0 = R i0 = 36 V, Ri0² ≈
  0.9 kW per magnet.
* w_m = 0.030 m (assumed): with A read as the pole-face area w_m·ℓ, four magnets per bogie (two
  per side, see :mod:`maglev_jax.control.ems`) along the 2.6 m bogie are ℓ ≈ 1.27 m long, so
  w_m = A/ℓ ≈ 0.030 m, a common EMS pole width. The fringe factor 1 + 2z0/(π w_m) is then 1.17.

Validation (docs/errors.md): concrete gap ``z`` ≤ 0 (or NaN) raises ``ValueError`` naming ``z``;
concrete ``dz`` < 0 in :func:`split` names ``dz``; non-physical parameters name the field.
Traced values (inside ``jit``/``grad``/``vmap``, a solver): the gap ``z`` of :func:`force`,
:func:`inductance`, :func:`flux_linkage`, :func:`current_rate` and ``dz`` of :func:`split` are
*state*, evaluated at every solver step, and are deliberately not checked: an integrator's trial
step may visit a closed gap and be rejected, so a run-time raise would fire on valid solves, and
a NaN there poisons reverse-mode gradients through diffrax even when the step is rejected (the
EMS contact-speed tuning gradient became NaN with such a guard). A solution that really closes
the gap shows in the models' gap outputs and contact events. :func:`linearization` (set-up, not
per step) raises at run time for a traced i0 ≤ 0 or z0 ≤ 0 (``equinox.error_if``; NaN under
``EQX_ON_ERROR=nan``); docs/errors.md.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .._checks import (
    as_float,
    check_choice,
    check_finite,
    check_positive,
    is_concrete,
    positive_message,
    runtime_checks,
)
from .._params import ParamModule

__all__ = [
    "EMSMagnetParams",
    "force",
    "inductance",
    "flux_linkage",
    "current_rate",
    "linearization",
    "split",
    "nominal_current",
    "SPLIT_READINGS",
]

SPLIT_READINGS = ("coenergy", "printed")


class EMSMagnetParams(ParamModule):
    r"""Constants of one EMS electromagnet (EMS switch paper Table 4; docs/PAPERS.md §5), SI units.

    Every field is a float array (differentiable) except ``split_reading`` (static). Concrete
    values are validated (``ValueError`` naming the field): μ0, N, A, i0, z0, w_m > 0 and
    finite; R ≥ 0. Traced values are not.
    """

    mu0: jax.Array = eqx.field(converter=as_float)
    """Permeability of air μ0 [H/m] (Table 4: 4π·1e-7)."""
    N: jax.Array = eqx.field(converter=as_float)
    """Number of coil turns [-] (Table 4: 396)."""
    A: jax.Array = eqx.field(converter=as_float)
    """Sectional (pole-face) area of the core [m²] (Table 4: 0.038)."""
    i0: jax.Array = eqx.field(converter=as_float)
    """Operating-point current [A] (Table 4: 24)."""
    z0: jax.Array = eqx.field(converter=as_float)
    """Operating-point (target) vertical gap [m] (Table 4 prints 0.08, read as 0.008 m: the
    paper's target gap is 8 mm)."""
    R: jax.Array = eqx.field(converter=as_float)
    """Coil resistance [Ω] (assumed 1.5: module docstring)."""
    w_m: jax.Array = eqx.field(converter=as_float)
    """Pole width in eqs. 10–11 [m] (assumed 0.030: module docstring)."""
    split_reading: str = eqx.field(static=True, default="coenergy")
    """Reading of eq. 10: ``"coenergy"`` (default, smooth, derivable from one co-energy with
    eq. 11) or ``"printed"`` (module docstring). Static structure (a string, no units)."""

    def __check_init__(self):
        for name in ("mu0", "N", "A", "i0", "z0", "w_m"):
            check_positive(name, getattr(self, name))
        check_positive("R", self.R, allow_zero=True, unit="Ω")
        check_choice("split_reading", self.split_reading, SPLIT_READINGS)

    @classmethod
    def korea_urban(cls, **overrides) -> EMSMagnetParams:
        """The Korean urban-maglev magnet (Table 4; R and w_m assumed, module docstring);
        keyword overrides replace fields (e.g. ``split_reading="printed"``)."""
        values = dict(mu0=4e-7 * math.pi, N=396.0, A=0.038, i0=24.0, z0=0.008, R=1.5, w_m=0.030)
        return cls(**{**values, **overrides})

    @property
    def coil_constant(self) -> jax.Array:
        """c = μ0N²A/2 [H·m]: L(z) = c/z, ψ = c i/z, F = (c/2)(i/z)² (7.49e-3/2 for Table 4)."""
        return self.mu0 * self.N**2 * self.A / 2


def _check_gap(name: str, z) -> None:
    check_positive(name, z, unit="m (the vertical airgap)")


def force(p: EMSMagnetParams, i, z) -> jax.Array:
    r"""Attraction F = (μ0N²A/4)(i/z)² [N] (eq. 3) for current ``i`` [A] and gap ``z`` [m] > 0.

    Even in i; positive (pulls the magnet towards the rail)."""
    _check_gap("z", z)
    check_finite("i", i)
    i, z = as_float(i), as_float(z)
    return 0.5 * p.coil_constant * (i / z) ** 2


def inductance(p: EMSMagnetParams, z) -> jax.Array:
    r"""Coil inductance L(z) = μ0N²A/(2z) [H] (eq. 6) at gap ``z`` [m] > 0."""
    _check_gap("z", z)
    return p.coil_constant / as_float(z)


def flux_linkage(p: EMSMagnetParams, i, z) -> jax.Array:
    r"""Flux linkage ψ = L(z) i = (μ0N²A/2) i/z [Wb] (the quantity differentiated in eq. 7)."""
    _check_gap("z", z)
    check_finite("i", i)
    return p.coil_constant * as_float(i) / as_float(z)


def current_rate(p: EMSMagnetParams, v, i, z, z_rate) -> jax.Array:
    r"""The current rate di/dt [A/s] from the voltage equation (eq. 7)
    v = R i + (μ0N²A/2) d(i/z)/dt:

    .. math:: \frac{di}{dt} = \frac{v - R i}{L(z)} + \frac{i}{z}\,\dot z .

    Arguments: coil voltage ``v`` [V], current ``i`` [A], gap ``z`` [m] > 0, gap rate
    ``z_rate`` [m/s] (positive opening).
    """
    _check_gap("z", z)
    for name, x in (("v", v), ("i", i), ("z_rate", z_rate)):
        check_finite(name, x)
    v, i, z, z_rate = (as_float(x) for x in (v, i, z, z_rate))
    return (v - p.R * i) * z / p.coil_constant + i * z_rate / z


def linearization(p: EMSMagnetParams, i0=None, z0=None) -> dict[str, jax.Array]:
    r"""The paper's linearisation coefficients about (i0, z0) (eqs. 8–9; defaults: the params').

    Returns ``{"F0", "L0", "K_i", "K_z", "v0"}``: F0 [N], L0 [H], K_i = ∂F/∂i [N/A],
    K_z = −∂F/∂z [N/m] (both positive), v0 = R i0 [V]. The force is
    F ≈ F0 + K_i Δi − K_z Δz (module docstring: the paper's printed bracket is the negative of
    this change); the voltage v ≈ v0 + R Δi + L0 Δi̇ − K_i Δż.
    """
    i0 = p.i0 if i0 is None else i0
    z0 = p.z0 if z0 is None else z0
    check_positive("i0", i0, unit="A")
    _check_gap("z0", z0)
    given = (i0, z0)
    i0, z0 = as_float(i0), as_float(z0)
    if not is_concrete(given):
        # set-up, not per step: traced operating points are checked at run time (docs/errors.md);
        # z0 first, since a bad z0 also makes the nominal current i0 NaN
        i0, z0 = runtime_checks(
            (i0, z0),
            [
                (
                    ~(jnp.isfinite(z0) & (z0 > 0)),
                    positive_message("z0", unit="m (the vertical airgap)"),
                ),
                (~(jnp.isfinite(i0) & (i0 > 0)), positive_message("i0", unit="A")),
            ],
        )
    c = p.coil_constant
    return {
        "F0": 0.5 * c * (i0 / z0) ** 2,
        "L0": c / z0,
        "K_i": c * i0 / z0**2,
        "K_z": c * i0**2 / z0**3,
        "v0": p.R * i0,
    }


def nominal_current(p: EMSMagnetParams, load, z0=None) -> jax.Array:
    r"""The current [A] whose attraction carries ``load`` [N] (≥ 0) at gap ``z0`` [m]
    (default the params' z0): i = z0 √(load / (μ0N²A/4)), eq. 3 solved for i (EMS switch
    paper; docs/PAPERS.md §5)."""
    z0 = p.z0 if z0 is None else z0
    check_positive("load", load, allow_zero=True, unit="N")
    _check_gap("z0", z0)
    return as_float(z0) * jnp.sqrt(2.0 * as_float(load) / p.coil_constant)


def split(p: EMSMagnetParams, F_em, dz, dy) -> tuple[jax.Array, jax.Array]:
    r"""Vertical and lateral components ``(F_z, F_lateral)`` [N] of the magnet force (eqs. 10–11).

    Arguments:
        F_em: the attraction of eq. 3 [N] (e.g. :func:`force`).
        dz: the vertical airgap Δz [m] ≥ 0 (the gap itself, not a deviation).
        dy: the lateral offset Δy [m] of the magnet from the rail centre line.

    .. math::

        F_z &= F_{em}\Big(1 + \frac{2Δz}{π w_m} - \frac{2Δy}{π w_m}\,\mathrm{atan2}(Δy, Δz)
               \;\big[+\,\frac{|Δy|}{w_m}\ \text{for}\ \texttt{"printed"}\big]\Big)\\
        F_{lateral} &= -F_{em}\,\frac{2Δz}{π w_m}\,\mathrm{atan2}(Δy, Δz)

    (the paper's forms for Δz > 0, ``p.split_reading`` selects the reading: module docstring).
    F_lateral is the force on the magnet along +Δy (restoring). Values and gradients are finite
    for all Δz ≥ 0 and Δy, including Δy = 0 and Δz = 0; the ``"coenergy"`` form is smooth at
    Δy = 0 (∂F_z/∂Δy = 0, ∂F_lateral/∂Δy = −2F_em/(π w_m) there), the ``"printed"`` form has the
    |Δy| kink of the printed formula (its gradient at exactly Δy = 0 is JAX's one-sided
    d|Δy|/dΔy = 1).
    """
    check_positive("dz", dz, allow_zero=True, unit="m (the vertical airgap)")
    check_finite("dy", dy)
    check_finite("F_em", F_em)
    F_em, dz, dy = as_float(F_em), as_float(dz), as_float(dy)
    origin = (dz == 0) & (dy == 0)
    # atan2's derivative is 0/0 at the origin only: evaluate it at a safe point there and mask
    # the result, so neither branch of the where leaks NaN into the gradients.
    safe_dz = jnp.where(origin, jnp.ones_like(dz), dz)
    angle = jnp.where(origin, jnp.zeros_like(dz), jnp.arctan2(dy, safe_dz))
    k = 2.0 / (jnp.pi * p.w_m)
    F_z = F_em * (1.0 + k * dz - k * dy * angle)
    if p.split_reading == "printed":
        F_z = F_z + F_em * jnp.abs(dy) / p.w_m
    F_lateral = -F_em * k * dz * angle
    return F_z, F_lateral
