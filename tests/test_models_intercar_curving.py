"""Two coupled EMS cars in curves with an inter-car yaw damper (KIMM paper, docs/PAPERS.md §4): the
quasi-static lateral and vertical balance in the steady arc with and without the levitation loops,
the settled simulation against it, the levitated model's reduction to the held-gap one as the gap
loops stiffen, straight-track rest and mirror symmetry, yaw-acceleration peaks at the curvature
changes, the damper's effect and its Fig. 4 curve, gradients against finite differences,
batching, bad input. The batched runs use the held-gap reduction (``levitation=False``): the
levitated model's 32 gap loops need a few thousand solver steps more per second of travel."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives
from maglev_jax.guideway import geometry as ge
from maglev_jax.guideway import spectra
from maglev_jax.guideway.profiles import synthesize
from maglev_jax.magnets import ems
from maglev_jax.models import intercar_curving as ic
from maglev_jax.simulate import simulate

P = ic.Params.kimm_urban(levitation=False)  # the held-gap reduction
P0 = ic.Params.kimm_urban(damper=False, levitation=False)
PL = ic.Params.kimm_urban()  # with the levitation loops (the default)
CANT = {60.0: math.radians(2.0), 180.0: math.radians(2.5)}


def change_points(al):
    """Element boundaries where κ or dκ/ds really changes (numpy, independent of the model)."""
    kp = np.asarray(al.key_points())
    eps = 1e-6
    before = np.asarray(al.curvature(kp - eps)), np.asarray(al.curvature_rate(kp - eps))
    after = np.asarray(al.curvature(kp + eps)), np.asarray(al.curvature_rate(kp + eps))
    changed = (np.abs(after[0] - before[0]) > 1e-9) | (np.abs(after[1] - before[1]) > 1e-12)
    return kp[changed]


STRAIGHT = ge.CompoundAlignment(*(np.array(v, float) for v in ([30, 24, 50, 24], [0] * 4,
                                  [0] * 4, [0] * 4, [0] * 4)))  # fmt: skip
CASES = {  # name: (alignment, speed); four elements each, so that they stack for vmap
    "R60": (ge.CompoundAlignment.kimm_curve(60.0), ge.KIMM_TEST_SPEED[60.0]),
    "R180": (ge.CompoundAlignment.kimm_curve(180.0), ge.KIMM_TEST_SPEED[180.0]),
    "R60 right": (ge.CompoundAlignment.kimm_curve(60.0, turn="right"), ge.KIMM_TEST_SPEED[60.0]),
    "straight": (STRAIGHT, ge.KIMM_TEST_SPEED[180.0]),
}
N_SAVE = 1201
C_AIR_Y = 1.7e3  # N·s/m, damped lateral air springs for the batched runs


def one_run(p, al, speed):
    return ic.run(p, drives.ConstantSpeed(speed), al, n_save=N_SAVE).outputs


@pytest.fixture(scope="module")
def runs():
    """Every case without and with the preset damper in one compiled, vmapped call (8 runs) of the
    held-gap model with damped lateral air springs (c_air_y = 1.7e3 N·s/m, the EMS switch
    model's value: without it the lateral modes ring on and the peaks blur; the default
    undamped springs are the study's): ``runs[name]`` = outputs with a leading axis (damper
    off, on)."""
    als = jax.tree.map(lambda *a: jnp.stack(a), *(al for al, _ in CASES.values()))
    speeds = jnp.array([v for _, v in CASES.values()])
    both = jax.tree.map(lambda a, b: jnp.stack([a, b]), P0.replace(c_air_y=C_AIR_Y),
                        P.replace(c_air_y=C_AIR_Y))  # fmt: skip
    per_case = jax.vmap(one_run, in_axes=(None, 0, 0))
    out = jax.jit(jax.vmap(per_case, in_axes=(0, None, None)))(both, als, speeds)
    out = jax.tree.map(np.asarray, out)  # (damper, case, time, ...)
    return {name: jax.tree.map(lambda a, k=k: a[:, k], out) for k, name in enumerate(CASES)}


# Quasi-static lateral balance --------------------------------------------------------------------


@pytest.mark.parametrize("levitated", [False, True], ids=["held", "levitated"])
@pytest.mark.parametrize("radius", [60.0, 180.0])
def test_steady_arc_balance(radius, levitated):
    """Centrifugal force minus the cant component equals the sum of the EMS lateral forces (the
    acceptance balance) and the track-normal load the sum of their vertical forces, with the
    references written from the radius, cant and speed alone; with the levitation loops every
    gap stays within the controller's band and the roll moves load to the outer (right-hand)
    magnets."""
    p = PL if levitated else P
    al = ge.CompoundAlignment.kimm_curve(radius, arc_length=120.0)
    speed = ge.KIMM_TEST_SPEED[radius]
    drive = drives.ConstantSpeed(speed)
    kp = np.asarray(al.key_points())
    t = (0.5 * (kp[2] + kp[3]) + float(p.car_pitch) / 2) / speed  # train centred on the arc
    y = ic.quasi_static_state(p, drive, al, t)
    assert set(y) == set(ic.state_names(p))
    rates = ic.vector_field(t, y, (p, drive, al))
    rest = {"car": 3, "bogie": 2, "car_vertical": 2, "module": 2}  # rates after the positions
    for part, k in rest.items():
        if part in rates:
            np.testing.assert_allclose(rates[part][:, k:], 0.0, atol=1e-9, err_msg=part)
    if levitated:  # flux and observer at rest
        np.testing.assert_allclose(rates["ems"], 0.0, atol=1e-9)
    o = ic.outputs(t, y, (p, drive, al))
    mass = 2 * 1.8e4 + 8 * 2400.0
    psi = CANT[radius]
    balance = mass * (speed**2 / radius * math.cos(psi) - 9.80665 * math.sin(psi))
    np.testing.assert_allclose(float(jnp.sum(o["ems_lateral_force"])), balance, rtol=1e-6)
    assert balance > 0  # under-balanced: the magnets push the train towards the centre
    # every body carries its own share: each car's springs carry m_car·a_u
    np.testing.assert_allclose(o["lateral_acc"], balance / mass, rtol=1e-6)
    assert np.all(np.abs(o["lateral_gap"]) < ic.GAP_LIMIT)
    normal = mass * (9.80665 * math.cos(psi) + speed**2 / radius * math.sin(psi))
    np.testing.assert_allclose(float(jnp.sum(o["ems_vertical_force"])), normal, rtol=1e-6)
    gap = np.asarray(o["vertical_gap"])
    if levitated:
        assert np.all(np.abs(gap - 0.008) <= ic.VERTICAL_GAP_BAND), gap
        fz = np.asarray(o["ems_vertical_force"])  # (8, 4): LF, LR, RF, RR
        assert np.all(fz[:, 2:] > fz[:, :2])  # the outer magnets carry the roll's load transfer
        assert np.all(np.asarray(o["current"])[:, 2:] > np.asarray(o["current"])[:, :2])
    else:
        np.testing.assert_array_equal(gap, 0.008)


def test_levitated_initial_state_is_the_rest_state():
    """On the level tangent the levitated train starts in equilibrium: every rate vanishes, the
    gaps sit at z0 and the magnets carry the weight (independent sum of the masses)."""
    al = ge.CompoundAlignment.straight()
    drive = drives.ConstantSpeed(10.0)
    y = ic.initial_state(PL, drive, al)
    f = ic.vector_field(0.0, y, (PL, drive, al))
    for part, v in f.items():
        np.testing.assert_allclose(v, 0.0, atol=1e-9, err_msg=part)
    o = ic.outputs(0.0, y, (PL, drive, al))
    np.testing.assert_allclose(o["vertical_gap"], 0.008, rtol=1e-12)
    weight = (2 * 1.8e4 + 8 * 2400.0) * 9.80665
    np.testing.assert_allclose(float(jnp.sum(o["ems_vertical_force"])), weight, rtol=1e-9)


def test_stiff_gap_loops_reduce_to_the_held_model():
    """Scaling the gap controller's gain G (volts per metre) up makes the levitated model's lateral
    response converge to the held-gap reduction's on a short R180 run: the differences fall with
    G and the gap swing shrinks."""
    al = ge.CompoundAlignment.kimm_curve(180.0, arc_length=20.0)
    drive = drives.ConstantSpeed(ge.KIMM_TEST_SPEED[180.0])
    t1 = 6.0  # through the entry clothoid, the arc and into the exit clothoid

    @jax.jit
    def levitated(gain):
        ctrl = PL.controller.replace(volts_per_metre=gain)
        return ic.run(PL.replace(controller=ctrl), drive, al, t1=t1, n_save=301).outputs

    held = ic.run(P, drive, al, t1=t1, n_save=301).outputs
    diffs, swings = [], []
    for gain in (1e3, 4e3, 1.6e4):
        o = levitated(gain)
        diffs.append([float(np.abs(o[k] - held[k]).max() / np.abs(held[k]).max())
                      for k in ("lateral_gap", "lateral_acc_floor", "yaw_acc")])  # fmt: skip
        swings.append(float(np.ptp(o["vertical_gap"])))
    diffs = np.array(diffs)
    assert np.all(np.diff(diffs[:, :2], axis=0) < 0), diffs  # converging
    assert np.all(diffs[-1] < 1e-3) and np.all(diffs < 1e-2), diffs
    assert swings[0] > 2 * swings[1] > 4 * swings[2] > 0, swings


@pytest.mark.slow  # about 5 s (its own compiled solve at tight tolerances)
def test_simulation_settles_to_the_quasi_static_state():
    """Run in from the tangent onto a long arc: the gaps at mid-arc match the Newton solution."""
    al = ge.CompoundAlignment.kimm_curve(180.0, arc_length=200.0)
    speed = ge.KIMM_TEST_SPEED[180.0]
    drive = drives.ConstantSpeed(speed)
    kp = np.asarray(al.key_points())
    t = (0.5 * (kp[2] + kp[3]) + float(P.car_pitch) / 2) / speed
    tr = simulate(ic.vector_field, ic.initial_state(P, drive, al), t, args=(P, drive, al),
                  saveat=jnp.array([t]), outputs=ic.outputs, rtol=1e-8, atol=1e-11,
                  max_steps=50_000, jump_ts=ic.jump_times(P, drive, al))  # fmt: skip
    want = ic.outputs(t, ic.quasi_static_state(P, drive, al, t), (P, drive, al))
    np.testing.assert_allclose(tr.outputs["lateral_gap"][-1], want["lateral_gap"], atol=2e-5)
    np.testing.assert_allclose(tr.outputs["yaw_rate"][-1], speed / 180.0, rtol=1e-4)


def test_ems_lateral_stiffness_is_eq_11_linearised():
    """A small offset of every magnet gives F = −2W·Δy/(π w_m + 2 z0) per bogie: eq. 11 of paper
    5 linearised, F_res ≈ −F_em·2Δy/(π w_m), with the current that makes eq. 10's vertical force
    F_em·(1 + 2z0/(π w_m)) carry the bogie's load W."""
    al = ge.CompoundAlignment.straight()
    drive = drives.ConstantSpeed(10.0)
    y = ic.initial_state(P, drive, al)
    dy = 1e-5
    y["bogie"] = y["bogie"].at[:, 0].set(dy)
    o = ic.outputs(0.0, y, (P, drive, al))
    w = (2400.0 + 1.8e4 / 4) * float(P.gravity)
    k = 2 * w / (math.pi * ic.POLE_WIDTH + 2 * 0.008)
    np.testing.assert_allclose(o["ems_lateral_force"], -k * dy, rtol=1e-6)
    np.testing.assert_allclose(o["lateral_gap"], dy, rtol=1e-12)


