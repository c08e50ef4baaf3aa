r"""Two-dof heave model of the GA Urban Maglev vehicle (GA Urban Maglev §"2 dof model", eqs. 5, 8;
docs/PAPERS.md §1a).

A magnet frame (bogie) of mass m1 rides on the magnetic primary "spring" k1 (damping c1) over the
guideway elevation r(t); the car body m2 rides on the secondary k2, c2 (displacements upward from
static equilibrium, z1 magnet frame, z2 car body):

.. math::

    m_1 \ddot z_1 &= -k_1 (z_1 - r) - c_1(\dot z_1 - \dot r)
                    - k_2 (z_1 - z_2) - c_2(\dot z_1 - \dot z_2)\\
    m_2 \ddot z_2 &= -k_2 (z_2 - z_1) - c_2(\dot z_2 - \dot z_1)

State layout ``(magnet_disp, carbody_disp, magnet_vel, carbody_vel)`` = (z1, z2, ż1, ż2) [m, m/s].
Inputs ``("guideway", "guideway_rate")`` = (r [m], ṙ [m/s]): with c1 > 0 the guideway's velocity
enters through the primary damper, so it is an input of its own. In the frequency domain
ṙ = jω r: use :func:`freqresp_guideway` (or ``lti.freqresp_with_rate``), which combines the two
into the response to the elevation alone; in the time domain feed both columns to ``lti.lsim``.
With c1 = 0 (the paper's case) the ``guideway_rate`` column of B is zero.

Outputs: ``carbody_acc`` z̈2 [m/s²], ``carbody_disp`` z2 [m], ``gap`` z1 − r (magnet frame minus
guideway, the levitation-gap variation) [m], ``stroke`` z2 − z1 (secondary deflection) [m].

Nonlinear variant (GA §3.3: "a third degree polynomial was fit to the non-linear primary spring").
The primary restoring force on the magnet frame is the cubic in the gap variation δ = z1 − r

.. math:: F_1 = -(k_1 δ + k_{12} δ^2 + k_{13} δ^3) - c_1 \dot δ,

simulated with diffrax through :func:`vector_field` / :func:`outputs` and :func:`run`
(docs/contract.md: ``args = drives.Args(params, drive, excitation)``; ``drive.start`` locates the
magnet frame (the single point of the 1-D model) along the track; ``excitation`` is a
``guideway.profiles.Profile`` looked up at ``drive.position(t)``, a callable ``t -> (r, ṙ)``
such as a ``guideway.profiles.Traverse``, or ``None`` for a level guideway). The paper does not
print its coefficients; :func:`cubic_primary_coefficients` gives our documented choice (the cubic
Taylor polynomial of the Halbach lift's exponential gap law). With k12 = k13 = 0 (the default) the
vector field is exactly the linear model of :func:`state_space`, which is its linearisation at
δ = 0 in every case.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import drives, lti
from .._checks import as_float, check_choice, check_finite, check_positive, is_concrete
from .._params import ParamModule
from ..guideway.profiles import Profile
from ..simulate import Trajectory, simulate
from ..vehicles import ga_urban_maglev as ga

__all__ = [
    "Params",
    "state_space",
    "freqresp_guideway",
    "natural_frequencies",
    "cubic_primary_coefficients",
    "primary_force",
    "vector_field",
    "outputs",
    "initial_state",
    "run",
    "KIND",
    "STATES",
    "INPUTS",
    "OUTPUTS",
]

#: The model contract (docs/contract.md): linear (:func:`state_space`) with a time-domain form.
KIND = "time_domain"

STATES = ("magnet_disp", "carbody_disp", "magnet_vel", "carbody_vel")
INPUTS = ("guideway", "guideway_rate")
OUTPUTS = ("carbody_acc", "carbody_disp", "gap", "stroke")


class Params(ParamModule):
    r"""Parameters of the two-dof heave model (GA Urban Maglev eqs. 5, 8; docs/PAPERS.md §1a). Every
    field is a float array (differentiable).

    Concrete values are validated (masses and stiffnesses > 0, dampings ≥ 0, all finite:
    ``ValueError`` naming the field); traced values (inside ``jit``/``grad``/``vmap``) are not.
    """

    m1: jax.Array = eqx.field(converter=as_float)
    """Magnet-frame (levitation primary) mass [kg]."""
    m2: jax.Array = eqx.field(converter=as_float)
    """Car-body mass [kg]."""
    k1: jax.Array = eqx.field(converter=as_float)
    """Primary (magnetic) stiffness [N/m]."""
    c1: jax.Array = eqx.field(converter=as_float)
    """Primary damping [N·s/m]."""
    k2: jax.Array = eqx.field(converter=as_float)
    """Secondary stiffness [N/m]."""
    c2: jax.Array = eqx.field(converter=as_float)
    """Secondary damping [N·s/m]."""
    k1_2: jax.Array = eqx.field(converter=as_float, default=0.0)
    """Quadratic coefficient of the primary force law [N/m²] (0: linear primary)."""
    k1_3: jax.Array = eqx.field(converter=as_float, default=0.0)
    """Cubic coefficient of the primary force law [N/m³] (0: linear primary)."""

    def __check_init__(self):
        for name in ("m1", "m2", "k1", "k2"):
            check_positive(name, getattr(self, name))
        for name in ("c1", "c2"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("k1_2", "k1_3"):
            check_finite(name, getattr(self, name))

    @classmethod
    def ga_urban_maglev(cls, load: str = "half", primary: str = "linear", *, speed=20.0,
                        k1: str = "force_law") -> Params:  # fmt: skip
        r"""The GA Urban Maglev vehicle (``vehicles.ga_urban_maglev``; GA eqs. 5, 8, §3.3, §5.3) at
        ``speed`` [m/s] (default 20 m/s, GA Fig. 2) and ``load`` (``"empty"``, ``"half"`` — the
        paper's case — or ``"full"``).

        m1 = 4 860 kg (the levitation primary, GA §5.3), m2 = the sprung mass 4 640 / 8 140 /
        11 640 kg (the vehicle's 9 500 / 13 000 / 16 500 kg less m1), k2 = eq. 8's 3.317e5 N/m
        levelled to the load (∝ m2), c2 = 2.8e4 N·s/m, c1 = 0. ``k1="force_law"`` (default):
        the primary stiffness of the Halbach lift plus the LSM attraction at the levitated gap
        for this speed and load (1.27e7 N/m at 20 m/s, half full); ``k1="eq8"``: eq. 8's
        printed 2.728e7 N/m (at 20 m/s; the two cannot both hold, docs/design-notes.md "One GA
        vehicle"). ``speed`` may be traced (``vmap`` over speeds).

        ``primary="cubic"`` adds the nonlinear primary (GA §3.3): with the force law the cubic
        Taylor polynomial of the levitation force about the equilibrium, with eq. 8's k1
        :func:`cubic_primary_coefficients`; ``"linear"`` (default) leaves k12 = k13 = 0.
        """
        check_choice("load", load, ga.LOADS)
        check_choice("primary", primary, ("linear", "cubic"))
        check_choice("k1", k1, ("force_law", "eq8"))
        if k1 == "force_law":
            return cls(**ga.heave2dof_fields(load, speed, primary=primary))
        fields = ga.suspension_fields(load, ga.EQ8_K1)
        if primary == "cubic":
            fields["k1_2"], fields["k1_3"] = cubic_primary_coefficients(ga.EQ8_K1)
        return cls(**fields)


def state_space(params: Params) -> lti.StateSpace:
    r"""The linear model as an :class:`lti.StateSpace` (GA eqs. 5, 8; docs/PAPERS.md §1a): states
    (z1, z2, ż1, ż2) [m, m, m/s, m/s], inputs (r [m], ṙ [m/s]), outputs ``carbody_acc`` [m/s²],
    ``carbody_disp``, ``gap``, ``stroke`` [m] (module docstring).

    .. math::

        \dot x = A x + B \begin{bmatrix} r \\ \dot r\end{bmatrix}, \quad
        A = \begin{bmatrix} 0 & I \\ -M^{-1}K & -M^{-1}C_d \end{bmatrix}
    """
    p = params
    m1, m2, k1, c1, k2, c2 = p.m1, p.m2, p.k1, p.c1, p.k2, p.c2
    z = jnp.zeros_like(m1)
    one = jnp.ones_like(m1)
    # accelerations as rows over (z1, z2, v1, v2) and over (r, rdot)
    acc1 = jnp.stack([-(k1 + k2) / m1, k2 / m1, -(c1 + c2) / m1, c2 / m1])
    acc2 = jnp.stack([k2 / m2, -k2 / m2, c2 / m2, -c2 / m2])
    acc1_u = jnp.stack([k1 / m1, c1 / m1])
    acc2_u = jnp.stack([z, z])
    A = jnp.stack(
        [
            jnp.stack([z, z, one, z]),
            jnp.stack([z, z, z, one]),
            acc1,
            acc2,
        ]
    )
    B = jnp.stack([jnp.stack([z, z]), jnp.stack([z, z]), acc1_u, acc2_u])
    C = jnp.stack(
        [
            acc2,  # carbody_acc
            jnp.stack([z, one, z, z]),  # carbody_disp
            jnp.stack([one, z, z, z]),  # gap = z1 - r
            jnp.stack([-one, one, z, z]),  # stroke = z2 - z1
        ]
    )
    D = jnp.stack([acc2_u, jnp.stack([z, z]), jnp.stack([-one, z]), jnp.stack([z, z])])
    return lti.StateSpace(A, B, C, D, inputs=INPUTS, outputs=OUTPUTS, states=STATES)


def freqresp_guideway(params: Params, omega, outputs=OUTPUTS, **kwargs) -> jax.Array:
    r"""Frequency response of ``outputs`` to the guideway elevation r [m], with ṙ = jω r combined.

    Returns complex ``(n_out, 1, n_omega)``; ω in rad/s. E.g. ``carbody_disp`` is the paper's
    displacement transfer function T(ω) (GA eq. 1) and ``carbody_acc`` is −ω² T(ω).
    Keyword arguments go to ``lti.freqresp``.
    """
    sys = state_space(params).select(outputs=outputs)
    return lti.freqresp_with_rate(sys, omega, "guideway", "guideway_rate", **kwargs)


def natural_frequencies(params: Params) -> tuple[jax.Array, jax.Array]:
    r"""Uncoupled natural frequencies of GA eq. 5 [rad/s]: ω1 = √(k1/m1), ω2 = √(k2/m2)."""
    return jnp.sqrt(params.k1 / params.m1), jnp.sqrt(params.k2 / params.m2)


# --------------------------------------------------------------------------------------------
# Nonlinear (cubic primary) time-domain model
# --------------------------------------------------------------------------------------------

#: Halbach wavelength of the GA magnets [m] (docs/PAPERS.md §1b: λ = 0.4 m).
GA_HALBACH_WAVELENGTH = 0.4


def cubic_primary_coefficients(k1, wavelength=GA_HALBACH_WAVELENGTH):
    r"""Documented choice for the GA cubic primary spring (the paper does not print its fit).

    The Halbach lift falls exponentially with the gap, F ∝ exp(−2kδ) with k = 2π/λ (docs/PAPERS.md
    §1b,
    eq. 9 reading). Scaling that law so that its slope at δ = 0 equals the paper's equivalent
    stiffness k1, F = F0·exp(−2kδ) with F0 = k1/(2k), and keeping its cubic Taylor polynomial:

    .. math:: F(δ) - F_0 ≈ -k_1 δ + k_1 k δ^2 - \tfrac{2}{3} k_1 k^2 δ^3,

    so k12 = −k1·k [N/m²] and k13 = (2/3)·k1·k² [N/m³] in F1 = −(k1 δ + k12 δ² + k13 δ³). For GA
    (k1 = 2.728e7 N/m, λ = 0.4 m): k12 = −4.285e8 N/m², k13 = 4.487e9 N/m³; the correction is
    k·δ ≈ 4.7 % of the linear force at δ = 3 mm. (The paper's k1 also contains the series
    stiffness of the array support and the track, which this scaling lumps in.)

    Arguments:
        k1: linear primary stiffness [N/m].
        wavelength: Halbach wavelength λ [m].

    Returns:
        ``(k12, k13)``.
    """
    check_positive("k1", k1, unit="N/m")
    check_positive("wavelength", wavelength, unit="m")
    k = 2 * jnp.pi / wavelength
    return -k1 * k, (2.0 / 3.0) * k1 * k**2


def primary_force(params: Params, delta, delta_rate):
    r"""Primary force on the magnet frame [N]: −(k1 δ + k12 δ² + k13 δ³) − c1 δ̇.

    ``delta`` = z1 − r [m] (gap variation), ``delta_rate`` its rate [m/s]. Source: the cubic
    primary of GA §3.3 (:func:`cubic_primary_coefficients`).
    """
    p = params
    return -(p.k1 * delta + p.k1_2 * delta**2 + p.k1_3 * delta**3) - p.c1 * delta_rate


def _accelerations(y, r, rdot, p):
    z1, z2, v1, v2 = y[0], y[1], y[2], y[3]
    f2 = p.k2 * (z1 - z2) + p.c2 * (v1 - v2)  # secondary force on the car body
    a1 = (primary_force(p, z1 - r, v1 - rdot) - f2) / p.m1
    a2 = f2 / p.m2
    return a1, a2


def _args(args) -> drives.Args:
    args = drives.check_args(args, "heave2dof", Params, drives=(), excitation=())
    ex, drive = args.excitation, args.drive
    if not (ex is None or isinstance(ex, Profile) or callable(ex)):
        raise TypeError(
            "heave2dof: args.excitation must be a guideway.profiles.Profile, a callable "
            f"t -> (r, rdot) or None; got {type(ex).__name__}"
        )
    # the drive places the frame on a Profile; a callable excitation carries its own motion
    is_drive = isinstance(drive, drives.ConstantSpeed | drives.TakeOff)
    if not (is_drive or (drive is None and not isinstance(ex, Profile))):
        raise TypeError(
            "heave2dof: args.drive must be one of ConstantSpeed, TakeOff (or None with a "
            f"callable or no excitation); got {type(drive).__name__}"
        )
    return args


def _guideway(t, args: drives.Args):
    """(r [m], ṙ [m/s]) under the magnet frame at time t."""
    ex = args.excitation
    if ex is None:
        zero = 0.0 * jnp.asarray(t)
        return zero, zero
    if isinstance(ex, Profile):
        x, v = args.drive(t)
        return ex.value(x), v * ex.slope(x)
    return ex(t)


def vector_field(t, y, args):
    r"""dy/dt for diffrax; ``y`` = (z1, z2, ż1, ż2) (module state layout) [m, m/s].

    ``args = drives.Args(params, drive, excitation)`` (a plain 3-tuple is converted; anything
    else is a ``TypeError``): the guideway elevation r [m] and its rate ṙ [m/s] under the
    magnet frame come from ``excitation`` — a ``Profile`` looked up at ``drive.position(t)``
    (ṙ = v·dr/dx), a callable ``t -> (r, ṙ)`` (e.g. a ``guideway.profiles.Traverse``; the drive
    is then not used and may be ``None``), or ``None`` (level: r = ṙ = 0). GA eqs. 5, 8 with
    the cubic primary of GA §3.3.
    """
    args = _args(args)
    r, rdot = _guideway(t, args)
    a1, a2 = _accelerations(y, r, rdot, args.params)
    return jnp.stack([y[2], y[3], a1, a2])


def outputs(t, y, args) -> dict:
    """Named outputs at time t (module docstring: ``carbody_acc`` [m/s²], ``carbody_disp``,
    ``gap``, ``stroke`` [m]) for :func:`maglev_jax.simulate.simulate`; ``args`` as
    :func:`vector_field`. Source: GA eqs. 5, 8."""
    args = _args(args)
    r, rdot = _guideway(t, args)
    _, a2 = _accelerations(y, r, rdot, args.params)
    return {"carbody_acc": a2, "carbody_disp": y[1], "gap": y[0] - r, "stroke": y[1] - y[0]}


def initial_state(params: Params, drive, excitation=None) -> jax.Array:
    r"""Both bodies on the guideway under the magnet frame at t = 0, moving with it:
    y = (r(0), r(0), ṙ(0), ṙ(0)) [m, m, m/s, m/s] (zeros over a level guideway): the static
    equilibrium of the linear model riding the local level. Source: assumed (our start-up
    choice; the coordinates are deviations from static equilibrium, GA eq. 5)."""
    args = _args((params, drive, excitation))
    r, rdot = _guideway(0.0, args)
    zero = 0.0 * params.m1
    return jnp.stack([r + zero, r + zero, rdot + zero, rdot + zero])


def _natural_t1(drive, excitation):
    """Until the magnet frame reaches the end of a profile excitation [s]."""
    if not isinstance(excitation, Profile):
        raise ValueError("t1 must be given unless the excitation is a guideway Profile "
                         "(the run then ends at the profile's end)")  # fmt: skip
    if isinstance(drive, drives.ConstantSpeed):
        check_positive("drive.speed", drive.speed, unit="m/s (t1=None runs to the profile's end)")
        return (excitation.x0 + excitation.length - drive.start) / drive.speed
    raise ValueError("t1 must be given for a TakeOff drive")


def run(params: Params, drive, excitation=None, *, t1=None, n_save: int = 1001,
        **simulate_kwargs) -> Trajectory:  # fmt: skip
    r"""Simulate the heave model along ``drive`` over ``excitation`` (:func:`vector_field`) from
    :func:`initial_state` to ``t1`` [s] (``None``: until the magnet frame reaches the end of a
    ``Profile`` excitation, at constant speed), ``n_save`` equally spaced saves with
    :func:`outputs`; ``drive.jump_times`` go to ``jump_ts``. Keyword arguments go to
    :func:`maglev_jax.simulate.simulate` (defaults rtol = 1e-8, atol = 1e-11: the state is
    mm-sized). Integrated with diffrax (GA eqs. 5, 8; GA §3.3)."""
    args = _args((params, drive, excitation))
    t1 = _natural_t1(drive, excitation) if t1 is None else t1
    if is_concrete(t1):
        check_positive("t1", t1, unit="s")
    kw = dict(rtol=1e-8, atol=1e-11)
    if drive is not None and drive.jump_times:
        kw["jump_ts"] = jnp.asarray(drive.jump_times)
    kw.update(simulate_kwargs)
    if "saveat" in kw:
        n_save = None
    return simulate(vector_field, initial_state(params, drive, excitation), t1, args=args,
                    n_save=n_save, outputs=outputs, **kw)  # fmt: skip
