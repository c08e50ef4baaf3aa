r"""Argument validation shared by the whole package.

Errors come in the house's three tiers (ARCHITECTURE.md): this module is the first tier, a
``ValueError``/``TypeError`` raised at call or trace time that names the argument and the allowed
range. Value checks run only on *concrete* values: inside ``jit``/``grad``/``vmap`` the values are
tracers and the checks are skipped (shapes are still checked, since shapes are static), so that
tuning can build parameter objects from traced values.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import jax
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


def check_positive(name: str, x: Any, *, allow_zero: bool = False, unit: str = "") -> None:
    """Raise ``ValueError`` naming ``name`` unless every value of ``x`` is finite and > 0
    (>= 0 with ``allow_zero``). Skipped for traced values."""
    if not is_concrete(x):
        return
    v = _values(x)
    bad = ~np.isfinite(v) | ((v < 0) if allow_zero else (v <= 0))
    if np.any(bad):
        rel = ">= 0" if allow_zero else "> 0"
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be finite and {rel}{u}; got {_show(v)}")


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
