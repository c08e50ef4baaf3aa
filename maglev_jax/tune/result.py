r"""The result of :func:`maglev_jax.tune.minimize`: the tuned parameters, per-step histories,
evaluation counts and why the run stopped (units on each field's docstring)."""

from __future__ import annotations

from typing import Any

import equinox as eqx
import numpy as np

__all__ = ["TuneResult"]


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
    """``{path: (n_iter,)}`` each free field (keyed by its dotted path as given in ``free``, or
    as derived from ``where``, e.g. ``"suspension.k2"``) at each iterate, in the field's unit
    (e.g. [N/m])."""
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
    aux: Any = None
    """With ``has_aux=True``: the ``aux`` the loss returned at ``params`` (from the same
    evaluation as :attr:`loss`) [aux] (the units the loss gives it); ``None``
    otherwise."""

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
