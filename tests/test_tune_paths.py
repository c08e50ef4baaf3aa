"""Tests of maglev_jax.tune's dotted-path free fields, where=, (value, aux) losses and forward
mode: optima against closed forms, where= against paths, forward against reverse mode (a diffrax
solve included), and the errors for a bad path and for a nested bound the class refuses."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import tune
from maglev_jax._checks import check_positive, is_concrete
from maglev_jax._params import ParamModule


def _f(x):
    return jnp.asarray(x, dtype=float)


class Spring(ParamModule):
    """A validated inner Module: k > 0 [N/m], c >= 0 [N·s/m]; k not within 0.1 of 4."""

    k: jax.Array = eqx.field(converter=_f)
    c: jax.Array = eqx.field(converter=_f)

    def __check_init__(self):
        check_positive("k", self.k)
        if is_concrete(self.c) and float(self.c) < 0:
            raise ValueError(f"c must be >= 0; got {float(self.c)}")
        if is_concrete(self.k) and abs(float(self.k) - 4.0) < 0.1:
            raise ValueError(f"k must not lie within 0.1 of 4; got {float(self.k)}")


class Plain(eqx.Module):  # not a ParamModule: replaced with tree_at
    a: jax.Array = eqx.field(converter=_f)


class Car(ParamModule):
    mass: jax.Array = eqx.field(converter=_f)
    spring: Spring
    extra: Plain
    n: int = eqx.field(static=True, default=2)


def car(k=1.0, c=0.5, a=0.0, mass=3.0):
    return Car(mass, Spring(k, c), Plain(a))


# ---------------------------------------------------------------- dotted paths


def test_dotted_path_of_a_nested_module_reaches_the_closed_form_optimum():
    # f = mass·k + 8/k + (c - 0.25)²: ∂f/∂k = 0 at k = sqrt(8/mass); c = 0.25
    def loss(p):
        s = p.spring
        return p.mass * s.k + 8.0 / s.k + (s.c - 0.25) ** 2 + (p.extra.a - 0.7) ** 2

    p0 = car()
    res = tune.minimize(
        loss,
        p0,
        free={"spring.k": (0.1, 10.0), "spring.c": (0.0, 2.0), "extra.a": (None, None)},
        progress=False,
    )
    assert res.converged, res.reason
    assert isinstance(res.params, Car) and isinstance(res.params.spring, Spring)
    np.testing.assert_allclose(float(res.params.spring.k), np.sqrt(8.0 / 3.0), rtol=1e-7)
    np.testing.assert_allclose(float(res.params.spring.c), 0.25, atol=1e-7)
    np.testing.assert_allclose(float(res.params.extra.a), 0.7, atol=1e-7)
    assert float(res.params.mass) == 3.0 and res.params.n == 2  # frozen, static unchanged
    assert set(res.param_history) == {"spring.k", "spring.c", "extra.a"}
    assert res.loss == pytest.approx(2 * np.sqrt(24.0), rel=1e-12)


def test_nested_fields_are_rebuilt_through_the_inner_replace():
    # k = 4 is refused only strictly inside the bounds (not probed): the concrete result is
    # rebuilt through Spring.replace and refused, which shows the nested rebuild validates
    with pytest.raises(ValueError, match=r"the tuned params \{'spring.k': 4.*k must not lie"):
        tune.minimize(
            lambda p: (p.spring.k - 4.0) ** 2, car(), free={"spring.k": (1.0, 10.0)}, progress=False
        )


def test_nested_start_the_class_refuses_is_refused():
    bad = eqx.tree_at(lambda p: p.spring.c, car(), -1.0)  # bypasses the checks
    with pytest.raises(ValueError, match=r"params0 is refused along the free paths.*c must be"):
        tune.minimize(lambda p: p.spring.k**2, bad, free={"spring.k": (0.5, 2.0)})


def test_a_dict_of_parameters_needs_no_wrapper_module():
    # design arguments that are no model's fields (LQR weights, say): a dict is params0;
    # f = (log10 H - 12)² + (mu - 0.5)² + 0.1·plant.k at its optimum H = 1e12, mu = 0.5
    p0 = {"H": 1e14, "mu": 1.0, "plant": Spring(2.0, 0.1)}

    def loss(p):
        return (jnp.log10(p["H"]) - 12.0) ** 2 + (p["mu"] - 0.5) ** 2 + 0.1 * p["plant"].k

    res = tune.minimize(loss, p0, free={"H": (1e8, 1e16), "mu": (1e-4, 1e3)}, progress=False)
    assert res.converged, res.reason
    assert isinstance(res.params, dict) and isinstance(res.params["plant"], Spring)
    np.testing.assert_allclose(float(res.params["H"]), 1e12, rtol=1e-6)
    np.testing.assert_allclose(float(res.params["mu"]), 0.5, atol=1e-7)
    assert float(res.params["plant"].k) == 2.0
    # and a field of a Module inside the dict, by path
    res = tune.minimize(loss, p0, free={"plant.k": (0.5, 3.0)}, progress=False)
    np.testing.assert_allclose(float(res.params["plant"].k), 0.5, atol=1e-6)  # on its bound


def test_a_tuple_index_in_a_path():
    p0 = {"stages": (Spring(1.0, 0.1), Spring(2.0, 0.2))}

    def loss(p):
        return (p["stages"][1].k - 3.0) ** 2 + p["stages"][0].k

    res = tune.minimize(loss, p0, free={"stages.1.k": (0.5, 5.0)}, progress=False)
    assert res.converged, res.reason
    assert isinstance(res.params["stages"], tuple) and isinstance(res.params["stages"][1], Spring)
    np.testing.assert_allclose(float(res.params["stages"][1].k), 3.0, atol=1e-7)
    assert float(res.params["stages"][0].k) == 1.0  # frozen


# ---------------------------------------------------------------- where=


def test_where_gives_the_same_as_the_paths():
    def loss(p):
        return (p.spring.k - 2.0) ** 2 * (1.0 + p.extra.a**2) + (p.extra.a + 0.3) ** 2

    p0 = car(a=1.0)
    by_path = tune.minimize(
        loss, p0, free={"extra.a": (-2.0, 2.0), "spring.k": (0.5, 8.0)}, progress=False
    )
    by_where = tune.minimize(
        loss,
        p0,
        where=lambda p: (p.extra.a, p.spring.k),
        bounds=[(-2.0, 2.0), (0.5, 8.0)],
        progress=False,
    )
    assert by_path.converged and by_where.converged
    assert list(by_where.param_history) == ["extra.a", "spring.k"]
    for name in by_path.param_history:  # the same run, bit for bit
        np.testing.assert_array_equal(by_where.param_history[name], by_path.param_history[name])
    np.testing.assert_array_equal(by_where.loss_history, by_path.loss_history)
    np.testing.assert_allclose(float(by_where.params.spring.k), 2.0, atol=1e-7)
    np.testing.assert_allclose(float(by_where.params.extra.a), -0.3, atol=1e-7)
    # a single selected leaf needs no tuple
    one = tune.minimize(loss, p0, where=lambda p: p.extra.a, bounds=[(-2.0, 2.0)], progress=False)
    assert list(one.param_history) == ["extra.a"]


@pytest.mark.parametrize(
    "kw, exc, match",
    [
        ({"where": lambda p: p.spring}, ValueError, r"entry 0 of the selection is not an array"),
        ({"where": lambda p: (p.n,)}, ValueError, r"entry 0 of the selection is not an array"),
        ({"where": lambda p: p.spring.k}, TypeError, r"bounds must be a sequence of 1"),
        (
            {"where": lambda p: p.spring.k, "bounds": [(0.5, 2.0)], "free": {"mass": (1, 5)}},
            TypeError,
            r"either free= .* or where=",
        ),
        ({"where": lambda p: p.spring.kk, "bounds": [(0.5, 2.0)]}, ValueError, r"selector failed"),
    ],
)
def test_bad_where_raises(kw, exc, match):
    with pytest.raises(exc, match=match):
        tune.minimize(lambda p: p.spring.k**2, car(), progress=False, **kw)


# ---------------------------------------------------------------- (value, aux) losses


def test_aux_feeds_the_constraint_against_the_kkt_solution():
    # min (x-3)² + (y-2)² s.t. x + y <= 2 (x + y computed once, in the loss, and passed as aux):
    # x = 1.5, y = 0.5, λ = 3 (KKT by hand)
    calls = {"loss": 0, "con": 0}

    def loss(p):
        calls["loss"] += 1  # trace-time counters: Python side effects
        total = p.spring.k + p.extra.a
        return (p.spring.k - 3.0) ** 2 + (p.extra.a - 2.0) ** 2, {"total": total}

    def constraint(p, aux):
        calls["con"] += 1
        return aux["total"] - 2.0

    res = tune.minimize(
        loss,
        car(k=0.5, a=0.0),
        free={"spring.k": (0.1, None), "extra.a": (None, None)},
        constraints=constraint,
        has_aux=True,
        progress=False,
    )
    assert res.converged, res.reason
    np.testing.assert_allclose([res.params.spring.k, res.params.extra.a], [1.5, 0.5], atol=1e-5)
    np.testing.assert_allclose(res.multipliers, [3.0], atol=1e-5)
    assert res.loss == pytest.approx(4.5, abs=1e-5)
    # the result's aux is that of the returned params
    assert float(res.aux["total"]) == pytest.approx(
        float(res.params.spring.k + res.params.extra.a), abs=1e-14
    )
    assert calls["con"] <= calls["loss"]  # the constraint never ran without its loss
    # the same problem without aux: the same answer
    plain = tune.minimize(
        lambda p: (p.spring.k - 3.0) ** 2 + (p.extra.a - 2.0) ** 2,
        car(k=0.5, a=0.0),
        free={"spring.k": (0.1, None), "extra.a": (None, None)},
        constraints=lambda p: p.spring.k + p.extra.a - 2.0,
        progress=False,
    )
    np.testing.assert_allclose(
        [res.params.spring.k, res.params.extra.a],
        [plain.params.spring.k, plain.params.extra.a],
        atol=1e-7,
    )


def test_aux_loss_must_return_a_pair():
    with pytest.raises(TypeError, match=r"has_aux=True must return a pair \(value, aux\)"):
        tune.minimize(lambda p: p.spring.k**2, car(), free={"spring.k": (0.5, 2.0)}, has_aux=True)


# ---------------------------------------------------------------- forward mode


def test_forward_mode_equals_reverse_mode_constrained():
    def loss(p):
        s = p.spring
        return (s.k - 3.0) ** 2 + jnp.exp(0.3 * s.c) * (p.extra.a - 2.0) ** 2 + s.c**2

    kw = dict(
        free={"spring.k": (0.1, 10.0), "spring.c": (0.0, 3.0), "extra.a": (None, None)},
        constraints=lambda p: p.spring.k + p.extra.a - 2.0,
        progress=False,
    )
    rev = tune.minimize(loss, car(c=1.0), mode="reverse", **kw)
    fwd = tune.minimize(loss, car(c=1.0), mode="forward", **kw)
    assert rev.converged and fwd.converged, (rev.reason, fwd.reason)
    # the same gradients at the same points: the first steps agree to rounding
    np.testing.assert_allclose(fwd.grad_norm_history[:3], rev.grad_norm_history[:3], rtol=1e-10)
    for name in rev.param_history:
        np.testing.assert_allclose(
            fwd.param_history[name][:3], rev.param_history[name][:3], rtol=1e-10, atol=1e-12
        )
        np.testing.assert_allclose(
            float(tune_value(fwd.params, name)), float(tune_value(rev.params, name)), atol=1e-6
        )
    np.testing.assert_allclose(fwd.multipliers, rev.multipliers, rtol=1e-5)
    assert fwd.n_grad_evals > 0 and fwd.n_traces == 1


def tune_value(p, path):
    for part in path.split("."):
        p = getattr(p, part)
    return p


def test_forward_mode_through_a_diffrax_solve_matches_reverse_mode():
    # damped oscillator x'' + c x' + k x = 0, x(0) = 1: tune (k, c) so that x(2 s) is 0.1 and
    # the integral of x² is small; forward mode needs diffrax.ForwardMode, reverse the default
    def make_loss(adjoint):
        def loss(p):
            k, c = p.spring.k, p.spring.c

            def field(t, y, args):
                return jnp.stack([y[1], -c * y[1] - k * y[0]])

            sol = diffrax.diffeqsolve(
                diffrax.ODETerm(field),
                diffrax.Tsit5(),
                0.0,
                2.0,
                0.01,
                jnp.array([1.0, 0.0]),
                saveat=diffrax.SaveAt(ts=jnp.linspace(0.0, 2.0, 21)),
                stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-10),
                adjoint=adjoint,
            )
            x = sol.ys[:, 0]
            return (x[-1] - 0.1) ** 2 + 1e-2 * jnp.mean(x**2), x[-1]

        return loss

    kw = dict(
        free={"spring.k": (0.5, 20.0), "spring.c": (0.05, 5.0)},
        constraints=lambda p, x_end: -x_end - 0.2,  # x(2) >= -0.2
        has_aux=True,
        steps=4,  # a few steps, one round: the same gradients give the same iterates
        outer_rounds=1,
        progress=False,
    )
    rev = tune.minimize(make_loss(diffrax.RecursiveCheckpointAdjoint()), car(k=2.0), **kw)
    fwd = tune.minimize(make_loss(diffrax.ForwardMode()), car(k=2.0), mode="forward", **kw)
    assert len(rev.loss_history) == len(fwd.loss_history) == 4
    assert rev.loss_history[-1] < 0.5 * rev.loss_history[0]  # it moved
    np.testing.assert_allclose(fwd.grad_norm_history, rev.grad_norm_history, rtol=1e-7)
    np.testing.assert_allclose(fwd.loss_history, rev.loss_history, rtol=1e-9)
    for name in ("spring.k", "spring.c"):
        np.testing.assert_allclose(fwd.param_history[name], rev.param_history[name], rtol=1e-9)
    # the reverse-only solve cannot be differentiated in forward mode, and vice versa: the
    # mode is what makes a ForwardMode solve tunable at all
    with pytest.raises(Exception):  # noqa: B017, PT011 - JAX's own error for reverse of ForwardMode
        tune.minimize(make_loss(diffrax.ForwardMode()), car(k=2.0), mode="reverse", **kw)


def test_bad_mode_raises():
    with pytest.raises(ValueError, match=r"mode must be one of 'reverse', 'forward'; got 'fwd'"):
        tune.minimize(lambda p: p.spring.k**2, car(), free={"spring.k": (0.5, 2.0)}, mode="fwd")


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "free, match",
    [
        (
            {"spring.kk": (0.5, 2.0)},
            r"free: 'spring.kk': 'kk' is not a field of Spring \(at 'spring'\); fields: k, c",
        ),
        ({"sprin.k": (0.5, 2.0)}, r"free: 'sprin' is not a field of Car; fields: mass, spring"),
        ({"spring.k.x": (0.5, 2.0)}, r"'x' is not a field of .* \(at 'spring.k'\); fields: none"),
        ({"n": (1, 3)}, r"free: 'n' is a static field of Car"),
        ({"spring": (0.5, 2.0)}, r"free: params0.spring must be a real float scalar"),
        ({"spring..k": (0.5, 2.0)}, r"malformed"),
    ],
)
def test_bad_path_raises_naming_it_and_the_fields_there(free, match):
    with pytest.raises((ValueError, TypeError), match=match):
        tune.minimize(lambda p: p.spring.k**2, car(), free=free, progress=False)


@pytest.mark.parametrize(
    "free, match",
    [
        (
            {"spring.k": (0.0, 5.0)},
            r"free\['spring.k'\] = \(0.0, 5.0\): its lower bound 0.0 admits spring.k = 0, "
            r"which test_tune_paths.Spring refuses \(k must be finite and > 0",
        ),
        (
            {"spring.c": (None, 1.0)},
            r"free\['spring.c'\] = \(None, 1.0\): its open lower bound .* admits spring.c = "
            r".*which test_tune_paths.Spring refuses \(c must be >= 0",
        ),
        (
            {"spring.k": (0.5, 3.0), "spring.c": (-0.5, 1.0)},
            r"free\['spring.c'\].*lower bound -0.5 admits spring.c = -0.5",
        ),
    ],
)
def test_nested_bound_the_class_refuses_is_refused_before_the_start(free, match):
    traced = []

    def loss(p):
        traced.append(True)
        return p.spring.k**2 + p.spring.c**2

    with pytest.raises(ValueError, match=match):
        tune.minimize(loss, car(), free=free)
    assert not traced  # refused before the loss was ever evaluated
