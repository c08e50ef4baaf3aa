r"""The bounded reparametrisation x = T(u) of :func:`maglev_jax.tune.minimize` (the maps, their
inverses and scales: the package docstring's table "Bounds: exact, by reparametrisation"). No
physical units of its own: x is in its field's unit, u is dimensionless.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp

__all__ = ["Transform", "make_transform"]

_NUDGE = 1e-6  # relative distance a start on a bound is moved inside
_LOG_RATIO = 10.0  # h/l from which a two-sided positive bound uses the log-space sigmoid


@dataclasses.dataclass(frozen=True)
class Transform:
    kind: str  # "sigmoid", "logsigmoid", "lower", "upper", "none"
    lo: float | None
    hi: float | None
    scale: float  # s of the module docstring (unused by the sigmoids)
    x0: float  # start after the nudge

    def forward(self, u):
        """x = T(u) (jnp, traceable)."""
        if self.kind == "sigmoid":
            x = self.lo + (self.hi - self.lo) * jax.nn.sigmoid(u)
            return jnp.clip(x, self.lo, self.hi)
        if self.kind == "logsigmoid":
            a, b = math.log(self.lo), math.log(self.hi)
            return jnp.clip(jnp.exp(a + (b - a) * jax.nn.sigmoid(u)), self.lo, self.hi)
        if self.kind == "lower":
            return self.lo + self.scale * jax.nn.softplus(u)
        if self.kind == "upper":
            return self.hi - self.scale * jax.nn.softplus(u)
        return self.x0 + self.scale * u

    def inverse(self, x: float) -> float:
        """u = T⁻¹(x) for x strictly inside the bounds (numpy)."""
        if self.kind == "sigmoid":
            return _logit((x - self.lo) / (self.hi - self.lo))
        if self.kind == "logsigmoid":
            a, b = math.log(self.lo), math.log(self.hi)
            return _logit((math.log(x) - a) / (b - a))
        if self.kind == "lower":
            return _softplus_inv((x - self.lo) / self.scale)
        if self.kind == "upper":
            return _softplus_inv((self.hi - x) / self.scale)
        return (x - self.x0) / self.scale

    def natural_scale(self) -> float:
        """The size of a typical change of x, for constraint scaling."""
        if self.kind == "sigmoid":
            return self.hi - self.lo
        if self.kind == "logsigmoid":
            return self.x0 * math.log(self.hi / self.lo)
        return self.scale


def _logit(p: float) -> float:
    return math.log(p) - math.log1p(-p)


def _softplus_inv(t: float) -> float:
    return t + math.log(-math.expm1(-t))


def _bound(value: Any, where: str) -> float | None:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{where} must be a number or None; got {value!r}") from None
    if math.isnan(v):
        raise ValueError(f"{where} must not be NaN")
    return None if math.isinf(v) else v


def make_transform(name: str, x0: float, bounds: Any) -> Transform:
    where = f"free[{name!r}]"
    if not isinstance(bounds, tuple | list) or len(bounds) != 2:
        raise TypeError(
            f"{where} must be a (lower, upper) pair (either may be None); got {bounds!r}"
        )
    lo_in, hi_in = bounds
    lo = _bound(lo_in, f"{where} lower bound")
    hi = _bound(hi_in, f"{where} upper bound")
    if lo is None and lo_in is not None and float(lo_in) > 0:
        raise ValueError(f"{where}: lower bound must not be +inf")
    if hi is None and hi_in is not None and float(hi_in) < 0:
        raise ValueError(f"{where}: upper bound must not be -inf")
    if lo is not None and hi is not None and not lo < hi:
        raise ValueError(f"{where}: lower bound {lo!r} must be < upper bound {hi!r}")
    if (lo is not None and x0 < lo) or (hi is not None and x0 > hi):
        lo_s = "-inf" if lo is None else repr(lo)
        hi_s = "inf" if hi is None else repr(hi)
        raise ValueError(f"free: params0.{name} = {x0!r} not in [{lo_s}, {hi_s}]")

    if lo is not None and hi is not None:
        log = lo > 0 and hi / lo >= _LOG_RATIO
        kind = "logsigmoid" if log else "sigmoid"
        to_t, from_t = (math.log, math.exp) if log else (float, float)
        a, b = to_t(lo), to_t(hi)
        t = (to_t(x0) - a) / (b - a)  # position in [0, 1] of the coordinate sigma acts on
        if not 0.0 < t < 1.0:  # on a bound (or rounded onto it): nudge inside
            t = _NUDGE if t <= 0.0 else 1.0 - _NUDGE
            x0 = min(max(from_t(a + (b - a) * t), lo), hi)
        return Transform(kind, lo, hi, 1.0, x0)
    if lo is not None:
        if x0 > lo:
            return Transform("lower", lo, None, x0 - lo, x0)
        s = max(abs(lo), 1.0)
        return Transform("lower", lo, None, s, lo + _NUDGE * s)
    if hi is not None:
        if x0 < hi:
            return Transform("upper", None, hi, hi - x0, x0)
        s = max(abs(hi), 1.0)
        return Transform("upper", None, hi, s, hi - _NUDGE * s)
    return Transform("none", None, None, abs(x0) if x0 != 0 else 1.0, x0)
