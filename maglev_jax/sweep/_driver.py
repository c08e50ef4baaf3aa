r"""The driver :func:`sweep`: check the arguments, take the store's lock, find the finished
chunks, compile once, compute this process's share of the rest chunk by chunk under the watchdog,
and return the dataset (lazy over the store, or in memory)."""

from __future__ import annotations

import functools
import os
import time
import warnings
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
from ._devices import (
    _agree_all_ok,
    _allgather,
    _broadcast_from_zero,
    _case_mesh,
    _multiprocess,
    _my_chunks,
    _on_zero,
    _to_host,
)
from ._grid import (
    _batched,
    _check_output_dims,
    _chunk_inputs,
    _chunk_len,
    _chunk_shape,
    _chunk_slices,
    _dataset,
    _device_dtypes,
    _device_values,
    _identity_attrs,
    _output_list,
)
from ._identity import _compare_identity, _compare_outputs, _identity
from ._lock import _acquire_lock, _release_lock
from ._progress import _advance, _progress_bar
from ._reader import _lazy_dataset
from ._store import (
    STORE_FORMAT,
    _check_arrays,
    _check_new_store_dir,
    _chunk_name,
    _ChunkWriter,
    _make_store_dir,
    _read_meta,
    _remove_stale_temporaries,
    _scan_chunks,
    _store_dir_ready,
    _write_structure,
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
        chunk_size: the most cases per chunk (>= 1); a chunk is a block of the grid (module
            docstring), and the compiled batch is the block's case count rounded up to a
            multiple of ``len(jax.local_devices())``. Pick it so a chunk's outputs and
            intermediates fit in device memory; bigger chunks amortise dispatch and file writes.
        store: directory of a persistent, resumable zarr store (module docstring, "Store"), or
            None. The call holds the store's lock ``store/.lock`` while it runs. With a store
            the returned dataset is lazy over it; without one it is in memory.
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
        :class:`SweepStalledError` when a chunk takes longer than ``watchdog_s``; on the other
        processes of a multi-process sweep, RuntimeError naming the process that failed.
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

    lock = None
    if path is not None:  # one writer per store: process 0 holds the lock for all processes

        def take_lock():
            _make_store_dir(path)
            return _acquire_lock(path)

        lock = _on_zero("taking the store's lock", take_lock)
    try:
        return _sweep_locked(
            fn,
            axes,
            ident,
            path,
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
    fn, axes, ident, path, *, progress, units, user_attrs, on_chunk, watchdog, t_start
):
    """The body of :func:`sweep`, run while process 0 holds the store's lock: resume from the
    store, compile once if anything is left, record the metadata, compute this process's share of
    the chunks left, and return the dataset (lazy over the store, or in memory without one)."""
    names = tuple(axes)
    n_cases, n_chunks = ident["n_cases"], ident["n_chunks"]
    is_writer = jax.process_index() == 0
    stored, done = None, np.zeros(n_chunks, dtype=bool)
    if path is not None:
        found = _on_zero("checking the store", lambda: _resume(path, ident, units, names))
        if found is not None:
            stored, done = found
        done = _broadcast_from_zero(done.astype(np.int32)).astype(bool)
        if not is_writer:  # process 0 has checked it; the others need its outputs
            stored = _read_meta(path)
    n_loaded = int(done.sum())
    todo = [int(i) for i in np.flatnonzero(~done)]

    mesh, in_sharding = _case_mesh()
    block_cases = _chunk_len(ident, 0)  # the first block is a whole one
    batch = -(-block_cases // mesh.size) * mesh.size
    compiled, compile_time = None, 0.0
    outputs = stored["outputs"] if stored is not None else None
    if todo:  # compile once, only if something is left to compute
        compiled, compile_time, outputs = _compile(fn, axes, batch, in_sharding)
        _check_output_dims(outputs, names)
        _check_units_names(units, names, [o["name"] for o in outputs])
    assert outputs is not None
    meta = {**ident, "outputs": outputs, "units": units, "attrs": user_attrs}
    if path is not None:

        def write_structure():
            if stored is not None:
                _compare_outputs(path, stored["outputs"], outputs)
            if meta != stored:  # created once fn has traced; units and attrs refreshed
                _write_structure(path, meta, stored)

        _on_zero("writing the store's metadata", write_structure)
        if not is_writer:
            _store_dir_ready(path)

    mine = _my_chunks(todo)
    multi = _multiprocess()
    loaded_cases = sum(_chunk_len(ident, i) for i in np.flatnonzero(done))
    results = _allocate(axes, outputs) if path is None and not multi else None
    local = {} if path is None and multi else None  # a process's own chunks, gathered later
    writer = _ChunkWriter(path, meta) if path is not None and mine else None
    bar_total = sum(_chunk_len(ident, i) for i in mine) if multi else n_cases
    desc = f"sweep (process 0 of {jax.process_count()})" if multi else "sweep"
    t_loop = time.perf_counter()
    error = None
    with _progress_bar(
        bar_total, 0 if multi else loaded_cases, enabled=progress and is_writer, desc=desc
    ) as bar:
        sink = _ChunkSink(
            ident,
            outputs,
            writer=writer,
            results=results,
            local=local,
            bar=bar,
            on_chunk=on_chunk,
            n_saved=n_loaded,
        )
        try:
            _run_pipelined(
                mine,
                inputs=functools.partial(
                    _chunk_inputs, _device_values(axes), ident, batch, in_sharding
                ),
                compute=functools.partial(_compute_chunk, compiled, outputs),
                finish=sink.finish,
                watchdog_s=watchdog,
                stalled=lambda i, waited: _stalled_error(
                    i, n_chunks, waited, watchdog, path, sink.n_saved
                ),
            )
        except BaseException as exc:
            error = exc
    _agree_all_ok(error)  # every process has written its chunks (the last collective)
    if multi and path is None:
        results = _gather_results(ident, axes, outputs, todo, local)
    loop_time = time.perf_counter() - t_loop

    computed_cases = n_cases - loaded_cases
    run_attrs = {
        **_identity_attrs(ident),
        "batch_size": batch,
        "n_devices": jax.device_count(),
        "n_local_devices": mesh.size,
        "n_processes": jax.process_count(),
        "store": os.fspath(path) if path is not None else "",
        "store_format": STORE_FORMAT if path is not None else "",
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
    if path is not None:
        ds = _lazy_dataset(path, meta, axes)
        ds.attrs = run_attrs
        return ds
    return _dataset(axes, outputs, results, units, run_attrs)


def _resume(path, ident, units, names):
    """Process 0: refuse a foreign store and find the chunks it has already finished.

    Returns ``(stored meta or None, mask of finished chunks)``. Every finished chunk's data is
    read back and checked against its record; an unusable chunk is recomputed with a
    RuntimeWarning."""
    stored = _read_meta(path) if path.is_dir() else None
    done = np.zeros(ident["n_chunks"], dtype=bool)
    if stored is None:
        _check_new_store_dir(path)
    else:
        _compare_identity(path, stored, ident)
    _remove_stale_temporaries(path)
    if stored is not None:
        _check_arrays(path, stored)
        _check_units_names(units, names, [o["name"] for o in stored["outputs"]])
        for i, reason in enumerate(_scan_chunks(path, stored, verify_data=True)):
            if reason is None:
                done[i] = True
            elif reason != "missing":
                warnings.warn(
                    f"sweep store {_chunk_name(path, i)} is unusable ({reason}); recomputing it",
                    RuntimeWarning,
                    stacklevel=5,
                )
    return stored, done


def _allocate(axes, outputs) -> dict[str, np.ndarray]:
    sizes = tuple(v.size for v in axes.values())
    return {o["name"]: np.empty(sizes + tuple(o["shape"]), o["dtype"]) for o in outputs}


def _gather_results(ident, axes, outputs, todo, local):
    """A multi-process sweep without a store: every process's chunks to every process (the
    whole result in memory, on each process)."""
    n_proc = jax.process_count()
    n_max = -(-len(todo) // n_proc)
    cap = _chunk_len(ident, 0)
    results = _allocate(axes, outputs)
    for o in outputs:
        k, shape = o["name"], tuple(o["shape"])
        packed = np.zeros((n_max, cap, *shape), o["dtype"])
        for j, i in enumerate(_my_chunks(todo)):
            a = local[i][k]
            packed[j, : a.shape[0]] = a
        gathered = _allgather(packed)
        for p in range(n_proc):
            for j, i in enumerate(todo[p::n_proc]):
                n = _chunk_len(ident, i)
                block = gathered[p, j, :n].reshape(_chunk_shape(ident, i) + shape)
                results[k][_chunk_slices(ident, i)] = block
    return results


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
    """Takes each computed chunk: into the store (``writer``), into the in-memory grid
    (``results``), or, on a process of a multi-process sweep without a store, into ``local``
    (chunk index -> flat arrays, gathered at the end); then onto the progress bar and to
    ``on_chunk``. Counts the chunks saved for the watchdog's message."""

    def __init__(self, ident, outputs, *, writer, results, local, bar, on_chunk, n_saved):
        self.ident, self.outputs = ident, outputs
        self.writer, self.results, self.local = writer, results, local
        self.bar, self.on_chunk, self.n_saved = bar, on_chunk, n_saved

    def finish(self, i: int, arrays: dict[str, np.ndarray]) -> None:
        if self.local is not None:
            self.local[i] = arrays
        else:
            shape = _chunk_shape(self.ident, i)
            blocks = {
                o["name"]: arrays[o["name"]].reshape(shape + tuple(o["shape"]))
                for o in self.outputs
            }
            if self.writer is not None:
                self.writer.write(i, blocks)
            else:
                slices = _chunk_slices(self.ident, i)
                for k, a in blocks.items():
                    self.results[k][slices] = a
        self.n_saved += 1
        _advance(self.bar, i, self.ident["n_chunks"], _chunk_len(self.ident, i))
        if self.on_chunk is not None:
            self.on_chunk(i, self.ident["n_chunks"])
