"""Tests of maglev_jax.tune: optima against closed forms and scipy SLSQP, exact bounds for every
evaluated point, compile-once, evaluation counts against user-side counters, NaN stop, errors."""

import logging
import math
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import matplotlib
import numpy as np
import optax
import pytest
import scipy.optimize

from maglev_jax import tune
from maglev_jax._checks import check_positive, is_concrete
from maglev_jax._params import ParamModule
from maglev_jax.guideway import girders
from maglev_jax.models import eds_takeoff, heave2dof, intercar_curving

matplotlib.use("Agg")


def _f(x):
    return jnp.asarray(x, dtype=float)


class Design(eqx.Module):
    x: jax.Array = eqx.field(converter=_f)
    y: jax.Array = eqx.field(converter=_f)
    z: jax.Array = eqx.field(converter=_f, default=1.0)


def rosenbrock(p):
    return (1.0 - p.x) ** 2 + 100.0 * (p.y - p.x**2) ** 2


FREE_XY = {"x": (None, None), "y": (None, None)}


class Recorder:
    """User-side, independent counters: every forward evaluation (and the point it was at) via
    ``jax.debug.callback``, every gradient via the backward pass of a custom_vjp identity."""

    def __init__(self):
        self.points, self.n_grad = [], 0

    def _grad(self):
        self.n_grad += 1

    def wrap(self, loss, names=("x", "y")):
        @jax.custom_vjp
        def tap(v):
            return v

        def fwd(v):
            return v, None

        def bwd(_, ct):
            jax.debug.callback(self._grad)
            return (ct,)

        tap.defvjp(fwd, bwd)

        def wrapped(p):
            values = tap(jnp.stack([getattr(p, n) for n in names]))
            p = eqx.tree_at(lambda q: tuple(getattr(q, n) for n in names), p, tuple(values))
            jax.debug.callback(lambda v: self.points.append(np.array(v)), values)
            return loss(p)

        return wrapped


# ---------------------------------------------------------------- optima


def test_rosenbrock_unbounded_converges_to_known_minimum():
    res = tune.minimize(rosenbrock, Design(-1.2, 1.0), free=FREE_XY, progress=False)
    assert res.converged and res.reason.startswith("converged:")
    np.testing.assert_allclose([res.params.x, res.params.y], [1.0, 1.0], atol=1e-6)
    assert res.loss < 1e-12
    assert isinstance(res.params, Design)
    n = len(res.loss_history)
    assert res.grad_norm_history.shape == (n,) and res.constraint_history.shape == (n, 0)
    assert res.loss_history[0] == pytest.approx(24.2)  # rosenbrock(-1.2, 1)
    np.testing.assert_allclose(res.param_history["x"][-1], res.params.x, rtol=0, atol=0)
    assert res.loss == pytest.approx(res.loss_history[-1], abs=1e-15)


@pytest.mark.parametrize(
    "bounds, start, target, expected",
    [
        ((-1.0, 2.0), 0.0, 5.0, 2.0),  # two-sided sigmoid, optimum beyond the upper bound
        ((1.0, 100.0), 10.0, 0.1, 1.0),  # log-space sigmoid (h/l >= 10), beyond the lower bound
        ((1.0, 100.0), 10.0, 30.0, 30.0),  # log-space, interior optimum
        ((0.5, None), 1.0, -3.0, 0.5),  # lower bound only
        ((None, -0.5), -1.0, 3.0, -0.5),  # upper bound only
        ((0.0, None), 0.0, 3.0, 3.0),  # start ON the lower bound (nudged), interior optimum
        ((0.0, 10.0), 10.0, 4.0, 4.0),  # start ON the upper bound of a two-sided one
    ],
)
def test_bounds_hold_for_every_evaluated_point(bounds, start, target, expected):
    lo, hi = bounds

    def loss(p):
        return (p.x - target) ** 2 + (p.y - 0.3) ** 2

    rec = Recorder()
    res = tune.minimize(
        rec.wrap(loss), Design(start, 0.0), free={"x": bounds, "y": (-1.0, 1.0)}, progress=False
    )
    assert abs(float(res.params.x) - expected) < 1e-6, res.reason
    assert abs(float(res.params.y) - 0.3) < 1e-6
    pts = np.array(rec.points)  # every evaluation, line-search trials included
    assert len(pts) == res.n_loss_evals > len(res.loss_history)
    for values in (pts[:, 0], res.param_history["x"]):
        assert lo is None or np.all(values >= lo)
        assert hi is None or np.all(values <= hi)
    assert np.all(np.abs(pts[:, 1]) <= 1.0)


