r"""The reader :func:`open_store`: open the dataset of a complete store lazily, checking every
chunk's record (identity and index; with ``verify=True`` its data too); takes no lock."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ._grid import _identity_attrs
from ._identity import _axes_hash, _identity_sha256
from ._lock import _LOCK, _holder_text, _read_lock
from ._store import STORE_FORMAT, _check_arrays, _check_format, _Quiet, _read_meta, _scan_chunks


def _lazy_dataset(path: Path, meta: dict, axes: dict[str, np.ndarray]):
    """The store's dataset, opened lazily by ``xarray.open_zarr`` (nothing of the outputs is
    read until it is used); variables in the sweep's order."""
    import xarray as xr

    with _Quiet():
        ds = xr.open_zarr(path, consolidated=True, chunks=None)
    ds = ds[[o["name"] for o in meta["outputs"]]]
    for name, values in axes.items():
        if ds[name].dtype != values.dtype:  # xarray keeps the stored dtype; be explicit
            ds = ds.assign_coords({name: (name, values, ds[name].attrs)})
    return ds


def open_store(store: str | os.PathLike, *, verify: bool = False):
    r"""Open the ``xarray.Dataset`` of a complete sweep store written by :func:`sweep`, lazily.

    Args:
        store: the store directory (a zarr group, ``maglev_jax.sweep`` module docstring,
            "Store").
        verify: also read every chunk back and check it against its record's digest, one chunk
            at a time (memory does not grow with the store; time does). Without it only the
            per-chunk records are read, and each zarr chunk's CRC-32C is checked when it is
            first read.

    Returns:
        The dataset :func:`sweep` returned, opened with ``xarray.open_zarr`` (``chunks=None``:
        lazily indexed arrays, read on access; ``xarray.open_zarr(store, chunks={})`` gives dask
        arrays where dask is installed), with the identity attrs, ``units`` and the caller's
        ``attrs`` (timing attrs are not stored; ``chunks_loaded`` is the number of chunks,
        ``chunks_computed`` 0).

    Raises:
        ValueError if ``store`` is not a sweep store, has another format, or is incomplete or
        inconsistent (naming the missing or unusable chunks -- a record of another sweep or
        another chunk, unreadable data, data that does not match its record; rerun
        :func:`sweep` with the same arguments to finish or repair it).

    Takes no lock: a chunk counts only once its record is written after its data, so a store
    still being written is refused as incomplete. The store itself has no physical units: each
    variable's unit is in its ``units`` attr.
    """
    if not isinstance(store, str | os.PathLike):
        raise TypeError(f"store must be a directory path; got {type(store).__name__}")
    if not isinstance(verify, bool | np.bool_):
        raise TypeError(f"verify must be True or False; got {verify!r}")
    path = Path(store)
    meta = _read_meta(path) if path.is_dir() else None
    if meta is None:
        raise ValueError(f"store {str(path)!r} is not a sweep store (no zarr.json)")
    _check_format(path, meta)
    if _identity_sha256(meta) != meta.get("identity_sha256"):
        raise ValueError(
            f"store {str(path)!r}: the stored identity_sha256 does not match its fields (edited "
            "by hand?); rerun the sweep into a new store path"
        )
    ax = meta["axes"]
    axes = {
        n: np.asarray(v, dtype=np.dtype(dt))
        for n, v, dt in zip(ax["names"], ax["values"], ax["dtypes"], strict=True)
    }
    if _axes_hash(axes) != meta["axes_sha256"]:
        raise ValueError(f"store {str(path)!r}: axis values do not match axes_sha256")
    n_chunks = meta["n_chunks"]
    _check_arrays(path, meta)
    bad = [(i, r) for i, r in enumerate(_scan_chunks(path, meta, verify_data=verify)) if r]
    if bad:
        writing = ""
        holder = _read_lock(path / _LOCK, wait_s=0.0)
        if holder is not None:
            writing = f" (a sweep is writing it now, or was: {_holder_text(holder)})"
        shown = ", ".join(str(i) for i, _ in bad[:20]) + (", ..." if len(bad) > 20 else "")
        why = "; ".join(f"chunk {i}: {r}" for i, r in bad[:5]) + ("; ..." if len(bad) > 5 else "")
        raise ValueError(
            f"store {str(path)!r} is incomplete or inconsistent: {len(bad)} of {n_chunks} chunks "
            f"missing or unusable (chunks {shown}: {why}){writing}; rerun sweep with the same "
            "arguments to finish it (unusable chunks are recomputed)"
        )
    ds = _lazy_dataset(path, meta, axes)
    ds.attrs = {
        **_identity_attrs(meta),
        "store": os.fspath(path),
        "store_format": STORE_FORMAT,
        "chunks_loaded": n_chunks,
        "chunks_computed": 0,
        **meta.get("attrs", {}),
    }
    return ds
