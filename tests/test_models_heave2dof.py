"""GA two-dof heave model against an independent closed form, python-control and lsim."""

import control
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives, guideway, lti
from maglev_jax.models import heave2dof
from maglev_jax.simulate import simulate

OMEGA = 2 * np.pi * np.geomspace(0.05, 100.0, 301)


def closed_form_T(p, omega):
    """Car-body displacement / guideway displacement from the 2x2 dynamic-stiffness matrix.

    Written from the equations of motion, independently of the state-space assembly:
    [k1+k2 - m1 w^2 + jw(c1+c2),  -(k2 + jw c2)] [Z1]   [(k1 + jw c1) R]
    [-(k2 + jw c2),     k2 - m2 w^2 + jw c2   ] [Z2] = [      0       ]
    so by Cramer's rule Z2/R = (k2 + jw c2)(k1 + jw c1) / det.
    """
    m1, m2, k1, c1, k2, c2 = (float(getattr(p, f)) for f in ("m1", "m2", "k1", "c1", "k2", "c2"))
    jw = 1j * omega
    s2 = k2 + jw * c2
    z11 = k1 + k2 - m1 * omega**2 + jw * (c1 + c2)
    z22 = k2 - m2 * omega**2 + jw * c2
    det = z11 * z22 - s2**2
    return s2 * (k1 + jw * c1) / det, z22 * (k1 + jw * c1) / det  # (Z2/R, Z1/R)


