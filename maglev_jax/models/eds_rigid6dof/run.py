r"""Runs of the six-dof vehicle: :func:`initial_state` and :func:`run` (cruise over a rough
guideway, or the GA take-off), :func:`start_on`, :func:`rest_on_wheels` (package docstring;
docs/contract.md; GA §5.3–5.4, docs/PAPERS.md §1d)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ... import drives
from ..._checks import check_positive, is_concrete
from ...simulate import simulate
from .dynamics import _unpack, outputs, vector_field
from .forces import _guideway_samples, point_positions
from .guideway import Guideway
from .linear import _check_speed, equilibrium
from .params import Params

__all__ = ["initial_state", "start_on", "run", "rest_on_wheels", "TAKEOFF_T1"]

def _extent(params):
    """Rearmost and foremost x of the force and LSM points from the frame's CG [m] (numpy, so
    that it stays concrete under an outer jit; ``None`` for traced parameters)."""
    if not is_concrete((params.pad_x, params.pad_length)):
        return None
    xc, lp = float(np.asarray(params.pad_x)), float(np.asarray(params.pad_length))
    reach = max(xc, xc + lp / 2 - params.point_fractions[0] * lp)
    return -reach, reach


def _cruise_state(params: Params, v, guideway, x_start) -> jax.Array:
    """The cruise equilibrium riding the local level of ``guideway`` (:func:`initial_state`)."""
    y = equilibrium(params, v, x_start)
    if guideway is None:
        return y
    r, r_dot, a, a_dot = _guideway_samples(y[0], y[12], params, guideway)
    pts = point_positions(params)
    rm = pts["magnet"]
    plane = jnp.linalg.pinv(jnp.stack([jnp.ones(8), rm[:, 1], -rm[:, 0]], axis=1))
    xl, hm = params.pad_x, params.magnet_depth
    height = params.frame_to_secondary + params.carbody_height

    def rigid(r, a):
        z, roll, pitch = plane @ r
        yaw = (a[0] - a[1]) / (2 * xl)
        sway = 0.5 * (a[0] + a[1]) - roll * hm
        frame = jnp.stack([0.0 * z, sway, z, roll, pitch, yaw])
        carbody = frame + jnp.stack([pitch * height, -roll * height, 0.0 * z, 0.0 * z, 0.0 * z,
                                     0.0 * z])  # fmt: skip
        return jnp.concatenate([frame, carbody])

    return y + jnp.concatenate([rigid(r, a), rigid(r_dot, a_dot)])


def _rests(drive) -> bool:
    """True for a drive that starts from rest (a take-off, or standing)."""
    if isinstance(drive, drives.TakeOff):
        return True
    return is_concrete(drive.speed) and float(drive.speed) == 0.0


def initial_state(params: Params, drive, excitation=None, *, drop=1e-3) -> jax.Array:
    r"""The state at t = 0 for ``drive`` over the guideway ``excitation`` (a :class:`Guideway`
    or ``None``): y (24,) [m, rad, m/s, rad/s].

    - A cruise (``drives.ConstantSpeed`` at V > 0): the cruise :func:`equilibrium` at V riding
      the local level of the guideway at ``drive.start`` [m]: both bodies displaced rigidly (no
      secondary deflection) by the heave, roll and pitch of the least-squares plane through the
      eight point elevations, and by the sway and yaw that centre the two LSM points on the
      alignment; the rates those give at speed V. Starts a rough-guideway run without the
      transient of a vehicle placed level on an uneven guideway (``None``: the level
      equilibrium). Source: assumed — our start-up choice (a least-squares rigid fit).
    - A take-off (``drives.TakeOff``) or standing: :func:`rest_on_wheels` (``drop`` [m]) at
      ``drive.start``.
    """
    _, drive, guideway = _unpack((params, drive, excitation))
    if _rests(drive):
        return rest_on_wheels(params, drop, x=drive.start)
    _check_speed(drive.speed)
    return _cruise_state(params, drive.speed, guideway, drive.start)


def start_on(params: Params, guideway: Guideway) -> float:
    """The first commanded start position [m] (``drive.start``) with every force and LSM point
    on every profile of ``guideway`` (5 cm inside its start): the start of a cruise over the
    whole of a guideway. ``ValueError`` for a traced pad layout. Source: assumed (our start-up
    choice, GA §5.3's layout)."""
    extent = _extent(params)
    if extent is None:
        raise ValueError("start_on: the pad layout (pad_x, pad_length) must be concrete")
    return guideway.span()[0] - extent[0] + 0.05


def _check_cover(params, guideway, x0, v, t1):
    """ValueError naming ``t1`` where the points run off the profiles (concrete values)."""
    extent = _extent(params)
    if extent is None or not is_concrete((x0, v, t1)):
        return
    lo, hi = extent
    g_lo, g_hi = guideway.span()
    x_end = float(x0) + float(v) * float(t1) + hi + 0.05
    if float(x0) + lo < g_lo - 1e-9 or x_end > g_hi:
        raise ValueError(
            f"t1: the force points run over x in [{float(x0) + lo!r}, {x_end!r}] m but "
            f"the guideway profiles cover [{g_lo!r}, {g_hi!r}] m (lengthen the profiles, "
            "or shorten t1)"
        )


def rest_on_wheels(params: Params, drop=1e-3, *, x=0.0) -> jax.Array:
    """At rest, ``drop`` [m] above the wheels' contact, both bodies level at ``x`` [m] along
    the track (GA §5.3: "dropped slightly onto the wheels at time zero"): y (24,) [m, rad, m/s,
    rad/s]."""
    check_positive("drop", drop, allow_zero=True, unit="m")
    z = params.wheel_gap - params.halbach.centred_gap + drop
    y = jnp.zeros(24, dtype=jnp.result_type(float)).at[2].set(z).at[8].set(z)
    return y.at[0].add(x).at[6].add(x)


#: The take-off's natural horizon [s] (GA Fig. 6: lift-off at about 2.9 s, cruise by 9 s).
TAKEOFF_T1 = 8.0


def run(params: Params, drive, excitation=None, *, t1=None, n_save: int = 801, drop=1e-3,
        **simulate_kwargs):  # fmt: skip
    r"""Simulate the six-dof vehicle along ``drive`` over the guideway ``excitation`` (a
    :class:`Guideway` or ``None``: level) from :func:`initial_state` (``simulate`` with
    :func:`vector_field`, :func:`outputs`; GA §5.3–5.4, docs/PAPERS.md §1d).

    - A cruise (``drives.ConstantSpeed`` at V > 0) starts at the equilibrium riding the local
      level of the guideway at ``drive.start`` (:func:`start_on` gives the first start on the
      profiles). ``t1=None``: to the end of the profiles (a ``ValueError`` on a level guideway,
      which has no end). The profiles must cover every point from drive.start to
      drive.start + V·t1 (``ValueError`` naming ``t1`` otherwise, when concrete). Defaults
      rtol = 1e-7, atol = 1e-10, max_steps = 100 000.
    - A take-off (``drives.TakeOff``, e.g. GA's 1 m/s² to 9 m/s) starts at rest on the wheels
      (``drop`` [m] above them); ``t1=None`` is 8 s; max_steps = 200 000.

    ``n_save`` equally spaced saves (or ``saveat=`` times); ``drive.jump_times`` (the
    take-off's kink) go to ``jump_ts``. Keyword arguments go to ``simulate`` (``throw`` as
    there).
    """


    args = _unpack((params, drive, excitation))
    guideway = args.excitation
    rests = _rests(drive)
    if t1 is None:
        if rests:
            t1 = TAKEOFF_T1
        elif guideway is None:
            raise ValueError("t1 must be given for a cruise over a level guideway (no end)")
        else:
            extent = _extent(params)
            t1 = (guideway.span()[1] - extent[1] - 0.05 - drive.start) / drive.speed
    check_positive("t1", t1, unit="s")
    if not rests:
        _check_speed(drive.speed)
        if guideway is not None:
            _check_cover(params, guideway, drive.start, drive.speed, t1)
    kw = dict(rtol=1e-7, atol=1e-10, max_steps=200_000 if rests else 100_000)
    if drive.jump_times:
        kw["jump_ts"] = jnp.atleast_1d(jnp.stack(drive.jump_times))
    kw.update(simulate_kwargs)
    if "saveat" in kw:
        n_save = None
    y0 = initial_state(params, drive, guideway, drop=drop)
    return simulate(vector_field, y0, t1, args=args, n_save=n_save, outputs=outputs, **kw)
