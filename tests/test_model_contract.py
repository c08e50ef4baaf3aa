"""The one contract of every model in ``maglev_jax.models`` (docs/contract.md): a checker,
:func:`check_model`, run over every model module found by ``pkgutil.iter_modules``, and run on
fake modules that break the contract, to show that the checker can fail."""

from __future__ import annotations

import inspect
import pkgutil
import types

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import maglev_jax.models
from maglev_jax import drives, lti
from maglev_jax.guideway import geometry, profiles
from maglev_jax.simulate import Trajectory

MODEL_NAMES = sorted(
    info.name for info in pkgutil.iter_modules(maglev_jax.models.__path__)
    if not info.name.startswith("_")
)  # fmt: skip


def _profile():
    return profiles.random_walk_modules(jax.random.key(0), 60.0, 0.05, 3e-3, 15.0)


# How to excite each time-domain model for the check: params -> (drive, excitation, short t1)
EXAMPLES = {
    "heave2dof": lambda p: (drives.ConstantSpeed(20.0, start=1.0), _profile(), 0.2),
    "eds_takeoff": lambda p: (drives.TakeOff(), None, 0.2),
    "eds_rigid6dof": lambda p: (drives.ConstantSpeed(20.0), None, 0.05),
    "ems_switch": lambda p: (drives.ConstantSpeed(5.0, start=-3.0), None, 0.02),
    "ems_guideway": lambda p: (drives.Standing(), None, 0.05),
    "transrapid_vertical": lambda p: (
        drives.ConstantSpeed(27.0, start=maglev_jax.models.transrapid_vertical.pass_span(p)[0]),
        None,
        0.02,
    ),
    "intercar_curving": lambda p: (
        drives.ConstantSpeed(10.0),
        geometry.CompoundAlignment.kimm_curve(180.0, arc_length=20.0),
        0.2,
    ),
}


def _names(fn) -> list[str]:
    return list(inspect.signature(fn).parameters)


def _finite(tree, what):
    for leaf in jax.tree_util.tree_leaves(tree):
        assert np.all(np.isfinite(np.asarray(leaf))), f"{what} is not finite"


def _presets(mod):
    names = [k for k, v in vars(mod.Params).items()
             if isinstance(v, classmethod) and not k.startswith("_")]  # fmt: skip
    assert names, f"{mod.__name__}.Params has no preset classmethod"
    out = []
    for k in names:
        p = getattr(mod.Params, k)()
        assert isinstance(p, mod.Params), f"{mod.__name__}.Params.{k}() is not a Params"
        out.append(p)
    return out


def _check_state_space(mod, params):
    assert _names(mod.state_space)[:1] == ["params"], f"{mod.__name__}.state_space(params)"
    sys = mod.state_space(params)
    assert isinstance(sys, lti.StateSpace), f"{mod.__name__}.state_space is no StateSpace"
    for part, n in (("inputs", sys.B.shape[-1]), ("outputs", sys.C.shape[-2]),
                    ("states", sys.A.shape[-1])):  # fmt: skip
        names = getattr(sys, part)
        assert len(names) == n and all(isinstance(s, str) and s for s in names), (
            f"{mod.__name__}.state_space: {part} must name each of its {n} entries"
        )


def _check_layout(mod, params, y0):
    if hasattr(mod, "STATES"):
        layout = mod.STATES
    else:
        assert hasattr(mod, "state_names"), f"{mod.__name__}: neither STATES nor state_names"
        layout = mod.state_names(params)
    if isinstance(y0, dict):
        keys = tuple(layout) if not isinstance(layout, dict) else tuple(layout)
        assert set(y0) == set(keys), f"{mod.__name__}: state keys {set(y0)} != {set(keys)}"
        if isinstance(layout, dict):
            for k, shape in layout.items():
                assert jnp.shape(y0[k]) == tuple(shape), f"{mod.__name__}: state {k} shape"
    else:
        assert all(isinstance(s, str) for s in layout), f"{mod.__name__}: state names"
        assert jnp.shape(y0) == (len(layout),), f"{mod.__name__}: state shape (n,)"


