"""Tests for maglev_jax.guideway.girders: the modal model of the Korean segmented switch
(docs/PAPERS.md §5, eqs. 17–21, Tables 5–6)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.constants import STANDARD_GRAVITY
from maglev_jax.guideway import girders as gi

# Table 5 frequencies [Hz] in eq. 21's order (the long span's 2nd lateral mode excluded)
TABLE5_HZ = np.array([81.1, 98.0, 12.9, 72.9, 48.7, 58.2, 10.1])
# Table 6 (two significant figures), same order
TABLE6_MASS = np.array([5.4e3, 3.9e3, 2.0e4, 2.2e3, 4.2e3, 3.8e3, 2.0e4, 2.2e3])
LONG_START, LONG_SPAN = 8.4, 17.5
LONG_MID = LONG_START + LONG_SPAN / 2


@pytest.fixture(scope="module")
def switch():
    return gi.ModalGirders.korea_switch()


def rk4_free_vibration(g, q0, dt, n_steps):
    """Classical RK4 of the unforced modal equations with lax.scan; returns q at every step."""
    zero = jnp.zeros_like(q0)

    def f(state):
        q, v = state
        return v, gi.modal_vector_field(g, q, v, zero)

    def step(state, _):
        k1 = f(state)
        k2 = f(tuple(s + 0.5 * dt * k for s, k in zip(state, k1, strict=True)))
        k3 = f(tuple(s + 0.5 * dt * k for s, k in zip(state, k2, strict=True)))
        k4 = f(tuple(s + dt * k for s, k in zip(state, k3, strict=True)))
        new = tuple(
            s + dt / 6 * (a + 2 * b + 2 * c + d)
            for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
        )
        return new, new[0]

    _, qs = jax.lax.scan(step, (q0, zero), None, length=n_steps)
    return np.concatenate([np.asarray(q0)[None], np.asarray(qs)])


# Modal data ---------------------------------------------------------------------------------------


def test_frequencies_match_table5(switch):
    f = np.asarray(gi.natural_frequencies_hz(switch))
    np.testing.assert_allclose(f[:7], TABLE5_HZ, rtol=0.01)
    # the long span's 2nd lateral mode: Table 6 as printed gives 122.8 Hz; the corrected
    # reading 38.8 Hz, near Table 5's 39.4 Hz
    np.testing.assert_allclose(f[7], math.sqrt(1.3e9 / 2184.8) / (2 * math.pi), rtol=1e-12)
    assert 122.0 < f[7] < 123.5
    corrected = gi.ModalGirders.korea_switch(long_lateral_2nd="corrected")
    np.testing.assert_allclose(gi.natural_frequencies_hz(corrected)[7], 39.4, rtol=0.02)
    np.testing.assert_allclose(gi.natural_frequencies_hz(corrected)[:7], f[:7], rtol=0)


def test_preset_is_consistent_with_table6(switch):
    # Table 5's masses round to Table 6's; all modes but the printed 2nd lateral damp at 2 %
    np.testing.assert_allclose(switch.modal_mass, TABLE6_MASS, rtol=0.03)
    zeta = np.asarray(gi.damping_ratios(switch))
    np.testing.assert_allclose(zeta[:7], 0.02, rtol=0.02)
    np.testing.assert_allclose(zeta[7], 2.2e5 / (2 * math.sqrt(1.3e9 * 2184.8)), rtol=1e-12)
    corrected = gi.ModalGirders.korea_switch(long_lateral_2nd="corrected")
    np.testing.assert_allclose(gi.damping_ratios(corrected)[7], 0.02, rtol=0.05)
    assert switch.names[2] == "seg2_vertical_1" and switch.names[7] == "seg2_lateral_2"
    assert switch.n_modes == 8 and switch.n_segments == 3
    np.testing.assert_allclose(switch.segment_starts(), [0.0, 4.2, 8.4], atol=1e-14)


def test_free_vibration_frequency_and_decay(switch):
    # every mode released from q = 1 mm at once (the modes are uncoupled)
    q0 = jnp.full((8,), 1e-3)
    dt, n_steps = 2e-5, 25_000  # 0.5 s: 5 periods of the slowest mode, 61 of the fastest
    qs = rk4_free_vibration(switch, q0, dt, n_steps)
    t = dt * np.arange(n_steps + 1)
    f_n = np.asarray(gi.natural_frequencies_hz(switch))
    zeta = np.asarray(gi.damping_ratios(switch))
    w_n = 2 * np.pi * f_n
    w_d = w_n * np.sqrt(1 - zeta**2)
    # closed form of the damped oscillator released from rest
    exact = (
        1e-3
        * np.exp(-zeta * w_n * t[:, None])
        * (np.cos(w_d * t[:, None]) + zeta / np.sqrt(1 - zeta**2) * np.sin(w_d * t[:, None]))
    )
    np.testing.assert_allclose(qs, exact, rtol=0, atol=1e-9)
    for j in range(8):
        q = qs[:, j]
        # upward zero crossings -> damped period
        i = np.nonzero((q[:-1] < 0) & (q[1:] >= 0))[0]
        tc = t[i] - q[i] * dt / (q[i + 1] - q[i])
        f_meas = (len(tc) - 1) / (tc[-1] - tc[0])
        np.testing.assert_allclose(f_meas, w_d[j] / (2 * np.pi), rtol=1e-4)
        if j < 7:
            np.testing.assert_allclose(f_meas, TABLE5_HZ[j], rtol=0.01)
        # logarithmic decrement between successive maxima -> damping ratio
        k = np.nonzero((q[1:-1] > q[:-2]) & (q[1:-1] >= q[2:]))[0] + 1
        peaks = q[k]
        delta = np.mean(np.log(peaks[:-1] / peaks[1:]))
        zeta_meas = delta / np.sqrt(4 * np.pi**2 + delta**2)
        np.testing.assert_allclose(zeta_meas, zeta[j], rtol=0.01)


def test_vector_field_is_the_modal_equation(switch):
    q = jnp.linspace(-1e-3, 1e-3, 8)
    v = jnp.linspace(0.02, -0.01, 8)
    force = jnp.linspace(1e4, -5e3, 8)
    acc = gi.modal_vector_field(switch, q, v, force)
    m, c, k = (
        np.asarray(a) for a in (switch.modal_mass, switch.modal_damping, switch.modal_stiffness)
    )
    np.testing.assert_allclose(acc, (np.asarray(force) - c * v - k * q) / m, rtol=1e-14)
    np.testing.assert_array_equal(gi.modal_vector_field(switch, 0 * q, 0 * v, 0 * force), 0.0)
    # batched states broadcast against the per-mode parameters
    assert gi.modal_vector_field(switch, jnp.zeros((5, 8)), jnp.zeros((5, 8)), force).shape == (
        5,
        8,
    )


# Mode shapes --------------------------------------------------------------------------------------


def test_mode_shapes_vanish_at_supports_and_outside(switch):
    ends = np.array([0.0, 4.2, 8.4, 25.9])
    for direction in ("vertical", "lateral"):
        np.testing.assert_array_equal(gi.mode_shapes(switch, ends, direction), 0.0)
    x = np.linspace(-2.0, 28.0, 601)
    psi = np.asarray(gi.mode_shapes(switch, x, "vertical"))
    assert psi.shape == (601, 8)
    seg_of_mode = [(0.0, 4.2), (4.2, 8.4), (8.4, 25.9), (8.4, 25.9)]
    for j, (a, b) in enumerate(seg_of_mode):
        outside = (x <= a) | (x >= b)
        np.testing.assert_array_equal(psi[outside, j], 0.0)
        assert np.max(np.abs(psi[~outside, j])) > 0.99
    # the lateral columns of the vertical matrix (and vice versa) are zero
    np.testing.assert_array_equal(psi[:, 4:], 0.0)
    np.testing.assert_array_equal(gi.mode_shapes(switch, x, "lateral")[:, :4], 0.0)


def test_mode_shapes_are_sines_with_derivatives(switch):
    xi = np.linspace(0.3, 17.2, 9)
    psi = np.asarray(gi.mode_shapes(switch, LONG_START + xi, "lateral"))
    np.testing.assert_allclose(psi[:, 6], np.sin(np.pi * xi / LONG_SPAN), rtol=1e-12)
    np.testing.assert_allclose(psi[:, 7], np.sin(2 * np.pi * xi / LONG_SPAN), atol=1e-12)
    # antinodes: 1 at mid-span for n = 1, at the quarter points for n = 2; node of n = 2 at mid
    vert = np.asarray(gi.mode_shapes(switch, np.array([2.1, 6.3, LONG_MID]), "vertical"))
    np.testing.assert_allclose(np.diag(vert[:, :3]), 1.0, rtol=1e-14)
    np.testing.assert_allclose(vert[2, 3], 0.0, atol=1e-14)
    quarter = np.asarray(gi.mode_shapes(switch, LONG_START + LONG_SPAN / 4, "vertical"))
    np.testing.assert_allclose(quarter[3], 1.0, rtol=1e-14)
    # differentiable in x: the analytic slope nπ/ℓ cos(nπξ/ℓ) inside the span
    dpsi = jax.vmap(jax.jacfwd(lambda x: gi.mode_shapes(switch, x, "lateral")))(LONG_START + xi)
    k = np.pi / LONG_SPAN
    np.testing.assert_allclose(dpsi[:, 6], k * np.cos(k * xi), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(dpsi[:, 7], 2 * k * np.cos(2 * k * xi), rtol=1e-10, atol=1e-14)
    np.testing.assert_array_equal(dpsi[:, :6], 0.0)


def test_modal_forces_and_deflection(switch):
    x = jnp.array([2.1, 6.3, 12.0, LONG_MID, 20.0])
    f = jnp.array([1e4, -2e4, 3e4, 5e4, 7e3])
    q_force = gi.modal_forces(switch, x, f, "vertical")
    psi = gi.mode_shapes(switch, x, "vertical")
    np.testing.assert_allclose(q_force, psi.T @ f, rtol=1e-14)
    np.testing.assert_array_equal(q_force[4:], 0.0)  # vertical loads do not drive lateral modes
    # linear in the loads and additive over directions
    both = q_force + gi.modal_forces(switch, x, 2 * f, "lateral")
    np.testing.assert_allclose(both[4:], 2 * (psi.T @ f)[:4], rtol=1e-14)
    # deflection = Ψ q, only from the modes of the direction asked
    q = jnp.arange(1.0, 9.0) * 1e-4
    np.testing.assert_allclose(gi.deflection(switch, q, x, "vertical"), psi @ q, rtol=1e-14)
    lat = gi.mode_shapes(switch, x, "lateral")
    np.testing.assert_allclose(gi.deflection(switch, q, x, "lateral"), lat @ q, rtol=1e-14)
    with pytest.raises(ValueError, match="forces"):
        gi.modal_forces(switch, x, f[:3], "vertical")
    with pytest.raises(ValueError, match="direction"):
        gi.mode_shapes(switch, x, "axial")


# Static deflection --------------------------------------------------------------------------------


def test_static_deflection_of_the_long_span(switch):
    F = 1e5  # N
    w_mid = gi.static_deflection(switch, np.array([LONG_MID]), np.array([F]), LONG_MID, "vertical")
    # 1st mode only (the 2nd has its node at mid-span): F/k̂_1 = 0.769 mm per 100 kN
    np.testing.assert_allclose(w_mid, F / 1.3e8, rtol=1e-12)
    np.testing.assert_allclose(w_mid * 1e3, 0.769, atol=5e-4)
    # off-centre load and evaluation point: K̂⁻¹ of the sine shapes in closed form
    xl, xe = LONG_SPAN / 3, 0.8 * LONG_SPAN
    w = gi.static_deflection(
        switch, np.array([LONG_START + xl]), np.array([F]), LONG_START + xe, "vertical"
    )
    k = np.pi / LONG_SPAN
    want = F * (
        np.sin(k * xl) * np.sin(k * xe) / 1.3e8 + np.sin(2 * k * xl) * np.sin(2 * k * xe) / 4.5e8
    )
    np.testing.assert_allclose(w, want, rtol=1e-12)
    # a load on the long span leaves the short spans (simply supported, uncoupled) undeflected
    x_short = np.array([1.0, 2.1, 5.0, 6.3])
    w_short = gi.static_deflection(switch, np.array([LONG_MID]), np.array([F]), x_short, "vertical")
    np.testing.assert_array_equal(w_short, 0.0)

    # gradient with respect to the stiffness: d(F/k)/dk = −F/k²
    def w_of_k(k1):
        g = gi.ModalGirders.korea_switch(modal_stiffness=switch.modal_stiffness.at[2].set(k1))
        return gi.static_deflection(g, jnp.array([LONG_MID]), jnp.array([F]), LONG_MID, "vertical")

    np.testing.assert_allclose(jax.grad(w_of_k)(1.3e8), -F / 1.3e8**2, rtol=1e-12)


def test_standing_vehicle_deflection_is_near_the_paper(switch):
    # Paper case 1: about −1.7 mm under the standing vehicle. Estimate: two cabins (1.8e4 kg)
    # and eight bogies (2 side frames 660 kg, 8 magnets 130 kg, 2 sliding tables and 2
    # traction rods 11 kg, 4 anti-roll beams 4.2 kg: 2421 kg each) = 55.4 t, carried by the 8
    # bogies at a 3 m pitch (2 × 12 m cabins), bogies 1–6 centred on the long span (Fig. 13).
    bogie = 2 * 660 + 8 * 130 + 2 * 11 + 2 * 11 + 4 * 4.2
    load = (2 * 1.8e4 + 8 * bogie) * 9.80665 / 8  # N per bogie
    x = LONG_MID + np.array([-7.5, -4.5, -1.5, 1.5, 4.5, 7.5])
    w = float(gi.static_deflection(switch, x, np.full(6, load), LONG_MID, "vertical"))
    np.testing.assert_allclose(
        w, load * np.sum(np.sin(np.pi * (x - LONG_START) / LONG_SPAN)) / 1.3e8
    )
    # 1.96 mm: within 20 % of the paper's 1.7 mm (passenger load and bogie spacing unknown)
    assert 1.7e-3 * 0.8 < w < 1.7e-3 * 1.2


def test_many_modes_converge_to_the_beam_formula():
    # Independent check of the unit-amplitude normalisation: a uniform simply supported beam
    # has m̂_n = ρAℓ/2 and k̂_n = (ℓ/2)·EI·(nπ/ℓ)⁴; a point load at mid-span deflects it by
    # Fℓ³/(48EI).
    span, EI, rho_a, F = 17.5, 1.4e10, 2293.0, 1e5
    n = tuple(range(1, 40))
    beam = gi.ModalGirders(
        segment_lengths=(span,),
        modal_mass=np.full(len(n), rho_a * span / 2),
        modal_stiffness=[span / 2 * EI * (k * np.pi / span) ** 4 for k in n],
        modal_damping=np.zeros(len(n)),
        segment=(0,) * len(n),
        direction=("vertical",) * len(n),
        mode_number=n,
    )
    mid = np.array([span / 2])
    w = gi.static_deflection(beam, mid, np.array([F]), span / 2, "vertical")
    np.testing.assert_allclose(w, F * span**3 / (48 * EI), rtol=1e-5)
    # and the first mode alone holds 96/π⁴ of it
    first = gi.ModalGirders(
        segment_lengths=(span,), modal_mass=beam.modal_mass[:1],
        modal_stiffness=beam.modal_stiffness[:1], modal_damping=beam.modal_damping[:1],
        segment=(0,), direction=("vertical",), mode_number=(1,),
    )  # fmt: skip
    w1 = gi.static_deflection(first, mid, np.array([F]), span / 2, "vertical")
    np.testing.assert_allclose(w1 / w, 96 / np.pi**4, rtol=1e-5)
    # beam frequencies follow n²
    f = np.asarray(gi.natural_frequencies_hz(beam))
    np.testing.assert_allclose(f[:4] / f[0], [1, 4, 9, 16], rtol=1e-12)


# Validation ---------------------------------------------------------------------------------------


def _switch_kwargs(**changes):
    kw = dict(
        segment_lengths=(4.2, 4.2, 17.5),
        modal_mass=(5.4e3, 2.0e4),
        modal_stiffness=(1.4e9, 1.3e8),
        modal_damping=(1.1e5, 6.5e4),
        segment=(0, 2),
        direction=("vertical", "lateral"),
        mode_number=(1, 1),
    )
    kw.update(changes)
    return kw


@pytest.mark.parametrize(
    "field, changes",
    [
        ("modal_mass", dict(modal_mass=(5.4e3, 0.0))),
        ("modal_mass", dict(modal_mass=(-5.4e3, 2.0e4))),
        ("modal_stiffness", dict(modal_stiffness=(1.4e9, -1.0))),
        ("modal_stiffness", dict(modal_stiffness=(float("nan"), 1.3e8))),
        ("modal_damping", dict(modal_damping=(-1.0, 6.5e4))),
        ("modal_damping", dict(modal_damping=(1.1e5,))),  # one entry short
        ("segment", dict(segment=(0, 3))),
        ("segment", dict(segment=(-1, 2))),
        ("segment", dict(segment=(0.0, 2))),
        ("mode_number", dict(mode_number=(0, 1))),
        ("mode_number", dict(mode_number=(1, 1.5))),
        ("mode_number", dict(mode_number=(1,))),
        ("direction", dict(direction=("vertical", "axial"))),
        ("segment_lengths", dict(segment_lengths=(4.2, 0.0, 17.5))),
        ("segment_lengths", dict(segment_lengths=17.5)),
    ],
)
def test_girders_reject_bad_values(field, changes):
    gi.ModalGirders(**_switch_kwargs())  # the baseline is valid
    with pytest.raises(ValueError, match=field):
        gi.ModalGirders(**_switch_kwargs(**changes))


def test_preset_option_and_overrides():
    with pytest.raises(ValueError, match="long_lateral_2nd"):
        gi.ModalGirders.korea_switch(long_lateral_2nd="table5")
    stiff = gi.ModalGirders.korea_switch(modal_damping=np.zeros(8))
    np.testing.assert_array_equal(gi.damping_ratios(stiff), 0.0)


# Rigid girders on bearings (Transrapid, docs/PAPERS.md §3) ----------------------------------------


@pytest.fixture(scope="module")
def rigid():
    return gi.RigidGirders.transrapid()


def rigid_state_matrix(g):
    """State matrix of one girder's (z, β, ż, β̇) from rigid_accelerations (autodiff)."""

    def f(x):
        zdd, bdd = gi.rigid_accelerations(g, x[0:1], x[1:2], x[2:3], x[3:4], 0.0, 0.0)
        return jnp.concatenate([x[2:], zdd, bdd])

    return np.asarray(jax.jacfwd(f)(jnp.zeros(4)))


