r"""Controllers: continuous-time LQR and the algebraic Riccati equation in pure JAX
(:mod:`~maglev_jax.control.lqr`), discrete-time LQR, the discrete Riccati equation and the exact
sampled-data (zero-order-hold) discretisation of plant and cost
(:mod:`~maglev_jax.control.dlqr`), the EMS gap controller with its observer, as a magnet block
for a host model and as the single-magnet model (:mod:`~maglev_jax.control.ems`), and the LSM
propulsion law (:mod:`~maglev_jax.control.propulsion`).
"""

from . import ems, propulsion
from .dlqr import dare, discretize_lq, dlqr, dlqr_continuous_cost
from .lqr import care, lqr

__all__ = [
    "care",
    "dare",
    "discretize_lq",
    "dlqr",
    "dlqr_continuous_cost",
    "ems",
    "lqr",
    "propulsion",
]
