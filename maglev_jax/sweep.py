r"""Grid sweeps: one compiled, device-sharded, chunked and resumable evaluation of a pure JAX
function over the Cartesian product of named axes, returned as an :class:`xarray.Dataset`.

.. math::

    \text{out}[i_1, \dots, i_m] = f(a_1 = x_{1,i_1}, \dots, a_m = x_{m,i_m})

A parameter study (speeds x roughness seeds x designs) is a function of one case,
``fn(speed=..., seed=...) -> {"carbody_acc_rms": ..., "gap_psd": ...}``, and a dict of axes.
:func:`sweep` flattens the product row-major (the last axis varies fastest, axes in the dict's
order) into ``N`` cases, cuts them into chunks of ``chunk_size`` cases and evaluates every chunk
with the *same* compiled ``jax.jit(jax.vmap(fn))``: the program is traced and compiled once
(``.lower().compile()``, timed separately as ``compile_time_s``); the last chunk is padded by
repeating its last case and the padding is dropped.

Devices
    The batch axis of a chunk is sharded over all of ``jax.devices()``: a one-axis
    :class:`jax.sharding.Mesh` named ``"cases"`` and ``NamedSharding(mesh, P("cases"))`` for the
    inputs and outputs. The compiled batch is ``min(chunk_size, N)`` rounded up to a multiple of
    the device count (padding as above), so a chunk in the store always holds exactly
    ``chunk_size`` cases (the last one fewer) whatever the device count: a store written on one
    GPU can be finished on four. With one device the sharding is a no-op. Cases are independent,
    so results agree between device counts to rounding (tested 1 vs 4 forced CPU devices, 1e-12).

Result
    One data variable per output with dims ``(*axis names, f"{output}_dim0", ...)`` (the extra
    dims of array-valued outputs carry no coordinates), coordinates = the axis values with their
    dtypes (integer seeds stay integers, and ``fn`` receives them as integers, so it may call
    ``jax.random.key(seed)``), ``attrs["units"]`` on every variable and coordinate named in
    ``units``. Dataset attrs record the sweep: ``axis_names``, ``axis_sizes``, ``n_cases``,
    ``chunk_size``, ``batch_size``, ``n_chunks``, ``n_devices``, ``n_processes``, ``fn``
    (module:qualname), ``fn_source_sha256``, ``fingerprint``, ``store``, ``wall_time_s``,
    ``compile_time_s`` (0 when nothing was computed), ``cases_per_s`` (cases computed in this call
    per second of the chunk loop; 0 when nothing was computed), ``chunks_loaded``,
    ``chunks_computed``, ``jax_version``, ``backend``, and the caller's ``attrs`` (converted to
    JSON values: numpy scalars/arrays to numbers/lists, tuples to lists, paths to strings, nested
    dicts to JSON strings; ``None`` values are dropped so the dataset stays netCDF-writable).

Store (``store=PATH``, a directory; the store *is* the dataset on disk)
    ``meta.json``: the sweep's identity -- ``format``, ``fn`` (``module``, ``qualname``,
    ``source_sha256`` of ``inspect.getsource(fn)`` or ``null``), ``fingerprint``, ``axes``
    (names, dtypes, sizes, the values themselves) and ``axes_sha256`` (over names, dtypes and
    value bytes), ``chunk_size``, ``n_cases``, ``n_chunks``; then ``outputs`` (``[{name, shape,
    dtype}]``; meta.json is written only once ``fn`` has traced, so a failed trace leaves an
    empty, reusable directory) and the presentation fields ``units`` and
    ``attrs`` (not part of the identity; the latest call's win).
    ``chunk_{i:06d}.npz``: one per finished chunk, one array per output shaped
    ``(cases in chunk, *output shape)``. Every file is written to a temporary name in the same
    directory and moved into place with :func:`os.replace`, so a killed run leaves only whole
    files. Calling :func:`sweep` again with the same arguments resumes: valid chunks are loaded,
    not recomputed (``chunks_loaded``/``chunks_computed`` in the attrs), and the result equals an
    uninterrupted run exactly (same compiled program and batch; resuming on another device count
    also works, agreeing to rounding). An unreadable or inconsistent
    chunk file (e.g. truncated) is recomputed with a :class:`RuntimeWarning`. A store whose
    identity differs (other axes or axis values, other fn, other source, other fingerprint, other
    chunk_size, other output shapes) is refused with a ``ValueError`` naming the field: a store is
    never mixed. :func:`open_store` rebuilds the dataset from a complete store. One writer per
    store at a time.

    The identity of ``fn`` is its module, qualname and source text. Two closures made by the same
    factory over different parameters have the same identity: pass ``fingerprint=`` (any string,
    e.g. ``repr(params)`` or a hash of the design parameters) to tell their stores apart. The same
    holds for ``functools.partial`` objects and for code ``fn`` calls (only ``fn``'s own source is
    hashed).

Progress
    ``progress=True`` shows a ``tqdm`` bar over cases (unit ``"case"``, total ``N``, updated per
    chunk, so it shows cases/s and the time left) with postfix ``"chunk i/n"``; loaded chunks
    count as done from the start. ``on_chunk(i, n_chunks)`` is called after chunk ``i`` has been
    computed and (with a store) saved; loaded chunks do not trigger it. It is meant for tests and
    for custom logging/checkpoint hooks.

Several hosts (written, but untested here: only single-process runs are tested)
    After ``jax.distributed.initialize()`` on every host, every process calls :func:`sweep` with
    the same arguments. ``jax.devices()`` then lists the devices of all hosts and the mesh spans
    them all. Every process builds the same chunk inputs (they are a function of ``axes`` only) and
    makes global arrays with :func:`jax.make_array_from_callback` (each process fills only its
    addressable shards; the single-process path uses the same call); the outputs are gathered to
    every process with :func:`jax.experimental.multihost_utils.process_allgather` (``tiled=True``),
    so every process returns the full dataset. Only ``jax.process_index() == 0`` writes the store
    and shows the progress bar. The store must be on a file system all hosts see; which chunks are
    already done is decided by process 0 and broadcast
    (:func:`~jax.experimental.multihost_utils.broadcast_one_to_all`), and the processes
    synchronise after writing the metadata and at the end
    (:func:`~jax.experimental.multihost_utils.sync_global_devices`). All of this is guarded by
    ``jax.process_count() > 1``.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import math
import os
import tempfile
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ._checks import check_finite

__all__ = ["sweep", "open_store", "STORE_FORMAT"]

#: Version tag written to ``meta.json``; a store with another tag is refused.
STORE_FORMAT = "maglev_jax.sweep/1"

_META = "meta.json"
_TMP_PREFIX = ".tmp-"
_MESH_AXIS = "cases"
_ALLOWED_AXIS_KINDS = "biuf"  # bool, signed/unsigned integer, float


# --------------------------------------------------------------------------------------------
# argument validation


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


# --------------------------------------------------------------------------------------------
# identity


def _fn_identity(fn: Callable) -> dict[str, Any]:
    target = fn
    while isinstance(target, functools.partial):
        target = target.func
    module = getattr(target, "__module__", None) or type(target).__module__
    qualname = getattr(target, "__qualname__", None) or type(target).__qualname__
    source = None
    for obj in (target, type(target)):
        try:
            source = inspect.getsource(obj)
            break
        except (OSError, TypeError):
            continue
    digest = hashlib.sha256(source.encode()).hexdigest() if source is not None else None
    return {"module": str(module), "qualname": str(qualname), "source_sha256": digest}


def _axes_hash(axes: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name, v in axes.items():
        h.update(name.encode() + b"\0" + v.dtype.str.encode() + b"\0")
        h.update(str(v.shape).encode() + b"\0")
        h.update(v.tobytes())
    return h.hexdigest()


def _identity(fn, axes, chunk_size, fingerprint) -> dict[str, Any]:
    n_cases = math.prod(v.size for v in axes.values())
    return {
        "format": STORE_FORMAT,
        "fn": _fn_identity(fn),
        "fingerprint": fingerprint,
        "axes": {
            "names": list(axes),
            "dtypes": [v.dtype.str for v in axes.values()],
            "sizes": [int(v.size) for v in axes.values()],
            "values": [v.tolist() for v in axes.values()],
        },
        "axes_sha256": _axes_hash(axes),
        "chunk_size": chunk_size,
        "n_cases": n_cases,
        "n_chunks": -(-n_cases // chunk_size),
    }


#: Identity fields compared on resume, in the order they are reported.
_IDENTITY_FIELDS = (
    ("format", lambda m: m.get("format")),
    ("fn.module", lambda m: m.get("fn", {}).get("module")),
    ("fn.qualname", lambda m: m.get("fn", {}).get("qualname")),
    ("fn.source_sha256", lambda m: m.get("fn", {}).get("source_sha256")),
    ("fingerprint", lambda m: m.get("fingerprint")),
    ("axes.names", lambda m: m.get("axes", {}).get("names")),
    ("axes.dtypes", lambda m: m.get("axes", {}).get("dtypes")),
    ("axes.sizes", lambda m: m.get("axes", {}).get("sizes")),
    ("axes_sha256 (axis values)", lambda m: m.get("axes_sha256")),
    ("chunk_size", lambda m: m.get("chunk_size")),
)


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."


def _compare_identity(path: Path, stored: dict, current: dict) -> None:
    differ = [
        (field, get(stored), get(current))
        for field, get in _IDENTITY_FIELDS
        if get(stored) != get(current)
    ]
    if differ:
        detail = "; ".join(f"{f}: stored {_short(a)}, now {_short(b)}" for f, a, b in differ)
        fields = ", ".join(repr(f) for f, _, _ in differ)
        raise ValueError(
            f"store {str(path)!r} holds a different sweep: field {fields} differs ({detail}). "
            "Use a new store path for this sweep (or delete the old store); stores are never mixed."
        )


def _compare_outputs(path: Path, stored: list | None, current: list) -> None:
    if stored is not None and stored != current:
        raise ValueError(
            f"store {str(path)!r} holds a different sweep: field 'outputs' differs (stored "
            f"{_short(stored)}, now {_short(current)}). Use a new store path for this sweep."
        )


# --------------------------------------------------------------------------------------------
# store files


def _write_atomic(path: Path, write: Callable[[Any], None]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{_TMP_PREFIX}{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _write_meta(path: Path, meta: dict) -> None:
    text = json.dumps(meta, indent=1, allow_nan=False).encode()
    _write_atomic(path / _META, lambda f: f.write(text))


def _read_meta(path: Path) -> dict | None:
    meta_path = path / _META
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(
            f"store {str(path)!r}: meta.json is unreadable ({exc}); use a new store path"
        ) from exc
    if not isinstance(meta, dict):
        raise ValueError(f"store {str(path)!r}: meta.json is not a sweep store's metadata")
    return meta


def _chunk_path(path: Path, i: int) -> Path:
    return path / f"chunk_{i:06d}.npz"


def _chunk_len(i: int, chunk_size: int, n_cases: int) -> int:
    return min(chunk_size, n_cases - i * chunk_size)


def _load_chunk(file: Path, outputs: list[dict], n: int) -> dict[str, np.ndarray] | None:
    """The chunk's arrays, or ``None`` (with a warning) if the file is missing or unusable."""
    if not file.exists():
        return None
    try:
        with np.load(file, allow_pickle=False) as z:
            if set(z.files) != {o["name"] for o in outputs}:
                raise ValueError(f"holds {sorted(z.files)}, expected the outputs")
            arrays = {}
            for o in outputs:
                a = z[o["name"]]
                want = (n, *o["shape"])
                if a.shape != want or a.dtype.str != o["dtype"]:
                    raise ValueError(
                        f"{o['name']} is {a.dtype.str}{a.shape}, expected {o['dtype']}{want}"
                    )
                arrays[o["name"]] = a
            return arrays
    except Exception as exc:  # truncated zip, bad CRC, wrong content: recompute
        warnings.warn(
            f"sweep store chunk {str(file)!r} is unusable ({type(exc).__name__}: {exc}); "
            "recomputing it",
            RuntimeWarning,
            stacklevel=3,
        )
        return None


