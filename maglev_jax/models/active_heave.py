r"""Two-dof repulsive maglev suspension with an LQR-controlled pneumatic actuator (Nagai, Moran &
Tanaka 1990, eqs. 1–7, Tables 1–2; docs/PAPERS.md §2).

A truck of mass m1 rides on the linearised magnetic primary k1 (damping c1, 0 by default) over the
guideway elevation x0; the car body m2 rides on the passive secondary k2, c2 in parallel with a
pneumatic actuator of piston area A0 whose chamber pressure variation P pushes the car body up
with A0·P (reaction −A0·P on the truck). Displacements upward from static equilibrium:

.. math::

    m_2 \ddot x_2 &= -k_2 Δx_2 - c_2 (\dot x_2 - \dot x_1) + A_0 P\\
    m_1 \ddot x_1 &= -k_1 Δx_1 - c_1 (\dot x_1 - \dot x_0)
                     + k_2 Δx_2 + c_2 (\dot x_2 - \dot x_1) - A_0 P\\
    C_s \dot P &= (u - P)/R_p - A_0 (\dot x_2 - \dot x_1)

(the last is docs/PAPERS.md's reading of eq. 3: valve command u [Pa] through the valve resistance
Rp,
chamber capacity Cs, volume change by the piston). Its cut-off is 1/(2π Rp Cs).

State layout (eq. 4) ``STATES`` = (Δx1 = x1 − x0, Δx2 = x2 − x1, ẋ1, ẋ2, P)
[m, m, m/s, m/s, Pa].

Inputs ``INPUTS`` = ("u", "guideway_velocity"): the valve command u [Pa] and the guideway
velocity ẋ0 [m/s]. The guideway enters only through Δẋ1 = ẋ1 − ẋ0 (and c1), so its natural
excitation input is the velocity ẋ0, not x0. For the guideway displacement PSD of eq. 7,
Φ(ω) = A·v/ω², the velocity PSD is ω²Φ = A·v: white (:func:`guideway_velocity_psd`).

Outputs ``OUTPUTS``: ``carbody_acc`` ẍ2 [m/s²], ``carbody_disp_rel`` Δx2 [m] (secondary stroke),
``gap`` Δx1 [m] (levitation-gap variation), ``truck_acc`` ẍ1 [m/s²], ``actuator_force`` A0·P [N],
``truck_vel`` ẋ1 [m/s], ``carbody_vel`` ẋ2 [m/s], ``pressure`` P [Pa].
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import lti
from .._checks import as_float, check_finite, check_positive, is_concrete
from .._params import ParamModule
from ..control.dlqr import dlqr_continuous_cost
from ..control.lqr import lqr
from ..control.sampled import SampledLoop

__all__ = [
    "Params",
    "KIND",
    "STATES",
    "INPUTS",
    "OUTPUTS",
    "mass_ratio",
    "natural_frequencies_hz",
    "actuator_cutoff_hz",
    "guideway_velocity_psd",
    "state_space",
    "passive",
    "performance_weights",
    "closed_loop",
    "lqr_gain",
    "guideway_step",
    "TABLE3_H",
    "TABLE3_GAINS",
    "PAPER_GAIN_STATES",
    "SENSORS",
    "SAMPLING_PERIOD",
    "measured_state_matrix",
    "paper_gains",
    "sampled_gain",
    "default_washout",
    "as_built",
    "as_built_step",
]

#: The model contract (docs/contract.md): linear only (:func:`state_space`).
KIND = "linear"
STATES = ("gap", "carbody_disp_rel", "truck_vel", "carbody_vel", "pressure")
INPUTS = ("u", "guideway_velocity")
OUTPUTS = (
    "carbody_acc",
    "carbody_disp_rel",
    "gap",
    "truck_acc",
    "actuator_force",
    "truck_vel",
    "carbody_vel",
    "pressure",
)


class Params(ParamModule):
    r"""Parameters of the active two-dof suspension (Nagai, Moran & Tanaka 1990, Tables 1–2;
    docs/PAPERS.md §2). Every field is a float array.

    Concrete values are validated (m1, m2, k1, k2, A0, Cs, Rp > 0; c1, c2 ≥ 0; all finite:
    ``ValueError`` naming the field); traced values (inside ``jit``/``grad``/``vmap``) are not.
    """

    m1: jax.Array = eqx.field(converter=as_float)
    """Truck (primary, magnet-carrying) mass [kg]."""
    m2: jax.Array = eqx.field(converter=as_float)
    """Car-body mass [kg]."""
    k1: jax.Array = eqx.field(converter=as_float)
    """Equivalent (linearised) magnetic primary stiffness [N/m]."""
    c1: jax.Array = eqx.field(converter=as_float)
    """Primary damping [N·s/m] (0 in the paper)."""
    k2: jax.Array = eqx.field(converter=as_float)
    """Passive secondary stiffness [N/m]."""
    c2: jax.Array = eqx.field(converter=as_float)
    """Passive secondary damping [N·s/m]."""
    A0: jax.Array = eqx.field(converter=as_float)
    """Actuator piston cross-section [m²]."""
    Cs: jax.Array = eqx.field(converter=as_float)
    """Equivalent pneumatic capacity of the chamber [m³/Pa]."""
    Rp: jax.Array = eqx.field(converter=as_float)
    """Valve (flow) resistance [Pa·s/m³]."""

    def __check_init__(self):
        for name in ("m1", "m2", "k1", "k2", "A0", "Cs", "Rp"):
            check_positive(name, getattr(self, name))
        for name in ("c1", "c2"):
            check_positive(name, getattr(self, name), allow_zero=True)

    @classmethod
    def nagai_lab(cls, **overrides) -> Params:
        """The small laboratory model (Nagai Table 1); keyword overrides replace fields."""
        values = dict(
            m1=7.23,
            m2=18.2,
            k1=4.85e3,
            c1=0.0,
            k2=1.57e3,
            c2=43.0,
            A0=2.64e-4,
            Cs=1.2e-10,
            Rp=1.80e9,
        )
        return cls(**{**values, **overrides})

    @classmethod
    def mlu001(cls, **overrides) -> Params:
        """The full-size JNR MLU001 model (Nagai Table 2); keyword overrides replace fields."""
        values = dict(
            m1=6000.0, m2=4000.0, k1=1.00e6, c1=0.0, k2=3.55e5, c2=4.70e4, A0=1.13e-2, Cs=1.25e-10,
            Rp=5.01e8,
        )  # fmt: skip
        return cls(**{**values, **overrides})


def mass_ratio(params: Params) -> jax.Array:
    """Car-body to truck mass ratio m2/m1 [-] (Nagai 1990 Tables 1–2: 2.52 lab, 0.66 MLU001)."""
    return params.m2 / params.m1


def natural_frequencies_hz(params: Params) -> tuple[jax.Array, jax.Array]:
    """Uncoupled undamped natural frequencies [Hz]: (secondary √(k2/m2)/2π, primary √(k1/m1)/2π),
    as Nagai 1990 Tables 1–2 list them (1.48/4.12 Hz lab, 1.50/2.05 Hz MLU001)."""
    p = params
    return jnp.sqrt(p.k2 / p.m2) / (2 * jnp.pi), jnp.sqrt(p.k1 / p.m1) / (2 * jnp.pi)


def actuator_cutoff_hz(params: Params) -> jax.Array:
    """Actuator cut-off frequency 1/(2π Rp Cs) [Hz] of docs/PAPERS.md §2's reading of Nagai eq. 3
    (0.74 Hz lab, 2.54 Hz MLU001, as Tables 1–2)."""
    return 1.0 / (2 * jnp.pi * params.Rp * params.Cs)


def guideway_velocity_psd(A, speed) -> jax.Array:
    r"""Constant one-sided PSD of the guideway velocity ẋ0 for Nagai eq. 7 [(m/s)²/(rad/s)].

    Convention: Φ_disp(ω) = A·v/ω² is taken as the one-sided (ω ≥ 0) displacement PSD per rad/s
    [m²/(rad/s)]; then Φ_vel(ω) = ω² Φ_disp(ω) = A·v, white. ``A`` [m] is the roughness
    parameter (1.5e-6 m in the paper), ``speed`` v [m/s] the vehicle speed.
    """
    check_positive("A", A, allow_zero=True, unit="m")
    check_positive("speed", speed, allow_zero=True, unit="m/s")
    return as_float(A) * as_float(speed)


def _matrices(p: Params):
    m1, m2, k1, c1, k2, c2, A0, Cs, Rp = (
        p.m1, p.m2, p.k1, p.c1, p.k2, p.c2, p.A0, p.Cs, p.Rp
    )  # fmt: skip
    z = jnp.zeros_like(m1)
    one = jnp.ones_like(m1)
    # rows over the states (Δx1, Δx2, ẋ1, ẋ2, P) and over the inputs (u, ẋ0)
    acc1 = jnp.stack([-k1 / m1, k2 / m1, -(c1 + c2) / m1, c2 / m1, -A0 / m1])
    acc2 = jnp.stack([z, -k2 / m2, c2 / m2, -c2 / m2, A0 / m2])
    acc1_u = jnp.stack([z, c1 / m1])
    acc2_u = jnp.stack([z, z])
    A = jnp.stack(
        [
            jnp.stack([z, z, one, z, z]),
            jnp.stack([z, z, -one, one, z]),
            acc1,
            acc2,
            jnp.stack([z, z, A0 / Cs, -A0 / Cs, -1 / (Rp * Cs)]),
        ]
    )
    B = jnp.stack(
        [
            jnp.stack([z, -one]),
            jnp.stack([z, z]),
            acc1_u,
            acc2_u,
            jnp.stack([1 / (Rp * Cs), z]),
        ]
    )
    e = jnp.eye(5, dtype=A.dtype)
    C = jnp.stack([acc2, e[1], e[0], acc1, A0 * e[4], e[2], e[3], e[4]])
    zu = jnp.stack([z, z])
    D = jnp.stack([acc2_u, zu, zu, acc1_u, zu, zu, zu, zu])
    return A, B, C, D


def state_space(params: Params) -> lti.StateSpace:
    """The open-loop model of Nagai 1990 eqs. 1–4 (docs/PAPERS.md §2; module docstring): inputs
    ("u", "guideway_velocity") = (valve command [Pa], ẋ0 [m/s]), states ``STATES``
    [m, m, m/s, m/s, Pa], outputs ``OUTPUTS`` (units in the module docstring)."""
    A, B, C, D = _matrices(params)
    return lti.StateSpace(A, B, C, D, inputs=INPUTS, outputs=OUTPUTS, states=STATES)


def passive(params: Params) -> lti.StateSpace:
    r"""The paper's passive reference: actuator connected but uncommanded (u = 0 held).

    The chamber still acts through Cs and Rp: with u = 0 the actuator force is
    −A0²Rp·s/(1 + Rp Cs s)·Δx2, a Maxwell element (spring A0²/Cs in series with a damper A0²Rp)
    in parallel with k2, c2. Input ("guideway_velocity",) ẋ0 [m/s], outputs ``OUTPUTS`` (units
    in the module docstring).
    """
    return state_space(params).select(inputs="guideway_velocity")


def performance_weights(params: Params, H, mu=1.0):
    r"""LQR weights ``(Q, R, N)`` of our reconstruction of Nagai eq. 6 (missing from the text).

    .. math::

        J = \int_0^\infty \left[ H (E_1 + μ E_2) + u^2 \right] dt, \qquad
        E_1 = \tfrac12 k_1 Δx_1^2 + \tfrac12 m_1 \dot x_1^2, \quad
        E_2 = \tfrac12 k_2 Δx_2^2 + \tfrac12 m_2 \dot x_2^2,

    the dynamical (potential plus kinetic, absolute velocities) energies of the primary and
    secondary suspensions [J], weighted by μ ≥ 0 [-] against each other and by H > 0 [Pa²/J]
    against the valve command u [Pa]. So Q = H·diag(k1/2, μk2/2, m1/2, μm2/2, 0), R = [[1]],
    N = 0. With u in Pa, J is in Pa²·s and H of order 1e12–1e14 (the paper's range) trades
    millijoules of vibration energy against kilopascals of command, which is the scale where the
    feedback changes the response without saturating the LQR.
    """
    check_positive("H", H)
    check_positive("mu", mu, allow_zero=True)
    p = params
    H, mu = as_float(H), as_float(mu)
    q = jnp.stack([p.k1, mu * p.k2, p.m1, mu * p.m2, jnp.zeros_like(p.m1)]) / 2
    Q = H * jnp.diag(q)
    R = jnp.ones((1, 1), dtype=Q.dtype)
    N = jnp.zeros((5, 1), dtype=Q.dtype)
    return Q, R, N


def lqr_gain(params: Params, H, mu=1.0) -> jax.Array:
    """The optimal state-feedback gain K (1, 5) for u = −K x under :func:`performance_weights`.

    Solved with :func:`maglev_jax.control.lqr.lqr` in scaled coordinates (the pressure state
    replaced by the equivalent piston displacement P·Cs/A0 [m]; the A entries A0/Cs ~ 1e8 and
    A0/m ~ 1e-6 otherwise defeat the sign-function Riccati solver for MLU001) and mapped back, so
    K is the gain on the module's state ``STATES`` (same K as ``control.lqr`` on the raw matrices).
    """
    Q, R, N = performance_weights(params, H, mu)
    sys = state_space(params)
    A, Bu = sys.A, sys.B[:, :1]
    t = jnp.stack([jnp.ones_like(params.A0)] * 4 + [params.A0 / params.Cs])  # x = diag(t) x̃
    At = A * t[None, :] / t[:, None]
    Bt = Bu / t[:, None]
    Qt = Q * t[None, :] * t[:, None]
    Kt, _, _ = lqr(At, Bt, Qt, R, N * t[:, None])
    return Kt / t[None, :]


def closed_loop(params: Params, K) -> lti.StateSpace:
    """The closed loop with u = −K x substituted (Nagai 1990 eq. 5); ``K`` shaped (1, 5) or (5,),
    in [Pa/m, Pa/m, Pa/(m/s), Pa/(m/s), Pa/Pa] over ``STATES`` (e.g. :func:`lqr_gain`).

    Input ("guideway_velocity",) ẋ0 [m/s], outputs ``OUTPUTS``.
    """
    K = jnp.asarray(K)
    if K.shape == (5,):
        K = K[None, :]
    if K.shape != (1, 5):
        raise ValueError(
            f"K must have shape (1, 5) or (5,) (one input, five states); got {K.shape}"
        )
    if is_concrete(K):
        check_finite("K", K)
    sys = state_space(params)
    Bu, Bg = sys.B[:, :1], sys.B[:, 1:]
    Du, Dg = sys.D[:, :1], sys.D[:, 1:]
    return lti.StateSpace(
        sys.A - Bu @ K,
        Bg,
        sys.C - Du @ K,
        Dg,
        inputs=("guideway_velocity",),
        outputs=OUTPUTS,
        states=STATES,
    )


def guideway_step(sys: lti.StateSpace, duration=4.0, dt=1e-3, height=1.0) -> dict[str, jax.Array]:
    r"""Response of :func:`passive` or :func:`closed_loop` to a guideway step x0 = h·1(t).

    A step in x0 is an impulse h·δ(t) in the model's input ẋ0, so it is the free response from
    x(0⁺) = h·b, b the input column of ``"guideway_velocity"`` (Δx1(0⁺) = −h: the magnet has not
    moved yet; with c1 > 0 also ẋ1(0⁺) = c1·h/m1), simulated exactly by :func:`lti.lsim` (zero
    input). Impulsive output terms D·h·δ at t = 0 (car-body and truck acceleration when c1 > 0) are
    not represented.

    Returns ``{"t": (n,), "truck": x1, "carbody": x2, <every output of sys>}`` with the absolute
    displacements x1 = Δx1 + h and x2 = Δx2 + Δx1 + h [m] (both settle at h), n = duration/dt;
    ``duration``, ``dt`` [s], ``height`` h [m]. Source: the guideway step responses of Nagai 1990
    (docs/PAPERS.md §2: car-body overshoot 85 % passive).
    """
    check_positive("duration", duration, unit="s")
    check_positive("dt", dt, unit="s")
    check_finite("height", height)
    if "guideway_velocity" not in sys.inputs or not {"gap", "carbody_disp_rel"} <= set(sys.outputs):
        raise ValueError(
            "guideway_step needs a system with input 'guideway_velocity' and outputs 'gap' and "
            f"'carbody_disp_rel' (from passive() or closed_loop()); got inputs {sys.inputs}, "
            f"outputs {sys.outputs}"
        )
    n = int(round(float(duration) / float(dt)))
    g = sys.select(inputs="guideway_velocity")
    h = as_float(height)
    y = lti.lsim(g, jnp.zeros((n, 1)), dt, x0=h * g.B[:, 0])
    out = {name: y[:, i] for i, name in enumerate(g.outputs)}
    x1 = out["gap"] + h
    return {"t": jnp.arange(n) * dt, "truck": x1, "carbody": x1 + out["carbody_disp_rel"], **out}


# --------------------------------------------------------------------------------------------
# the controller as built (Nagai 1990 §2): a 50 Hz microcomputer, four sensors, PWM valves
# --------------------------------------------------------------------------------------------

#: The rig's sampling period [s]: "the sampling frequency ... is determined to be 50 Hz so that the
#: sampling time 20 msec is long enough to realize the advanced control" (Nagai 1990 §2).
SAMPLING_PERIOD = 0.02

#: The state order of the paper's gains f1…f5 (Table 3), inferred (docs/design-notes.md, "Nagai
#: as built"): f2 is "the car absolute vertical velocity feedback gain" and f3 "the acceleration
#: feedback gain" (§2), and the four sensors measure Δx2 (potentiometer), ẍ2 and ẍ1
#: (accelerometers) and Δx1 (gap sensor), the velocities ẋ2, ẋ1 "calculated from the measured
#: acceleration". So (Δx2, ẋ2, ẍ2, Δx1, ẋ1) [m, m/s, m/s², m, m/s]: every one a measured signal,
#: and a full state (the pressure P enters through ẍ2). Units of the gains with u in Pa: [Pa/m,
#: Pa/(m/s), Pa/(m/s²), Pa/m, Pa/(m/s)].
PAPER_GAIN_STATES = ("carbody_disp_rel", "carbody_vel", "carbody_acc", "gap", "truck_vel")

#: The rig's four sensors (Nagai 1990 Fig. 2: potentiometer No. 9, accelerometers No. 4, gap
#: sensor No. 14), as outputs of :func:`state_space`.
SENSORS = ("carbody_disp_rel", "carbody_acc", "gap", "truck_acc")

#: Table 3's weights H (MLU001), as printed [the paper's unit of H].
TABLE3_H = (0.5e14, 1.0e14, 5.0e14, 10.0e14)

#: Table 3's optimal gains f1…f5 (rows, over :data:`PAPER_GAIN_STATES`) for each H of
#: :data:`TABLE3_H` (columns), read from the raw text of the table (its 20 numbers, in the text's
#: order column by column for f1/f2 and row by row for f3…f5; each row is monotonic in H). The
#: f1 entry at H = 1.0e14 prints as "o .I.60x108": its first digit is illegible (0.160e8 would
#: break f1's monotonic rise, 0.460e8 keeps it), so it is NaN here and left out of every fit.
#: Units as :data:`PAPER_GAIN_STATES` with the paper's unit of u.
TABLE3_GAINS = (
    (0.277e8, float("nan"), 0.130e9, 0.195e9),
    (0.600e7, 0.990e7, 0.206e8, 0.429e8),
    (0.215e6, 0.315e6, 0.661e6, 0.867e6),
    (-0.179e9, -0.263e9, -0.608e9, -0.861e9),
    (-0.405e7, -0.515e7, -0.717e7, -0.730e7),
)


def measured_state_matrix(params: Params) -> jax.Array:
    """The (5, 5) matrix M with (Δx2, ẋ2, ẍ2, Δx1, ẋ1) = M x over ``STATES`` (the paper's gain
    coordinates :data:`PAPER_GAIN_STATES`, [m, m/s, m/s², m, m/s]); invertible because ẍ2 carries
    the pressure A0·P/m2. Source: Nagai 1990 eqs. 1–4 (module docstring)."""
    C = state_space(params).C
    e = jnp.eye(5, dtype=C.dtype)
    return jnp.stack([e[1], e[3], C[0], e[0], e[2]])


def paper_gains(params: Params, K) -> jax.Array:
    """The gains F (5,) in the paper's coordinates (:data:`PAPER_GAIN_STATES`) of the state
    feedback u = −K x: F = K_x M⁻¹ (:func:`measured_state_matrix`), K_x the first five columns of
    ``K`` (1, 5) or (1, 6) (a delay-aware gain's last column, on the previous command, is not a
    state of the paper). Units [Pa/m] on Δx2 and Δx1, [Pa/(m/s)] on the velocities,
    [Pa/(m/s²)] on ẍ2. Source: Nagai 1990
    Table 3's layout (f1…f5)."""
    K = jnp.asarray(K).reshape(1, -1)
    if K.shape[1] not in (5, 6):
        raise ValueError(f"K must have 5 or 6 columns (STATES, + previous command); got {K.shape}")
    return jnp.linalg.solve(measured_state_matrix(params).T, K[0, :5])


def sampled_gain(params: Params, H, mu=1.0, *, period=SAMPLING_PERIOD, delay=True) -> jax.Array:
    r"""The sampled-data LQR of our eq. 6 at the sampling period T: the plant and the cost
    (:func:`performance_weights`) discretised exactly for a zero-order-hold command
    (:func:`maglev_jax.control.dlqr.dlqr_continuous_cost`), optionally with one sample of
    computation delay. Returns K (1, 5) on ``STATES`` (u_k = −K x_k, ``delay=False``) or (1, 6) on
    (``STATES``, u_{k−1}) (``delay=True``: the command computed at t_k acts from t_{k+1}); units
    [Pa/m, Pa/m, Pa/(m/s), Pa/(m/s), Pa/Pa, Pa/Pa]. ``period`` T [s] > 0. Differentiable in H,
    μ, T and the parameters. As T → 0 without delay it tends to :func:`lqr_gain` (tested).
    Source: Nagai 1990 §2 (50 Hz microcomputer); Franklin, Powell & Workman 1998 §9 (sampled
    LQR)."""
    check_positive("period", period, unit="s")
    Q, R, N = performance_weights(params, H, mu)
    sys = state_space(params)
    A, Bu = sys.A, sys.B[:, :1]
    t = jnp.stack([jnp.ones_like(params.A0)] * 4 + [params.A0 / params.Cs])  # as lqr_gain
    At = A * t[None, :] / t[:, None]
    Kt, _, _ = dlqr_continuous_cost(
        At, Bu / t[:, None], Q * t[None, :] * t[:, None], R, N * t[:, None], as_float(period),
        delay=delay,
    )  # fmt: skip
    scale = jnp.concatenate([t, jnp.ones((Kt.shape[1] - 5,), t.dtype)])
    return Kt / scale[None, :]


def default_washout(params: Params) -> jax.Array:
    """The washout time constant [s] of the velocity integrators: the corner 1/(2πτ) a decade
    below the model's lowest uncoupled natural frequency (1.07 s lab, 1.06 s MLU001). Our
    choice (the paper only says the velocities are "calculated from the measured acceleration"):
    an accelerometer's offset makes a pure integrator drift, so a real one leaks. Source: Nagai
    1990 §2; the decade rule for high-pass corners."""
    f2, f1 = natural_frequencies_hz(params)
    return 10.0 / (2 * jnp.pi * jnp.minimum(f1, f2))


def as_built(
    params: Params,
    K,
    *,
    period=SAMPLING_PERIOD,
    delay=True,
    velocity: str = "integrated",
    washout=None,
    u_max=jnp.inf,
    substeps: int = 20,
) -> SampledLoop:
    r"""The rig's loop (Nagai 1990 §2) as a :class:`~maglev_jax.control.sampled.SampledLoop`:
    the continuous plant :func:`state_space` (disturbance: the guideway velocity ẋ0 [m/s];
    outputs ``OUTPUTS``) under the microcomputer sampling every ``period`` T [s].

    - ``K``: a state-feedback gain (1, 5) on ``STATES`` (e.g. :func:`lqr_gain`, or
      :func:`sampled_gain` with ``delay=False``), or (1, 6) with the previous command (a
      delay-aware :func:`sampled_gain`, ``delay=True``). It is applied in the paper's coordinates
      F = :func:`paper_gains` — on measured signals, as the microcomputer did.
    - ``velocity="integrated"`` (the rig): the four :data:`SENSORS` are sampled; ẋ2 and ẋ1 are
      their accelerations integrated by the trapezoidal rule with a washout (leak) of time
      constant ``washout`` [s] (default :func:`default_washout`; ``inf``: a pure integrator),
      v̂_k = λ v̂_{k−1} + (T/2)(a_k + a_{k−1}), λ = e^{−T/τ} — four controller states.
      ``"true"``: the five coordinates are read exactly (the velocities as if measured).
    - ``delay``: one sample of computation delay (the command reaches the valve one period later).
    - ``u_max`` [Pa]: the valve command saturates at ±u_max (simulation only). The valve is the
      PWM pair as an averaged model: the command is the duty-cycle average over the period, held
      (zero-order hold). Why averaged, not switched: the PWM carrier is not given, and the chamber
      (cut-off 0.74 Hz lab, 2.54 Hz MLU001) passes a 50 Hz-or-faster carrier ripple attenuated
      by more than 30 dB.
    - ``substeps``: plant sub-steps per period for the simulation and the spectrum.

    Source: Nagai 1990 §2 (Fig. 2's apparatus), Table 3 (the gains' layout).
    """
    from .._checks import check_choice

    check_choice("velocity", velocity, ("integrated", "true"))
    check_positive("period", period, unit="s")
    K = jnp.asarray(K).reshape(1, -1)
    if K.shape[1] == 6 and not delay:
        raise ValueError("K has 6 columns (a delay-aware gain) but delay=False: pass delay=True")
    if K.shape[1] not in (5, 6):
        raise ValueError(f"K must have shape (1, 5) or (1, 6); got {K.shape}")
    sys = state_space(params)
    F = paper_gains(params, K)
    f1, f2, f3, f4, f5 = F
    T = as_float(period)
    fu = K[0, 5] if K.shape[1] == 6 else jnp.zeros_like(T)
    Eu = -fu.reshape(1, 1)
    plant = dict(A=sys.A, Bu=sys.B[:, :1], bw=sys.B[:, 1], Co=sys.C, Do=sys.D[:, :1])
    common = dict(period=T, u_max=u_max, delay=delay, substeps=substeps, outputs=OUTPUTS)
    if velocity == "true":
        z = jnp.zeros((0, 0))
        return SampledLoop(
            **plant, Cy=measured_state_matrix(params), Ac=z, Bc=jnp.zeros((0, 5)),
            Cc=jnp.zeros((1, 0)), Dc=-F[None, :], Eu=Eu, **common,
        )  # fmt: skip
    tau = default_washout(params) if washout is None else as_float(washout)
    check_positive("washout", tau, unit="s", allow_inf=True)
    lam = jnp.exp(-T / tau)
    h = T / 2
    o = jnp.zeros_like(T)
    idx = {name: i for i, name in enumerate(OUTPUTS)}
    Cy = jnp.stack([sys.C[idx[s]] for s in SENSORS])  # Δx2, ẍ2, Δx1, ẍ1
    # controller state c_k = (v̂2_{k−1}, v̂1_{k−1}, ẍ2_{k−1}, ẍ1_{k−1})
    Ac = jnp.array([[lam, o, h, o], [o, lam, o, h], [o, o, o, o], [o, o, o, o]])
    Bc = jnp.array([[o, h, o, o], [o, o, o, h], [o, 1 + o, o, o], [o, o, o, 1 + o]])
    Cc = -jnp.stack([f2 * lam, f5 * lam, f2 * h, f5 * h])[None, :]
    Dc = -jnp.stack([f1, f3 + f2 * h, f4, f5 * h])[None, :]
    return SampledLoop(**plant, Cy=Cy, Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc, Eu=Eu, **common)


def as_built_step(
    params: Params, loop: SampledLoop, duration=5.0, height=1.0, *, phase=0.5, n_periods=None
):
    r"""Guideway step x0 = h·1(t − t_s) through the hybrid loop :func:`as_built`, with the valve
    saturation, the step arriving ``phase``·T after a sampling instant (0 ≤ phase < 1, rounded to
    the loop's sub-steps; 0.5 by default).

    The phase matters once the velocities are integrated: the step makes the truck's
    acceleration jump, and the trapezoidal rule credits the sampled jump with half a period of
    velocity whatever happened in between — no error on average over the phase, but from
    −T/2·Δa to +T/2·Δa for one step (the lab car's overshoot ranges over 4–41 % with the phase).
    A laboratory step is not synchronised with the microcomputer: average over phases to
    predict a measurement. The step is the jump Δx1 = −h at t_s; the record starts just after
    it (t = 0⁺).

    Returns ``{"t", "truck", "carbody", "u", <every output>}`` from the step on: ``t`` [s] since
    the step at the sub-step instants, the absolute displacements [m] (both settle at h), ``u``
    the saturated command per sample [Pa] (from the sample before the step); ``duration`` [s],
    ``height`` h [m]. Under ``jit``/``vmap`` the period may be traced: pass ``n_periods`` (the
    number of sampling periods) instead of relying on ``duration``; ``phase`` may be traced.
    Source: Nagai 1990 Fig. 4 (the rig's step responses)."""
    check_positive("duration", duration, unit="s")
    check_finite("height", height)
    if is_concrete(phase) and not 0.0 <= float(phase) < 1.0:
        raise ValueError(f"phase must lie in [0, 1) (a fraction of the period); got {phase!r}")
    if n_periods is None:
        if not is_concrete(loop.period):
            raise ValueError(
                "as_built_step: the loop's period is traced (inside jit/vmap); pass n_periods"
            )
        n_periods = int(round(float(duration) / float(loop.period)))
    m = loop.substeps
    h = as_float(height)
    j = jnp.clip(jnp.round(as_float(phase) * m), 0, m - 1).astype(jnp.int32)
    w = jnp.zeros((n_periods + 1) * m).at[j].set(h / loop.dt)  # ẋ0: an impulse of area h
    r = loop.simulate(n_periods + 1, w=w)
    N = n_periods * m
    o = jax.lax.dynamic_slice_in_dim(r["o"], j, N, axis=0)
    o = o.at[0].add(0.5 * h * (loop.Co @ loop.bw))  # t = 0⁺: after the jump, not half of it
    out = {name: o[:, i] for i, name in enumerate(loop.outputs)}
    x1 = out["gap"] + h
    return {"t": jnp.arange(N) * loop.dt, "truck": x1, "carbody": x1 + out["carbody_disp_rel"],
            "u": r["u"][:, 0], **out}  # fmt: skip
