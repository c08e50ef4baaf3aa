r"""Private interpolation numerics shared by the guideway profiles (:mod:`maglev_jax.guideway.
profiles`) and the magnet force tables (:mod:`maglev_jax.magnets.transrapid`).

The C¹ cubic Hermite interpolant of samples ``y_j`` on the uniform grid ``x_j = x0 + j·dx``,
``j = 0..n−1``: on ``[x_j, x_{j+1}]`` with ``t = (x − x_j)/dx ∈ [0, 1]`` and tangents
``d_j = m_j·dx``

.. math::

    y(x) = (2t^3 − 3t^2 + 1)\,y_j + (t^3 − 2t^2 + t)\,d_j + (−2t^3 + 3t^2)\,y_{j+1}
           + (t^3 − t^2)\,d_{j+1},

node slopes ``m_j`` from central differences ``(y_{j+1} − y_{j−1})/(2dx)``, second-order
one-sided ``(−3y_0 + 4y_1 − y_2)/(2dx)`` and ``(3y_{n−1} − 4y_{n−2} + y_{n−3})/(2dx)`` at the two
ends, linear for n = 2 (Source: the standard cubic Hermite basis functions; the error bounds are
in the ``maglev_jax.guideway.profiles`` module docstring, "Interpolation"). Units: ``y`` and
``d`` in the samples' unit, ``x0``, ``dx``, ``x`` in the grid's unit (m for the profiles). Pure
``jax.numpy`` (floor index + clip), differentiable in ``x`` and in the samples,
``jit``/``vmap``-safe.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

__all__ = ["hermite_lookup", "hermite_tangents", "hermite_value_and_slope"]


def hermite_tangents(y: jax.Array) -> jax.Array:
    """Node tangents of the profiles' C¹ cubic Hermite interpolant for samples ``y`` (n,):
    compute them once and pass them to :func:`hermite_lookup` when the same samples are looked
    up many times (e.g. in a vector field). Returns the tangents in sample units per grid step
    ([m] for samples in m: dy/dx·dx), shape (n,): central differences, second-order one-sided
    at the ends (first-order, i.e. linear interpolation, for two samples). Source: cubic Hermite
    with central-difference slopes (module docstring)."""
    if y.shape[0] == 2:
        return jnp.concatenate([y[1:] - y[:1], y[1:] - y[:1]])
    d_first = 0.5 * (-3.0 * y[0:1] + 4.0 * y[1:2] - y[2:3])
    d_last = 0.5 * (3.0 * y[-1:] - 4.0 * y[-2:-1] + y[-3:-2])
    d_mid = 0.5 * (y[2:] - y[:-2])
    return jnp.concatenate([d_first, d_mid, d_last])


def _locate(x0: Any, dx: Any, n: int, x: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Interval index ``j`` in 0..n−2 and local coordinate ``t ∈ [0, 1]`` (clipped to range)."""
    s = jnp.clip((x - x0) / dx, 0.0, n - 1.0)
    j = jnp.clip(jnp.floor(s), 0, n - 2)
    t = s - j
    return j.astype(jnp.int32), t


def hermite_lookup(y: jax.Array, d: jax.Array, x0: Any, dx: Any, x: Any):
    """Value and x-derivative of the Hermite interpolant of samples ``y`` on ``x0 + j·dx`` with
    tangents ``d`` (:func:`hermite_tangents`) at ``x`` (clipped to the grid's range): the
    interpolant of :meth:`maglev_jax.guideway.profiles.Profile.value` / ``.slope``. With ``y``
    in [m] and ``x0``, ``dx``, ``x`` in [m]: ``(value [m], slope [m/m])``. Source: cubic Hermite
    basis (module docstring)."""
    j, t = _locate(x0, dx, y.shape[0], x)
    y0, y1, d0, d1 = y[j], y[j + 1], d[j], d[j + 1]
    t2 = t * t
    t3 = t2 * t
    value = (
        (2 * t3 - 3 * t2 + 1) * y0
        + (t3 - 2 * t2 + t) * d0
        + (-2 * t3 + 3 * t2) * y1
        + (t3 - t2) * d1
    )
    slope = ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * d0 + (3 * t2 - 2 * t) * d1) / dx
    return value, slope


def hermite_value_and_slope(y: jax.Array, x0: Any, dx: Any, x: jax.Array):
    """Value [y's unit] and x-derivative [y's unit per x's unit] of the Hermite interpolant of
    ``y`` at ``x``, tangents and lookup in one call (module docstring)."""
    return hermite_lookup(y, hermite_tangents(y), x0, dx, x)
