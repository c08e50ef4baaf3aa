r"""LSM propulsion control: the commanded motion and the position/velocity feedback of the GA
Urban Maglev's linear synchronous motor (GA eq. 21; docs/PAPERS.md §1c). Used by
:mod:`maglev_jax.models.eds_takeoff` and :mod:`maglev_jax.models.eds_rigid6dof`.
"""

from __future__ import annotations

from .._checks import check_positive
from ..drives import TakeOff

__all__ = ["commanded_motion", "lsm_thrust"]


def commanded_motion(t, accel=1.0, v_cruise=9.0):
    r"""The LSM's commanded position and speed: constant ``accel`` [m/s²] from rest at t = 0 to
    ``v_cruise`` [m/s] at t_c = v_cruise/accel, then cruise.

    Returns ``(x_des, v_des)`` [m, m/s]; continuous in t, v_des has a kink at t_c (pass t_c to
    ``simulate(jump_ts=...)``). ``t`` [s] may be any array; negative t means the vehicle waits.
    Source: the GA take-off manoeuvre (docs/PAPERS.md §1c: 1 m/s² from rest to 9 m/s).
    """
    check_positive("accel", accel, unit="m/s²")
    check_positive("v_cruise", v_cruise, unit="m/s")
    return TakeOff(accel=accel, v_cruise=v_cruise)(t)  # the one implementation: drives.TakeOff


def lsm_thrust(x, v, x_des, v_des, a=0.5e6, b=0.0):
    r"""LSM thrust of GA eq. 21, F = a (x_des − x) + b (v_des − v) [N]: position gain ``a``
    [N/m] (0.5e6 in the paper) and motor damping ``b`` [N·s/m] (0 or 20 000 in the paper)."""
    return a * (x_des - x) + b * (v_des - v)
