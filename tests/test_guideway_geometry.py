"""Tests for maglev_jax.guideway.geometry: the compound alignment (tangent/clothoid/arc curves
with cant, compound arcs), the segmented switch with knees, and chord offsets."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate, special

from maglev_jax.constants import STANDARD_GRAVITY
from maglev_jax.guideway import geometry as ge

KNEE = math.radians(2.3)


def quad(f, a, b, points=None, epsabs=1e-14):
    val, _ = integrate.quad(f, a, b, limit=500, epsabs=epsabs, epsrel=1e-13, points=points)
    return val


def heading_reference(R, lt, la, s1, s):
    """The left-turn alignment's heading written independently (piecewise, plain Python)."""
    s2, s3, s4 = s1 + lt, s1 + lt + la, s1 + 2 * lt + la
    if s <= s1:
        return 0.0
    if s <= s2:
        return (s - s1) ** 2 / (2 * lt * R)
    if s <= s3:
        return lt / (2 * R) + (s - s2) / R
    if s <= s4:
        u = s - s3
        return (lt / 2 + la + u - u**2 / (2 * lt)) / R
    return (lt + la) / R


@pytest.fixture(scope="module")
def curve():
    return ge.CompoundAlignment.clothoid_curve(
        radius=60.0, transition_length=24.0, arc_length=40.0, entry_tangent=10.0,
        arc_cant=math.radians(2.0),
    )  # fmt: skip


@pytest.fixture(scope="module")
def switch():
    return ge.SegmentedSwitch.korea_urban()


# Clothoid curve: curvature, heading, position-----------------------------------------------------


