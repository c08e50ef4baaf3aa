r"""The identity of a sweep: ``fn`` (module, qualname, source, and the SHA-256 of the values it
closes over and reads as globals), the axes, the chunk size and the fingerprint
(``maglev_jax.sweep`` module docstring, "Store"). A store whose identity differs is refused,
naming the field."""

from __future__ import annotations

import dis
import enum
import functools
import hashlib
import inspect
import json
import math
import re
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ._args import _short
from ._grid import _block_grid, _block_shape
from ._store import STORE_FORMAT, _check_format


def _fn_target(fn: Callable) -> Any:
    target = fn
    while isinstance(target, functools.partial):
        target = target.func
    return target


def _fn_identity(fn: Callable) -> dict[str, Any]:
    target = _fn_target(fn)
    module = getattr(target, "__module__", None) or type(target).__module__
    qualname = getattr(target, "__qualname__", None) or type(target).__qualname__
    source = _source(target)
    if source is None:
        source = _source(type(target))
    digest = hashlib.sha256(source.encode()).hexdigest() if source is not None else None
    return {"module": str(module), "qualname": str(qualname), "source_sha256": digest}


def _source(obj: Any) -> str | None:
    try:
        return inspect.getsource(obj)
    except (OSError, TypeError):
        return None


_LIBRARY_TOPS = frozenset(sys.stdlib_module_names) | {"builtins", "__future__"}


_MAX_DEPTH = 8  # how deep functions held by functions are followed


_ADDRESS = re.compile(r"0x[0-9a-fA-F]+")


def _is_library(f: Any) -> bool:
    """Code of the standard library or an installed package (counted by its name only)."""
    module = getattr(f, "__module__", None) or ""
    if module.split(".")[0] in _LIBRARY_TOPS:
        return True
    code = getattr(f, "__code__", None)
    filename = getattr(code, "co_filename", "") or ""
    return code is None or "site-packages" in filename or "dist-packages" in filename


def _unwrap(f: Any) -> Any:
    try:
        return inspect.unwrap(f)
    except ValueError:  # a __wrapped__ cycle
        return f


def _name_of(v: Any) -> str:
    module = getattr(v, "__module__", None) or type(v).__module__
    qualname = getattr(v, "__qualname__", None) or getattr(v, "__name__", None)
    return f"{module}:{qualname or type(v).__qualname__}"


def _is_function_like(v: Any) -> bool:
    return callable(v) and not isinstance(v, type) and hasattr(v, "__qualname__")


def _global_names(code: types.CodeType) -> list[str]:
    """Names ``code`` (and the code nested in it) reads as globals."""
    names: set[str] = set()
    stack = [code]
    while stack:
        c = stack.pop()
        for ins in dis.get_instructions(c):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME") and isinstance(ins.argval, str):
                names.add(ins.argval)
        stack.extend(k for k in c.co_consts if isinstance(k, types.CodeType))
    return sorted(names)


class _Unhashable(Exception):
    pass


