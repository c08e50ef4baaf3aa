r"""Time-domain simulation of nonlinear models with diffrax.

A model exposes ``vector_field(t, y, args) -> dy/dt`` and optionally ``outputs(t, y, args) ->
dict`` (docs/ARCHITECTURE.md). :func:`simulate` wraps ``diffrax.diffeqsolve`` and returns a
:class:`Trajectory` with the saved times and states, the named outputs evaluated at the saved
times, solver statistics and the result code.

Recompilation: ``simulate`` is compiled with ``equinox.filter_jit``. Everything that is an array —
the initial state, ``t1``, the save times, ``rtol``/``atol`` and every array inside ``args`` (model
parameters, guideway profiles), with Python floats in ``args`` and ``y0`` converted to arrays
here — is a traced input, so new values do not recompile. Python callables and the solver are
static (compiled once per object), as are the number of save times and ``max_steps``.

Errors (the house's third tier): with ``throw=True`` a failed solve raises at run time (diffrax's
``EquinoxRuntimeError`` with the reason, e.g. ``max_steps`` reached); with ``throw=False`` the
failure is reported in :attr:`Trajectory.result` / :attr:`Trajectory.ok` and the states after the
failure are ``inf`` — check ``ok`` before using them. Under ``vmap`` use ``throw=False`` and
inspect ``ok`` per case.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ._checks import check_positive, is_concrete

__all__ = ["simulate", "Trajectory"]


class Trajectory(eqx.Module):
    """The result of :func:`simulate` (a ``diffrax.diffeqsolve`` solution; fields below)."""

    ts: jax.Array
    """Saved times ``(n_save,)`` [s]."""
    ys: Any
    """Saved states ``(n_save, n_states)`` (or the pytree of the state), in the model's state
    units (e.g. [m], [m/s])."""
    outputs: dict
    """``{name: (n_save, ...)}`` from the model's ``outputs`` function (empty if none), each in
    its own unit as the model documents it (e.g. [m/s²])."""
    stats: dict
    """Solver statistics: step counts [-] (``num_steps``, ``num_accepted_steps``,
    ``num_rejected_steps``)."""
    result: Any
    """diffrax's result code (``diffrax.RESULTS``; ``event_occurred`` when an ``event`` ended the
    solve); no physical units."""
    event_time: jax.Array = eqx.field(default_factory=lambda: jnp.asarray(jnp.nan))
    """The time the ``event`` function crossed zero [s] (NaN without an event or if it never
    crossed)."""
    event_state: Any = None
    """The state at ``event_time``, in the state's units (e.g. [m], [m/s]; NaN like it)."""

    @property
    def ok(self) -> jax.Array:
        """True where the solve succeeded (an ``event`` ending it counts as success)."""
        return (self.result == diffrax.RESULTS.successful) | (
            self.result == diffrax.RESULTS.event_occurred
        )


@eqx.filter_jit
def _solve(
    vector_field,
    outputs_fn,
    solver,
    y0,
    t0,
    t1,
    dt0,
    ts,
    args,
    rtol,
    atol,
    jump_ts,
    max_steps,
    throw,
    adjoint,
    event,
):
    controller = diffrax.PIDController(rtol=rtol, atol=atol)
    if jump_ts is not None:
        controller = diffrax.ClipStepSizeController(controller, jump_ts=jump_ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field),
        solver,
        t0,
        t1,
        dt0,
        y0,
        args=args,
        saveat=diffrax.SaveAt(ts=ts, t1=event is not None),
        stepsize_controller=controller,
        max_steps=max_steps,
        throw=throw,
        adjoint=adjoint,
        event=None
        if event is None
        else diffrax.Event(
            lambda t, y, args, **kw: event(t, y, args),
            root_finder=optx.Newton(rtol=1e-10, atol=1e-12),
        ),
    )
    sol_ts, sol_ys = sol.ts, sol.ys
    t_event, y_event = jnp.asarray(jnp.nan, ts.dtype), None
    if event is not None:
        # diffrax writes the event (the t1 save) into the first slot after the last save time
        # reached; keep the caller's save times, inf beyond the event
        n = ts.shape[0]
        fired = sol.event_mask if not isinstance(sol.event_mask, bool) else jnp.asarray(False)
        finite = jnp.isfinite(sol_ts)
        k = jnp.argmax(jnp.where(finite, sol_ts, -jnp.inf))
        t_event = jnp.where(fired, sol_ts[k], jnp.nan)
        y_event = jax.tree.map(lambda y: jnp.where(fired, y[k], jnp.nan), sol_ys)
        keep = (jnp.arange(n) < k) | ~fired
        sol_ts = ts
        sol_ys = jax.tree.map(
            lambda y: jnp.where(keep.reshape((n,) + (1,) * (y.ndim - 1)), y[:n], jnp.inf), sol_ys
        )
    outs = {}
    if outputs_fn is not None:
        outs = jax.vmap(lambda t, y: outputs_fn(t, y, args))(sol_ts, sol_ys)
    stats = {k: sol.stats[k] for k in ("num_steps", "num_accepted_steps", "num_rejected_steps")}
    return Trajectory(sol_ts, sol_ys, outs, stats, sol.result, t_event, y_event)


