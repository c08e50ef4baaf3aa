r"""The reader :func:`open_store`: rebuild the dataset of a complete store, checking every chunk's
identity and index (takes no lock)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ._grid import _dataset, _identity_attrs
from ._identity import _axes_hash, _identity_sha256
from ._lock import _LOCK, _holder_text, _read_lock
from ._store import _check_format, _read_all_chunks, _read_meta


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
    plus ``meta.json``, not zarr (docs/design-notes.md).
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
    n_chunks = meta["n_chunks"]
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
    results, bad = _read_all_chunks(path, meta, outputs)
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
