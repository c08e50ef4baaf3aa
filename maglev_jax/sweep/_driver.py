r"""The driver :func:`sweep`: check the arguments, take the store's lock, load finished chunks,
compile once, compute the rest chunk by chunk under the watchdog, and build the dataset."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ._args import (
    _RESERVED_ATTRS,
    _check_attrs,
    _check_axes,
    _check_chunk_size,
    _check_fn,
    _check_units,
    _check_units_names,
)
from ._devices import _case_mesh, _sync, _to_host
from ._grid import (
    _batched,
    _check_output_dims,
    _chunk_inputs,
    _chunk_len,
    _dataset,
    _device_dtypes,
    _device_values,
    _identity_attrs,
    _output_list,
)
from ._identity import _compare_identity, _compare_outputs, _identity
from ._lock import _acquire_lock, _release_lock
from ._progress import _advance, _progress_bar
from ._store import (
    _allocate,
    _check_new_store_dir,
    _load_finished,
    _make_store_dir,
    _read_meta,
    _remove_stale_temporaries,
    _save_chunk,
    _write_meta,
)
from ._watchdog import _WATCHDOG_DEFAULT, _resolve_watchdog, _run_pipelined, _stalled_error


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
    """The body of :func:`sweep`, run while this writer holds the store's lock: resume from the
    store, compile once if anything is left, record the metadata, compute the chunks left."""
    names = tuple(axes)
    n_cases, n_chunks = ident["n_cases"], ident["n_chunks"]
    stored, outputs, results, done = _resume(path, ident, units, names, is_writer)
    n_loaded = int(done.sum())

    mesh, in_sharding = _case_mesh()
    n_devices = mesh.size
    batch = -(-min(ident["chunk_size"], n_cases) // n_devices) * n_devices
    compiled, compile_time = None, 0.0
    if n_loaded < n_chunks:  # compile once, only if something is left to compute
        compiled, compile_time, current = _compile(fn, axes, batch, in_sharding)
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

    todo = [int(i) for i in np.flatnonzero(~done)]
    loaded_cases = sum(
        _chunk_len(int(i), ident["chunk_size"], n_cases) for i in np.flatnonzero(done)
    )
    device_values = _device_values(axes)
    t_loop = time.perf_counter()
    with _progress_bar(n_cases, loaded_cases, enabled=progress and is_writer) as bar:
        sink = _ChunkSink(ident, results, path, is_writer, bar, on_chunk, n_saved=n_loaded)
        _run_pipelined(
            todo,
            inputs=functools.partial(_chunk_inputs, device_values, ident, batch, in_sharding),
            compute=functools.partial(_compute_chunk, compiled, outputs),
            finish=sink.finish,
            watchdog_s=watchdog,
            stalled=lambda i, waited: _stalled_error(
                i, n_chunks, waited, watchdog, path, sink.n_saved
            ),
        )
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


def _resume(path, ident, units, names, is_writer):
    """Refuse a foreign store and load the chunks it has already finished.

    Returns ``(stored meta or None, outputs or None, results or None, mask of loaded chunks)``;
    outputs and results are None until ``fn`` has traced once (no store, or no meta.json yet)."""
    stored = None
    outputs: list[dict] | None = None
    results: dict[str, np.ndarray] | None = None
    done = np.zeros(ident["n_chunks"], dtype=bool)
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
            results = _allocate(outputs, ident["n_cases"])
            done = _load_finished(path, outputs, results, ident, is_writer)
    return stored, outputs, results, done


def _compile(fn, axes, batch, in_sharding):
    """``jax.jit(jax.vmap(fn))`` lowered and compiled for a batch of ``batch`` cases; returns
    ``(compiled, compile time [s], outputs [{name, shape, dtype}])``."""
    out_spec: dict[str, Any] = {}
    jitted = jax.jit(
        _batched(fn, tuple(axes), out_spec), in_shardings=in_sharding, out_shardings=in_sharding
    )
    t0 = time.perf_counter()
    lowered = jitted.lower(*(jax.ShapeDtypeStruct((batch,), dt) for dt in _device_dtypes(axes)))
    compiled = lowered.compile()
    compile_time = time.perf_counter() - t0
    return compiled, compile_time, _output_list(compiled.out_info, out_spec["order"])


def _compute_chunk(compiled, outputs, job_input: tuple[int, list]) -> dict[str, np.ndarray]:
    """Run a chunk and bring it to the host (in the worker thread, under the watchdog)."""
    n, args = job_input
    host = _to_host(compiled(*args))  # blocks until the chunk is ready
    return {o["name"]: np.asarray(host[o["name"]][:n]) for o in outputs}


class _ChunkSink:
    """Takes each computed chunk: into the results, into the store (writer only), onto the
    progress bar, then ``on_chunk``; counts the chunks saved for the watchdog's message."""

    def __init__(self, ident, results, path, is_writer, bar, on_chunk, *, n_saved: int):
        self.chunk_size, self.n_cases = ident["chunk_size"], ident["n_cases"]
        self.n_chunks, self.identity = ident["n_chunks"], ident["identity_sha256"]
        self.results, self.path, self.is_writer = results, path, is_writer
        self.bar, self.on_chunk, self.n_saved = bar, on_chunk, n_saved

    def finish(self, i: int, arrays: dict[str, np.ndarray]) -> None:
        lo = i * self.chunk_size
        n = _chunk_len(i, self.chunk_size, self.n_cases)
        for k, a in arrays.items():
            self.results[k][lo : lo + n] = a
        if self.path is not None and self.is_writer:
            _save_chunk(self.path, i, arrays, self.identity)
        self.n_saved += 1
        _advance(self.bar, i, self.n_chunks, n)
        if self.on_chunk is not None:
            self.on_chunk(i, self.n_chunks)
