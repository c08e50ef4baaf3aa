r""":func:`minimize` and its steps: argument checks, the start (validation and scales), the ONE
compiled step, the inner optax runs inside the augmented-Lagrangian rounds, and the result
(method: the package docstring). No physical units beyond the user's: f in [loss], g in [g].
"""

from __future__ import annotations

import collections
import math
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ._free import (
    check_bounds_admissible,
    check_free,
    check_params0,
    class_name,
    paths_from_where,
)
from ._objective import Objective
from ._options import check_constraints, check_loss_value, check_options
from .result import TuneResult

__all__ = ["minimize", "default_optimizer"]

_MU_MAX = 1e8
_MU_GROWTH = 4.0
_SHRINK = 0.25  # V must fall below this fraction of the last round's, or mu grows
_WINDOW = 5  # steps over which the relative change of L_A is measured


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


def _strip_weak_types(tree):
    """Concrete, non-weakly-typed leaves, so the step's output state has the input's types."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), tree)


def _format_params(names, x) -> str:
    return "{" + ", ".join(f"{n!r}: {float(v):.6g}" for n, v in zip(names, x, strict=True)) + "}"


def _per_constraint_max(g: np.ndarray, sizes: list[int]) -> np.ndarray:
    """Max entry of each constraint's block of the flat vector ``g`` (-inf for an empty one)."""
    out, i = [], 0
    for n in sizes:
        out.append(float(np.max(g[i : i + n])) if n else -math.inf)
        i += n
    return np.asarray(out, dtype=float)


def _free_from_where(free, where, bounds, params0) -> Mapping:
    """``free`` as given, or built from ``where=`` and ``bounds=`` (same order)."""
    if where is None:
        if bounds is not None:
            raise TypeError("bounds= goes with where=; with free= give the bounds in free")
        return free
    if free is not None:
        raise TypeError("give either free= (paths -> bounds) or where= with bounds=, not both")
    paths = paths_from_where(where, params0)
    if not isinstance(bounds, tuple | list) or len(bounds) != len(paths):
        raise TypeError(
            f"bounds must be a sequence of {len(paths)} (lower, upper) pairs, one per field "
            f"where= selects ({', '.join(paths)}), in the same order; got {bounds!r}"
        )
    return dict(zip(paths, bounds, strict=True))


class _Start:
    """The evaluation at ``params0``: checks the loss, sets the scales (a counted evaluation)."""

    def __init__(self, obj: Objective):
        evaluate = jax.jit(obj.evaluate)
        loss0, g0_parts, _ = evaluate(obj.x_start, obj.dyn)
        check_loss_value(loss0)
        loss0 = float(loss0)
        if not math.isfinite(loss0):
            raise ValueError(f"loss(params0) must be finite; got {loss0}")
        self.evaluate, self.loss0 = evaluate, loss0
        self.sizes = [int(gi.size) for gi in g0_parts]
        self.n_g = sum(self.sizes)
        obj.f_scale = abs(loss0) if loss0 != 0 else 1.0
        self.g_scale = np.ones((0,))
        if self.n_g:
            # in the run's mode, as for the loss: reverse-only solves (diffrax's default
            # adjoint) and forward-only ones (diffrax.ForwardMode) both differentiate
            jac = np.asarray(obj.g_jacobian(obj.x_start)).reshape(self.n_g, -1)
            sens = np.max(np.abs(jac * np.asarray([t.natural_scale() for t in obj.tfs])), axis=1)
            self.g_scale = np.where(np.isfinite(sens) & (sens > 0), sens, 1.0)
        obj.g_scale = jnp.asarray(self.g_scale, dtype=obj.dtype)
        self.g0 = np.concatenate([np.asarray(g) for g in g0_parts]) if self.n_g else np.zeros(0)
        # the evaluation at params0 above, and with has_aux the loss inside the scaling Jacobian
        obj.counter.loss = 2 if (obj.has_aux and self.n_g) else 1


