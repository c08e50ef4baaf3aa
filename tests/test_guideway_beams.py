"""The finite-element beam builder (maglev_jax.guideway.beams; issue 20, item 1) against closed
forms: simply supported, clamped–clamped, free–free and two-span continuous Euler–Bernoulli beams,
a stiff beam on two springs, a hinge that splits a beam into two simply supported spans; mesh
convergence; participation of the simply supported beam's modes; gradients against central
differences; bad input."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.guideway import beams as bm

L, EI, MU = 20.0, 2.0e10, 2000.0
C = math.sqrt(EI / MU)


def omega(beta_l, length=L):
    """ω = (βℓ)²/ℓ² · √(EI/μ) (Euler–Bernoulli; βℓ the root of the frequency equation)."""
    return (beta_l / length) ** 2 * C


@pytest.mark.parametrize(
    "supports, roots",
    [
        (("pin", "pin"), [math.pi, 2 * math.pi, 3 * math.pi]),
        (("clamp", "clamp"), [4.730040744862704, 7.853204624095838]),  # cos βℓ cosh βℓ = 1
        (("free", "free"), [0.0, 0.0, 4.730040744862704, 7.853204624095838]),  # two rigid modes
        (("clamp", "free"), [1.875104068711961, 4.694091132974175]),  # cos βℓ cosh βℓ = −1
    ],
    ids=["simply supported", "clamped", "free-free", "cantilever"],
)
def test_single_span_frequencies_match_the_closed_forms(supports, roots):
    m = bm.modes(bm.Beam([L], EI, MU, supports, elements_per_segment=80), len(roots))
    want = np.array([omega(r) for r in roots])
    flexible = want > 0
    np.testing.assert_allclose(m.omega[flexible], want[flexible], rtol=1e-6)
    np.testing.assert_allclose(m.omega[~flexible], 0.0, atol=1e-4 * want[flexible][0])


def test_two_span_continuous_beam():
    """Two equal continuous spans on three pins: the antisymmetric mode is one simply supported
    span's (βℓ = π), the symmetric one the clamped–pinned span's (tan βℓ = tanh βℓ, 3.9266)."""
    m = bm.modes(bm.Beam([L, L], EI, MU, ("pin",) * 3, elements_per_segment=80), 2)
    np.testing.assert_allclose(m.omega, [omega(math.pi), omega(3.926602312047919)], rtol=1e-6)


def test_hinge_splits_the_beam_into_two_simply_supported_spans():
    b = bm.Beam([L, L / 2], EI, MU, ("pin",) * 3, joints=("hinge",), elements_per_segment=80)
    m = bm.modes(b, 3)
    want = sorted([omega(math.pi), omega(math.pi, L / 2), omega(2 * math.pi)])
    np.testing.assert_allclose(m.omega, want, rtol=1e-6)


def test_stiff_beam_on_two_springs_heaves_and_pitches_as_a_rigid_body():
    """√(2k/m) heave and √(6k/m) pitch (I = mℓ²/12, springs at the ends) for a beam much stiffer
    than its bearings (the Transrapid girder on its elastomer bearings)."""
    k = 1.0e6
    b = bm.Beam([L], EI * 1e4, MU, ("spring", "spring"), support_stiffness=[k, k],
                elements_per_segment=8)  # fmt: skip
    m = bm.modes(b, 2)
    mass = MU * L
    np.testing.assert_allclose(m.omega, np.sqrt([2 * k / mass, 6 * k / mass]), rtol=1e-5)


def test_rotational_springs_and_a_tip_mass_against_closed_forms():
    """Stiff rotational springs on pins clamp the beam (β₁ℓ = 4.7300); a cantilever with a tip
    mass M = μℓ: 1 + cos β cosh β + (M/μℓ) β (cos β sinh β − sin β cosh β) = 0 (Blevins,
    Formulas for Natural Frequency and Mode Shape, Table 8-1)."""
    from scipy.optimize import brentq

    ell, EI, mu = 3.0, 1e7, 100.0
    base = math.sqrt(EI / mu) / ell**2

    def pinned_with(k_rot):
        b = bm.Beam([ell], EI, mu, ("pin", "pin"), rotational_stiffness=[k_rot * EI / ell] * 2,
                    elements_per_segment=80)  # fmt: skip
        return float(bm.modes(b, 1).omega[0])

    # 1e7 EI/ℓ: clamped to 1e-6 (the spring's own compliance shifts it by ~1e-6)
    assert pinned_with(1e7) == pytest.approx(4.730040744862704**2 * base, rel=2e-6)
    assert math.pi**2 * base < pinned_with(1.0) < pinned_with(10.0) < 4.7300407**2 * base

    def eq(b):
        return 1 + math.cos(b) * math.cosh(b) + b * (math.cos(b) * math.sinh(b)
                                                      - math.sin(b) * math.cosh(b))  # fmt: skip

    beta = brentq(eq, 0.5, 1.5)
    tip = bm.Beam([ell], EI, mu, ("clamp", "free"), point_masses=[5.0, mu * ell],
                  elements_per_segment=80)  # fmt: skip
    m = bm.modes(tip, 1)
    assert float(m.omega[0]) == pytest.approx(beta**2 * base, rel=1e-6)
    assert float(m.total_mass) == pytest.approx(2 * mu * ell + 5.0)  # the clamped one counts


def test_modes_converge_with_mesh_refinement():
    """The Hermite element's eigenvalue error falls as h⁴: each halving of the element size cuts
    the clamped beam's first-mode error by about 16."""
    errors = []
    for e in (2, 4, 8, 16):
        m = bm.modes(bm.Beam([L], EI, MU, ("clamp", "clamp"), elements_per_segment=e), 2)
        errors.append(abs(float(m.omega[1]) / omega(7.853204624095838) - 1))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 10) and errors[-1] < 1e-4, errors


