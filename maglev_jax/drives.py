r"""How a vehicle moves along the track, and the ``args`` every time-domain model takes.

One drive family for every model (docs/contract.md):

- :class:`ConstantSpeed` — ``x(t) = start + speed·t`` (``speed`` ≥ 0; 0 stands still);
- :class:`Standing` — ``x(t) = start`` (a ``ConstantSpeed`` with ``speed = 0``);
- :class:`TakeOff` — from rest at ``accel`` to ``v_cruise``, then cruise (the LSM's commanded
  motion of GA eq. 21, :func:`maglev_jax.control.propulsion.commanded_motion`).

All share ``start`` [m] (the model's reference point at t = 0, along the track; each model says
which point), ``position(t)`` [m], ``velocity(t)`` [m/s], ``__call__(t) -> (x, v)`` and
``jump_times`` (the kinks to declare to the step-size controller, ``simulate(jump_ts=...)``).

:class:`Args` is the ``args`` of ``vector_field(t, y, args)`` and ``outputs(t, y, args)`` of every
time-domain model: ``Args(params, drive, excitation)`` — the model's ``Params``, a drive, and
whatever else excites the model (a guideway profile, an alignment, a shaker, a rail), or ``None``.
:func:`check_args` is how a model checks them (``excitation`` lists accepted types; ``None`` in
it means no excitation; an empty ``drives`` or ``excitation`` accepts anything).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp

from ._checks import as_float, check_finite, check_positive, is_concrete
from ._params import ParamModule

__all__ = ["Args", "ConstantSpeed", "Standing", "TakeOff", "Drive", "check_args"]


class ConstantSpeed(ParamModule):
    r"""Constant speed: :math:`x(t) = x_0 + v t`, ``start`` = x0 [m], ``speed`` = v [m/s] ≥ 0.
    Source: the constant-speed runs of the papers (docs/PAPERS.md §3–5)."""

    speed: jax.Array = eqx.field(converter=as_float)
    """Constant speed v [m/s], ≥ 0 (0: standing)."""
    start: jax.Array = eqx.field(converter=as_float, default=0.0)
    """The model's reference point at t = 0, along the track [m]."""

    def __check_init__(self):
        check_positive("speed", self.speed, allow_zero=True, unit="m/s (the vehicle runs forward)")
        check_finite("start", self.start)

    def position(self, t) -> jax.Array:
        """x(t) [m] at time ``t`` [s]."""
        return self.start + self.speed * t

    def velocity(self, t) -> jax.Array:
        """v(t) [m/s] at time ``t`` [s]."""
        return self.speed + 0.0 * jnp.asarray(t)

    def __call__(self, t):
        """``(x(t), v(t))`` [m, m/s]."""
        return self.position(t), self.velocity(t)

    @property
    def jump_times(self) -> tuple:
        """Kinks in x(t) [s]: none."""
        return ()


class Standing(ConstantSpeed):
    """Standing still at ``start`` [m] (``speed`` is 0 and may not be set otherwise). Source:
    the standing-vehicle case of the EMS switch paper (docs/PAPERS.md §5)."""

    def __init__(self, start=0.0, speed=0.0):
        self.start = as_float(start)
        self.speed = as_float(speed)

    def __check_init__(self):
        if is_concrete(self.speed) and float(self.speed) != 0.0:
            raise ValueError(f"Standing: speed must be 0 (use ConstantSpeed); got {self.speed}")


class TakeOff(ParamModule):
    r"""From rest at ``accel`` [m/s²] to ``v_cruise`` [m/s], then cruise: the commanded motion of
    GA eq. 21 (GA: 1 m/s² to 9 m/s), shifted by ``start`` [m]; kink at t_c = v_cruise/accel."""

    accel: jax.Array = eqx.field(converter=as_float, default=1.0)
    """Acceleration from rest [m/s²], > 0."""
    v_cruise: jax.Array = eqx.field(converter=as_float, default=9.0)
    """Final (cruise) speed [m/s], > 0."""
    start: jax.Array = eqx.field(converter=as_float, default=0.0)
    """The model's reference point at t = 0, along the track [m]."""

    def __check_init__(self):
        check_positive("accel", self.accel, unit="m/s^2")
        check_positive("v_cruise", self.v_cruise, unit="m/s (the commanded speed, forward)")
        check_finite("start", self.start)

    def __call__(self, t):
        """``(x(t), v(t))`` [m, m/s]; negative t waits at ``start``."""
        t = jnp.maximum(jnp.asarray(t), 0.0)
        tau = jnp.minimum(t, self.v_cruise / self.accel)
        v = self.accel * tau
        x = 0.5 * self.accel * tau**2 + self.v_cruise * (t - tau)
        return self.start + x, v

    def position(self, t) -> jax.Array:
        """x(t) [m] at time ``t`` [s]."""
        return self(t)[0]

    def velocity(self, t) -> jax.Array:
        """v(t) [m/s] at time ``t`` [s]."""
        return self(t)[1]

    @property
    def jump_times(self) -> tuple:
        """The kink at t_c = v_cruise/accel [s]."""
        return (self.v_cruise / self.accel,)


Drive = ConstantSpeed | TakeOff
"""Any drive of this module (``Standing`` is a ``ConstantSpeed``)."""


class Args(NamedTuple):
    """``args`` of every time-domain model: ``(params, drive, excitation)`` (docs/contract.md);
    no physical units of its own (its parts carry theirs). Source: the model contract,
    docs/contract.md (diffrax's ``args``)."""

    params: Any
    """The model's ``Params``."""
    drive: Any = None
    """A drive of this module (``None`` only for a model that does not move along a track)."""
    excitation: Any = None
    """What else excites the model (a profile, an alignment, a shaker, a rail), or ``None``."""


def check_args(args: Any, model: str, params_type: type, *, drives=(ConstantSpeed, TakeOff),
               excitation=(None,)) -> Args:
    """``args`` as an :class:`Args` after checking its three parts' types; ``TypeError`` naming
    the model, the part and the types it accepts otherwise (trace-time: types are static);
    no physical units (a type check). Source: the model contract, docs/contract.md."""
    if not isinstance(args, Args):
        if isinstance(args, tuple) and len(args) == 3:
            args = Args(*args)
        else:
            raise TypeError(
                f"{model}: args must be maglev_jax.drives.Args(params, drive, excitation); "
                f"got {type(args).__name__}"
            )
    if not isinstance(args.params, params_type):
        raise TypeError(f"{model}: args.params must be {params_type.__name__}; "
                        f"got {type(args.params).__name__}")
    if drives and not isinstance(args.drive, tuple(drives)):
        names = ", ".join(d.__name__ for d in drives)
        raise TypeError(f"{model}: args.drive must be one of {names}; "
                        f"got {type(args.drive).__name__}")
    accepted = tuple(type(None) if e is None else e for e in excitation)
    if accepted and not isinstance(args.excitation, accepted):
        names = ", ".join("None" if e is type(None) else e.__name__ for e in accepted)
        raise TypeError(f"{model}: args.excitation must be one of {names}; "
                        f"got {type(args.excitation).__name__}")
    return args
