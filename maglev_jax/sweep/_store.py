r"""The sweep store on disk: a zarr (v3) group, one array per output chunked as the sweep's chunks,
the axes as coordinate arrays, and ``_sweep/`` with the identity and one record per finished
chunk (``maglev_jax.sweep`` module docstring, "Store").

This module is the seam between the sweep driver and the file format: the driver and
:func:`~maglev_jax.sweep.open_store` use only :data:`STORE_FORMAT`, :func:`_check_format`,
:func:`_make_store_dir`, :func:`_check_new_store_dir`, :func:`_remove_stale_temporaries`,
:func:`_read_meta`, :func:`_write_structure`, :func:`_scan_chunks`, :class:`_ChunkWriter` and
:func:`_chunk_reason` (zarr paths stay in here); the identity, the lock and the driver do not
depend on the format.

A chunk is finished when its record -- the sweep's identity digest, the chunk's index and a
SHA-256 of the chunk's data, written *after* the data -- is present and matches. Every zarr chunk
carries a CRC-32C (zarr's ``crc32c`` codec), so a truncated or corrupted file fails to decode
instead of returning numbers; zarr's local store writes each file to a temporary name and renames
it into place."""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ._args import _short
from ._grid import _chunk_slices
from ._lock import _LOCK, _TAKEOVER

#: Version tag in the store's ``_sweep`` group; a store with another tag is refused. Version 3:
#: a zarr group (version 2 was one ``.npz`` per chunk, version 1 had no per-chunk identity).
STORE_FORMAT = "maglev_jax.sweep/3"

_META_KEY = "maglev_jax.sweep"  # attrs key of the _sweep group holding the identity
_SWEEP_GROUP = "_sweep"
_RECORDS = "records"
_RECORD_BYTES = 72  # identity digest (32) | chunk index, uint64 little-endian (8) | data digest
_OLD_META = "meta.json"  # format 1/2 stores
_ZARR_JSON = "zarr.json"
_PARTIAL = ".partial"  # zarr's temporary files


def _zarr():
    import zarr

    return zarr


def _codecs():
    from zarr.codecs import Crc32cCodec, ZstdCodec

    return [ZstdCodec(level=1), Crc32cCodec()]


class _Quiet:
    def __enter__(self):
        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        warnings.filterwarnings("ignore", message=".*not recognized as a component of a Zarr")
        return self

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


def _check_format(path: Path, meta: dict) -> None:
    fmt = meta.get("format")
    if fmt != STORE_FORMAT:
        raise ValueError(
            f"store {str(path)!r} has format {fmt!r}; this maglev_jax reads {STORE_FORMAT!r} "
            "(zarr) only. Use a new store path for this sweep (or delete the old store) and "
            "rerun it; stores are never mixed or converted."
        )


def _read_meta(path: Path) -> dict | None:
    """The stored identity (plus outputs, units, attrs), or None for a directory that holds no
    store yet. A format 1/2 store's ``meta.json`` is returned as it is, for
    :func:`_check_format` to refuse."""
    if not (path / _ZARR_JSON).exists():
        old = path / _OLD_META
        if old.exists():
            try:
                meta = json.loads(old.read_text())
            except (OSError, ValueError) as exc:
                raise ValueError(f"store {str(path)!r}: meta.json is unreadable ({exc})") from exc
            return meta if isinstance(meta, dict) else {"format": None}
        return None
    try:
        with _Quiet():
            group = _zarr().open_group(path, mode="r")
            meta = dict(group[_SWEEP_GROUP].attrs).get(_META_KEY)
    except Exception as exc:
        raise ValueError(
            f"store {str(path)!r} is a zarr store but not a readable sweep store ({exc}); use a "
            "new store path"
        ) from exc
    if not isinstance(meta, dict):
        raise ValueError(f"store {str(path)!r}: its _sweep group holds no sweep identity")
    return meta


def _root_attrs(meta: dict) -> dict[str, Any]:
    """What ``xarray.open_zarr`` shows as the dataset's attrs."""
    from ._grid import _identity_attrs

    return {**_identity_attrs(meta), "store_format": STORE_FORMAT, **meta.get("attrs", {})}


def _fill(dtype: np.dtype):
    if dtype.kind in "fc":
        return np.nan
    if dtype.kind == "b":
        return False
    return 0


