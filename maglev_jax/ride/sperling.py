r"""Sperling ride index Wz (Sperling's ride index as given in docs/RIDE.md, "Sperling ride index").

Frequencies in Hz, accelerations in m/s², acceleration PSDs one-sided per Hz
((m/s²)²/Hz; convert a per-rad/s PSD with :func:`maglev_jax.ride.psd_per_hz`). Pure
``jax.numpy``: jit/vmap/grad-safe; value checks run only on concrete values.

Note on the two forms of Wz in docs/RIDE.md: :math:`W_z = 4.42\,a_B^{0.3}` and
:math:`W_z = (2\cdot10^4 \int B^2 G_a\,df)^{0.15}` are the same law up to the rounding of the
constant, since :math:`(2\cdot10^4)^{0.15} = 4.41728`; the first is 0.062 % larger. This module
uses the second (integral) form. Both are the weighted-RMS form of the index: for a single
harmonic they reproduce Sperling's per-frequency formula, whereas for a broadband spectrum they
weight the total B-weighted RMS rather than combining per-frequency indices as
:math:`(\sum W_{z,i}^{10})^{1/10}`.
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp

from .._checks import check_choice, check_positive, concrete_scalar
from .iso2631 import check_psd_grid_hz

__all__ = ["RATING_SCALE", "weighting", "wz", "rating_label"]

_AXES = ("vertical", "lateral")
_LATERAL_FACTOR = 1.25


def weighting(f_hz: Any, axis: str = "vertical") -> jnp.ndarray:
    r"""Sperling frequency weighting (magnitude, dimensionless):

    .. math::
        B_z(f) = 0.588\sqrt{\frac{1.911 f^2 + (0.25 f^2)^2}
                               {(1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2}},
        \qquad B_y = 1.25\,B_z

    (docs/RIDE.md, "Sperling ride index").

    Args:
        f_hz: frequency in Hz (>= 0, checked when concrete), any shape.
        axis: ``"vertical"`` (:math:`B_z`) or ``"lateral"`` (:math:`B_y`).

    Returns:
        :math:`B(f)` shaped like ``f_hz``.
    """
    check_choice("axis", axis, _AXES)
    check_positive("f_hz", f_hz, allow_zero=True, unit="Hz")
    f = jnp.asarray(f_hz)
    f = f.astype(jnp.result_type(f, 1.0))
    f2 = f * f
    num = 1.911 * f2 + (0.25 * f2) ** 2
    den = (1.0 - 0.277 * f2) ** 2 + (1.563 * f - 0.0368 * f2 * f) ** 2
    b = 0.588 * jnp.sqrt(num / den)
    return _LATERAL_FACTOR * b if axis == "lateral" else b


def wz(f_hz: Any, acc_psd_hz: Any, axis: str = "vertical") -> jnp.ndarray:
    r"""Sperling ride index :math:`W_z = \left(2\cdot10^4 \int B(f)^2 G_a(f)\,df\right)^{0.15}`
    (docs/RIDE.md; trapezoid rule on the given grid).

    Equivalently :math:`W_z \approx 4.42\,a_B^{0.3}` with the B-weighted RMS
    :math:`a_B = \sqrt{\int B^2 G_a\,df}` in m/s²; the two agree to 0.062 %
    (:math:`(2\cdot10^4)^{0.15} = 4.41728` vs 4.42), see the module notes.

    Args:
        f_hz: 1-D strictly ascending frequency grid, Hz (>= 0).
        acc_psd_hz: one-sided acceleration PSD per Hz on ``f_hz``, (m/s²)²/Hz, shaped
            ``(..., n_f)``.
        axis: ``"vertical"`` or ``"lateral"`` (selects :math:`B_z` or :math:`B_y`).

    Returns:
        :math:`W_z` (dimensionless), shaped ``(...,)``.
    """
    f, g = check_psd_grid_hz(f_hz, acc_psd_hz)
    b = weighting(f, axis)
    return (2.0e4 * jnp.trapezoid(b**2 * g, f, axis=-1)) ** 0.15


#: Sperling scale from docs/RIDE.md: (scale value, rating). :func:`rating_label` treats each value
#: as
#: the upper limit of its rating.
RATING_SCALE = (
    (1.0, "very good"),
    (2.0, "good"),
    (2.5, "fairly good"),
    (3.0, "satisfactory"),
    (3.5, "acceptable"),
    (4.0, "just fit to run"),
    (4.5, "not fit to run"),
)


def rating_label(wz: float) -> str:
    r"""Rating phrase for a Sperling index (docs/RIDE.md scale: 1 very good, 2 good, 2.5 fairly
    good, 3 satisfactory, 3.5 acceptable, 4 just fit to run, 4.5 not fit to run).

    The scale gives points, not ranges; a value receives the rating of the first scale point
    that it does not exceed (so 1.5 is "good", 4.0 "just fit to run"), and anything above 4
    is "not fit to run". See :data:`RATING_SCALE`.

    Args:
        wz: Sperling index Wz, dimensionless (a concrete number >= 0, not a traced value).

    Returns:
        the phrase (a ``str``, no physical units).
    """
    value = concrete_scalar("wz", wz, caller="rating_label")
    for upper, phrase in RATING_SCALE:
        if value <= upper:
            return phrase
    return RATING_SCALE[-1][1]
