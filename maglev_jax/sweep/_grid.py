r"""The grid of cases: the per-case function batched with ``vmap`` and checked at trace time, the
chunks (rectangular blocks of the grid, row-major within and between them), their input columns
(padded to the compiled batch), and the result ``xarray.Dataset``."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np


def _block_shape(sizes: tuple[int, ...], chunk_size: int) -> tuple[int, ...]:
    """The chunk's block of the grid: the last axes whole while their product fits in
    ``chunk_size``, then a run of the next axis, 1 along the axes before it (at most
    ``chunk_size`` cases)."""
    block = [1] * len(sizes)
    inner = 1
    for j in reversed(range(len(sizes))):
        if inner * sizes[j] <= chunk_size:
            block[j] = sizes[j]
            inner *= sizes[j]
        else:
            block[j] = max(1, chunk_size // inner)
            break
    return tuple(block)


def _block_grid(sizes, block) -> tuple[int, ...]:
    return tuple(-(-s // b) for s, b in zip(sizes, block, strict=True))


def _chunk_slices(ident: dict, i: int) -> tuple[slice, ...]:
    """Chunk ``i``'s block as slices of the grid (edge blocks are cut at the grid's end)."""
    sizes, block = ident["axes"]["sizes"], ident["block"]
    index = np.unravel_index(i, _block_grid(sizes, block))
    return tuple(
        slice(int(k) * b, min((int(k) + 1) * b, s))
        for k, b, s in zip(index, block, sizes, strict=True)
    )


def _chunk_shape(ident: dict, i: int) -> tuple[int, ...]:
    return tuple(s.stop - s.start for s in _chunk_slices(ident, i))


def _chunk_len(ident: dict, i: int) -> int:
    return math.prod(_chunk_shape(ident, i))


def _device_dtypes(axes: dict[str, np.ndarray]) -> list[np.dtype]:
    """The dtypes the axes have on the device (float64 -> float32 unless x64 is on)."""
    return [jax.dtypes.canonicalize_dtype(v.dtype) for v in axes.values()]


def _device_values(axes: dict[str, np.ndarray]) -> list[np.ndarray]:
    return [v.astype(dt) for v, dt in zip(axes.values(), _device_dtypes(axes), strict=True)]


def _chunk_inputs(device_values, ident, batch, in_sharding, i: int) -> tuple[int, list]:
    """Chunk ``i``'s case count and input arrays (one column per axis, ``batch`` long; the cases
    of the block row-major, padded by repeating the last), made in the calling thread so that its
    JAX config (e.g. a ``jax.enable_x64`` context, which is thread-local) applies."""
    slices = _chunk_slices(ident, i)
    shape = tuple(s.stop - s.start for s in slices)
    n = math.prod(shape)
    flat = np.minimum(np.arange(batch), n - 1)  # pad by repeating the chunk's last case
    local = np.unravel_index(flat, shape)
    columns = [
        vals[s.start + idx] for vals, s, idx in zip(device_values, slices, local, strict=True)
    ]
    args = [
        jax.make_array_from_callback((batch,), in_sharding, lambda s, c=c: c[s]) for c in columns
    ]
    return n, args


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
            if (k.startswith("__") and k.endswith("__")) or k == "_sweep":
                raise ValueError(
                    f"fn's output {k!r}: '_sweep' and names of the form __name__ are reserved for "
                    "the store's own records; rename the output"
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

    names = tuple(axes)
    coords = {n: ((n,), v, {"units": units[n]} if n in units else {}) for n, v in axes.items()}
    data_vars = {}
    for o in outputs:
        k = o["name"]
        dims = names + tuple(f"{k}_dim{i}" for i in range(len(o["shape"])))
        var_attrs = {"units": units[k]} if k in units else {}
        data_vars[k] = (dims, results[k], var_attrs)
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def _identity_attrs(ident: dict) -> dict[str, Any]:
    return {
        "axis_names": list(ident["axes"]["names"]),
        "axis_sizes": [int(n) for n in ident["axes"]["sizes"]],
        "n_cases": ident["n_cases"],
        "chunk_size": ident["chunk_size"],
        "n_chunks": ident["n_chunks"],
        "chunk_block": list(ident["block"]),
        "fn": f"{ident['fn']['module']}:{ident['fn']['qualname']}",
        "fn_source_sha256": ident["fn"]["source_sha256"] or "",
        "fn_closure_sha256": ident["fn"].get("closure_sha256") or "",
        "fingerprint": ident["fingerprint"] if ident["fingerprint"] is not None else "",
    }