class _DependencyHash:
    """SHA-256 over the values a function depends on beyond its source (module docstring)."""

    def __init__(self, strict: bool):
        self.strict = strict  # no fingerprint: refuse what cannot be hashed
        self.h = hashlib.sha256()
        self.seen: set[int] = set()

    def feed(self, *parts: Any) -> None:
        for p in parts:
            self.h.update(p if isinstance(p, bytes) else str(p).encode())
            self.h.update(b"\0")

    def unhashable(self, v: Any, where: str) -> None:
        if self.strict:
            raise _Unhashable(f"{where} is a {type(v).__module__}.{type(v).__qualname__}")
        self.feed("unhashable", type(v).__qualname__)  # the fingerprint stands for it

    # -- values

    def value(self, v: Any, where: str, depth: int, *, attributes: bool = False) -> None:
        self.feed("@", where)
        if isinstance(v, np.ndarray | np.generic):  # before float: np.float64 is a float
            self.array(np.asarray(v), where)
        elif v is None or isinstance(v, bool | int | float | complex | str | bytes):
            self.feed(type(v).__name__, repr(v))
        elif isinstance(v, types.ModuleType):
            self.feed("module", v.__name__)
        elif isinstance(v, type):
            self.feed("class", _name_of(v))
        elif isinstance(v, enum.Enum):
            self.feed("enum", _name_of(type(v)), v.name)
        elif isinstance(v, np.dtype):
            self.feed("dtype", v.str)
        elif isinstance(v, jax.Array):
            self.jax_array(v, where)
        elif isinstance(v, functools.partial):
            self.partial(v, where, depth)
        else:
            try:
                leaves, treedef = jax.tree_util.tree_flatten(v)
            except Exception:
                leaves, treedef = None, None
            if treedef is not None and not (treedef.num_nodes == 1 and treedef.num_leaves == 1):
                self.feed("tree", _name_of(type(v)), _ADDRESS.sub("0x?", str(treedef)))
                for k, leaf in enumerate(leaves):
                    self.value(leaf, f"{where} leaf {k}", depth)
            elif _is_function_like(v):
                self.function_value(v, where, depth)
            elif attributes and isinstance(getattr(v, "__dict__", None), dict):
                self.feed("object", _name_of(type(v)))
                for k in sorted(vars(v)):
                    self.value(vars(v)[k], f"{where}.{k}", depth)
            else:
                self.unhashable(v, where)

    def array(self, a: np.ndarray, where: str) -> None:
        if a.dtype.kind == "O":
            self.unhashable(a, where)
            return
        a = np.ascontiguousarray(a)
        self.feed("array", a.dtype.str, a.shape)
        self.h.update(a.reshape(-1).view(np.uint8))

    def jax_array(self, v: jax.Array, where: str) -> None:
        try:
            if jax.dtypes.issubdtype(v.dtype, jax.dtypes.prng_key):
                self.feed("key", str(v.dtype))
                v = jax.random.key_data(v)
            a = np.asarray(v)
        except Exception:  # e.g. not fully addressable across processes
            self.unhashable(v, where)
            return
        self.array(a, where)

    # -- callables

    def partial(self, p: functools.partial, where: str, depth: int) -> None:
        self.feed("partial")
        for k, a in enumerate(p.args):
            self.value(a, f"{where} partial argument {k}", depth)
        for k in sorted(p.keywords):
            self.value(p.keywords[k], f"{where} partial keyword {k!r}", depth)
        self.value(p.func, f"{where} partial function", depth)

    def function_value(self, f: Any, where: str, depth: int) -> None:
        """A function held as a value: its name and, unless it is library code, its source,
        closure, defaults and globals."""
        f = _unwrap(f)
        self.feed("function", _name_of(f))
        if isinstance(f, types.MethodType):
            self.value(f.__self__, f"{where}.__self__", depth)
            f = f.__func__
        if not isinstance(f, types.FunctionType) or _is_library(f) or depth >= _MAX_DEPTH:
            return
        if id(f) in self.seen:
            self.feed("seen")
            return
        self.seen.add(id(f))
        source = _source(f)
        self.feed("source", hashlib.sha256(source.encode()).hexdigest() if source else "")
        self.body(f, where, depth + 1)

    def body(self, f: types.FunctionType, where: str, depth: int) -> None:
        """Closure cells, defaults and the globals the code reads."""
        cells = f.__closure__ or ()
        for name, cell in zip(f.__code__.co_freevars, cells, strict=True):
            try:
                v = cell.cell_contents
            except ValueError:  # an empty cell
                self.feed("@", f"{where} closure {name!r}", "empty")
                continue
            self.value(v, f"closure variable {name!r} of {where}", depth)
        for k, v in enumerate(f.__defaults__ or ()):
            self.value(v, f"default argument {k} of {where}", depth)
        for k, v in sorted((f.__kwdefaults__ or {}).items()):
            self.value(v, f"default of keyword {k!r} of {where}", depth)
        g = f.__globals__
        for name in _global_names(f.__code__):
            if name not in g:
                continue  # a builtin, or not defined (yet)
            v = g[name]
            label = f"global {name!r} read by {where}"
            if isinstance(v, types.ModuleType | type):
                self.feed("@", label, "name", _name_of(v))
            elif _is_function_like(v) and not isinstance(v, functools.partial):
                u = _unwrap(v)
                if isinstance(u, types.FunctionType) and u.__closure__ and not _is_library(u):
                    self.function_value(u, label, depth)  # a closure made by a factory
                else:
                    self.feed("@", label, "name", _name_of(u))
            else:
                self.value(v, label, depth)

    def root(self, fn: Callable, where: str) -> None:
        """The sweep's ``fn`` itself (its source is hashed separately)."""
        f = fn
        while isinstance(f, functools.partial):
            self.feed("partial")
            for k, a in enumerate(f.args):
                self.value(a, f"{where} partial argument {k}", 0)
            for k in sorted(f.keywords):
                self.value(f.keywords[k], f"{where} partial keyword {k!r}", 0)
            f = f.func
        f = _unwrap(f)
        if isinstance(f, types.MethodType):
            self.value(f.__self__, f"{where}.__self__", 0, attributes=True)
            f = f.__func__
        if isinstance(f, types.FunctionType):
            self.seen.add(id(f))
            self.body(f, where, 0)
        elif not _is_function_like(f):  # a callable object: its state and its __call__
            self.value(f, where, 0, attributes=True)
            call = _unwrap(type(f).__call__)
            if isinstance(call, types.FunctionType) and not _is_library(call):
                self.body(call, f"{where}.__call__", 0)

    def hexdigest(self) -> str:
        return self.h.hexdigest()