def _make_step(obj: Objective, opt, traces: list) -> tuple[Callable, jax.Array]:
    """The compiled step ``(u, state, λ, μ, dyn) -> (u_next, state, L_A, ∇L_A, pg, g̃, x)``
    and whether the optimiser's state carries the value and gradient (package docstring)."""
    use_extra = isinstance(opt, optax.GradientTransformationExtraArgs)
    u0 = jnp.asarray([t.inverse(t.x0) for t in obj.tfs], dtype=obj.dtype)
    try:  # L-BFGS / line searches keep the value and gradient at the accepted point
        state0 = opt.init(u0)
        use_state_value = use_extra and all(
            optax.tree_utils.tree_get(state0, key) is not None for key in ("value", "grad")
        )
    except KeyError:
        use_state_value = False
    tfs, dtype = obj.tfs, obj.dtype
    nat = jnp.asarray([t.natural_scale() for t in tfs], dtype=dtype)
    lower = jnp.asarray([-jnp.inf if t.lo is None else t.lo for t in tfs], dtype=dtype)
    upper = jnp.asarray([jnp.inf if t.hi is None else t.hi for t in tfs], dtype=dtype)

    def step(u, state, lam, mu, dyn):
        traces[0] += 1
        fun = obj.penalised(lam, mu, dyn)
        if use_state_value:
            value, grad = optax.value_and_grad_from_state(fun)(u, state=state)
        else:
            value, grad = jax.value_and_grad(fun)(u)
        x, dxdu = jax.jvp(obj.x_of, (u,), (jnp.ones_like(u),))  # T is elementwise: the diagonal
        g = obj.g_at(x, dyn) / obj.g_scale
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

    return jax.jit(step), u0