def test_rigid_bearing_stiffness_from_40um(rigid):
    """docs/PAPERS.md §3: the bearings compress 40 µm under the full vehicle load (3 magnets of the
    60 t middle section on a girder); a centred static load of that size gives exactly 40 µm."""
    load = 3 * 7500.0 * STANDARD_GRAVITY
    k = gi.bearing_stiffness_from_compression(load, 40e-6)
    np.testing.assert_allclose(k, load / 80e-6, rtol=1e-15)
    np.testing.assert_allclose(rigid.bearing_stiffness, k, rtol=1e-15)
    z = -load / (2 * float(k))  # static heave under the centred load
    zdd, bdd = gi.rigid_accelerations(rigid, jnp.full(3, z), jnp.zeros(3), jnp.zeros(3),
                                      jnp.zeros(3), jnp.full(3, load), jnp.zeros(3))  # fmt: skip
    np.testing.assert_allclose(zdd, 0.0, atol=1e-9)
    np.testing.assert_allclose(bdd, 0.0, atol=1e-12)
    w = gi.rigid_bearing_deflections(rigid, jnp.full(3, z), jnp.zeros(3))
    np.testing.assert_allclose(w, -40e-6, rtol=1e-12)
    fb = gi.rigid_bearing_forces(rigid, jnp.full(3, z), jnp.zeros(3), jnp.zeros(3), jnp.zeros(3))
    np.testing.assert_allclose(fb.sum(1), rigid.mass * rigid.gravity + load, rtol=1e-14)


