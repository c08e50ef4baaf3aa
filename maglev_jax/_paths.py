r"""Dotted paths into nested parameter pytrees (``"suspension.k2"``, ``"params.drive.speed"``).

One small piece shared by :func:`maglev_jax.tune.minimize` (``free={"suspension.k2": ...}``) and
:func:`maglev_jax.lti.linearize` (``inputs=("drive.speed",)``): a path is a string of
components joined by ``"."``; a component is a field (attribute) of an ``equinox.Module`` or
``NamedTuple``, a key of a ``dict``, or a decimal index into a ``tuple``/``list``. No units: a
path addresses whatever leaf is stored there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import equinox as eqx

__all__ = ["split_path", "get_path", "set_paths", "check_path", "fields_of"]


def split_path(path: str) -> tuple[str, ...]:
    """``"a.b.c"`` → ``("a", "b", "c")``; a ``TypeError``/``ValueError`` for a malformed path."""
    if not isinstance(path, str):
        raise TypeError(f"a parameter path must be a str like 'suspension.k2'; got {path!r}")
    parts = tuple(path.split("."))
    if not path or any(not p for p in parts):
        raise ValueError(f"parameter path {path!r} is malformed: components joined by '.'")
    return parts


def fields_of(node: Any) -> tuple[str, ...]:
    """The names a path may take next below ``node`` (fields, keys or indices)."""
    if isinstance(node, Mapping):
        return tuple(str(k) for k in node)
    if hasattr(node, "_fields"):  # NamedTuple
        return tuple(node._fields)
    if isinstance(node, (tuple, list)):
        return tuple(str(i) for i in range(len(node)))
    if isinstance(node, eqx.Module):
        import dataclasses

        return tuple(f.name for f in dataclasses.fields(node))
    return ()


def _step(node: Any, part: str, path: str) -> Any:
    if isinstance(node, Mapping):
        if part in node:
            return node[part]
    elif hasattr(node, "_fields") and part in node._fields:
        return getattr(node, part)
    elif isinstance(node, (tuple, list)) and not hasattr(node, "_fields"):
        if part.isdigit() and int(part) < len(node):
            return node[int(part)]
    elif isinstance(node, eqx.Module) and part in fields_of(node):
        return getattr(node, part)
    have = ", ".join(fields_of(node)) or "none (a leaf)"
    raise ValueError(
        f"parameter path {path!r}: {type(node).__name__} has no field {part!r} (it has: {have})"
    )


def get_path(tree: Any, path: str) -> Any:
    """The value stored at ``path`` in ``tree`` (``ValueError`` naming the missing component)."""
    node = tree
    for part in split_path(path):
        node = _step(node, part, path)
    return node


def check_path(tree: Any, path: str) -> None:
    """Raise the ``ValueError`` of :func:`get_path` when ``path`` does not exist in ``tree``."""
    get_path(tree, path)


def set_paths(tree: Any, values: Mapping[str, Any]) -> Any:
    """A copy of ``tree`` with each ``path`` of ``values`` replaced (``equinox.tree_at``; the
    rest of the tree, static fields included, is shared). Validation in ``__check_init__`` of
    the Modules on the way is not rerun (it is not when ``tree_at`` replaces leaves)."""
    paths = list(values)
    if not paths:
        return tree
    for p in paths:
        check_path(tree, p)
    return eqx.tree_at(
        lambda t: tuple(get_path(t, p) for p in paths),
        tree,
        tuple(values[p] for p in paths),
        is_leaf=lambda x: x is None,
    )
