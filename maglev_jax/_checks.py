r"""Argument validation shared by the whole package: the first two of the house's three error
tiers (docs/errors.md has the table of which function checks what in which tier).

1. **Eager** (``check_positive``, ``check_finite``, ``check_range``, ``check_choice``): a
   ``ValueError``/``TypeError`` raised at call or trace time that names the argument and the
   allowed range. Value checks run only on *concrete* values: inside ``jit``/``grad``/``vmap``
   the values are tracers and these checks are skipped (shapes are still checked, since shapes
   are static), so that tuning can build parameter objects from traced values.
2. **Run time** (:func:`runtime_check`, :func:`runtime_checks`, :func:`runtime_positive`): for
   the same conditions on *traced* values, an ``equinox.error_if`` attached to the value, so the
   check runs inside the compiled program.
3. **Solver result codes** (``maglev_jax.simulate``): a failed solve is reported, not a value
   check.

The run-time contract: a traced bad value **raises at run time** by default (equinox's
``EQX_ON_ERROR=raise``: an ``equinox.EquinoxRuntimeError``, or under a plain ``jax.jit`` an XLA
runtime error, ``jax.errors.JaxRuntimeError`` or a ``ValueError`` from JAX's cached fast path,
whose message names the argument and the allowed range), or becomes **NaN** under
``EQX_ON_ERROR=nan`` (read by equinox once, at import); it never becomes a plausible finite
number. Under ``vmap`` one bad element raises for (or turns to NaN) the whole batch: equinox
reduces the predicate over the batch. The checks are a few reductions and one ``lax.cond`` per
call, placed outside per-step loops (at construction or once per call). A check is an identity on
a valid value: results are those of the unchecked code (bit for bit per function; composed under
one ``jit`` the last bit may differ, the check being a boundary for XLA's rewrites), and
gradients flow through it.

One exception, by design: functions that models evaluate *inside vector fields* at every solver
step (the magnet force laws) are not checked when traced: an integrator's trial step (or
diffrax's initial step-size probe) may visit a non-physical state that the solver then rejects,
so a raise would break valid solves, and a NaN there poisons reverse-mode gradients through the
solve even for a rejected step (docs/errors.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


def as_float(x: Any) -> jax.Array:
    """``x`` as a JAX array of the default float dtype: the converter of parameter fields
    (``eqx.field(converter=as_float)``), so integers and Python floats become float leaves."""
    return jax.numpy.asarray(x, dtype=jax.numpy.result_type(float))


def is_concrete(x: Any) -> bool:
    """True when no leaf of ``x`` is a JAX tracer (so its values can be inspected)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(x))


