r"""Checks of :func:`maglev_jax.tune.minimize`'s options, constraints and loss value (errors
name the argument and the allowed values; no physical units)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import jax.numpy as jnp
import numpy as np

__all__ = ["check_constraints", "check_options", "check_loss_value", "MODES"]

MODES = ("reverse", "forward")


def check_constraints(constraints: Any, has_aux: bool) -> tuple[Callable, ...]:
    sig = "g(params, aux)" if has_aux else "g(params)"
    if callable(constraints):
        return (constraints,)
    if not isinstance(constraints, tuple | list) or not all(callable(c) for c in constraints):
        raise TypeError(
            f"constraints must be a callable {sig} -> array (feasible where <= 0) or a tuple "
            f"of them; got {constraints!r}"
        )
    return tuple(constraints)


def check_options(optimizer, steps, tol, penalty, outer_rounds, progress, has_aux, mode) -> None:
    if optimizer is not None and not (hasattr(optimizer, "init") and hasattr(optimizer, "update")):
        raise TypeError(
            f"optimizer must be an optax GradientTransformation or None; got {optimizer!r}"
        )
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1; got {steps!r}")
    if isinstance(outer_rounds, bool) or not isinstance(outer_rounds, int | np.integer):
        raise ValueError(f"outer_rounds must be an integer >= 1; got {outer_rounds!r}")
    if outer_rounds < 1:
        raise ValueError(f"outer_rounds must be an integer >= 1; got {outer_rounds!r}")
    for name, v in (("tol", tol), ("penalty", penalty)):
        if not isinstance(v, int | float | np.floating | np.integer) or not (
            math.isfinite(v) and v > 0
        ):
            raise ValueError(f"{name} must be a finite number > 0; got {v!r}")
    if not isinstance(progress, bool | np.bool_):
        raise TypeError(f"progress must be True or False; got {progress!r}")
    if not isinstance(has_aux, bool | np.bool_):
        raise TypeError(f"has_aux must be True or False; got {has_aux!r}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(map(repr, MODES))}; got {mode!r}")


def check_loss_value(value: Any, has_aux: bool = False) -> None:
    if has_aux:
        if not isinstance(value, tuple) or len(value) != 2:
            raise TypeError(
                "loss with has_aux=True must return a pair (value, aux); it returned "
                f"{type(value).__name__}"
            )
        value = value[0]
    shape = getattr(value, "shape", None)
    if shape is None:
        raise TypeError(
            f"loss must return a scalar (0-d) JAX array; it returned {type(value).__name__}"
        )
    if tuple(shape) != ():
        raise ValueError(f"loss must return a scalar (0-d array); it returned shape {tuple(shape)}")
    if not jnp.issubdtype(value.dtype, jnp.floating):
        raise TypeError(f"loss must return a real float scalar; it returned dtype {value.dtype}")
