"""The run-time error tier (docs/errors.md): a *traced* bad value raises at run time (equinox's
``EQX_ON_ERROR=raise``, the default) or becomes NaN (``EQX_ON_ERROR=nan``, tested in a subprocess
since equinox reads it at import); it never comes back as a plausible finite number. Valid traced
values give exactly the results of the unchecked code, and gradients flow.

The exception class depends on the wrapper (an ``equinox.EquinoxRuntimeError`` under a bare
``vmap``/``eqx.filter_jit``, an XLA runtime error under ``jax.jit``), so the tests match the
message, which names the argument and the allowed range.

Sections: guideway profiles (``Profile.sample``, ``Traverse``), guideway spectra, the
EQX_ON_ERROR=nan mode (magnet laws: tests/test_magnets_ems.py; per-step laws are unguarded;
lti/simulate: tests/test_lti.py, tests/test_simulate.py, tests/test_runtime_nan_mode.py).
"""

import json
import os
import subprocess
import sys
import textwrap
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.guideway import profiles as pr
from maglev_jax.guideway import spectra as sp
from maglev_jax.simulate import simulate
from maglev_jax.sweep import sweep

# A tiny profile: 41 samples on [0, 10] m (dx = 0.25 m, omega_max = pi/dx: dt <= dx/V).
DX = 0.25
PROF = pr.Profile(np.sin(0.7 * np.arange(41.0)) * 1e-3, None, 0.0, DX)
DT, N_STEPS = 0.01, 51  # span 0.5·V m: V <= 20 m/s stays on the profile; dt <= dx/V
W = jnp.linspace(0.5, 60.0, 7)  # rad/s
GERMAN = partial(sp.german, level="low")


def sample_value(v, dt=DT, n=N_STEPS, x_start=None):
    return PROF.sample(v, dt, n, x_start=x_start)[0]


# ------------------------------------------------------------------ guideway profiles: raise


def test_profile_sample_traced_speed_past_the_end_raises_under_jit():
    f = jax.jit(sample_value)
    assert np.all(np.isfinite(np.asarray(f(19.0))))
    with pytest.raises(Exception, match=r"n_steps/speed: the traversed span .*\[0\.0, 10\.0\] m"):
        f(25.0)  # ends at 12.5 m > 10 m: held at the end value before


def test_profile_sample_traced_speed_past_the_end_raises_under_vmap():
    with pytest.raises(Exception, match="n_steps/speed"):
        jax.vmap(sample_value)(jnp.array([5.0, 10.0, 22.0]))
    with pytest.raises(Exception, match="n_steps/speed"):
        jax.jit(jax.vmap(sample_value))(jnp.array([5.0, 22.0]))


def test_profile_sample_traced_x_start_outside_raises():
    with pytest.raises(Exception, match="x_start must lie in the profile's range"):
        jax.jit(lambda x: sample_value(5.0, x_start=x))(-1.0)
    with pytest.raises(Exception, match="n_steps/speed"):
        jax.jit(lambda x: sample_value(5.0, x_start=x))(9.0)  # 9 + 2.5 m > 10 m


def test_profile_sample_traced_coarse_dt_raises():
    # span 4·0.05·10 = 2 m is on the profile, but dt = 0.05 s > dx/V = 0.025 s aliases
    with pytest.raises(Exception, match=r"dt must be <= pi/\(speed\*omega_max\)"):
        jax.jit(lambda v: sample_value(v, dt=0.05, n=5))(10.0)
    with pytest.raises(Exception, match=r"dt must be <= pi/\(speed\*omega_max\)"):
        jax.jit(lambda dt: sample_value(10.0, dt=dt, n=5))(0.05)  # traced dt, concrete speed
    with pytest.raises(Exception, match="dt must be finite and > 0"):
        jax.jit(lambda dt: sample_value(10.0, dt=dt, n=5))(-0.01)


@pytest.mark.parametrize("v", [-10.0, 0.0, np.nan])
def test_profile_sample_traced_bad_speed_raises(v):
    with pytest.raises(Exception, match="speed must be finite and > 0 m/s"):
        jax.jit(sample_value)(v)


def test_profile_sample_in_a_sweep_past_the_end_raises():
    def case(speed):
        r, rdot = PROF.sample(speed, DT, N_STEPS)
        return {"rms": jnp.sqrt(jnp.mean(r**2)), "rate_end": rdot[-1]}

    ok = sweep(case, {"speed": np.array([5.0, 10.0])}, chunk_size=2, progress=False)
    assert np.all(np.isfinite(ok["rms"].values))
    with pytest.raises(Exception, match="n_steps/speed"):
        sweep(case, {"speed": np.array([5.0, 10.0, 22.0])}, chunk_size=2, progress=False)


