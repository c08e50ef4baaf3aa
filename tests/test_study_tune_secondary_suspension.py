"""studies/tune_secondary_suspension.py: its smoke run meets the issue's acceptance, its
headline rows, and its losses' autodiff gradients against central differences at random points
in the bounds."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study
from maglev_jax.models import heave2dof


def check_tuning_headlines(s):
    """Issue acceptance: within 1 % of the grid's best feasible loss (or better), at least 10x
    fewer evaluations than the grid and fewer than Nelder-Mead, constraints holding."""
    assert s["loss_tuned"] <= 1.01 * s["loss_grid_best"]
    assert s["loss_tuned"] < s["loss_paper"]
    assert 10 * s["evals_gradient"] <= s["evals_grid"]
    assert s["evals_gradient"] < s["evals_nelder_mead"]
    assert s["constraints_hold"]
    assert all(g <= 1e-6 for g in s["constraints_tuned_mm"].values())


def test_tune_secondary_suspension_smoke(tmp_path):
    mod = load_study("tune_secondary_suspension")
    s = mod.main(["--smoke", "--td-sets", "0", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "tune_secondary_suspension.png").stat().st_size > 50_000
    check_tuning_headlines(s)
    assert s["time_domain"] is None
    rows = mod.headline(s)
    assert [r.kind for r in rows] == [study.OWN_CHECK, study.OWN_CHECK, study.REPORTED]
    assert rows[0].agrees  # tuned below the paper design, constraints holding


@pytest.mark.slow
def test_tune_secondary_suspension_time_domain_smoke(tmp_path):
    s = load_study("tune_secondary_suspension").main(
        ["--smoke", "--out", str(tmp_path), "--no-progress"]
    )
    check_tuning_headlines(s)
    assert all(s["time_domain"]["fd_optimum_within_3se"].values())


@pytest.fixture(scope="module")
def tuning_study():
    mod = load_study("tune_secondary_suspension")
    return mod


def random_points(mod, n=3, seed=0):
    base = heave2dof.Params.ga_urban_maglev()
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = {}
        for name, (lo, hi) in mod.free_bounds(base).items():
            u = rng.uniform(0.05, 0.95)
            x[name] = (
                float(np.exp(np.log(lo) + u * np.log(hi / lo))) if lo > 0 else lo + u * (hi - lo)
            )
        out.append(x)
    return base, out


def check_gradient(fn, base, mod, points, rtol):
    """fn(params) -> 1-D array; compare jax.jacrev with central differences per free field."""

    @jax.jit
    def f(v):
        return jnp.atleast_1d(fn(base.replace(k2=v[0], c2=v[1], c1=v[2])))

    jac = jax.jit(jax.jacrev(f))
    for x in points:
        check_point(f, jac, x, rtol)


def check_point(f, jac, x, rtol):
    v = jnp.array([x["k2"], x["c2"], x["c1"]])
    J = np.asarray(jac(v))
    f0 = np.abs(np.asarray(f(v)))
    for i in range(3):
        h = 1e-4 * float(v[i])
        e = jnp.zeros(3).at[i].set(h)
        fd = (np.asarray(f(v + e)) - np.asarray(f(v - e))) / (2 * h)
        # relative to the derivative, or, for entries nearly flat in this parameter, to the
        # function's own scale per unit relative change of the parameter (its elasticity)
        tol = rtol * (np.abs(fd) + f0 / abs(float(v[i])))
        assert np.all(np.abs(J[:, i] - fd) <= tol), (
            f"d/d{['k2', 'c2', 'c1'][i]} at {x}: autodiff {J[:, i]} vs central differences {fd}"
        )
        assert np.any(np.abs(fd) > 10 * tol), "the check must not be vacuous"


def test_frequency_domain_loss_and_constraints_gradients(tuning_study):
    mod = tuning_study
    base, points = random_points(tuning_study)

    def every_loss(p):  # one compiled function for the loss, each constraint and the penalty
        return jnp.concatenate(
            [
                jnp.atleast_1d(mod.fd_loss(p)),
                mod.fd_constraints(p),
                jnp.atleast_1d(mod.penalised(p)),
            ]
        )

    check_gradient(every_loss, base, mod, points, rtol=1e-5)


def test_time_domain_loss_and_constraints_gradients(tuning_study):
    mod = tuning_study
    make = mod.td_problem(2, t_end=2.0, dt=2e-3, t_settle=0.5, dx=0.1)
    loss, constraints = make(jax.random.split(jax.random.key(7), 2))
    base, points = random_points(mod, seed=1)
    check_gradient(
        lambda p: jnp.concatenate([jnp.atleast_1d(loss(p)), constraints(p)]),
        base,
        mod,
        points,
        rtol=1e-5,
    )
