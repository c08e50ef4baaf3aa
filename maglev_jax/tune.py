r"""Gradient-based parameter tuning: bounded, constrained minimisation of a scalar JAX loss over
named fields of a parameter Module with optax (L-BFGS by default).

.. math::

    \min_{x}\ f(x) \quad \text{s.t.}\quad l_i \le x_i \le h_i,\qquad g_j(x) \le 0

where ``x`` are the ``free`` fields of a parameter :class:`equinox.Module` (e.g. ``k2``, ``c2`` of
``models.heave2dof.Params``), ``f = loss(params)`` and ``g_j`` the entries of
``constraints(params)``. The other fields are frozen (``jax.lax.stop_gradient``) and returned
unchanged. Typical use replaces a grid or Nelder–Mead search over a suspension design::

    res = tune.minimize(lambda p: ride_index(p), params0,
                        free={"k2": (1e5, 1e6), "c2": (0.0, 1e5)})
    res.params, res.loss, res.reason; res.plot()

Bounds: exact, by reparametrisation
    Each free field is written as a smooth function x = T(u) of an unbounded coordinate u, and
    the optimiser works on u, so *every* iterate and every line-search trial satisfies
    l ≤ x ≤ h exactly (the transformed value is also clipped to [l, h] against rounding).

    ==========================  ==============================================================
    bounds ``(lower, upper)``   x = T(u)
    ==========================  ==============================================================
    both, l > 0 and h/l ≥ 10    exp(log l + (log h − log l)·σ(u))   (log-space: decades
                                of stiffness or damping are equally easy to cross)
    both (otherwise)            l + (h − l)·σ(u)
    lower only ``(l, None)``    l + s·softplus(u),  s = x0 − l
    upper only ``(None, h)``    h − s·softplus(u),  s = h − x0
    none ``(None, None)``       x0 + s·u,  s = |x0| (1 if x0 = 0)
    ==========================  ==============================================================

    σ is the logistic sigmoid; u0 = T⁻¹(x0), and the scale s makes ∂x/∂u ≈ x's own magnitude
    at the start so that the fields are equally well conditioned in u. A start exactly *on* a
    bound (a damping starting at its lower bound 0, say) is not an error: it is nudged inside by
    1e-6 of the range (of log x for the log-space sigmoid; of max(|bound|, 1) for a one-sided
    bound, which is then also its scale s), because T⁻¹ is infinite on the bound. Near a bound
    ∂x/∂u → 0, so start inside when you can. ``None`` (or ±inf) means no bound on that side.

Bounds the parameter class refuses: checked before the start
    The free values are written into the parameters with the class's validated
    ``params.replace(...)`` (the package's parameter Modules,
    :class:`maglev_jax._params.ParamModule`; any other ``equinox.Module`` gets ``eqx.tree_at``,
    which validates nothing, and none of the probes below), so the start and
    the returned ``params`` — concrete values — pass the same checks as construction (inside the
    compiled step the values are traced and the checks are skipped, as construction does). So
    that a run cannot wander into values the class refuses, ``minimize`` first probes the
    class's own validation where the reparametrisation can reach, and refuses (``ValueError``
    naming the field, the bound and the class's own message) bounds that admit a refused value:

    - ``params0`` itself (``params0.replace()``): e.g. a negative stiffness set with ``tree_at``;
    - each finite bound, one field at a time (the others at ``params0``): the maps reach the
      bound exactly (the clip, and σ or softplus rounding to 0 or 1), so e.g.
      ``free={"k2": (-1e5, 5e5)}`` or ``(0.0, 5e5)`` is refused for a stiffness that must be
      > 0 — give a small positive lower bound instead;
    - each open side (``None``): the map is unbounded there (x → ±∞), and no finite probe can
      prove that safe, so it is probed at x0 ∓ 10⁶·max(|x0|, 1), a value past zero and far past
      any physical range: this catches the checks of this package (signs: > 0, ≥ 0; ranges such
      as a fraction in [0, 0.99]; orderings against other fields), so e.g. ``(None, 5e5)`` for a
      stiffness or ``(0.0, None)`` for a fraction is refused;
    - with 2 … 8 free fields, every corner of the box (each field at one end, probes as above),
      so that an ordering between two free fields (``car_end`` ≤ ``car_pitch``/2) is caught.

    Not caught: a value refused only strictly inside the bounds, or only beyond the open-side
    probe (no check of this package is of either kind); the returned ``params`` is validated
    anyway, and a refusal there is a ``ValueError`` that says so.

Constraints: augmented Lagrangian (Nocedal & Wright, *Numerical Optimization*, §17.4)
    ``constraints`` is a callable ``g(params) -> array`` or a tuple of them; the design is
    feasible when every entry is ≤ 0. With m entries g_j in all and multipliers λ_j ≥ 0, outer
    round k = 0 … ``outer_rounds`` − 1 minimises, over u, with the inner optimiser,

    .. math::

        L_A(u) = \tilde f + \sum_j \frac{\mu}{2}\max(0,\ \tilde g_j + \lambda_j/\mu)^2
                 - \frac{\lambda_j^2}{2\mu}

    (starting from the previous round's u, with a fresh optimiser state), then updates
    λ_j ← max(0, λ_j + μ g̃_j). The violation measure V = max_j |max(g̃_j, −λ_j/μ)| (zero iff
    every constraint holds and every multiplier of an inactive constraint is 0) decides: stop,
    converged, when V ≤ tol·(1 + |f̃|) and the inner run converged; otherwise μ ← min(4μ, 1e8)
    when V did not shrink enough: below a quarter of the previous round's (the start's max
    violation for round 0) *and* by the per-round factor that reaches the tolerance within the
    rounds left. μ starts at ``penalty``, λ at 0.

    Scaling: internally f̃ = f / |f(x0)| (1 if f(x0) = 0) and g̃_j = g_j / s_j, s_j the ∞-norm
    of g_j's gradient with respect to the free fields, each times its natural scale (h − l for
    the sigmoid, x0·log(h/l) for the log-space sigmoid, s above otherwise), at the start (1
    where that gradient is zero): a constraint in metres and one in newtons are then equally
    weighted and λ̃ = O(1). :attr:`TuneResult.multipliers` are in the user's units (−∂f/∂g_j at
    the optimum, the λ of the KKT conditions ∇f + Σ λ_j ∇g_j = 0). With no constraints there is
    a single plain run.

Inner runs: ONE compiled step
    One step ``(u, opt_state, λ, μ) -> (u_next, opt_state, L_A(u), ∇L_A(u), g(u), ...)`` is
    jitted once for the whole run — λ and μ are array arguments, so new values do not retrace
    (:attr:`TuneResult.n_traces` reports the count) — and a Python loop calls it per step, which
    lets a ``tqdm`` bar show the loss and ‖∇‖ (``progress=False`` disables it). The default
    optimiser is ``optax.lbfgs`` with its zoom line search (:func:`default_optimizer`: up to 40
    trials instead of 20, see there), used as optax recommends:
    ``value, grad = optax.value_and_grad_from_state(L_A)(u, state=state)`` then
    ``opt.update(grad, state, u, value=value, grad=grad, value_fn=L_A)``, so the value and
    gradient the line search found at the accepted point are reused. Any optax
    ``GradientTransformation`` may be passed instead: an ``...ExtraArgs`` one gets the same extra
    arguments, a plain one ``update(grad, state, u)``. Without constraints L_A = f̃ = f/|f(x0)|:
    the tolerances are relative to the starting loss.

    An inner run stops, converged, when ‖∇_u L_A‖∞ ≤ tol·(1 + |L_A|) ("converged: gradient
    ...") or when L_A changed by at most tol·(1 + |L_A|) over the last 5 steps ("converged:
    relative change ..."), provided the projected gradient in natural units (L-BFGS-B's measure,
    ‖z − P(z − ∇_z L_A)‖∞ with z = x / natural scale and P the clip to the bounds) is
    ≤ √tol·(1 + |L_A|); otherwise after ``steps`` steps ("max steps ..."; ``steps`` counts per
    outer round). The proviso catches a field stuck in the flat tail of its map (a start on a
    bound, where ∂x/∂u ≈ 1e-6 makes ∇_u tiny and progress slow although the loss wants the field
    to move inwards): there the optimiser's memory is restarted instead of stopping. At an
    active bound the projected gradient is small, so a minimum on a bound stops normally.

Evaluation counts
    :attr:`TuneResult.n_loss_evals` counts every evaluation of ``loss`` — line-search trials,
    the first evaluation of each round, one at ``params0`` (validation and scaling) and one at the
    result — and :attr:`TuneResult.n_grad_evals` every evaluation of its gradient, exactly: a
    ``jax.debug.callback`` in the compiled objective fires once per forward evaluation, and one
    in the backward pass of a ``custom_vjp`` identity on the free values once per gradient.
    (Evaluations of ``constraints`` are not counted.)

Non-finite values
    The first NaN or ±inf loss or gradient — line-search trials included: optax's zoom line search
    cannot back out of a NaN region, it exhausts its trials and stalls at its edge — stops the
    run: ``reason`` says "non-finite loss (or gradient) at step k: params {...}" with the free
    values where it happened, a ``RuntimeWarning`` is issued, and the last iterate whose loss and
    gradient were finite is returned.

Histories are per step (iterate u_k, before its update), concatenated over outer rounds; the
returned ``params`` is the last iterate of the histories.
"""

