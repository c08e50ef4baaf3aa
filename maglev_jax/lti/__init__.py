r"""Linear time-invariant systems: the state-space pytree, frequency responses, exact
discretisation and simulation, interconnection, and linearisation of the models' vector fields.

.. math::

    \dot x = A x + B u, \qquad y = C x + D u

Conventions (python-control's): frequency in rad/s; a frequency response is a complex array shaped
``(n_out, n_in, n_omega)``; time responses use exact zero- or first-order-hold discretisation via
the matrix exponential, stepped in lifted blocks of samples (:func:`lsim`); :func:`feedback`,
:func:`series`, :func:`parallel` and :func:`connect` (python-control's ``interconnect``, on named
signals) build closed loops from blocks.

Every function is pure and jit-, vmap- and grad-safe. A :class:`StateSpace` may carry leading batch
axes (``A`` shaped ``(..., n, n)``), e.g. the result of ``jax.vmap(model.state_space)(params)``;
:func:`freqresp` then returns ``(..., n_out, n_in, n_omega)`` in one call.

Layout: ``_statespace`` (the pytree), ``_freqresp``, ``_time`` (discretisation, simulation,
step metrics), ``_analysis`` (poles, stability, linearisation, python-control interop) and
``_connect`` (the interconnection blocks). Everything public is re-exported here and documented
as ``maglev_jax.lti.<name>``.
"""

from __future__ import annotations

from ._analysis import (
    characteristic_polynomial,
    hurwitz,
    is_stable,
    linearize,
    poles,
    to_control,
)
from ._connect import connect, feedback, parallel, series
from ._freqresp import MODAL_COND_LIMIT, freqresp, freqresp_with_rate
from ._statespace import StateSpace
from ._time import DiscreteStateSpace as DiscreteStateSpace  # public type, not in __all__ as before
from ._time import discretize, lsim, lsim_block, step_info

__all__ = [
    "StateSpace",
    "freqresp",
    "freqresp_with_rate",
    "discretize",
    "lsim",
    "lsim_block",
    "step_info",
    "poles",
    "is_stable",
    "linearize",
    "characteristic_polynomial",
    "hurwitz",
    "to_control",
    "MODAL_COND_LIMIT",
    "feedback",
    "series",
    "parallel",
    "connect",
]

# document (and check, tests/test_api.py) the functions where users find them: maglev_jax.lti.
# The classes keep their defining module: Python 3.11's inspect finds a class's source through
# its __module__'s file.
for _name in __all__:
    _obj = globals()[_name]
    if callable(_obj) and not isinstance(_obj, type):
        _obj.__module__ = __name__
del _name, _obj
