"""EMS magnets on a flexible girder (models.ems_guideway): the reduced case against its
closed-form polynomial and Routh-Hurwitz, the time domain against the eigenvalues on both sides
of the boundary, the full model against the library's single-magnet loop on a rigid girder, and
gradients of the damping against finite differences."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from maglev_jax import drives, lti
from maglev_jax.control import ems
from maglev_jax.models import ems_guideway as eg

RP = eg.ReducedParams.korea_urban()


def reduced_sigma(f_hz):
    return float(
        np.max(
            np.linalg.eigvals(np.asarray(eg.reduced_state_matrix(RP.replace(girder_hz=f_hz)))).real
        )
    )


def hurwitz_minor(f_hz):
    """The Hurwitz minor that changes sign where a complex pair crosses (Delta_{n-1})."""
    minors, _ = lti.hurwitz(eg.reduced_polynomial(RP.replace(girder_hz=f_hz)))
    return float(minors[-2])


def test_reduced_polynomial_is_the_state_matrix_s():
    for f in (5.0, 9.0, 20.0):
        p = RP.replace(girder_hz=f)
        want = np.sort_complex(np.linalg.eigvals(np.asarray(eg.reduced_state_matrix(p))))
        coeffs = np.asarray(eg.reduced_polynomial(p))
        got = np.sort_complex(np.roots(coeffs))
        np.testing.assert_allclose(got, want, rtol=1e-8)
        np.testing.assert_allclose(
            coeffs / coeffs[0],
            np.asarray(lti.characteristic_polynomial(eg.reduced_state_matrix(p))),
            rtol=1e-6,  # Faddeev-LeVerrier's round-off on the constant term
        )


def test_eigenvalue_boundary_equals_routh_hurwitz_boundary():
    # light girder modes below the boundary are unstable (the loop pumps energy into them)
    assert reduced_sigma(6.0) > 0 > reduced_sigma(14.0)
    assert hurwitz_minor(6.0) < 0 < hurwitz_minor(14.0)
    f_eig = brentq(reduced_sigma, 6.0, 14.0, xtol=1e-12, rtol=1e-14)
    f_rh = brentq(hurwitz_minor, 6.0, 14.0, xtol=1e-12, rtol=1e-14)
    assert abs(f_eig - f_rh) / f_rh < 1e-6, (f_eig, f_rh)
    assert 8.0 < f_rh < 12.0


@pytest.mark.parametrize("f_hz", [7.0, 12.0], ids=["unstable", "stable"])
def test_time_domain_follows_the_eigenvalues_on_both_sides(f_hz):
    p = RP.replace(girder_hz=f_hz)
    A = eg.reduced_state_matrix(p)
    lam = np.linalg.eigvals(np.asarray(A))
    sigma = lam.real.max()
    sys = lti.StateSpace(A, jnp.zeros((6, 1)), jnp.eye(6), jnp.zeros((6, 1)))
    dt, n = 1e-3, 8001
    x0 = jnp.zeros(6).at[2].set(1e-4)  # the girder displaced 0.1 mm
    y = np.asarray(lti.lsim(sys, jnp.zeros((n, 1)), dt, x0))
    q = y[:, 2]
    # growth rate of the girder's envelope over the last 4 s (peaks of |q| per 0.25 s window)
    t = np.arange(n) * dt
    win = 250
    peaks = np.array([np.abs(q[i : i + win]).max() for i in range(4000, n - win, win)])
    tp = np.array([t[i + win // 2] for i in range(4000, n - win, win)])
    rate = np.polyfit(tp, np.log(peaks), 1)[0]
    assert np.sign(rate) == np.sign(sigma)
    assert abs(rate - sigma) < 0.05 * abs(sigma) + 0.02, (rate, sigma)


def test_full_model_equilibrium_is_a_rest_point():
    p = eg.Params.korea_urban(
        girder=eg.Girder.simply_supported(25.0, 2e10, 3000.0, [6.0, 12.0, 19.0])
    )
    y0 = eg.equilibrium(p)
    dy = np.asarray(eg.vector_field(0.0, y0, drives.Args(p, drives.Standing(), None)))
    assert np.max(np.abs(dy)) < 1e-9
    out = eg.outputs(0.0, y0, p)
    np.testing.assert_allclose(out["gap"], p.magnet.z0, rtol=1e-12)
    np.testing.assert_allclose(out["force"], p.mass * 9.80665, rtol=1e-12)
    assert float(out["rail"].min()) < 0  # the girder sags under the vehicle


def test_rigid_girder_limit_is_the_single_magnet_loop():
    # a very stiff, heavy girder and a tiny delay: the library's own single-magnet loop
    p = eg.Params.korea_urban(girder=eg.Girder.single_mode(2e3, 1e10, 0.5), sensor_delay=1e-7)
    lam = np.sort_complex(np.asarray(eg.poles(p)))
    _, cl = ems.single_magnet_loop(p.magnet, p.ctrl, p.mass)
    want = np.sort_complex(np.linalg.eigvals(np.asarray(cl.A)))
    slow = lam[np.abs(lam) < 1e4]  # drop the delay's (2e7 1/s) and the girder's (1.3e4) poles
    assert slow.size == want.size
    np.testing.assert_allclose(np.sort_complex(slow), want, rtol=2e-4, atol=1e-3)


def test_gradient_of_the_smallest_damping_matches_finite_differences():
    base = eg.Params.korea_urban(girder=eg.Girder.single_mode(50.0, 300.0), sensor_delay=1e-3)

    @jax.jit
    def zeta_min(k_zp):
        p = base.replace(ctrl=base.ctrl.replace(K_zp=k_zp))
        return jnp.min(eg.damping_ratios(eg.poles(p)))

    k0 = 40.0
    g = jax.jit(jax.jacfwd(zeta_min))(k0)
    h = 1e-4 * k0
    fd = (zeta_min(k0 + h) - zeta_min(k0 - h)) / (2 * h)
    assert abs(g - fd) < 1e-5 * max(1.0, abs(fd)) + 1e-7, (g, fd)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="sensor_delay"):
        eg.Params.korea_urban(sensor_delay=0.0)
    with pytest.raises(ValueError, match="shapes must be"):
        eg.Girder(frequency_hz=[10.0, 20.0], mass=[1.0, 1.0], damping=[0.0, 0.0], shapes=[[1.0]])
    with pytest.raises(ValueError, match="frequency_hz"):
        eg.Girder.single_mode(-1.0, 100.0)


def test_boundary_gradient_by_the_implicit_function_theorem_matches_finite_differences():
    # f*(M): sigma(f*, M) = 0, so d f*/dM = -(d sigma/dM)/(d sigma/df), autodiff of eigvals
    def sigma(f, m):
        A = eg.reduced_state_matrix(RP.replace(girder_hz=f, girder_mass=m))
        return jnp.max(jnp.real(jnp.linalg.eigvals(A)))

    def root(m):
        return brentq(lambda f: float(sigma(f, m)), 6.0, 14.0, xtol=1e-13, rtol=1e-15)

    m0 = float(RP.girder_mass)
    f0 = root(m0)
    ds_df, ds_dm = jax.jacfwd(sigma, argnums=(0, 1))(f0, m0)
    slope = -float(ds_dm) / float(ds_df)
    h = 1e-3 * m0
    fd = (root(m0 + h) - root(m0 - h)) / (2 * h)
    assert abs(slope / fd - 1) < 1e-4, (slope, fd)


def test_frozen_vehicle_on_spans_equals_the_single_span_girder():
    spans = eg.Spans.from_first_mode(30.0, 2500.0, 12.0, offsets=[0.0], n_spans=2)
    p = eg.Params.korea_urban(girder=spans)
    x = 17.0  # on the second span, 5 m in
    frozen = drives.ConstantSpeed(0.0, start=x)
    single = eg.Params.korea_urban(
        girder=eg.Girder.simply_supported(12.0, spans.EI, spans.mass_per_length, [x - 12.0], 1)
    )
    y_s, y_1 = eg.equilibrium(p, frozen), eg.equilibrium(single)
    A_s = lti.linearize(eg.vector_field, y_s, drives.Args(p, frozen, None)).A
    lam_s = np.sort_complex(np.linalg.eigvals(np.asarray(A_s)))
    lam_1 = np.sort_complex(np.asarray(eg.poles(single)))
    # span 1's mode is unloaded: one extra pair, the bare girder's; the rest coincide
    om = 2 * np.pi * 30.0
    bare = np.array([-0.02 * om + 1j * om * np.sqrt(1 - 0.02**2)])
    rest = [
        z
        for z in lam_s
        if not np.isclose(z, bare, rtol=1e-9).any()
        and not np.isclose(z, np.conj(bare), rtol=1e-9).any()
    ]
    np.testing.assert_allclose(np.sort_complex(np.array(rest)), lam_1, rtol=1e-8, atol=1e-8)
    assert float(y_s[len(eg.MAGNET_STATES) + 1]) == pytest.approx(float(y_1[len(eg.MAGNET_STATES)]))


def test_slow_crossing_follows_the_quasi_static_moving_load():
    # a levitated magnet crossing a stiff span slowly: its span's first mode follows the
    # quasi-static moving-load deflection -P sin(pi x/L)/(M w^2) (Fryba 1972, v -> 0)
    spans = eg.Spans.from_first_mode(40.0, 5000.0, 10.0, offsets=[0.0], n_spans=2)
    p = eg.Params.korea_urban(girder=spans)
    drive = drives.ConstantSpeed(2.0, start=2.0)
    tr = eg.run(p, drive, t1=3.0, n_save=61, rtol=1e-8, atol=1e-12)
    t = np.asarray(tr.ts)
    x = 2.0 + 2.0 * t
    q1 = np.asarray(tr.outputs["modal"])[:, 0]
    weight = float(p.mass) * 9.80665
    k1 = 5000.0 * (2 * np.pi * 40.0) ** 2
    want = -weight * np.sin(np.pi * x / 10.0) / k1 * (x < 10.0)
    assert np.max(np.abs(q1 - want)) < 0.02 * np.max(np.abs(want))
    gap = np.asarray(tr.outputs["gap"])[:, 0]
    assert np.max(np.abs(gap - p.magnet.z0)) < 2e-4  # levitation held across the joint