def _float_to_array(x):
    if isinstance(x, float | np.floating) or (isinstance(x, np.ndarray) and x.dtype.kind == "f"):
        return jnp.asarray(x, dtype=jnp.result_type(float))
    return x


def simulate(
    vector_field: Callable,
    y0,
    t1,
    *,
    args=None,
    t0=0.0,
    dt0=None,
    saveat=None,
    n_save: int | None = None,
    outputs: Callable | None = None,
    solver=None,
    rtol=1e-6,
    atol=1e-9,
    max_steps: int = 100_000,
    jump_ts=None,
    throw: bool = True,
    adjoint=None,
    event: Callable | None = None,
) -> Trajectory:
    r"""Integrate :math:`\dot y = f(t, y, \text{args})` from ``t0`` to ``t1`` with diffrax.

    Arguments:
        vector_field: ``f(t, y, args)`` (a model's ``vector_field``).
        y0: initial state.
        t1: end time [s] (> t0).
        args: the model's arguments (parameters, excitation), any pytree of arrays.
        t0: start time [s].
        dt0: initial step [s]; ``None`` lets the adaptive controller choose.
        saveat: 1-D array of save times within [t0, t1]; alternatively ``n_save`` equally spaced
            times from t0 to t1 inclusive. One of them is required.
        outputs: ``outputs(t, y, args) -> dict`` evaluated at the save times (a model's
            ``outputs``).
        solver: a diffrax solver (default ``diffrax.Tsit5()``, explicit 5th order; use
            ``diffrax.Kvaerno5()`` for stiff models).
        rtol, atol: tolerances of the PID step-size controller (arrays: new values don't
            recompile).
        max_steps: bound on the number of steps (static); exceeding it is a solver failure.
        jump_ts: times of known discontinuities of the vector field (girder joints, switch
            knees); the step-size controller steps exactly onto them.
        throw: raise on solver failure (``True``) or report it in ``Trajectory.result``.
        adjoint: a diffrax adjoint (default ``RecursiveCheckpointAdjoint``: reverse-mode safe).
        event: optional ``event(t, y, args) -> scalar``: the solve stops where it changes sign
            (the time found by Newton's method, ``diffrax.Event``) and reports
            :attr:`Trajectory.event_time` / ``event_state``; states saved after it are ``inf``.
    """
    if not callable(vector_field):
        raise TypeError(f"vector_field must be callable f(t, y, args); got {vector_field!r}")
    if event is not None and not callable(event):
        raise TypeError(f"event must be callable event(t, y, args) -> scalar; got {event!r}")
    if outputs is not None and not callable(outputs):
        raise TypeError(f"outputs must be callable outputs(t, y, args) -> dict; got {outputs!r}")
    if (saveat is None) == (n_save is None):
        raise ValueError("give exactly one of saveat (an array of save times) or n_save")
    dtype = jnp.result_type(float)
    t0 = jnp.asarray(t0, dtype)
    t1 = jnp.asarray(t1, dtype)
    if is_concrete((t0, t1)) and not float(t1) > float(t0):
        raise ValueError(f"t1 must be greater than t0 = {float(t0)}; got t1 = {float(t1)}")
    if saveat is None:
        if not isinstance(n_save, int) or n_save < 1:
            raise ValueError(f"n_save must be a positive int; got {n_save!r}")
        ts = t0 + (t1 - t0) * jnp.linspace(0.0, 1.0, n_save, dtype=dtype)
    else:
        ts = jnp.asarray(saveat, dtype)
        if ts.ndim != 1 or ts.shape[0] < 1:
            raise ValueError(f"saveat must be a non-empty 1-D array of times; got {ts.shape}")
        if is_concrete((ts, t0, t1)):
            tsn = np.asarray(ts)
            if np.any(np.diff(tsn) < 0) or tsn[0] < float(t0) or tsn[-1] > float(t1):
                raise ValueError("saveat must be non-decreasing times within [t0, t1]")
    check_positive("rtol", rtol)
    check_positive("atol", atol)
    if dt0 is not None:
        check_positive("dt0", dt0, unit="s")
        dt0 = jnp.asarray(dt0, dtype)
    if not isinstance(max_steps, int) or max_steps < 1:
        raise ValueError(f"max_steps must be a positive int; got {max_steps!r}")
    solver = diffrax.Tsit5() if solver is None else solver
    adjoint = diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint
    if jump_ts is not None:
        jump_ts = jnp.asarray(jump_ts, dtype)
    # Python floats would be compile-time constants under filter_jit: make them traced arrays so
    # that new parameter values reuse the compiled solve (ints and bools stay static structure).
    args = jax.tree.map(_float_to_array, args)
    y0 = jax.tree.map(_float_to_array, y0)
    # the runtime tier (docs/errors.md): traced time arguments skip the checks above, and a NaN
    # t1 would otherwise come back as ok=True with every state inf
    bad_times = None
    if not is_concrete((t0, t1, ts)):
        bad_times = (
            ~(jnp.isfinite(t0) & jnp.isfinite(t1) & (t1 > t0))
            | jnp.any(~jnp.isfinite(ts))
            | jnp.any(jnp.diff(ts) < 0)
            | (ts[0] < t0)
            | (ts[-1] > t1)
        )
        t1 = eqx.error_if(
            t1,
            bad_times,
            "simulate: t0 and t1 must be finite with t1 > t0 [s], and the save times "
            "non-decreasing and within [t0, t1]",
        )
    if dt0 is not None and not is_concrete(dt0):
        dt0 = eqx.error_if(
            dt0, ~(jnp.isfinite(dt0) & (dt0 > 0)), "simulate: dt0 must be finite and > 0 [s]"
        )
    tols = tuple(jnp.asarray(x, dtype) for x in (rtol, atol))
    if not is_concrete(tols):
        tols = tuple(
            eqx.error_if(
                x, ~(jnp.isfinite(x) & (x > 0)), f"simulate: {name} must be finite and > 0"
            )
            for name, x in zip(("rtol", "atol"), tols, strict=True)
        )
    traj = _solve(
        vector_field,
        outputs,
        solver,
        y0,
        t0,
        t1,
        dt0,
        ts,
        args,
        *tols,
        jump_ts,
        max_steps,
        throw,
        adjoint,
        event,
    )
    if bad_times is not None:  # reached only with EQX_ON_ERROR=nan: report it, never ok
        nan_if_bad = lambda a: jnp.where(bad_times, jnp.nan, a)  # noqa: E731
        traj = eqx.tree_at(
            lambda tr: (tr.ys, tr.outputs, tr.result),
            traj,
            (
                jax.tree.map(nan_if_bad, traj.ys),
                jax.tree.map(nan_if_bad, traj.outputs),
                diffrax.RESULTS.where(bad_times, diffrax.RESULTS.nonfinite_input, traj.result),
            ),
        )
    return traj
