r"""EMS levitation on a flexible girder: magnets under the library's gap controller, with a delayed
gap sensor, each carrying its share of a standing vehicle, on the modes of an elastic girder --
the vehicle–guideway coupled self-excited vibration of EMS lines (Zhou, Hansen & Li 2010; EMS
switch paper case 1, docs/PAPERS.md §5).

Coordinates and signs
---------------------
x_j [m] is magnet j's absolute vertical displacement, positive up; the girder's deflection under
it is r_j = Σ_k φ_kj q_k [m] (positive up), q_k [m] the modal coordinates of unit-amplitude
shapes φ_k (``Girder.shapes``: the shapes' values at the magnets). The gap is
g_j = z0 + r_j − x_j. The attraction F_j (:meth:`~maglev_jax.control.ems.EMSBlock.force`) acts
up on the magnet and down on the girder:

.. math::

    m\,\ddot x_j &= F_j - m g_n,\\
    M_k(\ddot q_k + 2ζ_kω_k\dot q_k + ω_k^2 q_k) &= -\sum_j φ_{kj} F_j + f_k(t),

with m the mass each magnet carries (its share of the vehicle, moving rigidly with it: no
secondary suspension), M_k the generalised modal masses, f_k the modal excitation force [N].
At rest the girder sags under the vehicle's weight, q_k = −Σ_j φ_kj m g_n / (M_k ω_k²), the
magnets sit at the target gap z0 and the controller states are zero
(:meth:`~maglev_jax.control.ems.EMSBlock.equilibrium`).

Each magnet has the library's gap controller (:class:`~maglev_jax.control.ems.EMSBlock`: coil
flux ψ, the five-state observer fed by the gap sensor and the accelerometer, the state-feedback
voltage law; EMS switch paper eqs. 14–16, Table 4). The gap sensor is delayed by τ_d
(``sensor_delay``): a first-order Padé approximant e^{−sτ} ≈ (1 − sτ/2)/(1 + sτ/2), one state
w_j per magnet, Δg_meas = w_j − Δg_j, ẇ_j = (2/τ_d)(2Δg_j − w_j). The accelerometer is not
delayed. The coil current follows the true gap (flux form).

States (``n_magnets`` × ``MAGNET_STATES`` then 2 × ``n_modes``): per magnet
(x, v, ψ, ξ1…ξ5, w), then (q_1 … q_n, q̇_1 … q̇_n).

Reduced case (:func:`reduced_polynomial`): one magnet on one girder mode with a PD law on the
delayed gap instead of the observer, Δv = k_p Δg_meas + k_d Δġ_meas, and the coil linearised
(eqs. 8–9): L0 Δi̇ = Δv − R Δi + K_i Δġ, ΔF = K_i Δi − K_z Δg. Its characteristic polynomial is
written in closed form, for the Routh–Hurwitz check of the eigenvalue analysis
(:mod:`maglev_jax.models.ems_guideway` tests).

A moving vehicle crosses :class:`Spans` (a line of simply supported spans, each mode's shape
nonzero on its own span only) at the drive's speed: the shapes at the magnets change with time,
so the system is time-varying (periodic over a span) and its stability is judged in the time
domain; the eigen-analysis (:func:`linearize`, :func:`poles`) is for the standing vehicle, or
for the vehicle frozen at one position (quasi-static).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import drives, lti
from .._checks import as_float, check_positive
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY
from ..control.ems import ControllerParams, EMSBlock, magnet_mass_share
from ..magnets import ems as magnet_ems
from ..magnets.ems import EMSMagnetParams

__all__ = [
    "KIND",
    "OUTPUTS",
    "Girder",
    "Spans",
    "Params",
    "ModalShaker",
    "MAGNET_STATES",
    "state_names",
    "equilibrium",
    "initial_state",
    "vector_field",
    "outputs",
    "run",
    "linearize",
    "poles",
    "damping_ratios",
    "ReducedParams",
    "reduced_state_matrix",
    "reduced_polynomial",
]

#: The model contract's kind (docs/contract.md): a time-domain model.
KIND = "time_domain"
#: The keys of :func:`outputs`.
OUTPUTS = ("gap", "current", "force", "rail", "modal")
#: The states of one magnet, in order.
MAGNET_STATES = ("x", "v", "psi", "xi1", "xi2", "xi3", "xi4", "xi5", "w")
_NM = len(MAGNET_STATES)
_MODEL = "models.ems_guideway"


class Girder(ParamModule):
    r"""The modes of an elastic girder as the magnets see them (module docstring): generalised
    modal masses, natural frequencies, damping ratios and the unit-amplitude shapes' values at
    the magnets. Source: modal superposition of an Euler–Bernoulli beam (e.g. Blevins, *Formulas
    for natural frequency and mode shape*, 1979, simply supported span).
    """

    frequency_hz: jax.Array = eqx.field(converter=as_float)
    """Natural frequencies f_k [Hz], shape (n_modes,), > 0."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Generalised modal masses M_k [kg] of the shapes as given, shape (n_modes,), > 0."""
    damping: jax.Array = eqx.field(converter=as_float)
    """Modal damping ratios ζ_k [-], shape (n_modes,), ≥ 0."""
    shapes: jax.Array = eqx.field(converter=as_float)
    """Shape values φ_kj [-] at the magnets, shape (n_modes, n_magnets)."""

    def __check_init__(self):
        check_positive("frequency_hz", self.frequency_hz, unit="Hz")
        check_positive("mass", self.mass, unit="kg")
        check_positive("damping", self.damping, allow_zero=True)
        if self.shapes.ndim != 2 or self.frequency_hz.shape != (self.shapes.shape[0],):
            raise ValueError(
                "shapes must be (n_modes, n_magnets) with n_modes = len(frequency_hz); got "
                f"shapes {self.shapes.shape}, frequency_hz {self.frequency_hz.shape}"
            )
        if self.mass.shape != self.frequency_hz.shape:
            raise ValueError(
                f"mass must have shape {self.frequency_hz.shape}; got {self.mass.shape}"
            )

    @classmethod
    def single_mode(cls, frequency_hz, mass, damping=0.02, n_magnets: int = 1) -> Girder:
        """One mode of frequency ``frequency_hz`` [Hz] and modal mass ``mass`` [kg] under
        ``n_magnets`` magnets at its antinode (φ = 1), damping ratio ``damping`` [-]."""
        return cls(
            frequency_hz=jnp.reshape(as_float(frequency_hz), (1,)),
            mass=jnp.reshape(as_float(mass), (1,)),
            damping=jnp.reshape(as_float(damping), (1,)),
            shapes=jnp.ones((1, n_magnets)),
        )

    @classmethod
    def simply_supported(
        cls, span, EI, mass_per_length, positions, n_modes: int = 3, damping=0.02
    ) -> Girder:
        r"""The first ``n_modes`` bending modes of a simply supported span of length ``span``
        [m], bending stiffness ``EI`` [N·m²] and mass per length ``mass_per_length`` [kg/m]
        under magnets at ``positions`` [m] from its start: φ_k = sin(kπx/L),
        ω_k = (kπ/L)² √(EI/μ), M_k = μL/2 (Blevins 1979, Table 8-1)."""
        if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1:
            raise ValueError(f"n_modes must be an integer >= 1; got {n_modes!r}")
        check_positive("span", span, unit="m")
        check_positive("EI", EI, unit="N·m²")
        check_positive("mass_per_length", mass_per_length, unit="kg/m")
        span, EI, mu = as_float(span), as_float(EI), as_float(mass_per_length)
        x = jnp.atleast_1d(as_float(positions))
        k = jnp.arange(1, n_modes + 1, dtype=x.dtype)
        omega = (k * jnp.pi / span) ** 2 * jnp.sqrt(EI / mu)
        return cls(
            frequency_hz=omega / (2 * jnp.pi),
            mass=jnp.full((n_modes,), 0.5 * mu * span),
            damping=jnp.broadcast_to(as_float(damping), (n_modes,)),
            shapes=jnp.sin(k[:, None] * jnp.pi * x[None, :] / span),
        )

    @property
    def n_modes(self) -> int:
        """Number of modes [-]."""
        return int(self.shapes.shape[0])

    @property
    def n_magnets(self) -> int:
        """Number of magnets [-]."""
        return int(self.shapes.shape[1])

    def shapes_at(self, t, drive) -> jax.Array:
        """The shapes at the magnets [-] (fixed: a standing vehicle; ``t`` [s], ``drive``
        unused). Source: the module docstring's modal superposition."""
        return self.shapes