def _allocate(outputs: list[dict], n_cases: int) -> dict[str, np.ndarray]:
    return {o["name"]: np.empty((n_cases, *o["shape"]), o["dtype"]) for o in outputs}


def _load_finished(path, outputs, results, chunk_size, n_cases, is_writer) -> np.ndarray:
    """Fill ``results`` from the store's valid chunks; return the mask of chunks loaded.

    Process 0 decides which chunks are valid and broadcasts the mask, so every process computes
    the same remaining chunks (the collectives of a multi-process sweep must match)."""
    n_chunks = -(-n_cases // chunk_size)
    done = np.zeros(n_chunks, dtype=bool)
    loaded = {}
    if is_writer:
        for i in range(n_chunks):
            arrays = _load_chunk(_chunk_path(path, i), outputs, _chunk_len(i, chunk_size, n_cases))
            if arrays is not None:
                done[i] = True
                loaded[i] = arrays
    done = _broadcast_from_zero(done).astype(bool)
    for i in map(int, np.flatnonzero(done)):
        arrays = loaded.pop(i, None)
        if arrays is None:  # another process: read what process 0 validated
            arrays = _load_chunk(_chunk_path(path, i), outputs, _chunk_len(i, chunk_size, n_cases))
            if arrays is None:
                raise RuntimeError(f"chunk {i} of store {str(path)!r} vanished while loading")
        lo = i * chunk_size
        for k, a in arrays.items():
            results[k][lo : lo + a.shape[0]] = a
    return done


def _save_chunk(file: Path, arrays: dict[str, np.ndarray]) -> None:
    _write_atomic(file, lambda f: np.savez(f, **arrays))


def _remove_stale_temporaries(path: Path) -> None:
    for p in path.glob(f"{_TMP_PREFIX}*.tmp"):
        try:
            p.unlink()
        except OSError:
            pass


def _prepare_store_dir(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise ValueError(f"store must be a directory path; {str(path)!r} is a file")
    path.mkdir(parents=True, exist_ok=True)
    if not (path / _META).exists():
        foreign = [p.name for p in path.iterdir() if not p.name.startswith(_TMP_PREFIX)]
        if foreign:
            raise ValueError(
                f"store {str(path)!r} is a non-empty directory without meta.json (holds "
                f"{_short(sorted(foreign)[:5])}); use a new or empty directory for a sweep store"
            )


# --------------------------------------------------------------------------------------------
# multi-process helpers (guarded by jax.process_count() > 1; untested here)


def _multiprocess() -> bool:
    return jax.process_count() > 1


def _sync(tag: str) -> None:
    if _multiprocess():
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices(tag)


def _broadcast_from_zero(x: np.ndarray) -> np.ndarray:
    if not _multiprocess():
        return x
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.broadcast_one_to_all(x))


def _to_host(tree: Any) -> Any:
    if _multiprocess():
        from jax.experimental import multihost_utils

        return multihost_utils.process_allgather(tree, tiled=True)
    return jax.tree_util.tree_map(np.asarray, tree)


# --------------------------------------------------------------------------------------------
# the sweep


def _case_mesh():
    devices = jax.devices()
    axis_type = getattr(jax.sharding, "AxisType", None)
    if axis_type is not None:
        # Auto: the user's fn is ordinary single-case code; let the compiler propagate shardings.
        mesh = jax.make_mesh((len(devices),), (_MESH_AXIS,), (axis_type.Auto,), devices=devices)
    else:  # older JAX
        mesh = jax.sharding.Mesh(np.asarray(devices), (_MESH_AXIS,))
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec(_MESH_AXIS))
    return mesh, sharding