class _Loop:
    """The Python loop around the compiled step: inner optax runs inside augmented-Lagrangian
    rounds, histories, stopping tests, the tqdm bar (package docstring)."""

    def __init__(self, obj: Objective, start: _Start, opt, steps, tol, penalty, outer_rounds):
        self.obj, self.start, self.opt = obj, start, opt
        self.steps, self.tol, self.outer_rounds = steps, tol, outer_rounds
        self.traces = [0]
        self.step_jit, u0 = _make_step(obj, opt, self.traces)
        n_g = start.n_g
        self.n_g = n_g
        self.lam = jnp.zeros((n_g,), obj.dtype)
        self.mu = jnp.asarray(penalty, obj.dtype)
        self.hist_f, self.hist_g, self.hist_gn, self.hist_x = [], [], [], []
        self.reason, self.converged, self.nonfinite = "", False, False
        self.u = u0
        self.u_last, self.g_last = u0, start.g0 / start.g_scale
        self.x_last = np.asarray(obj.x_start)
        self.V_prev = float(np.max(np.maximum(start.g0 / start.g_scale, 0.0), initial=0.0))
        self.k = 0  # global step index (= index into the histories)
        self.max_rounds = outer_rounds if n_g else 1
        self.n_rounds = self.n_restarts = 0

    def run(self, progress: bool) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(
            total=self.steps * self.max_rounds, desc="tune", unit="step", disable=not progress
        )
        try:
            for rnd in range(self.max_rounds):
                self.n_rounds = rnd + 1
                lam_h, mu_h = np.asarray(self.lam), float(self.mu)
                inner_converged, inner_reason = self._inner(rnd, lam_h, mu_h)
                if self.nonfinite:
                    break
                if not self.n_g:
                    self.converged = inner_converged
                    self.reason = f"converged: {inner_reason}" if inner_converged else inner_reason
                    break
                if self._outer_update(rnd, lam_h, mu_h, inner_converged, inner_reason):
                    break
        finally:
            self.bar.close()

    def _record(self, value, grad, g, x, rnd, lam_h, mu_h) -> float:
        """Record iterate u_k; returns ‖∇_u L_A‖∞."""
        scale = self.start.g_scale
        gn = float(np.max(np.abs(grad)))
        pen = 0.0
        if self.n_g:
            pen = float(
                np.sum(0.5 * mu_h * np.maximum(0.0, g + lam_h / mu_h) ** 2 - lam_h**2 / (2 * mu_h))
            )
        f_k = (value - pen) * self.obj.f_scale
        self.hist_f.append(f_k)
        self.hist_g.append(_per_constraint_max(g * scale, self.start.sizes))
        self.hist_gn.append(gn)
        self.hist_x.append(x)
        post = {"loss": f"{f_k:.6g}", "grad": f"{gn:.2e}"}
        if self.n_g:
            post["viol"] = f"{max(0.0, float(np.max(g * scale))):.2e}"
            post["round"] = rnd
        self.bar.set_postfix(post, refresh=False)
        self.bar.update(1)
        return gn

    def _inner(self, rnd, lam_h, mu_h) -> tuple[bool, str]:
        """One inner optax run from the current u with a fresh optimiser state."""
        obj, counter, tol = self.obj, self.obj.counter, self.tol
        state = _strip_weak_types(self.opt.init(self.u))
        window: collections.deque = collections.deque(maxlen=_WINDOW + 1)
        inner_reason = f"max steps ({self.steps}) reached"
        u = self.u
        for _ in range(self.steps):
            counter.step = self.k
            u_new, state, value, grad, pg, g, x = self.step_jit(
                u, state, self.lam, self.mu, obj.dyn
            )
            value, grad, g, x = float(value), np.asarray(grad), np.asarray(g), np.asarray(x)
            jax.effects_barrier()
            finite_here = math.isfinite(value) and bool(np.all(np.isfinite(grad)))
            if finite_here:
                self.u_last, self.g_last, self.x_last = u, g, x
                gn = self._record(value, grad, g, x, rnd, lam_h, mu_h)
            if counter.bad is not None or not finite_here:
                if counter.bad is not None:
                    kind, x_bad, k_bad = counter.bad
                else:
                    kind = "loss" if not math.isfinite(value) else "gradient"
                    x_bad, k_bad = x, self.k
                self.reason = (
                    f"non-finite {kind} at step {k_bad}: params {_format_params(obj.paths, x_bad)}"
                )
                self.nonfinite = True
                break
            self.k += 1
            tol_k = tol * (1.0 + abs(value))
            window.append(value)
            small_grad = gn <= tol_k
            stalled = len(window) == window.maxlen and max(window) - min(window) <= tol_k
            if small_grad or stalled:
                if float(pg) <= math.sqrt(tol) * (1.0 + abs(value)):
                    inner_reason = (
                        f"gradient ‖∇L‖∞ = {gn:.3g} <= tol·(1 + |L|) at step {self.k - 1}"
                        if small_grad
                        else f"relative change of L <= tol over {_WINDOW} steps at step "
                        f"{self.k - 1}"
                    )
                    self.u = self.u_last
                    return True, inner_reason
                # tiny u-gradient or no progress, yet the projected x-gradient says a field
                # should move inwards: it sits in the flat tail of its bound's map (a start on a
                # bound), where L-BFGS curvature pairs are unreliable; restart its memory
                state = _strip_weak_types(self.opt.init(u_new))
                window.clear()
                self.n_restarts += 1
            u = u_new
        self.u = self.u_last
        return False, inner_reason

    def _outer_update(self, rnd, lam_h, mu_h, inner_converged, inner_reason) -> bool:
        """The augmented-Lagrangian update from the constraints at this round's result; True
        when the run has converged."""
        dtype, tol, g_last = self.obj.dtype, self.tol, self.g_last
        V = float(np.max(np.abs(np.maximum(g_last, -lam_h / mu_h))))
        self.lam = jnp.asarray(np.maximum(0.0, lam_h + mu_h * g_last), dtype)
        f_scale = self.obj.f_scale
        f_norm = self.hist_f[-1] / f_scale if self.hist_f else self.start.loss0 / f_scale
        v_tol = tol * (1.0 + abs(f_norm))
        if inner_converged and V <= v_tol:
            self.converged = True
            self.reason = (
                f"converged: {inner_reason}; constraints satisfied (V = {V:.2g}) "
                f"after {self.n_rounds} outer round(s)"
            )
            return True
        # "shrank enough": by the classic factor, and fast enough to reach the tolerance in the
        # rounds left at the current rate
        rounds_left = self.max_rounds - 1 - rnd
        needed = (v_tol / V) ** (1.0 / rounds_left) if rounds_left and V > 0 else 1.0
        if V > min(_SHRINK, needed) * self.V_prev:
            self.mu = jnp.asarray(min(mu_h * _MU_GROWTH, _MU_MAX), dtype)
        self.V_prev = V
        if not inner_converged:
            self.reason = f"{inner_reason} in outer round {rnd}; constraint measure V = {V:.2g}"
        else:
            self.reason = (
                f"max steps: outer_rounds = {self.outer_rounds} used; constraint measure "
                f"V = {V:.2g} > tol"
            )
        return False