def _write_structure(path: Path, meta: dict, stored: dict | None) -> None:
    """Create the store's arrays (``stored`` None) or refresh its presentation fields (units,
    attrs), then consolidate the metadata. Writer only, under the lock."""
    zarr = _zarr()
    ax = meta["axes"]
    units = meta.get("units", {})
    with _Quiet():
        if stored is None:
            root = zarr.open_group(path, mode="a", attributes=_root_attrs(meta))
            for name, values, dtype in zip(ax["names"], ax["values"], ax["dtypes"], strict=True):
                v = np.asarray(values, dtype=np.dtype(dtype))
                a = root.create_array(
                    name,
                    shape=v.shape,
                    chunks=v.shape,
                    dtype=v.dtype,
                    fill_value=_fill(v.dtype),
                    compressors=_codecs(),
                    dimension_names=[name],
                    attributes={"units": units[name]} if name in units else {},
                )
                a[...] = v
            sizes = tuple(ax["sizes"])
            for o in meta["outputs"]:
                dtype = np.dtype(o["dtype"])
                extra = tuple(o["shape"])
                root.create_array(
                    o["name"],
                    shape=sizes + extra,
                    chunks=tuple(meta["block"]) + extra,
                    dtype=dtype,
                    fill_value=_fill(dtype),
                    compressors=_codecs(),
                    dimension_names=[
                        *ax["names"],
                        *(f"{o['name']}_dim{i}" for i in range(len(extra))),
                    ],
                    attributes={"units": units[o["name"]]} if o["name"] in units else {},
                )
            sweep_group = root.create_group(_SWEEP_GROUP, attributes={_META_KEY: meta})
            sweep_group.create_array(
                _RECORDS,
                shape=(meta["n_chunks"], _RECORD_BYTES),
                chunks=(1, _RECORD_BYTES),
                dtype=np.uint8,
                fill_value=0,
                compressors=_codecs(),
            )
        else:
            root = zarr.open_group(path, mode="r+")
            root.attrs.put(_root_attrs(meta))
            root[_SWEEP_GROUP].attrs.put({_META_KEY: meta})
            for name in [*ax["names"], *(o["name"] for o in meta["outputs"])]:
                root[name].attrs.put({"units": units[name]} if name in units else {})
        zarr.consolidate_metadata(path)


def _check_arrays(path: Path, meta: dict) -> None:
    """Refuse a store whose arrays do not match its stored outputs (shape, dtype, chunks)."""
    sizes, block = tuple(meta["axes"]["sizes"]), tuple(meta["block"])
    with _Quiet():
        root = _zarr().open_group(path, mode="r")
        for o in meta["outputs"]:
            want = (sizes + tuple(o["shape"]), np.dtype(o["dtype"]), block + tuple(o["shape"]))
            try:
                a = root[o["name"]]
                got = (tuple(a.shape), np.dtype(a.dtype), tuple(a.chunks))
            except Exception as exc:
                got = f"unreadable ({type(exc).__name__})"
            if got != want:
                raise ValueError(
                    f"store {str(path)!r} is inconsistent: output {o['name']!r} is stored as "
                    f"{got} (shape, dtype, chunks) but its metadata says {want} (edited by "
                    "hand?); use a new store path for this sweep"
                )