def _batched(fn: Callable, names: tuple[str, ...], out_spec: dict) -> Callable:
    """``fn`` of positional per-case columns, checking its output at trace time."""

    def one_case(*columns):
        case = dict(zip(names, columns, strict=True))
        try:
            out = fn(**case)
        except TypeError as exc:
            exc.add_note(
                f"sweep calls fn({', '.join(f'{n}=...' for n in names)}) with one scalar per axis"
            )
            raise
        if not isinstance(out, Mapping):
            raise TypeError(
                f"fn must return a dict of named outputs (scalars or fixed-shape arrays); "
                f"got {type(out).__name__}"
            )
        if not out:
            raise ValueError("fn must return at least one output; got an empty dict")
        result = {}
        for k, v in out.items():
            if not isinstance(k, str) or not k:
                raise TypeError(f"fn's output names must be non-empty strings; got {k!r}")
            if k in names:
                raise ValueError(
                    f"fn's output {k!r} clashes with the axis of the same name; rename the output"
                )
            try:
                result[k] = jnp.asarray(v)
            except TypeError as exc:
                raise TypeError(
                    f"fn's output {k!r} must be a number or array; got {type(v).__name__}"
                ) from exc
        out_spec["order"] = list(out)
        return result

    return jax.vmap(one_case)


