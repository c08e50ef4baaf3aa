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
    (module:qualname), ``fn_source_sha256``, ``fn_closure_sha256`` (with a store; ``""``
    without), ``fingerprint``, ``store``, ``watchdog_s`` (0 when off), ``wall_time_s``,
    ``compile_time_s`` (0 when nothing was computed), ``cases_per_s`` (cases computed in this call
    per second of the chunk loop; 0 when nothing was computed), ``chunks_loaded``,
    ``chunks_computed``, ``jax_version``, ``backend``, and the caller's ``attrs`` (converted to
    JSON values: numpy scalars/arrays to numbers/lists, tuples to lists, paths to strings, nested
    dicts to JSON strings; ``None`` values are dropped so the dataset stays netCDF-writable).

Store (``store=PATH``, a directory; the store *is* the dataset on disk)
    ``meta.json``: the sweep's identity -- ``format``, ``fn`` (``module``, ``qualname``,
    ``source_sha256`` of ``inspect.getsource(fn)`` or ``null``, ``closure_sha256`` of what ``fn``
    closes over and reads, see below), ``fingerprint``, ``axes`` (names, dtypes, sizes, the values
    themselves) and ``axes_sha256`` (over names, dtypes and value bytes), ``chunk_size``,
    ``n_cases``, ``n_chunks``, and ``identity_sha256``, the SHA-256 of all of these; then
    ``outputs`` (``[{name, shape, dtype}]``; meta.json is written only once ``fn`` has traced, so
    a failed trace leaves an empty, reusable directory) and the presentation fields ``units`` and
    ``attrs`` (not part of the identity; the latest call's win).
    ``chunk_{i:06d}.npz``: one per finished chunk, one array per output shaped
    ``(cases in chunk, *output shape)``, plus ``__identity__`` (the sweep's ``identity_sha256``)
    and ``__chunk__`` (the chunk index ``i``); output names of the form ``__name__`` are reserved.
    Every file is written to a temporary name in the same directory and moved into place with
    :func:`os.replace`, so a killed run leaves only whole files and a reader never sees a
    half-written one. Calling :func:`sweep` again with the same arguments resumes: valid chunks
    are loaded, not recomputed (``chunks_loaded``/``chunks_computed`` in the attrs), and the
    result equals an uninterrupted run exactly (same compiled program and batch; resuming on
    another device count also works, agreeing to rounding). A chunk file that is unreadable
    (e.g. truncated), has other shapes, or records another sweep's identity or another chunk
    index (a file copied or renamed by hand) is recomputed with a :class:`RuntimeWarning`, never
    loaded. A store whose identity differs (other axes or axis values, other fn, other source,
    other closure values or globals, other fingerprint, other chunk_size, other output shapes)
    is refused with a ``ValueError`` naming the field (``'fn closure/globals'`` for what ``fn``
    closes over): a store is never mixed, and a changed parameter never returns old results.
    :func:`open_store` rebuilds the dataset from a complete store; it checks every chunk's
    identity and index and refuses an incomplete or inconsistent store with a ``ValueError``
    naming the chunks. A store of another ``format`` (e.g. ``maglev_jax.sweep/1``, whose chunks
    carry no identity and cannot be verified) is refused by both with a ``ValueError``: rerun
    the sweep into a new store path.

    One writer per store: :func:`sweep` holds ``PATH/.lock`` while it works, created atomically
    (``os.open`` with ``O_CREAT | O_EXCL``) and holding JSON ``{host, pid, since, since_unix,
    token, program}``; it is removed when the call ends, also on an error. A second writer is
    refused at once with :class:`SweepStoreLockedError` naming the holder (host, pid, since
    when); it does not wait. A lock left by a dead process *on this host* (its pid no longer
    exists, e.g. after SIGKILL) is taken over with a :class:`RuntimeWarning`. A lock from another
    host cannot be checked: if you are sure no process uses the store any more, delete
    ``PATH/.lock`` and rerun. Readers (:func:`open_store`) take no lock; they see only whole
    files and refuse an unfinished store.

    The identity of ``fn`` is its module, qualname and source text, plus ``closure_sha256``, a
    hash of the *values* ``fn`` depends on beyond its source, computed once per call with a
    store (without one it is neither computed nor can it refuse anything): its closure
    cells (``fn.__closure__``), its default arguments, the module globals its code reads
    (``LOAD_GLOBAL`` in ``fn.__code__`` and the code nested in it, i.e. the names of
    ``co_names`` that are globals), the arguments and keywords of a :func:`functools.partial`,
    the instance of a bound method or callable object. Values hashed: numbers, strings, bools,
    ``None``, numpy and JAX arrays (dtype, shape, bytes; PRNG keys by their key data) and pytrees
    of them (tuples, lists, dicts, equinox Modules; :func:`jax.tree_util.tree_flatten`, the
    treedef's text with memory addresses blanked, plus every leaf). Modules, classes and
    functions read as globals count by their name only (a global closure made by a factory is
    hashed as below); a function held in a closure cell, a partial or a pytree leaf is hashed by
    its name and source and, recursively, its own closure, defaults and globals -- except
    functions of installed libraries (the standard library, ``site-packages``), which count by
    name only. So two closures made by the same factory over different parameters have
    different identities. A value that cannot be hashed (an arbitrary object, a lock, a file)
    is refused with a ``ValueError`` asking for ``fingerprint=``; with a fingerprint such values
    are skipped (the fingerprint stands for them) and the rest is still hashed. Not covered, so
    put them in ``fingerprint=`` (any string, e.g. ``repr(params)`` or a version tag):
    attributes read through a module (``cfg.GAIN``), the code of the functions ``fn`` calls by
    global name, and library versions.

Watchdog (``watchdog_s``; default 600 s, or ``$MAGLEV_SWEEP_WATCHDOG_S``)
    A vmapped batch can wedge inside XLA on CPU: jaxlib 0.10's batch-parallel LAPACK kernels
    (``jnp.linalg.eig``/``solve``/... over a large batch) block threads of XLA's intra-op pool,
    and two of them at once on a two-core machine wait for each other forever at 0 % CPU
    (docs/known-issues.md, with the upstream references; the library's own ``freqresp`` no longer
    calls LAPACK by default). The user-side workaround for a case function of one's own is the
    environment variable ``PJRT_NPROC=1`` (set before JAX starts; it makes XLA's CPU pool
    single-threaded). So each chunk's computation --
    dispatching the compiled program and waiting for its outputs on the host (the
    device-to-host transfer that blocks until they are ready) -- runs in a daemon worker thread
    while the calling thread waits at most ``watchdog_s`` seconds for it. (The calling thread
    builds the chunk's input arrays, so a thread-local JAX config such as a ``jax.enable_x64``
    context applies; the worker computes chunk ``i + 1`` while the calling thread saves chunk
    ``i``.) Past that, :func:`sweep` raises :class:`SweepStalledError` (a :class:`TimeoutError`)
    naming the chunk, the number of chunks, the time waited and the store; every chunk finished
    before it is already on disk and the lock is released, so a rerun resumes. The stuck XLA
    computation cannot be cancelled, and the process should not go on using JAX: let it exit
    (the worker is a daemon and writes nothing to the store; with a callback stuck forever the
    interpreter exited normally in our tests, but if it hangs at exit, end it with ``os._exit``
    or a signal) and rerun, with ``PJRT_NPROC=1`` or without the LAPACK calls. The default,
    600 s, is far above a chunk of the studies here (seconds) and short enough that a wedged run
    fails within minutes instead of never. Set ``watchdog_s`` higher for chunks that
    legitimately take longer, or ``None`` to wait forever; for scripts that do not pass it, the
    environment variable ``MAGLEV_SWEEP_WATCHDOG_S`` (seconds, or ``off``) replaces the default
    (an explicit argument wins over it). Compilation is not timed by the watchdog.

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
    so every process returns the full dataset. Only ``jax.process_index() == 0`` writes the store,
    holds its lock and shows the progress bar; the watchdog runs in every process (a stalled
    process raises, the others then wait in the next collective: end them all). The store must
    be on a file system all hosts see; which chunks are already done is decided by process 0 and
    broadcast (:func:`~jax.experimental.multihost_utils.broadcast_one_to_all`), and the processes
    synchronise after writing the metadata and at the end
    (:func:`~jax.experimental.multihost_utils.sync_global_devices`). All of this is guarded by
    ``jax.process_count() > 1``.
"""

from __future__ import annotations

import dis
import enum
import functools
import hashlib
import inspect
import json
import math
import os
import queue
import re
import socket
import sys
import tempfile
import threading
import time
import types
import uuid
import warnings
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ._checks import check_finite

__all__ = [
    "sweep",
    "open_store",
    "STORE_FORMAT",
    "DEFAULT_WATCHDOG_S",
    "SweepStalledError",
    "SweepStoreLockedError",
]

#: Version tag written to ``meta.json``; a store with another tag is refused. Version 2 added the
#: per-chunk identity (``__identity__``, ``__chunk__``), ``fn.closure_sha256`` and
#: ``identity_sha256``.
STORE_FORMAT = "maglev_jax.sweep/2"

#: Seconds :func:`sweep` waits for one chunk before raising :class:`SweepStalledError`, unless
#: ``watchdog_s`` or ``$MAGLEV_SWEEP_WATCHDOG_S`` says otherwise.
DEFAULT_WATCHDOG_S = 600.0

_WATCHDOG_ENV = "MAGLEV_SWEEP_WATCHDOG_S"
_META = "meta.json"
_LOCK = ".lock"
_TAKEOVER = ".lock.takeover"
_TMP_PREFIX = ".tmp-"
_CHUNK_IDENTITY = "__identity__"
_CHUNK_INDEX = "__chunk__"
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
# errors


class SweepStalledError(TimeoutError):
    r"""A chunk of :func:`sweep` did not finish within ``watchdog_s`` seconds [s].

    Raised by the watchdog (module docstring, "Watchdog"; Source: the jaxlib CPU thread-pool
    deadlock it guards against, docs/known-issues.md). Every chunk finished before it is saved in
    the store and the store's lock is released, so rerunning the same sweep resumes. The stuck XLA
    computation cannot be cancelled: the process should exit (the waiting worker thread is a
    daemon). No physical units besides the times, which are in seconds.

    Attributes:
        chunk: 0-based index of the chunk that stalled [-].
        n_chunks: number of chunks of the sweep [-].
        elapsed_s: time waited for the chunk [s].
        watchdog_s: the limit that was exceeded [s].
        store: the store path, or None without a store.
        chunks_saved: chunks of the store finished, before and in this call [-].
    """

    def __init__(
        self,
        message,
        *,
        chunk=None,
        n_chunks=None,
        elapsed_s=None,
        watchdog_s=None,
        store=None,
        chunks_saved=None,
    ):
        super().__init__(message)
        self.chunk = chunk
        self.n_chunks = n_chunks
        self.elapsed_s = elapsed_s
        self.watchdog_s = watchdog_s
        self.store = store
        self.chunks_saved = chunks_saved


class SweepStoreLockedError(RuntimeError):
    r"""Another writer holds the sweep store's lock ``PATH/.lock``; no physical units.

    Raised by :func:`sweep` at once (it does not wait) when another process or thread is writing
    the same store (module docstring, "Store"; Source: the ``O_CREAT | O_EXCL`` lock-file
    idiom, POSIX ``open(2)``). ``holder`` is the lock's JSON content (``host``, ``pid``,
    ``since``, ...), or ``{}`` if unreadable. Wait for the other writer, or use another store
    path; if no process uses the store any more (a crash on another host, say), delete
    ``PATH/.lock`` and rerun. A lock left by a dead process on this host is taken over
    automatically, with a :class:`RuntimeWarning`.
    """

    def __init__(self, message, *, store=None, holder=None):
        super().__init__(message)
        self.store = store
        self.holder = holder if holder is not None else {}


# --------------------------------------------------------------------------------------------
# watchdog argument


class _DefaultWatchdog:
    """The default of ``watchdog_s``: ``$MAGLEV_SWEEP_WATCHDOG_S`` if set, else 600 s."""

    def __repr__(self) -> str:
        return f"{DEFAULT_WATCHDOG_S:g} (or ${_WATCHDOG_ENV})"


_WATCHDOG_DEFAULT: Any = _DefaultWatchdog()


def _check_watchdog(value: Any, name: str = "watchdog_s") -> float | None:
    if value is None:
        return None
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:
        raise ValueError(
            f"{name} must be a positive, finite number of seconds or None (no watchdog); "
            f"got {value!r}"
        )
    return float(value)


def _resolve_watchdog(value: Any) -> float | None:
    """The watchdog in seconds (None = off): the argument, else the environment, else 600 s."""
    if value is not _WATCHDOG_DEFAULT:
        return _check_watchdog(value)
    env = os.environ.get(_WATCHDOG_ENV, "").strip()
    if not env:
        return DEFAULT_WATCHDOG_S
    if env.lower() in ("none", "off"):
        return None
    try:
        seconds = float(env)
    except ValueError:
        seconds = env  # reported below
    return _check_watchdog(seconds, f"${_WATCHDOG_ENV} (seconds, or 'off')")


# --------------------------------------------------------------------------------------------
# identity


def _fn_target(fn: Callable) -> Any:
    target = fn
    while isinstance(target, functools.partial):
        target = target.func
    return target


def _fn_identity(fn: Callable) -> dict[str, Any]:
    target = _fn_target(fn)
    module = getattr(target, "__module__", None) or type(target).__module__
    qualname = getattr(target, "__qualname__", None) or type(target).__qualname__
    source = _source(target)
    if source is None:
        source = _source(type(target))
    digest = hashlib.sha256(source.encode()).hexdigest() if source is not None else None
    return {"module": str(module), "qualname": str(qualname), "source_sha256": digest}


def _source(obj: Any) -> str | None:
    try:
        return inspect.getsource(obj)
    except (OSError, TypeError):
        return None


_LIBRARY_TOPS = frozenset(sys.stdlib_module_names) | {"builtins", "__future__"}
_MAX_DEPTH = 8  # how deep functions held by functions are followed
_ADDRESS = re.compile(r"0x[0-9a-fA-F]+")


def _is_library(f: Any) -> bool:
    """Code of the standard library or an installed package (counted by its name only)."""
    module = getattr(f, "__module__", None) or ""
    if module.split(".")[0] in _LIBRARY_TOPS:
        return True
    code = getattr(f, "__code__", None)
    filename = getattr(code, "co_filename", "") or ""
    return code is None or "site-packages" in filename or "dist-packages" in filename


def _unwrap(f: Any) -> Any:
    try:
        return inspect.unwrap(f)
    except ValueError:  # a __wrapped__ cycle
        return f


def _name_of(v: Any) -> str:
    module = getattr(v, "__module__", None) or type(v).__module__
    qualname = getattr(v, "__qualname__", None) or getattr(v, "__name__", None)
    return f"{module}:{qualname or type(v).__qualname__}"


def _is_function_like(v: Any) -> bool:
    return callable(v) and not isinstance(v, type) and hasattr(v, "__qualname__")


def _global_names(code: types.CodeType) -> list[str]:
    """Names ``code`` (and the code nested in it) reads as globals."""
    names: set[str] = set()
    stack = [code]
    while stack:
        c = stack.pop()
        for ins in dis.get_instructions(c):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME") and isinstance(ins.argval, str):
                names.add(ins.argval)
        stack.extend(k for k in c.co_consts if isinstance(k, types.CodeType))
    return sorted(names)


class _Unhashable(Exception):
    pass


class _DependencyHash:
    """SHA-256 over the values a function depends on beyond its source (module docstring)."""

    def __init__(self, strict: bool):
        self.strict = strict  # no fingerprint: refuse what cannot be hashed
        self.h = hashlib.sha256()
        self.seen: set[int] = set()

    def feed(self, *parts: Any) -> None:
        for p in parts:
            self.h.update(p if isinstance(p, bytes) else str(p).encode())
            self.h.update(b"\0")

    def unhashable(self, v: Any, where: str) -> None:
        if self.strict:
            raise _Unhashable(f"{where} is a {type(v).__module__}.{type(v).__qualname__}")
        self.feed("unhashable", type(v).__qualname__)  # the fingerprint stands for it

    # -- values

    def value(self, v: Any, where: str, depth: int, *, attributes: bool = False) -> None:
        self.feed("@", where)
        if isinstance(v, np.ndarray | np.generic):  # before float: np.float64 is a float
            self.array(np.asarray(v), where)
        elif v is None or isinstance(v, bool | int | float | complex | str | bytes):
            self.feed(type(v).__name__, repr(v))
        elif isinstance(v, types.ModuleType):
            self.feed("module", v.__name__)
        elif isinstance(v, type):
            self.feed("class", _name_of(v))
        elif isinstance(v, enum.Enum):
            self.feed("enum", _name_of(type(v)), v.name)
        elif isinstance(v, np.dtype):
            self.feed("dtype", v.str)
        elif isinstance(v, jax.Array):
            self.jax_array(v, where)
        elif isinstance(v, functools.partial):
            self.partial(v, where, depth)
        else:
            try:
                leaves, treedef = jax.tree_util.tree_flatten(v)
            except Exception:
                leaves, treedef = None, None
            if treedef is not None and not (treedef.num_nodes == 1 and treedef.num_leaves == 1):
                self.feed("tree", _name_of(type(v)), _ADDRESS.sub("0x?", str(treedef)))
                for k, leaf in enumerate(leaves):
                    self.value(leaf, f"{where} leaf {k}", depth)
            elif _is_function_like(v):
                self.function_value(v, where, depth)
            elif attributes and isinstance(getattr(v, "__dict__", None), dict):
                self.feed("object", _name_of(type(v)))
                for k in sorted(vars(v)):
                    self.value(vars(v)[k], f"{where}.{k}", depth)
            else:
                self.unhashable(v, where)

    def array(self, a: np.ndarray, where: str) -> None:
        if a.dtype.kind == "O":
            self.unhashable(a, where)
            return
        a = np.ascontiguousarray(a)
        self.feed("array", a.dtype.str, a.shape)
        self.h.update(a.reshape(-1).view(np.uint8))

    def jax_array(self, v: jax.Array, where: str) -> None:
        try:
            if jax.dtypes.issubdtype(v.dtype, jax.dtypes.prng_key):
                self.feed("key", str(v.dtype))
                v = jax.random.key_data(v)
            a = np.asarray(v)
        except Exception:  # e.g. not fully addressable across processes
            self.unhashable(v, where)
            return
        self.array(a, where)

    # -- callables

    def partial(self, p: functools.partial, where: str, depth: int) -> None:
        self.feed("partial")
        for k, a in enumerate(p.args):
            self.value(a, f"{where} partial argument {k}", depth)
        for k in sorted(p.keywords):
            self.value(p.keywords[k], f"{where} partial keyword {k!r}", depth)
        self.value(p.func, f"{where} partial function", depth)

    def function_value(self, f: Any, where: str, depth: int) -> None:
        """A function held as a value: its name and, unless it is library code, its source,
        closure, defaults and globals."""
        f = _unwrap(f)
        self.feed("function", _name_of(f))
        if isinstance(f, types.MethodType):
            self.value(f.__self__, f"{where}.__self__", depth)
            f = f.__func__
        if not isinstance(f, types.FunctionType) or _is_library(f) or depth >= _MAX_DEPTH:
            return
        if id(f) in self.seen:
            self.feed("seen")
            return
        self.seen.add(id(f))
        source = _source(f)
        self.feed("source", hashlib.sha256(source.encode()).hexdigest() if source else "")
        self.body(f, where, depth + 1)

    def body(self, f: types.FunctionType, where: str, depth: int) -> None:
        """Closure cells, defaults and the globals the code reads."""
        cells = f.__closure__ or ()
        for name, cell in zip(f.__code__.co_freevars, cells, strict=True):
            try:
                v = cell.cell_contents
            except ValueError:  # an empty cell
                self.feed("@", f"{where} closure {name!r}", "empty")
                continue
            self.value(v, f"closure variable {name!r} of {where}", depth)
        for k, v in enumerate(f.__defaults__ or ()):
            self.value(v, f"default argument {k} of {where}", depth)
        for k, v in sorted((f.__kwdefaults__ or {}).items()):
            self.value(v, f"default of keyword {k!r} of {where}", depth)
        g = f.__globals__
        for name in _global_names(f.__code__):
            if name not in g:
                continue  # a builtin, or not defined (yet)
            v = g[name]
            label = f"global {name!r} read by {where}"
            if isinstance(v, types.ModuleType | type):
                self.feed("@", label, "name", _name_of(v))
            elif _is_function_like(v) and not isinstance(v, functools.partial):
                u = _unwrap(v)
                if isinstance(u, types.FunctionType) and u.__closure__ and not _is_library(u):
                    self.function_value(u, label, depth)  # a closure made by a factory
                else:
                    self.feed("@", label, "name", _name_of(u))
            else:
                self.value(v, label, depth)

    def root(self, fn: Callable, where: str) -> None:
        """The sweep's ``fn`` itself (its source is hashed separately)."""
        f = fn
        while isinstance(f, functools.partial):
            self.feed("partial")
            for k, a in enumerate(f.args):
                self.value(a, f"{where} partial argument {k}", 0)
            for k in sorted(f.keywords):
                self.value(f.keywords[k], f"{where} partial keyword {k!r}", 0)
            f = f.func
        f = _unwrap(f)
        if isinstance(f, types.MethodType):
            self.value(f.__self__, f"{where}.__self__", 0, attributes=True)
            f = f.__func__
        if isinstance(f, types.FunctionType):
            self.seen.add(id(f))
            self.body(f, where, 0)
        elif not _is_function_like(f):  # a callable object: its state and its __call__
            self.value(f, where, 0, attributes=True)
            call = _unwrap(type(f).__call__)
            if isinstance(call, types.FunctionType) and not _is_library(call):
                self.body(call, f"{where}.__call__", 0)

    def hexdigest(self) -> str:
        return self.h.hexdigest()


def _dependency_sha256(fn: Callable, fingerprint: str | None) -> str:
    """Hash of what ``fn`` closes over and reads (module docstring); ValueError if a value cannot
    be hashed and no ``fingerprint`` stands for it."""
    d = _DependencyHash(strict=fingerprint is None)
    try:
        d.root(fn, "fn")
    except _Unhashable as exc:
        raise ValueError(
            f"fn closure/globals: {exc}, which sweep cannot hash for the store identity; pass "
            "fingerprint= (a string that changes whenever that value does, e.g. repr of the "
            "parameters or a version tag) so that stores of different settings are told apart"
        ) from None
    return d.hexdigest()


def _axes_hash(axes: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name, v in axes.items():
        h.update(name.encode() + b"\0" + v.dtype.str.encode() + b"\0")
        h.update(str(v.shape).encode() + b"\0")
        h.update(v.tobytes())
    return h.hexdigest()


def _identity_sha256(m: dict) -> str:
    """SHA-256 over the identity fields of a meta dict (the axis values via axes_sha256)."""
    axes = m.get("axes", {})
    core = {
        "format": m.get("format"),
        "fn": m.get("fn"),
        "fingerprint": m.get("fingerprint"),
        "axes": {k: axes.get(k) for k in ("names", "dtypes", "sizes")},
        "axes_sha256": m.get("axes_sha256"),
        "chunk_size": m.get("chunk_size"),
        "n_cases": m.get("n_cases"),
        "n_chunks": m.get("n_chunks"),
    }
    text = json.dumps(core, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _identity(fn, axes, chunk_size, fingerprint, *, dependencies: bool) -> dict[str, Any]:
    n_cases = math.prod(v.size for v in axes.values())
    fn_ident = _fn_identity(fn)
    # only a store needs it (and only a store refuses what cannot be hashed)
    fn_ident["closure_sha256"] = _dependency_sha256(fn, fingerprint) if dependencies else None
    ident = {
        "format": STORE_FORMAT,
        "fn": fn_ident,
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
    ident["identity_sha256"] = _identity_sha256(ident)
    return ident


#: Identity fields compared on resume, in the order they are reported.
_IDENTITY_FIELDS = (
    ("format", lambda m: m.get("format")),
    ("fn.module", lambda m: m.get("fn", {}).get("module")),
    ("fn.qualname", lambda m: m.get("fn", {}).get("qualname")),
    ("fn.source_sha256", lambda m: m.get("fn", {}).get("source_sha256")),
    ("fn closure/globals", lambda m: m.get("fn", {}).get("closure_sha256")),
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


def _check_format(path: Path, meta: dict) -> None:
    fmt = meta.get("format")
    if fmt != STORE_FORMAT:
        raise ValueError(
            f"store {str(path)!r} has format {fmt!r}; this maglev_jax reads {STORE_FORMAT!r} "
            "only (format 1 stores carry no per-chunk identity, so their chunks cannot be "
            "verified). Use a new store path for this sweep (or delete the old store) and rerun "
            "it; stores are never mixed."
        )


def _compare_identity(path: Path, stored: dict, current: dict) -> None:
    _check_format(path, stored)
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
    if stored.get("identity_sha256") != current["identity_sha256"]:
        raise ValueError(
            f"store {str(path)!r}: meta.json's identity_sha256 does not match its fields (edited "
            "by hand?); use a new store path for this sweep"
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


def _read_chunk(file: Path, outputs: list[dict], n: int, identity: str, index: int):
    """``(arrays, None)`` for a valid chunk file, else ``(None, reason)``; ``reason`` is None for
    a missing file."""
    if not file.exists():
        return None, None
    try:
        with np.load(file, allow_pickle=False) as z:
            want_files = {o["name"] for o in outputs} | {_CHUNK_IDENTITY, _CHUNK_INDEX}
            if set(z.files) != want_files:
                raise ValueError(f"holds {sorted(z.files)}, expected {sorted(want_files)}")
            got_identity = str(z[_CHUNK_IDENTITY])
            if got_identity != identity:
                raise ValueError(
                    f"belongs to another sweep (identity {got_identity[:12]}..., this store's "
                    f"is {identity[:12]}...)"
                )
            got_index = int(z[_CHUNK_INDEX])
            if got_index != index:
                raise ValueError(f"holds chunk {got_index}, not chunk {index}")
            arrays = {}
            for o in outputs:
                a = z[o["name"]]
                want = (n, *o["shape"])
                if a.shape != want or a.dtype.str != o["dtype"]:
                    raise ValueError(
                        f"{o['name']} is {a.dtype.str}{a.shape}, expected {o['dtype']}{want}"
                    )
                arrays[o["name"]] = a
            return arrays, None
    except Exception as exc:  # truncated zip, bad CRC, wrong content: never loaded
        return None, f"{type(exc).__name__}: {exc}"


def _load_chunk(file: Path, outputs, n, identity, index) -> dict[str, np.ndarray] | None:
    """The chunk's arrays, or ``None`` (with a warning) if the file is missing or unusable."""
    arrays, reason = _read_chunk(file, outputs, n, identity, index)
    if reason is not None:
        warnings.warn(
            f"sweep store chunk {str(file)!r} is unusable ({reason}); recomputing it",
            RuntimeWarning,
            stacklevel=3,
        )
    return arrays


def _allocate(outputs: list[dict], n_cases: int) -> dict[str, np.ndarray]:
    return {o["name"]: np.empty((n_cases, *o["shape"]), o["dtype"]) for o in outputs}


def _load_finished(path, outputs, results, ident, is_writer) -> np.ndarray:
    """Fill ``results`` from the store's valid chunks; return the mask of chunks loaded.

    Process 0 decides which chunks are valid and broadcasts the mask, so every process computes
    the same remaining chunks (the collectives of a multi-process sweep must match)."""
    chunk_size, n_cases, n_chunks = ident["chunk_size"], ident["n_cases"], ident["n_chunks"]
    identity = ident["identity_sha256"]
    done = np.zeros(n_chunks, dtype=bool)
    loaded = {}
    if is_writer:
        for i in range(n_chunks):
            n = _chunk_len(i, chunk_size, n_cases)
            arrays = _load_chunk(_chunk_path(path, i), outputs, n, identity, i)
            if arrays is not None:
                done[i] = True
                loaded[i] = arrays
    done = _broadcast_from_zero(done).astype(bool)
    for i in map(int, np.flatnonzero(done)):
        arrays = loaded.pop(i, None)
        if arrays is None:  # another process: read what process 0 validated
            n = _chunk_len(i, chunk_size, n_cases)
            arrays = _load_chunk(_chunk_path(path, i), outputs, n, identity, i)
            if arrays is None:
                raise RuntimeError(f"chunk {i} of store {str(path)!r} vanished while loading")
        lo = i * chunk_size
        for k, a in arrays.items():
            results[k][lo : lo + a.shape[0]] = a
    return done


def _save_chunk(file: Path, arrays: dict[str, np.ndarray], identity: str, index: int) -> None:
    tagged = {**arrays, _CHUNK_IDENTITY: np.array(identity), _CHUNK_INDEX: np.array(index)}
    _write_atomic(file, lambda f: np.savez(f, **tagged))


def _remove_stale_temporaries(path: Path) -> None:
    for p in path.glob(f"{_TMP_PREFIX}*.tmp"):
        try:
            p.unlink()
        except OSError:
            pass


def _make_store_dir(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise ValueError(f"store must be a directory path; {str(path)!r} is a file")
    path.mkdir(parents=True, exist_ok=True)


def _check_new_store_dir(path: Path) -> None:
    """A directory without meta.json may hold only our lock and temporaries."""
    foreign = [
        p.name
        for p in path.iterdir()
        if not p.name.startswith(_TMP_PREFIX) and p.name not in (_LOCK, _TAKEOVER, _META)
    ]
    if foreign:
        raise ValueError(
            f"store {str(path)!r} is a non-empty directory without meta.json (holds "
            f"{_short(sorted(foreign)[:5])}); use a new or empty directory for a sweep store"
        )


# --------------------------------------------------------------------------------------------
# the writer's lock


def _lock_record() -> dict[str, Any]:
    now = time.time()
    return {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "since": datetime.fromtimestamp(now, UTC).isoformat(timespec="seconds"),
        "since_unix": now,
        "token": uuid.uuid4().hex,
        "program": sys.argv[0] if sys.argv and sys.argv[0] else "",
    }


def _create_exclusive(file: Path, record: dict) -> bool:
    try:
        fd = os.open(file, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    with os.fdopen(fd, "w") as f:
        json.dump(record, f)
        f.flush()
        os.fsync(f.fileno())
    return True


def _read_lock(file: Path, wait_s: float = 0.5) -> dict | None:
    """The lock's record; None if there is no lock; ``{}`` if it stays unreadable (a writer
    between creating and filling it gets ``wait_s`` to finish)."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            text = file.read_text()
        except FileNotFoundError:
            return None
        except OSError:
            text = ""
        try:
            record = json.loads(text)
            if isinstance(record, dict):
                return record
        except ValueError:
            pass
        if time.monotonic() >= deadline:
            return {}
        time.sleep(0.02)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError, OverflowError):
        return True  # exists (another user's), or cannot tell: assume alive
    return True


def _is_stale(holder: dict) -> bool:
    pid = holder.get("pid")
    return (
        holder.get("host") == socket.gethostname()
        and isinstance(pid, int)
        and not isinstance(pid, bool)
        and pid > 0
        and not _pid_alive(pid)
    )


def _take_over(path: Path, stale: dict, record: dict) -> bool:
    """Replace a stale lock by ours; False if another process got in first."""
    mutex = path / _TAKEOVER
    if not _create_exclusive(mutex, record):
        try:  # its maker died inside this tiny section: clear it for the next try
            if time.time() - mutex.stat().st_mtime > 30:
                mutex.unlink()
        except OSError:
            pass
        time.sleep(0.05)
        return False
    try:
        if _read_lock(path / _LOCK) != stale:
            return False  # released or taken over meanwhile
        (path / _LOCK).unlink()
        return _create_exclusive(path / _LOCK, record)
    finally:
        try:
            mutex.unlink()
        except OSError:
            pass


def _holder_text(holder: dict) -> str:
    if not holder:
        return "an unknown writer (the lock file is empty or unreadable)"
    since = holder.get("since", "?")
    age = ""
    if isinstance(holder.get("since_unix"), int | float):
        age = f", {time.time() - holder['since_unix']:.0f} s ago"
    program = f", program {holder['program']!r}" if holder.get("program") else ""
    return f"host {holder.get('host')!r}, pid {holder.get('pid')}, since {since}{age}{program}"


def _acquire_lock(path: Path) -> dict:
    """Create ``path/.lock`` for this writer (taking over a dead local writer's); return ours."""
    file = path / _LOCK
    record = _lock_record()
    for _ in range(50):
        if _create_exclusive(file, record):
            return record
        holder = _read_lock(file)
        if holder is None:
            continue  # released meanwhile: try again
        if holder and _is_stale(holder):
            if _take_over(path, holder, record):
                warnings.warn(
                    f"sweep store {str(path)!r}: took over the stale lock of a writer that no "
                    f"longer runs ({_holder_text(holder)}; no such process on this host)",
                    RuntimeWarning,
                    stacklevel=3,
                )
                return record
            continue
        raise SweepStoreLockedError(
            f"store {str(path)!r} is being written by another sweep: {_holder_text(holder)}. "
            "Only one writer per store: wait for it to finish, or use another store path. If "
            f"no such process runs any more (e.g. it crashed on another host), delete "
            f"{str(file)!r} after making sure of that, then rerun; a lock left by a dead "
            "process on this host is taken over automatically.",
            store=os.fspath(path),
            holder=holder,
        )
    raise SweepStoreLockedError(
        f"store {str(path)!r}: could not take its lock {str(file)!r} (it keeps changing hands); "
        "is another sweep starting on it?",
        store=os.fspath(path),
        holder=_read_lock(file) or {},
    )


def _release_lock(path: Path, record: dict) -> None:
    file = path / _LOCK
    holder = _read_lock(file, wait_s=0.0)
    if holder and holder.get("token") == record["token"]:
        try:
            file.unlink()
        except FileNotFoundError:
            pass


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
            if k.startswith("__") and k.endswith("__"):
                raise ValueError(
                    f"fn's output {k!r}: names of the form __name__ are reserved for the store's "
                    "own records; rename the output"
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
        "fn_closure_sha256": ident["fn"].get("closure_sha256") or "",
        "fingerprint": ident["fingerprint"] if ident["fingerprint"] is not None else "",
    }


_RESERVED_ATTRS = frozenset(
    "axis_names axis_sizes n_cases chunk_size batch_size n_chunks n_devices n_processes fn "
    "fn_source_sha256 fn_closure_sha256 fingerprint store wall_time_s compile_time_s "
    "cases_per_s chunks_loaded chunks_computed jax_version backend watchdog_s".split()
)


class _Job:
    __slots__ = ("job_input", "started", "done", "started_at", "result", "error")

    def __init__(self, job_input: Any):
        self.job_input = job_input
        self.started = threading.Event()
        self.done = threading.Event()
        self.started_at = 0.0
        self.result: Any = None
        self.error: BaseException | None = None


class _ChunkWorker:
    """Computes chunks one after another in a daemon thread, so that the caller can stop waiting
    for one that hangs (the watchdog); a wedged XLA call cannot be cancelled, only abandoned."""

    def __init__(self, compute: Callable[[Any], Any]):
        self._compute = compute
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._closed = threading.Event()
        self._thread = threading.Thread(
            target=self._run, name="maglev_jax.sweep chunk worker", daemon=True
        )
        self._thread.start()

    def submit(self, job_input: Any) -> _Job:
        job = _Job(job_input)
        self._queue.put(job)
        return job

    def _run(self) -> None:
        while True:
            job = self._queue.get()
            if job is None or self._closed.is_set():
                return
            job.started_at = time.monotonic()
            job.started.set()
            try:
                job.result = self._compute(job.job_input)
                job.job_input = None  # free the inputs
            except BaseException as exc:  # handed to the waiting thread
                job.error = exc
            job.done.set()

    def close(self) -> None:
        """Stop after the current job (a stuck one keeps its daemon thread; nothing is saved)."""
        self._closed.set()
        self._queue.put(None)


def _wait(job: _Job, watchdog_s: float | None) -> float | None:
    """Wait for ``job``; None when it finished, else the seconds waited when the watchdog fired."""
    if watchdog_s is None:
        job.done.wait()
        return None
    t0 = time.monotonic()
    limit = min(watchdog_s, threading.TIMEOUT_MAX)
    if not job.started.wait(limit):  # the worker is still busy with an earlier job
        return time.monotonic() - t0
    remaining = job.started_at + limit - time.monotonic()
    if job.done.wait(max(remaining, 0.0)):
        return None
    return time.monotonic() - job.started_at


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
    watchdog_s: float | None = _WATCHDOG_DEFAULT,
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
            The call holds the store's lock ``store/.lock`` while it runs.
        progress: show a tqdm progress bar over cases.
        units: dict name -> unit string (e.g. ``{"speed": "m/s", "carbody_acc_rms": "m/s^2"}``)
            for axes and outputs, stored as ``attrs["units"]``.
        attrs: extra JSON-serialisable dataset attributes (e.g. the design parameters).
        fingerprint: string identifying what the store identity cannot see by itself (objects
            ``fn`` closes over that cannot be hashed, values read through modules, versions of
            the code it calls); part of the store identity. Values ``fn`` closes over or reads as
            globals are hashed anyway where they can be (module docstring, "Store").
        on_chunk: ``on_chunk(i, n_chunks)`` called after chunk ``i`` is computed and saved.
        watchdog_s: the most seconds [s] to wait for one chunk's computation (dispatch and
            device-to-host transfer; compilation excluded) before raising
            :class:`SweepStalledError`; ``None`` waits forever. Default 600 s, or the
            environment variable ``MAGLEV_SWEEP_WATCHDOG_S`` (seconds, or ``off``) when the
            argument is not given (module docstring, "Watchdog").

    Returns:
        ``xarray.Dataset`` with dims ``(*axes, f"{output}_dim{i}"...)``; attrs as documented in
        the module docstring.

    Raises:
        TypeError / ValueError naming the argument for bad input; ValueError naming the
        differing field for a store that holds another sweep (``'fn closure/globals'`` for other
        closure or global values), and for a closure value that cannot be hashed without
        ``fingerprint=``; :class:`SweepStoreLockedError` while another writer holds the store;
        :class:`SweepStalledError` when a chunk takes longer than ``watchdog_s``.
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
    watchdog = _resolve_watchdog(watchdog_s)

    path = None
    if store is not None:
        if not isinstance(store, str | os.PathLike):
            raise TypeError(f"store must be a directory path or None; got {type(store).__name__}")
        path = Path(store)

    # identity, with the closure/globals hash only for a store: once per call, not per chunk
    ident = _identity(fn, axes, chunk_size, fingerprint, dependencies=path is not None)
    is_writer = jax.process_index() == 0

    lock = None
    if path is not None and is_writer:
        _make_store_dir(path)
        lock = _acquire_lock(path)
    try:
        return _sweep_locked(
            fn,
            axes,
            ident,
            path,
            is_writer,
            progress=progress,
            units=units,
            user_attrs=user_attrs,
            on_chunk=on_chunk,
            watchdog=watchdog,
            t_start=t_start,
        )
    finally:
        if lock is not None:
            _release_lock(path, lock)


def _sweep_locked(
    fn, axes, ident, path, is_writer, *, progress, units, user_attrs, on_chunk, watchdog, t_start
):
    """The body of :func:`sweep`, run while this writer holds the store's lock."""
    names = tuple(axes)
    sizes = tuple(v.size for v in axes.values())
    chunk_size, n_cases, n_chunks = ident["chunk_size"], ident["n_cases"], ident["n_chunks"]
    identity = ident["identity_sha256"]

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
            _check_new_store_dir(path)
        if is_writer:
            _remove_stale_temporaries(path)
        if outputs is not None:
            _check_units_names(units, names, [o["name"] for o in outputs])
            results = _allocate(outputs, n_cases)
            done = _load_finished(path, outputs, results, ident, is_writer)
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

    def inputs(i: int) -> tuple[int, list]:
        """Chunk ``i``'s input arrays, made in the calling thread so that its JAX config (e.g. a
        ``jax.enable_x64`` context, which is thread-local) applies."""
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
        return n, args

    def compute(job_input: tuple[int, list]) -> dict[str, np.ndarray]:
        """Run a chunk and bring it to the host (in the worker thread, under the watchdog)."""
        n, args = job_input
        host = _to_host(compiled(*args))  # blocks until the chunk is ready
        return {o["name"]: np.asarray(host[o["name"]][:n]) for o in outputs}

    n_saved = n_loaded

    def finish(i: int, arrays: dict[str, np.ndarray]) -> None:
        nonlocal n_saved
        lo = i * chunk_size
        n = _chunk_len(i, chunk_size, n_cases)
        for k, a in arrays.items():
            results[k][lo : lo + n] = a
        if path is not None and is_writer:
            _save_chunk(_chunk_path(path, i), arrays, identity, i)
        n_saved += 1
        bar.set_postfix_str(f"chunk {i + 1}/{n_chunks}", refresh=False)
        bar.update(n)
        if on_chunk is not None:
            on_chunk(i, n_chunks)

    def stalled(i: int, waited: float) -> SweepStalledError:
        where = (
            f"the {n_saved} finished chunks are saved in store {os.fspath(path)!r} and a rerun "
            "of the same sweep resumes from them"
            if path is not None
            else "no store was given, so nothing is saved (pass store=PATH to keep finished "
            "chunks across runs)"
        )
        return SweepStalledError(
            f"sweep stalled: chunk {i} (0-based) of {n_chunks} has not finished after "
            f"{waited:.1f} s (watchdog_s={watchdog:g}); {where}. The stuck XLA computation "
            "cannot be cancelled: end this process (the waiting thread is a daemon; if the "
            "interpreter hangs at exit, kill it) and rerun. If a chunk legitimately takes this "
            f"long, raise watchdog_s (or ${_WATCHDOG_ENV}) or lower chunk_size. A chunk that "
            "sits at 0 % CPU is the jaxlib CPU LAPACK thread-pool deadlock: rerun with the "
            "environment variable PJRT_NPROC=1 (docs/known-issues.md; 'Watchdog' in the "
            "maglev_jax.sweep module docstring).",
            chunk=i,
            n_chunks=n_chunks,
            elapsed_s=waited,
            watchdog_s=watchdog,
            store=os.fspath(path) if path is not None else None,
            chunks_saved=n_saved,
        )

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
        if todo:
            # The worker computes chunk i+1 while this thread saves and reports chunk i.
            worker = _ChunkWorker(compute)
            try:
                job = worker.submit(inputs(todo[0]))
                for k, i in enumerate(todo):
                    waited = _wait(job, watchdog)
                    if waited is not None:
                        raise stalled(i, waited)
                    if job.error is not None:
                        raise job.error
                    arrays = job.result
                    if k + 1 < len(todo):
                        job = worker.submit(inputs(todo[k + 1]))
                    finish(i, arrays)
            finally:
                worker.close()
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
        "watchdog_s": watchdog if watchdog is not None else 0.0,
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
        ValueError if ``store`` is not a sweep store, has another format, or is incomplete or
        inconsistent (naming the missing or unusable chunks -- truncated, other shapes, another
        sweep's identity or another chunk's index; rerun :func:`sweep` with the same arguments
        to finish or repair it).

    Takes no lock: every file is replaced atomically, so a reader sees only whole chunks, and a
    store still being written is refused as incomplete. The store itself has no physical units:
    each variable's unit is in the dataset's ``units`` attrs. The store is numpy ``.npz`` chunks
    plus ``meta.json``, not zarr (README design notes).
    """
    if not isinstance(store, str | os.PathLike):
        raise TypeError(f"store must be a directory path; got {type(store).__name__}")
    path = Path(store)
    meta = _read_meta(path) if path.is_dir() else None
    if meta is None:
        raise ValueError(f"store {str(path)!r} is not a sweep store (no meta.json)")
    _check_format(path, meta)
    if _identity_sha256(meta) != meta.get("identity_sha256"):
        raise ValueError(
            f"store {str(path)!r}: meta.json's identity_sha256 does not match its fields (edited "
            "by hand?); rerun the sweep into a new store path"
        )
    ax = meta["axes"]
    axes = {
        n: np.asarray(v, dtype=np.dtype(dt))
        for n, v, dt in zip(ax["names"], ax["values"], ax["dtypes"], strict=True)
    }
    if _axes_hash(axes) != meta["axes_sha256"]:
        raise ValueError(f"store {str(path)!r}: axis values do not match axes_sha256 in meta.json")
    chunk_size, n_cases, n_chunks = meta["chunk_size"], meta["n_cases"], meta["n_chunks"]
    writing = ""
    holder = _read_lock(path / _LOCK, wait_s=0.0)
    if holder is not None:
        writing = f" (a sweep is writing it now, or was: {_holder_text(holder)})"
    outputs = meta.get("outputs")
    if outputs is None:
        raise ValueError(
            f"store {str(path)!r} is incomplete: no chunk was finished (missing chunks 0-"
            f"{n_chunks - 1}){writing}; rerun sweep with the same arguments to finish it"
        )
    results = _allocate(outputs, n_cases)
    bad: list[tuple[int, str]] = []
    for i in range(n_chunks):
        file = _chunk_path(path, i)
        arrays, reason = _read_chunk(
            file, outputs, _chunk_len(i, chunk_size, n_cases), meta["identity_sha256"], i
        )
        if arrays is None:
            if reason is not None:
                warnings.warn(
                    f"sweep store chunk {str(file)!r} is unusable ({reason})",
                    RuntimeWarning,
                    stacklevel=2,
                )
            bad.append((i, reason or "missing"))
            continue
        lo = i * chunk_size
        for k, a in arrays.items():
            results[k][lo : lo + a.shape[0]] = a
    if bad:
        shown = ", ".join(str(i) for i, _ in bad[:20]) + (", ..." if len(bad) > 20 else "")
        why = "; ".join(f"chunk {i}: {r}" for i, r in bad[:5]) + ("; ..." if len(bad) > 5 else "")
        raise ValueError(
            f"store {str(path)!r} is incomplete or inconsistent: {len(bad)} of {n_chunks} chunks "
            f"missing or unusable (chunks {shown}: {why}){writing}; rerun sweep with the same "
            "arguments to finish it (unusable chunks are recomputed)"
        )
    attrs = {
        **_identity_attrs(meta, axes),
        "store": os.fspath(path),
        "chunks_loaded": n_chunks,
        "chunks_computed": 0,
        **meta.get("attrs", {}),
    }
    return _dataset(axes, outputs, results, meta.get("units", {}), attrs)