def _result(obj: Objective, start: _Start, loop: _Loop) -> TuneResult:
    """The returned :class:`TuneResult`: the last recorded iterate, validated (concrete)."""
    if loop.nonfinite:
        warnings.warn(f"tune.minimize stopped: {loop.reason}", RuntimeWarning, stacklevel=3)
    x_final = jnp.asarray(loop.x_last, dtype=obj.dtype)  # exactly the last recorded iterate
    try:
        params = obj.build(x_final, obj.dyn)  # concrete: the classes' checks run
    except ValueError as e:
        raise ValueError(
            f"tune.minimize: the tuned params {_format_params(obj.paths, loop.x_last)} are "
            f"refused by {class_name(obj.params0)} ({e}); the bounds admit it (a value refused "
            "inside the bounds or past the open-side probe, package docstring); run stopped: "
            f"{loop.reason}"
        ) from e
    f_final, g_final, aux = start.evaluate(x_final, obj.dyn)
    obj.counter.loss += 1
    jax.effects_barrier()
    n_g, sizes = start.n_g, start.sizes
    g_final = np.concatenate([np.asarray(gi) for gi in g_final]) if n_g else np.zeros((0,))
    n_hist = len(loop.hist_f)
    return TuneResult(
        params=params,
        loss=float(f_final),
        loss_history=np.asarray(loop.hist_f, dtype=float),
        constraint_history=np.asarray(loop.hist_g, dtype=float).reshape(n_hist, len(obj.cons)),
        grad_norm_history=np.asarray(loop.hist_gn, dtype=float),
        param_history={
            n: np.asarray([xk[i] for xk in loop.hist_x], dtype=float)
            for i, n in enumerate(obj.paths)
        },
        n_loss_evals=int(obj.counter.loss),
        n_grad_evals=int(obj.counter.grad),
        n_outer_rounds=loop.n_rounds,
        n_traces=loop.traces[0],
        n_restarts=loop.n_restarts,
        reason=loop.reason,
        converged=loop.converged,
        constraints=_per_constraint_max(g_final, sizes),
        multipliers=np.asarray(loop.lam) * obj.f_scale / start.g_scale if n_g else np.zeros(0),
        aux=aux if obj.has_aux else None,
    )