def constrained_quadratic():
    """min (x-3)^2 + (y-2)^2  s.t. x + y <= 2: x = 1.5, y = 0.5, lambda = 3 (KKT by hand)."""
    return tune.minimize(
        lambda p: (p.x - 3.0) ** 2 + (p.y - 2.0) ** 2,
        Design(0.0, 0.0),
        free=FREE_XY,
        constraints=lambda p: p.x + p.y - 2.0,
        progress=False,
    )


def test_constrained_quadratic_matches_kkt_solution():
    res = constrained_quadratic()
    assert res.converged, res.reason
    np.testing.assert_allclose([res.params.x, res.params.y], [1.5, 0.5], atol=1e-5)
    assert res.loss == pytest.approx(4.5, abs=1e-5)
    assert res.constraints.shape == (1,) and res.constraints[0] <= 1e-6
    np.testing.assert_allclose(res.multipliers, [3.0], atol=1e-5)
    assert res.n_outer_rounds >= 2  # the first (pure penalty) round cannot be exact
    assert res.constraint_history.shape == (len(res.loss_history), 1)


def test_inactive_constraint_and_array_constraints():
    # the box constraint is inactive at the unconstrained optimum (1, 1): multipliers 0, one round
    res = tune.minimize(
        rosenbrock,
        Design(-1.2, 1.0),
        free=FREE_XY,
        constraints=(lambda p: jnp.stack([p.x - 2.0, p.y - 2.0]), lambda p: -p.x - 5.0),
        progress=False,
    )
    assert res.converged and res.n_outer_rounds == 1
    np.testing.assert_allclose([res.params.x, res.params.y], [1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(res.constraints, [-1.0, -6.0], atol=1e-6)  # max per constraint
    assert res.multipliers.shape == (3,) and np.all(res.multipliers == 0)


def test_matches_scipy_slsqp():
    # Rosenbrock on the disc x^2 + y^2 <= 1.5 with bounds on y, solved independently by SLSQP
    def f_np(v):
        return (1 - v[0]) ** 2 + 100 * (v[1] - v[0] ** 2) ** 2

    ref = scipy.optimize.minimize(
        f_np,
        [0.0, 0.0],
        method="SLSQP",
        bounds=[(None, None), (-1.0, 0.9)],
        constraints=[{"type": "ineq", "fun": lambda v: 1.5 - v[0] ** 2 - v[1] ** 2}],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ref.success
    res = tune.minimize(
        rosenbrock,
        Design(0.0, 0.0),
        free={"x": (None, None), "y": (-1.0, 0.9)},
        constraints=lambda p: p.x**2 + p.y**2 - 1.5,
        progress=False,
    )
    assert res.converged, res.reason
    np.testing.assert_allclose([res.params.x, res.params.y], ref.x, atol=1e-5)
    assert res.loss == pytest.approx(ref.fun, abs=1e-8)
    assert res.constraints[0] <= 1e-6


def test_frozen_fields_unchanged_and_get_no_gradient():
    calls = {"bwd": 0}

    @jax.custom_vjp
    def tap(v):
        return v

    def bwd(_, ct):
        jax.debug.callback(lambda: calls.__setitem__("bwd", calls["bwd"] + 1))
        return (ct,)

    tap.defvjp(lambda v: (v, None), bwd)

    def loss(p):
        z = tap(p.z)  # a frozen field the loss depends on
        return (p.x - z) ** 2 + (p.y + 2.0 * z) ** 2 + z**2

    p0 = Design(0.0, 0.0, 1.7)
    res = tune.minimize(loss, p0, free=FREE_XY, progress=False)
    assert res.params.z is p0.z or np.array_equal(res.params.z, p0.z)
    assert float(res.params.z) == 1.7
    np.testing.assert_allclose([res.params.x, res.params.y], [1.7, -3.4], atol=1e-6)
    jax.effects_barrier()
    assert calls["bwd"] == 0  # no gradient ever flowed into the frozen field


# ---------------------------------------------------------------- machinery


def test_step_compiles_once_across_steps_and_outer_rounds(caplog):
    with caplog.at_level(logging.WARNING, logger="jax"), jax.log_compiles():
        res = tune.minimize(
            lambda p: (p.x - 3.0) ** 2 + (p.y - 2.0) ** 2,
            Design(0.0, 0.0),
            free=FREE_XY,
            constraints=lambda p: p.x + p.y - 2.0,
            progress=False,
        )
    assert res.n_outer_rounds >= 3 and len(res.loss_history) > 10  # many steps, several rounds
    assert res.n_traces == 1
    step_compiles = [r for r in caplog.records if r.getMessage().startswith("Compiling jit(step)")]
    assert len(step_compiles) == 1


@pytest.mark.parametrize(
    "optimizer, constrained",
    [(None, False), (None, True), (optax.adam(0.05), False)],
    ids=["lbfgs", "lbfgs-constrained", "adam"],
)
def test_evaluation_counts_match_user_side_counters(optimizer, constrained):
    rec = Recorder()
    kw = {"constraints": lambda p: p.x + p.y - 0.5} if constrained else {}
    res = tune.minimize(
        rec.wrap(rosenbrock),
        Design(-1.2, 1.0),
        free=FREE_XY,
        optimizer=optimizer,
        steps=60,
        progress=False,
        **kw,
    )
    jax.effects_barrier()
    assert res.n_loss_evals == len(rec.points)
    assert res.n_grad_evals == rec.n_grad
    n = len(res.loss_history)
    if optimizer is None:  # the zoom line search evaluates value and gradient together
        assert res.n_grad_evals == res.n_loss_evals - 2  # start and result are value-only
        assert res.n_grad_evals > n
    else:  # one value_and_grad per step (+ the start and the result)
        assert res.n_grad_evals == n and res.n_loss_evals == n + 2


def test_non_finite_loss_stops_with_last_finite_iterate():
    def loss(p):
        return jnp.where(p.x > 3.0, jnp.nan, (p.x - 5.0) ** 2)

    for optimizer in (None, optax.sgd(0.3)):
        with pytest.warns(RuntimeWarning, match="non-finite loss at step"):
            res = tune.minimize(
                loss,
                Design(1.0, 0.0),
                free={"x": (None, None)},
                optimizer=optimizer,
                progress=False,
            )
        assert res.reason.startswith("non-finite loss at step") and "'x':" in res.reason
        bad_x = float(res.reason.split("'x': ")[1].rstrip("}"))
        assert bad_x > 3.0  # the reported point is where the loss is NaN
        assert not res.converged
        assert float(res.params.x) <= 3.0 and math.isfinite(res.loss)
        assert res.loss == pytest.approx(res.loss_history[-1])
        assert np.all(np.isfinite(res.loss_history))


def test_max_steps_and_other_optimizers():
    res = tune.minimize(rosenbrock, Design(-1.2, 1.0), free=FREE_XY, steps=3, progress=False)
    assert res.reason.startswith("max steps") and not res.converged
    assert len(res.loss_history) == 3
    # a plain (non-ExtraArgs) GradientTransformation is called as update(grad, state, u)
    sgd = optax.sgd(0.2)
    plain = optax.GradientTransformation(sgd.init, lambda g, s, p=None: sgd.update(g, s, p))
    quad = lambda p: (p.x - 0.7) ** 2 + 2.0 * (p.y + 0.2) ** 2  # noqa: E731
    for opt in (plain, optax.adam(0.05)):
        res = tune.minimize(
            quad,
            Design(0.3, 0.1),
            free=FREE_XY,
            optimizer=opt,
            steps=2000,
            tol=1e-10,
            progress=False,
        )
        assert res.converged, res.reason
        np.testing.assert_allclose([res.params.x, res.params.y], [0.7, -0.2], atol=1e-5)


def test_progress_bar(capsys):
    tune.minimize(rosenbrock, Design(-1.2, 1.0), free=FREE_XY, progress=False)
    assert capsys.readouterr().err == ""
    tune.minimize(rosenbrock, Design(-1.2, 1.0), free=FREE_XY, progress=True)
    err = capsys.readouterr().err
    assert "tune" in err and "step" in err and "loss=" in err and "grad=" in err


def test_plot_returns_figure():
    res = constrained_quadratic()
    fig = res.plot()
    axes = fig.get_axes()
    assert len(axes) == 2 and axes[0].get_yscale() == "log"
    assert len(axes[0].lines[0].get_xdata()) == len(res.loss_history)
    import matplotlib.pyplot as plt

    plt.close(fig)


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "free, match",
    [
        ({"k9": (0.0, 1.0)}, r"'k9' is not a field of Design; fields: x, y, z"),
        ({"x": (2.0, 1.0)}, r"free\['x'\]: lower bound 2.0 must be < upper bound 1.0"),
        ({"x": (1.0, 1.0)}, r"free\['x'\]: lower bound"),
        ({"x": (2.0, 3.0)}, r"params0.x = 0.5 not in \[2.0, 3.0\]"),
        ({"y": (None, -1.0)}, r"params0.y = 0.0 not in \[-inf, -1.0\]"),
        ({"x": (0.0,)}, r"free\['x'\] must be a \(lower, upper\) pair"),
        ({}, r"free must be a non-empty dict"),
    ],
)
def test_bad_free_raises_naming_it(free, match):
    with pytest.raises((ValueError, TypeError), match=match):
        tune.minimize(rosenbrock, Design(0.5, 0.0), free=free, progress=False)


def test_bad_loss_and_fields_raise_naming_them():
    with pytest.raises(ValueError, match=r"loss must return a scalar.*shape \(2,\)"):
        tune.minimize(lambda p: jnp.stack([p.x, p.y]), Design(0.5, 0.0), free=FREE_XY)

    class Vec(eqx.Module):
        a: jax.Array
        b: jax.Array

    with pytest.raises(ValueError, match=r"params0.a must be a scalar.*shape \(3,\)"):
        tune.minimize(lambda p: jnp.sum(p.a), Vec(jnp.ones(3), jnp.ones(())), free={"a": (0, 2)})
    with pytest.raises(TypeError, match="params0 must be an equinox.Module"):
        tune.minimize(rosenbrock, 1.0, free={"x": (0, 2)})
    with pytest.raises(ValueError, match="loss\\(params0\\) must be finite"):
        tune.minimize(lambda p: jnp.log(p.x - 1.0), Design(0.5, 0.0), free=FREE_XY)
    with pytest.raises(ValueError, match="steps must be"):
        tune.minimize(rosenbrock, Design(0.5, 0.0), free=FREE_XY, steps=0)
    with pytest.raises(TypeError, match="constraints must be a callable"):
        tune.minimize(rosenbrock, Design(0.5, 0.0), free=FREE_XY, constraints=(1.0,))


# ---------------------------------------------------------------- physics smoke


def test_heave2dof_secondary_tuning_smoke():
    p0 = heave2dof.Params.ga_urban_maglev()
    omega = 2 * jnp.pi * jnp.linspace(0.3, 3.0, 24)  # around the car-body mode (~0.8 Hz)

    def carbody_acc_index(p):
        h = heave2dof.freqresp_guideway(p, omega, outputs=("carbody_acc",))[0, 0]
        return jnp.sum(jnp.abs(h) ** 2 / omega**2) * 1e-2  # velocity-white guideway input

    bounds = {"k2": (1e5, 1e6), "c2": (5e3, 8e4)}
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no NaN/Inf along the way
        res = tune.minimize(carbody_acc_index, p0, free=bounds, steps=25, progress=False)
    assert res.loss < 0.9 * float(carbody_acc_index(p0))
    assert res.n_traces == 1
    for name, (lo, hi) in bounds.items():
        assert np.all((res.param_history[name] >= lo) & (res.param_history[name] <= hi))
    for name in ("m1", "m2", "k1", "c1"):
        assert float(getattr(res.params, name)) == float(getattr(p0, name))


# ---------------------------------------------------------------- bounds the class refuses


class Checked(ParamModule):
    """A validated design: x > 0 and x not within 0.1 of 2 (a hole strictly inside any bound)."""

    x: jax.Array = eqx.field(converter=_f)
    y: jax.Array = eqx.field(converter=_f)

    def __check_init__(self):
        check_positive("x", self.x)
        if is_concrete(self.x) and abs(float(self.x) - 2.0) < 0.1:
            raise ValueError(f"x must not lie within 0.1 of 2; got {float(self.x)}")


def _heave_loss(traced):
    omega = 2 * jnp.pi * jnp.linspace(0.3, 3.0, 12)

    def loss(p):
        traced.append(True)  # Python side effect: runs when the loss is traced
        h = heave2dof.freqresp_guideway(p, omega, outputs=("carbody_acc",))[0, 0]
        return jnp.sum(jnp.abs(h) ** 2)

    return loss


@pytest.mark.parametrize(
    "free, match",
    [
        # the brief's case: a lower bound that admits a negative stiffness
        (
            {"k2": (-1e5, 5e5)},
            r"free\['k2'\] = \(-100000.0, 500000.0\): its lower bound -100000.0 admits "
            r"k2 = -100000, which maglev_jax.models.heave2dof.Params refuses "
            r"\(k2 must be finite and > 0",
        ),
        ({"k2": (0.0, 5e5)}, r"free\['k2'\].*lower bound 0.0 admits k2 = 0.*k2 must be"),
        ({"k2": (None, 5e5)}, r"free\['k2'\] = \(None, 500000.0\): its open lower bound"),
        ({"k2": (1e5, 5e5), "c2": (-1.0, 1e5)}, r"free\['c2'\].*c2 must be finite and >= 0"),
        ({"k2": (1e5, None), "c2": (None, 1e5)}, r"free\['c2'\].*open lower bound.*c2 must"),
    ],
)
def test_bounds_admitting_refused_values_are_refused_before_the_start(free, match):
    traced = []
    with pytest.raises(ValueError, match=match):
        tune.minimize(_heave_loss(traced), heave2dof.Params.ga_urban_maglev(), free=free)
    assert not traced  # refused before the loss was ever evaluated


def test_open_bounds_the_class_accepts_run():
    # c2 >= 0, finite: (0, None) admits nothing the class refuses; the start is on the bound
    traced = []
    res = tune.minimize(
        _heave_loss(traced),
        heave2dof.Params.ga_urban_maglev(),
        free={"k2": (1e5, None), "c2": (0.0, None)},
        steps=5,
        progress=False,
    )
    assert traced and isinstance(res.params, heave2dof.Params)
    assert float(res.params.k2) >= 1e5 and float(res.params.c2) >= 0.0


def test_open_side_past_a_range_limit_is_refused():
    # a nested field (dotted path) whose class bounds it: LSMLift.gap_nominal in [0, 50 mm]
    p = eds_takeoff.Params.ga_urban_maglev()
    free_open = {"lsm.gap_nominal": (0.01, None)}
    match = r"free\['lsm.gap_nominal'\].*open upper bound.*gap_nominal"
    with pytest.raises(ValueError, match=match):
        tune.minimize(lambda q: q.lsm.gap_nominal**2, p, free=free_open)
    with pytest.raises(ValueError, match=r"free\['lsm.gap_nominal'\].*upper bound 0.06 admits"):
        tune.minimize(lambda q: q.lsm.gap_nominal**2, p, free={"lsm.gap_nominal": (0.01, 0.06)})


def test_corner_of_the_box_past_an_ordering_limit_is_refused():
    p = intercar_curving.Params.kimm_urban()  # car_end 6 m <= car_pitch/2 = 6.5 m

    def loss(q):
        return (q.car_end - 5.0) ** 2 + (q.car_pitch - 13.0) ** 2

    # each end alone is fine with the other field at its start (6.4 <= 6.5; 6 <= 6.25), but the
    # box holds car_end = 6.4 with car_pitch = 12.5, which the class refuses
    free = {"car_end": (4.0, 6.4), "car_pitch": (12.5, 14.0)}
    with pytest.raises(ValueError, match=r"the bounds admit the combination car_end = 6.4, "):
        tune.minimize(loss, p, free=free, progress=False)
    res = tune.minimize(
        loss, p, free={"car_end": (4.0, 6.2), "car_pitch": (12.5, 14.0)}, progress=False
    )
    assert res.converged and abs(float(res.params.car_end) - 5.0) < 1e-5


def test_params0_the_class_refuses_is_refused():
    bad = eqx.tree_at(lambda q: q.k2, heave2dof.Params.ga_urban_maglev(), -1.0)  # bypasses checks
    with pytest.raises(ValueError, match=r"params0 is refused by .*heave2dof.Params: k2 must"):
        tune.minimize(_heave_loss([]), bad, free={"c2": (0.0, 1e5)})


def test_static_field_cannot_be_free():
    g = girders.RigidGirders.transrapid()
    with pytest.raises(ValueError, match=r"free: 'n_girders' is a static field of RigidGirders"):
        tune.minimize(lambda q: q.mass**2, g, free={"n_girders": (1, 5)})


def test_tuned_values_go_through_the_class_validation():
    def loss(p):
        return (p.x - 2.0) ** 2 + (p.y - 1.0) ** 2

    # x = 0 is refused at the bound: caught before the start
    with pytest.raises(ValueError, match=r"free\['x'\].*lower bound 0.0 admits x = 0.*x must be"):
        tune.minimize(loss, Checked(1.0, 0.0), free={"x": (0.0, 5.0), "y": FREE_XY["y"]})
    # a value refused only strictly inside the bounds is not probed: the concrete result is
    # rebuilt through the constructor and refused, saying so (module docstring)
    with pytest.raises(ValueError, match=r"the tuned params \{'x': 2.*refused by .*Checked"):
        tune.minimize(loss, Checked(1.0, 0.0), free={"x": (0.5, 5.0)}, progress=False)
    res = tune.minimize(lambda p: (p.x - 3.0) ** 2, Checked(1.0, 0.0), free={"x": (0.5, 5.0)},
                        progress=False)  # fmt: skip
    assert isinstance(res.params, Checked) and abs(float(res.params.x) - 3.0) < 1e-6
