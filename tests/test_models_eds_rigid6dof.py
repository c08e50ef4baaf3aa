"""Six-dof GA Urban Maglev vehicle: equilibrium, secondary modes against closed forms, heave
against the two-dof model (frequency and time domain), cruise stability, errors."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives, guideway, ride
from maglev_jax.magnets import halbach
from maglev_jax.models import eds_rigid6dof as m
from maglev_jax.models import eds_takeoff, heave2dof
from maglev_jax.simulate import simulate
from maglev_jax.vehicles import ga_urban_maglev as ga_vehicle

V = 20.0
P = m.Params.ga_urban_maglev()


def matched_two_dof(p, v):
    """The two-dof heave model with the six-dof's masses, secondary and linearised magnetic
    heave stiffness (no magnetic damping in either)."""
    return heave2dof.Params(**m.matched_heave(p, v))


def point_x(p):
    return np.asarray(m.point_positions(p)["magnet"][:, 0])


# ---------------------------------------------------------------------------------------------
# Equilibrium
# ---------------------------------------------------------------------------------------------


def test_equilibrium_forces_balance_and_gap_matches_the_vehicles_levitated_gap():
    y = m.equilibrium(P, V)
    args = (P, drives.ConstantSpeed(V), None)
    dy = np.asarray(m.vector_field(0.0, y, args))
    assert np.max(np.abs(dy[12:])) < 1e-10  # every acceleration vanishes (m/s², rad/s²)
    np.testing.assert_allclose(dy[[0, 6]], V, rtol=1e-14)  # both bodies cruise at V
    out = m.outputs(0.0, y, args)
    weight = float(P.mass * P.gravity)
    np.testing.assert_allclose(out["lift"] + out["lsm_lift"], weight, rtol=1e-12)
    np.testing.assert_allclose(out["thrust"], out["drag"], rtol=1e-12)
    gap = np.asarray(out["gap"])
    np.testing.assert_allclose(gap, gap[0], rtol=1e-14)  # level: all eight points alike
    # the one GA vehicle's levitated gap (full load), computed by vehicles.ga_urban_maglev
    np.testing.assert_allclose(gap[0], ga_vehicle.levitated_gap(V, "full"), rtol=1e-10)
    # and the surge-heave model's, on the same LSM law
    surge_heave = eds_takeoff.levitated_gap(eds_takeoff.Params.ga_urban_maglev(), V)
    np.testing.assert_allclose(gap[0], surge_heave, rtol=1e-10)
    # GA §2: the LSM attraction is 40 % of the full vehicle's weight at 25 mm, less below it
    lsm_share = float(out["lsm_lift"]) / (16500.0 * float(P.gravity))
    np.testing.assert_allclose(lsm_share, 0.4 * np.exp(4 * np.pi / 0.4 * (gap[0] - 0.025)))
    assert abs(gap[0] - 0.025) < 3.5e-3  # near the nominal 25 mm (23.04 mm)
    assert float(out["wheel"]) < 1e-60  # wheels clear


def test_lsm_lift_follows_the_mean_gap_at_each_end():
    """Pitch the frame: the front points' gaps close, the rear ones open; each LSM point's
    attraction is half the vehicle's law at the mean gap of its end's four points."""
    y = m.equilibrium(P, V).at[4].add(1e-3)  # nose down 1 mrad
    out = m.outputs(0.0, y, (P, drives.ConstantSpeed(V), None))
    gap = np.asarray(out["gap"])
    front, rear = gap[:4].mean(), gap[4:].mean()
    assert front < rear
    expected = 0.5 * sum(float(halbach.lsm_attraction(P.lsm, g)) for g in (front, rear))
    np.testing.assert_allclose(out["lsm_lift"], expected, rtol=1e-12)


def test_magnetic_heave_stiffness_is_the_linearised_frame_heave_stiffness():
    k = float(m.magnetic_heave_stiffness(P, V))
    A = np.asarray(m.linearize(P, V).A)
    iz = m.STATES.index("frame_z_rate")
    # frame heave row: -(k_m + 4 k_z)/m_f on the frame's heave, 4 k_z/m_f on the car body's
    np.testing.assert_allclose(
        -A[iz, 2] * float(P.m_frame), k + 4 * float(P.k_secondary[2]), rtol=1e-9
    )
    eps = 1e-7  # central difference of the force laws themselves (Halbach + LSM)
    g0 = float(P.halbach.centred_gap + m.equilibrium(P, V)[2])

    def total(g):
        return halbach.lift(P.halbach, g, V) + halbach.lsm_attraction(P.lsm, g)

    np.testing.assert_allclose(k, -(total(g0 + eps) - total(g0 - eps)) / (2 * eps), rtol=1e-7)
    # the LSM's negative stiffness lowers it below the Halbach arrays' own
    kh = -(halbach.lift(P.halbach, g0 + eps, V) - halbach.lift(P.halbach, g0 - eps, V)) / (2 * eps)
    assert k < kh


# ---------------------------------------------------------------------------------------------
# Secondary natural frequencies
# ---------------------------------------------------------------------------------------------


def closed_form_secondary(p):
    """The car body on four corner springs, frame held: written from the potential energy."""
    mc = float(p.m_carbody)
    Ixx, Iyy, Izz = np.asarray(p.I_carbody)
    kx, ky, kz = np.asarray(p.k_secondary)
    a, b, h = float(p.secondary_x), float(p.secondary_y), float(p.carbody_height)
    mgh = mc * float(p.gravity) * h  # the springs carry the weight h below the CG

    def pair(k, M, s, inertia):
        K = 4 * np.array([[k, k * h], [k * h, k * h**2 + kz * s**2]])
        K[1, 1] -= mgh
        w2 = np.sort(np.linalg.eigvals(np.linalg.solve(np.diag([M, inertia]), K)).real)
        return np.sqrt(w2) / (2 * np.pi)

    sp = pair(kx, mc, a, Iyy)
    sr = pair(ky, mc, b, Ixx)
    return {
        "bounce": np.sqrt(4 * kz / mc) / (2 * np.pi),
        "yaw": np.sqrt(4 * (ky * a**2 + kx * b**2) / Izz) / (2 * np.pi),
        "surge_pitch_1": sp[0],
        "surge_pitch_2": sp[1],
        "sway_roll_1": sr[0],
        "sway_roll_2": sr[1],
    }


@pytest.mark.parametrize("load", ["full", "half", "empty"])
def test_secondary_frequencies_match_closed_form(load):
    p = m.Params.ga_urban_maglev(load)
    f = m.secondary_frequencies(p)
    ref = closed_form_secondary(p)
    for name, value in ref.items():
        np.testing.assert_allclose(f[name], value, rtol=1e-9, err_msg=name)
    mc, kz, cz = float(p.m_carbody), float(p.k_secondary[2]), float(p.c_secondary[2])
    np.testing.assert_allclose(
        f["damping_ratio"]["bounce"], 4 * cz / (2 * np.sqrt(4 * kz * mc)), rtol=1e-9
    )
    # GA §5.3: eight springs 57 600 N/m and dampers 5 500 N·s/m on the 11 640 kg sprung mass
    # (6 800 car body + 4 840 base) give "a nominal natural frequency of 1 Hz and 30 % damping";
    # lighter loads are levelled to the same frequency
    m_full = 6800.0 + 4840.0
    np.testing.assert_allclose(f["bounce"], np.sqrt(8 * 57600.0 / m_full) / (2 * np.pi))
    assert abs(f["bounce"] - 1.0) < 0.01
    if load == "full":
        zeta = 8 * 5500.0 / (2 * np.sqrt(8 * 57600.0 * m_full))
        np.testing.assert_allclose(f["damping_ratio"]["bounce"], zeta)
        assert abs(f["damping_ratio"]["bounce"] - 0.30) < 0.01
        assert all(0.4 < f[k] < 1.8 for k in ("surge_pitch_1", "sway_roll_1", "sway_roll_2"))
    np.testing.assert_allclose(float(p.m_frame), 4860.0)
    np.testing.assert_allclose(float(p.mass), {"full": 16500, "half": 13000, "empty": 9500}[load])


def undamped_two_dof_frequencies(h):
    """Undamped modal frequencies [Hz] of a heave2dof.Params (mass and stiffness matrices)."""
    M = np.diag([float(h.m1), float(h.m2)])
    k1, k2 = float(h.k1), float(h.k2)
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    return np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)


@pytest.mark.parametrize("speed", [20.0, 10.0])
def test_primary_heave_mode_is_the_ride_models_primary(speed):
    """The one GA vehicle: the six-dof's frame-heave mode in cruise (full load) is the ride
    model's primary, heave2dof.Params.ga_urban_maglev("full", speed) (force-law k1), within
    5 %; its car-body bounce is the paper's 1 Hz, 30 %."""
    modes = m.modes(P, speed)
    frame_z = [md for md in modes if md["dof"] == "frame_z"]
    bounce = [md for md in modes if md["dof"] == "carbody_z"]
    assert len(frame_z) == 1 and len(bounce) == 1
    f_primary = undamped_two_dof_frequencies(heave2dof.Params.ga_urban_maglev("full", speed=speed))
    np.testing.assert_allclose(frame_z[0]["hz"], f_primary[1], rtol=0.05)
    assert 5.0 < frame_z[0]["hz"] < 12.0  # a primary, not a secondary mode
    assert abs(bounce[0]["hz"] - 1.0) < 0.05 and abs(bounce[0]["damping_ratio"] - 0.30) < 0.03