def test_key_points_and_total_angle(curve):
    # s = 0 (start of the entry tangent), TS, SC, CS, ST
    np.testing.assert_allclose(
        curve.key_points(), [0.0, 10.0, 34.0, 74.0, 98.0], rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(curve.length, 98.0)
    np.testing.assert_allclose(curve.total_angle(), (24.0 + 40.0) / 60.0, rtol=1e-14)
    # heading after the curve equals the total angle; right turn mirrors it
    np.testing.assert_allclose(curve.heading(150.0), curve.total_angle(), rtol=1e-14)
    right = ge.CompoundAlignment.clothoid_curve(60.0, 24.0, 40.0, 10.0, turn="right")
    np.testing.assert_allclose(right.heading(150.0), -curve.total_angle(), rtol=1e-14)
    np.testing.assert_allclose(right.y(120.0), -curve.y(120.0), rtol=1e-13)


def test_clothoid_curvature_linear_and_arc_radius(curve):
    R, lt = 60.0, 24.0
    s_in = np.linspace(10.0, 34.0, 13)
    np.testing.assert_allclose(curve.curvature(s_in), (s_in - 10.0) / (lt * R), atol=1e-15)
    s_out = np.linspace(74.0, 98.0, 13)
    np.testing.assert_allclose(curve.curvature(s_out), (98.0 - s_out) / (lt * R), atol=1e-15)
    # linear: vanishing second differences inside each transition
    k = np.asarray(curve.curvature(np.linspace(11.0, 33.0, 23)))
    assert np.max(np.abs(np.diff(k, 2))) < 1e-15
    # arc: constant curvature 1/R; tangents: zero
    np.testing.assert_allclose(curve.curvature(np.linspace(34.0, 74.0, 9)), 1.0 / R, rtol=1e-14)
    np.testing.assert_array_equal(curve.curvature(np.array([-5.0, 0.0, 9.9, 98.0, 200.0])), 0.0)
    # dκ/ds: ±1/(L_t R) on the transitions
    rate = np.asarray(curve.curvature_rate(np.array([5.0, 20.0, 50.0, 80.0, 120.0])))
    np.testing.assert_allclose(rate, np.array([0, 1, 0, -1, 0]) / (lt * R), atol=1e-18)


def test_arc_points_lie_on_a_circle_of_radius_R(curve):
    s = np.linspace(34.0, 74.0, 11)
    x, y = (np.asarray(v) for v in curve.position(s))
    th = np.asarray(curve.heading(s))
    cx, cy = x - 60.0 * np.sin(th), y + 60.0 * np.cos(th)  # centre: R along the left normal
    np.testing.assert_allclose(cx, cx[0], atol=1e-10)
    np.testing.assert_allclose(cy, cy[0], atol=1e-10)
    np.testing.assert_allclose(np.hypot(x - cx[0], y - cy[0]), 60.0, rtol=1e-12)


def test_heading_is_the_integral_of_curvature(curve):
    kappa = lambda u: float(curve.curvature(u))  # noqa: E731
    pts = [10.0, 34.0, 74.0, 98.0]
    for s in (5.0, 22.0, 34.0, 50.0, 80.0, 97.0, 130.0):
        ref = quad(kappa, 0.0, s, points=[p for p in pts if p < s])
        np.testing.assert_allclose(curve.heading(s), ref, rtol=1e-11, atol=1e-13)
    s = jnp.linspace(-5.0, 130.0, 271)
    np.testing.assert_allclose(jax.vmap(jax.grad(curve.heading))(s), curve.curvature(s), atol=1e-14)


def test_position_is_the_integral_of_the_heading(curve):
    pts = [10.0, 34.0, 74.0, 98.0]
    theta = lambda u: heading_reference(60.0, 24.0, 40.0, 10.0, u)  # noqa: E731
    np.testing.assert_allclose(
        curve.heading(np.linspace(-5, 130, 28)),
        [theta(u) for u in np.linspace(-5, 130, 28)], rtol=1e-14, atol=1e-15,
    )  # fmt: skip
    for s in (22.0, 50.0, 80.0, 130.0):
        inner = [p for p in pts if p < s]
        y_ref = quad(lambda u: math.sin(theta(u)), 0.0, s, points=inner)
        x_ref = quad(lambda u: math.cos(theta(u)), 0.0, s, points=inner)
        np.testing.assert_allclose(curve.y(s), y_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(curve.x(s), x_ref, rtol=1e-12, atol=1e-12)
    # dy/ds = sin θ and dx/ds = cos θ everywhere, by autodiff of the quadrature
    s = jnp.linspace(-5.0, 130.0, 271)
    tangent = jax.jit(jax.vmap(jax.jacfwd(lambda al, u: jnp.stack(al.position(u)), 1), (None, 0)))
    th = curve.heading(s)
    np.testing.assert_allclose(
        tangent(curve, s), jnp.stack([jnp.cos(th), jnp.sin(th)], -1), atol=1e-12
    )
    # the entry tangent is the x-axis
    np.testing.assert_allclose(curve.position(np.array([-3.0, 7.0])), [[-3.0, 7.0], [0.0, 0.0]])


def test_entry_clothoid_matches_the_fresnel_integrals(curve):
    # clothoid κ = u/A², A² = R L_t: x = A√π C(u/(A√π)), y = A√π S(u/(A√π)) (exact reference)
    a_sqrt_pi = math.sqrt(60.0 * 24.0 * math.pi)
    u = np.linspace(0.0, 24.0, 9)
    S, C = special.fresnel(u / a_sqrt_pi)
    x, y = curve.position(10.0 + u)
    np.testing.assert_allclose(np.asarray(x) - 10.0, a_sqrt_pi * C, rtol=0, atol=1e-12)
    np.testing.assert_allclose(y, a_sqrt_pi * S, rtol=0, atol=1e-12)
    # the classic small-angle clothoid offset at SC: y ≈ L_t²/(6R) (1 − θ²/14), θ = L_t/(2R)
    th = 24.0 / 120.0
    np.testing.assert_allclose(curve.y(34.0), 24.0**2 / 360.0 * (1 - th**2 / 14), rtol=1e-4)


def test_long_arc_stays_accurate():
    # a 270° arc (element heading change 4.7 rad): the per-element rule still matches quad
    loop = ge.CompoundAlignment.clothoid_curve(
        radius=30.0, transition_length=15.0, arc_length=1.5 * math.pi * 30.0
    )
    s_end = float(loop.length) + 5.0
    s1, s2, s3, s4 = (float(p) for p in loop.key_points())
    pts = [s1, s2, *np.linspace(s2, s3, 7)[1:-1], s3, s4]
    theta = lambda u: heading_reference(30.0, 15.0, 1.5 * math.pi * 30.0, 0.0, u)  # noqa: E731
    y_ref = quad(lambda u: math.sin(theta(u)), 0.0, s_end, pts, epsabs=1e-11)
    x_ref = quad(lambda u: math.cos(theta(u)), 0.0, s_end, pts, epsabs=1e-11)
    np.testing.assert_allclose(loop.position(s_end), [x_ref, y_ref], rtol=1e-12, atol=1e-11)
    # three full turns (6π rad in one element) against the circle's closed form on the arc
    R = 10.0
    coil = ge.CompoundAlignment.clothoid_curve(
        radius=R, transition_length=15.0, arc_length=6 * math.pi * R
    )
    s_sc, s_cs = (float(p) for p in coil.key_points()[1:3])
    s = np.linspace(s_sc, s_cs, 41)
    th, th0 = np.asarray(coil.heading(s)), float(coil.heading(s_sc))
    x0, y0 = (float(v) for v in coil.position(s_sc))
    x, y = coil.position(s)
    np.testing.assert_allclose(y, y0 + R * (math.cos(th0) - np.cos(th)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, x0 + R * (np.sin(th) - math.sin(th0)), rtol=0, atol=1e-12)


def test_alignment_is_symmetric_about_the_arc_middle(curve):
    mid = 54.0
    u = np.linspace(0.0, 60.0, 13)
    np.testing.assert_allclose(
        curve.heading(mid + u) + curve.heading(mid - u), 2 * curve.heading(mid), atol=1e-14
    )
    np.testing.assert_allclose(curve.curvature(mid + u), curve.curvature(mid - u), atol=1e-15)


def test_cant_ramps_with_the_clothoid(curve):
    psi = math.radians(2.0)
    s = np.array([0.0, 10.0, 16.0, 22.0, 34.0, 60.0, 74.0, 86.0, 98.0, 110.0])
    want = psi * np.array([0, 0, 0.25, 0.5, 1, 1, 1, 0.5, 0, 0])
    np.testing.assert_allclose(curve.cant(s), want, atol=1e-15)
    s = np.linspace(-5.0, 120.0, 101)
    np.testing.assert_allclose(curve.cant(s), psi * 60.0 * np.abs(curve.curvature(s)), atol=1e-15)


def test_unbalanced_acceleration_on_the_kimm_arcs():
    for radius, cant_deg in ((60.0, 2.0), (180.0, 2.5)):
        al = ge.CompoundAlignment.kimm_curve(radius)
        v = ge.KIMM_TEST_SPEED[radius]
        s_arc = float(al.key_points()[2]) + 1.0  # 1 m into the arc (after tangent, transition)
        psi = math.radians(cant_deg)
        want = v**2 / radius * math.cos(psi) - STANDARD_GRAVITY * math.sin(psi)
        np.testing.assert_allclose(al.unbalanced_acceleration(s_arc, v), want, rtol=1e-13)
        assert 0.1 < want < 0.3  # 0.17 and 0.26 m/s²: mostly balanced by the cant
        np.testing.assert_allclose(al.unbalanced_acceleration(0.0, v), 0.0, atol=1e-15)


def test_gradients_with_respect_to_parameters_match_finite_differences(curve):
    def y_end(radius, lt):
        al = ge.CompoundAlignment.clothoid_curve(radius, lt, 40.0, 10.0)
        return al.y(120.0)

    g = jax.grad(y_end, argnums=(0, 1))(60.0, 24.0)
    h = 1e-5
    fd_r = (y_end(60.0 + h, 24.0) - y_end(60.0 - h, 24.0)) / (2 * h)
    fd_l = (y_end(60.0, 24.0 + h) - y_end(60.0, 24.0 - h)) / (2 * h)
    np.testing.assert_allclose(g[0], fd_r, rtol=1e-7)
    np.testing.assert_allclose(g[1], fd_l, rtol=1e-7)
    # jit and vmap over parameters agree with eager calls
    radii = jnp.array([60.0, 120.0, 180.0])
    clothoid_curve = ge.CompoundAlignment.clothoid_curve
    batched = jax.jit(jax.vmap(lambda r: clothoid_curve(r, 24.0, 40.0, 10.0).y(120.0)))(radii)
    np.testing.assert_allclose(
        batched, [clothoid_curve(float(r), 24.0, 40.0, 10.0).y(120.0) for r in radii], rtol=1e-13
    )


def test_kimm_presets():
    # 180 m: 30 m tangent, 30 m clothoid to 1/180 m⁻¹, 50 m arc, 30 m clothoid; 2.5° cant
    al = ge.CompoundAlignment.kimm_curve()
    np.testing.assert_allclose(al.lengths, [30.0, 30.0, 50.0, 30.0])
    np.testing.assert_allclose(al.curvature_end, [0.0, 1 / 180, 1 / 180, 0.0], rtol=1e-14)
    np.testing.assert_allclose(al.cant_end, math.radians(2.5) * np.array([0, 1, 1, 0]))
    # 60 m: 24 m easement arcs of 200 m (the paper's compound entry), 2° cant
    al60 = ge.CompoundAlignment.kimm_curve(60.0)
    np.testing.assert_allclose(al60.lengths, [30.0, 24.0, 50.0, 24.0])
    np.testing.assert_allclose(al60.curvature_start, [0.0, 1 / 200, 1 / 60, 1 / 200], rtol=1e-14)
    np.testing.assert_allclose(al60.cant_end, math.radians(2.0) * np.array([0, 1, 1, 0]))
    # the 60 m curve's easement arcs keep the 180 m curve's cant gradient (2.5°/30 m)
    np.testing.assert_allclose(al60.cant_rate(40.0), al.cant_rate(45.0), rtol=1e-14)
    assert float(ge.CompoundAlignment.kimm_curve(180.0, arc_length=80.0).lengths[2]) == 80.0
    assert ge.CompoundAlignment.kimm_curve(60.0, turn="right").total_angle() < 0
    with pytest.raises(ValueError, match="radius"):
        ge.CompoundAlignment.kimm_curve(100.0)


@pytest.mark.parametrize(
    "field, value",
    [
        ("radius", 0.0),
        ("radius", -60.0),
        ("radius", float("nan")),
        ("transition_length", 0.0),
        ("arc_length", -1.0),
        ("entry_tangent", -0.5),
        ("arc_cant", 2.5),  # degrees passed as radians
        ("turn", "up"),
    ],
)
def test_clothoid_curve_rejects_bad_values(field, value):
    kw = dict(radius=60.0, transition_length=24.0, arc_length=40.0, entry_tangent=0.0)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        ge.CompoundAlignment.clothoid_curve(**kw)


# Segmented switch ---------------------------------------------------------------------------------


def test_switch_preset_layout(switch):
    np.testing.assert_allclose(switch.segment_lengths, [4.2, 4.2, 17.5])
    np.testing.assert_allclose(switch.joint_positions(), [0.0, 4.2, 8.4, 25.9], atol=1e-14)
    np.testing.assert_allclose(switch.knee_positions(), switch.joint_positions())
    np.testing.assert_allclose(switch.length, 25.9)
    np.testing.assert_allclose(switch.piece_headings(), [0, 0, KNEE, 2 * KNEE, 2 * KNEE])


def test_knee_heading_jumps(switch):
    eps = 1e-9
    p = np.asarray(switch.joint_positions())
    jumps = np.asarray(switch.heading(p + eps) - switch.heading(p - eps))
    np.testing.assert_allclose(np.degrees(jumps), [0.0, 2.3, 2.3, 0.0], atol=1e-12)
    # right-continuous: at a knee the heading is that of the segment after it
    np.testing.assert_allclose(switch.heading(p[1:3]), [KNEE, 2 * KNEE])
    # piecewise constant elsewhere; derivative zero
    s = jnp.array([-2.0, 1.0, 6.0, 12.0, 30.0])
    np.testing.assert_allclose(switch.heading(s), [0, 0, KNEE, 2 * KNEE, 2 * KNEE])
    np.testing.assert_array_equal(jax.vmap(jax.grad(switch.heading))(s), 0.0)


def test_switch_y_is_continuous_and_piecewise_linear(switch):
    eps = 1e-9
    p = np.asarray(switch.joint_positions())
    assert np.max(np.abs(np.asarray(switch.y(p + eps) - switch.y(p - eps)))) < 2 * eps
    # closed form at the end and on the exit tangent
    y_end = 4.2 * math.sin(KNEE) + 17.5 * math.sin(2 * KNEE)
    x_end = 4.2 + 4.2 * math.cos(KNEE) + 17.5 * math.cos(2 * KNEE)
    np.testing.assert_allclose(switch.position(25.9), [x_end, y_end], rtol=1e-14)
    np.testing.assert_allclose(switch.y(35.9), y_end + 10.0 * math.sin(2 * KNEE), rtol=1e-14)
    # slope sin θ (a kink of the right size at each knee), straight inside each segment
    s = jnp.array([-1.0, 2.0, 5.0, 20.0, 30.0])
    np.testing.assert_allclose(
        jax.vmap(jax.grad(switch.y))(s), jnp.sin(switch.heading(s)), atol=1e-15
    )
    inside = np.linspace(9.0, 25.0, 9)
    assert np.max(np.abs(np.diff(np.asarray(switch.y(inside)), 2))) < 1e-14
    # y is exactly the running sum of the straight pieces: compare with quadrature of sin θ
    ref = quad(lambda u: math.sin(float(switch.heading(u))), 0.0, 20.0, points=[4.2, 8.4])
    np.testing.assert_allclose(switch.y(20.0), ref, rtol=1e-12)


def test_segment_index_and_local_coordinate(switch):
    s = np.array([-1.5, 0.0, 3.0, 4.2, 5.0, 8.4, 17.15, 25.9, 27.0])
    np.testing.assert_array_equal(switch.segment_index(s), [-1, 0, 0, 1, 1, 2, 2, 3, 3])
    np.testing.assert_allclose(
        switch.local_coordinate(s), [-1.5, 0.0, 3.0, 0.0, 0.8, 0.0, 8.75, 0.0, 1.1], atol=1e-12
    )
    assert switch.segment_index(np.array(3.0)).dtype == jnp.int32


def test_switch_gradients_with_respect_to_knee_angles(switch):
    def y_end(knees):
        return ge.SegmentedSwitch(switch.segment_lengths, knees).y(25.9)

    knees = switch.knee_angles
    g = jax.grad(y_end)(knees)
    # dy(L)/dΔθ_j = Σ over the pieces after joint j of ℓ_k cos θ_k
    # (joint 0 turns every segment, the exit joint none at s = L)
    want = [
        4.2 + 4.2 * math.cos(KNEE) + 17.5 * math.cos(2 * KNEE),
        4.2 * math.cos(KNEE) + 17.5 * math.cos(2 * KNEE),
        17.5 * math.cos(2 * KNEE),
        0.0,
    ]
    np.testing.assert_allclose(g, want, rtol=1e-13, atol=1e-15)
    s = jnp.array([3.0, 12.0])
    np.testing.assert_allclose(jax.jit(lambda sw, s: sw.y(s))(switch, s), switch.y(np.asarray(s)))


@pytest.mark.parametrize(
    "field, lengths, knees",
    [
        ("segment_lengths", (4.2, 0.0, 17.5), (0.0, KNEE, KNEE, 0.0)),
        ("segment_lengths", (4.2, -4.2, 17.5), (0.0, KNEE, KNEE, 0.0)),
        ("segment_lengths", 4.2, (0.0, 0.0)),
        ("knee_angles", (4.2, 4.2, 17.5), (KNEE, KNEE)),  # n − 1 knees: entry/exit missing
        ("knee_angles", (4.2, 4.2, 17.5), (0.0, 2.3, 2.3, 0.0)),  # degrees passed as radians
        ("knee_angles", (4.2, 4.2, 17.5), (0.0, float("nan"), KNEE, 0.0)),
    ],
)
def test_switch_rejects_bad_values(field, lengths, knees):
    with pytest.raises(ValueError, match=field):
        ge.SegmentedSwitch(segment_lengths=lengths, knee_angles=knees)


# Chord offsets ------------------------------------------------------------------------------------


def test_chord_offset_of_a_bogie_spanning_a_knee(switch):
    half = 1.3  # 2.6 m bogie (docs/PAPERS.md §5)
    knee = 8.4
    e_knee = ge.chord_offset(switch, knee, knee - half, knee + half)
    np.testing.assert_allclose(e_knee, -half * math.sin(KNEE / 2), rtol=1e-12)
    assert -0.027 < float(e_knee) < -0.025  # 26 mm: twice the 13.5 mm lateral contact margin
    # the ends of the chord are on the centreline; a chord inside one segment has no offset
    np.testing.assert_allclose(
        ge.chord_offset(switch, np.array([knee - half, knee + half]), knee - half, knee + half),
        0.0, atol=1e-15,
    )  # fmt: skip
    s = np.linspace(10.0, 13.0, 7)
    np.testing.assert_allclose(ge.chord_offset(switch, s, 10.0, 13.0), 0.0, atol=1e-15)
    # off-centre knee: the offset at the knee is the triangle's height
    a, b = 1.0, 1.6  # rear and front distances from the knee
    base = math.sqrt(a**2 + b**2 + 2 * a * b * math.cos(KNEE))
    height = a * b * math.sin(KNEE) / base
    np.testing.assert_allclose(
        ge.chord_offset(switch, knee, knee - a, knee + b), -height, rtol=1e-10
    )


def test_chord_offset_on_an_arc_is_the_versine(curve):
    c = 12.0
    mid = 54.0
    np.testing.assert_allclose(
        ge.chord_offset(curve, mid, mid - c / 2, mid + c / 2),
        -60.0 * (1 - math.cos(c / 120.0)), rtol=1e-10,
    )  # fmt: skip
    np.testing.assert_allclose(
        ge.chord_offset(curve, mid, mid - c / 2, mid + c / 2), -(c**2) / (8 * 60.0), rtol=2e-3
    )


# Compound alignment ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def compound():
    """The KIMM 60 m curve: 30 m tangent, 24 m arc of 200 m, 50 m arc of 60 m, 24 m of 200 m."""
    return ge.CompoundAlignment.kimm_curve(60.0)


def test_compound_kimm_60_m_curve_is_entered_through_a_200_m_arc(compound):
    np.testing.assert_allclose(compound.key_points(), [0.0, 30.0, 54.0, 104.0, 128.0])
    np.testing.assert_allclose(
        compound.curvature_steps(), [0.0, 1 / 200, 1 / 60 - 1 / 200, 1 / 200 - 1 / 60, -1 / 200],
        rtol=1e-14, atol=1e-18,
    )  # fmt: skip
    s = np.array([10.0, 40.0, 80.0, 110.0, 140.0])
    np.testing.assert_allclose(compound.curvature(s), [0, 1 / 200, 1 / 60, 1 / 200, 0], rtol=1e-14)
    np.testing.assert_array_equal(compound.curvature_rate(s), 0.0)  # no clothoid anywhere
    # the cant ramps to 2° along the easement arcs, stays on the 60 m arc
    psi = math.radians(2.0)
    np.testing.assert_allclose(
        compound.cant(np.array([30.0, 42.0, 54.0, 80.0, 116.0, 128.0])),
        psi * np.array([0, 0.5, 1, 1, 0.5, 0]), atol=1e-15,
    )  # fmt: skip
    np.testing.assert_allclose(compound.total_angle(), 2 * 24 / 200 + 50 / 60, rtol=1e-14)
    # points on each arc lie on circles of radius 200 m and 60 m
    for lo, hi, radius in ((30.0, 54.0, 200.0), (54.0, 104.0, 60.0)):
        u = np.linspace(lo, hi, 9)
        x, y = (np.asarray(v) for v in compound.position(u))
        th = np.asarray(compound.heading(u))
        cx, cy = x - radius * np.sin(th), y + radius * np.cos(th)
        np.testing.assert_allclose(cx, cx[0], atol=1e-9)
        np.testing.assert_allclose(cy, cy[0], atol=1e-9)
        np.testing.assert_allclose(np.hypot(x - cx[0], y - cy[0]), radius, rtol=1e-12)


def test_compound_heading_and_its_integral_match_quadrature(compound):
    pts = [30.0, 54.0, 104.0, 128.0]
    kappa = lambda u: float(compound.curvature(u))  # noqa: E731
    theta = lambda u: float(compound.heading(u))  # noqa: E731
    for s in (-5.0, 20.0, 40.0, 54.0, 90.0, 120.0, 160.0):
        inner = [p for p in pts if p < s]
        lo = min(s, 0.0)
        np.testing.assert_allclose(
            compound.heading(s), quad(kappa, lo, s, points=inner), rtol=1e-11, atol=1e-13
        )
        np.testing.assert_allclose(
            compound.heading_integral(s), quad(theta, 0.0, s, points=inner) if s > 0 else 0.0,
            rtol=1e-11, atol=1e-12,
        )  # fmt: skip
        y_ref = quad(lambda u: math.sin(theta(u)), 0.0, s, points=inner) if s > 0 else 0.0
        np.testing.assert_allclose(compound.y(s), y_ref, rtol=1e-11, atol=1e-12)
    # dΘ/ds = θ and dθ/ds = κ by autodiff of the closed forms
    s = jnp.linspace(-5.0, 160.0, 167)
    np.testing.assert_allclose(
        jax.vmap(jax.grad(compound.heading_integral))(s), compound.heading(s), atol=1e-13
    )
    np.testing.assert_allclose(jax.vmap(jax.grad(compound.heading))(s), compound.curvature(s))


def test_tangent_offset_is_the_small_angle_chord_offset(compound):
    # on the 60 m arc: κx²/2; everywhere: ∫₀ˣ (θ(s+u) − θ(s)) du, and close to the exact offset
    x = np.array([-4.5, -1.0, 1.0, 4.5])
    np.testing.assert_allclose(compound.tangent_offset(80.0, x), x**2 / 120.0, rtol=1e-12)
    for s0 in (25.0, 52.0, 101.0):
        for xi in (-6.0, 6.0):
            kinks = [p - s0 for p in (30.0, 54.0, 104.0) if abs(p - s0) < 6]
            dtheta = lambda u, s0=s0: float(compound.heading(s0 + u) - compound.heading(s0))  # noqa: E731
            lo, hi = sorted((0.0, xi))
            ref = quad(dtheta, lo, hi, points=[k for k in kinks if lo < k < hi] or None)
            np.testing.assert_allclose(compound.tangent_offset(s0, xi), np.sign(xi) * ref,
                                       rtol=1e-10)  # fmt: skip
            th0 = float(compound.heading(s0))
            dx, dy = np.asarray(compound.position(s0 + xi)) - np.asarray(compound.position(s0))
            exact = -math.sin(th0) * dx + math.cos(th0) * dy
            np.testing.assert_allclose(compound.tangent_offset(s0, xi), exact, rtol=2e-2)


def test_clothoid_curve_matches_the_checked_curve_builder(curve):
    # the traceable builder and curve(...) (concrete, validated) give the same alignment
    c = ge.CompoundAlignment.curve(
        60.0, arc_length=40.0, transition_length=24.0, entry_tangent=10.0,
        cant=math.radians(2.0),
    )  # fmt: skip
    s = np.linspace(-5.0, 130.0, 55)
    for name in ("curvature", "heading", "x", "y", "cant"):
        np.testing.assert_allclose(getattr(c, name)(s), getattr(curve, name)(s), atol=1e-12)
    np.testing.assert_allclose(
        c.unbalanced_acceleration(s, 8.0), curve.unbalanced_acceleration(s, 8.0), atol=1e-13
    )
    # a concrete zero-length entry tangent or arc is left out (an element needs ℓ > 0)
    bare = ge.CompoundAlignment.clothoid_curve(60.0, 24.0, 0.0)
    np.testing.assert_allclose(bare.lengths, [24.0, 24.0])
    np.testing.assert_allclose(bare.total_angle(), 24.0 / 60.0, rtol=1e-14)
    # a negative arc_cant (outer side lowered, which curve() refuses) is signed like a turn
    adverse = ge.CompoundAlignment.clothoid_curve(60.0, 24.0, 40.0, arc_cant=-0.03, turn="right")
    np.testing.assert_allclose(adverse.cant(np.array([12.0, 44.0])), [0.015, 0.03], rtol=1e-14)
    # a right turn mirrors curvature, cant (signed) and y
    right = ge.CompoundAlignment.kimm_curve(60.0, turn="right")
    left = ge.CompoundAlignment.kimm_curve(60.0)
    for name in ("curvature", "cant", "y", "unbalanced_acceleration"):
        args = (s, 5.0) if name == "unbalanced_acceleration" else (s,)
        np.testing.assert_allclose(getattr(right, name)(*args), -getattr(left, name)(*args))


def test_compound_curve_from_a_deflection_and_batching():
    c = ge.CompoundAlignment.curve(180.0, deflection=0.5, transition_length=30.0)
    np.testing.assert_allclose(c.total_angle(), 0.5, rtol=1e-14)
    np.testing.assert_allclose(c.lengths, [30.0, 180.0 * 0.5 - 30.0, 30.0])
    # the two KIMM curves stack (four elements each) and vmap like a loop
    als = [ge.CompoundAlignment.kimm_curve(r) for r in (60.0, 180.0)]
    stacked = jax.tree.map(lambda *a: jnp.stack(a), *als)
    got = jax.jit(jax.vmap(lambda al: al.y(120.0)))(stacked)
    np.testing.assert_allclose(got, [al.y(120.0) for al in als], rtol=1e-13)

    # gradients with respect to the curvature match finite differences
    def y_end(k):
        return ge.CompoundAlignment(
            np.array([20.0, 40.0]), jnp.stack([0.0, k]), jnp.stack([k, k]), np.zeros(2),
            np.zeros(2),
        ).y(80.0)  # fmt: skip

    h = 1e-7
    np.testing.assert_allclose(
        jax.grad(y_end)(1 / 60), (y_end(1 / 60 + h) - y_end(1 / 60 - h)) / (2 * h), rtol=1e-6
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(radius=-60.0, arc_length=50.0), "radius"),
        (dict(radius=0.0, arc_length=50.0), "radius"),
        (dict(radius=180.0, deflection=0.1, transition_length=30.0), "longer than the curve"),
        (dict(radius=60.0, deflection=0.2, easement_radius=200.0, easement_length=24.0),
         "longer than the curve"),
        (dict(radius=60.0, arc_length=50.0, easement_radius=50.0, easement_length=10.0),
         "easement_radius"),
        (dict(radius=60.0, arc_length=50.0, easement_radius=200.0, easement_length=10.0,
              transition_length=10.0), "not both"),
        (dict(radius=60.0, arc_length=50.0, deflection=0.5), "exactly one"),
        (dict(radius=60.0), "exactly one"),
        (dict(radius=60.0, arc_length=-1.0), "arc_length"),
        (dict(radius=60.0, arc_length=50.0, transition_length=-2.0), "transition_length"),
        (dict(radius=60.0, arc_length=50.0, cant=2.0), "cant"),  # degrees passed as radians
        (dict(radius=60.0, arc_length=50.0, turn="up"), "turn"),
    ],
)  # fmt: skip
def test_compound_curve_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ge.CompoundAlignment.curve(**kwargs)


def test_compound_alignment_rejects_bad_fields():
    z = np.zeros(2)
    with pytest.raises(ValueError, match="lengths"):
        ge.CompoundAlignment(np.array([10.0, -1.0]), z, z, z, z)
    with pytest.raises(ValueError, match="curvature_end"):
        ge.CompoundAlignment(np.array([10.0, 1.0]), z, np.zeros(3), z, z)
    with pytest.raises(ValueError, match="cant_start"):
        ge.CompoundAlignment(np.array([10.0, 1.0]), z, z, np.array([0.0, 2.0]), z)
    with pytest.raises(ValueError, match="radius"):
        ge.CompoundAlignment.kimm_curve(100.0)
