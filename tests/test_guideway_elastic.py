"""Tests for maglev_jax.guideway.elastic (issue 20, item 3; docs/PAPERS.md §3): the Transrapid
girder's first bending mode in 20–30 Hz, the simply supported closed form, the rigid limit
(63 / 100 Hz, the bearing damping, the bearing forces of RigidGirders), the modal statics against
the full finite-element solve, the shapes against beams.shape_at and finite differences, the
load mapping, gradients and bad input."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import study
from maglev_jax.guideway import beams as bm
from maglev_jax.guideway import elastic as el
from maglev_jax.guideway import girders as gi


@pytest.fixture(scope="module")
def g():
    return el.ElasticGirders.transrapid()


@pytest.fixture(scope="module")
def stiff():
    return el.ElasticGirders.transrapid(EI=1e13, n_modes=2)


def test_preset_first_bending_mode_in_the_papers_range(g):
    """§5.3: 20–30 Hz; the first mode is the bending mode (most of the mass, symmetric), the
    bearings are the rigid model's, the mass 35 t."""
    f = np.asarray(el.natural_frequencies_hz(g))
    assert 20.0 < f[0] < 30.0 and np.all(np.diff(f) > 0)
    np.testing.assert_allclose(f[0], 25.57, atol=0.02)
    r = gi.RigidGirders.transrapid()
    np.testing.assert_allclose(g.bearing_stiffness, r.bearing_stiffness, rtol=1e-14)
    np.testing.assert_allclose(g.bearing_damping, r.bearing_damping, rtol=1e-14)
    np.testing.assert_allclose(g.mass, 35e3, rtol=1e-14)
    emf = np.asarray(g.effective_mass_fraction)
    assert emf[0] > 0.7 and emf[1] < 1e-9  # symmetric bending first, antisymmetric second
    assert int(el.heave_mode(g)) == 0
    # the first mode is ζ_s = 2 % damped mostly by the concrete (its bending share ~87 %)
    zeta = np.diag(np.asarray(g.modal_damping)) / (2 * np.asarray(g.omega))
    assert 0.018 < zeta[0] < 0.025
    # the damping matrix is symmetric positive definite (bearings + bending)
    C = np.asarray(g.modal_damping)
    np.testing.assert_allclose(C, C.T, atol=1e-12 * np.abs(C).max())
    assert np.linalg.eigvalsh(C).min() > 0


def test_simply_supported_limit_matches_the_closed_form():
    """Very stiff bearings, short overhangs: (nπ/2a)²√(EI/μ), n = 1, 2, the simply supported span
    2a (the 0.2 m overhangs add under 1e-4 of the modal mass)."""
    L, EI, mu = 9.3, 6e9, 3763.0
    a = 0.5 * L - 0.2
    h = el.ElasticGirders(L, a, EI, mu, 1e12, 0.0, 0.0, n_modes=4, elements_per_segment=16)
    f = np.asarray(el.natural_frequencies_hz(h))
    ss = [(n * math.pi / (2 * a)) ** 2 * math.sqrt(EI / mu) / (2 * math.pi) for n in (1, 2)]
    # the two lowest are the SS bending modes (the rigid-body modes sit on 1e12 N/m springs)
    np.testing.assert_allclose(f[:2], ss, rtol=2e-3)


