r"""The base of the package's parameter Modules: validated changes of fields.

``eqx.tree_at`` swaps leaves of a pytree without calling the class's constructor, so field
converters (``converter=as_float``) and ``__check_init__`` do not run: ``eqx.tree_at(lambda p:
p.k2, params, -1.0)`` silently yields a negative stiffness. :meth:`ParamModule.replace` instead
rebuilds the object through its constructor, ``type(self)(**fields)``, with every init field taken
from ``self`` unless changed, so the converters and *every* ``__check_init__`` of the class (and
its bases) run exactly as at construction:

- concrete values are validated (``ValueError`` naming the field and its allowed range);
- traced values (inside ``jit``/``grad``/``vmap``) skip the value checks, as construction does
  (:mod:`maglev_jax._checks`), and the result is differentiable in them;
- static fields (``eqx.field(static=True)``) and nested Modules pass through unchanged (a nested
  Module is not rebuilt: change its own fields with its own ``replace`` and pass the result);
- an unknown field name is a ``TypeError`` that lists the valid ones.

Why ``type(self)(**fields)`` and not ``dataclasses.replace``: the same construction path (equinox
generates the ``__init__``, applies the converters, then calls the ``__check_init__`` of every
class in the MRO), but with the package's own error for a bad name. Passing an already converted
field back through its converter is harmless: ``as_float`` of a float array is the same array, and
``converter=tuple`` of a tuple is the tuple.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import equinox as eqx

__all__ = ["ParamModule", "replace_fields"]

_T = TypeVar("_T", bound="ParamModule")


def _init_fields(obj: Any) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(obj) if f.init)


def _class_name(obj: Any) -> str:
    cls = type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


def replace_fields(obj: Any, **changes: Any) -> Any:
    """``obj`` rebuilt through its constructor with ``changes`` applied (``ParamModule.replace``
    for any equinox Module whose constructor takes its init fields by name; no physical units:
    each value is in its field's unit). Source: equinox Module construction (converters, then
    ``__check_init__``).

    Raises:
        TypeError: a name in ``changes`` that is not an init field (the valid ones are listed).
        ValueError: from the class's own checks, naming the field (concrete values only).
    """
    names = _init_fields(obj)
    unknown = [n for n in changes if n not in names]
    if unknown:
        plural = "s" if len(unknown) > 1 else ""
        raise TypeError(
            f"{_class_name(obj)}.replace: unknown field{plural} {', '.join(map(repr, unknown))}; "
            f"valid fields: {', '.join(names)}"
        )
    kwargs = {n: getattr(obj, n) for n in names}
    kwargs.update(changes)
    return type(obj)(**kwargs)


class ParamModule(eqx.Module):
    """Base of the parameter Modules that validate their fields in ``__check_init__``: adds
    :meth:`replace`, the validated counterpart of ``eqx.tree_at`` (no fields of its own, no
    physical units). Source: equinox Module construction (module docstring)."""

    def replace(self: _T, **changes: Any) -> _T:
        """A copy with the named fields changed, rebuilt through the constructor so the same
        converters and checks run as at construction (e.g. ``params.replace(k2=4e5, c2=2e4)``,
        each value in its field's unit, e.g. [N/m], [N·s/m]; see the class's field docs).

        Concrete values are validated (``ValueError`` naming the field); traced values inside
        ``jit``/``grad``/``vmap`` skip the value checks, as construction does, and the result is
        differentiable in them. Static fields and nested Modules pass through unchanged. Source:
        equinox Module construction (``maglev_jax._params`` module docstring).

        Raises:
            TypeError: a field name the class does not have (the valid ones are listed).
            ValueError: a value the class refuses (the class's own message, naming the field).
        """
        return replace_fields(self, **changes)
