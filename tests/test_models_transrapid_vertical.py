"""Tests for maglev_jax.models.transrapid_vertical (docs/PAPERS.md §3; Hägele & Dignath 2008):
presets,
statics against an independent quadrature of the magnets' line loads, the girder modes inside
the coupled model, continuity across girder joints, spectral peaks at v/λ, the bearing-damping
trend and bad input."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives
from maglev_jax.constants import STANDARD_GRAVITY
from maglev_jax.guideway import elastic as el
from maglev_jax.guideway import girders as gi
from maglev_jax.magnets import transrapid as mt
from maglev_jax.models import transrapid_vertical as tv
from maglev_jax.ride.spectra import peak_frequency_hz

SPEEDS_KMH = (80.0, 100.0, 120.0)


@pytest.fixture(scope="module")
def p():
    return tv.Params.transrapid()


@pytest.fixture(scope="module")
def eig_off(p):
    """Eigenvalues of the coupled model with the train 50 m before the dynamic girders."""
    x_start, _ = tv.pass_span(p)
    J = jax.jit(jax.jacfwd(lambda y: tv._rhs(p, x_start - 50.0, 27.0, y)))(jnp.zeros(24))
    return np.linalg.eigvals(np.asarray(J))


def test_preset_values(p, eig_off):
    """F̄ = 60 t·g/8; bearing stiffness from 40 µm under the middle section's three magnet loads;
    63 / 100 Hz; car body heave below 1 Hz (paper §2.1.1)."""
    np.testing.assert_allclose(p.nominal_magnet_force, 60e3 * STANDARD_GRAVITY / 8, rtol=1e-14)
    np.testing.assert_allclose(p.middle_section_mass, 60e3, rtol=1e-14)
    k = 3 * float(p.nominal_magnet_force) / (2 * 40e-6)
    np.testing.assert_allclose(p.girders.bearing_stiffness, k, rtol=1e-14)
    np.testing.assert_allclose(gi.rigid_natural_frequencies_hz(p.girders), [63.18, 100.02],
                               atol=0.01)  # fmt: skip
    F0, M0 = tv.reference_loads(p)
    np.testing.assert_allclose(F0, 35e3 * STANDARD_GRAVITY, rtol=1e-14)
    np.testing.assert_allclose(M0, (9.3 / 2 - 4.25) * 3 * float(p.nominal_magnet_force) / 2)
    # vehicle modes with the train far from the dynamic girders
    lam = eig_off
    vehicle = np.abs(lam[np.abs(lam) < 2 * math.pi * 20]) / (2 * math.pi)
    assert vehicle.size == 12 and 0.3 < vehicle.min() < 1.0


def test_static_foundation_forces_add_up_to_the_weight(p):
    """Train frozen over all three girders: the bearing forces balance the girders' weight plus
    the magnets' loads on them, computed independently by quadrature of each magnet's line load
    over each girder (1e-6 relative), girder by girder and per foundation."""
    geom = mt.MagnetGeometry.transrapid()
    x_c = 13.95  # the 71.3 m train centred on the three 9.3 m girders
    y = tv.static_state(p, x_c)
    drive = drives.ConstantSpeed(1.0, start=x_c)
    out = tv.outputs(0.0, y, (p, drive, None))
    # equilibrium: the accelerations vanish
    assert np.max(np.abs(np.asarray(tv._rhs(p, x_c, 0.0, y))[12:])) < 1e-10
    x_i = np.asarray(tv.magnet_positions(p, x_c))
    T = np.asarray(mt.total_factor(p.tables, x_i))
    base = np.full(23, float(p.end_magnet_load))
    base[7:16] = np.asarray(out["magnet_force"]) / T[7:16]
    joints = np.asarray(p.girders.joint_positions())
    mg = float(p.girders.mass * p.girders.gravity)
    a = float(p.girders.bearing_offset)
    fb_ref = np.zeros((3, 2))
    for g in range(3):
        lo, hi, xc = joints[g], joints[g + 1], 0.5 * (joints[g] + joints[g + 1])
        F = M = 0.0
        for i in range(23):
            a0, a1 = max(lo - x_i[i], -1.6), min(hi - x_i[i], 1.6)
            if a1 <= a0:
                continue
            xi = np.linspace(a0, a1, 50_001)
            q = base[i] * mt.line_load(geom, xi, x_i[i])
            F += np.trapezoid(q, xi)
            M += np.trapezoid(q * (x_i[i] + xi - xc), xi)
        fb_ref[g] = [mg / 2 + F / 2 - M / (2 * a), mg / 2 + F / 2 + M / (2 * a)]
    fb = np.asarray(out["bearing_forces"])
    np.testing.assert_allclose(fb, fb_ref, rtol=1e-6)
    np.testing.assert_allclose(fb.sum(), fb_ref.sum(), rtol=1e-6)
    force, _ = gi.foundation_loads(p.girders, fb_ref)
    np.testing.assert_allclose(out["foundation_force"], force, rtol=1e-6)
    # the weight on the girders: three girders plus the nine middle-section magnets' loads
    load = fb.sum() - 3 * mg
    np.testing.assert_allclose(load, 9 * float(p.nominal_magnet_force), rtol=5e-3)


def test_girder_modes_inside_the_coupled_model(p, eig_off):
    """With the train off the dynamic girders their modes are the closed-form damped modes."""
    lam = eig_off
    girder = lam[np.abs(lam) > 2 * math.pi * 20]
    f_d = np.sort(np.abs(girder.imag[girder.imag > 0])) / (2 * math.pi)
    # closed form: ω_d = ω_n √(1 − ζ²) per mode
    g = p.girders
    wz, wb = 2 * math.pi * np.asarray(gi.rigid_natural_frequencies_hz(g))
    cz = 2 * float(g.bearing_damping)
    cb = 2 * float(g.bearing_damping) * float(g.bearing_offset) ** 2
    zz = cz / (2 * float(g.mass) * wz)
    zb = cb / (2 * float(g.pitch_inertia) * wb)
    expect = np.array([wz * math.sqrt(1 - zz**2)] * 3 + [wb * math.sqrt(1 - zb**2)] * 3)
    np.testing.assert_allclose(f_d, expect / (2 * math.pi), rtol=1e-9)


def test_forces_continuous_across_girder_joints(p):
    """The train moved in 0.5 mm steps through joints: the girder loads and moments change by at
    most (largest slope)·step — no jump when a magnet passes from girder to girder or onto the
    fixed guideway — and the loads on the parts add up to the magnets' total force."""
    y = jnp.zeros(24)
    x = jnp.asarray(np.arange(-35.6, -33.6, 5e-4))  # the front two magnets cross joint 0

    def loads(xc):
        o = tv.outputs(0.0, y, (p, drives.ConstantSpeed(1.0, start=xc), None))
        return jnp.concatenate([o["girder_load"], o["girder_moment"]])

    L = np.asarray(jax.jit(jax.vmap(loads))(x))
    slope = np.asarray(jax.jit(jax.vmap(jax.jacfwd(loads)))(x))
    step = np.abs(np.diff(L, axis=0))
    assert np.all(step <= np.abs(slope).max(axis=0) * 5e-4 * 1.01 + 1e-9)
    assert L[:, 0].max() > 3e4 and np.abs(L[:, 3]).max() > 1e4  # the load moves onto girder 1
    xc = 13.95 + np.linspace(-1.0, 1.0, 9)
    x_i = np.asarray(tv.magnet_positions(p, 0.0))[None, :] + xc[:, None]
    T = np.asarray(mt.total_factor(p.tables, x_i))
    A0, _ = mt.joint_share(p.tables, x_i, 0.0)
    A3, _ = mt.joint_share(p.tables, x_i, 27.9)
    base = np.full(23, float(p.end_magnet_load))
    base[7:16] = float(p.nominal_magnet_force)
    fixed = ((T - np.asarray(A0)) + np.asarray(A3)) @ base
    dyn = np.asarray(jax.vmap(loads)(jnp.asarray(xc)))[:, :3].sum(1)
    np.testing.assert_allclose(dyn + fixed, T @ base, rtol=1e-13)