from __future__ import annotations

import collections
import dataclasses
import itertools
import math
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from ._params import ParamModule

__all__ = ["minimize", "TuneResult", "default_optimizer"]

_NUDGE = 1e-6  # relative distance a start on a bound is moved inside
_LOG_RATIO = 10.0  # h/l from which a two-sided positive bound uses the log-space sigmoid
_MU_MAX = 1e8
_MU_GROWTH = 4.0
_SHRINK = 0.25  # V must fall below this fraction of the last round's, or mu grows
_WINDOW = 5  # steps over which the relative change of L_A is measured
_FAR = 1e6  # an open side is probed at x0 -/+ _FAR * max(|x0|, 1)
_MAX_CORNER_FIELDS = 8  # up to this many free fields, every corner of the box is probed


class TuneResult(eqx.Module):
    r"""The result of :func:`minimize` (histories are per step, concatenated over outer rounds;
    optax inner runs, augmented Lagrangian of Nocedal & Wright §17.4: module docstring). Units
    below: [loss] is the unit of the user's ``loss``, [g] that of each constraint's entries.
    """

    params: Any
    """Nested structure: the tuned parameters (same type as ``params0``; units on its fields;
    frozen fields unchanged)."""
    loss: float
    """The objective ``loss(params)`` (not the penalised one) at ``params`` [loss]."""
    loss_history: np.ndarray
    """``(n_iter,)`` the objective at each iterate [loss]."""
    constraint_history: np.ndarray
    """``(n_iter, n_constraints)``: per constraint callable, the max over its entries (≤ 0
    feasible) at each iterate [g]."""
    grad_norm_history: np.ndarray
    """``(n_iter,)`` ‖∇_u L_A‖∞ [-] (the reparametrised, normalised and penalised objective's
    gradient, the quantity the stopping test uses)."""
    param_history: dict
    """``{name: (n_iter,)}`` each free field at each iterate, in the field's unit (e.g. [N/m])."""
    n_loss_evals: int
    """Every evaluation of ``loss`` [-] (a count; module docstring: Evaluation counts)."""
    n_grad_evals: int
    """Every evaluation of its gradient [-] (a count)."""
    n_outer_rounds: int
    """Augmented-Lagrangian rounds run [-] (1 without constraints)."""
    n_traces: int
    """Times the step was traced [-] (1: compiled once for the whole run)."""
    n_restarts: int
    """Optimiser-memory restarts [-] (module docstring: Inner runs)."""
    reason: str
    """Why it stopped (no physical units): starts with ``"converged:"``, ``"max steps"`` or
    ``"non-finite"``."""
    converged: bool
    """True when ``reason`` starts with ``"converged:"`` (no physical units)."""
    constraints: np.ndarray
    """``(n_constraints,)`` the max entry of each constraint at ``params`` [g]."""
    multipliers: np.ndarray
    """``(m,)`` the Lagrange multiplier estimates of all constraint entries (flattened in order)
    [loss/g]: ∇loss + Σ_j λ_j ∇g_j = 0 at a KKT point."""

    def plot(self, ax=None):
        """Loss history (log y when positive) and max constraint violation (twin log axis).

        Returns the matplotlib figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6.4, 3.6))
        else:
            fig = ax.figure
        it = np.arange(len(self.loss_history))
        ax.plot(it, self.loss_history, color="C0", label="loss")
        if len(self.loss_history) and np.all(self.loss_history > 0):
            ax.set_yscale("log")
        ax.set_xlabel("step")
        ax.set_ylabel("loss", color="C0")
        ax.set_title(self.reason, fontsize="small")
        if self.constraint_history.shape[1]:
            violation = np.max(self.constraint_history, axis=1)
            ax2 = ax.twinx()
            shown = np.where(violation > 0, violation, np.nan)
            ax2.plot(it, shown, color="C3", ls="--", label="max violation")
            if np.any(violation > 0):
                ax2.set_yscale("log")
            ax2.set_ylabel("max constraint violation", color="C3")
        return fig


# --------------------------------------------------------------------------------------------
# Bounded reparametrisation x = T(u)
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Transform:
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


def _make_transform(name: str, x0: float, bounds: Any) -> _Transform:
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
        return _Transform(kind, lo, hi, 1.0, x0)
    if lo is not None:
        if x0 > lo:
            return _Transform("lower", lo, None, x0 - lo, x0)
        s = max(abs(lo), 1.0)
        return _Transform("lower", lo, None, s, lo + _NUDGE * s)
    if hi is not None:
        if x0 < hi:
            return _Transform("upper", None, hi, hi - x0, x0)
        s = max(abs(hi), 1.0)
        return _Transform("upper", None, hi, s, hi - _NUDGE * s)
    return _Transform("none", None, None, abs(x0) if x0 != 0 else 1.0, x0)


# --------------------------------------------------------------------------------------------
# Argument checks
# --------------------------------------------------------------------------------------------


def _class_name(obj: Any) -> str:
    return f"{type(obj).__module__}.{type(obj).__qualname__}"


def _check_params0(params0: Any) -> tuple[str, ...]:
    if not isinstance(params0, eqx.Module):
        raise TypeError(
            f"params0 must be an equinox.Module of float fields; got {type(params0).__name__}"
        )
    if isinstance(params0, ParamModule):
        try:
            params0.replace()  # the class's own checks on the start as given
        except ValueError as e:
            raise ValueError(
                f"params0 is refused by {_class_name(params0)}: {e} (was it changed with "
                "eqx.tree_at, which skips the checks? use params.replace(...))"
            ) from e
    return tuple(f.name for f in dataclasses.fields(params0))


def _check_free(free: Any, params0: Any, fields: tuple[str, ...]) -> dict[str, _Transform]:
    if not isinstance(free, Mapping) or not free:
        raise TypeError(
            "free must be a non-empty dict field name -> (lower, upper); "
            f"got {free!r} (fields of {type(params0).__name__}: {', '.join(fields)})"
        )
    static = {f.name for f in dataclasses.fields(params0) if f.metadata.get("static", False)}
    out = {}
    for name, bounds in free.items():
        if name not in fields:
            raise ValueError(
                f"free: {name!r} is not a field of {type(params0).__name__}; "
                f"fields: {', '.join(fields)}"
            )
        if name in static:
            raise ValueError(
                f"free: {name!r} is a static field of {type(params0).__name__} (structure, not "
                "a differentiable value) and cannot be tuned"
            )
        value = getattr(params0, name)
        try:
            arr = np.asarray(value)
        except Exception:  # noqa: BLE001 - any non-array value is reported the same way
            arr = None
        if arr is None or arr.dtype.kind not in "fiu":
            raise TypeError(f"free: params0.{name} must be a real float scalar; got {value!r}")
        if arr.ndim != 0:
            raise ValueError(
                f"free: params0.{name} must be a scalar to be tuned; it has shape {arr.shape}"
            )
        x0 = float(arr)
        if not math.isfinite(x0):
            raise ValueError(f"free: params0.{name} = {x0!r} must be finite")
        out[name] = _make_transform(name, x0, bounds)
    return out


def _fmt(v: float | None) -> str:
    return "None" if v is None else repr(v)


def _probes(x0: float, t: _Transform) -> tuple[tuple[float, str], tuple[float, str]]:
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


def _check_bounds_admissible(params0: Any, transforms: Mapping[str, _Transform]) -> None:
    """Refuse bounds that admit a value the class of ``params0`` refuses (module docstring:
    Bounds the parameter class refuses). Only for a :class:`ParamModule` (validated replace)."""
    if not isinstance(params0, ParamModule):
        return
    cls = _class_name(params0)
    ends = {}
    for name, t in transforms.items():
        x0 = float(np.asarray(getattr(params0, name)))
        ends[name] = _probes(x0, t)
        for value, what in ends[name]:
            try:
                params0.replace(**{name: value})
            except ValueError as e:
                raise ValueError(
                    f"free[{name!r}] = ({_fmt(t.lo)}, {_fmt(t.hi)}): {what} admits "
                    f"{name} = {value:.6g}, which {cls} refuses ({e}); bound {name} to values "
                    "the class accepts"
                ) from e
    names = tuple(transforms)
    if not 2 <= len(names) <= _MAX_CORNER_FIELDS:
        return
    for corner in itertools.product(*(ends[n] for n in names)):
        changes = {n: value for n, (value, _) in zip(names, corner, strict=True)}
        try:
            params0.replace(**changes)
        except ValueError as e:
            box = ", ".join(
                f"{n!r}: ({_fmt(transforms[n].lo)}, {_fmt(transforms[n].hi)})" for n in names
            )
            shown = ", ".join(f"{n} = {v:.6g}" for n, v in changes.items())
            raise ValueError(
                f"free = {{{box}}}: the bounds admit the combination {shown} (each field at an "
                f"end of its bound; open ends probed far out), which {cls} refuses ({e}); "
                "tighten the bounds"
            ) from e


def _check_constraints(constraints: Any) -> tuple[Callable, ...]:
    if callable(constraints):
        return (constraints,)
    if not isinstance(constraints, tuple | list) or not all(callable(c) for c in constraints):
        raise TypeError(
            "constraints must be a callable g(params) -> array (feasible where <= 0) or a tuple "
            f"of them; got {constraints!r}"
        )
    return tuple(constraints)


def _check_options(optimizer, steps, tol, penalty, outer_rounds, progress) -> None:
    if optimizer is not None and not (hasattr(optimizer, "init") and hasattr(optimizer, "update")):
        raise TypeError(
            f"optimizer must be an optax GradientTransformation or None; got {optimizer!r}"
        )
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1; got {steps!r}")
    if isinstance(outer_rounds, bool) or not isinstance(outer_rounds, int | np.integer):
        raise ValueError(f"outer_rounds must be an integer >= 1; got {outer_rounds!r}")
    if outer_rounds < 1:
        raise ValueError(f"outer_rounds must be an integer >= 1; got {outer_rounds!r}")
    for name, v in (("tol", tol), ("penalty", penalty)):
        if not isinstance(v, int | float | np.floating | np.integer) or not (
            math.isfinite(v) and v > 0
        ):
            raise ValueError(f"{name} must be a finite number > 0; got {v!r}")
    if not isinstance(progress, bool | np.bool_):
        raise TypeError(f"progress must be True or False; got {progress!r}")


def _check_loss_value(value: Any) -> None:
    shape = getattr(value, "shape", None)
    if shape is None:
        raise TypeError(
            f"loss must return a scalar (0-d) JAX array; it returned {type(value).__name__}"
        )
    if tuple(shape) != ():
        raise ValueError(f"loss must return a scalar (0-d array); it returned shape {tuple(shape)}")
    if not jnp.issubdtype(value.dtype, jnp.floating):
        raise TypeError(f"loss must return a real float scalar; it returned dtype {value.dtype}")


# --------------------------------------------------------------------------------------------
# Evaluation counting (host side)
# --------------------------------------------------------------------------------------------


class _Counter:
    """Counts loss and gradient evaluations from ``jax.debug.callback``s; keeps the first
    non-finite one (kind, free values, step)."""

    def __init__(self):
        self.loss = 0
        self.grad = 0
        self.step = -1
        self.bad: tuple[str, np.ndarray, int] | None = None

    def on_loss(self, x, value):
        self.loss += 1
        if self.bad is None and not np.isfinite(value):
            self.bad = ("loss", np.array(x), self.step)

    def on_grad(self, x, cotangent):
        self.grad += 1
        if self.bad is None and not np.all(np.isfinite(cotangent)):
            self.bad = ("gradient", np.array(x), self.step)


def _probe(counter: _Counter):
    """Identity on the free values whose backward pass reports each gradient evaluation."""

    @jax.custom_vjp
    def probe(x):
        return x

    def fwd(x):
        return x, x

    def bwd(x, ct):
        jax.debug.callback(counter.on_grad, x, ct)
        return (ct,)

    probe.defvjp(fwd, bwd)
    return probe


def _strip_weak_types(tree):
    """Concrete, non-weakly-typed leaves, so the step's output state has the input's types."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), tree)


