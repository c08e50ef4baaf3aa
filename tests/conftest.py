"""Test configuration: float64 everywhere, before any JAX array is created."""

import jax

jax.config.update("jax_enable_x64", True)