# ---------------------------------------------------------------------------------------------
# Heave against the two-dof model
# ---------------------------------------------------------------------------------------------

OMEGA = 2 * np.pi * np.geomspace(0.3, 120.0, 2500)


def test_symmetric_heave_band_rms_matches_two_dof_frequency_domain():
    """Same profile under both rails: the cabin's vertical acceleration is the two-dof car-body
    acceleration driven by the mean of the eight point elevations, band by band within 5 %
    (in fact to 0.2 %: only the weak surge coupling differs); no lateral response."""
    H = m.rail_responses(P, V, OMEGA, outputs=("cabin_vert_acc", "cabin_lat_acc", "carbody_roll"))
    H_sym = H[:, 0] + H[:, 1]
    lead = np.mean(np.exp(1j * OMEGA[None, :] * point_x(P)[:, None] / V), axis=0)
    H2 = heave2dof.freqresp_guideway(matched_two_dof(P, V), OMEGA, outputs=("carbody_acc",))
    G = guideway.spectra.random_walk_modules(OMEGA, V, 3e-3, 15.0)
    G = G * guideway.spectra.pad_averaging(OMEGA, V, float(P.pad_length) / 2)
    bands = ride.third_octave_bands(1.0, 80.0)
    six = np.asarray(ride.band_rms(OMEGA, np.abs(H_sym[0]) ** 2 * G, bands))
    two = np.asarray(ride.band_rms(OMEGA, np.abs(H2[0, 0] * lead) ** 2 * G, bands))
    np.testing.assert_allclose(six / two, 1.0, atol=0.05)
    np.testing.assert_allclose(six / two, 1.0, atol=2e-3)
    assert np.max(np.abs(H_sym[1:])) < 1e-9 * np.max(np.abs(H_sym[0]))
    # antisymmetric input does roll and shake the cabin sideways
    assert np.max(np.abs(H[1, 0] - H[1, 1])) > 1.0