def test_bad_input_fails_clearly(p):
    with pytest.raises(ValueError, match="speed"):
        tv.run(p, drives.Standing(0.0))
    with pytest.raises(ValueError, match="speed"):
        drives.ConstantSpeed(-10.0)
    with pytest.raises(ValueError, match="speed"):
        tv.crossing(p, -1.0)
    with pytest.raises(TypeError, match="args.drive"):
        tv.vector_field(0.0, jnp.zeros(24), (p, drives.TakeOff(), None))
    with pytest.raises(ValueError, match="section_length"):
        tv.Params.transrapid(section_length=20.0)  # eight 3.1 m magnets do not fit
    with pytest.raises(ValueError, match="section_length"):
        tv.Params.transrapid(geometry=mt.MagnetGeometry.transrapid(length=3.5), section_length=24.8)
    with pytest.raises(ValueError, match="bearing_stiffness"):
        tv.Params.transrapid(girders=gi.RigidGirders.transrapid(bearing_stiffness=-2e9))
    with pytest.raises(ValueError, match="m_carbody"):
        tv.Params.transrapid(m_carbody=0.0)
    with pytest.raises(ValueError, match="d_magnet"):
        tv.Params.transrapid(d_magnet=-1.0)


# Passes ------------------------------------------------------------------------------------------


