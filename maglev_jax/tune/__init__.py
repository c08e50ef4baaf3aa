r"""Gradient-based parameter tuning: bounded, constrained minimisation of a scalar JAX loss over
named fields (dotted paths, nested Modules included) of a parameter Module with optax (L-BFGS
by default), in reverse or forward mode.

.. math::

    \min_{x}\ f(x) \quad \text{s.t.}\quad l_i \le x_i \le h_i,\qquad g_j(x) \le 0

where ``x`` are the ``free`` fields of a parameter :class:`equinox.Module` (e.g. ``k2``, ``c2`` of
``models.heave2dof.Params``, or ``controller.K_z`` of a nested Module), ``f = loss(params)`` and
``g_j`` the entries of ``constraints(params)``. The other fields are frozen
(``jax.lax.stop_gradient``) and returned unchanged. Typical use replaces a grid or Nelder–Mead
search over a suspension design::

    res = tune.minimize(lambda p: ride_index(p), params0,
                        free={"k2": (1e5, 1e6), "c2": (0.0, 1e5)})
    res.params, res.loss, res.reason; res.plot()

Free fields: dotted paths, or ``where=``
    A key of ``free`` is a dotted path into ``params0`` (:mod:`maglev_jax._paths`): ``"k2"``,
    ``"controller.K_z"``, ``"girders.bearing_damping"``, ``"stages.0.k"`` — a field of a
    Module, a key of a dict, an index of a tuple. A path that does not exist is a ``ValueError``
    naming the path, the failing component, the level and the fields there; a static field on
    the way cannot be tuned. Equivalently, ``where=lambda p: (p.controller.K_z, p.k2)`` (as in
    ``equinox.tree_at``) with ``bounds=[(1e4, 1e6), (1e5, 1e6)]`` in the same order: the selector
    is applied once to a copy of ``params0`` whose leaves carry their own paths, so it gives
    exactly the ``free`` dict with those paths (its order; ``TuneResult.param_history`` is keyed
    by the paths). Replacing a nested field keeps the validation of a top-level replace: the path
    is rebuilt from the innermost container outwards, each
    :class:`~maglev_jax._params.ParamModule` on the way through its ``.replace`` (converters and
    ``__check_init__``; concrete values are checked, traced ones pass), any other Module with
    ``eqx.tree_at``, so ``p.replace(controller=p.controller.replace(K_z=x))`` is what runs.
    ``params0`` may also be a plain dict, tuple or NamedTuple (``{"H": 1e14, "mu": 1.0}``: LQR
    weights that are arguments of a design function, not fields of a model's Params), so no
    wrapper Module is needed for them.

Losses with aux: ``has_aux=True``
    ``loss(params) -> (value, aux)`` (as ``jax.grad(..., has_aux=True)``); ``aux`` is any pytree
    (e.g. the simulated outputs). Every constraint is then called ``g(params, aux)``, with the
    aux of the same evaluation, so a loss and its constraints share one simulation. The flag is
    explicit: nothing is inferred from the constraints' signatures. :attr:`TuneResult.aux` is the
    aux at the returned ``params``. Cost, with constraints: the multiplier update needs the
    constraints at each accepted iterate, whose value and gradient the line search already has
    but not its aux, so each step evaluates the loss once more (forward only, counted in
    ``n_loss_evals``), and the constraint scaling at the start differentiates the loss too
    (counted as one evaluation).

Forward mode: ``mode="forward"``
    The gradient of L_A (and the constraints' Jacobian for their scaling) by ``jax.jacfwd``: one
    pass carrying one tangent per free field, instead of a reverse pass. The right choice for a
    few free fields and a loss that runs a long diffrax solve — with
    ``adjoint=diffrax.ForwardMode()`` in the solve, which then supports forward mode only. L_A
    is a ``jax.custom_jvp`` whose rule computes ∂f/∂u and ∂g/∂u in one ``jacfwd`` and contracts
    them with ∂L_A/∂(f, g); optax's line search (which calls ``jax.value_and_grad``) transposes
    only that last, linear, map. It runs inside the same single jitted step as reverse mode (no
    host callback: tune's jit traces the solve, so the KIMM study's ``pure_callback`` bridge,
    which existed to avoid recompiling the solve and to allow ForwardMode, is not needed). The
    gradients agree with reverse mode (tested: to 1e-10 on closed forms, to 1e-7 through an
    adaptive diffrax solve with the two adjoints).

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
    :class:`maglev_jax._params.ParamModule`, each on a nested path as above; any other
    ``equinox.Module`` gets ``eqx.tree_at``, which validates nothing; with no ParamModule on any
    free path, none of the probes below run), so the start and
    the returned ``params`` — concrete values — pass the same checks as construction (inside the
    compiled step the values are traced and the checks are skipped, as construction does). So
    that a run cannot wander into values the class refuses, ``minimize`` first probes the
    class's own validation where the reparametrisation can reach, and refuses (``ValueError``
    naming the field, the bound and the class's own message) bounds that admit a refused value:

    - ``params0`` itself (``params0.replace()``, and every ParamModule on a nested free path
      rebuilt with its own values): e.g. a negative stiffness set with ``tree_at``;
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
    In forward mode both callbacks are in the ``custom_jvp`` rule. (Evaluations of
    ``constraints`` are not counted; with ``has_aux`` the extra loss evaluations are.)

Non-finite values
    The first NaN or ±inf loss or gradient — line-search trials included: optax's zoom line search
    cannot back out of a NaN region, it exhausts its trials and stalls at its edge — stops the
    run: ``reason`` says "non-finite loss (or gradient) at step k: params {...}" with the free
    values where it happened, a ``RuntimeWarning`` is issued, and the last iterate whose loss and
    gradient were finite is returned.

Histories are per step (iterate u_k, before its update), concatenated over outer rounds; the
returned ``params`` is the last iterate of the histories.
"""

from ._minimize import default_optimizer, minimize
from .result import TuneResult

__all__ = ["minimize", "TuneResult", "default_optimizer"]

# the functions' public home is here (their submodule is private), so the API checks and the
# docs find them; TuneResult is defined in the public submodule tune.result
for _fn in (minimize, default_optimizer):
    _fn.__module__ = __name__
del _fn
