"""Looking inside a sweep store (a zarr v3 group) from the tests, with zarr itself rather than
the code under test: which chunks carry a record, where a chunk's files are, the stored identity.
"""

import json
import warnings
from pathlib import Path

import numpy as np
import zarr

META_KEY = "maglev_jax.sweep"


def records(store) -> np.ndarray:
    """The per-chunk records, ``(n_chunks, 72)`` uint8 (all zero: never written)."""
    return np.asarray(zarr.open_group(store, mode="r")["_sweep"]["records"][...])


def finished(store) -> list[int]:
    """The chunks whose record has been written."""
    return [int(i) for i in np.flatnonzero(records(store).any(axis=1))]


def record_file(store, i: int) -> Path:
    return Path(store) / "_sweep" / "records" / "c" / str(i) / "0"


def data_file(store, output: str, i: int) -> Path:
    """The file of chunk ``i`` (row-major over the grid of blocks) of ``output``."""
    a = zarr.open_group(store, mode="r")[output]
    n_axes = len(meta(store)["axes"]["names"])
    grid = [-(-s // c) for s, c in zip(a.shape[:n_axes], a.chunks[:n_axes], strict=True)]
    index = [*np.unravel_index(i, grid), *([0] * (a.ndim - n_axes))]
    return Path(store) / output / "c" / "/".join(str(int(k)) for k in index)


def meta(store) -> dict:
    return json.loads((Path(store) / "_sweep" / "zarr.json").read_text())["attributes"][META_KEY]


def set_meta(store, m: dict) -> None:
    """Edit the stored identity by hand (as a user might), and refresh the consolidated copy."""
    group = zarr.open_group(store, mode="r+")
    group["_sweep"].attrs.put({META_KEY: m})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # consolidated metadata is not in the v3 spec (yet)
        zarr.consolidate_metadata(store)


def snapshot(store) -> dict[str, bytes]:
    """Every file of the store, by relative path."""
    root = Path(store)
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}