@pytest.mark.parametrize("load", ["half", "full", "empty"])
def test_freqresp_equals_closed_form(load):
    p = heave2dof.Params.ga_urban_maglev(load)
    H = heave2dof.freqresp_guideway(p, OMEGA)
    T, Z1 = closed_form_T(p, OMEGA)
    out = heave2dof.OUTPUTS
    np.testing.assert_allclose(H[out.index("carbody_disp"), 0], T, rtol=1e-10)
    np.testing.assert_allclose(H[out.index("carbody_acc"), 0], -(OMEGA**2) * T, rtol=1e-10)
    np.testing.assert_allclose(H[out.index("gap"), 0], Z1 - 1.0, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(H[out.index("stroke"), 0], T - Z1, rtol=1e-10, atol=1e-14)


def test_freqresp_with_primary_damping_equals_closed_form():
    p = eqx.tree_at(lambda q: q.c1, heave2dof.Params.ga_urban_maglev(), 3.0e4)
    H = heave2dof.freqresp_guideway(p, OMEGA, outputs=("carbody_disp",))
    T, _ = closed_form_T(p, OMEGA)
    np.testing.assert_allclose(H[0, 0], T, rtol=1e-10)


def test_matches_python_control_of_same_matrices():
    p = heave2dof.Params.ga_urban_maglev()
    sys = heave2dof.state_space(p)
    ref = control.frequency_response(lti.to_control(sys), OMEGA).complex
    np.testing.assert_allclose(lti.freqresp(sys, OMEGA), ref, rtol=1e-10, atol=1e-16)


@pytest.mark.parametrize("k1", ["force_law", "eq8"])
def test_dc_gain_and_peaks(k1):
    p = heave2dof.Params.ga_urban_maglev(k1=k1)
    H = heave2dof.freqresp_guideway(p, np.array([1e-6]), outputs=("carbody_disp", "gap"))
    np.testing.assert_allclose(abs(H[0, 0, 0]), 1.0, rtol=1e-9)
    np.testing.assert_allclose(abs(H[1, 0, 0]), 0.0, atol=1e-9)
    # undamped modal frequencies of the 2x2 (M, K) pair, independently by numpy, against the
    # poles of the model's state space with its dampings removed
    K = np.array([[p.k1 + p.k2, -p.k2], [-p.k2, p.k2]], dtype=float)
    M = np.diag([float(p.m1), float(p.m2)])
    f_modes = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
    undamped = p.replace(c1=0.0, c2=0.0)
    lam = np.asarray(lti.poles(heave2dof.state_space(undamped)))
    np.testing.assert_allclose(np.sort(lam.imag[lam.imag > 0]) / (2 * np.pi), f_modes, rtol=1e-9)
    # the secondary is the paper's "~1 Hz" on the half-full sprung mass (GA §3.3-3.4); the
    # primary is the paper's "~11 Hz" only with eq. 8's printed k1 (the force law gives ~8 Hz)
    assert 0.9 < f_modes[0] < 1.1
    assert (10.5 < f_modes[1] < 12.5) if k1 == "eq8" else (7.0 < f_modes[1] < 9.5)


def test_lsim_sinusoid_reaches_freqresp_steady_state():
    p = heave2dof.Params.ga_urban_maglev()
    sys = heave2dof.state_space(p)
    f0, dt, t_end = 1.5, 5e-5, 30.0  # foh input error ~ (w0 dt)^2/12 ~ 2e-8
    w0 = 2 * np.pi * f0
    t = np.arange(int(round(t_end / dt))) * dt
    u = np.stack([1e-3 * np.sin(w0 * t), 1e-3 * w0 * np.cos(w0 * t)], axis=1)
    y = np.asarray(lti.lsim(sys, u, dt))
    H = heave2dof.freqresp_guideway(p, np.array([w0]))[:, 0, 0]
    tail = t > t_end - 4.0  # whole periods of 1.5 Hz
    X = np.stack([np.sin(w0 * t[tail]), np.cos(w0 * t[tail])], axis=1)
    for i, name in enumerate(heave2dof.OUTPUTS):
        coef, *_ = np.linalg.lstsq(X, y[tail, i], rcond=None)
        # y = Im(H e^{jwt}) * 1e-3 = 1e-3 (Re H sin + Im H cos)
        measured = (coef[0] + 1j * coef[1]) / 1e-3
        np.testing.assert_allclose(abs(measured), abs(H[i]), rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(np.angle(measured), np.angle(H[i]), atol=1e-6, err_msg=name)


def test_lsim_with_primary_damping_uses_rate_input():
    p = eqx.tree_at(lambda q: q.c1, heave2dof.Params.ga_urban_maglev(), 5.0e4)
    sys = heave2dof.state_space(p).select(outputs=("carbody_disp",))
    f0, dt = 8.0, 1e-4
    w0 = 2 * np.pi * f0
    t = np.arange(int(12.0 / dt)) * dt
    u = np.stack([np.sin(w0 * t), w0 * np.cos(w0 * t)], axis=1)
    y = np.asarray(lti.lsim(sys, u, dt))[:, 0]
    tail = t > 10.0
    X = np.stack([np.sin(w0 * t[tail]), np.cos(w0 * t[tail])], axis=1)
    coef, *_ = np.linalg.lstsq(X, y[tail], rcond=None)
    T, _ = closed_form_T(p, np.array([w0]))
    np.testing.assert_allclose(coef[0] + 1j * coef[1], T[0], rtol=2e-5)


@pytest.mark.parametrize(
    "field,value",
    [
        ("m1", 0.0),
        ("m2", -1.0),
        ("k1", 0.0),
        ("k2", -5.0),
        ("c2", -1.0),
        ("c1", -0.1),
        ("k2", float("nan")),
    ],
)
def test_bad_params_name_the_field(field, value):
    kw = {
        f: float(getattr(heave2dof.Params.ga_urban_maglev(), f))
        for f in ("m1", "m2", "k1", "c1", "k2", "c2")
    }
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        heave2dof.Params(**kw)


def test_unknown_load_case():
    with pytest.raises(ValueError, match="load"):
        heave2dof.Params.ga_urban_maglev("overloaded")


def test_params_constructible_from_traced_values():
    base = heave2dof.Params.ga_urban_maglev()

    @jax.jit
    def acc_at_5hz(k2, c2):
        p = heave2dof.Params(m1=base.m1, m2=base.m2, k1=base.k1, c1=base.c1, k2=k2, c2=c2)
        H = heave2dof.freqresp_guideway(p, jnp.array([2 * jnp.pi * 5.0]), outputs="carbody_acc")
        return jnp.abs(H[0, 0, 0])

    k2s = jnp.linspace(2e5, 5e5, 4)
    vm = jax.vmap(acc_at_5hz, in_axes=(0, None))(k2s, 2.8e4)
    loop = [acc_at_5hz(k, 2.8e4) for k in k2s]
    np.testing.assert_allclose(vm, loop, rtol=1e-12)
    assert np.all(np.isfinite(jax.grad(acc_at_5hz, argnums=(0, 1))(3.3e5, 2.8e4)))


def test_run_over_a_profile_matches_the_traverse_and_lsim():
    """``run`` with a Profile looked up at the drive's position gives the trajectory of a
    ``Traverse`` callable (the same road, another lookup path) and, the model being linear, of
    ``lti.lsim`` on the sampled profile; ``t1=None`` runs to the profile's end."""
    p = heave2dof.Params.ga_urban_maglev()
    prof = guideway.profiles.random_walk_modules(jax.random.key(3), 40.0, 0.05, 3e-3, 15.0)
    drive = drives.ConstantSpeed(20.0, start=2.0)
    ts = jnp.linspace(0.0, 1.0, 1001)
    tr = heave2dof.run(p, drive, prof, t1=1.0, saveat=ts)
    road = guideway.profiles.Traverse(prof, 20.0, x_start=2.0)
    ref = simulate(heave2dof.vector_field, heave2dof.initial_state(p, None, road), 1.0,
                   args=(p, None, road), saveat=ts, outputs=heave2dof.outputs, rtol=1e-8,
                   atol=1e-11)  # fmt: skip
    np.testing.assert_allclose(tr.ys, ref.ys, rtol=0, atol=1e-12)
    r, rdot = prof.sample(20.0, 1e-3, 1001, x_start=2.0)
    sys = heave2dof.state_space(p).select(outputs="carbody_acc")
    acc = lti.lsim(sys, jnp.stack([r, rdot], 1), 1e-3, jnp.stack([r[0], r[0], rdot[0], rdot[0]]))
    scale = float(np.max(np.abs(np.asarray(acc[:, 0]))))
    np.testing.assert_allclose(tr.outputs["carbody_acc"][200:], acc[200:, 0], atol=0.02 * scale)
    full = heave2dof.run(p, drive, prof, n_save=3)
    assert float(full.ts[-1]) == pytest.approx((float(prof.x0) + float(prof.length) - 2.0) / 20.0)


def test_args_of_the_wrong_kind_are_type_errors():
    p = heave2dof.Params.ga_urban_maglev()
    prof = guideway.profiles.random_walk_modules(jax.random.key(3), 40.0, 0.05, 3e-3, 15.0)
    with pytest.raises(TypeError, match="args.drive"):
        heave2dof.vector_field(0.0, jnp.zeros(4), (p, None, prof))  # a Profile needs a drive
    with pytest.raises(TypeError, match="args.excitation"):
        heave2dof.vector_field(0.0, jnp.zeros(4), (p, drives.Standing(), 3.0))
    with pytest.raises(TypeError, match="args must be"):
        heave2dof.vector_field(0.0, jnp.zeros(4), (p, prof))
    with pytest.raises(ValueError, match="t1"):
        heave2dof.run(p, drives.Standing(), None)
