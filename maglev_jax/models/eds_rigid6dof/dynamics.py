r"""The six-dof vehicle's time-domain contract: :func:`vector_field` and :func:`outputs` on
``drives.Args(params, drive, guideway)`` (package docstring; docs/contract.md; GA §5.3–5.4,
docs/PAPERS.md §1d)."""

from __future__ import annotations

import jax.numpy as jnp

from ... import drives
from .forces import _accelerations, _guideway_inputs, _valid
from .guideway import Guideway
from .params import Params

__all__ = ["vector_field", "outputs", "OUTPUTS"]


def _unpack(args):
    return drives.check_args(args, "eds_rigid6dof", Params, excitation=(Guideway, None))


def _check_y(y):
    y = jnp.asarray(y)
    if y.shape != (24,):
        raise ValueError(f"y must be the 24-state vector of STATES; got shape {y.shape}")
    return y


def _rhs(t, y, params, command, inputs):
    acc, f = _accelerations(t, y, params, command, inputs)
    return jnp.concatenate([y[12:24], acc]), f


def vector_field(t, y, args):
    r"""dy/dt for diffrax at time t [s]; ``y`` = ``STATES`` (24,) [m, rad, m/s, rad/s],
    ``args = drives.Args(params, drive, guideway)`` (a 3-tuple is converted; else
    ``TypeError``; module docstring). Returns NaN where a gap or LSM offset leaves its force
    law's range (the solve then fails: check ``Trajectory.ok``); for a concrete ``y`` that
    raises ``ValueError`` naming ``y`` instead."""
    params, command, guideway = _unpack(args)
    y = _check_y(y)
    inputs = _guideway_inputs(t, y, params, guideway)
    dy, f = _rhs(t, y, params, command, inputs)
    return jnp.where(_valid(params, f), dy, jnp.nan)


#: Keys of :func:`outputs`.
OUTPUTS = (
    "cabin_vert_acc", "cabin_lat_acc", "cabin_lat_acc_inertial", "cabin_long_acc",
    "carbody_heave", "carbody_pitch", "carbody_roll", "carbody_sway", "carbody_yaw",
    "frame_heave", "frame_pitch", "frame_roll", "frame_sway", "frame_yaw",
    "speed", "surge_error", "gap", "lsm_offset", "lift", "lsm_lift", "drag", "thrust", "wheel",
)  # fmt: skip


def _outputs_from(t, y, params, command, inputs):
    acc, f = _accelerations(t, y, params, command, inputs)
    a_c, alpha = acc[6:9], acc[9:12]
    r = params.cabin_point
    a_cab = a_c + jnp.cross(alpha, r)
    roll = y[9]
    return {
        "cabin_vert_acc": a_cab[2],
        # a floor accelerometer's lateral reading: the kinematic acceleration plus the tilt of
        # gravity into the rolled car body's y axis (first order: + g φ)
        "cabin_lat_acc": a_cab[1] + params.gravity * roll,
        "cabin_lat_acc_inertial": a_cab[1],
        "cabin_long_acc": a_cab[0],
        "carbody_heave": y[8],
        "carbody_pitch": y[10],
        "carbody_roll": roll,
        "carbody_sway": y[7],
        "carbody_yaw": y[11],
        "frame_heave": y[2],
        "frame_pitch": y[4],
        "frame_roll": y[3],
        "frame_sway": y[1],
        "frame_yaw": y[5],
        "speed": y[12],
        "surge_error": f["x_des"] - y[0],
        "gap": f["gap"],
        "lsm_offset": f["lsm_offset"],
        "lift": jnp.sum(f["lift"]),
        "lsm_lift": jnp.sum(f["lsm_lift"]),
        "drag": jnp.sum(f["drag"]),
        "thrust": f["thrust"],
        "wheel": jnp.sum(f["wheel"]),
    }


def outputs(t, y, args) -> dict:
    r"""Named outputs at time t for :func:`maglev_jax.simulate.simulate`.

    - at ``params.cabin_point`` [m/s²]: ``cabin_vert_acc``, ``cabin_lat_acc`` (a floor
      accelerometer's reading, including g·φ), ``cabin_lat_acc_inertial``, ``cabin_long_acc``;
    - car body: ``carbody_heave``, ``carbody_sway`` [m], ``carbody_roll``, ``carbody_pitch``,
      ``carbody_yaw`` [rad]; the same for the frame (``frame_*``);
    - ``speed`` [m/s], ``surge_error`` x_des − x_f [m];
    - ``gap`` (8,) [m] in ``POINTS`` order, ``lsm_offset`` (2,) [m];
    - totals [N]: ``lift`` (Halbach), ``lsm_lift`` (LSM attraction less its offset loss),
      ``drag``, ``thrust``, ``wheel``.

    ``args`` as :func:`vector_field`. Source: the force laws of the module docstring (GA
    eqs. 9–12, 21; docs/PAPERS.md §1b–1d).
    """
    params, command, guideway = _unpack(args)
    y = _check_y(y)
    inputs = _guideway_inputs(t, y, params, guideway)
    return _outputs_from(t, y, params, command, inputs)
