r"""The objective of :func:`maglev_jax.tune.minimize` as functions of the free values: the
parameters rebuilt from x (frozen fields without gradient), the loss and the constraints (with
``has_aux``: ``g(params, aux)`` from the same evaluation), the augmented Lagrangian L_A(u) and
its gradient by reverse mode (``jax.value_and_grad``) or forward mode (``jax.jacfwd`` inside a
``custom_jvp``, package docstring "Forward mode"). Evaluation counting lives here too. No
physical units: f in the loss's unit [loss], g in the constraints' units [g], u dimensionless.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._free import replace_paths
from ._options import check_loss_value
from ._transforms import Transform

__all__ = ["Counter", "Objective"]


class Counter:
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


def _probe(counter: Counter):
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


@dataclasses.dataclass
class Objective:
    """Everything the run evaluates, built once per :func:`minimize` call."""

    loss: Callable
    params0: Any
    paths: tuple[str, ...]
    tfs: tuple[Transform, ...]
    cons: tuple[Callable, ...]
    has_aux: bool
    mode: str
    counter: Counter = dataclasses.field(default_factory=Counter)
    f_scale: float = 1.0
    g_scale: Any = None  # (n_g,) jnp array, set by the start

    def __post_init__(self):
        self.dtype = jnp.result_type(float)
        self.x_start = jnp.asarray([t.x0 for t in self.tfs], dtype=self.dtype)
        self.dyn, self.static = eqx.partition(
            self.replace_free(self.params0, self.x_start), eqx.is_array
        )
        self.probe = _probe(self.counter)

    # ---- parameters from the free values
    def replace_free(self, p, x):
        """``p`` with the free paths set to ``x``, validated where concrete (``_free``)."""
        return replace_paths(p, {n: x[i] for i, n in enumerate(self.paths)})

    def build(self, x, dyn):
        frozen = jax.tree.map(jax.lax.stop_gradient, dyn)  # frozen fields get no gradient
        return self.replace_free(eqx.combine(frozen, self.static), x)

    def x_of(self, u):
        return jnp.stack([t.forward(u[i]) for i, t in enumerate(self.tfs)])

    # ---- loss and constraints
    def call_loss(self, p):
        """``(f, aux)`` (aux None without ``has_aux``)."""
        out = self.loss(p)
        if self.has_aux:
            check_loss_value(out, has_aux=True)  # at trace time: the pair's structure
            return out
        return out, None

    def g_parts(self, p, aux):
        args = (p, aux) if self.has_aux else (p,)
        return [jnp.ravel(jnp.asarray(c(*args), dtype=self.dtype)) for c in self.cons]

    def gvec(self, p, aux=None):
        if not self.cons:
            return jnp.zeros((0,), self.dtype)
        return jnp.concatenate(self.g_parts(p, aux))

    def fg(self, x, dyn):
        """(f, g, aux) at free values ``x``: one loss evaluation shared by the constraints."""
        p = self.build(x, dyn)
        f, aux = self.call_loss(p)
        return f, self.gvec(p, aux), aux

    def evaluate(self, x, dyn):
        """(f, [g per constraint], aux), for the start and the result (jitted by the caller)."""
        p = self.build(x, dyn)
        f, aux = self.call_loss(p)
        return f, self.g_parts(p, aux), aux

    def g_jacobian(self, x):
        """∂g/∂x at ``x`` (n_g, n), by the run's mode: for the constraint scales."""
        if self.has_aux:
            fun = lambda v: self.fg(v, self.dyn)[1]  # noqa: E731
        else:
            fun = lambda v: self.gvec(self.build(v, self.dyn))  # noqa: E731
        jac = jax.jacfwd if self.mode == "forward" else jax.jacrev
        return jac(fun)(x)

    def g_at(self, x, dyn):
        """The constraints at an accepted iterate, for the multiplier update. With
        ``has_aux`` they need the aux, so the loss is evaluated (and counted) once more."""
        if self.has_aux and self.cons:
            f, g, _ = self.fg(x, dyn)
            jax.debug.callback(self.counter.on_loss, x, f)
            return g
        return self.gvec(self.build(x, dyn))

    # ---- the augmented Lagrangian L_A(u)
    def augmented(self, f, g, lam, mu):
        value = f / self.f_scale
        if self.cons:
            g = g / self.g_scale
            value = value + jnp.sum(
                0.5 * mu * jnp.maximum(0.0, g + lam / mu) ** 2 - lam**2 / (2 * mu)
            )
        return value

    def penalised(self, lam, mu, dyn) -> Callable:
        """u -> L_A(u), differentiable by ``jax.grad`` (and ``jax.linearize``) in either mode."""
        if self.mode == "forward":
            return self._penalised_forward(lam, mu, dyn)

        def fun(u):
            x = self.probe(self.x_of(u))
            p = self.build(x, dyn)
            f, aux = self.call_loss(p)
            jax.debug.callback(self.counter.on_loss, x, f)
            return self.augmented(f, self.gvec(p, aux) if self.cons else None, lam, mu)

        return fun

    def _penalised_forward(self, lam, mu, dyn) -> Callable:
        """L_A with a ``custom_jvp`` whose rule gets ∂f/∂u and ∂g/∂u from ONE ``jax.jacfwd``
        pass (n tangents through the loss's computation) and contracts them with ∂L_A/∂(f, g):
        reverse-mode callers (optax's line search, ``jax.value_and_grad``) then transpose only
        that last linear map, so nothing is ever differentiated in reverse mode."""

        def values(u):
            x = self.x_of(u)
            f, g, _ = self.fg(x, dyn)
            return (f, g), (f, g, x)

        @jax.custom_jvp
        def fun(u):
            (f, g), _ = values(u)
            jax.debug.callback(self.counter.on_loss, self.x_of(u), f)
            return self.augmented(f, g, lam, mu)

        @fun.defjvp
        def fun_jvp(primals, tangents):
            (u,), (du,) = primals, tangents
            (df, dg), (f, g, x) = jax.jacfwd(values, has_aux=True)(u)
            value, (a_f, a_g) = jax.value_and_grad(self.augmented, argnums=(0, 1))(f, g, lam, mu)
            grad = a_f * df + (a_g @ dg if self.cons else 0.0)
            jax.debug.callback(self.counter.on_loss, x, f)
            jax.debug.callback(self.counter.on_grad, x, grad)
            return value, jnp.dot(grad, du)

        return fun
