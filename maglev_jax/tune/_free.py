r"""The free fields of :func:`maglev_jax.tune.minimize`: dotted paths into ``params0`` (or a
``where=`` selector turned into paths), their validated replacement, and the probes that refuse
bounds the parameter classes would refuse (package docstring: "Free fields" and "Bounds the
parameter class refuses"). No physical units: each value is in its field's unit.

Validated replacement of nested fields: ``eqx.tree_at`` swaps leaves without calling any
constructor, so the checks of the Modules on the way would be skipped. :func:`replace_paths`
instead rebuilds the path from the innermost container outwards — a
:class:`~maglev_jax._params.ParamModule` through its ``.replace`` (converters and every
``__check_init__`` run, concrete values are checked, traced ones pass), any other
``equinox.Module`` with ``eqx.tree_at``, a dict/tuple/list/NamedTuple by copying — and hands each
rebuilt child to its parent's rebuild, exactly as a user would with
``p.replace(suspension=p.suspension.replace(k2=...))``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import numpy as np

from .._params import ParamModule
from .._paths import fields_of, get_path, split_path
from ._transforms import Transform, make_transform

__all__ = [
    "class_name",
    "paths_from_where",
    "check_params0",
    "check_free",
    "check_bounds_admissible",
    "replace_paths",
    "has_validation",
]

_FAR = 1e6  # an open side is probed at x0 -/+ _FAR * max(|x0|, 1)
_MAX_CORNER_FIELDS = 8  # up to this many free fields, every corner of the box is probed


def class_name(obj: Any) -> str:
    return f"{type(obj).__module__}.{type(obj).__qualname__}"


# --------------------------------------------------------------------------------------------
# paths
# --------------------------------------------------------------------------------------------


def _is_static(node: Any, part: str) -> bool:
    if not isinstance(node, eqx.Module):
        return False
    return any(f.name == part and f.metadata.get("static", False) for f in dataclasses.fields(node))


def _resolve(params0: Any, path: str) -> Any:
    """The value at ``path``; a ``ValueError`` naming the path, the failing component, the
    level and its fields, or a static component on the way."""
    parts = split_path(path)
    node = params0
    for i, part in enumerate(parts):
        at = ".".join(parts[:i])
        # top level: "free: 'k9' is not a field of ..."; nested: the path, then the component
        head = f"free: {path!r}: {part!r}" if at else f"free: {part!r}"
        where = f" (at {at!r})" if at else ""
        try:
            child = get_path(node, part)
        except ValueError:
            have = ", ".join(fields_of(node)) or "none (a leaf)"
            raise ValueError(
                f"{head} is not a field of {type(node).__name__}{where}; fields: {have}"
            ) from None
        if _is_static(node, part):
            raise ValueError(
                f"{head} is a static field of {type(node).__name__}{where} (structure, not a "
                "differentiable value) and cannot be tuned"
            )
        node = child
    return node


def _keypath_to_dotted(keypath) -> str:
    parts = []
    for k in keypath:
        if isinstance(k, jax.tree_util.GetAttrKey):
            parts.append(k.name)
        elif isinstance(k, jax.tree_util.DictKey):
            parts.append(str(k.key))
        elif isinstance(k, jax.tree_util.SequenceKey):
            parts.append(str(k.idx))
        else:  # FlattenedIndexKey and custom nodes: no dotted name
            where = jax.tree_util.keystr(keypath)
            raise ValueError(f"where: the leaf at {where} has no dotted path")
    return ".".join(parts)


class _Marker:
    __slots__ = ("path",)

    def __init__(self, path: str):
        self.path = path


def paths_from_where(where: Callable, params0: Any) -> tuple[str, ...]:
    """The dotted paths of the leaves a selector ``where(params) -> leaf | tuple of leaves``
    picks (as in ``equinox.tree_at``): ``where`` is called once on a copy of ``params0`` whose
    leaves are markers that carry their own paths (no constructor runs), in its order."""
    if not callable(where):
        raise TypeError(
            f"where must be a callable params -> leaf or tuple of leaves; got {where!r}"
        )
    leaves, treedef = jax.tree_util.tree_flatten_with_path(params0)
    marked = jax.tree_util.tree_unflatten(
        treedef, [_Marker(_keypath_to_dotted(kp)) for kp, _ in leaves]
    )
    try:
        picked = where(marked)
    except Exception as e:  # noqa: BLE001 - any failure of the selector is reported the same way
        raise ValueError(
            f"where: the selector failed on params0's structure ({type(e).__name__}: {e}); it "
            "must only pick fields, e.g. lambda p: (p.suspension.k2, p.c2)"
        ) from e
    picked = picked if isinstance(picked, tuple | list) else (picked,)
    paths = []
    for i, m in enumerate(picked):
        if not isinstance(m, _Marker):
            raise ValueError(
                f"where: entry {i} of the selection is not an array field of params0 (got "
                f"{type(m).__name__}: a static field, a sub-Module, None or a computed value); "
                "select scalar float fields, e.g. lambda p: (p.suspension.k2, p.c2)"
            )
        paths.append(m.path)
    if not paths:
        raise ValueError("where: the selector picked no fields")
    if len(set(paths)) != len(paths):
        raise ValueError(f"where: a field is selected twice: {paths}")
    return tuple(paths)


# --------------------------------------------------------------------------------------------
# validated replacement
# --------------------------------------------------------------------------------------------


def _rebuild(node: Any, changes: Mapping[str, Any]) -> Any:
    if isinstance(node, ParamModule):  # through the constructor: validated when concrete
        return node.replace(**changes)
    if isinstance(node, eqx.Module):  # a plain equinox Module: no validated replace to call
        names = tuple(changes)
        return eqx.tree_at(
            lambda q: tuple(getattr(q, n) for n in names),
            node,
            tuple(changes[n] for n in names),
            is_leaf=lambda x: x is None,
        )
    if isinstance(node, Mapping):
        out = dict(node)
        for k in node:
            if str(k) in changes:
                out[k] = changes[str(k)]
        return out if type(node) is dict else type(node)(out)  # an OrderedDict stays one
    if hasattr(node, "_fields"):  # NamedTuple
        return node._replace(**changes)
    if isinstance(node, tuple | list):
        items = list(node)
        for k, v in changes.items():
            items[int(k)] = v
        return type(node)(items)
    raise TypeError(f"cannot replace fields of a {type(node).__name__}")


def _replace_parts(node: Any, changes: Mapping[tuple[str, ...], Any]) -> Any:
    direct = {parts[0]: v for parts, v in changes.items() if len(parts) == 1}
    nested: dict[str, dict] = {}
    for parts, v in changes.items():
        if len(parts) > 1:
            nested.setdefault(parts[0], {})[parts[1:]] = v
    for head, sub in nested.items():  # innermost first: each child is rebuilt before its parent
        direct[head] = _replace_parts(get_path(node, head), sub)
    return _rebuild(node, direct)


def replace_paths(params: Any, values: Mapping[str, Any]) -> Any:
    """``params`` with each dotted path of ``values`` set, every container on a path rebuilt
    from the innermost outwards (module docstring): concrete values are validated by each
    :class:`~maglev_jax._params.ParamModule` on the way (its ``ValueError``); traced ones pass."""
    return _replace_parts(params, {split_path(p): v for p, v in values.items()})


def has_validation(params0: Any, paths: Sequence[str]) -> bool:
    """Whether any container on the free paths (the root included) is a ParamModule."""
    for path in paths:
        parts = split_path(path)
        for i in range(len(parts)):
            if isinstance(get_path(params0, ".".join(parts[:i])) if i else params0, ParamModule):
                return True
    return False


def _owner(params0: Any, path: str) -> Any:
    parts = split_path(path)
    return get_path(params0, ".".join(parts[:-1])) if len(parts) > 1 else params0


# --------------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------------


def check_params0(params0: Any) -> None:
    """``params0`` must be an equinox Module accepted by its class (the ParamModules on the free
    paths are checked by :func:`check_free`), or a plain container of parameters — a dict, tuple
    or NamedTuple (e.g. ``{"H": 1e14, "mu": 1.0}``: quantities that are arguments of a design
    function, not fields of a model's Params)."""
    if not isinstance(params0, eqx.Module | Mapping | tuple | list):
        raise TypeError(
            "params0 must be an equinox.Module of float fields (or a dict, tuple or NamedTuple "
            f"of parameters); got {type(params0).__name__}"
        )
    if isinstance(params0, ParamModule):
        try:
            params0.replace()  # the class's own checks on the start as given
        except ValueError as e:
            raise ValueError(
                f"params0 is refused by {class_name(params0)}: {e} (was it changed with "
                "eqx.tree_at, which skips the checks? use params.replace(...))"
            ) from e


def _check_params0_nested(params0: Any, paths: Sequence[str]) -> None:
    nested = [p for p in paths if "." in p]
    if not nested:
        return
    try:  # every ParamModule on a nested path, rebuilt with its own values
        replace_paths(params0, {p: get_path(params0, p) for p in nested})
    except ValueError as e:
        raise ValueError(
            f"params0 is refused along the free paths {', '.join(map(repr, nested))}: {e} (was "
            "a nested Module changed with eqx.tree_at, which skips the checks? use its "
            ".replace(...))"
        ) from e


def check_free(free: Any, params0: Any) -> dict[str, Transform]:
    """``{path: Transform}`` for ``free`` (dotted path -> (lower, upper)); errors name the path."""
    if not isinstance(free, Mapping) or not free:
        raise TypeError(
            "free must be a non-empty dict field path -> (lower, upper); "
            f"got {free!r} (fields of {type(params0).__name__}: {', '.join(fields_of(params0))})"
        )
    out = {}
    for path, bounds in free.items():
        value = _resolve(params0, path)
        try:
            arr = np.asarray(value)
        except Exception:  # noqa: BLE001 - any non-array value is reported the same way
            arr = None
        if arr is None or arr.dtype.kind not in "fiu":
            raise TypeError(f"free: params0.{path} must be a real float scalar; got {value!r}")
        if arr.ndim != 0:
            raise ValueError(
                f"free: params0.{path} must be a scalar to be tuned; it has shape {arr.shape}"
            )
        x0 = float(arr)
        if not math.isfinite(x0):
            raise ValueError(f"free: params0.{path} = {x0!r} must be finite")
        out[path] = make_transform(path, x0, bounds)
    _check_params0_nested(params0, tuple(out))
    return out


def _fmt(v: float | None) -> str:
    return "None" if v is None else repr(v)


def _probes(x0: float, t: Transform) -> tuple[tuple[float, str], tuple[float, str]]:
    """(value, description) of the low and the high end the map of ``t`` can reach."""
    far = _FAR * max(abs(x0), 1.0)
    if t.lo is not None:
        low = (t.lo, f"its lower bound {t.lo!r}")
    else:
        low = (x0 - far, f"its open lower bound (None: unbounded below; probed at {x0 - far:.6g})")
    if t.hi is not None:
        high = (t.hi, f"its upper bound {t.hi!r}")
    else:
        high = (x0 + far, f"its open upper bound (None: unbounded above; probed at {x0 + far:.6g})")
    return low, high


def check_bounds_admissible(params0: Any, transforms: Mapping[str, Transform]) -> None:
    """Refuse bounds that admit a value the classes on the free paths refuse (package
    docstring: Bounds the parameter class refuses). Only where a ParamModule is on a path."""
    if not has_validation(params0, tuple(transforms)):
        return
    ends = {}
    for path, t in transforms.items():
        x0 = float(np.asarray(get_path(params0, path)))
        ends[path] = _probes(x0, t)
        cls = class_name(_owner(params0, path))
        for value, what in ends[path]:
            try:
                replace_paths(params0, {path: value})
            except ValueError as e:
                raise ValueError(
                    f"free[{path!r}] = ({_fmt(t.lo)}, {_fmt(t.hi)}): {what} admits "
                    f"{path} = {value:.6g}, which {cls} refuses ({e}); bound {path} to values "
                    "the class accepts"
                ) from e
    paths = tuple(transforms)
    if not 2 <= len(paths) <= _MAX_CORNER_FIELDS:
        return
    for corner in itertools.product(*(ends[n] for n in paths)):
        changes = {n: value for n, (value, _) in zip(paths, corner, strict=True)}
        try:
            replace_paths(params0, changes)
        except ValueError as e:
            box = ", ".join(
                f"{n!r}: ({_fmt(transforms[n].lo)}, {_fmt(transforms[n].hi)})" for n in paths
            )
            shown = ", ".join(f"{n} = {v:.6g}" for n, v in changes.items())
            raise ValueError(
                f"free = {{{box}}}: the bounds admit the combination {shown} (each field at an "
                f"end of its bound; open ends probed far out), which {class_name(params0)} "
                f"refuses ({e}); tighten the bounds"
            ) from e
