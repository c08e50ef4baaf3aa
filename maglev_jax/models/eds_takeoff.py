r"""GA Urban Maglev take-off in surge and heave: Halbach EDS lift and drag, LSM lift and thrust,
landing wheels (GA §5.2–5.4, eqs. 13–21; docs/PAPERS.md §1c).

The vehicle (mass M, rigid) moves along the track (x, v = ẋ) and vertically (z, ż, upward). Its
Halbach arrays wrap the ladder track; the air clearance of :mod:`maglev_jax.magnets.halbach` is

.. math:: \mathrm{gap} = g_c + z

with g_c = h − d_tr = 25 mm the centred clearance (z = 0: track centred, both clearances 25 mm).
Forces on the vehicle:

.. math::

    M \dot v &= F_m(t, x, v) - F_\mathrm{drag}(\mathrm{gap}, v)\\
    M \ddot z &= F_\mathrm{lift}(\mathrm{gap}, v) + F_\mathrm{LSM} - M g + F_w(z, \dot z)

- Halbach lift and drag: :func:`maglev_jax.magnets.halbach.lift` / ``drag`` (whole-vehicle
  footprint, docs/PAPERS.md §1b).
- LSM lift: the attraction of the LSM's iron teeth on the vehicle's LSM poles, which grows as
  the vehicle rises towards them (GA §2: 20 % of the full vehicle's weight at rest, 40 % at the
  nominal 25 mm): ``halbach.lsm_attraction(lsm, gap)`` = F_n e^{κ(gap − 25 mm)}, F_n = 40 % of
  16 500 kg·g, κ = 4π/λ = 31.4 1/m (:class:`maglev_jax.magnets.halbach.LSMLift`; its negative
  heave stiffness κ·F_LSM enters the heave equation and the Hurwitz cubic). The curve fit
  ``halbach.lsm_lift`` is its change with lateral offset, zero here (no lateral motion).
  ``lsm=halbach.LSMLift.ga_urban_maglev("constant")`` is the earlier reading, 40 % at every
  gap.
- LSM thrust, GA eq. 21: F_m = a (x_des − x) + b (v_des − v), (x_des, v_des) = ``drive(t)``:
  a :class:`maglev_jax.drives.TakeOff` (from rest at ``accel`` to ``v_cruise``, then cruise:
  the GA take-off, ``control.propulsion.commanded_motion`` shifted by ``start``) or a
  :class:`~maglev_jax.drives.ConstantSpeed` (cruise).
- Landing wheels: a unilateral contact below z_w (the z at which the wheels touch), modelled as
  a stiff spring–damper with a smooth positive part (``guideway.contact.wheel_force``), so
  diffrax integrates it with an adaptive step and gradients stay finite.

*Wheel gap.* The paper does not give the clearance at which the wheels touch; the LSM law fixes
it: at rest on the wheels the LSM carries 20 % of the weight (GA §2), which the gap law does at
``halbach.lsm_rest_gap`` = 25 mm − ln 2/κ = 2.94 mm, the preset's ``wheel_gap`` (a field: change
it freely; a constant LSM law has no such gap, and the preset then keeps our earlier 5 mm). The
contact's static deflection under the remaining 80 % of the weight is 1.3 mm (k = 1e8 N/m), so
the vehicle rests at a clearance of about 1.6 mm.

State ``y = (x, v, z, ż)`` [m, m/s, m, m/s].

The model contract (docs/contract.md): ``args = drives.Args(params, drive, None)``;
``drive.start`` is the commanded position of the vehicle (its single point) at t = 0; no
excitation. :func:`run` simulates it (the take-off ``drives.TakeOff()``: 15 s by default).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import drives, lti
from .._checks import as_float, check_positive, check_range, is_concrete
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..control.propulsion import commanded_motion, lsm_thrust  # noqa: F401 - re-exported
from ..guideway.contact import wheel_force
from ..magnets import halbach
from ..simulate import Trajectory, simulate
from ..vehicles import ga_urban_maglev as ga_vehicle

__all__ = [
    "Params",
    "KIND",
    "STATES",
    "OUTPUTS",
    "vector_field",
    "outputs",
    "initial_state",
    "levitated_gap",
    "run",
    "liftoff_time",
    "energy_balance",
    "hurwitz",
    "critical_damping",
    "cruise_vector_field",
]

#: The model contract (docs/contract.md).
KIND = "time_domain"
STATES = ("x", "vx", "z", "vz")
#: Keys of :func:`outputs`.
OUTPUTS = ("x", "z", "vx", "ax", "vz", "thrust", "drag", "lift", "lsm_lift", "wheel", "gap")


class Params(ParamModule):
    """Surge–heave take-off model of the GA Urban Maglev (GA §5.2–5.4, eqs. 13–21; docs/PAPERS.md
    §1c; module docstring). Float fields are validated when concrete (``ValueError`` naming the
    field)."""

    mass: jax.Array = eqx.field(converter=as_float)
    """Vehicle mass M [kg] (16 500, the full vehicle: GA §2, §5.3)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """g [m/s²]."""
    wheel_gap: jax.Array = eqx.field(converter=as_float)
    """Upper air clearance at which the landing wheels touch [m] (preset: the LSM's rest gap,
    2.94 mm, where it carries 20 % of the weight, GA §2; module docstring)."""
    k_wheel: jax.Array = eqx.field(converter=as_float)
    """Total wheel contact stiffness [N/m]."""
    c_wheel: jax.Array = eqx.field(converter=as_float)
    """Total wheel contact damping [N·s/m]."""
    wheel_width: jax.Array = eqx.field(converter=as_float)
    """Smoothing length of the contact's positive part [m]."""
    a: jax.Array = eqx.field(converter=as_float)
    """LSM position gain of eq. 21 [N/m] (0.5e6)."""
    b: jax.Array = eqx.field(converter=as_float)
    """LSM motor damping of eq. 21 [N·s/m] (0 or 20 000)."""
    magnets: halbach.HalbachParams
    """Nested structure: the Halbach force law (:class:`~maglev_jax.magnets.halbach.HalbachParams`,
    whole-vehicle footprint; units on its fields)."""
    lsm: halbach.LSMLift
    """Nested structure: the LSM attraction against the gap
    (:class:`~maglev_jax.magnets.halbach.LSMLift`, GA §2: 20 % of the full vehicle's weight at
    rest, 40 % at 25 mm; units on its fields; its shares do not follow ``mass``)."""

    def __check_init__(self):
        for name in ("mass", "gravity", "k_wheel", "wheel_width"):
            check_positive(name, getattr(self, name))
        for name in ("c_wheel", "a", "b"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if is_concrete(self.wheel_gap):
            gmax = float(self.magnets.gap_max)
            check_range("wheel_gap", self.wheel_gap, 1e-4, gmax, unit="m")

    @classmethod
    def ga_urban_maglev(cls, **overrides) -> Params:
        """GA values (M = 16 500 kg, the full vehicle of ``vehicles.ga_urban_maglev``; the LSM
        attraction growing with the gap, ``halbach.LSMLift.ga_urban_maglev()``, GA §2;
        a = 0.5e6 N/m, b = 0; the GA command, 1 m/s² to 9 m/s, is the drive
        ``drives.TakeOff()``) and our wheel contact: touching at the LSM's rest gap (2.94 mm
        upper clearance, where it carries 20 % of the weight, GA §2; for a constant LSM law,
        which has no rest gap, our earlier 5 mm: Source: assumed), 1e8 N/m (1.3 mm static
        deflection), ζ ≈ 0.5 on the vehicle mass. Keyword overrides replace fields (``wheel_gap``
        is computed from the ``lsm`` and ``gravity`` given, unless it is given itself)."""
        values = dict(
            mass=ga_vehicle.total_mass("full"), gravity=STANDARD_GRAVITY, k_wheel=1e8,
            c_wheel=1.3e6, wheel_width=1e-4, a=0.5e6, b=0.0,
            magnets=halbach.HalbachParams.ga_urban_maglev(), lsm=halbach.LSMLift.ga_urban_maglev(),
        )  # fmt: skip
        values.update(overrides)
        if "wheel_gap" not in values:
            values["wheel_gap"] = _preset_wheel_gap(values["lsm"], values["gravity"])
        return cls(**values)


def _preset_wheel_gap(lsm: halbach.LSMLift, gravity) -> float:
    # the LSM's rest gap (20 % of the full vehicle's weight, GA §2); 5 mm for a constant law
    if float(np.asarray(lsm.decay)) == 0.0:
        return 5e-3
    weight = ga_vehicle.total_mass("full") * float(np.asarray(gravity))
    return float(halbach.lsm_rest_gap(lsm, 0.2, weight))


def _args(args) -> drives.Args:
    return drives.check_args(args, "eds_takeoff", Params)


def _forces(t, y, p: Params, drive):
    x, v, z, vz = y[0], y[1], y[2], y[3]
    gap = p.magnets.centred_gap + z
    x_des, v_des = drive(t)
    thrust = lsm_thrust(x, v, x_des, v_des, p.a, p.b)
    drag = halbach.drag(p.magnets, gap, v)
    lift = halbach.lift(p.magnets, gap, v)
    lsm = halbach.lsm_attraction(p.lsm, gap)
    wheel = wheel_force(gap - p.wheel_gap, vz, p.k_wheel, p.c_wheel, p.wheel_width)
    return {"thrust": thrust, "drag": drag, "lift": lift, "lsm_lift": lsm, "wheel": wheel,
            "gap": gap}  # fmt: skip


def vector_field(t, y, args):
    """dy/dt for y = (x [m], vx [m/s], z [m], vz [m/s]) at time t [s], ``args =
    drives.Args(params, drive, None)`` (a 3-tuple is converted; else ``TypeError``): the surge
    and heave equations of the module docstring (Halbach lift/drag of GA eqs. 9–10, the LSM
    attraction against the gap of GA §2, LSM thrust of GA eq. 21 on the drive's command,
    docs/PAPERS.md §1b–1c; wheel contact assumed)."""
    p, drive, _ = _args(args)
    f = _forces(t, y, p, drive)
    ax = (f["thrust"] - f["drag"]) / p.mass
    az = (f["lift"] + f["lsm_lift"] + f["wheel"]) / p.mass - p.gravity
    return jnp.stack([y[1], ax, y[3], az])


def outputs(t, y, args) -> dict:
    """x, z [m], vx, vz [m/s], ax [m/s²], drag, lift (Halbach), lsm_lift (the LSM attraction at
    the gap), thrust, wheel [N], gap [m] (``OUTPUTS``): the forces of :func:`vector_field` (GA
    eqs. 9–10, 21, §2; docs/PAPERS.md §1b–1c); ``args`` as there."""
    p, drive, _ = _args(args)
    f = _forces(t, y, p, drive)
    return {
        "x": y[0],
        "z": y[2],
        "vx": y[1],
        "ax": (f["thrust"] - f["drag"]) / p.mass,
        "vz": y[3],
        **f,
    }


def _rests(drive) -> bool:
    """True for a drive that starts from rest (a take-off, or standing)."""
    if isinstance(drive, drives.TakeOff):
        return True
    return is_concrete(drive.speed) and float(drive.speed) == 0.0


def initial_state(params: Params, drive, excitation=None, *, drop=1e-3) -> jax.Array:
    """The state at t = 0 [m, m/s, m, m/s]. A take-off (``drives.TakeOff()``: the GA command)
    or a standing drive: at rest at ``drive.start``, ``drop`` [m] above the wheels' contact
    (GA §5.3: "dropped slightly onto the wheels"). A cruise (``ConstantSpeed`` at V > 0): the
    levitated equilibrium at V (:func:`levitated_gap`), lagging the command by drag/a so that
    the thrust balances the drag. ``excitation`` must be ``None`` (this model has none)."""
    p = params
    _args((p, drive, excitation))
    if _rests(drive):
        check_positive("drop", drop, allow_zero=True, unit="m")
        z0 = p.wheel_gap - p.magnets.centred_gap + drop
        return jnp.stack([0.0 * z0 + drive.start, 0.0 * z0, z0, 0.0 * z0])
    v = drive.speed
    gap = levitated_gap(p, v)
    lag = halbach.drag(p.magnets, gap, v) / p.a
    return jnp.stack([drive.start - lag, v + 0.0 * gap, gap - p.magnets.centred_gap, 0.0 * gap])


def levitated_gap(p: Params, v) -> jax.Array:
    """Upper air clearance of the levitated equilibrium at speed v [m]: Halbach lift plus the
    LSM attraction at the gap carry M·g (``halbach.levitated_gap``; GA eqs. 9–10 and GA §2's
    LSM law, docs/PAPERS.md §1b). ``v`` in [m/s]; traced-safe (``vmap``/``grad``)."""
    return halbach.levitated_gap(p.magnets, p.lsm, v, p.mass * p.gravity)


def run(params: Params, drive, excitation=None, *, t1=None, n_save=3001, drop=1e-3,
        **simulate_kwargs) -> Trajectory:  # fmt: skip
    """Simulate the model along ``drive`` (``drives.TakeOff()``: the GA take-off from rest on
    the wheels, 1 m/s² to 9 m/s; a ``ConstantSpeed``: cruise) from :func:`initial_state`
    (``drop`` [m] as there) up to ``t1`` [s] (``None``: 15 s, the GA lift-off manoeuvre,
    GA §5.3–5.4, Fig. 6; docs/PAPERS.md §1c); ``n_save`` saved times (outputs in :func:`outputs`'
    units); ``drive.jump_times`` (the command's kink at t_c = v_cruise/accel) go to
    ``jump_ts``. Integrated with diffrax; extra keyword arguments go to ``simulate`` (rtol,
    atol, throw, solver...)."""
    p = params
    args = _args((p, drive, excitation))
    t1 = 15.0 if t1 is None else t1
    check_positive("t1", t1, unit="s")
    kw = dict(rtol=1e-8, atol=1e-10, max_steps=200_000)
    if drive.jump_times:
        kw["jump_ts"] = jnp.atleast_1d(jnp.stack(drive.jump_times))
    kw.update(simulate_kwargs)
    return simulate(vector_field, initial_state(p, drive, drop=drop), t1, args=args,
                    n_save=n_save, outputs=outputs, **kw)  # fmt: skip


def _liftoff_event(t, y, args):
    # clearance above the wheels' contact less the contact's smoothing width [m]; one function
    # object, so that simulate's compiled solve is reused across calls
    q = args.params
    return (q.magnets.centred_gap + y[2] - q.wheel_gap) - q.wheel_width


def liftoff_time(p: Params, drive=None, excitation=None, *, t1=15.0, drop=1e-3,
                 **kwargs) -> jax.Array:  # fmt: skip
    """The lift-off time [s] of a take-off along ``drive`` (default ``drives.TakeOff()``, the
    GA command): the first time after settling on the wheels that the clearance above the
    wheels' contact, gap − wheel_gap, crosses +``p.wheel_width`` upwards (the smooth contact's
    spring force is then k·w·ln(1 + e⁻¹) ≈ 0.31 k·w: 3.1 kN, 1.9 % of the weight, for the GA
    preset, falling about e-fold per further w), located by an event in ``simulate`` (NaN if
    it never lifts off before ``t1`` [s]). The solve starts once the drop has settled
    (t = 0.5 s, well before any lift). The paper's lift-off is at about 2.9 s (GA §5.4, Fig. 6;
    docs/PAPERS.md §1c)."""
    drive = drives.TakeOff() if drive is None else drive
    settle = run(p, drive, excitation, t1=0.5, n_save=2, drop=drop, **kwargs)
    y_settled = settle.ys[-1]

    kw = dict(rtol=1e-8, atol=1e-10, max_steps=200_000)
    kw.update(kwargs)
    traj = simulate(vector_field, y_settled, t1, t0=0.5, args=_args((p, drive, excitation)),
                    n_save=2, event=_liftoff_event, **kw)  # fmt: skip
    return traj.event_time


def energy_balance(traj: Trajectory, p: Params) -> dict:
    r"""Work and energy bookkeeping of a take-off [J], from the saved outputs (trapezoid rule).

    W_thrust = ∫F_m v dt must equal ΔKE + ΔPE_g + E_drag + E_wheel − W_lev, with KE = ½M(v² + ż²),
    PE_g = M g z, E_drag = ∫F_drag v dt (dissipated in the track), E_wheel = −∫F_w ż dt (stored in
    and dissipated by the wheel contact) and W_lev = ∫(F_lift + F_LSM) ż dt (the work of the
    levitation forces on the heave motion). The LSM attraction is conservative, so its share of
    W_lev, ``work_lsm`` = ∫F_LSM ż dt, equals the fall of its potential between the first and last
    saved gaps, ``work_lsm_exact`` = (F_LSM(gap₁) − F_LSM(gap₀))/κ (F_n·Δgap for κ = 0), in
    closed form. ``residual_rel`` is the mismatch of the balance relative to W_thrust: a check
    of the integration and of the force bookkeeping at the save resolution ([-]). Source:
    Newton's second law of the module docstring integrated against the velocities.
    """
    o = {k: np.asarray(v) for k, v in traj.outputs.items()}
    t = np.asarray(traj.ts)
    M, g = float(p.mass), float(p.gravity)
    integ = lambda f: float(np.trapezoid(f, t))  # noqa: E731
    w_thrust = integ(o["thrust"] * o["vx"])
    e_drag = integ(o["drag"] * o["vx"])
    e_wheel = -integ(o["wheel"] * o["vz"])
    w_lev = integ((o["lift"] + o["lsm_lift"]) * o["vz"])
    w_lsm = integ(o["lsm_lift"] * o["vz"])
    kappa, f_n = float(p.lsm.decay), float(p.lsm.force_nominal)
    gap0, gap1 = float(o["gap"][0]), float(o["gap"][-1])
    if kappa == 0.0:
        w_lsm_exact = f_n * (gap1 - gap0)
    else:
        w_lsm_exact = float(o["lsm_lift"][-1] - o["lsm_lift"][0]) / kappa
    ke = 0.5 * M * (o["vx"] ** 2 + o["vz"] ** 2)
    d_ke = float(ke[-1] - ke[0])
    d_pe = M * g * float(o["z"][-1] - o["z"][0])
    rhs = d_ke + d_pe + e_drag + e_wheel - w_lev
    return {
        "work_thrust": w_thrust,
        "delta_kinetic": d_ke,
        "delta_potential_gravity": d_pe,
        "dissipated_drag": e_drag,
        "wheel_energy": e_wheel,
        "work_levitation": w_lev,
        "work_lsm": w_lsm,
        "work_lsm_exact": w_lsm_exact,
        "residual_rel": abs(w_thrust - rhs) / abs(w_thrust),
    }


def cruise_vector_field(p: Params, v0, b, gap0=None):
    """The cruise model of GA §5.2 as ``f(t, y, args)`` on y = (v [m/s], z [m], ż [m/s]), ``args``
    unused: thrust F0 + b (v0 − v) [N] with F0 the drag at the levitated equilibrium (gap0 [m],
    default :func:`levitated_gap`), no position gain, wheels off; the lift is the total, Halbach
    plus the LSM attraction at the gap (``halbach.levitation_lift``). ``v0`` [m/s],
    ``b`` [N·s/m]."""
    gap0 = levitated_gap(p, v0) if gap0 is None else gap0
    f0 = halbach.drag(p.magnets, gap0, v0)

    def f(t, y, args):
        v, z, vz = y
        gap = p.magnets.centred_gap + z
        thrust = f0 + b * (v0 - v)
        ax = (thrust - halbach.drag(p.magnets, gap, v)) / p.mass
        az = halbach.levitation_lift(p.magnets, p.lsm, gap, v) / p.mass - p.gravity
        return jnp.stack([ax, vz, az])

    return f


def hurwitz(p: Params, v0, b) -> dict:
    r"""Surge–heave stability of the levitated cruise at speed v0 [m/s] with motor damping b
    [N·s/m] (GA eqs. 13–20): the vector field in (v, z, ż) — thrust F0 + b (v0 − v) holding the
    equilibrium, wheels off, position gain left out as in the paper; lift = Halbach + LSM
    attraction, so the LSM's negative heave stiffness is in the cubic — linearised with
    ``jax.jacfwd`` (``lti.linearize``) at the levitated equilibrium, its characteristic cubic
    (``lti.characteristic_polynomial``, Faddeev–LeVerrier), the roots, the Hurwitz minors and
    the stable flag.

    Returns ``{"coeffs", "roots", "eigenvalues", "minors", "stable", "gap", "A"}``; pure JAX
    (``vmap`` it over a (v0, b) grid). ``roots`` come from ``jnp.roots`` of ``coeffs`` and are
    an independent check of ``eigenvalues`` (of A).
    """
    gap0 = levitated_gap(p, v0)
    z0 = gap0 - p.magnets.centred_gap
    f = cruise_vector_field(p, v0, b, gap0)
    sys = lti.linearize(f, jnp.stack([jnp.asarray(v0, float), z0, 0.0 * z0]), None,
                        states=("vx", "z", "vz"))  # fmt: skip
    coeffs = lti.characteristic_polynomial(sys.A)
    minors, stable = lti.hurwitz(coeffs)
    return {
        "coeffs": coeffs,
        "roots": jnp.roots(coeffs, strip_zeros=False),
        "eigenvalues": jnp.linalg.eigvals(sys.A),
        "minors": minors,
        "stable": stable,
        "gap": gap0,
        "A": sys.A,
    }


def critical_damping(p: Params, v0) -> dict:
    r"""The motor damping above which the cruise at v0 is stable, in closed form from the cubic
    s³ + (D_v + b)/M s² − L_g/M s + [(D_v + b)(−L_g) + D_g L_v]/M² (D = drag, L = the total lift,
    Halbach + LSM attraction, ``halbach.levitation_lift``; subscripts partial derivatives in v and
    gap at the equilibrium; b in [N·s/m], v0 in [m/s]):

    - Δ1 > 0 ⟺ b > −∂D/∂v (gap held): the paper's eq. 20, ∂F_drag/∂v > ∂F_motor/∂v = −b;
    - the constant term > 0 ⟺ b > −dD/dv along the levitated equilibrium (gap following v),
      = −∂D/∂v + ∂D/∂g·(∂L/∂v)/(∂L/∂g), the stricter of the two (∂D/∂g < 0, ∂L/∂v > 0, ∂L/∂g < 0:
      the Halbach stiffness exceeds the LSM's negative stiffness κ·F_LSM);
    - Δ2 = −D_g L_v/M² > 0 always.

    Returns ``{"b_eq20_partial", "b_critical", "dD_dv", "dD_dgap", "dL_dv", "dL_dgap"}``."""
    gap0 = levitated_gap(p, v0)
    m = p.magnets
    D_v, D_g = jax.grad(halbach.drag, argnums=(2, 1))(m, gap0, jnp.asarray(v0, float))
    L_v, L_g = jax.grad(lambda g, v: halbach.levitation_lift(m, p.lsm, g, v), argnums=(1, 0))(
        gap0, jnp.asarray(v0, float)
    )
    return {
        "b_eq20_partial": -D_v,
        "b_critical": jnp.maximum(-D_v, -(D_v - D_g * L_v / L_g)),
        "dD_dv": D_v,
        "dD_dgap": D_g,
        "dL_dv": L_v,
        "dL_dgap": L_g,
    }
