r"""The sweep store on disk: ``meta.json`` plus one ``chunk_{i:06d}.npz`` per finished chunk, every
file written atomically (``maglev_jax.sweep`` module docstring, "Store").

This module is the seam between the sweep driver and the file format: the driver and
:func:`~maglev_jax.sweep.open_store` use only :data:`STORE_FORMAT`, :func:`_check_format`,
:func:`_make_store_dir`, :func:`_check_new_store_dir`, :func:`_remove_stale_temporaries`,
:func:`_read_meta`, :func:`_write_meta`, :func:`_allocate`, :func:`_load_finished`,
:func:`_save_chunk` and :func:`_read_all_chunks` (chunk file names stay in here). Another
format (e.g. zarr) replaces these and bumps :data:`STORE_FORMAT`; the identity, the lock and
the driver stay."""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._args import _short
from ._devices import _broadcast_from_zero
from ._grid import _chunk_len
from ._lock import _LOCK, _TAKEOVER

#: Version tag written to ``meta.json``; a store with another tag is refused. Version 2 added the
#: per-chunk identity (``__identity__``, ``__chunk__``), ``fn.closure_sha256`` and
#: ``identity_sha256``.
STORE_FORMAT = "maglev_jax.sweep/2"


_META = "meta.json"


_TMP_PREFIX = ".tmp-"


_CHUNK_IDENTITY = "__identity__"


_CHUNK_INDEX = "__chunk__"


def _check_format(path: Path, meta: dict) -> None:
    fmt = meta.get("format")
    if fmt != STORE_FORMAT:
        raise ValueError(
            f"store {str(path)!r} has format {fmt!r}; this maglev_jax reads {STORE_FORMAT!r} "
            "only (format 1 stores carry no per-chunk identity, so their chunks cannot be "
            "verified). Use a new store path for this sweep (or delete the old store) and rerun "
            "it; stores are never mixed."
        )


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


def _save_chunk(path: Path, index: int, arrays: dict[str, np.ndarray], identity: str) -> None:
    """Write chunk ``index`` of the store at ``path``, tagged with the sweep's identity."""
    tagged = {**arrays, _CHUNK_IDENTITY: np.array(identity), _CHUNK_INDEX: np.array(index)}
    _write_atomic(_chunk_path(path, index), lambda f: np.savez(f, **tagged))


def _read_all_chunks(path: Path, meta: dict, outputs: list[dict]):
    """Every chunk of a store, for :func:`~maglev_jax.sweep.open_store`: ``(results, bad)`` with
    ``bad`` the ``(index, reason)`` of each missing or unusable chunk (each unusable one also
    warned about, at the caller of ``open_store``)."""
    chunk_size, n_cases, n_chunks = meta["chunk_size"], meta["n_cases"], meta["n_chunks"]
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
                    stacklevel=3,
                )
            bad.append((i, reason or "missing"))
            continue
        lo = i * chunk_size
        for k, a in arrays.items():
            results[k][lo : lo + a.shape[0]] = a
    return results, bad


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