def test_rigid_eigenfrequencies_match_closed_form_and_paper(rigid):
    """Undamped: the eigenvalues of the state matrix are ±j√(2k/m), ±j√(2ka²/I): 63 and 100 Hz
    (docs/PAPERS.md §3)."""
    undamped = gi.RigidGirders.transrapid(damping_ratio=0.0, n_girders=1)
    lam = np.linalg.eigvals(rigid_state_matrix(undamped))
    f = np.sort(np.abs(lam.imag))[::2] / (2 * math.pi)
    k, m, I, a = 2.7581203125e9, 35e3, 35e3 * 9.3**2 / 12, 4.25
    closed = np.array([math.sqrt(2 * k / m), math.sqrt(2 * k * a * a / I)]) / (2 * math.pi)
    np.testing.assert_allclose(f, closed, rtol=1e-10)
    np.testing.assert_allclose(gi.rigid_natural_frequencies_hz(rigid), closed, rtol=1e-12)
    np.testing.assert_allclose(closed, [63.0, 100.0], rtol=0.01)
    np.testing.assert_allclose(np.abs(lam.real), 0.0, atol=1e-9)
    # 5 % of critical in heave; the pitch mode gets a/r_g times that
    lam_d = np.linalg.eigvals(rigid_state_matrix(gi.RigidGirders.transrapid(n_girders=1)))
    zeta = np.sort(-lam_d.real / np.abs(lam_d))[::2]
    np.testing.assert_allclose(zeta, [0.05, 0.05 * 4.25 / (9.3 / math.sqrt(12))], rtol=1e-9)


