"""One EMS magnet under its gap controller as a time-domain model on the block, over a constant,
moving or profiled rail (``maglev_jax.control.ems``, whose docstring has the equations; EMS
switch paper eqs. 3–16, Table 4, docs/PAPERS.md §5)."""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ... import drives
from ..._checks import as_float, check_finite, check_positive, is_concrete
from ..._params import ParamModule
from ...constants import STANDARD_GRAVITY
from ...guideway.profiles import Profile
from ...magnets.ems import EMSMagnetParams
from ...simulate import simulate
from .loop import (
    ControllerParams,
    EMSBlock,
)

__all__ = [
    "SingleMagnet",
    "initial_state",
    "outputs",
    "rail",
    "run",
    "vector_field",
]

# --------------------------------------------------------------------------------------------
# One magnet: nonlinear time-domain model (diffrax), on the block
# --------------------------------------------------------------------------------------------


class SingleMagnet(ParamModule):
    r"""Parameters of the single-magnet model (:func:`vector_field`): the magnet, the controller,
    the carried ``mass`` [kg] and a constant upward external ``force`` [N] on the magnet. The
    rail is the excitation: ``drives.Args(SingleMagnet(...), drive, rail)`` (:func:`vector_field`).
    Source: EMS switch paper eqs. 3–9, 14–16 and Table 4 (docs/PAPERS.md §5; module docstring)."""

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
    :func:`single_magnet_loop`'s closed loop. ``lti.linearize`` names its inputs by their paths
    into ``args``, so a constant rail and the force are inputs as they stand::

        args = drives.Args(SingleMagnet(magnet, ctrl, mass), drives.Standing(), 0.0)
        lti.linearize(vector_field, initial_state(args.params, args.drive, 0.0), args,
                      inputs=("excitation", "params.force"), outputs=outputs)
    """
    block, gap, _, acc = _signals(t, y, args)
    return jnp.concatenate([jnp.stack([y[1], acc]), block.rhs(y[2:], gap, acc)])


def outputs(t, y, args: drives.Args) -> dict[str, jax.Array]:
    """Named outputs of :func:`vector_field`: absolute ``gap`` [m], ``magnet_acc`` [m/s²],
    ``current`` [A], ``voltage`` [V] (the linear loop's ``LOOP_OUTPUTS`` are their deviations)
    and ``gap_rate`` [m/s] = ṙ − ẋ. Source: EMS switch paper eqs. 3 and 7 (docs/PAPERS.md §5), as in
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
    ψ = L0 i_eq [Wb] (L0 = μ0N²A/(2 z0), EMS switch paper eqs. 8–9, docs/PAPERS.md §5) and the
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