def _digest(outputs: list[dict], arrays: dict[str, np.ndarray]) -> bytes:
    h = hashlib.sha256()
    for o in outputs:
        a = np.ascontiguousarray(arrays[o["name"]])
        h.update(f"{o['name']}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.reshape(-1).view(np.uint8))
    return h.digest()


def _record(meta: dict, i: int, data_digest: bytes) -> np.ndarray:
    return np.frombuffer(
        bytes.fromhex(meta["identity_sha256"]) + int(i).to_bytes(8, "little") + data_digest,
        dtype=np.uint8,
    )


class _ChunkWriter:
    """Writes finished chunks into an existing store: the data blocks, then the chunk's record.
    Every process of a multi-process sweep has one and writes the chunks it computed."""

    def __init__(self, path: Path, meta: dict):
        with _Quiet():
            root = _zarr().open_group(path, mode="r+")
            self.arrays = {o["name"]: root[o["name"]] for o in meta["outputs"]}
            self.records = root[_SWEEP_GROUP][_RECORDS]
        self.meta = meta

    def write(self, i: int, arrays: dict[str, np.ndarray]) -> None:
        """``arrays``: chunk ``i``'s outputs shaped ``(*block of chunk i, *output shape)``."""
        slices = _chunk_slices(self.meta, i)
        for name, a in arrays.items():
            self.arrays[name][slices] = a
        self.records[i] = _record(self.meta, i, _digest(self.meta["outputs"], arrays))


def _read_records(path: Path) -> np.ndarray:
    with _Quiet():
        records = _zarr().open_group(path, mode="r")[_SWEEP_GROUP][_RECORDS]
        try:
            return np.asarray(records[...])
        except Exception:  # a damaged record file: read them one by one
            out = np.zeros(records.shape, np.uint8)
            for i in range(records.shape[0]):
                try:
                    out[i] = records[i]
                except Exception:
                    out[i] = 0xFF  # unreadable: reported as such below
            return out


def _chunk_reason(meta: dict, i: int, record: np.ndarray) -> str | None:
    """Why chunk ``i``'s record does not mark it finished ("missing" if it was never written),
    or None if it does."""
    if not record.any():
        return "missing"
    if (record == 0xFF).all():
        return "its record is unreadable"
    identity = bytes(record[:32]).hex()
    if identity != meta["identity_sha256"]:
        return (
            f"belongs to another sweep (identity {identity[:12]}..., this store's is "
            f"{meta['identity_sha256'][:12]}...)"
        )
    index = int.from_bytes(bytes(record[32:40]), "little")
    if index != i:
        return f"its record holds chunk {index}, not chunk {i}"
    return None


def _data_reason(root, meta: dict, i: int, record: np.ndarray) -> str | None:
    """Why chunk ``i``'s data does not match its record (unreadable, or other bytes), or None."""
    slices = _chunk_slices(meta, i)
    try:
        arrays = {o["name"]: np.asarray(root[o["name"]][slices]) for o in meta["outputs"]}
    except Exception as exc:  # e.g. a truncated file: its CRC-32C fails
        return f"its data is unreadable ({type(exc).__name__}: {_short(str(exc))})"
    if _digest(meta["outputs"], arrays) != bytes(record[40:]):
        return "its data does not match its record (a file replaced by hand?)"
    return None


def _scan_chunks(path: Path, meta: dict, *, verify_data: bool) -> list[str | None]:
    """Per chunk, None when it is finished, else why not ("missing" or a reason to warn about).
    With ``verify_data`` every finished chunk's data is read back and checked against its
    record's digest, one chunk at a time (memory does not grow with the store)."""
    records = _read_records(path)
    reasons = [_chunk_reason(meta, i, records[i]) for i in range(meta["n_chunks"])]
    if verify_data:
        with _Quiet():
            root = _zarr().open_group(path, mode="r")
            for i, r in enumerate(reasons):
                if r is None:
                    reasons[i] = _data_reason(root, meta, i, records[i])
    return reasons


def _chunk_name(path: Path, i: int) -> str:
    return f"chunk {i} of store {str(path)!r}"


def _remove_stale_temporaries(path: Path) -> None:
    """Zarr's temporary files left by a killed writer (writer only, under the lock)."""
    for p in path.rglob(f"*{_PARTIAL}"):
        try:
            p.unlink()
        except OSError:
            pass


def _make_store_dir(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise ValueError(f"store must be a directory path; {str(path)!r} is a file")
    path.mkdir(parents=True, exist_ok=True)


def _check_new_store_dir(path: Path) -> None:
    """A directory without a store may hold only our lock."""
    foreign = [
        p.name
        for p in path.iterdir()
        if p.name not in (_LOCK, _TAKEOVER) and not p.name.endswith(_PARTIAL)
    ]
    if foreign:
        raise ValueError(
            f"store {str(path)!r} is a non-empty directory that holds no sweep store (holds "
            f"{_short(sorted(foreign)[:5])}); use a new or empty directory for a sweep store"
        )


def _store_dir_ready(path: Path) -> None:
    """Raise unless ``path`` holds a store's arrays (for processes other than the writer)."""
    if not (path / _ZARR_JSON).exists():
        raise RuntimeError(
            f"store {os.fspath(path)!r} is not visible from process {jax.process_index()}; a "
            "multi-process sweep needs a file system every process sees"
        )
