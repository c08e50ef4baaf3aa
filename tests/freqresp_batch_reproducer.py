"""The design batch of issue 24, run as a script by tests/test_freqresp_no_hang.py: a vmapped
(k2, c2) frequency-response batch of the heave model, N = 1000 designs × 64 frequencies.

Before the Hessenberg path, about one run in seven never returned (two batch-parallel LAPACK
kernels wedged jaxlib 0.10's intra-op thread pool; docs/known-issues.md)."""

import sys

import equinox as eqx
import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from maglev_jax.models import heave2dof  # noqa: E402

method = sys.argv[1] if len(sys.argv) > 1 else "auto"
p = heave2dof.Params.ga_urban_maglev("half", k1="eq8")  # the printed design: no force-law solve
w = 2 * np.pi * np.geomspace(0.5, 50, 64)


def case(k2, c2):
    q = eqx.tree_at(lambda q: (q.k2, q.c2), p, (k2, c2))
    H = heave2dof.freqresp_guideway(q, w, outputs="carbody_acc", method=method)[0, 0]
    return {"peak": jnp.max(jnp.abs(H)), "mag": jnp.abs(H)}


N = 1000
out = jax.jit(jax.vmap(case))(jnp.linspace(2e5, 5e5, N), jnp.linspace(1e4, 6e4, N))
print(float(out["peak"][0]))