# Symmetries ---------------------------------------------------------------------------------------


def test_straight_track_gives_no_lateral_motion(runs):
    o = runs["straight"]
    for name in ("yaw_acc", "lateral_gap", "lateral_acc_floor", "roll", "damper_force"):
        np.testing.assert_array_equal(o[name], 0.0, err_msg=name)


def test_mirrored_curve_mirrors_the_response(runs):
    left, right = runs["R60"], runs["R60 right"]
    np.testing.assert_array_equal(right["car_position"], left["car_position"])
    for name in ("yaw_acc", "lateral_gap", "lateral_acc_floor", "roll", "damper_force"):
        a = left[name]
        np.testing.assert_allclose(right[name], -a, atol=1e-9 * np.max(np.abs(a)), err_msg=name)


def test_vmapped_runs_match_a_single_run(runs):
    al, speed = CASES["R180"]
    single = ic.run(P.replace(c_air_y=C_AIR_Y), drives.ConstantSpeed(speed), al,
                    n_save=N_SAVE).outputs  # fmt: skip
    # the batched adaptive solve may accept other steps: agreement at the solver's tolerance
    for name, scale in (("yaw_acc", 0.03), ("lateral_gap", 3e-3)):
        np.testing.assert_allclose(runs["R180"][name][1], single[name], rtol=0, atol=1e-5 * scale)


