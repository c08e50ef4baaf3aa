"""losses.time_domain_rms: any input layout (``inputs`` + ``drive_inputs``), integer seeds as
``sweep`` hands them out, and its errors. The system is a one-mass oscillator on the guideway,
small enough to check against scipy.signal.lsim."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from maglev_jax import guideway, losses, lti

DT, T_END, T_SETTLE, DX = 2e-3, 1.0, 0.3, 0.05  # [s], [s], [s], [m]: dt <= dx/V at 20 m/s
SPEEDS = (10.0, 20.0)  # [m/s]
SEEDS = (3, 5, 11)
F0 = 50.0  # [N]


class Oscillator(eqx.Module):
    m: float = 500.0  # [kg]
    k: float = 2.0e5  # [N/m]
    c: float = 4.0e3  # [N s/m]


def state_space(p: Oscillator) -> lti.StateSpace:
    """m ẍ = −k (x − r) − c (ẋ − ṙ) + f: states (x, ẋ), inputs (r, ṙ, f)."""
    a, b = -p.k / p.m, -p.c / p.m
    A = jnp.array([[0.0, 1.0], [a, b]])
    B = jnp.array([[0.0, 0.0, 0.0], [-a, -b, 1 / p.m]])
    C = jnp.array([[1.0, 0.0], [a, b], [1.0, 0.0]])
    D = jnp.array([[0.0, 0.0, 0.0], [-a, -b, 1 / p.m], [-1.0, 0.0, 0.0]])
    return lti.StateSpace(
        A, B, C, D, inputs=("guideway", "guideway_rate", "force"),
        outputs=("disp", "acc", "stroke"), states=("x", "v"),
    )  # fmt: skip


def profile(key):
    length = max(SPEEDS) * T_END + 4 * DX
    return guideway.profiles.random_walk_modules(key, length, DX, 3e-3, 15.0)


def force_and_guideway(prof, v, dt, n_steps):
    """(f, r, ṙ): a speed-dependent force around F0 [N], then the guideway [m, m/s]."""
    t = jnp.arange(n_steps) * dt
    r, rdot = prof.sample(v, dt, n_steps)
    return jnp.stack([F0 * (1 + jnp.sin(0.3 * v * t)), r, rdot], axis=1)


@eqx.filter_jit
def _rms_jit(keys, c, kw):
    return losses.time_domain_rms(
        state_space, Oscillator(c=c), jnp.asarray(SPEEDS), profile, keys, **kw
    )


def _rms(keys, c=4.0e3, **kw):
    """Compiled (eager dispatch of the synthesis is the slow part on two cores); the keyword
    arguments are static, the keys and the damping traced."""
    base = dict(outputs=("disp", "acc"), dt=DT, t_end=T_END, t_settle=T_SETTLE)
    return _rms_jit(keys, jnp.asarray(c), {**base, **kw})


def test_integer_seeds_give_the_same_as_their_keys():
    seeds = jnp.asarray(SEEDS)  # traced integers inside the compiled call, as a sweep gives
    by_seed = _rms(seeds, weightings={"acc": "Wk"})
    # the keys built one by one, batched as the seeds are (a batch of another size may differ in
    # the last bit: XLA vectorises differently)
    typed = _rms(jnp.stack([jax.random.key(s) for s in SEEDS]), weightings={"acc": "Wk"})
    raw = _rms(jnp.stack([jax.random.PRNGKey(s) for s in SEEDS]), weightings={"acc": "Wk"})
    for o in ("disp", "acc"):
        assert by_seed[o].shape == (len(SPEEDS), len(SEEDS))
        np.testing.assert_array_equal(by_seed[o], typed[o])
        np.testing.assert_array_equal(raw[o], typed[o])
    # seeds differ, so do the profiles
    assert len(set(np.asarray(by_seed["disp"][0]).tolist())) == len(SEEDS)


def test_default_layout_is_the_guideway_value_and_rate_from_profile_sample():
    keys = jax.random.split(jax.random.key(0), 2)
    got = _rms(keys, outputs=("disp", "stroke"))
    sys = state_space(Oscillator()).select(outputs=("disp", "stroke"),
                                           inputs=("guideway", "guideway_rate"))  # fmt: skip
    i0 = int(round(T_SETTLE / DT))
    for j, key in enumerate(keys):
        prof = profile(key)
        for i, v in enumerate(SPEEDS):
            r, rdot = prof.sample(v, DT, int(round(T_END / DT)) + 1)
            x0 = -np.linalg.solve(np.asarray(sys.A), np.asarray(sys.B) @ [float(r[0]), 0.0])
            y = np.asarray(lti.lsim(sys, jnp.stack([r, rdot], 1), DT, jnp.asarray(x0)))[i0:]
            for k, o in enumerate(("disp", "stroke")):
                assert float(got[o][i, j]) == pytest.approx(np.sqrt(np.mean(y[:, k] ** 2)),
                                                            rel=1e-12)  # fmt: skip


def test_three_input_layout_matches_a_hand_computed_lsim():
    keys = jax.random.split(jax.random.key(1), 2)
    got = _rms(keys, inputs=("force", "guideway", "guideway_rate"),
               drive_inputs=force_and_guideway, outputs=("disp", "acc", "stroke"))  # fmt: skip
    full = state_space(Oscillator())
    A, B, C, D = (np.asarray(M) for M in (full.A, full.B, full.C, full.D))
    n = int(round(T_END / DT)) + 1
    t = np.arange(n) * DT
    i0 = int(round(T_SETTLE / DT))
    for j, key in enumerate(keys):
        prof = profile(key)
        for i, v in enumerate(SPEEDS):
            r, rdot = (np.asarray(a) for a in prof.sample(v, DT, n))
            f = F0 * (1 + np.sin(0.3 * v * t))
            u = np.stack([r, rdot, f], 1)  # the system's own order
            x0 = -np.linalg.solve(A, B @ np.array([r[0], 0.0, f[0]]))  # the rate at rest
            _, y, _ = scipy.signal.lsim((A, B, C, D), u, t, X0=x0)
            ref = np.sqrt(np.mean(y[i0:] ** 2, axis=0))
            for k, o in enumerate(("disp", "acc", "stroke")):
                assert float(got[o][i, j]) == pytest.approx(ref[k], rel=1e-8), (o, v)
    # the force is in: the mean static deflection F0/k shows in the displacement RMS
    assert float(jnp.min(got["disp"])) > F0 / Oscillator().k
    # holding the force's start at zero too (rate_inputs) changes only the transient
    shifted = _rms(keys, inputs=("force", "guideway", "guideway_rate"),
                   drive_inputs=force_and_guideway, rate_inputs=("force", "guideway_rate"))
    np.testing.assert_allclose(shifted["disp"], got["disp"], rtol=0.05)
    assert not np.allclose(shifted["disp"], got["disp"], rtol=1e-9)


def test_gradients_through_a_custom_layout_match_finite_differences():
    keys = jnp.asarray(SEEDS[:1])

    def loss(c):
        m = _rms(keys, c, inputs=("force", "guideway", "guideway_rate"),
                 drive_inputs=force_and_guideway, outputs=("acc",))  # fmt: skip
        return jnp.mean(m["acc"])

    g = eqx.filter_jit(jax.grad(loss))(4.0e3)
    h = 1.0
    fd = (loss(4.0e3 + h) - loss(4.0e3 - h)) / (2 * h)
    assert float(g) == pytest.approx(float(fd), rel=1e-5)


def test_bad_inputs_raise_naming_the_parameter():
    keys = jnp.asarray(SEEDS)
    with pytest.raises(TypeError, match="keys"):
        _rms(jnp.asarray([1.0, 2.0]))
    with pytest.raises(ValueError, match="keys"):
        _rms(jnp.asarray(3))
    with pytest.raises(ValueError, match="keys"):
        _rms(jnp.zeros((2, 3), int))
    with pytest.raises(TypeError, match="keys"):
        _rms(None)
    with pytest.raises(ValueError, match="inputs"):
        _rms(keys, inputs=("guideway", "shaker"))
    with pytest.raises(ValueError, match="inputs"):
        _rms(keys, inputs="guideway")
    with pytest.raises(ValueError, match="inputs"):
        _rms(keys, inputs=("guideway", "guideway"))
    with pytest.raises(TypeError, match="drive_inputs"):
        _rms(keys, drive_inputs=np.zeros((1001, 2)))
    with pytest.raises(ValueError, match="drive_inputs"):
        _rms(keys, inputs=("force", "guideway", "guideway_rate"))  # default gives 2 columns
    with pytest.raises(ValueError, match="rate_inputs"):
        _rms(keys, rate_inputs=("force",))
    with pytest.raises(ValueError, match="weightings"):
        _rms(keys, weightings={"stroke": "Wk"})
