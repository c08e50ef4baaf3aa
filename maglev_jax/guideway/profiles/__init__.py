r"""Seeded guideway irregularity profiles: PSD synthesis and a differentiable lookup type.

A guideway profile is *data* (docs/ARCHITECTURE.md, "Excitation is data"): it is synthesised once
from a one-sided spatial PSD (conventions of :mod:`maglev_jax.guideway.spectra`: wavenumber
``Ω`` in rad/m, ``σ² = ∫₀^∞ G_Ω dΩ``) on a uniform grid, and looked up inside vector fields by
interpolation, never re-summed from cosines per step.

* :class:`Profile` — samples ``elevation`` (and optionally ``alignment``) in m on the grid
  ``x_j = x0 + j·dx``, ``j = 0..n−1``; :meth:`Profile.value` / :meth:`Profile.slope` interpolate
  them with a C¹ cubic Hermite interpolant (see below), :meth:`Profile.averaged` applies the
  pad/magnet moving average, :meth:`Profile.sample` gives the time series a vehicle at constant
  speed sees.
* :func:`synthesize` — random-phase (Rice/Shinozuka) synthesis from a spectrum callable
  (docs/RIDE.md, "Profile synthesis").
* :func:`random_walk_modules` — guideway modules with random-walk (or independent) joint errors,
  straight between joints (GA Urban Maglev eq. 2, docs/PAPERS.md §1a).

Interpolation
-------------
Cubic Hermite on each interval ``[x_j, x_{j+1}]`` with node slopes from central differences
``m_j = (y_{j+1} − y_{j−1})/(2dx)`` (second-order one-sided ``(−3y_0 + 4y_1 − y_2)/(2dx)`` and
``(3y_{n−1} − 4y_{n−2} + y_{n−3})/(2dx)`` at the two ends; linear for n = 2). The interpolant
passes through the samples, is C¹ (its second derivative jumps at the nodes), and
:meth:`Profile.slope` is the exact derivative of :meth:`Profile.value`'s interpolant (so
``jax.grad(value) == slope``). For a unit sinusoid of wavenumber Ω the value error is about
``(Ω·dx)³/60`` (four times that in the two end intervals) and the slope error about
``Ω·(Ω·dx)²/6``, so it is good for ``Ω·dx ≪ 1``; a component near the grid's Nyquist ``π/dx``
is held by the samples but not reproduced between them (choose ``dx`` about a tenth of the
shortest wavelength you care about). Both are pure ``jax.numpy`` (floor index +
clip), differentiable with respect to ``x`` and to the samples, and ``jit``/``vmap``-safe.

Grid scalars given as Python/NumPy numbers (``x0``, ``dx``, ``omega_max``) are stored as NumPy
0-d float64 arrays, so they stay concrete inside ``jit`` (the sample count of
:meth:`Profile.averaged` and the checks of :meth:`Profile.sample` need them); JAX arrays and
tracers are stored as given.

Errors follow :mod:`maglev_jax._checks` (docs/errors.md): ``ValueError``/``TypeError`` naming
the argument on concrete values. With a traced speed, time step or start (``jit``/``vmap`` over
speeds, a :func:`maglev_jax.sweep.sweep`), :meth:`Profile.sample` and :class:`Traverse` (given
``t_end``) check the same conditions at run time, once per call/construction (``equinox.error_if``:
an error naming the argument by default, NaN under ``EQX_ON_ERROR=nan``), so a span that leaves
the profile or a ``dt`` that aliases never comes back as a held, finite excitation.
:meth:`Profile.value`/:meth:`Profile.slope` at traced points are not checked (they clip:
documented there).
"""


# _sample (redundant alias): the unchecked sampling kernel, which tests/test_runtime_errors.py
# compares Profile.sample against.
from .profile import Profile, Traverse
from .profile import _sample as _sample
from .synthesis import random_walk_modules, synthesize

__all__ = [
    "Profile",
    "Traverse",
    "random_walk_modules",
    "synthesize",
]
