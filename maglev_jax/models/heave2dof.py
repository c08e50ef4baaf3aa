r"""Two-dof heave model of the GA Urban Maglev vehicle (GA Urban Maglev §"2 dof model", eqs. 5, 8;
PAPERS.md §1a).

A magnet frame (bogie) of mass m1 rides on the magnetic primary "spring" k1 (damping c1) over the
guideway elevation r(t); the car body m2 rides on the secondary k2, c2 (displacements upward from
static equilibrium, z1 magnet frame, z2 car body):

.. math::

    m_1 \ddot z_1 &= -k_1 (z_1 - r) - c_1(\dot z_1 - \dot r)
                    - k_2 (z_1 - z_2) - c_2(\dot z_1 - \dot z_2)\\
    m_2 \ddot z_2 &= -k_2 (z_2 - z_1) - c_2(\dot z_2 - \dot z_1)

State layout ``(magnet_disp, carbody_disp, magnet_vel, carbody_vel)`` = (z1, z2, ż1, ż2) [m, m/s].
Inputs ``("guideway", "guideway_rate")`` = (r [m], ṙ [m/s]): with c1 > 0 the guideway's velocity
enters through the primary damper, so it is an input of its own. In the frequency domain
ṙ = jω r: use :func:`freqresp_guideway` (or ``lti.freqresp_with_rate``), which combines the two
into the response to the elevation alone; in the time domain feed both columns to ``lti.lsim``.
With c1 = 0 (the paper's case) the ``guideway_rate`` column of B is zero.

Outputs: ``carbody_acc`` z̈2 [m/s²], ``carbody_disp`` z2 [m], ``gap`` z1 − r (magnet frame minus
guideway, the levitation-gap variation) [m], ``stroke`` z2 − z1 (secondary deflection) [m].
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import lti
from .._checks import check_choice, check_positive

__all__ = [
    "Params",
    "state_space",
    "freqresp_guideway",
    "natural_frequencies",
    "STATES",
    "INPUTS",
    "OUTPUTS",
]

STATES = ("magnet_disp", "carbody_disp", "magnet_vel", "carbody_vel")
INPUTS = ("guideway", "guideway_rate")
OUTPUTS = ("carbody_acc", "carbody_disp", "gap", "stroke")

#: Car-body-side masses of the GA paper by load case [kg] (PAPERS.md §1: 9 500 kg empty,
#: 13 000 kg half full, 16 500 kg full).
_GA_CARBODY_MASS = {"empty": 9500.0, "half": 13000.0, "full": 16500.0}


def _as_float(x):
    return jnp.asarray(x, dtype=jnp.result_type(float))


class Params(eqx.Module):
    r"""Parameters of the two-dof heave model. Every field is a float array (differentiable).

    Concrete values are validated (masses and stiffnesses > 0, dampings ≥ 0, all finite:
    ``ValueError`` naming the field); traced values (inside ``jit``/``grad``/``vmap``) are not.
    """

    m1: jax.Array = eqx.field(converter=_as_float)
    """Magnet-frame (levitation primary) mass [kg]."""
    m2: jax.Array = eqx.field(converter=_as_float)
    """Car-body mass [kg]."""
    k1: jax.Array = eqx.field(converter=_as_float)
    """Primary (magnetic) stiffness [N/m]."""
    c1: jax.Array = eqx.field(converter=_as_float)
    """Primary damping [N·s/m]."""
    k2: jax.Array = eqx.field(converter=_as_float)
    """Secondary stiffness [N/m]."""
    c2: jax.Array = eqx.field(converter=_as_float)
    """Secondary damping [N·s/m]."""

    def __check_init__(self):
        for name in ("m1", "m2", "k1", "k2"):
            check_positive(name, getattr(self, name))
        for name in ("c1", "c2"):
            check_positive(name, getattr(self, name), allow_zero=True)

    @classmethod
    def ga_urban_maglev(cls, load: str = "half") -> Params:
        r"""The GA Urban Maglev values (GA eq. 8, at 20 m/s).

        k1 = 2.728e7 N/m (velocity dependent in the paper; this is its 20 m/s value), c1 = 0
        (the paper assumes no magnetic damping), k2 = 3.317e5 N/m, c2 = 2.8e4 N·s/m.
        m2 = 13 000 kg (``load="half"``, the paper's case), 16 500 kg (``"full"``) or 9 500 kg
        (``"empty"``) — the vehicle masses the paper quotes, used as the car-body side as the paper
        does. m1 = 4 860 kg is assumed: the 1-D model does not state it; it is the six-dof model's
        levitation-primary mass, and it places the peaks near the paper's (≈0.8 Hz and ≈11.9 Hz).
        """
        check_choice("load", load, tuple(_GA_CARBODY_MASS))
        return cls(
            m1=4860.0,
            m2=_GA_CARBODY_MASS[load],
            k1=2.728e7,
            c1=0.0,
            k2=3.317e5,
            c2=2.8e4,
        )


def state_space(params: Params) -> lti.StateSpace:
    r"""The linear model as an :class:`lti.StateSpace` (states, inputs, outputs: module docstring).

    .. math::

        \dot x = A x + B \begin{bmatrix} r \\ \dot r\end{bmatrix}, \quad
        A = \begin{bmatrix} 0 & I \\ -M^{-1}K & -M^{-1}C_d \end{bmatrix}
    """
    p = params
    m1, m2, k1, c1, k2, c2 = p.m1, p.m2, p.k1, p.c1, p.k2, p.c2
    z = jnp.zeros_like(m1)
    one = jnp.ones_like(m1)
    # accelerations as rows over (z1, z2, v1, v2) and over (r, rdot)
    acc1 = jnp.stack([-(k1 + k2) / m1, k2 / m1, -(c1 + c2) / m1, c2 / m1])
    acc2 = jnp.stack([k2 / m2, -k2 / m2, c2 / m2, -c2 / m2])
    acc1_u = jnp.stack([k1 / m1, c1 / m1])
    acc2_u = jnp.stack([z, z])
    A = jnp.stack(
        [
            jnp.stack([z, z, one, z]),
            jnp.stack([z, z, z, one]),
            acc1,
            acc2,
        ]
    )
    B = jnp.stack([jnp.stack([z, z]), jnp.stack([z, z]), acc1_u, acc2_u])
    C = jnp.stack(
        [
            acc2,  # carbody_acc
            jnp.stack([z, one, z, z]),  # carbody_disp
            jnp.stack([one, z, z, z]),  # gap = z1 - r
            jnp.stack([-one, one, z, z]),  # stroke = z2 - z1
        ]
    )
    D = jnp.stack([acc2_u, jnp.stack([z, z]), jnp.stack([-one, z]), jnp.stack([z, z])])
    return lti.StateSpace(A, B, C, D, inputs=INPUTS, outputs=OUTPUTS, states=STATES)


def freqresp_guideway(params: Params, omega, outputs=OUTPUTS, **kwargs) -> jax.Array:
    r"""Frequency response of ``outputs`` to the guideway elevation r [m], with ṙ = jω r combined.

    Returns complex ``(n_out, 1, n_omega)``; ω in rad/s. E.g. ``carbody_disp`` is the paper's
    displacement transfer function T(ω) (GA eq. 1) and ``carbody_acc`` is −ω² T(ω).
    Keyword arguments go to ``lti.freqresp``.
    """
    sys = state_space(params).select(outputs=outputs)
    return lti.freqresp_with_rate(sys, omega, "guideway", "guideway_rate", **kwargs)


def natural_frequencies(params: Params) -> tuple[jax.Array, jax.Array]:
    r"""Uncoupled natural frequencies of GA eq. 5 [rad/s]: ω1 = √(k1/m1), ω2 = √(k2/m2)."""
    return jnp.sqrt(params.k1 / params.m1), jnp.sqrt(params.k2 / params.m2)