def _output_list(out_info: dict, order: list[str]) -> list[dict]:
    return [
        {
            "name": k,
            "shape": [int(s) for s in out_info[k].shape[1:]],
            "dtype": np.dtype(out_info[k].dtype).str,
        }
        for k in order
    ]


def _check_output_dims(outputs: list[dict], axis_names) -> None:
    for o in outputs:
        for i in range(len(o["shape"])):
            dim = f"{o['name']}_dim{i}"
            if dim in axis_names:
                raise ValueError(
                    f"fn's output {o['name']!r} has an extra dim named {dim!r}, which clashes "
                    "with the axis of that name; rename the axis or the output"
                )


def _dataset(axes, outputs, results, units, attrs):
    import xarray as xr

    sizes = tuple(v.size for v in axes.values())
    names = tuple(axes)
    coords = {n: ((n,), v, {"units": units[n]} if n in units else {}) for n, v in axes.items()}
    data_vars = {}
    for o in outputs:
        k = o["name"]
        dims = names + tuple(f"{k}_dim{i}" for i in range(len(o["shape"])))
        var_attrs = {"units": units[k]} if k in units else {}
        data_vars[k] = (dims, results[k].reshape(sizes + tuple(o["shape"])), var_attrs)
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def _identity_attrs(ident: dict, axes: dict[str, np.ndarray]) -> dict[str, Any]:
    return {
        "axis_names": list(axes),
        "axis_sizes": [int(v.size) for v in axes.values()],
        "n_cases": ident["n_cases"],
        "chunk_size": ident["chunk_size"],
        "n_chunks": ident["n_chunks"],
        "fn": f"{ident['fn']['module']}:{ident['fn']['qualname']}",
        "fn_source_sha256": ident["fn"]["source_sha256"] or "",
        "fingerprint": ident["fingerprint"] if ident["fingerprint"] is not None else "",
    }


