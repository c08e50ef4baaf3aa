r"""Controllers: continuous-time LQR and the algebraic Riccati equation in pure JAX
(:mod:`~maglev_jax.control.lqr`), the EMS gap controller with its observer, as a magnet block
for a host model and as the single-magnet model (:mod:`~maglev_jax.control.ems`), and the LSM
propulsion law (:mod:`~maglev_jax.control.propulsion`).
"""

from . import ems, propulsion
from .lqr import care, lqr

__all__ = ["care", "ems", "lqr", "propulsion"]