class MeanUnderPoints(eqx.Module):
    """Input of the two-dof model: the mean elevation under the six-dof's eight points."""

    gw: m.Guideway
    x_frame0: jax.Array
    speed: float
    offsets: jax.Array

    def __call__(self, t):
        x = self.x_frame0 + self.speed * t + self.offsets
        r, rdot = self.gw.lookup("left", x, self.speed)
        return jnp.mean(r), jnp.mean(rdot)


def band_rms_series(acc, fs, bands):
    """Band RMS of a record from its one-sided periodogram (per rad/s), Hann-windowed."""
    a = np.asarray(acc) - np.mean(acc)
    w = np.hanning(a.size)
    spec = np.fft.rfft(a * w)
    f = np.fft.rfftfreq(a.size, 1 / fs)
    psd_hz = 2 * np.abs(spec) ** 2 / (fs * np.sum(w**2))
    return np.asarray(ride.band_rms(2 * np.pi * f[1:], psd_hz[1:] / (2 * np.pi), bands))


@pytest.fixture(scope="module")
def symmetric_run():
    length = V * 6.0 + 30.0
    prof = guideway.profiles.random_walk_modules(jax.random.key(3), length, 0.05, 3e-3, 15.0)
    gw = m.Guideway.seen_by_pads(P, prof, prof)
    fs = 400.0
    ts = np.arange(int(6.0 * fs) + 1) / fs
    drive = drives.ConstantSpeed(V, start=m.start_on(P, gw))
    traj = m.run(P, drive, gw, t1=6.0, saveat=ts, throw=False, max_steps=20_000)
    return gw, traj, fs