def _format_params(names, x) -> str:
    return "{" + ", ".join(f"{n!r}: {float(v):.6g}" for n, v in zip(names, x, strict=True)) + "}"


# --------------------------------------------------------------------------------------------
# minimize
# --------------------------------------------------------------------------------------------


def default_optimizer() -> optax.GradientTransformationExtraArgs:
    """``optax.lbfgs`` with a zoom line search of up to 40 trials (optax's default is 20).

    The line search's bracketing phase doubles the trial step, and the first L-BFGS step is the
    bare gradient, so leaving the flat tail of a bound's map (a start on a bound: ∂x/∂u ≈ 1e-6
    of the range) takes about log2(1e6) ≈ 20 doublings before the usual handful of trials.
    An optimiser object: it carries no physical units."""
    return optax.lbfgs(
        linesearch=optax.scale_by_zoom_linesearch(
            max_linesearch_steps=40, initial_guess_strategy="one"
        )
    )


def minimize(
    loss: Callable[[Any], jax.Array],
    params0: Any,
    *,
    free: Mapping[str, tuple[float | None, float | None]],
    optimizer: optax.GradientTransformation | None = None,
    steps: int = 200,
    tol: float = 1e-9,
    constraints: Callable | tuple[Callable, ...] = (),
    penalty: float = 1e2,
    outer_rounds: int = 8,
    progress: bool = True,
) -> TuneResult:
    r"""Minimise ``loss(params)`` over the ``free`` fields of ``params0`` within bounds, subject to
    ``constraints(params) <= 0`` (method, stopping rules and counts: module docstring).

    Args:
        loss: pure JAX function ``loss(params) -> scalar`` (0-d float array; the objective, in
            any unit [loss]), differentiable in the free fields. It is traced once.
        params0: the start, an :class:`equinox.Module` whose fields are float arrays (e.g.
            ``heave2dof.Params.ga_urban_maglev()``); its free fields must be scalars.
        free: dict field name -> ``(lower, upper)`` bounds in the field's units (e.g. [N/m] for
            ``k2``); either may be ``None`` (one-sided or unbounded). Held exactly by the
            reparametrisation of the module docstring. Fields not named are frozen. For the
            package's parameter Modules, bounds that admit a value the class refuses are an
            error before the start (module docstring, "Bounds the parameter class refuses").
        optimizer: optax transformation for the reparametrised problem (default
            ``optax.lbfgs()`` with its zoom line search).
        steps: maximum steps per inner run (per outer round with constraints).
        tol: stopping tolerance [-]: ‖∇_u L_A‖∞ ≤ tol·(1 + |L_A|), relative change of L_A over 5
            steps ≤ tol·(1 + |L_A|); constraint measure V ≤ tol·(1 + |f̃|).
        constraints: callable ``g(params) -> array`` or tuple of them, feasible where every entry
            is ≤ 0 (any shape and units).
        penalty: initial augmented-Lagrangian penalty μ [-] (on the normalised objective, module
            docstring).
        outer_rounds: maximum augmented-Lagrangian rounds (ignored without constraints).
        progress: show a tqdm bar (on stderr) with the loss and ‖∇‖ per step.

    Returns:
        :class:`TuneResult`.

    Raises:
        TypeError / ValueError naming the argument: a ``free`` name that is not a field (the
        fields are listed) or is a static one, lower ≥ upper, a non-scalar free field, a start
        outside its bounds, a ``loss`` that does not return a 0-d float array or is not finite
        at ``params0``; for the package's parameter Modules also a ``params0`` its class
        refuses and bounds that admit a value the class refuses (a finite bound such as
        ``k2 >= -1e5`` for a stiffness that must be > 0, an open side past a sign or range
        limit, a corner of the box past an ordering limit: module docstring, "Bounds the
        parameter class refuses").
    """
    if not callable(loss):
        raise TypeError(f"loss must be callable as loss(params) -> scalar; got {loss!r}")
    fields = _check_params0(params0)
    transforms = _check_free(free, params0, fields)
    _check_bounds_admissible(params0, transforms)
    cons = _check_constraints(constraints)
    _check_options(optimizer, steps, tol, penalty, outer_rounds, progress)
    steps, outer_rounds, tol, penalty = int(steps), int(outer_rounds), float(tol), float(penalty)
    names = tuple(transforms)
    tfs = tuple(transforms[n] for n in names)
    dtype = jnp.result_type(float)
    opt = default_optimizer() if optimizer is None else optimizer

    if isinstance(params0, ParamModule):

        def replace_free(p, x):  # through the constructor: validated when concrete
            return p.replace(**{n: x[i] for i, n in enumerate(names)})

    else:  # a plain equinox Module: no validated replace to call

        def replace_free(p, x):
            return eqx.tree_at(
                lambda q: tuple(getattr(q, n) for n in names),
                p,
                tuple(x[i] for i in range(len(x))),
            )

    x_start = jnp.asarray([t.x0 for t in tfs], dtype=dtype)
    dyn, static = eqx.partition(replace_free(params0, x_start), eqx.is_array)

    def build(x, dyn):
        frozen = jax.tree.map(jax.lax.stop_gradient, dyn)  # frozen fields get no gradient
        return replace_free(eqx.combine(frozen, static), x)

    def x_of(u):
        return jnp.stack([t.forward(u[i]) for i, t in enumerate(tfs)])

    def gvec(p):
        if not cons:
            return jnp.zeros((0,), dtype)
        return jnp.concatenate([jnp.ravel(jnp.asarray(c(p), dtype=dtype)) for c in cons])

    @jax.jit
    def evaluate(x, dyn):
        p = build(x, dyn)
        return loss(p), [jnp.ravel(jnp.asarray(c(p), dtype=dtype)) for c in cons]

    # ---- the start: validates loss and constraints, sets the scales (a counted evaluation)
    loss0, g0_parts = evaluate(x_start, dyn)
    _check_loss_value(loss0)
    loss0 = float(loss0)
    if not math.isfinite(loss0):
        raise ValueError(f"loss(params0) must be finite; got {loss0}")
    sizes = [int(gi.size) for gi in g0_parts]
    n_g = sum(sizes)
    f_scale = abs(loss0) if loss0 != 0 else 1.0
    g_scale = np.ones((0,))
    if n_g:
        # reverse mode, as for the loss: constraints through diffrax's default (reverse-only)
        # adjoint differentiate too
        jac = np.asarray(jax.jacrev(lambda x: gvec(build(x, dyn)))(x_start)).reshape(n_g, -1)
        sens = np.max(np.abs(jac * np.asarray([t.natural_scale() for t in tfs])), axis=1)
        g_scale = np.where(np.isfinite(sens) & (sens > 0), sens, 1.0)
    g_scale_j = jnp.asarray(g_scale, dtype=dtype)

    counter = _Counter()
    counter.loss = 1  # the evaluation at params0 above
    probe = _probe(counter)
    traces = [0]

    def penalised(u, lam, mu, dyn):
        x = probe(x_of(u))
        p = build(x, dyn)
        f = loss(p)
        jax.debug.callback(counter.on_loss, x, f)
        value = f / f_scale
        if n_g:
            g = gvec(p) / g_scale_j
            value = value + jnp.sum(
                0.5 * mu * jnp.maximum(0.0, g + lam / mu) ** 2 - lam**2 / (2 * mu)
            )
        return value

    use_extra = isinstance(opt, optax.GradientTransformationExtraArgs)
    u = jnp.asarray([t.inverse(t.x0) for t in tfs], dtype=dtype)
    try:  # L-BFGS / line searches keep the value and gradient at the accepted point
        state0 = opt.init(u)
        use_state_value = use_extra and all(
            optax.tree_utils.tree_get(state0, key) is not None for key in ("value", "grad")
        )
    except KeyError:
        use_state_value = False

    nat = jnp.asarray([t.natural_scale() for t in tfs], dtype=dtype)
    lower = jnp.asarray([-jnp.inf if t.lo is None else t.lo for t in tfs], dtype=dtype)
    upper = jnp.asarray([jnp.inf if t.hi is None else t.hi for t in tfs], dtype=dtype)

    def step(u, state, lam, mu, dyn):
        traces[0] += 1

        def fun(v):
            return penalised(v, lam, mu, dyn)

        if use_state_value:
            value, grad = optax.value_and_grad_from_state(fun)(u, state=state)
        else:
            value, grad = jax.value_and_grad(fun)(u)
        x, dxdu = jax.jvp(x_of, (u,), (jnp.ones_like(u),))  # T is elementwise: the diagonal
        g = gvec(build(x, dyn)) / g_scale_j
        # projected gradient in natural units (L-BFGS-B's optimality measure): blind to the
        # flatness of T near a bound, zero at an interior minimum or an active bound
        ghat = jnp.where(dxdu != 0, grad / jnp.where(dxdu != 0, dxdu, 1.0), 0.0) * nat
        pg = jnp.max(jnp.abs(x - jnp.clip(x - ghat * nat, lower, upper)) / nat)
        if use_extra:
            updates, new_state = opt.update(grad, state, u, value=value, grad=grad, value_fn=fun)
        else:
            updates, new_state = opt.update(grad, state, u)
        # same types in as out, so that the step never retraces
        new_state = jax.tree.map(lambda new, old: jnp.asarray(new, old.dtype), new_state, state)
        return optax.apply_updates(u, updates), new_state, value, grad, pg, g, x

    step_jit = jax.jit(step)

    lam = jnp.zeros((n_g,), dtype)
    mu = jnp.asarray(penalty, dtype)
    hist_f, hist_g, hist_gn, hist_x = [], [], [], []
    reason, converged, nonfinite = "", False, False
    g0 = np.concatenate([np.asarray(gi) for gi in g0_parts]) if n_g else np.zeros((0,))
    u_last, g_last, x_last = u, g0 / g_scale, np.asarray(x_start)
    V_prev = float(np.max(np.maximum(g0 / g_scale, 0.0), initial=0.0))  # at the start
    k = 0  # global step index (= index into the histories)
    max_rounds = outer_rounds if n_g else 1
    n_rounds = n_restarts = 0

    from tqdm.auto import tqdm

    bar = tqdm(total=steps * max_rounds, desc="tune", unit="step", disable=not progress)
    try:
        for rnd in range(max_rounds):
            n_rounds = rnd + 1
            lam_h, mu_h = np.asarray(lam), float(mu)
            state = _strip_weak_types(opt.init(u))
            window: collections.deque = collections.deque(maxlen=_WINDOW + 1)
            inner_converged = False
            inner_reason = f"max steps ({steps}) reached"
            for _ in range(steps):
                counter.step = k
                u_new, state, value, grad, pg, g, x = step_jit(u, state, lam, mu, dyn)
                value, grad, g, x = float(value), np.asarray(grad), np.asarray(g), np.asarray(x)
                jax.effects_barrier()
                finite_here = math.isfinite(value) and bool(np.all(np.isfinite(grad)))
                if finite_here:  # record iterate u_k
                    u_last, g_last, x_last = u, g, x
                    gn = float(np.max(np.abs(grad)))
                    pen = 0.0
                    if n_g:
                        pen = float(
                            np.sum(
                                0.5 * mu_h * np.maximum(0.0, g + lam_h / mu_h) ** 2
                                - lam_h**2 / (2 * mu_h)
                            )
                        )
                    f_k = (value - pen) * f_scale
                    hist_f.append(f_k)
                    hist_g.append(_per_constraint_max(g * g_scale, sizes))
                    hist_gn.append(gn)
                    hist_x.append(x)
                    post = {"loss": f"{f_k:.6g}", "grad": f"{gn:.2e}"}
                    if n_g:
                        post["viol"] = f"{max(0.0, float(np.max(g * g_scale))):.2e}"
                        post["round"] = rnd
                    bar.set_postfix(post, refresh=False)
                    bar.update(1)
                if counter.bad is not None or not finite_here:
                    if counter.bad is not None:
                        kind, x_bad, k_bad = counter.bad
                    else:
                        kind = "loss" if not math.isfinite(value) else "gradient"
                        x_bad, k_bad = x, k
                    reason = (
                        f"non-finite {kind} at step {k_bad}: params {_format_params(names, x_bad)}"
                    )
                    nonfinite = True
                    break
                k += 1
                tol_k = tol * (1.0 + abs(value))
                window.append(value)
                small_grad = gn <= tol_k
                stalled = len(window) == window.maxlen and max(window) - min(window) <= tol_k
                if small_grad or stalled:
                    if float(pg) <= math.sqrt(tol) * (1.0 + abs(value)):
                        inner_converged = True
                        inner_reason = (
                            f"gradient ‖∇L‖∞ = {gn:.3g} <= tol·(1 + |L|) at step {k - 1}"
                            if small_grad
                            else f"relative change of L <= tol over {_WINDOW} steps at step {k - 1}"
                        )
                        break
                    # tiny u-gradient or no progress, yet the projected x-gradient says a field
                    # should move inwards: it sits in the flat tail of its bound's map (a start
                    # on a bound), where L-BFGS curvature pairs are unreliable; restart its memory
                    state = _strip_weak_types(opt.init(u_new))
                    window.clear()
                    n_restarts += 1
                u = u_new
            u = u_last
            if nonfinite:
                break
            if not n_g:
                converged = inner_converged
                reason = f"converged: {inner_reason}" if converged else inner_reason
                break
            # ---- augmented-Lagrangian update from the constraints at this round's result
            V = float(np.max(np.abs(np.maximum(g_last, -lam_h / mu_h))))
            lam = jnp.asarray(np.maximum(0.0, lam_h + mu_h * g_last), dtype)
            f_norm = hist_f[-1] / f_scale if hist_f else loss0 / f_scale
            v_tol = tol * (1.0 + abs(f_norm))
            if inner_converged and V <= v_tol:
                converged = True
                reason = (
                    f"converged: {inner_reason}; constraints satisfied (V = {V:.2g}) "
                    f"after {n_rounds} outer round(s)"
                )
                break
            # "shrank enough": by the classic factor, and fast enough to reach the tolerance in
            # the rounds left at the current rate
            rounds_left = max_rounds - 1 - rnd
            needed = (v_tol / V) ** (1.0 / rounds_left) if rounds_left and V > 0 else 1.0
            if V > min(_SHRINK, needed) * V_prev:
                mu = jnp.asarray(min(mu_h * _MU_GROWTH, _MU_MAX), dtype)
            V_prev = V
            if not inner_converged:
                reason = f"{inner_reason} in outer round {rnd}; constraint measure V = {V:.2g}"
            else:
                reason = (
                    f"max steps: outer_rounds = {outer_rounds} used; constraint measure "
                    f"V = {V:.2g} > tol"
                )
    finally:
        bar.close()

    if nonfinite:
        warnings.warn(f"tune.minimize stopped: {reason}", RuntimeWarning, stacklevel=2)

    x_final = jnp.asarray(x_last, dtype=dtype)  # exactly the last recorded iterate
    try:
        params = build(x_final, dyn)  # concrete: the class's checks run
    except ValueError as e:
        raise ValueError(
            f"tune.minimize: the tuned params {_format_params(names, x_last)} are refused by "
            f"{_class_name(params0)} ({e}); the bounds admit it (a value refused inside the "
            f"bounds or past the open-side probe, module docstring); run stopped: {reason}"
        ) from e
    f_final, g_final = evaluate(x_final, dyn)
    counter.loss += 1
    jax.effects_barrier()
    g_final = np.concatenate([np.asarray(gi) for gi in g_final]) if n_g else np.zeros((0,))
    n_c = len(cons)
    return TuneResult(
        params=params,
        loss=float(f_final),
        loss_history=np.asarray(hist_f, dtype=float),
        constraint_history=np.asarray(hist_g, dtype=float).reshape(len(hist_f), n_c),
        grad_norm_history=np.asarray(hist_gn, dtype=float),
        param_history={
            n: np.asarray([xk[i] for xk in hist_x], dtype=float) for i, n in enumerate(names)
        },
        n_loss_evals=int(counter.loss),
        n_grad_evals=int(counter.grad),
        n_outer_rounds=n_rounds,
        n_traces=traces[0],
        n_restarts=n_restarts,
        reason=reason,
        converged=converged,
        constraints=_per_constraint_max(g_final, sizes),
        multipliers=np.asarray(lam) * f_scale / g_scale if n_g else np.zeros((0,)),
    )


def _per_constraint_max(g: np.ndarray, sizes: list[int]) -> np.ndarray:
    """Max entry of each constraint's block of the flat vector ``g`` (-inf for an empty one)."""
    out, i = [], 0
    for n in sizes:
        out.append(float(np.max(g[i : i + n])) if n else -math.inf)
        i += n
    return np.asarray(out, dtype=float)