def test_shapes_participation_and_unit_amplitude_of_the_simply_supported_beam():
    """Shapes sin(nπx/ℓ) (scaled to unit amplitude), their modal mass μℓ/2, and the effective-mass
    fractions 8/(π²n²) for odd n and 0 for even n (Chopra §16.9)."""
    m = bm.modes(bm.Beam([L], EI, MU, ("pin", "pin"), elements_per_segment=160), 4)
    scale, modal_mass = bm.unit_amplitude(m)
    x = jnp.linspace(0.0, L, 57)
    psi = bm.shape_at(m, x) * scale
    n = np.arange(1, 5)
    np.testing.assert_allclose(psi, np.sin(np.outer(x, n) * math.pi / L), atol=1e-6)
    np.testing.assert_allclose(modal_mass, MU * L / 2, rtol=1e-6)
    want = np.where(n % 2 == 1, 8 / (math.pi**2 * n**2), 0.0)
    np.testing.assert_allclose(m.effective_mass_fraction, want, atol=1e-9)
    assert float(m.total_mass) == MU * L


def test_free_free_fractions_add_up_to_one_and_shapes_are_mass_normalised():
    b = bm.Beam([8.0, 12.0], [EI, 2 * EI], [MU, 1.5 * MU], ("free",) * 3, elements_per_segment=6)
    m = bm.modes(b)
    np.testing.assert_allclose(float(jnp.sum(m.effective_mass_fraction)), 1.0, rtol=1e-10)
    M = bm.mass_matrix(b)
    n_dof = M.shape[0]
    phi = np.zeros((n_dof, m.omega.size))
    phi[0::2] = m.w  # no hinge: dofs (w, θ) per node
    phi[1::2] = m.theta_left
    np.testing.assert_allclose(phi.T @ np.asarray(M) @ phi, np.eye(m.omega.size), atol=1e-9)


def test_gradients_match_central_differences():
    """ω of a non-uniform two-span beam on a spring bearing, differentiated in every segment's EI
    and mass per length and in the bearing stiffness."""

    def freqs(theta):
        b = bm.Beam(
            [15.0, 25.0],
            theta[0:2],
            theta[2:4],
            ("pin", "pin", "spring"),
            support_stiffness=jnp.stack([0.0, 0.0, theta[4]]),
            elements_per_segment=12,
        )
        return bm.modes(b, 3).omega  # fmt: skip

    theta = jnp.array([2e10, 3e10, 2000.0, 2600.0, 5e8])
    jac = jax.jacfwd(freqs)(theta)
    for i in range(theta.size):
        h = 1e-5 * float(theta[i])
        e = jnp.zeros(theta.size).at[i].set(h)
        fd = (freqs(theta + e) - freqs(theta - e)) / (2 * h)
        np.testing.assert_allclose(jac[:, i], fd, rtol=1e-5, atol=1e-12, err_msg=f"theta[{i}]")
    assert np.all(jac[:, :2] > 0) and np.all(jac[:, 2:4] < 0)  # stiffer up, heavier down
    # batched designs
    batch = jax.vmap(freqs)(jnp.stack([theta, theta * jnp.array([2, 2, 1, 1, 1])]))
    np.testing.assert_allclose(batch[0], freqs(theta), rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="segment_lengths"):
        bm.Beam([-1.0], EI, MU, ("pin", "pin"))
    with pytest.raises(ValueError, match="EI"):
        bm.Beam([L, L], [EI], MU, ("pin",) * 3)
    with pytest.raises(ValueError, match="supports must name 3"):
        bm.Beam([L, L], EI, MU, ("pin", "pin"))
    with pytest.raises(ValueError, match="supports entries"):
        bm.Beam([L], EI, MU, ("pin", "roller"))
    with pytest.raises(ValueError, match="joints entries"):
        bm.Beam([L, L], EI, MU, ("pin",) * 3, joints=("weld",))
    with pytest.raises(ValueError, match="support_stiffness"):
        bm.Beam([L], EI, MU, ("spring", "pin"))
    with pytest.raises(ValueError, match="support_stiffness"):
        bm.Beam([L], EI, MU, ("spring", "pin"), support_stiffness=[-1.0, 0.0])
    with pytest.raises(ValueError, match="elements_per_segment"):
        bm.Beam([L], EI, MU, ("pin", "pin"), elements_per_segment=0)
    with pytest.raises(ValueError, match="mass_per_length"):
        bm.Beam([L], EI, float("nan"), ("pin", "pin"))
    with pytest.raises(ValueError, match="n_modes"):
        bm.modes(bm.Beam([L], EI, MU, ("pin", "pin"), elements_per_segment=2), 10)
