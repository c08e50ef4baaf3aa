r"""Argument checks of :func:`~maglev_jax.sweep.sweep`: axes, chunk size, units, attrs (no physical
units; each raises ``TypeError``/``ValueError`` naming the argument, docs/errors.md tier 1)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np

from .._checks import check_finite

_ALLOWED_AXIS_KINDS = "biuf"  # bool, signed/unsigned integer, float


def _check_fn(fn: Any) -> None:
    if not callable(fn):
        raise TypeError(
            f"fn must be callable as fn(**case) -> dict of outputs; got {type(fn).__name__}"
        )


def _check_axes(axes: Any) -> dict[str, np.ndarray]:
    if not isinstance(axes, Mapping):
        raise TypeError(
            "axes must be a dict mapping axis name -> 1-D array of values; "
            f"got {type(axes).__name__}"
        )
    if len(axes) == 0:
        raise ValueError("axes must name at least one axis; got an empty dict")
    out: dict[str, np.ndarray] = {}
    for name, values in axes.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"axes keys must be non-empty strings; got {name!r}")
        try:
            v = np.asarray(values)
        except Exception as exc:  # e.g. ragged lists
            raise TypeError(f"axes[{name!r}] must be a 1-D numeric array; got {values!r}") from exc
        if v.ndim != 1:
            raise ValueError(f"axes[{name!r}] must be 1-D; got shape {v.shape}")
        if v.size == 0:
            raise ValueError(f"axes[{name!r}] must have at least one value; got length 0")
        if v.dtype.kind not in _ALLOWED_AXIS_KINDS:
            raise TypeError(
                f"axes[{name!r}] must be bool, integer or real float values; got dtype {v.dtype}"
            )
        if v.dtype.kind == "f":
            check_finite(f"axes[{name!r}]", v)
        out[name] = np.ascontiguousarray(v)
    return out


def _check_chunk_size(chunk_size: Any) -> int:
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer):
        raise TypeError(f"chunk_size must be an integer >= 1; got {chunk_size!r}")
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be an integer >= 1; got {chunk_size}")
    return int(chunk_size)


def _check_units(units: Any) -> dict[str, str]:
    if units is None:
        return {}
    if not isinstance(units, Mapping):
        raise TypeError(f"units must be a dict name -> unit string; got {type(units).__name__}")
    for k, u in units.items():
        if not isinstance(k, str) or not isinstance(u, str):
            raise TypeError(f"units must map names (str) to unit strings; got {k!r}: {u!r}")
    return dict(units)


def _check_units_names(units: dict[str, str], axis_names, output_names) -> None:
    allowed = (*axis_names, *output_names)
    unknown = [k for k in units if k not in allowed]
    if unknown:
        raise ValueError(
            f"units names {unknown!r} are neither axes nor outputs; allowed names are {allowed!r}"
        )


def _jsonable(value: Any, where: str) -> Any:
    """Convert ``value`` to plain JSON types, or raise ``TypeError`` naming ``where``."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray | jax.Array):
        return np.asarray(value).tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, list | tuple):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v, f"{where}[{k!r}]") for k, v in value.items()}
    raise TypeError(
        f"{where} must be JSON-serialisable (str, number, bool, list, dict, numpy array); "
        f"got {type(value).__name__}; pass str(value) if a text record is enough"
    )


def _check_attrs(attrs: Any, reserved) -> dict[str, Any]:
    if attrs is None:
        return {}
    if not isinstance(attrs, Mapping):
        raise TypeError(f"attrs must be a dict of JSON-serialisable values; got {type(attrs)}")
    out = {}
    for k, v in attrs.items():
        if not isinstance(k, str):
            raise TypeError(f"attrs keys must be strings; got {k!r}")
        if k in reserved:
            raise ValueError(f"attrs[{k!r}] clashes with an attribute sweep records itself")
        v = _jsonable(v, f"attrs[{k!r}]")
        if v is None:
            continue
        # netCDF-style attrs hold scalars, strings and flat lists; nest anything else as JSON.
        if isinstance(v, dict) or (
            isinstance(v, list) and any(isinstance(e, list | dict) for e in v)
        ):
            v = json.dumps(v, sort_keys=True)
        out[k] = v
    return out


_RESERVED_ATTRS = frozenset(
    "axis_names axis_sizes n_cases chunk_size batch_size n_chunks n_devices n_processes fn "
    "fn_source_sha256 fn_closure_sha256 fingerprint store wall_time_s compile_time_s "
    "cases_per_s chunks_loaded chunks_computed jax_version backend watchdog_s chunk_block "
    "store_format n_local_devices".split()
)


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."