def test_profile_sample_in_a_sweep_with_a_too_coarse_dt_raises():
    # dt = 0.05 s is fine at 2 m/s (dx/V = 0.125 s) but aliases at 10 m/s (dx/V = 0.025 s); the
    # span (5 samples) stays on the profile at both speeds
    def case(speed):
        r, _ = PROF.sample(speed, 0.05, 5)
        return {"rms": jnp.sqrt(jnp.mean(r**2))}

    ok = sweep(case, {"speed": np.array([1.0, 2.0])}, chunk_size=2, progress=False)
    assert np.all(np.isfinite(ok["rms"].values))
    with pytest.raises(Exception, match=r"dt must be <= pi/\(speed\*omega_max\)"):
        sweep(case, {"speed": np.array([2.0, 10.0])}, chunk_size=2, progress=False)


def test_traverse_checks_its_span_once_at_construction():
    # concrete: eager ValueError naming t_end/speed (and x_start)
    with pytest.raises(ValueError, match="t_end/speed"):
        pr.Traverse(PROF, 25.0, t_end=0.5)
    with pytest.raises(ValueError, match="x_start"):
        pr.Traverse(PROF, 5.0, x_start=11.0)
    # traced: at run time, in the constructor (not per call)
    road = jax.jit(lambda v, t: pr.Traverse(PROF, v, t_end=0.5)(t))
    np.testing.assert_array_equal(road(19.0, 0.25)[0], pr.Traverse(PROF, 19.0)(0.25)[0])
    with pytest.raises(Exception, match=r"t_end/speed: the traversed span .*\[0\.0, 10\.0\] m"):
        road(25.0, 0.1)
    with pytest.raises(Exception, match="speed must be finite and > 0 m/s"):
        jax.jit(lambda v: pr.Traverse(PROF, v)(0.1))(-5.0)
    with pytest.raises(Exception, match="t_end/speed"):
        jax.vmap(lambda v: pr.Traverse(PROF, v, t_end=0.5)(0.1))(jnp.array([10.0, 30.0]))


def test_traverse_in_a_solve_valid_speed_solves_and_too_fast_raises():
    """The span check runs once, before the solve (diffrax's initial step-size probe may
    evaluate the excitation past t_end, so a per-call check would fire on a valid solve)."""

    def f(t, y, road):
        r, rdot = road(t)
        return -50.0 * (y - r) + rdot

    @jax.jit
    def run(v):
        tr = simulate(f, jnp.zeros(()), 0.5, args=pr.Traverse(PROF, v, t_end=0.5), n_save=6)
        return tr.ys

    ys = run(20.0)  # ends exactly at 10 m
    assert np.all(np.isfinite(np.asarray(ys)))
    with pytest.raises(Exception, match="t_end/speed"):
        run(21.0)


# ------------------------------------------------------------------ guideway profiles: valid


def test_profile_sample_valid_traced_values_are_unchanged_and_differentiable():
    # the unchecked kernel is what Profile.sample ran before under jit/vmap
    def unchecked(v):
        return pr._sample(PROF.elevation, PROF.x0, PROF.dx, PROF.x0, v, DT, N_STEPS)

    for v in (5.0, 13.7, 20.0):
        got = jax.jit(lambda s: PROF.sample(s, DT, N_STEPS))(v)
        ref = jax.jit(unchecked)(v)
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_array_equal(a, b)
    speeds = jnp.array([5.0, 13.7, 20.0])
    got = jax.vmap(lambda s: PROF.sample(s, DT, N_STEPS))(speeds)
    ref = jax.vmap(unchecked)(speeds)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(a, b)

    def loss(v, sample=lambda v: PROF.sample(v, DT, N_STEPS)):
        value, rate = sample(v)
        return jnp.sum(value**2) + jnp.sum(rate**2)

    g = float(jax.grad(loss)(13.7))
    assert g == float(jax.grad(partial(loss, sample=unchecked))(13.7))
    h = 1e-6
    np.testing.assert_allclose(g, (loss(13.7 + h) - loss(13.7 - h)) / (2 * h), rtol=1e-6)


# ------------------------------------------------------------------ guideway spectra


@pytest.mark.parametrize("v", [-20.0, 0.0, np.nan])
def test_spectra_traced_bad_speed_raises(v):
    msg = "speed must be finite and > 0 m/s"
    with pytest.raises(Exception, match=msg):
        jax.jit(lambda s: sp.temporal(GERMAN, W, s))(v)  # was -G: a negative PSD
    with pytest.raises(Exception, match=msg):
        jax.jit(lambda s: sp.random_walk_modules(W, s, 3e-3, 15.0))(v)
    with pytest.raises(Exception, match=msg):
        jax.jit(lambda s: sp.pad_averaging(W, s, 3.6))(v)