def test_symmetric_heave_time_domain_matches_two_dof(symmetric_run):
    """Nonlinear six-dof (Halbach law at every point) against the two-dof model with the matched
    linear primary, same realisation, same start: the records agree to ~1 %, the band RMS
    within 5 %; the lateral cabin acceleration stays zero."""
    gw, traj, fs = symmetric_run
    assert bool(traj.ok)
    y0 = traj.ys[0]
    inp = MeanUnderPoints(gw, y0[0], V, jnp.asarray(point_x(P)))
    r0, rdot0 = inp(0.0)
    two = simulate(
        heave2dof.vector_field,
        jnp.stack([r0, r0, rdot0, rdot0]),
        traj.ts[-1],
        args=(matched_two_dof(P, V), None, inp),
        saveat=traj.ts,
        outputs=heave2dof.outputs,
        rtol=1e-7,
        atol=1e-10,
    )
    keep = np.asarray(traj.ts) >= 1.0
    a6 = np.asarray(traj.outputs["cabin_vert_acc"])[keep]
    a2 = np.asarray(two.outputs["carbody_acc"])[keep]
    assert np.sqrt(np.mean((a6 - a2) ** 2)) < 0.01 * np.sqrt(np.mean(a2**2))  # measured 0.03 %
    bands = ride.third_octave_bands(1.0, 80.0)
    b6, b2 = band_rms_series(a6, fs, bands), band_rms_series(a2, fs, bands)
    np.testing.assert_allclose(b6 / b2, 1.0, atol=0.05)
    lat = np.asarray(traj.outputs["cabin_lat_acc"])
    assert np.max(np.abs(lat)) < 1e-9 * np.max(np.abs(a6))


def test_solver_failure_is_a_result_code_not_nan(symmetric_run):
    """A 60 mm step in one rail drives the gaps out of the force law: the solve fails (result
    code, ok False), the states after it are inf, never NaN."""
    gw, traj, fs = symmetric_run
    prof = gw.left
    step = prof.elevation + 0.06 * (prof.x > prof.x[0] + 12.0 + V * 2.0)
    bumpy = m.Guideway(eqx.tree_at(lambda q: q.elevation, prof, step), prof)
    bad = m.run(P, drives.ConstantSpeed(V, start=m.start_on(P, bumpy)), bumpy, t1=6.0,
                saveat=traj.ts, throw=False, max_steps=20_000)  # fmt: skip
    assert not bool(bad.ok)
    assert bad.result != diffrax.RESULTS.successful
    ys = np.asarray(bad.ys)
    assert not np.any(np.isnan(ys))
    assert np.all(np.isfinite(ys[0])) and np.all(np.isinf(ys[-1]))