def _call(what, fn, *a, **kw):
    try:
        return fn(*a, **kw)
    except Exception as e:  # a contract breach reads as a failed check, not a crash
        raise AssertionError(f"{what} failed on the contract's arguments: {e!r}") from e


def _check_time_domain(mod, params, example):
    name = mod.__name__
    for fn in ("vector_field", "outputs", "initial_state", "run"):
        assert callable(getattr(mod, fn, None)), f"{name} has no {fn}"
    for fn in ("vector_field", "outputs"):
        assert _names(getattr(mod, fn))[:3] == ["t", "y", "args"], f"{name}.{fn}(t, y, args)"
    for fn in ("initial_state", "run"):
        sig = inspect.signature(getattr(mod, fn))
        ps = list(sig.parameters.values())
        assert [q.name for q in ps[:3]] == ["params", "drive", "excitation"], (
            f"{name}.{fn} must take (params, drive, excitation=None)"
        )
        assert ps[2].default is None, f"{name}.{fn}: excitation defaults to None"
        rest = [q for q in ps[3:] if q.kind is not inspect.Parameter.VAR_KEYWORD]
        assert all(q.kind is inspect.Parameter.KEYWORD_ONLY for q in rest), (
            f"{name}.{fn}: options after excitation are keyword-only"
        )
    run_sig = inspect.signature(mod.run).parameters
    assert run_sig["t1"].default is None and "n_save" in run_sig, f"{name}.run(*, t1=None, n_save)"
    assert any(q.kind is inspect.Parameter.VAR_KEYWORD for q in run_sig.values()), (
        f"{name}.run passes **simulate_kwargs on"
    )
    outs = getattr(mod, "OUTPUTS", None)
    assert isinstance(outs, tuple) and all(isinstance(s, str) for s in outs), f"{name}.OUTPUTS"

    drive, excitation, t1 = example(params)
    args = drives.Args(params, drive, excitation)
    # compiled: the big models take seconds op by op, a fraction of that compiled
    y0 = _call(f"{name}.initial_state", eqx.filter_jit(mod.initial_state), params, drive,
               excitation)  # fmt: skip

    @eqx.filter_jit
    def at_start(y, args):
        return mod.vector_field(0.0, y, args), mod.outputs(0.0, y, args)

    _check_layout(mod, params, y0)
    dy, o = _call(f"{name}.vector_field/outputs", at_start, y0, args)
    assert jax.tree_util.tree_structure(dy) == jax.tree_util.tree_structure(y0), (
        f"{name}.vector_field: dy/dt must have the state's structure"
    )
    for a, b in zip(jax.tree_util.tree_leaves(dy), jax.tree_util.tree_leaves(y0), strict=True):
        assert jnp.shape(a) == jnp.shape(b), f"{name}.vector_field: dy/dt shape"
    _finite(dy, f"{name}.vector_field at the initial state")
    # a plain 3-tuple is converted (traced only: the values are the same code's)
    plain = _call(f"{name}.vector_field on a 3-tuple", jax.eval_shape,
                  lambda y: mod.vector_field(0.0, y, tuple(args)), y0)  # fmt: skip
    assert jax.tree_util.tree_structure(plain) == jax.tree_util.tree_structure(dy)
    assert isinstance(o, dict) and set(o) == set(outs), f"{name}.outputs keys != OUTPUTS"
    _finite(o, f"{name}.outputs at the initial state")
    for bad in ((params, drive), params, [params, drive, excitation], (params, drive, 1, 2)):
        try:
            mod.vector_field(0.0, y0, bad)
        except TypeError:
            continue
        except Exception as e:
            raise AssertionError(f"{name}.vector_field: args {bad!r:.40} raised {e!r}") from e
        raise AssertionError(f"{name}.vector_field accepted args of the wrong shape")
    tr = _call(f"{name}.run", mod.run, params, drive, excitation, t1=t1, n_save=3)
    assert isinstance(tr, Trajectory), f"{name}.run returns a simulate.Trajectory"
    assert bool(tr.ok), f"{name}.run: the short solve failed"
    assert set(tr.outputs) == set(outs), f"{name}.run: Trajectory.outputs keys != OUTPUTS"
    _finite((tr.ys, tr.outputs), f"{name}.run's trajectory")