def minimize(
    loss: Callable[[Any], Any],
    params0: Any,
    *,
    free: Mapping[str, tuple[float | None, float | None]] | None = None,
    where: Callable[[Any], Any] | None = None,
    bounds: Any = None,
    optimizer: optax.GradientTransformation | None = None,
    steps: int = 200,
    tol: float = 1e-9,
    constraints: Callable | tuple[Callable, ...] = (),
    penalty: float = 1e2,
    outer_rounds: int = 8,
    has_aux: bool = False,
    mode: str = "reverse",
    progress: bool = True,
) -> TuneResult:
    r"""Minimise ``loss(params)`` over the ``free`` fields of ``params0`` within bounds, subject to
    ``constraints(params) <= 0`` (method, stopping rules and counts: package docstring).

    Args:
        loss: pure JAX function ``loss(params) -> scalar`` (0-d float array; the objective, in
            any unit [loss]), differentiable in the free fields; with ``has_aux=True``
            ``loss(params) -> (scalar, aux)``, aux any pytree. It is traced once per use.
        params0: the start, an :class:`equinox.Module` whose fields are float arrays (e.g.
            ``heave2dof.Params.ga_urban_maglev()``), or a dict/tuple/NamedTuple of parameters
            (e.g. ``{"H": 1e14, "mu": 1.0}`` for arguments of a design function that are no
            model's fields); its free fields must be scalars.
        free: dict dotted path -> ``(lower, upper)`` bounds in the field's units (e.g.
            ``{"k2": (1e5, 1e6)}`` [N/m], ``{"controller.K_z": (1e4, 1e6)}``: a field of a nested
            Module); either bound may be ``None`` (one-sided or unbounded). Held exactly by the
            reparametrisation of the package docstring. Fields not named are frozen. Where a
            parameter Module is on a path, bounds that admit a value its class refuses are an
            error before the start (package docstring, "Bounds the parameter class refuses").
        where: instead of ``free``: a selector ``lambda p: (p.suspension.k2, p.c2)`` (as in
            ``equinox.tree_at``) picking the free fields, with ``bounds`` the ``(lower, upper)``
            pairs in the same order; the same as the equivalent ``free`` dict.
        bounds: with ``where``: a sequence of ``(lower, upper)`` pairs, one per selected field.
        optimizer: optax transformation for the reparametrised problem (default
            ``optax.lbfgs()`` with its zoom line search).
        steps: maximum steps per inner run (per outer round with constraints).
        tol: stopping tolerance [-]: ‖∇_u L_A‖∞ ≤ tol·(1 + |L_A|), relative change of L_A over 5
            steps ≤ tol·(1 + |L_A|); constraint measure V ≤ tol·(1 + |f̃|).
        constraints: callable ``g(params) -> array`` or tuple of them — ``g(params, aux)`` with
            ``has_aux=True`` — feasible where every entry is ≤ 0 (any shape and units).
        penalty: initial augmented-Lagrangian penalty μ [-] (on the normalised objective,
            package docstring).
        outer_rounds: maximum augmented-Lagrangian rounds (ignored without constraints).
        has_aux: the loss returns ``(value, aux)`` and every constraint is called
            ``g(params, aux)`` (an explicit flag, as ``jax.grad``'s, not introspection); the
            final aux is :attr:`TuneResult.aux`.
        mode: ``"reverse"`` (``jax.value_and_grad``) or ``"forward"`` (``jax.jacfwd``: one pass
            with one tangent per free field; for few free fields and a long diffrax solve, which
            must then use ``diffrax.ForwardMode()``), package docstring "Forward mode".
        progress: show a tqdm bar (on stderr) with the loss and ‖∇‖ per step.

    Returns:
        :class:`TuneResult`.

    Raises:
        TypeError / ValueError naming the argument: a ``free`` path that does not exist (the
        fields at the failing level are listed) or is a static field, lower ≥ upper, a
        non-scalar free field, a start outside its bounds, ``where`` without ``bounds`` of its
        length or with ``free``, a ``loss`` that does not return a 0-d float array (a pair
        with ``has_aux``) or is not finite at ``params0``, an unknown ``mode``; for the
        package's parameter Modules also a ``params0`` its class refuses and bounds that admit
        a value the class refuses (package docstring, "Bounds the parameter class refuses").
    """
    if not callable(loss):
        raise TypeError(f"loss must be callable as loss(params) -> scalar; got {loss!r}")
    check_params0(params0)
    free = _free_from_where(free, where, bounds, params0)
    transforms = check_free(free, params0)
    check_bounds_admissible(params0, transforms)
    cons = check_constraints(constraints, bool(has_aux))
    check_options(optimizer, steps, tol, penalty, outer_rounds, progress, has_aux, mode)
    steps, outer_rounds, tol, penalty = int(steps), int(outer_rounds), float(tol), float(penalty)
    paths = tuple(transforms)
    obj = Objective(
        loss, params0, paths, tuple(transforms[n] for n in paths), cons, bool(has_aux), mode
    )
    start = _Start(obj)
    opt = default_optimizer() if optimizer is None else optimizer
    loop = _Loop(obj, start, opt, steps, tol, penalty, outer_rounds)
    loop.run(progress)
    return _result(obj, start, loop)