def _dependency_sha256(fn: Callable, fingerprint: str | None) -> str:
    """Hash of what ``fn`` closes over and reads (module docstring); ValueError if a value cannot
    be hashed and no ``fingerprint`` stands for it."""
    d = _DependencyHash(strict=fingerprint is None)
    try:
        d.root(fn, "fn")
    except _Unhashable as exc:
        raise ValueError(
            f"fn closure/globals: {exc}, which sweep cannot hash for the store identity; pass "
            "fingerprint= (a string that changes whenever that value does, e.g. repr of the "
            "parameters or a version tag) so that stores of different settings are told apart"
        ) from None
    return d.hexdigest()


def _axes_hash(axes: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name, v in axes.items():
        h.update(name.encode() + b"\0" + v.dtype.str.encode() + b"\0")
        h.update(str(v.shape).encode() + b"\0")
        h.update(v.tobytes())
    return h.hexdigest()


def _identity_sha256(m: dict) -> str:
    """SHA-256 over the identity fields of a meta dict (the axis values via axes_sha256)."""
    axes = m.get("axes", {})
    core = {
        "format": m.get("format"),
        "fn": m.get("fn"),
        "fingerprint": m.get("fingerprint"),
        "axes": {k: axes.get(k) for k in ("names", "dtypes", "sizes")},
        "axes_sha256": m.get("axes_sha256"),
        "chunk_size": m.get("chunk_size"),
        "block": m.get("block"),
        "n_cases": m.get("n_cases"),
        "n_chunks": m.get("n_chunks"),
    }
    text = json.dumps(core, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _identity(fn, axes, chunk_size, fingerprint, *, dependencies: bool) -> dict[str, Any]:
    n_cases = math.prod(v.size for v in axes.values())
    sizes = tuple(int(v.size) for v in axes.values())
    block = _block_shape(sizes, chunk_size)
    fn_ident = _fn_identity(fn)
    # only a store needs it (and only a store refuses what cannot be hashed)
    fn_ident["closure_sha256"] = _dependency_sha256(fn, fingerprint) if dependencies else None
    ident = {
        "format": STORE_FORMAT,
        "fn": fn_ident,
        "fingerprint": fingerprint,
        "axes": {
            "names": list(axes),
            "dtypes": [v.dtype.str for v in axes.values()],
            "sizes": [int(v.size) for v in axes.values()],
            "values": [v.tolist() for v in axes.values()],
        },
        "axes_sha256": _axes_hash(axes),
        "chunk_size": chunk_size,
        "block": list(block),
        "n_cases": n_cases,
        "n_chunks": math.prod(_block_grid(sizes, block)),
    }
    ident["identity_sha256"] = _identity_sha256(ident)
    return ident


#: Identity fields compared on resume, in the order they are reported.
_IDENTITY_FIELDS = (
    ("format", lambda m: m.get("format")),
    ("fn.module", lambda m: m.get("fn", {}).get("module")),
    ("fn.qualname", lambda m: m.get("fn", {}).get("qualname")),
    ("fn.source_sha256", lambda m: m.get("fn", {}).get("source_sha256")),
    ("fn closure/globals", lambda m: m.get("fn", {}).get("closure_sha256")),
    ("fingerprint", lambda m: m.get("fingerprint")),
    ("axes.names", lambda m: m.get("axes", {}).get("names")),
    ("axes.dtypes", lambda m: m.get("axes", {}).get("dtypes")),
    ("axes.sizes", lambda m: m.get("axes", {}).get("sizes")),
    ("axes_sha256 (axis values)", lambda m: m.get("axes_sha256")),
    ("chunk_size", lambda m: m.get("chunk_size")),
)


def _compare_identity(path: Path, stored: dict, current: dict) -> None:
    _check_format(path, stored)
    differ = [
        (field, get(stored), get(current))
        for field, get in _IDENTITY_FIELDS
        if get(stored) != get(current)
    ]
    if differ:
        detail = "; ".join(f"{f}: stored {_short(a)}, now {_short(b)}" for f, a, b in differ)
        fields = ", ".join(repr(f) for f, _, _ in differ)
        raise ValueError(
            f"store {str(path)!r} holds a different sweep: field {fields} differs ({detail}). "
            "Use a new store path for this sweep (or delete the old store); stores are never mixed."
        )
    if stored.get("identity_sha256") != current["identity_sha256"]:
        raise ValueError(
            f"store {str(path)!r}: the stored identity_sha256 does not match its fields (edited "
            "by hand?); use a new store path for this sweep"
        )


def _compare_outputs(path: Path, stored: list | None, current: list) -> None:
    if stored is not None and stored != current:
        raise ValueError(
            f"store {str(path)!r} holds a different sweep: field 'outputs' differs (stored "
            f"{_short(stored)}, now {_short(current)}). Use a new store path for this sweep."
        )