class Spans(ParamModule):
    r"""A line of ``n_spans`` identical simply supported spans (``n_modes`` bending modes each)
    crossed by magnets at ``offsets`` [m] from the vehicle's reference point, which moves as the
    drive says (the first span starts at x = 0). Mode k of span s has the shape
    sin(kπ(x − sL)/L) on that span and 0 elsewhere, ω_k = (kπ/L)² √(EI/μ), M_k = μL/2 (Blevins
    1979, Table 8-1); a magnet off the line (x < 0 or x > n_spans L) loads nothing. The modal
    coordinates are ordered span by span."""

    span: jax.Array = eqx.field(converter=as_float)
    """Span length L [m], > 0."""
    EI: jax.Array = eqx.field(converter=as_float)
    """Bending stiffness [N·m²], > 0."""
    mass_per_length: jax.Array = eqx.field(converter=as_float)
    """Mass per length μ [kg/m], > 0 (the share one line of magnets loads)."""
    damping: jax.Array = eqx.field(converter=as_float)
    """Modal damping ratio [-], ≥ 0."""
    offsets: jax.Array = eqx.field(converter=as_float)
    """Magnet positions [m] along the vehicle from its reference point, shape (n_magnets,)."""
    n_spans: int = eqx.field(static=True, default=3)
    """Number of spans [-] (static)."""
    modes_per_span: int = eqx.field(static=True, default=1)
    """Bending modes kept per span [-] (static)."""

    def __check_init__(self):
        check_positive("span", self.span, unit="m")
        check_positive("EI", self.EI, unit="N·m²")
        check_positive("mass_per_length", self.mass_per_length, unit="kg/m")
        check_positive("damping", self.damping, allow_zero=True)
        for name in ("n_spans", "modes_per_span"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1; got {v!r}")
        if self.offsets.ndim != 1:
            raise ValueError(f"offsets must be 1-D (one per magnet); got {self.offsets.shape}")

    @classmethod
    def from_first_mode(cls, frequency_hz, modal_mass, span, offsets=(0.0,), **kw) -> Spans:
        """Spans whose first mode has ``frequency_hz`` [Hz] and modal mass ``modal_mass`` [kg]
        (μ = 2M/L, EI = μ (2π f L²/π²)²), length ``span`` [m]; other fields as keywords."""
        mu = 2 * as_float(modal_mass) / as_float(span)
        ei = mu * (2 * jnp.pi * as_float(frequency_hz) * as_float(span) ** 2 / jnp.pi**2) ** 2
        kw.setdefault("damping", 0.02)
        return cls(span=span, EI=ei, mass_per_length=mu, offsets=offsets, **kw)

    @property
    def n_modes(self) -> int:
        """Modal coordinates in all [-]."""
        return self.n_spans * self.modes_per_span

    @property
    def n_magnets(self) -> int:
        """Number of magnets [-]."""
        return int(self.offsets.shape[0])

    def _k(self):
        return jnp.tile(jnp.arange(1, self.modes_per_span + 1, dtype=self.span.dtype), self.n_spans)

    @property
    def frequency_hz(self) -> jax.Array:
        """Natural frequencies [Hz], shape (n_modes,)."""
        omega = (self._k() * jnp.pi / self.span) ** 2 * jnp.sqrt(self.EI / self.mass_per_length)
        return omega / (2 * jnp.pi)

    @property
    def mass(self) -> jax.Array:
        """Generalised modal masses μL/2 [kg], shape (n_modes,)."""
        return jnp.full((self.n_modes,), 0.5 * self.mass_per_length * self.span)

    @property
    def modal_damping(self) -> jax.Array:
        """Damping ratios [-], shape (n_modes,)."""
        return jnp.full((self.n_modes,), self.damping)

    def shapes_at(self, t, drive) -> jax.Array:
        """The shapes at the magnets at time ``t`` [s] (``drive.position``), (n_modes,
        n_magnets) [-]. Source: the class docstring."""
        x = drive.position(t) + self.offsets
        s = jnp.repeat(jnp.arange(self.n_spans, dtype=x.dtype), self.modes_per_span)
        local = x[None, :] - s[:, None] * self.span
        on = (local >= 0) & (local < self.span)
        return jnp.where(on, jnp.sin(self._k()[:, None] * jnp.pi * local / self.span), 0.0)


class Params(ParamModule):
    r"""Magnets, gap controller, carried mass, sensor delay and girder of the coupled model
    (module docstring). Source: EMS switch paper Table 4 (magnet, controller) and our reading
    of it (:mod:`maglev_jax.control.ems`)."""

    magnet: EMSMagnetParams
    """Nested structure: the electromagnet (units on its fields)."""
    ctrl: ControllerParams
    """Nested structure: the gap controller (units on its fields)."""
    girder: Girder | Spans
    """Nested structure: the girder's modes (a standing vehicle's :class:`Girder`, or the
    :class:`Spans` a moving vehicle crosses; units on its fields)."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Mass each magnet carries [kg], > 0 (default the Korean vehicle's share, 1598 kg)."""
    sensor_delay: jax.Array = eqx.field(converter=as_float)
    """Gap-sensor delay τ_d [s], > 0 (first-order Padé; default 0.5 ms: assumed)."""

    def __check_init__(self):
        check_positive("mass", self.mass, unit="kg")
        check_positive("sensor_delay", self.sensor_delay, unit="s")

    @classmethod
    def korea_urban(cls, girder: Girder | None = None, **overrides) -> Params:
        """The Korean urban vehicle's magnet and Table 4's controller (``ctrl`` overrides as a
        dict of ControllerParams fields, e.g. ``models.ems_switch.CASE1_CONTROLLER``), 1598 kg
        per magnet, a 0.5 ms sensor delay, on ``girder`` (default one 10 Hz mode of 5 t)."""
        ctrl = overrides.pop("ctrl", {})
        if isinstance(ctrl, dict):
            ctrl = ControllerParams.korea_urban(**ctrl)
        values = dict(
            magnet=EMSMagnetParams.korea_urban(),
            ctrl=ctrl,
            girder=girder if girder is not None else Girder.single_mode(10.0, 5000.0),
            mass=magnet_mass_share(),
            sensor_delay=5e-4,
        )
        return cls(**{**values, **overrides})

    def block(self) -> EMSBlock:
        """One magnet's :class:`~maglev_jax.control.ems.EMSBlock` (no physical units)."""
        return EMSBlock(self.magnet, self.ctrl, self.mass)


class ModalShaker(ParamModule):
    r"""A harmonic force on the girder's modes, f_k(t) = a_k sin(2π f t) [N] (the switch paper's
    case-1 shaker, projected on the modes). Source: EMS switch paper §4.1 (docs/PAPERS.md §5)."""

    amplitude: jax.Array = eqx.field(converter=as_float)
    """Modal force amplitudes a_k [N], shape (n_modes,) or scalar."""
    frequency_hz: jax.Array = eqx.field(converter=as_float)
    """Excitation frequency f [Hz], ≥ 0."""

    def __check_init__(self):
        check_positive("frequency_hz", self.frequency_hz, allow_zero=True, unit="Hz")

    def __call__(self, t) -> jax.Array:
        """The modal forces [N] at time ``t`` [s]."""
        return self.amplitude * jnp.sin(2 * jnp.pi * self.frequency_hz * t)


def _check(args) -> drives.Args:
    return drives.check_args(
        args,
        _MODEL,
        Params,
        drives=(drives.Standing, drives.ConstantSpeed),
        excitation=(None, ModalShaker),
    )


def _params(args) -> Params:
    """The Params of a contract ``args``, or a bare Params (the module's own analysis)."""
    return args if isinstance(args, Params) else _check(args).params


def state_names(params: Params) -> list[str]:
    """The state vector's names: per magnet j ``MAGNET_STATES`` suffixed ``_j``, then ``q_k``
    and ``qdot_k`` per mode (no physical units). Source: the state layout of the module
    docstring."""
    names = [f"{s}_{j}" for j in range(params.girder.n_magnets) for s in MAGNET_STATES]
    k = range(params.girder.n_modes)
    return names + [f"q_{i}" for i in k] + [f"qdot_{i}" for i in k]


def _modal_damping(gd) -> jax.Array:
    return gd.modal_damping if isinstance(gd, Spans) else gd.damping


def equilibrium(p: Params, drive=None) -> jax.Array:
    """The rest state (module docstring): the girder sagging under the vehicle (where the
    ``drive`` puts it at t = 0; default standing), every magnet at the target gap, the
    controller at rest; the states in their SI units (x [m], v [m/s], ψ [Wb], ...;
    ``MAGNET_STATES``). Source: :meth:`~maglev_jax.control.ems.EMSBlock.equilibrium` and the
    girder's static modal balance."""
    gd = p.girder
    shapes = gd.shapes_at(0.0, drives.Standing() if drive is None else drive)
    weight = p.mass * STANDARD_GRAVITY
    k_modal = gd.mass * (2 * jnp.pi * gd.frequency_hz) ** 2
    q0 = -(shapes @ jnp.full((gd.n_magnets,), weight)) / k_modal
    r0 = shapes.T @ q0
    _, y_block = p.block().equilibrium()
    per = jnp.concatenate([jnp.zeros(2), y_block, jnp.zeros(1)])
    mags = jnp.tile(per, (gd.n_magnets, 1)).at[:, 0].set(r0)
    return jnp.concatenate([mags.reshape(-1), q0, jnp.zeros_like(q0)])


def _split(p: Params, y):
    n_mag, n_mod = p.girder.n_magnets, p.girder.n_modes
    mags = y[: n_mag * _NM].reshape(n_mag, _NM)
    q, qd = y[n_mag * _NM : n_mag * _NM + n_mod], y[n_mag * _NM + n_mod :]
    return mags, q, qd


def _modal_force(args, t, n_modes):
    exc = args.excitation if isinstance(args, drives.Args) else None
    if exc is None:
        return jnp.zeros(n_modes)
    return jnp.broadcast_to(jnp.asarray(exc(t)), (n_modes,))


def vector_field(t, y, args) -> jax.Array:
    """dy/dt of the coupled model (module docstring); ``args`` = ``drives.Args(Params, drive,
    excitation)`` (``drive`` a ``drives.Standing``, or a ``drives.ConstantSpeed`` over
    :class:`Spans`) with ``excitation`` None or a :class:`ModalShaker` (the
    contract, docs/contract.md). Units: the states' SI units per second (ẋ [m/s], v̇ [m/s²],
    ψ̇ [V], ...). Source: the equations of the module docstring (EMS switch
    paper eqs. 3, 7, 14–16; modal superposition)."""
    args = _check(args)
    p = args.params
    gd, block, mg = p.girder, p.block(), p.magnet
    mags, q, qd = _split(p, y)
    shapes = gd.shapes_at(t, args.drive)
    r = shapes.T @ q
    x, v, yb, w = mags[:, 0], mags[:, 1], mags[:, 2:8], mags[:, 8]
    gap = mg.z0 + r - x
    force = jax.vmap(block.force)(yb, gap)
    acc = force / p.mass - STANDARD_GRAVITY
    dg = gap - mg.z0
    measured = mg.z0 + w - dg
    a = 2.0 / p.sensor_delay
    dyb = jax.vmap(block.rhs)(yb, gap, acc, measured)
    dmag = jnp.concatenate([v[:, None], acc[:, None], dyb, (a * (2 * dg - w))[:, None]], axis=1)
    omega = 2 * jnp.pi * gd.frequency_hz
    f = _modal_force(args, t, gd.n_modes) - shapes @ force
    qdd = f / gd.mass - 2 * _modal_damping(gd) * omega * qd - omega**2 * q
    return jnp.concatenate([dmag.reshape(-1), qd, qdd])


def outputs(t, y, args) -> dict[str, jax.Array]:
    """Gaps [m], coil currents [A] and forces [N] per magnet, girder deflection under each
    magnet [m] (arrays of n_magnets), and the modal coordinates [m]; ``args`` the contract's
    ``drives.Args`` or the Params alone. Source: the module docstring's equations."""
    p = _params(args)
    drive = drives.Standing() if isinstance(args, Params) else _check(args).drive
    mags, q, _ = _split(p, y)
    r = p.girder.shapes_at(t, drive).T @ q
    gap = p.magnet.z0 + r - mags[:, 0]
    block = p.block()
    return {
        "gap": gap,
        "current": jax.vmap(block.current)(mags[:, 2:8], gap),
        "force": jax.vmap(block.force)(mags[:, 2:8], gap),
        "rail": r,
        "modal": q,
    }


def initial_state(params: Params, drive=None, excitation=None) -> jax.Array:
    """The rest state (:func:`equilibrium`) for ``drives.Args(params, drive, excitation)``
    (``drive`` a ``drives.Standing``; the shaker starts from rest); the states in their SI units
    (x [m], v [m/s], ψ [Wb], ...). Source: the model contract (docs/contract.md)."""
    drive = drives.Standing() if drive is None else drive
    _check(drives.Args(params, drive, excitation))
    return equilibrium(params, drive)


def run(params: Params, drive=None, excitation=None, *, t1=None, n_save: int, **kwargs):
    """Simulate from :func:`initial_state` to ``t1`` [s] with ``n_save`` saves of
    :func:`outputs` (:func:`maglev_jax.simulate.simulate`; ``kwargs`` go to it, e.g.
    ``solver``, ``rtol``, ``event``). Returns the ``Trajectory``. Source: the model contract
    (docs/contract.md), diffrax through ``simulate``."""
    if t1 is None:
        raise ValueError("run needs t1, the end time [s] (> 0)")
    from ..simulate import simulate

    drive = drives.Standing() if drive is None else drive
    args = _check(drives.Args(params, drive, excitation))
    y0 = initial_state(params, drive, excitation)
    return simulate(vector_field, y0, t1, args=args, n_save=n_save, outputs=outputs, **kwargs)


def _standing(p: Params) -> drives.Args:
    return drives.Args(p, drives.Standing(), None)


def linearize(p: Params) -> jax.Array:
    """The state matrix A [1/s, per the states' units] of the coupled model about
    :func:`equilibrium` (``jax.jacfwd``; :func:`maglev_jax.lti.linearize`). Source: the Jacobian
    linearisation of :func:`vector_field`."""
    return lti.linearize(vector_field, equilibrium(p), _standing(p)).A


def poles(p: Params) -> jax.Array:
    """Eigenvalues [1/s] of :func:`linearize` (complex; ``jnp.linalg.eigvals``). Not to be
    ``vmap``-ed on CPU (batched LAPACK, docs/known-issues.md): map over designs with
    ``jax.lax.map``. Source: JAX's ``jnp.linalg.eigvals`` (LAPACK geev)."""
    return jnp.linalg.eigvals(linearize(p))


def damping_ratios(lam) -> jax.Array:
    r"""ζ = −Re λ / |λ| [-] of each eigenvalue ``lam`` [1/s] (1 for a stable real pole, < 0 for an
    unstable one). Source: the standard modal damping ratio of a complex pole pair."""
    return -jnp.real(lam) / jnp.abs(lam)


# ---------------------------------------------------------------------------------------------
# the reduced case: one magnet, PD law on the delayed gap, one girder mode


class ReducedParams(ParamModule):
    r"""One magnet (linearised coil, eqs. 8–9) with a PD law on the delayed gap over one girder
    mode (module docstring, "Reduced case"). Source: EMS switch paper eqs. 3, 8–9 (the magnet)
    and Zhou, Hansen & Li 2010 (the coupled single-mode problem)."""

    magnet: EMSMagnetParams
    """Nested structure: the electromagnet (units on its fields)."""
    mass: jax.Array = eqx.field(converter=as_float)
    """Carried mass m [kg]."""
    k_p: jax.Array = eqx.field(converter=as_float)
    """Gap gain k_p [V/m]."""
    k_d: jax.Array = eqx.field(converter=as_float)
    """Gap-rate gain k_d [V·s/m]."""
    girder_hz: jax.Array = eqx.field(converter=as_float)
    """Girder mode's frequency [Hz]."""
    girder_mass: jax.Array = eqx.field(converter=as_float)
    """Girder mode's modal mass [kg]."""
    girder_damping: jax.Array = eqx.field(converter=as_float)
    """Girder mode's damping ratio [-]."""
    sensor_delay: jax.Array = eqx.field(converter=as_float)
    """Gap-sensor delay τ_d [s] (first-order Padé)."""

    @classmethod
    def korea_urban(cls, **overrides) -> ReducedParams:
        """The Korean magnet carrying 1598 kg, k_p = 7 kV/m, k_d = 2 kV·s/m (assumed: a stable
        rigid-guideway loop), a 10 Hz, 2 t, 2 % mode, 0.5 ms delay."""
        values = dict(
            magnet=EMSMagnetParams.korea_urban(),
            mass=magnet_mass_share(),
            k_p=7e3,
            k_d=2e3,
            girder_hz=10.0,
            girder_mass=2000.0,
            girder_damping=0.02,
            sensor_delay=5e-4,
        )
        return cls(**{**values, **overrides})

    def coefficients(self) -> dict[str, jax.Array]:
        """L0 [H], K_i [N/A], K_z [N/m], R [Ω] at the current carrying ``mass`` at z0."""
        mg = self.magnet
        i_eq = magnet_ems.nominal_current(mg, self.mass * STANDARD_GRAVITY)
        lin = magnet_ems.linearization(mg, i_eq, mg.z0)
        return {"L0": lin["L0"], "K_i": lin["K_i"], "K_z": lin["K_z"], "R": mg.R}


def reduced_state_matrix(p: ReducedParams) -> jax.Array:
    r"""A [1/s] of the reduced case, states (x, ẋ, q, q̇, Δi, w): m ẍ = K_i Δi − K_z Δg,
    M(q̈ + 2ζωq̇ + ω²q) = −(K_i Δi − K_z Δg), L0 Δi̇ = Δv − R Δi + K_i Δġ, Δg = q − x,
    Δv = k_p Δg_m + k_d Δġ_m with Δg_m = w − Δg, ẇ = (2/τ)(2Δg − w) (module docstring).
    Source: EMS switch paper eqs. 3, 8–9 (the linearised magnet)."""
    c = p.coefficients()
    L0, Ki, Kz, R = c["L0"], c["K_i"], c["K_z"], c["R"]
    m, M = p.mass, p.girder_mass
    om = 2 * jnp.pi * p.girder_hz
    a = 2.0 / p.sensor_delay
    e = jnp.eye(6)
    g, gdot = e[2] - e[0], e[3] - e[1]  # Δg, Δġ as rows over the states
    f = Ki * e[4] - Kz * g  # ΔF
    wdot = a * (2 * g - e[5])
    gm, gmdot = e[5] - g, wdot - gdot
    idot = (p.k_p * gm + p.k_d * gmdot - R * e[4] + Ki * gdot) / L0
    qdd = -f / M - 2 * p.girder_damping * om * e[3] - om**2 * e[2]
    return jnp.stack([e[1], f / m, e[3], qdd, idot, wdot])


def reduced_polynomial(p: ReducedParams) -> jax.Array:
    r"""The reduced case's characteristic polynomial in closed form (highest power first,
    degree 6), from the Laplace-domain balance G = Q − X with

    .. math::

        m s^2 X = Φ G,\quad P_g(s) Q = −Φ G,\quad
        Φ(s) = K_i \frac{k_p D(s) + (k_d D(s) + K_i) s}{L_0 s + R} - K_z,\quad
        D(s) = \frac{2/τ - s}{2/τ + s}\ \text{(the Padé delay, measured/true gap)},

    P_g = M(s² + 2ζωs + ω²): 1 + Φ (1/(m s²) + 1/P_g) = 0, multiplied out by
    m s² P_g (L0 s + R)(s + 2/τ):

    .. math::

        m s^2 P_g (L_0 s + R)(s + a) + N(s)\,(P_g + m s^2) = 0,\quad
        N = K_i [(k_p + k_d s)(a - s) + K_i s (s + a)] - K_z (L_0 s + R)(s + a),

    a = 2/τ [1/s]. Coefficients in SI units of the powers of s. Source: the equations of
    :func:`reduced_state_matrix` transformed by hand (module docstring)."""
    c = p.coefficients()
    L0, Ki, Kz, R = c["L0"], c["K_i"], c["K_z"], c["R"]
    m, M = p.mass, p.girder_mass
    om = 2 * jnp.pi * p.girder_hz
    a = 2.0 / p.sensor_delay
    Pg = jnp.stack([M, 2 * M * p.girder_damping * om, M * om**2])
    ms2 = jnp.stack([m, 0.0 * m, 0.0 * m])
    coil = jnp.stack([L0, R])
    lead = jnp.stack([jnp.ones_like(a), a])  # s + a
    pd = jnp.stack([p.k_d, p.k_p])  # k_d s + k_p
    lag = jnp.stack([-jnp.ones_like(a), a])  # a - s
    N = Ki * (
        jnp.polymul(pd, lag) + Ki * jnp.polymul(jnp.stack([1.0, 0.0]), lead)
    ) - Kz * jnp.polymul(coil, lead)
    left = jnp.polymul(jnp.polymul(ms2, Pg), jnp.polymul(coil, lead))
    return jnp.polyadd(left, jnp.polymul(N, jnp.polyadd(Pg, ms2)))