def test_free_undamped_girder_conserves_energy():
    """Released from rest (heave and pitch offset), no load, no damping: energy constant and
    the motion the closed-form cosines."""
    from maglev_jax.simulate import simulate

    g = gi.RigidGirders.transrapid(damping_ratio=0.0, n_girders=1)
    z0, b0 = 2e-5, -3e-6

    def f(t, y, args):
        zdd, bdd = gi.rigid_accelerations(g, y[0:1], y[1:2], y[2:3], y[3:4], 0.0, 0.0)
        return jnp.concatenate([y[2:], zdd, bdd])

    tr = simulate(f, jnp.array([z0, b0, 0.0, 0.0]), 0.5, n_save=2001, rtol=1e-11, atol=1e-18,
                  max_steps=400_000)  # fmt: skip
    y = np.asarray(tr.ys)
    E = np.asarray(gi.rigid_energy(g, y[:, 0:1], y[:, 1:2], y[:, 2:3], y[:, 3:4]))[:, 0]
    assert np.max(np.abs(E / E[0] - 1.0)) < 1e-7
    wz, wb = 2 * math.pi * np.asarray(gi.rigid_natural_frequencies_hz(g))
    t = np.asarray(tr.ts)
    np.testing.assert_allclose(y[:, 0], z0 * np.cos(wz * t), atol=1e-7 * z0)
    np.testing.assert_allclose(y[:, 1], b0 * np.cos(wb * t), atol=1e-7 * abs(b0))