def test_stiff_girder_is_the_rigid_model(stiff):
    """EI → ∞ with two modes: 63.2 / 100.0 Hz, heave and pitch shapes 1/√m and (x−x_c)/√I, the
    bearing damping of RigidGirders (5 % in heave), no structural damping; bearing forces of a
    static load equal RigidGirders' (same sign convention: z up, compressive forces)."""
    r = el.rigid_equivalent(stiff)
    np.testing.assert_allclose(el.natural_frequencies_hz(stiff),
                               gi.rigid_natural_frequencies_hz(r), rtol=2e-3)  # fmt: skip
    s = np.linspace(0.0, 9.3, 7)
    psi, dpsi = (np.asarray(x) for x in el.shapes(stiff, s))
    m, I = float(r.mass), float(r.pitch_inertia)
    np.testing.assert_allclose(psi[:, 0], 1 / math.sqrt(m), rtol=5e-3)  # bending: (63/2125)² ≈ 1e-3
    sign = -np.sign(psi[0, 1])  # beams' convention: the rear end moves up first
    np.testing.assert_allclose(sign * psi[:, 1], (s - 4.65) / math.sqrt(I),
                               atol=5e-3 / math.sqrt(m))  # fmt: skip
    np.testing.assert_allclose(sign * dpsi[:, 1], 1 / math.sqrt(I), rtol=5e-3)
    C = np.asarray(stiff.modal_damping)
    d = float(r.bearing_damping)
    np.testing.assert_allclose(C[0, 0], 2 * d / m, rtol=5e-3)  # 2d/m: ζ = 5 % at 63 Hz
    np.testing.assert_allclose(C[0, 0] / (2 * float(stiff.omega[0])), 0.05, rtol=5e-3)
    np.testing.assert_allclose(C[1, 1], 2 * d * 4.25**2 / I, rtol=5e-3)
    # a static load F at x_F on girder 0: modal statics against the rigid closed form
    F, xF = 2.0e5, 6.1
    P, _ = el.modal_loads(stiff, jnp.array([[xF, 0.0, 0.0]]), jnp.array([[1.0, 0.0, 0.0]]),
                          jnp.zeros((1, 3)))  # fmt: skip
    q = -F * np.asarray(P)[0] / np.asarray(stiff.omega) ** 2  # (3, 2)
    fb = np.asarray(el.bearing_forces(stiff, q, np.zeros_like(q)))
    mg = m * float(r.gravity)
    M = F * (xF - 4.65)
    want = [mg / 2 + F / 2 - M / (2 * 4.25), mg / 2 + F / 2 + M / (2 * 4.25)]
    np.testing.assert_allclose(fb[0], want, rtol=2e-3)
    np.testing.assert_allclose(fb[1:], mg / 2, rtol=1e-12)


def test_modal_statics_converge_to_the_finite_element_solve(g):
    """A mid-span point load: the six modes' static deflection against K⁻¹F of the whole beam
    (within 1 % at mid-span and at the bearings: 0.6 % seen there) and the bearing reactions
    against the statics of a beam on two supports (ΣR = F: within 1 %)."""
    b = el.beam(g)
    K = np.asarray(bm.stiffness_matrix(b))
    F = 1.0e5
    n_nodes = np.asarray(g.node_x).size
    e = g.elements_per_segment
    mid = n_nodes // 2
    f = np.zeros(K.shape[0])
    f[2 * mid] = -F  # dof order per node: w, θ (no hinges, no constraints)
    u = np.linalg.solve(K, f)
    w_fe = u[0::2]
    h = g.replace(n_girders=1)
    P, _ = el.modal_loads(h, jnp.array([[4.65]]), jnp.ones((1, 1)), jnp.zeros((1, 1)))
    q = -F * np.asarray(P)[0] / np.asarray(h.omega) ** 2
    w_modal = np.asarray(el.deflection(h, q, np.asarray(h.node_x)))
    np.testing.assert_allclose(w_modal[mid], w_fe[mid], rtol=1e-2)
    np.testing.assert_allclose(w_modal[[e, 2 * e]], w_fe[[e, 2 * e]], rtol=1e-2)
    R = -float(g.bearing_stiffness) * np.asarray(el.bearing_deflections(h, q))
    np.testing.assert_allclose(R.sum(), F, rtol=1e-2)
    np.testing.assert_allclose(R[0, 0], R[0, 1], rtol=1e-5)  # symmetric (eigh round-off)
    # the mode-acceleration reactions: exact statics (F/2 each) for the static modal state, and
    # the modal ones once the modes' static share is taken out
    Q = -F * np.asarray(P)[0]
    mg2 = 0.5 * float(h.mass * h.gravity)
    ma = np.asarray(el.bearing_forces_mode_acceleration(h, q, 0 * q, Q, F * np.ones(1),
                                                        np.zeros(1)))  # fmt: skip
    np.testing.assert_allclose(ma - mg2, F / 2, rtol=1e-12)
    assert abs(R.sum() / F - 1.0) > 1e-3  # the truncated modes alone miss 0.6 %
    q2 = q + np.random.default_rng(1).normal(scale=1e-4, size=q.shape)
    ma2 = np.asarray(el.bearing_forces_mode_acceleration(h, q2, 0 * q, Q, F * np.ones(1),
                                                         np.zeros(1)))  # fmt: skip
    modal2 = np.asarray(el.bearing_forces(h, q2, 0 * q))
    np.testing.assert_allclose(ma2 - modal2, ma - np.asarray(el.bearing_forces(h, q, 0 * q)),
                               rtol=1e-9)  # fmt: skip