def test_alignment_irregularity_excites_the_lateral_plane_antisymmetrically():
    """On a straight track a seeded alignment irregularity moves the train sideways; the mirrored
    irregularity gives the mirrored response, and the held-gap model ignores the elevation."""
    al = STRAIGHT
    prof = synthesize(jax.random.key(3), spectra.german, 240.0, 0.25, x0=-40.0,
                      omega_min=0.2, omega_max=2.0, alignment=spectra.german)  # fmt: skip
    mirrored = eqx.tree_at(lambda q: q.alignment, prof, -prof.alignment)
    no_elev = eqx.tree_at(lambda q: q.elevation, prof, 0.0 * prof.elevation)
    drive = drives.ConstantSpeed(ge.KIMM_TEST_SPEED[180.0])
    o = [ic.run(P, drive, ic.Track(al, q), t1=8.0, n_save=201).outputs
         for q in (prof, mirrored, no_elev)]  # fmt: skip
    assert np.abs(o[0]["lateral_gap"]).max() > 1e-4
    for name in ("yaw_acc", "lateral_gap", "lateral_acc_floor"):
        a = o[0][name]
        np.testing.assert_allclose(o[1][name], -a, atol=1e-6 * np.abs(a).max(), err_msg=name)
        np.testing.assert_allclose(o[2][name], a, atol=1e-6 * np.abs(a).max(), err_msg=name)