def peak_hz(t, x, f_expected):
    """The spectral line [Hz] nearest ``f_expected`` (``ride.spectra.peak_frequency_hz``)."""
    return float(peak_frequency_hz(t, x, f_expected))


@pytest.fixture(scope="module")
def passes(p):
    """Passes at 80/100/120 km/h (5 % bearing damping) and at 100 km/h with half and double the
    damping; one compiled single-case solve."""

    @jax.jit
    def run(speed, damping_factor):
        q = eqx.tree_at(lambda r: r.girders.bearing_damping, p,
                        p.girders.bearing_damping * damping_factor)  # fmt: skip
        tr = tv.run(q, tv.crossing(q, speed), n_save=4096, throw=False)
        return tr, tv.vibration_amplitudes(q, tr, speed)

    cases = [(v, 1.0) for v in SPEEDS_KMH] + [(100.0, 0.5), (100.0, 2.0)]
    return {c: run(c[0] / 3.6, c[1]) for c in cases}


def test_passes_start_and_end_at_rest(p, passes):
    F0, _ = tv.reference_loads(p)
    for tr, _ in passes.values():
        assert bool(tr.ok)
        f = np.asarray(tr.outputs["foundation_force"])
        np.testing.assert_allclose(f[0], float(F0), rtol=1e-9)
        np.testing.assert_allclose(f[-1], float(F0), rtol=1e-4)  # after the 0.3 s settling
        # the train adds about one girder length of its load (middle section: 220.7 kN)
        assert 1.55 < f.max() / float(F0) < 1.70


def test_spectral_peaks_at_v_over_lambda(p, passes):
    """Fig. 13: the middle girder's pitch, while the train covers it, peaks within 2 % of v/L
    (magnet period) and v/τ_p (pole period) at 80, 100 and 120 km/h."""
    L, tau = float(p.tables.length), float(p.tables.pole_pitch)
    lo, hi = np.asarray(p.girders.joint_positions())[1:3]
    reach = -float(p.tables.s0)
    for v_kmh in SPEEDS_KMH:
        tr, _ = passes[(v_kmh, 1.0)]
        t, x = np.asarray(tr.ts), np.asarray(tr.outputs["position"])
        covered = (x + 11 * L > hi + reach) & (x - 11 * L < lo - reach)
        beta = np.asarray(tr.outputs["girder_pitch"])[covered, 1]
        v = v_kmh / 3.6
        for lam in (L, tau):
            f = peak_hz(t[covered], beta, v / lam)
            assert abs(f / (v / lam) - 1.0) < 0.02, (v_kmh, lam, f, v / lam)


def test_more_bearing_damping_lowers_pole_and_magnet_period_amplitudes(passes):
    """Paper §5.4 / Fig. 14: the pole-period amplitudes of foundation force and torque and of the
    girder motion fall with the bearing damping; at the magnet period (far below the 63/100 Hz
    modes, quasi-static) the girder motion falls slightly and the foundation loads hardly
    change (under 0.5 %); its harmonic near the heave mode falls markedly."""
    amps = [passes[(100.0, d)][1] for d in (0.5, 1.0, 2.0)]
    for key in ("force_pole", "torque_pole", "pitch_pole", "pitch_magnet", "heave_magnet"):
        a = [float(x[key]) for x in amps]
        assert a[0] > a[1] > a[2], (key, a)
    pole = [float(x["torque_pole"]) for x in amps]
    assert pole[0] > 1.5 * pole[2]
    for key in ("force_magnet", "torque_magnet"):
        a = np.array([float(x[key]) for x in amps])
        assert np.max(np.abs(a / a[1] - 1.0)) < 5e-3
    # ... while the magnet period's harmonic nearest the 63 Hz heave mode (the 7th at 100 km/h)
    # is resonant and falls with the damping, in the foundation loads too
    for key in ("force_magnet_harmonic", "torque_magnet_harmonic", "heave_magnet_harmonic"):
        a = [float(x[key]) for x in amps]
        assert a[0] > a[1] > a[2] and a[0] > 1.5 * a[2], (key, a)


# Elastic girders (issue 20, item 3) --------------------------------------------------------------


@pytest.fixture(scope="module")
def pe(p):
    """The preset with elastic girders (25.6 Hz first bending mode, six modes per girder)."""
    return p.replace(girders=el.ElasticGirders.transrapid(full_load=3 * p.nominal_magnet_force))


@pytest.fixture(scope="module")
def p_stiff(p):
    """Elastic girders with EI = 1e13 N·m² and two modes: the rigid model's limit."""
    g = el.ElasticGirders.transrapid(full_load=3 * p.nominal_magnet_force, EI=1e13, n_modes=2)
    return p.replace(girders=g)