def test_guideway_lookup_is_the_profiles_interpolant():
    prof = guideway.profiles.random_walk_modules(jax.random.key(1), 40.0, 0.05, 3e-3, 15.0)
    gw = m.Guideway(prof, prof)
    x = np.linspace(0.0, 40.0, 997)
    value, rate = gw.lookup("left", jnp.asarray(x), 20.0)
    np.testing.assert_allclose(value, prof.value(x), rtol=1e-13, atol=1e-17)
    np.testing.assert_allclose(rate, 20.0 * prof.slope(x), rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------------------------------------
# Stability
# ---------------------------------------------------------------------------------------------


def test_linearisation_matches_finite_differences():
    y0 = m.equilibrium(P, V)
    args = (P, drives.ConstantSpeed(V), None)
    A = np.asarray(m.linearize(P, V).A)
    h = 1e-7 * np.maximum(1.0, np.abs(np.asarray(y0)))
    for j in (2, 3, 4, 7, 9, 13):
        e = np.zeros(24)
        e[j] = h[j]
        fd = (
            np.asarray(m.vector_field(0.0, y0 + e, args))
            - np.asarray(m.vector_field(0.0, y0 - e, args))
        ) / (2 * h[j])
        np.testing.assert_allclose(A[:, j], fd, rtol=1e-5, atol=1e-5 * np.max(np.abs(A[:, j])))


def test_no_dof_unstable_in_cruise_with_motor_damping():
    lam = np.asarray(m.cruise_poles(P, V))
    assert float(P.thrust_b) == 20000.0 and lam.shape == (24,)
    assert np.max(lam.real) < -0.1  # every mode damped (max Re λ = -0.297 1/s)
    modes = m.modes(P, V)
    assert len(modes) == 12 and all(md["damping_ratio"] > 0.01 for md in modes)
    # the whole vehicle surging on the LSM (the heavier car body dominates its eigenvector)
    surge = [md for md in modes if md["dof"] == "carbody_x"]
    assert len(surge) == 1 and surge[0]["hz"] < 2.0
    assert surge[0]["damping_ratio"] > 0.1  # the motor damps the surge


def test_stability_check_detects_the_undamped_surge():
    """Without motor damping and with the car body's CG at the traction-link level (no
    surge-pitch coupling to borrow damping from), the surge mode grows (GA §5.2, Hurwitz)."""
    p = m.Params.ga_urban_maglev(thrust_b=0.0, carbody_height=0.01)
    lam = np.asarray(m.cruise_poles(p, V))
    assert np.max(lam.real) > 0
    grow = [md for md in m.modes(p, V) if md["real"] > 0]
    assert [md["dof"] for md in grow] == ["carbody_x"] and grow[0]["hz"] < 2.0


# ---------------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------------


def test_bad_inputs_raise_value_errors_naming_the_parameter():
    with pytest.raises(ValueError, match="speed"):
        drives.ConstantSpeed(-20.0)
    with pytest.raises(ValueError, match="v_cruise"):
        drives.TakeOff(v_cruise=-9.0)
    with pytest.raises(TypeError, match="args.excitation"):
        m.vector_field(0.0, m.equilibrium(P, V), (P, drives.ConstantSpeed(V), "level"))
    with pytest.raises(ValueError, match="t1 must be given"):
        m.run(P, drives.ConstantSpeed(V))  # a level guideway has no end
    with pytest.raises(ValueError, match=r"^v must"):
        m.equilibrium(P, -20.0)
    with pytest.raises(ValueError, match=r"^v = 0.5 m/s: no levitated equilibrium"):
        m.equilibrium(P, 0.5)
    with pytest.raises(ValueError, match="pad_x.*do not fit the vehicle length"):
        m.Params.ga_urban_maglev(pad_x=4.5)
    with pytest.raises(ValueError, match="pad_x.*overlap"):
        m.Params.ga_urban_maglev(pad_x=1.0)
    with pytest.raises(ValueError, match="rail_y"):
        m.Params.ga_urban_maglev(rail_y=1.5)
    with pytest.raises(ValueError, match="m_carbody"):
        m.Params.ga_urban_maglev(m_carbody=-1.0)
    with pytest.raises(ValueError, match="c_secondary"):
        m.Params.ga_urban_maglev(c_secondary=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="I_frame"):
        m.Params.ga_urban_maglev(I_frame=(1.0, 2.0))
    y = m.equilibrium(P, V)
    args = (P, drives.ConstantSpeed(V), None)
    with pytest.raises(ValueError, match="y: the gap .* front_left_1 .* outside"):
        m.vector_field(0.0, y.at[2].set(0.03), args)  # 55 mm clearance
    with pytest.raises(ValueError, match="y: the gap"):
        m.outputs(0.0, y.at[4].set(0.01), args)  # pitched: the front gaps close
    with pytest.raises(ValueError, match="y: the lateral LSM offset"):
        m.vector_field(0.0, y.at[1].set(0.06), args)
    with pytest.raises(ValueError, match="t1"):
        prof = guideway.profiles.random_walk_modules(jax.random.key(0), 30.0, 0.05, 3e-3, 15.0)
        gw = m.Guideway(prof, prof)
        m.run(P, drives.ConstantSpeed(V, start=m.start_on(P, gw)), gw, t1=5.0, n_save=3)


# ---------------------------------------------------------------------------------------------
# Take-off
# ---------------------------------------------------------------------------------------------


def quasi_static_liftoff_speed(p):
    """The speed [m/s] at which Halbach lift and LSM attraction at the wheels' contact gap carry
    the weight (bisection on the force laws)."""
    weight = float(p.mass * p.gravity)
    g = float(p.wheel_gap)

    def excess(v):
        return float(halbach.lift(p.halbach, g, v) + halbach.lsm_attraction(p.lsm, g)) - weight

    lo, hi = 0.1, 20.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if excess(mid) > 0 else (mid, hi)
    return 0.5 * (lo + hi)


def test_takeoff_lifts_off_when_the_levitation_carries_the_weight():
    """GA §5.4: accelerating at 1 m/s² from rest; the wheels clear when the speed reaches the
    quasi-static lift-off speed (the force laws at the wheels' contact gap), i.e. after about
    v_lo / (1 m/s²) — 3.3 s here, the paper's "about 2.9 s" with the LSM constant at 40 %."""
    traj = m.run(P, drives.TakeOff(), t1=5.0, n_save=501)
    assert bool(traj.ok)
    ts, wheel = np.asarray(traj.ts), np.asarray(traj.outputs["wheel"])
    weight = float(P.mass * P.gravity)
    assert wheel[10] > 0.7 * weight  # on the wheels at first (the LSM carries ~20 %)
    np.testing.assert_allclose(float(traj.outputs["lsm_lift"][10]) / (16500 * 9.80665), 0.2,
                               atol=0.02)  # fmt: skip
    off = ts[(wheel < 1.0) & (ts > 0.5)][0]
    assert abs(off - quasi_static_liftoff_speed(P) / 1.0) < 0.3
    assert 2.6 < off < 3.6
    assert np.all(np.asarray(traj.outputs["gap"])[-1] > float(P.wheel_gap))


@pytest.mark.slow
def test_vmap_over_seeds_matches_a_loop():
    """Independent rails per seed: the batched solve equals the per-seed solves (to the solver's
    tolerance: batched kernels round differently, so the adaptive steps differ slightly)."""
    ts = jnp.linspace(0.0, 3.0, 301)

    def one(key):
        kl, kr = jax.random.split(key)
        rail = lambda k: guideway.profiles.random_walk_modules(k, 100.0, 0.05, 3e-3, 15.0)  # noqa: E731
        gw = m.Guideway.seen_by_pads(P, rail(kl), rail(kr))
        drive = drives.ConstantSpeed(V, start=m.start_on(P, gw))
        traj = m.run(P, drive, gw, t1=3.0, saveat=ts, throw=False, max_steps=20_000)
        return traj.outputs["cabin_vert_acc"], traj.outputs["cabin_lat_acc"], traj.ok

    keys = jax.random.split(jax.random.key(7), 3)
    batched = jax.jit(jax.vmap(one))(keys)
    assert bool(np.all(batched[2]))
    for i in range(3):
        single = one(keys[i])
        for b, s in zip(batched[:2], single[:2], strict=True):
            np.testing.assert_allclose(b[i], s, rtol=0, atol=1e-4 * np.max(np.abs(s)))
    assert np.std(batched[1][0]) > 1e-5  # independent rails roll the car body
