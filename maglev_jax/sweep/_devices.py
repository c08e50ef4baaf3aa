r"""Devices and processes: the one-axis ``"cases"`` mesh that shards a chunk's batch over
``jax.devices()``, and the multi-process collectives (guarded by ``jax.process_count() > 1``;
untested here: only single-process runs are tested)."""

from __future__ import annotations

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


def _to_host(tree: Any) -> Any:
    if _multiprocess():
        from jax.experimental import multihost_utils

        return multihost_utils.process_allgather(tree, tiled=True)
    return jax.tree_util.tree_map(np.asarray, tree)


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
