"""Run under EQX_ON_ERROR=nan by tests/test_runtime_nan_mode.py: each traced bad value must come
back as NaN (and a simulation as not ok), never as a finite number. Prints one JSON object."""

import json

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from maglev_jax import lti  # noqa: E402
from maglev_jax.simulate import simulate  # noqa: E402

sys = lti.StateSpace(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)))
y = jax.jit(lambda dt: lti.lsim(sys, np.ones((10, 1)), dt))(-0.01)
tr = jax.jit(lambda t1: simulate(lambda t, y, a: -y, jnp.ones(2), t1, n_save=4, throw=False))(
    jnp.nan
)
print(
    json.dumps(
        {
            "lsim_all_nan": bool(np.all(np.isnan(np.asarray(y)))),
            "simulate_ok": bool(tr.ok),
            "simulate_all_nan": bool(np.all(np.isnan(np.asarray(tr.ys)))),
        }
    )
)