def _static_outputs(q, x_c):
    y = tv.static_state(q, x_c)
    return y, tv.outputs(0.0, y, (q, drives.ConstantSpeed(1.0, start=x_c), None))


def test_elastic_option_layout_and_outputs(pe):
    names = tv.state_names(pe)
    assert len(names) == 2 * (6 + 3 * 6) and names[6] == "q1_1" and names[-1] == "q3_6_dot"
    y0 = tv.initial_state(pe, tv.crossing(pe, 27.0))
    assert y0.shape == (len(names),)
    o = tv.outputs(0.0, y0, (pe, tv.crossing(pe, 27.0), None))
    assert set(o) == set(tv.OUTPUTS)
    np.testing.assert_allclose(o["bearing_forces"], float(pe.girders.mass) * STANDARD_GRAVITY / 2)
    np.testing.assert_allclose(tv.heave_frequency_hz(pe.girders), 25.57, atol=0.02)
    assert tv.state_names(3)[6:8] == ("z_FW1", "beta1")  # the rigid default unchanged


def test_stiff_elastic_girders_reproduce_the_rigid_bearing_forces(p, p_stiff):
    """EI → ∞: the elastic option's static bearing forces, girder heave and pitch equal the
    rigid model's (verified against quadrature above) within 0.2 %, with the train at three
    positions, and the gap seen by the magnets too (within 0.5 %)."""
    for x_c in (-20.0, 5.0, 13.95):
        _, o_r = _static_outputs(p, x_c)
        _, o_e = _static_outputs(p_stiff, x_c)
        np.testing.assert_allclose(o_e["bearing_forces"], o_r["bearing_forces"], rtol=2e-3)
        M0 = float(tv.reference_loads(p)[1])
        np.testing.assert_allclose(o_e["foundation_torque"], o_r["foundation_torque"],
                                   rtol=5e-3, atol=1e-3 * M0)  # fmt: skip
        np.testing.assert_allclose(o_e["girder_heave"], o_r["girder_heave"], rtol=5e-3,
                                   atol=1e-8)  # fmt: skip
        np.testing.assert_allclose(o_e["gap_change"], o_r["gap_change"], rtol=5e-3, atol=1e-8)


def test_elastic_statics_bearing_forces_and_bending(p, pe):
    """Statically determinate girders: the elastic girders' static bearing forces (by the
    mode-acceleration method: exact statics) equal the rigid ones within 1e-4 (the magnets see a
    slightly different gap over the bent girders); the mid-span deflects more than the bearings
    (bending) and the static equilibrium is exact."""
    x_c = 13.95
    y, o_e = _static_outputs(pe, x_c)
    _, o_r = _static_outputs(p, x_c)
    assert np.max(np.abs(np.asarray(tv._rhs(pe, x_c, 0.0, y))[24:])) < 1e-6
    np.testing.assert_allclose(o_e["bearing_forces"], o_r["bearing_forces"], rtol=1e-4)
    wb = np.asarray(o_e["bearing_deflection"])
    mid = np.asarray(o_e["girder_heave"])
    assert np.all(mid < wb.mean(axis=1) - 5e-6)  # bending adds more than 5 µm at mid-span
    np.testing.assert_allclose(o_e["bearing_deflection"], o_r["bearing_deflection"], rtol=1e-4)


@pytest.mark.slow  # about 15 s alone: two compiled passes
def test_stiff_elastic_pass_matches_the_rigid_pass(p, p_stiff):
    """A whole pass at 100 km/h: foundation force and torque of the stiff elastic option against
    the rigid model's (time series within 0.3 % of F0 and 3 % of M0, pole-band amplitudes within
    5 %)."""
    v = 100 / 3.6

    def one(q):
        tr = tv.run(q, tv.crossing(q, v), n_save=2048, settle=0.3, throw=False)
        return tr, tv.vibration_amplitudes(q, tr, v)

    (tr_r, a_r), (tr_e, a_e) = jax.jit(one)(p), jax.jit(one)(p_stiff)
    assert bool(tr_r.ok) and bool(tr_e.ok)
    F0, M0 = (float(x) for x in tv.reference_loads(p))
    fr, fe = (np.asarray(t.outputs["foundation_force"]) for t in (tr_r, tr_e))
    assert np.max(np.abs(fe - fr)) < 3e-3 * F0
    mr, me = (np.asarray(t.outputs["foundation_torque"]) for t in (tr_r, tr_e))
    assert np.max(np.abs(me - mr)) < 3e-2 * M0
    for key in ("force_pole", "torque_pole", "force_magnet"):
        np.testing.assert_allclose(a_e[key], a_r[key], rtol=5e-2)