_RESERVED_ATTRS = frozenset(
    "axis_names axis_sizes n_cases chunk_size batch_size n_chunks n_devices n_processes fn "
    "fn_source_sha256 fingerprint store wall_time_s compile_time_s cases_per_s chunks_loaded "
    "chunks_computed jax_version backend".split()
)


def sweep(
    fn: Callable[..., Mapping[str, Any]],
    axes: Mapping[str, Any],
    *,
    chunk_size: int = 1024,
    store: str | os.PathLike | None = None,
    progress: bool = True,
    units: Mapping[str, str] | None = None,
    attrs: Mapping[str, Any] | None = None,
    fingerprint: str | None = None,
    on_chunk: Callable[[int, int], Any] | None = None,
):
    r"""Evaluate ``fn`` over the Cartesian product of ``axes``; return an ``xarray.Dataset``.

    No physical units of its own: the axes and outputs keep the caller's units (SI by the
    package's convention), recorded with ``units=``.

    Args:
        fn: pure JAX function of one case, ``fn(**{axis: scalar})`` returning a dict of named
            outputs (scalars or fixed-shape arrays, any units). It is traced once, vmapped over
            the chunk and jitted; Python side effects in it run only at trace time.
        axes: ordered dict axis name -> 1-D array of values (bool, integer or finite float; at
            least one value each). Integer axes reach ``fn`` as integers.
        chunk_size: cases per chunk (>= 1). The compiled batch is ``min(chunk_size, N)`` rounded
            up to a multiple of ``len(jax.devices())``. Pick it so a chunk's outputs and
            intermediates fit in device memory; bigger chunks amortise dispatch and file writes.
        store: directory for a persistent, resumable store (see the module docstring), or None.
        progress: show a tqdm progress bar over cases.
        units: dict name -> unit string (e.g. ``{"speed": "m/s", "carbody_acc_rms": "m/s^2"}``)
            for axes and outputs, stored as ``attrs["units"]``.
        attrs: extra JSON-serialisable dataset attributes (e.g. the design parameters).
        fingerprint: string identifying what ``fn``'s source does not (closure parameters,
            partial arguments, versions of models it calls); part of the store identity.
        on_chunk: ``on_chunk(i, n_chunks)`` called after chunk ``i`` is computed and saved.

    Returns:
        ``xarray.Dataset`` with dims ``(*axes, f"{output}_dim{i}"...)``; attrs as documented in
        the module docstring.

    Raises:
        TypeError / ValueError naming the argument for bad input; ValueError naming the
        differing field for a store that holds another sweep.
    """
    t_start = time.perf_counter()
    _check_fn(fn)
    axes = _check_axes(axes)
    chunk_size = _check_chunk_size(chunk_size)
    if not isinstance(progress, bool | np.bool_):
        raise TypeError(f"progress must be True or False; got {progress!r}")
    units = _check_units(units)
    user_attrs = _check_attrs(attrs, _RESERVED_ATTRS)
    if fingerprint is not None and not isinstance(fingerprint, str):
        raise TypeError(f"fingerprint must be a string or None; got {type(fingerprint).__name__}")
    if on_chunk is not None and not callable(on_chunk):
        raise TypeError(
            f"on_chunk must be callable as on_chunk(i, n_chunks) or None; got {on_chunk!r}"
        )

    path = None
    if store is not None:
        if not isinstance(store, str | os.PathLike):
            raise TypeError(f"store must be a directory path or None; got {type(store).__name__}")
        path = Path(store)

    names = tuple(axes)
    sizes = tuple(v.size for v in axes.values())
    ident = _identity(fn, axes, chunk_size, fingerprint)
    n_cases, n_chunks = ident["n_cases"], ident["n_chunks"]
    is_writer = jax.process_index() == 0

    # ---- store: refuse a foreign one, load the chunks already finished
    stored = None
    outputs: list[dict] | None = None
    results: dict[str, np.ndarray] | None = None
    done = np.zeros(n_chunks, dtype=bool)
    if path is not None:
        stored = _read_meta(path) if path.is_dir() else None
        if stored is not None:
            _compare_identity(path, stored, ident)
            outputs = stored.get("outputs")
        elif is_writer:
            _prepare_store_dir(path)
        if is_writer:
            _remove_stale_temporaries(path)
        if outputs is not None:
            _check_units_names(units, names, [o["name"] for o in outputs])
            results = _allocate(outputs, n_cases)
            done = _load_finished(path, outputs, results, chunk_size, n_cases, is_writer)
    n_loaded = int(done.sum())

    # ---- compile once, only if something is left to compute
    mesh, in_sharding = _case_mesh()
    n_devices = mesh.size
    batch = -(-min(chunk_size, n_cases) // n_devices) * n_devices
    device_dtypes = [jax.dtypes.canonicalize_dtype(v.dtype) for v in axes.values()]
    device_values = [v.astype(dt) for v, dt in zip(axes.values(), device_dtypes, strict=True)]
    compile_time = 0.0
    compiled = None
    if n_loaded < n_chunks:
        out_spec: dict[str, Any] = {}
        jitted = jax.jit(
            _batched(fn, names, out_spec), in_shardings=in_sharding, out_shardings=in_sharding
        )
        t0 = time.perf_counter()
        lowered = jitted.lower(*(jax.ShapeDtypeStruct((batch,), dt) for dt in device_dtypes))
        compiled = lowered.compile()
        compile_time = time.perf_counter() - t0
        current = _output_list(compiled.out_info, out_spec["order"])
        _check_output_dims(current, names)
        if path is not None:
            _compare_outputs(path, outputs, current)
        _check_units_names(units, names, [o["name"] for o in current])
        if outputs is None:
            outputs = current
            results = _allocate(outputs, n_cases)
    assert outputs is not None and results is not None
    if path is not None:
        # Written only once fn has traced, so meta.json always names the outputs; units and
        # attrs are presentation, refreshed by every call.
        meta = {**ident, "outputs": outputs, "units": units, "attrs": user_attrs}
        if is_writer and meta != stored:
            _write_meta(path, meta)
        _sync("maglev_jax.sweep: meta")

    def dispatch(i: int):
        lo = i * chunk_size
        n = _chunk_len(i, chunk_size, n_cases)
        flat = np.arange(lo, lo + batch)
        flat[n:] = lo + n - 1  # pad by repeating the chunk's last case
        index = np.unravel_index(flat, sizes)
        columns = [vals[idx] for vals, idx in zip(device_values, index, strict=True)]
        args = [
            jax.make_array_from_callback((batch,), in_sharding, lambda s, c=c: c[s])
            for c in columns
        ]
        return i, n, compiled(*args)

    def finish(pending) -> None:
        i, n, out = pending
        host = _to_host(out)
        lo = i * chunk_size
        arrays = {o["name"]: np.asarray(host[o["name"]][:n]) for o in outputs}
        for k, a in arrays.items():
            results[k][lo : lo + n] = a
        if path is not None and is_writer:
            _save_chunk(_chunk_path(path, i), arrays)
        bar.set_postfix_str(f"chunk {i + 1}/{n_chunks}", refresh=False)
        bar.update(n)
        if on_chunk is not None:
            on_chunk(i, n_chunks)

    from tqdm.auto import tqdm

    todo = [int(i) for i in np.flatnonzero(~done)]
    loaded_cases = sum(_chunk_len(int(i), chunk_size, n_cases) for i in np.flatnonzero(done))
    t_loop = time.perf_counter()
    with tqdm(
        total=n_cases,
        initial=loaded_cases,
        unit="case",
        desc="sweep",
        disable=not (progress and is_writer),
        dynamic_ncols=True,
    ) as bar:
        # Dispatch chunk i+1 before collecting chunk i, so the device is busy while the host
        # gathers, writes and reports the previous chunk.
        pending = None
        for i in todo:
            nxt = dispatch(i)
            if pending is not None:
                finish(pending)
            pending = nxt
        if pending is not None:
            finish(pending)
    loop_time = time.perf_counter() - t_loop
    _sync("maglev_jax.sweep: done")

    computed_cases = n_cases - loaded_cases
    run_attrs = {
        **_identity_attrs(ident, axes),
        "batch_size": batch,
        "n_devices": n_devices,
        "n_processes": jax.process_count(),
        "store": os.fspath(path) if path is not None else "",
        "wall_time_s": time.perf_counter() - t_start,
        "compile_time_s": compile_time,
        "cases_per_s": computed_cases / loop_time if computed_cases and loop_time > 0 else 0.0,
        "chunks_loaded": n_loaded,
        "chunks_computed": len(todo),
        "jax_version": jax.__version__,
        "backend": jax.default_backend(),
        **user_attrs,
    }
    return _dataset(axes, outputs, results, units, run_attrs)


def open_store(store: str | os.PathLike):
    r"""Rebuild the ``xarray.Dataset`` of a complete sweep store written by :func:`sweep`.

    Args:
        store: the store directory (``meta.json`` + ``chunk_{i:06d}.npz``).

    Returns:
        The dataset :func:`sweep` returned, with the identity attrs, ``units`` and the caller's
        ``attrs`` from ``meta.json`` (timing attrs are not stored; ``chunks_loaded`` is the number
        of chunks, ``chunks_computed`` 0).

    Raises:
        ValueError if ``store`` is not a sweep store or is incomplete (naming the missing or
        unusable chunks; rerun :func:`sweep` with the same arguments to finish it).

    The store itself has no physical units: each variable's unit is in the dataset's ``units``
    attrs. The store is numpy ``.npz`` chunks plus ``meta.json``, not zarr (README design notes).
    """
    if not isinstance(store, str | os.PathLike):
        raise TypeError(f"store must be a directory path; got {type(store).__name__}")
    path = Path(store)
    meta = _read_meta(path) if path.is_dir() else None
    if meta is None:
        raise ValueError(f"store {str(path)!r} is not a sweep store (no meta.json)")
    if meta.get("format") != STORE_FORMAT:
        raise ValueError(
            f"store {str(path)!r} has format {meta.get('format')!r}; expected {STORE_FORMAT!r}"
        )
    ax = meta["axes"]
    axes = {
        n: np.asarray(v, dtype=np.dtype(dt))
        for n, v, dt in zip(ax["names"], ax["values"], ax["dtypes"], strict=True)
    }
    if _axes_hash(axes) != meta["axes_sha256"]:
        raise ValueError(f"store {str(path)!r}: axis values do not match axes_sha256 in meta.json")
    chunk_size, n_cases, n_chunks = meta["chunk_size"], meta["n_cases"], meta["n_chunks"]
    outputs = meta.get("outputs")
    if outputs is None:
        raise ValueError(
            f"store {str(path)!r} is incomplete: no chunk was finished (missing chunks 0-"
            f"{n_chunks - 1}); rerun sweep with the same arguments to finish it"
        )
    results = _allocate(outputs, n_cases)
    missing = []
    for i in range(n_chunks):
        arrays = _load_chunk(_chunk_path(path, i), outputs, _chunk_len(i, chunk_size, n_cases))
        if arrays is None:
            missing.append(i)
            continue
        lo = i * chunk_size
        for k, a in arrays.items():
            results[k][lo : lo + a.shape[0]] = a
    if missing:
        shown = ", ".join(map(str, missing[:20])) + (", ..." if len(missing) > 20 else "")
        raise ValueError(
            f"store {str(path)!r} is incomplete: {len(missing)} of {n_chunks} chunks missing or "
            f"unusable (chunks {shown}); rerun sweep with the same arguments to finish it"
        )
    attrs = {
        **_identity_attrs(meta, axes),
        "store": os.fspath(path),
        "chunks_loaded": n_chunks,
        "chunks_computed": 0,
        **meta.get("attrs", {}),
    }
    return _dataset(axes, outputs, results, meta.get("units", {}), attrs)