def check_model(mod, example=None) -> None:
    """Assert that ``mod`` follows the model contract of docs/contract.md (AssertionError naming
    the breach otherwise). ``example(params) -> (drive, excitation, t1)`` excites a
    time-domain model (default: :data:`EXAMPLES` by the module's short name)."""
    name = mod.__name__
    assert getattr(mod, "KIND", None) in ("linear", "time_domain"), f"{name}.KIND"
    assert inspect.isclass(getattr(mod, "Params", None)) and issubclass(mod.Params, eqx.Module), (
        f"{name}.Params must be an equinox Module"
    )
    presets = _presets(mod)
    if mod.KIND == "linear" or hasattr(mod, "state_space"):
        assert callable(getattr(mod, "state_space", None)), f"{name} has no state_space"
        _check_state_space(mod, presets[0])
    if mod.KIND == "linear":
        return
    example = EXAMPLES[name.rsplit(".", 1)[-1]] if example is None else example
    _check_time_domain(mod, presets[0], example)


def test_every_model_is_found():
    assert set(MODEL_NAMES) >= set(EXAMPLES) | {"active_heave"}
    assert len(MODEL_NAMES) == 8


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_model_follows_the_contract(name):
    check_model(getattr(maglev_jax.models, name))


def _fake(**changes):
    """A copy of heave2dof with some names changed (``None`` deletes one)."""
    base = maglev_jax.models.heave2dof
    fake = types.ModuleType("fake_heave2dof")
    fake.__dict__.update({k: v for k, v in vars(base).items() if not k.startswith("__")})
    for k, v in changes.items():
        if v is None:
            delattr(fake, k)
        else:
            setattr(fake, k, v)
    return fake


def _two_tuple_vector_field(t, y, args):
    params, guideway = args  # the old layout: no drive
    return maglev_jax.models.heave2dof.vector_field(t, y, (params, None, guideway))


def _lax_vector_field(t, y, args):
    return jnp.zeros_like(y) + 0.0 * args[0].m1  # accepts any args: no TypeError


def _old_runner(params, speed, *, t1=None, n_save=3, **kw):
    return None


@pytest.mark.parametrize(
    "changes",
    [
        {"run": None},
        {"KIND": "nonlinear"},
        {"OUTPUTS": ("carbody_acc",)},
        {"vector_field": _two_tuple_vector_field},
        {"vector_field": _lax_vector_field},
        {"run": _old_runner},
    ],
    ids=["no run", "bad KIND", "wrong OUTPUTS", "old args layout", "no TypeError", "old runner"],
)
def test_checker_fails_on_a_module_off_the_contract(changes):
    example = EXAMPLES["heave2dof"]
    check_model(_fake(), example)  # the unchanged copy passes
    with pytest.raises(AssertionError):
        check_model(_fake(**changes), example)


class _Rail(eqx.Module):
    """A rail at height ``r`` [m] rising at ``rate`` [m/s]: an excitation callable t -> (r, ṙ)."""

    r: jax.Array
    rate: jax.Array

    def __call__(self, t):
        return self.r, self.rate


def test_linearize_takes_the_contract_args_by_path():
    # lti.linearize on a model's own vector field and args, its inputs named by their path into
    # drives.Args, gives the model's state-space form (heave2dof with its linear primary)
    hv = maglev_jax.models.heave2dof
    p = hv.Params.ga_urban_maglev("half")
    args = drives.Args(p, drives.ConstantSpeed(20.0), _Rail(jnp.asarray(0.0), jnp.asarray(0.0)))
    lin = lti.linearize(hv.vector_field, jnp.zeros(4), args,
                        inputs=("excitation.r", "excitation.rate"))  # fmt: skip
    ref = hv.state_space(p)
    assert lin.inputs == ("excitation.r", "excitation.rate")
    np.testing.assert_allclose(lin.A, ref.A, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(lin.B, ref.B, rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="excitation.height"):
        lti.linearize(hv.vector_field, jnp.zeros(4), args, inputs=("excitation.height",))