def test_shapes_match_beams_shape_at_and_finite_differences(g):
    s = np.array([0.05, 0.4, 1.7, 4.65, 7.77, 9.25])
    psi, dpsi = (np.asarray(x) for x in el.shapes(g, s))
    m = bm.modes(el.beam(g), g.n_modes)
    np.testing.assert_allclose(psi, np.asarray(bm.shape_at(m, s)), rtol=1e-10, atol=1e-14)
    h = 1e-6
    fd = (np.asarray(el.shapes(g, s + h)[0]) - np.asarray(el.shapes(g, s - h)[0])) / (2 * h)
    np.testing.assert_allclose(dpsi, fd, rtol=1e-6, atol=1e-9 * np.abs(dpsi).max())
    # mass normalisation: ∫μΨ² = 1 by trapezoidal quadrature on a fine grid
    x = np.linspace(0.0, 9.3, 20_001)
    p2 = np.asarray(el.shapes(g, x)[0])
    np.testing.assert_allclose(float(g.mass_per_length) * np.trapezoid(p2**2, x, axis=0), 1.0,
                               rtol=1e-6)  # fmt: skip


def test_load_parts_act_at_their_centroid_and_bearings_read_the_shapes(g):
    """P = φ Ψ(x + μ/φ − x_0g) per girder; a zero share gives nothing; w(x_b) = bearing shapes."""
    x = jnp.array([[3.0, 3.0, 3.0], [12.0, 12.0, 12.0]])
    phi = jnp.array([[0.6, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mu = jnp.array([[0.3, 0.0, 0.0], [0.0, -0.2, 0.0]])
    P, dP = (np.asarray(a) for a in el.modal_loads(g, x, phi, mu))
    psi, dpsi = (np.asarray(a) for a in el.shapes(g, jnp.array([3.5, 12.0 - 0.2 - 9.3])))
    np.testing.assert_allclose(P[0, 0], 0.6 * psi[0], rtol=1e-12)
    np.testing.assert_allclose(dP[1, 1], dpsi[1], rtol=1e-12)
    assert np.all(P[0, 1:] == 0) and np.all(P[1, [0, 2]] == 0)
    q = np.random.default_rng(0).normal(size=(3, g.n_modes))
    xb = np.asarray(g.bearing_positions())
    np.testing.assert_allclose(el.deflection(g, q, xb), el.bearing_deflections(g, q), rtol=1e-9)
    assert float(el.deflection(g, q, jnp.array(-1.0))) == 0.0
    e = el.energy(g, q, 0 * q)
    np.testing.assert_allclose(e, 0.5 * np.sum(np.asarray(g.omega) ** 2 * q**2, axis=1))


def test_gradient_of_the_bending_frequency_matches_central_differences():
    """d f₁/d EI through the constructor's eigenproblem (autodiff) against a central difference;
    the elasticity lies a little under ½ (f ∝ √EI for a beam on rigid supports)."""

    def f1(EI):
        return el.natural_frequencies_hz(el.ElasticGirders.transrapid(EI=EI))[0]

    EI0 = el.TRANSRAPID_EI
    grad = float(jax.grad(f1)(EI0))
    # a wide step: the eigenvalues carry ~1e-9 relative round-off (stiff bearings against a
    # soft beam), which swamps a small step; the O(h²) truncation at 1e-3 is ~0.2 %
    fd = float(study.central_difference(lambda x: float(f1(x)), EI0, rel_step=1e-3))
    np.testing.assert_allclose(grad, fd, rtol=5e-3)
    elasticity = grad * EI0 / float(f1(EI0))
    assert 0.35 < elasticity < 0.5


def test_bad_input_fails_clearly(g):
    with pytest.raises(ValueError, match="EI"):
        el.ElasticGirders.transrapid(EI=-1.0)
    with pytest.raises(ValueError, match="bearing_offset"):
        el.ElasticGirders.transrapid(bearing_offset=4.65)
    with pytest.raises(ValueError, match="structural_damping_ratio"):
        el.ElasticGirders.transrapid(structural_damping_ratio=-0.01)
    with pytest.raises(ValueError, match="n_modes"):
        el.ElasticGirders.transrapid(n_modes=0)
    with pytest.raises(ValueError, match="n_modes"):
        el.ElasticGirders.transrapid(n_modes=500)
    with pytest.raises(ValueError, match="bearing_stiffness"):
        g.replace(bearing_stiffness=0.0)
    with pytest.raises(TypeError, match="omega"):
        g.replace(omega=jnp.ones(6))
    h = g.replace(bearing_stiffness=0.5 * g.bearing_stiffness)
    assert float(h.omega[0]) < float(g.omega[0])  # rebuilt: softer bearings, lower modes


def test_two_point_load_parts_match_quadrature_of_the_magnet_line_loads():
    """The train's 23 magnets over one girder (three positions): the generalized forces of the
    load parts at x̄ ± φσ₀ (the vehicle model's mapping) against trapezoidal quadrature of each
    magnet's line load times the mode shapes: the symmetric modes 1 and 3 within 1 % (0.06 and
    0.5 % seen), all three within 0.2 % of the whole load's force at the mode's peak, where the
    resultants alone are 4–12 % off."""
    from maglev_jax.magnets import transrapid as mt
    from maglev_jax.models import transrapid_vertical as tv

    p = tv.Params.transrapid()
    h = el.ElasticGirders.transrapid(n_girders=1)
    geom = mt.MagnetGeometry.transrapid()
    sigma0 = float(tv._load_spread(p.tables))
    xi0 = np.linspace(-1.6, 1.6, 32_001)
    q0 = mt.line_load(geom, xi0)
    np.testing.assert_allclose(sigma0**2, np.trapezoid(q0 * xi0**2, xi0), rtol=1e-6)
    for x_c in (4.65, 5.35, 6.2):
        x_i = np.asarray(tv.magnet_positions(p, x_c))
        phi, mu = (np.asarray(a)[:, None] for a in mt.part_share(p.tables, x_i, 0.0, 9.3))
        x = jnp.asarray(x_i[:, None])
        two, _ = el.modal_loads(h, x, phi, mu, np.abs(phi) * sigma0)
        one, _ = el.modal_loads(h, x, phi, mu)
        two, one = np.asarray(two)[:, 0, :3].sum(0), np.asarray(one)[:, 0, :3].sum(0)
        exact = np.zeros(3)
        for i in range(23):
            a0, a1 = max(-x_i[i], -1.6), min(9.3 - x_i[i], 1.6)
            if a1 > a0:
                xi = np.linspace(a0, a1, 8001)
                psi = np.asarray(el.shapes(h, x_i[i] + xi)[0])[:, :3]
                exact += np.trapezoid(mt.line_load(geom, xi, x_i[i])[:, None] * psi, xi, axis=0)
        # errors against the whole load at each mode's largest deflection (the antisymmetric
        # 2nd mode's force nearly cancels with the train centred)
        scale = np.abs(phi).sum() * np.abs(np.asarray(h.node_w)[:, :3]).max(axis=0)
        err, err_one = np.abs(two - exact) / scale, np.abs(one - exact) / scale
        assert np.all(err < 2e-3), (x_c, err)
        assert np.all(np.abs(two[[0, 2]] / exact[[0, 2]] - 1.0) < 1e-2), (x_c, two / exact)
        assert err_one[0] > 0.02 and err_one[2] > 0.01  # the resultants alone: 10× worse
