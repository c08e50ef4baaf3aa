r"""Devices and processes: the one-axis ``"cases"`` mesh that shards a chunk's batch over this
process's devices (``jax.local_devices()``), which chunks each process computes, and the few
multi-process collectives a sweep needs (all guarded by ``jax.process_count() > 1``; tested with
two ``jax.distributed`` processes on one host, tests/test_sweep_distributed.py)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import numpy as np

_MESH_AXIS = "cases"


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


def _allgather(x: np.ndarray) -> np.ndarray:
    """``x`` of every process, stacked along a new first axis (process order)."""
    if not _multiprocess():
        return np.asarray(x)[None]
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.process_allgather(x, tiled=False))


def _on_zero(step: str, fn: Callable[[], Any]) -> Any:
    """Run ``fn`` on process 0 only; if it raises, every process raises (process 0 its own
    error, the others a RuntimeError pointing to it), so that no process waits in a collective
    for one that has given up. Returns ``fn()`` on process 0, None elsewhere."""
    if not _multiprocess():
        return fn()
    result, error = None, None
    if jax.process_index() == 0:
        try:
            result = fn()
        except BaseException as exc:
            error = exc
    failed = _broadcast_from_zero(np.array([error is not None], np.int32))
    if error is not None:
        raise error
    if failed[0]:
        raise RuntimeError(
            f"sweep: process 0 failed while {step}; its error message says why (this is process "
            f"{jax.process_index()} of {jax.process_count()})"
        )
    return result


def _agree_all_ok(error: BaseException | None) -> None:
    """Every process reports whether its chunks succeeded; one that failed re-raises, the others
    raise a RuntimeError naming it (the final collective of a multi-process sweep)."""
    if not _multiprocess():
        if error is not None:
            raise error
        return
    failed = _allgather(np.array([error is not None], np.int32))[:, 0]
    if error is not None:
        raise error
    if failed.any():
        bad = [int(p) for p in np.flatnonzero(failed)]
        raise RuntimeError(
            f"sweep: process(es) {bad} of {jax.process_count()} failed while computing their "
            "chunks; their error messages say why. Every chunk finished by any process is in the "
            "store; rerun all processes to resume."
        )


def _my_chunks(todo: list[int]) -> list[int]:
    """The chunks this process computes: every ``process_count()``-th of ``todo``, starting at
    its ``process_index()`` (``todo`` is the same list on every process)."""
    return todo[jax.process_index() :: jax.process_count()]


def _case_mesh():
    devices = jax.local_devices()
    axis_type = getattr(jax.sharding, "AxisType", None)
    if axis_type is not None:
        # Auto: the user's fn is ordinary single-case code; let the compiler propagate shardings.
        mesh = jax.make_mesh((len(devices),), (_MESH_AXIS,), (axis_type.Auto,), devices=devices)
    else:  # older JAX
        mesh = jax.sharding.Mesh(np.asarray(devices), (_MESH_AXIS,))
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec(_MESH_AXIS))
    return mesh, sharding


def _to_host(tree: Any) -> Any:
    return jax.tree_util.tree_map(np.asarray, tree)