def test_foundation_loads_statics(rigid):
    """A foundation takes the front bearing of the girder behind and the rear bearing of the
    girder ahead; its torque e·(ahead − behind) is positive when the girder ahead is loaded."""
    fb = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]) * 1e5
    force, torque = gi.foundation_loads(rigid, fb)
    np.testing.assert_allclose(force, [2e5 + 3e5, 4e5 + 5e5])
    e = 9.3 / 2 - 4.25
    np.testing.assert_allclose(torque, [e * 1e5, e * 1e5])
    x = np.asarray(rigid.bearing_positions())
    np.testing.assert_allclose(x[1, 0] - 9.3, e, rtol=1e-12)
    np.testing.assert_allclose(rigid.joint_positions(), [0.0, 9.3, 18.6, 27.9])


def test_rigid_bad_input_fails_clearly():
    with pytest.raises(ValueError, match="bearing_stiffness"):
        gi.RigidGirders.transrapid(bearing_stiffness=0.0)
    with pytest.raises(ValueError, match="bearing_stiffness"):
        gi.RigidGirders.transrapid(bearing_stiffness=-1e9)
    with pytest.raises(ValueError, match="bearing_damping"):
        gi.RigidGirders.transrapid(bearing_damping=-1.0)
    with pytest.raises(ValueError, match="bearing_offset"):
        gi.RigidGirders.transrapid(bearing_offset=5.0)
    with pytest.raises(ValueError, match="n_girders"):
        gi.RigidGirders.transrapid(n_girders=0)
    with pytest.raises(ValueError, match="compression"):
        gi.bearing_stiffness_from_compression(1e5, 0.0)
