"""Two coupled EMS cars in curves with an inter-car yaw damper (KIMM paper, docs/PAPERS.md §4): the
quasi-static lateral balance in the steady arc, the settled simulation against it, straight-track
rest and mirror symmetry, yaw-acceleration peaks at the curvature changes, the damper's effect,
gradients against finite differences, batching, bad input."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives
from maglev_jax.guideway import geometry as ge
from maglev_jax.magnets import ems
from maglev_jax.models import intercar_curving as ic
from maglev_jax.simulate import simulate

P = ic.Params.kimm_urban()
P0 = ic.Params.kimm_urban(damper=False)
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


def one_run(p, al, speed):
    return ic.run(p, drives.ConstantSpeed(speed), al, n_save=N_SAVE).outputs


@pytest.fixture(scope="module")
def runs():
    """Every case without and with the preset damper in one compiled, vmapped call (8 runs):
    ``runs[name]`` = outputs with a leading axis (damper off, on)."""
    als = jax.tree.map(lambda *a: jnp.stack(a), *(al for al, _ in CASES.values()))
    speeds = jnp.array([v for _, v in CASES.values()])
    both = jax.tree.map(lambda a, b: jnp.stack([a, b]), P0, P)
    per_case = jax.vmap(one_run, in_axes=(None, 0, 0))
    out = jax.jit(jax.vmap(per_case, in_axes=(0, None, None)))(both, als, speeds)
    out = jax.tree.map(np.asarray, out)  # (damper, case, time, ...)
    return {name: jax.tree.map(lambda a, k=k: a[:, k], out) for k, name in enumerate(CASES)}


# Quasi-static lateral balance --------------------------------------------------------------------


@pytest.mark.parametrize("radius", [60.0, 180.0])
def test_steady_arc_lateral_balance(radius):
    """Centrifugal force minus the cant component equals the sum of the EMS restoring forces
    (the acceptance balance), with the reference written from the radius, cant and speed alone."""
    al = ge.CompoundAlignment.kimm_curve(radius, arc_length=120.0)
    speed = ge.KIMM_TEST_SPEED[radius]
    drive = drives.ConstantSpeed(speed)
    kp = np.asarray(al.key_points())
    t = (0.5 * (kp[2] + kp[3]) + float(P.car_pitch) / 2) / speed  # train centred on the arc
    y = ic.quasi_static_state(P, drive, al, t)
    rates = ic.vector_field(t, y, (P, drive, al))
    for part in ("car", "bogie"):
        np.testing.assert_allclose(rates[part], 0.0, atol=1e-10)  # at rest in the track frame
    o = ic.outputs(t, y, (P, drive, al))
    mass = 2 * 1.8e4 + 8 * 2400.0
    psi = CANT[radius]
    balance = mass * (speed**2 / radius * math.cos(psi) - 9.80665 * math.sin(psi))
    np.testing.assert_allclose(float(jnp.sum(o["ems_lateral_force"])), balance, rtol=1e-6)
    assert balance > 0  # under-balanced: the magnets push the train towards the centre
    # every body carries its own share: each car's springs carry m_car·a_u
    np.testing.assert_allclose(o["lateral_acc"], balance / mass, rtol=1e-6)
    assert np.all(np.abs(o["lateral_gap"]) < ic.GAP_LIMIT)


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
    single = ic.run(P, drives.ConstantSpeed(speed), al, n_save=N_SAVE).outputs
    # the batched adaptive solve may accept other steps: agreement at the solver's tolerance
    for name, scale in (("yaw_acc", 0.03), ("lateral_gap", 3e-3)):
        np.testing.assert_allclose(runs["R180"][name][1], single[name], rtol=0, atol=1e-5 * scale)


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
    v = jnp.array([-1.0, -1e-4, 0.0, 1e-4, 1.0])
    f = ic.damper_force(P, v)
    np.testing.assert_allclose(f[1:4], float(P.damper_c) * v[1:4], rtol=1e-6)  # linear part
    np.testing.assert_allclose(f[jnp.array([0, 4])], [-2e4, 2e4], rtol=1e-12)  # saturated
    np.testing.assert_array_equal(ic.damper_force(P0, v), 0.0)


# Gradients and batching ---------------------------------------------------------------------------


def test_gradient_of_rms_yaw_matches_finite_differences():
    al = ge.CompoundAlignment.kimm_curve(180.0, arc_length=20.0)

    def rms_yaw(theta):
        p = eqx.tree_at(lambda q: (q.damper_c, q.damper_force_max), P, (theta[0], theta[1]))
        ya = ic.run(p, drives.ConstantSpeed(40 / 3.6), al, n_save=301, tail=10.0).outputs["yaw_acc"]
        return jnp.sqrt(jnp.mean(ya**2))

    theta = jnp.array([3e5, 8e3])
    value_and_grad = jax.jit(jax.value_and_grad(rms_yaw))
    _, g = value_and_grad(theta)
    for i, h in enumerate((3e3, 80.0)):
        e = jnp.zeros(2).at[i].set(h)
        fd = (value_and_grad(theta + e)[0] - value_and_grad(theta - e)[0]) / (2 * h)
        np.testing.assert_allclose(g[i], fd, rtol=2e-3, err_msg=f"theta[{i}]")
    assert g[1] != 0.0  # the saturation is active on this curve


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
    with pytest.raises(ValueError, match="damper_force_max"):
        ic.Params.kimm_urban(damper_force_max=0.0)
    with pytest.raises(ValueError, match="m_car"):
        ic.Params.kimm_urban(m_car=float("nan"))
    with pytest.raises(ValueError, match="bogie_offsets"):
        ic.Params.kimm_urban(bogie_offsets=(4.5, -4.5))
    with pytest.raises(ValueError, match="car_end"):
        ic.Params.kimm_urban(car_end=7.0)
    with pytest.raises(ValueError, match="w_m"):
        ic.Params.kimm_urban(magnet=ems.EMSMagnetParams.korea_urban(w_m=-0.01))