def test_spectra_traced_bad_speed_in_vmap_and_bad_parameters_raise():
    with pytest.raises(Exception, match="speed must be finite and > 0 m/s"):
        jax.vmap(lambda s: sp.temporal(GERMAN, W, s))(jnp.array([20.0, -20.0]))
    with pytest.raises(Exception, match="module_length must be finite and > 0 m"):
        jax.jit(lambda L: sp.random_walk_modules(W, 20.0, 3e-3, L))(-15.0)
    with pytest.raises(Exception, match="sigma must be finite and > 0 m"):
        jax.jit(lambda s: sp.random_walk_modules_spatial(W, s, 15.0))(-3e-3)
    with pytest.raises(Exception, match="pad_length must be finite and > 0 m"):
        jax.jit(lambda L: sp.pad_averaging(W, 20.0, L))(-3.6)
    with pytest.raises(Exception, match="A must be finite and > 0"):
        jax.jit(lambda a: sp.power_law(W, a))(-1e-6)


def test_spectra_valid_traced_values_are_unchanged_and_differentiable():
    """Each function against a transcription of its unchecked body, bit for bit (composed under
    one jit they may differ in the last bit: the check is a boundary for XLA's rewrites)."""
    sigma, L = jnp.asarray(3e-3), jnp.asarray(15.0)

    def rw_spatial(om):
        return sigma**2 / (jnp.pi * L * om**2) * sp._sinc2_half(om * L)

    pairs = [
        (lambda v: sp.temporal(GERMAN, W, v), lambda v: GERMAN(W / v) / v),
        (lambda v: sp.pad_averaging(W, v, 3.6), lambda v: sp._sinc2_half(W * 3.6 / v)),
        (lambda v: sp.random_walk_modules(W, v, sigma, L), lambda v: rw_spatial(W / v) / v),
    ]
    speeds = jnp.array([5.0, 20.0, 44.4])
    for checked, raw in pairs:
        for v in speeds:
            np.testing.assert_array_equal(jax.jit(checked)(v), jax.jit(raw)(v))
        np.testing.assert_array_equal(jax.vmap(checked)(speeds), jax.vmap(raw)(speeds))
        g, g_raw = (jax.grad(lambda v, f=f: jnp.sum(f(v)))(20.0) for f in (checked, raw))
        assert float(g) == float(g_raw) and np.isfinite(float(g))
    gL = jax.grad(lambda L: jnp.sum(sp.random_walk_modules(W, 20.0, 3e-3, L)))(15.0)
    assert np.isfinite(float(gL))


# ------------------------------------------------------------------ magnet force laws


# ------------------------------------------------------------------ EQX_ON_ERROR=nan

NAN_MODE_SCRIPT = textwrap.dedent(
    """
    import json
    from functools import partial

    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    from maglev_jax.guideway import profiles as pr
    from maglev_jax.guideway import spectra as sp
    from maglev_jax.magnets import ems
    from maglev_jax.sweep import sweep

    prof = pr.Profile(np.sin(0.7 * np.arange(41.0)) * 1e-3, None, 0.0, 0.25)
    w = jnp.linspace(0.5, 60.0, 7)
    german = partial(sp.german, level="low")
    mp = ems.EMSMagnetParams.korea_urban()


    def sample(v):
        return prof.sample(v, 0.01, 51)

    def all_nan(x):
        return bool(np.all(np.isnan(np.concatenate([np.ravel(a) for a in x]))))

    def case(speed):
        return {"rms": jnp.sqrt(jnp.mean(prof.sample(speed, 0.01, 51)[0] ** 2))}

    ds = sweep(case, {"speed": np.array([5.0, 40.0])}, chunk_size=2, progress=False)
    good = jax.jit(lambda v: prof.sample(v, 0.01, 51))(19.0)
    out = {
        "sample_past_end": all_nan(jax.jit(lambda v: prof.sample(v, 0.01, 51))(25.0)),
        "sample_vmap": all_nan(jax.vmap(sample)(jnp.array([5.0, 22.0]))),
        "sample_coarse_dt": all_nan(jax.jit(lambda v: prof.sample(v, 0.05, 5))(10.0)),
        "sample_negative_speed": all_nan(jax.jit(lambda v: prof.sample(v, 0.01, 51))(-5.0)),
        "sweep": all_nan([ds["rms"].values]),
        "traverse": all_nan(jax.jit(lambda v: pr.Traverse(prof, v, t_end=0.5)(0.1))(25.0)),
        "temporal": all_nan([jax.jit(lambda v: sp.temporal(german, w, v))(-20.0)]),
        "random_walk": all_nan([jax.jit(lambda v: sp.random_walk_modules(w, v, 3e-3, 15))(-20.0)]),
        "pad_averaging": all_nan([jax.jit(lambda v: sp.pad_averaging(w, v, 3.6))(-20.0)]),
        "linearization": all_nan([jax.jit(lambda z: ems.linearization(mp, 24, z)["K_z"])(-0.008)]),
        "valid_is_finite": bool(np.all(np.isfinite(np.asarray(good[0])))),
    }
    print(json.dumps(out))
    """
)


def test_traced_bad_values_become_nan_under_eqx_on_error_nan():
    env = dict(os.environ, EQX_ON_ERROR="nan")
    r = subprocess.run(
        [sys.executable, "-c", NAN_MODE_SCRIPT],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == {k: True for k in out} and len(out) == 11, out