# The KIMM runs ------------------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [60.0, 180.0])
def test_yaw_acceleration_peaks_sit_at_the_curvature_changes(runs, radius):
    """The positive peak (entering) and the negative peak (leaving) of each car's yaw
    acceleration lie (in car-centre position) within the car's bogie spread (±4.5 m) plus one
    yaw-mode quarter period of travel after a curvature change — one the car itself passes, or,
    with the damper coupling the cars, one the other car passes; far from them (> 20 m) the yaw
    acceleration is small."""
    al, speed = CASES[f"R{radius:.0f}"]
    o = runs[f"R{radius:.0f}"]
    cp = change_points(al)
    assert len(cp) == 4
    window_after = 4.5 + speed * 0.3  # quarter of the 1.2 s car-yaw period
    pitch = float(P.car_pitch)
    for damped in (0, 1):
        for car in (0, 1):
            own = cp
            other = cp + pitch if car == 0 else cp - pitch  # car position as the other passes
            near = np.concatenate([own, other]) if damped else own
            s = o["car_position"][damped, :, car]
            a = np.abs(o["yaw_acc"][damped, :, car])
            peak = a.max()
            signed = o["yaw_acc"][damped, :, car]
            for j in (np.argmax(signed), np.argmin(signed)):
                assert abs(signed[j]) > 0.5 * peak
                d = s[j] - near
                assert np.any((d > -4.5) & (d < window_after)), (radius, damped, car, s[j], near)
            far = np.min(np.abs(s[:, None] - near[None, :]), axis=1) > 20.0
            assert a[far].max() < 0.25 * peak
        # the global peak is near the curve's entry or exit, where κ changes
        assert a.max() > 0.5 * speed**2 * np.max(np.abs(al.curvature_steps())) / 9.0


@pytest.mark.parametrize("radius", [60.0, 180.0])
def test_damper_lowers_peak_and_rms_yaw_and_keeps_the_gap(runs, radius):
    o = runs[f"R{radius:.0f}"]
    ya = o["yaw_acc"]  # (damper off/on, time, car)
    peak = np.abs(ya).max(axis=(1, 2))
    rms = np.sqrt(np.mean(ya**2, axis=(1, 2)))
    assert peak[1] < 0.97 * peak[0], peak
    assert rms[1] < 0.99 * rms[0], rms
    gap = np.abs(o["lateral_gap"]).max(axis=(1, 2))
    assert np.all(gap < ic.GAP_LIMIT) and np.all(gap > 1e-3)
    assert np.all(o["damper_force"][0] == 0.0) and np.abs(o["damper_force"][1]).max() > 1e3


def test_damper_force_law():
    """The Fig. 4 shape: slope c1 below the knee, c2 above it, the knee force c1·v_k to within the
    rounding, odd; no force without the damper; gradients in the three coefficients against
    central differences."""
    c1, c2, vk = float(P.damper_c), float(P.damper_c_blowoff), float(P.damper_knee_velocity)
    slope = jax.vmap(jax.grad(lambda v: ic.damper_force(P, v)))
    np.testing.assert_allclose(slope(jnp.array([0.0, 0.3 * vk, -0.3 * vk])), c1, rtol=1e-6)
    np.testing.assert_allclose(slope(jnp.array([2 * vk, -3 * vk])), c2, rtol=1e-6)
    v = jnp.array([-2 * vk, -vk, vk, 2 * vk])
    f = ic.damper_force(P, v)
    # at the knee the rounded clip is 1 − (ln 2 − softplus(−2/δ))·δ below the corner
    corner = c1 * vk - (c1 - c2) * vk * math.log(2.0) * ic.KNEE_ROUNDING
    np.testing.assert_allclose(f[2], corner, rtol=1e-9)
    np.testing.assert_allclose(f[3], c1 * vk + c2 * vk, rtol=1e-6)  # on the c2 branch
    np.testing.assert_allclose(f[:2], -f[2:][::-1], rtol=1e-12)  # odd
    np.testing.assert_array_equal(ic.damper_force(P0, v), 0.0)

    def force(theta, v):
        q = P.replace(damper_c=theta[0], damper_c_blowoff=theta[1],
                      damper_knee_velocity=theta[2])  # fmt: skip
        return ic.damper_force(q, v)

    theta = jnp.array([c1, c2, vk])
    for x in (0.7 * vk, 1.02 * vk, 1.5 * vk):
        g = jax.grad(force)(theta, x)
        for i in range(3):
            h = 1e-5 * float(theta[i])
            e = jnp.zeros(3).at[i].set(h)
            fd = (force(theta + e, x) - force(theta - e, x)) / (2 * h)
            np.testing.assert_allclose(g[i], fd, rtol=1e-5, atol=1e-9 * c1 * vk / theta[i])