def _values(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _show(v: np.ndarray) -> str:
    return repr(v.item()) if v.size == 1 else np.array2string(v, threshold=6)


def check_positive(
    name: str, x: Any, *, allow_zero: bool = False, unit: str = "", allow_inf: bool = False
) -> None:
    """Raise ``ValueError`` naming ``name`` unless every value of ``x`` is finite and > 0
    (>= 0 with ``allow_zero``; +inf also accepted with ``allow_inf``: "no limit"). Skipped for
    traced values."""
    if not is_concrete(x):
        return
    v = _values(x)
    finite = np.isfinite(v) | (allow_inf & (v == np.inf))
    bad = ~finite | ((v < 0) if allow_zero else (v <= 0))
    if np.any(bad):
        rel = ">= 0" if allow_zero else "> 0"
        u = f" {unit}" if unit else ""
        what = f"{rel}{u} (or inf)" if allow_inf else f"finite and {rel}{u}"
        raise ValueError(f"{name} must be {what}; got {_show(v)}")


def check_finite(name: str, x: Any) -> None:
    """Raise ``ValueError`` naming ``name`` if any value of ``x`` is NaN or infinite."""
    if not is_concrete(x):
        return
    v = _values(x)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite; got {_show(v)}")


def check_range(name: str, x: Any, lower: float, upper: float, *, unit: str = "") -> None:
    """Raise ``ValueError`` unless ``lower <= x <= upper`` everywhere (finite)."""
    if not is_concrete(x):
        return
    v = _values(x)
    if not np.all(np.isfinite(v)) or np.any(v < lower) or np.any(v > upper):
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must lie in [{lower}, {upper}]{u}; got {_show(v)}")


def check_choice(name: str, value: Any, allowed: Iterable[Any]) -> None:
    """Raise ``ValueError`` unless ``value`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed!r}; got {value!r}")


# --------------------------------------------------------------------------------------------
# The run-time tier (traced values)
# --------------------------------------------------------------------------------------------


def runtime_checks(x: Any, checks: Iterable[tuple[Any, str]]) -> Any:
    """``x`` with run-time checks attached (the second tier, module docstring): for each
    ``(bad, message)``, ``bad`` a boolean array (any shape) saying where the condition fails.

    Traced predicates become one ``equinox.branched_error_if`` on ``x`` (one ``lax.cond``): at run
    time the first failing check's ``message`` is raised (``EQX_ON_ERROR=raise``) or ``x``
    becomes NaN (``EQX_ON_ERROR=nan``). **Use the returned value**: a check on an unused value is
    removed as dead code. Concrete predicates are evaluated now and a failing one raises
    ``ValueError(message)`` (callers run their eager, tier-1 check first, so this only covers
    combinations that check did not see). No physical units of its own (the messages carry the
    arguments' units). Source: ``equinox.error_if``.
    """
    traced_bad, traced_msgs = [], []
    for bad, message in checks:
        if is_concrete(bad):
            if np.any(np.asarray(bad)):
                raise ValueError(message)
        else:
            traced_bad.append(jnp.any(bad))
            traced_msgs.append(message)
    if not traced_bad:
        return x
    if len(traced_bad) == 1:
        return eqx.error_if(x, traced_bad[0], traced_msgs[0])
    flags = jnp.stack(traced_bad)
    return eqx.branched_error_if(x, jnp.any(flags), jnp.argmax(flags), traced_msgs)


def runtime_check(x: Any, bad: Any, message: str) -> Any:
    """``x`` with one run-time check attached: ``equinox.error_if(x, bad, message)`` for a traced
    ``bad`` (:func:`runtime_checks`, module docstring); returns ``x``. No physical units of its
    own. Source: ``equinox.error_if``."""
    return runtime_checks(x, [(bad, message)])


def positive_message(name: str, *, allow_zero: bool = False, unit: str = "") -> str:
    """The message of :func:`check_positive` without the value (a run-time message cannot show a
    traced value). No physical units of its own (``unit`` is the argument's)."""
    rel = ">= 0" if allow_zero else "> 0"
    u = f" {unit}" if unit else ""
    return f"{name} must be finite and {rel}{u} (run-time check of a traced value)"


def runtime_positive(
    name: str, x: Any, *, allow_zero: bool = False, unit: str = "", given: Any = None
) -> Any:
    """``x`` with the run-time form of :func:`check_positive` attached when ``x`` is traced:
    raises (or NaN, module docstring) unless every value is finite and > 0 (>= 0 with
    ``allow_zero``); concrete ``x`` is returned unchanged (its eager check is
    :func:`check_positive`). ``given``: the argument as passed, before a conversion to ``x``
    (inside ``jit`` even the conversion of a Python number is staged, i.e. traced): when it is
    concrete the eager check has covered it and nothing is attached. Returns ``x``: use the
    returned value. ``unit`` names the argument's unit in the message. Source:
    ``equinox.error_if``."""
    if is_concrete(x if given is None else given):
        return x
    bad = ~jnp.isfinite(x) | ((x < 0) if allow_zero else (x <= 0))
    return runtime_check(x, bad, positive_message(name, allow_zero=allow_zero, unit=unit))


def concrete_scalar(name: str, x: Any, *, caller: str, unit: str = "") -> float:
    """``x`` as a Python float after checking that it is concrete (``TypeError`` for a tracer:
    ``caller`` returns a Python value), a single value (``ValueError`` naming its shape) and
    finite, >= 0 (``ValueError``; ``unit`` in the message). Units: whatever ``x`` carries."""
    if not is_concrete(x):
        raise TypeError(f"{name} must be a concrete number ({caller} returns a str); got a tracer")
    if np.size(x) != 1:
        raise ValueError(f"{name} must be a single value; got shape {np.shape(x)}")
    check_positive(name, x, allow_zero=True, unit=unit)
    return float(np.asarray(x).reshape(()))
