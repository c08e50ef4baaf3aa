"""Tests for maglev_jax.magnets.transrapid: the Transrapid magnet's force/torque tables
(docs/PAPERS.md §3; Hägele & Dignath 2008 §2.2.4, §4.3, Fig. 8) against direct quadrature of the
line
load, their telescoping shares, continuity, gradients and input checks."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.magnets import transrapid as mt


@pytest.fixture(scope="module")
def geom():
    return mt.MagnetGeometry.transrapid()


@pytest.fixture(scope="module")
def tables(geom):
    return mt.build_tables(geom)


def quadrature_share(geom, x_m, x_cut, n=100_001):
    """Independent reference: trapezoid of q(ξ; x_m) and ξ·q over ξ > x_cut − x_m, on a grid that
    starts exactly at the cut (the line load without the tables)."""
    h = 0.5 * float(geom.length) + 0.1
    lo = max(x_cut - x_m, -h)
    if lo >= h:
        return 0.0, 0.0
    xi = np.linspace(lo, h, n)
    q = mt.line_load(geom, xi, x_m)
    w = np.diff(xi)
    A = np.sum(0.5 * (q[1:] + q[:-1]) * w)
    B = np.sum(0.5 * ((q * xi)[1:] + (q * xi)[:-1]) * w)
    return A, B


def test_geometry_preset(geom):
    """docs/PAPERS.md §3: 12 poles on about 0.258 m, 36 slots per 3.1 m magnet."""
    np.testing.assert_allclose(geom.pole_pitch, 3.1 / 12, rtol=1e-12)
    assert abs(float(geom.pole_pitch) - 0.258) < 1e-3
    np.testing.assert_allclose(geom.slot_pitch, 3.1 / 36, rtol=1e-12)
    assert geom.n_poles == 12 and geom.n_slots == 36


def test_line_load_normalised_and_half_end_poles(geom):
    xi = np.linspace(-1.7, 1.7, 340_001)
    q = mt.line_load(geom, xi)
    np.testing.assert_allclose(np.trapezoid(q, xi), 1.0, rtol=1e-9)
    assert np.all(q >= 0) and q[np.abs(xi) > 1.55 + 1e-9].max() == 0.0
    # an end pole carries about half a main pole (width 85 vs 165 mm)
    pitch = float(geom.pole_pitch)
    end = np.trapezoid(np.where(xi < -5 * pitch, q, 0.0), xi)
    main = np.trapezoid(np.where((xi > -5 * pitch) & (xi < -4 * pitch), q, 0.0), xi)
    np.testing.assert_allclose(end / main, 85 / 165, rtol=1e-6)


def test_tables_match_direct_quadrature(geom, tables):
    rng = np.random.default_rng(3)
    for _ in range(25):
        x_m = rng.uniform(-5.0, 5.0)
        x_cut = x_m + rng.uniform(-1.8, 1.8)
        A_ref, B_ref = quadrature_share(geom, x_m, x_cut)
        A, B = mt.joint_share(tables, x_m, x_cut)
        assert abs(float(A) - A_ref) < 1e-6
        assert abs(float(B) - B_ref) < 1e-6  # [m]


def test_total_factor_is_the_whole_line_load(geom, tables):
    for x_m in (0.0, 0.0123, 0.05, 1.234, 9.3):
        A_ref, _ = quadrature_share(geom, x_m, x_m - 2.0)
        np.testing.assert_allclose(mt.total_factor(tables, x_m), A_ref, atol=1e-9)
    # the slot ripple repeats with the slot pitch, and is small (detuned faces)
    x = np.linspace(0.0, 1.0, 101)
    T = np.asarray(mt.total_factor(tables, x))
    np.testing.assert_allclose(mt.total_factor(tables, x + float(geom.slot_pitch)), T, atol=1e-12)
    assert 1e-3 < np.max(np.abs(T - 1.0)) < 1e-2


def test_shares_of_all_parts_add_up_to_the_total(tables):
    """Telescoping: the parts between any cuts carry the whole magnet (continuous transfer)."""
    rng = np.random.default_rng(7)
    x_m = rng.uniform(0.0, 30.0, size=200)
    cuts = np.sort(rng.uniform(-1.0, 1.0, size=(200, 3)), axis=1) + x_m[:, None]
    A, B = mt.joint_share(tables, x_m[:, None], cuts)
    T = mt.total_factor(tables, x_m)
    behind = T - A[:, 0]
    parts = behind + (A[:, 0] - A[:, 1]) + (A[:, 1] - A[:, 2]) + A[:, 2]
    np.testing.assert_allclose(parts, T, rtol=1e-13)
    # far behind / far ahead of a cut
    A0, B0 = mt.joint_share(tables, 10.0, 10.0 + 1.7)
    A1, _ = mt.joint_share(tables, 10.0, 10.0 - 1.7)
    assert float(A0) == 0.0 and float(B0) == 0.0
    np.testing.assert_allclose(A1, mt.total_factor(tables, 10.0), rtol=1e-14)


def test_run_on_ramp_is_a_continuous_staircase_of_poles(geom, tables):
    """Fig. 8: the force on a girder rises from 0 to 1 over one magnet length in 12 pole steps;
    continuous (no jump anywhere, also at the tables' ends) and C¹."""
    s = np.linspace(-1.7, 1.7, 34_001)  # 0.1 mm steps
    A, _ = mt.joint_share(tables, s, 0.0)
    A = np.asarray(A)
    dA = np.diff(A)
    # no jumps: every 0.1 mm step is bounded by the largest slope (autodiff) times the step
    slope = jax.vmap(jax.grad(lambda x: mt.joint_share(tables, x, 0.0)[0]))(jnp.asarray(s))
    slope = np.asarray(slope)
    assert np.all(np.abs(dA) <= np.abs(slope).max() * 1e-4 * 1.01)
    # the slope is (about) the line load at the cut: 12 pole bumps
    q_max = float(mt.line_load(geom, np.linspace(-1.6, 1.6, 320_001)).max())
    ramp = slope > 0.5 * q_max
    assert np.count_nonzero(np.diff(ramp.astype(int)) == 1) == 12
    assert A[0] == 0.0 and abs(A[-1] - float(mt.total_factor(tables, 1.7))) < 1e-12


def test_lookup_gradients_match_finite_differences(tables):
    def f(x):
        A, B = mt.joint_share(tables, x[0], x[1])
        phi, torque = mt.girder_factors(tables, x[0], x[1] - 9.3, 9.3)
        return jnp.stack([A, B, phi, torque])

    # off the 1 mm table nodes (the interpolant's second derivative jumps there)
    for x0 in ([0.31037, 0.0], [5.12345, 4.9], [9.0, 9.30071], [14.2, 15.01003]):
        x0 = jnp.asarray(x0)
        J = jax.jacfwd(f)(x0)
        h = 1e-6
        for i in range(2):
            e = jnp.zeros(2).at[i].set(h)
            fd = (f(x0 + e) - f(x0 - e)) / (2 * h)
            np.testing.assert_allclose(J[:, i], fd, rtol=1e-5, atol=1e-7)


def test_girder_factors_fig8(tables):
    """One magnet over a 9.3 m girder: force factor 0 → ~1 → 0, torque factor ≈ its lever
    (x − x_c)/(ℓ/2), with the slot ripple on top."""
    x = np.linspace(-2.0, 11.3, 2661)
    phi, torque = (np.asarray(a) for a in mt.girder_factors(tables, x, 0.0, 9.3))
    inside = (x > 1.7) & (x < 7.6)
    assert np.all(np.abs(phi[inside] - 1.0) < 5e-3)
    np.testing.assert_allclose(torque[inside], (x[inside] - 4.65) / 4.65, atol=1e-2)
    assert np.all(phi[(x < -1.6) | (x > 10.9)] == 0.0)
    assert np.all((phi >= -1e-12) & (phi <= 1.01))


def test_bad_geometry_fails_clearly():
    with pytest.raises(ValueError, match="main_pole_width"):
        mt.MagnetGeometry.transrapid(main_pole_width=0.25)  # wider than the 258 mm pitch
    with pytest.raises(ValueError, match="slot_modulation"):
        mt.MagnetGeometry.transrapid(slot_modulation=1.5)
    with pytest.raises(ValueError, match="length"):
        mt.MagnetGeometry.transrapid(length=-3.1)
    with pytest.raises(ValueError, match="edge_width"):
        mt.MagnetGeometry.transrapid(edge_width=0.09)
    with pytest.raises(ValueError, match="table_dx"):
        mt.build_tables(table_dx=0.0)


def test_vmap_matches_loop(tables):
    xs = jnp.linspace(-2.0, 2.0, 7)
    batched = jax.vmap(lambda x: mt.joint_share(tables, x, 0.3)[0])(xs)
    loop = [float(mt.joint_share(tables, float(x), 0.3)[0]) for x in xs]
    np.testing.assert_allclose(batched, loop, rtol=1e-14)
    assert math.isfinite(float(batched.sum()))