# Gradients and batching ---------------------------------------------------------------------------


def test_gradient_of_rms_yaw_matches_finite_differences():
    al = ge.CompoundAlignment.kimm_curve(180.0, arc_length=20.0)

    def rms_yaw(theta):
        p = eqx.tree_at(lambda q: (q.damper_c, q.damper_c_blowoff, q.damper_knee_velocity), P,
                        (theta[0], theta[1], theta[2]))  # fmt: skip
        tr = ic.run(p, drives.ConstantSpeed(40 / 3.6), al, n_save=301, tail=10.0, rtol=1e-9,
                    atol=1e-11)  # fmt: skip
        return jnp.sqrt(jnp.mean(tr.outputs["yaw_acc"] ** 2))

    theta = jnp.array([3e5, 1e5, 0.01])  # a low knee: this curve's damper rates pass it
    value_and_grad = jax.jit(jax.value_and_grad(rms_yaw))
    _, g = value_and_grad(theta)
    for i in range(3):
        h = 2e-3 * float(theta[i])
        e = jnp.zeros(3).at[i].set(h)
        fd = (value_and_grad(theta + e)[0] - value_and_grad(theta - e)[0]) / (2 * h)
        np.testing.assert_allclose(g[i], fd, rtol=2e-3, err_msg=f"theta[{i}]")
    assert g[1] != 0.0 and g[2] != 0.0  # the relief branch is active on this curve


# Bad input ----------------------------------------------------------------------------------------


def test_bad_input():
    al = ge.CompoundAlignment.kimm_curve(180.0)
    with pytest.raises(ValueError, match="speed"):
        ic.run(P, drives.Standing(), al)
    with pytest.raises(ValueError, match="speed"):
        drives.ConstantSpeed(-3.0)
    with pytest.raises(TypeError, match="args.excitation"):
        ic.run(P, drives.ConstantSpeed(10.0), None)
    with pytest.raises(ValueError, match="radius"):
        ge.CompoundAlignment.curve(-60.0, arc_length=50.0)
    with pytest.raises(ValueError, match="longer than the curve allows"):
        ge.CompoundAlignment.curve(180.0, deflection=0.1, transition_length=30.0)
    with pytest.raises(ValueError, match="damper_c"):
        ic.Params.kimm_urban(damper_c=-1.0)
    with pytest.raises(ValueError, match="damper_c_blowoff must be at most damper_c"):
        ic.Params.kimm_urban(damper_c_blowoff=4e5)
    with pytest.raises(ValueError, match="damper_knee_velocity"):
        ic.Params.kimm_urban(damper_knee_velocity=0.0)
    with pytest.raises(TypeError, match="levitation must be a bool"):
        ic.Params.kimm_urban(levitation=1)
    with pytest.raises(ValueError, match="c_air_y"):
        ic.Params.kimm_urban(c_air_y=-1.0)
    # an irregularity that stops short of the run's end
    short = synthesize(jax.random.key(0), spectra.german, 100.0, 0.5, x0=-30.0)
    with pytest.raises(ValueError, match="excitation.irregularity must cover"):
        ic.run(P, drives.ConstantSpeed(10.0), ic.Track(al, short))
    with pytest.raises(ValueError, match="m_car"):
        ic.Params.kimm_urban(m_car=float("nan"))
    with pytest.raises(ValueError, match="bogie_offsets"):
        ic.Params.kimm_urban(bogie_offsets=(4.5, -4.5))
    with pytest.raises(ValueError, match="car_end"):
        ic.Params.kimm_urban(car_end=7.0)
    with pytest.raises(ValueError, match="w_m"):
        ic.Params.kimm_urban(magnet=ems.EMSMagnetParams.korea_urban(w_m=-0.01))
