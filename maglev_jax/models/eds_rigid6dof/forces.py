r"""Geometry and forces of the six-dof vehicle: the point layout, the guideway inputs under the
points, every force of the model (Halbach EDS, LSM, secondary, wheels) and the bodies'
accelerations (package docstring; GA eqs. 9–12, 21; docs/PAPERS.md §1b–1d)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..._checks import is_concrete
from ...control.propulsion import lsm_thrust
from ...guideway.contact import wheel_force
from ...magnets import halbach
from .params import _CORNERS, _FRONT, _LEFT, _PAD_SIGNS, _REAR, _RIGHT, POINTS, Params

__all__ = ["point_positions"]

# sign patterns of the points (numpy constants: the geometry is a few broadcast operations)
_MAG_SX = np.repeat(_PAD_SIGNS[:, 0], 2)
_MAG_SY = np.repeat(_PAD_SIGNS[:, 1], 2)
_MAG_K = np.tile([0, 1], 4)


def point_positions(params: Params) -> dict:
    r"""Body-axes positions [m] from the respective CG: ``magnet`` (8, 3) force points on the
    frame (order ``POINTS``), ``lsm`` (2, 3) front/rear LSM points, ``wheel`` (4, 3) wheels at
    the pad centres (order ``PADS``), ``secondary_frame`` and ``secondary_carbody`` (4, 3)
    corner attachments (corner order as ``PADS``). Source: the force points at 1/3 and 2/3 of
    each pad are GA §5.3's (docs/PAPERS.md §1d); the rest of the layout is assumed (module
    docstring)."""
    p = params
    frac = np.asarray(p.point_fractions)[_MAG_K]
    one8, one4 = np.ones(8), np.ones(4)
    zm = -p.magnet_depth
    magnet = jnp.stack(
        [_MAG_SX * p.pad_x + (0.5 - frac) * p.pad_length, _MAG_SY * p.rail_y, zm * one8], axis=1
    )
    wheel = jnp.stack([_PAD_SIGNS[:, 0] * p.pad_x, _PAD_SIGNS[:, 1] * p.rail_y, zm * one4], axis=1)
    lsm = jnp.stack([np.array([1.0, -1.0]) * p.pad_x, np.zeros(2) * zm, zm * np.ones(2)], axis=1)
    cx, cy = _CORNERS[:, 0] * p.secondary_x, _CORNERS[:, 1] * p.secondary_y
    return {
        "magnet": magnet,
        "lsm": lsm,
        "wheel": wheel,
        "secondary_frame": jnp.stack([cx, cy, p.frame_to_secondary * one4], axis=1),
        "secondary_carbody": jnp.stack([cx, cy, -p.carbody_height * one4], axis=1),
    }


def _disp(q, r):
    """Displacement of body points r (n, 3): q_t + ρ × r (small angles)."""
    return q[:3] + jnp.cross(q[3:6], r)


def _vel(qd, r):
    return qd[:3] + jnp.cross(qd[3:6], r)


def _arms(q, r):
    """Moment arms in guideway axes, r + ρ × r."""
    return r + jnp.cross(q[3:6], r)


def _flat_inputs(dtype):
    z8, z2 = jnp.zeros(8, dtype), jnp.zeros(2, dtype)
    return z8, z8, z2


def _guideway_inputs(t, y, params, guideway):
    """Elevation (8,) and its rate (8,) under the force points, alignment (2,) at the LSM points,
    at the points' positions x_f + x_i (rates from the frame's speed)."""
    if guideway is None:
        return _flat_inputs(y.dtype)
    return _guideway_samples(y[0], y[12], params, guideway)[:3]


def _guideway_samples(xf, vf, params, guideway):
    pts = point_positions(params)
    xm = xf + pts["magnet"][:, 0]
    rl, rl_dot = guideway.lookup("left", xm[_LEFT], vf)
    rr, rr_dot = guideway.lookup("right", xm[_RIGHT], vf)
    r = jnp.zeros(8, rl.dtype).at[_LEFT].set(rl).at[_RIGHT].set(rr)
    r_dot = jnp.zeros(8, rl.dtype).at[_LEFT].set(rl_dot).at[_RIGHT].set(rr_dot)
    if guideway.alignment is None:
        align = align_dot = jnp.zeros(2, rl.dtype)
    else:
        align, align_dot = guideway.lookup("alignment", xf + pts["lsm"][:, 0], vf)
    return r, r_dot, align, align_dot


def _forces(t, y, params, command, inputs):
    """Every force of the model (module docstring) for state y and point inputs."""
    p = params
    r, r_dot, align = inputs
    pts = point_positions(p)
    qf, qc, vf, vc = y[0:6], y[6:12], y[12:18], y[18:24]
    hb = p.halbach
    g_c = hb.centred_gap

    # Halbach EDS at the eight points: 1/8 of the whole-vehicle law each
    rm = pts["magnet"]
    gap = g_c + _disp(qf, rm)[:, 2] - r
    rl = pts["lsm"]
    offset = _disp(qf, rl)[:, 1] - align
    _check_state(p, gap, offset)  # concrete states only: before the force laws' own checks
    v_pts = _vel(vf, rm)[:, 0]
    lift = halbach.lift(hb, gap, v_pts) / 8.0
    drag = halbach.drag(hb, gap, v_pts) / 8.0
    f_mag = jnp.stack([-drag, jnp.zeros_like(lift), lift], axis=1)

    # LSM: guidance, lift (attraction at the end's mean gap + offset loss), thrust; half at
    # each point
    x_des, v_des = command(t)
    thrust = lsm_thrust(qf[0], vf[0], x_des, v_des, p.thrust_a, p.thrust_b)
    guidance = -halbach.lsm_lateral(offset) / 2.0
    end_gap = jnp.stack([jnp.mean(gap[_FRONT]), jnp.mean(gap[_REAR])])
    lsm_up = (halbach.lsm_attraction(p.lsm, end_gap) + halbach.lsm_lift(offset)) / 2.0
    f_lsm = jnp.stack([jnp.full_like(guidance, thrust / 2.0), guidance, lsm_up], axis=1)

    # secondary: per corner spring-damper on the relative displacement, pre-loaded by m_c g/4
    rsf, rsc = pts["secondary_frame"], pts["secondary_carbody"]
    rel = _disp(qc, rsc) - _disp(qf, rsf)
    rel_v = _vel(vc, rsc) - _vel(vf, rsf)
    preload = jnp.stack([0.0, 0.0, 1.0]) * (p.m_carbody * p.gravity / 4.0)
    f_sec = preload - p.k_secondary * rel - p.c_secondary * rel_v  # on the car body

    # wheels at the pad centres: the pad's mean gap and its rate
    rw = pts["wheel"]
    pad_gap = 0.5 * (gap[0::2] + gap[1::2])
    pad_rate = _vel(vf, rw)[:, 2] - 0.5 * (r_dot[0::2] + r_dot[1::2])
    f_wz = wheel_force(pad_gap - p.wheel_gap, pad_rate, p.k_wheel, p.c_wheel, p.wheel_width)
    f_wheel = jnp.stack([jnp.zeros_like(f_wz), jnp.zeros_like(f_wz), f_wz], axis=1)

    return {
        "gap": gap,
        "lift": lift,
        "drag": drag,
        "lsm_offset": offset,
        "thrust": thrust,
        "guidance": guidance,
        "lsm_lift": lsm_up,
        "wheel": f_wz,
        "secondary": f_sec,
        "x_des": x_des,
        "_frame": (
            jnp.concatenate([f_mag, f_lsm, -f_sec, f_wheel]),
            jnp.concatenate([rm, rl, rsf, rw]),
        ),
        "_carbody": (f_sec, rsc),
    }


def _accelerations(t, y, params, command, inputs):
    p = params
    f = _forces(t, y, p, command, inputs)
    ez = jnp.stack([0.0, 0.0, 1.0])
    out = []
    for (forces, arms), q, m, inertia in (
        (f["_frame"], y[0:6], p.m_frame, p.I_frame),
        (f["_carbody"], y[6:12], p.m_carbody, p.I_carbody),
    ):
        lin = (jnp.sum(forces, axis=0) - m * p.gravity * ez) / m
        ang = jnp.sum(jnp.cross(_arms(q, arms), forces), axis=0) / inertia
        out.append(jnp.concatenate([lin, ang]))
    return jnp.concatenate(out), f


def _valid(params, f):
    gap, off = f["gap"], f["lsm_offset"]
    gap_ok = jnp.all((gap >= 0) & (gap <= params.halbach.gap_max))
    return gap_ok & jnp.all(jnp.abs(off) <= halbach.LSM_Z_MAX)


def _check_state(params, gap, offset):
    """ValueError naming ``y`` for a concrete state outside the force laws' ranges."""
    if not is_concrete((gap, offset, params.halbach.gap_max)):
        return
    gap = np.asarray(gap)
    gmax = float(np.asarray(params.halbach.gap_max))
    bad = np.flatnonzero(~np.isfinite(gap) | (gap < 0) | (gap > gmax))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"y: the gap (upper air clearance) at force point {POINTS[i]} is {gap[i]!r} m, outside "
            f"the Halbach force law's range [0, 2(h - d_tr)] = [0, {gmax!r}] m"
        )
    off = np.asarray(offset)
    bad = np.flatnonzero(~np.isfinite(off) | (np.abs(off) > halbach.LSM_Z_MAX))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"y: the lateral LSM offset at the {('front', 'rear')[i]} LSM point is {off[i]!r} m, "
            f"outside the LSM fits' range |z| <= {halbach.LSM_Z_MAX!r} m"
        )
