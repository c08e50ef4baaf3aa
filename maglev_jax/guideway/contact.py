r"""Vehicle–guideway contact laws: the landing wheels of an EDS vehicle that rests on the
guideway until the magnets lift it (GA Urban Maglev §5.3–5.4). Used by
:mod:`maglev_jax.models.eds_takeoff` and :mod:`maglev_jax.models.eds_rigid6dof`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = ["wheel_force"]


def wheel_force(clearance, rate, k, c, width=1e-4):
    r"""Unilateral landing-wheel force [N] (upward on the vehicle) with a smooth positive part.

    With penetration δ = −clearance [m] (clearance > 0: wheels off the ground) and the smoothing
    length w = ``width`` [m],

    .. math::

        F_w = k\,w\,\mathrm{softplus}(δ/w) - c\,\dot{\mathrm{clearance}}\;σ(δ/w)

    i.e. a spring k [N/m] acting on the penetration and a damper c [N·s/m] gated by the logistic
    σ, both vanishing smoothly once the wheels are more than a few w off the ground
    (|F_w| < k·w·e^{−clearance/w}). The force is C^∞ in (clearance, rate), so adaptive solvers
    and reverse-mode gradients see no kink; the price is a residual force k·w·ln 2 at zero
    clearance (1.4 kN for k = 2e7 N/m, w = 0.1 mm) and a damper that may pull slightly while
    the wheels separate (bounded by c·|rate|·σ). ``rate`` is the clearance rate [m/s].

    Source: assumed — the GA paper (§5.3–5.4) starts the vehicle on its wheels but gives no wheel
    model; a softplus-smoothed penalty spring–damper is our choice.
    """
    s = -jnp.asarray(clearance) / width
    return k * width * jax.nn.softplus(s) - c * rate * jax.nn.sigmoid(s)
