r"""Seeded guideway irregularity profiles: PSD synthesis and a differentiable lookup type.

A guideway profile is *data* (ARCHITECTURE.md, "Excitation is data"): it is synthesised once
from a one-sided spatial PSD (conventions of :mod:`maglev_jax.guideway.spectra`: wavenumber
``Ω`` in rad/m, ``σ² = ∫₀^∞ G_Ω dΩ``) on a uniform grid, and looked up inside vector fields by
interpolation, never re-summed from cosines per step.

* :class:`Profile` — samples ``elevation`` (and optionally ``alignment``) in m on the grid
  ``x_j = x0 + j·dx``, ``j = 0..n−1``; :meth:`Profile.value` / :meth:`Profile.slope` interpolate
  them with a C¹ cubic Hermite interpolant (see below), :meth:`Profile.averaged` applies the
  pad/magnet moving average, :meth:`Profile.sample` gives the time series a vehicle at constant
  speed sees.
* :func:`synthesize` — random-phase (Rice/Shinozuka) synthesis from a spectrum callable
  (RIDE.md, "Profile synthesis").
* :func:`random_walk_modules` — guideway modules with random-walk (or independent) joint errors,
  straight between joints (GA Urban Maglev eq. 2, PAPERS.md §1a).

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

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.special
import numpy as np

from maglev_jax._checks import (
    check_choice,
    check_finite,
    check_positive,
    is_concrete,
    positive_message,
    runtime_checks,
)

__all__ = [
    "Profile",
    "Traverse",
    "hermite_lookup",
    "hermite_tangents",
    "random_walk_modules",
    "synthesize",
]

_COMPONENTS = ("elevation", "alignment")
_METHODS = ("ifft", "sum")
_JOINTS = ("random_walk", "independent")
# Relative tolerance for "inside the profile's range" (float rounding of x_start + V·t).
_RANGE_RTOL = 1e-9


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def _float_array(x: Any) -> jax.Array:
    """``x`` as a JAX array of an inexact dtype (integers promoted to the default float)."""
    if isinstance(x, jax.Array):  # arrays and tracers
        return x if jnp.issubdtype(x.dtype, jnp.inexact) else x.astype(jnp.result_type(float))
    x = np.asarray(x)
    dtype = x.dtype if np.issubdtype(x.dtype, np.inexact) else np.dtype(float)
    # An explicit dtype makes this a plain transfer (no per-shape compilation of a copy).
    return jnp.asarray(x, dtype=jax.dtypes.canonicalize_dtype(dtype))


def _grid_scalar(name: str, v: Any) -> Any:
    """A 0-d grid scalar: NumPy float64 for Python/NumPy numbers (stays concrete under jit),
    the JAX array/tracer itself otherwise."""
    out = _float_array(v) if isinstance(v, jax.Array) else np.asarray(v, dtype=np.float64)
    if out.ndim != 0:
        raise ValueError(f"{name} must be a scalar; got shape {out.shape}")
    return out


def _concrete_float(x: Any) -> float | None:
    """``float(x)`` when ``x`` is concrete, else ``None``."""
    return float(np.asarray(x)) if is_concrete(x) else None


def _static_positive(name: str, x: Any, unit: str) -> float:
    """A concrete, finite, > 0 Python float (structure-defining arguments: sample counts)."""
    if not is_concrete(x):
        raise TypeError(
            f"{name} must be a concrete number (it fixes array shapes); got a traced value"
        )
    if np.ndim(x) != 0:
        raise ValueError(f"{name} must be a scalar; got shape {np.shape(x)}")
    check_positive(name, x, unit=unit)
    return float(np.asarray(x))


def _check_key(key: Any) -> None:
    """TypeError naming ``key`` unless it is one JAX PRNG key (typed or legacy uint32 (2,))."""
    dtype = getattr(key, "dtype", None)
    shape = getattr(key, "shape", None)
    if dtype is not None and jax.dtypes.issubdtype(dtype, jax.dtypes.prng_key):
        if shape != ():
            raise TypeError(
                f"key must be a single PRNG key (shape ()); got a key array of shape {shape} "
                "(vmap over keys instead)"
            )
        return
    if (
        isinstance(key, jax.Array | np.ndarray)
        and dtype == np.dtype(np.uint32)
        and tuple(shape) == (2,)
    ):
        return
    raise TypeError(
        "key must be a JAX PRNG key (jax.random.key(seed) or legacy jax.random.PRNGKey(seed), "
        f"uint32 of shape (2,)); got {type(key).__name__}"
        + (f" of dtype {dtype} and shape {shape}" if dtype is not None else f" {key!r}")
    )


def _grid_count(length: float, dx: float) -> int:
    """Number of grid intervals N = round(length/dx) (>= 1)."""
    check_positive("dx", dx, unit="m")
    if not dx < length:
        raise ValueError(f"dx must be < length = {length!r} m; got {dx!r}")
    return max(1, int(round(length / dx)))


def _tangents(y: jax.Array) -> jax.Array:
    """Hermite tangents ``d_j = m_j·dx``: central differences, second-order one-sided at the
    ends (first-order, i.e. linear interpolation, for two samples)."""
    if y.shape[0] == 2:
        return jnp.concatenate([y[1:] - y[:1], y[1:] - y[:1]])
    d_first = 0.5 * (-3.0 * y[0:1] + 4.0 * y[1:2] - y[2:3])
    d_last = 0.5 * (3.0 * y[-1:] - 4.0 * y[-2:-1] + y[-3:-2])
    d_mid = 0.5 * (y[2:] - y[:-2])
    return jnp.concatenate([d_first, d_mid, d_last])


def _locate(x0: Any, dx: Any, n: int, x: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Interval index ``j`` in 0..n−2 and local coordinate ``t ∈ [0, 1]`` (clipped to range)."""
    s = jnp.clip((x - x0) / dx, 0.0, n - 1.0)
    j = jnp.clip(jnp.floor(s), 0, n - 2)
    t = s - j
    return j.astype(jnp.int32), t


# The numerical kernels are jitted (cached per shape) so eager calls cost one dispatch, not one
# per jnp operation; inside an outer jit/vmap/grad they simply inline.


@functools.partial(jax.jit, static_argnames=("derivative",))
def _hermite(y: jax.Array, x0: Any, dx: Any, x: jax.Array, derivative: bool) -> jax.Array:
    """The C¹ cubic Hermite interpolant of ``y`` (or its x-derivative) at ``x``."""
    return _hermite_value_and_slope(y, x0, dx, x)[1 if derivative else 0]


@functools.partial(jax.jit, static_argnames=("dx", "pad_length", "n_new"))
def _moving_average(y: jax.Array, dx: float, pad_length: float, n_new: int) -> jax.Array:
    r"""Samples of the moving average over ``pad_length`` on ``x0 + L_p/2 + j·dx``.

    The window of sample j is ``[x0 + j·dx, x0 + j·dx + L_p]``: its lower end is grid node j and
    its upper end lies the same fraction ``f`` into an interval for every j, so the exact integral
    of the Hermite interpolant is a difference of the node-cumulative integral plus one partial
    interval at the fixed ``f`` — static slices, no gathers (which XLA executes slowly when a
    sweep vmaps over per-case profiles)."""
    d = _tangents(y)
    per_interval = dx * (0.5 * (y[:-1] + y[1:]) + (d[:-1] - d[1:]) / 12.0)
    cumulative = jnp.concatenate([jnp.zeros((1,), per_interval.dtype), jnp.cumsum(per_interval)])
    s = pad_length / dx
    m = int(math.floor(s * (1 + _RANGE_RTOL)))
    f = max(s - m, 0.0)
    # one extra (unused when f = 0) node so the slices stay in range
    yp = jnp.concatenate([y, y[-1:]])
    dp = jnp.concatenate([d, d[-1:]])
    ya, da = yp[m : m + n_new], dp[m : m + n_new]
    yb, db = yp[m + 1 : m + 1 + n_new], dp[m + 1 : m + 1 + n_new]
    f2, f3, f4 = f * f, f**3, f**4
    partial = (
        (0.5 * f4 - f3 + f) * ya
        + (0.25 * f4 - 2.0 * f3 / 3.0 + 0.5 * f2) * da
        + (-0.5 * f4 + f3) * yb
        + (0.25 * f4 - f3 / 3.0) * db
    )
    upper = cumulative[m : m + n_new] + dx * partial
    return (upper - cumulative[:n_new]) / pad_length


def hermite_tangents(y: jax.Array) -> jax.Array:
    """Node tangents of the profiles' C¹ cubic Hermite interpolant for samples ``y`` (n,):
    compute them once and pass them to :func:`hermite_lookup` when the same samples are looked
    up many times (e.g. in a vector field). Returns the tangents in sample units per grid step
    ([m] for samples in m: dy/dx·dx), shape (n,). Source: cubic Hermite with central-difference
    slopes (module docstring, "Interpolation")."""
    return _tangents(y)


def hermite_lookup(y: jax.Array, d: jax.Array, x0: Any, dx: Any, x: Any):
    """Value and x-derivative of the Hermite interpolant of samples ``y`` on ``x0 + j·dx`` with
    tangents ``d`` (:func:`hermite_tangents`) at ``x`` (clipped to the grid's range): the
    interpolant of :meth:`Profile.value` / :meth:`Profile.slope`. With ``y`` in [m] and
    ``x0``, ``dx``, ``x`` in [m]: ``(value [m], slope [m/m])``. Source: cubic Hermite basis
    (module docstring, "Interpolation")."""
    j, t = _locate(x0, dx, y.shape[0], x)
    y0, y1, d0, d1 = y[j], y[j + 1], d[j], d[j + 1]
    t2 = t * t
    t3 = t2 * t
    value = (
        (2 * t3 - 3 * t2 + 1) * y0
        + (t3 - 2 * t2 + t) * d0
        + (-2 * t3 + 3 * t2) * y1
        + (t3 - t2) * d1
    )
    slope = ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * d0 + (3 * t2 - 2 * t) * d1) / dx
    return value, slope


def _hermite_value_and_slope(y: jax.Array, x0: Any, dx: Any, x: jax.Array):
    """Value and x-derivative of the Hermite interpolant at ``x`` from one shared lookup."""
    return hermite_lookup(y, _tangents(y), x0, dx, x)


@functools.partial(jax.jit, static_argnames=("n_steps",))
def _sample(
    y: jax.Array, x0: Any, dx: Any, x_start: Any, speed: Any, dt: Any, n_steps: int
) -> tuple[jax.Array, jax.Array]:
    x = x_start + speed * (dt * jnp.arange(n_steps))
    value, slope = _hermite_value_and_slope(y, x0, dx, x)
    return value, speed * slope


def _runtime_tol(*xs: Any) -> float:
    """Relative tolerance of the run-time range checks: the eager ``_RANGE_RTOL`` (float64), or a
    few ulps of the computation's dtype when that is coarser (float32 mode)."""
    dtype = jnp.result_type(*xs)
    return max(_RANGE_RTOL, 8.0 * float(jnp.finfo(dtype).eps))


def _span_checks(
    profile: Profile, x_start: Any, speed: Any, duration: Any, what: str, span: str
) -> list[tuple[Any, str]]:
    """Run-time ``(bad, message)`` pairs for a traversal ``x_start + speed·[0, duration]`` of
    ``profile`` (the traced counterpart of the eager span checks): ``what`` names the arguments
    that set the span (e.g. ``"n_steps/speed"``), ``span`` its formula for the message."""
    x0, dx = profile.x0, profile.dx
    hi = x0 + (profile.n - 1) * dx
    rtol = _runtime_tol(x_start, speed, duration, x0, dx)
    tol = rtol * jnp.maximum(jnp.maximum(jnp.abs(x0), jnp.abs(hi)), dx)
    x_end = x_start + speed * duration
    lo_c, hi_c = _concrete_float(x0), _concrete_float(hi)
    rng = (
        f"[{lo_c!r}, {hi_c!r}] m" if lo_c is not None and hi_c is not None else "[x0, x0 + length]"
    )
    return [
        (
            ~jnp.isfinite(x_start) | (x_start < x0 - tol) | (x_start > hi + tol),
            f"x_start must lie in the profile's range {rng} (run-time check of a traced value)",
        ),
        (
            ~jnp.isfinite(x_end) | (x_end > hi + tol),
            f"{what}: the traversed span [x_start, {span}] must stay inside the profile's range "
            f"{rng}; it runs off the end (run-time check of a traced value: lengthen the profile "
            "or shorten the traversal)",
        ),
    ]


# --------------------------------------------------------------------------------------------
# Profile
# --------------------------------------------------------------------------------------------


class Profile(eqx.Module):
    r"""Guideway irregularity samples on a uniform grid ``x_j = x0 + j·dx``, ``j = 0..n−1`` [m]
    (fields below).

    Lookup (:meth:`value`, :meth:`slope`) is the C¹ cubic Hermite interpolant with
    central-difference node slopes described in the module docstring. Points outside
    ``[x0, x0 + length]`` raise ``ValueError`` naming ``x`` when ``x`` and the grid are
    concrete; under ``jit``/``vmap``/``grad`` (traced) they are clipped to the end points (the
    value is held and the slope is that of the end interval).
    """

    elevation: jax.Array
    """Vertical irregularity samples [m], shape (n,), n >= 2."""
    alignment: jax.Array | None
    """Lateral irregularity samples [m], shape (n,), or ``None``."""
    x0: jax.Array
    """Grid origin [m] (scalar)."""
    dx: jax.Array
    """Grid spacing [m] (scalar, > 0)."""
    omega_max: jax.Array
    """Highest wavenumber the profile holds [rad/m]: ``π/dx`` (the grid's Nyquist, the
    default) or the band limit it was synthesised with; :meth:`sample` uses it for its
    time-step check."""

    def __init__(
        self,
        elevation: Any,
        alignment: Any = None,
        x0: Any = 0.0,
        dx: Any = None,
        omega_max: Any = None,
    ):
        if dx is None:
            raise TypeError("dx (grid spacing, m) is required")
        self.elevation = _float_array(elevation)
        self.alignment = None if alignment is None else _float_array(alignment)
        self.x0 = _grid_scalar("x0", x0)
        self.dx = _grid_scalar("dx", dx)
        if omega_max is None:
            with np.errstate(divide="ignore"):  # dx <= 0 is reported by __check_init__
                omega_max = np.pi / self.dx
        self.omega_max = _grid_scalar("omega_max", omega_max)

    def __check_init__(self):
        if self.elevation.ndim != 1 or self.elevation.shape[0] < 2:
            raise ValueError(
                f"elevation must be a 1-D array of at least 2 samples; got shape "
                f"{self.elevation.shape}"
            )
        if self.alignment is not None and self.alignment.shape != self.elevation.shape:
            raise ValueError(
                f"alignment must have the shape of elevation {self.elevation.shape}; got "
                f"{self.alignment.shape}"
            )
        check_positive("dx", self.dx, unit="m")
        check_finite("x0", self.x0)
        check_positive("omega_max", self.omega_max, unit="rad/m")

    # -- grid ---------------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.elevation.shape[0]

    @property
    def length(self) -> jax.Array:
        """Covered length ``(n − 1)·dx``, m."""
        return (self.n - 1) * self.dx

    @property
    def x(self) -> jax.Array:
        """Grid positions ``x0 + j·dx``, m, shape ``(n,)``."""
        if isinstance(self.x0, np.ndarray) and isinstance(self.dx, np.ndarray):
            return _float_array(self.x0 + self.dx * np.arange(self.n))
        return self.x0 + self.dx * jnp.arange(self.n)

    def _samples(self, component: str) -> jax.Array:
        check_choice("component", component, _COMPONENTS)
        if component == "alignment" and self.alignment is None:
            raise ValueError("component='alignment' requested but this profile has no alignment")
        return self.elevation if component == "elevation" else self.alignment

    def _check_inside(self, x: jax.Array) -> None:
        if not (is_concrete(x) and is_concrete((self.x0, self.dx))):
            return
        xv = np.asarray(x, dtype=float)
        check_finite("x", xv)
        lo = float(np.asarray(self.x0))
        hi = lo + float(np.asarray(self.length))
        tol = _RANGE_RTOL * max(abs(lo), abs(hi), float(np.asarray(self.dx)))
        if xv.size and (xv.min() < lo - tol or xv.max() > hi + tol):
            raise ValueError(
                f"x must lie in the profile's range [x0, x0 + length] = [{lo!r}, {hi!r}] m; "
                f"got values in [{xv.min()!r}, {xv.max()!r}]"
            )

    # -- lookup -------------------------------------------------------------------------------

    def value(self, x: Any, component: str = "elevation") -> jax.Array:
        r"""Interpolated irregularity at ``x`` (any shape), m.

        Args:
            x: positions along the guideway, m, inside ``[x0, x0 + length]`` (``ValueError``
                naming ``x`` otherwise when concrete; clipped when traced).
            component: ``"elevation"`` or ``"alignment"`` (static).

        Returns:
            The C¹ cubic Hermite interpolant of the samples, shape of ``x``.
        """
        y = self._samples(component)
        x = _float_array(x)
        self._check_inside(x)
        return _hermite(y, self.x0, self.dx, x, derivative=False)

    def slope(self, x: Any, component: str = "elevation") -> jax.Array:
        r"""``d value/dx`` at ``x`` (any shape), m/m: the exact derivative of :meth:`value`'s
        interpolant (continuous, since the interpolant is C¹). Same range rules as
        :meth:`value`."""
        y = self._samples(component)
        x = _float_array(x)
        self._check_inside(x)
        return _hermite(y, self.x0, self.dx, x, derivative=True)

    # -- pad averaging ------------------------------------------------------------------------

    def averaged(self, pad_length: Any) -> Profile:
        r"""Moving average over a pad/magnet of length ``L_p``.

        ``ȳ(x) = (1/L_p)·∫_{x−L_p/2}^{x+L_p/2} y(s) ds``.

        In the wavenumber domain this multiplies the PSD by ``[sin(ΩL_p/2)/(ΩL_p/2)]²``, the
        factor :func:`maglev_jax.guideway.spectra.pad_averaging` (GA Urban Maglev eq. 7) with
        ``ω = Ω·V`` at any speed ``V``. Computed in the space domain from the cumulative
        integral of the samples — the trapezoid rule plus the Hermite end correction, i.e. the
        exact integral of :meth:`value`'s interpolant — differenced over ``±L_p/2``, so the
        result is the exact moving average of the interpolant at the new grid points (any
        ``L_p``, not only multiples of ``dx``).

        Args:
            pad_length: averaging length ``L_p``, m; ``0 < L_p <= length − dx``. Concrete (it
                fixes the new sample count), as must be the profile's ``x0``/``dx``.

        Returns:
            A :class:`Profile` on the shrunken valid range ``[x0 + L_p/2, x0 + length − L_p/2]``
            with the same ``dx`` and ``omega_max`` (averaging attenuates, it adds no content):
            ``x0' = x0 + L_p/2``, ``n' = floor((length − L_p)/dx) + 1``. Both components are
            averaged when present.
        """
        if not is_concrete(pad_length):
            raise TypeError(
                "pad_length must be concrete (it fixes the averaged profile's sample count); "
                "got a traced value"
            )
        if np.ndim(pad_length) != 0:
            raise ValueError(f"pad_length must be a scalar; got shape {np.shape(pad_length)}")
        check_positive("pad_length", pad_length, unit="m")
        dx = _concrete_float(self.dx)
        if dx is None:
            raise TypeError(
                "averaged() needs a concrete grid spacing dx; this profile's dx is traced "
                "(average inside the function that builds the profile, or outside jit)"
            )
        lp = float(np.asarray(pad_length))
        length = (self.n - 1) * dx
        if not lp <= length - dx * (1 - _RANGE_RTOL):
            raise ValueError(
                f"pad_length must be > 0 and <= length - dx = {length - dx!r} m (the averaged "
                f"profile needs at least 2 samples); got {lp!r}"
            )
        n_new = int(math.floor((length - lp) / dx * (1 + _RANGE_RTOL))) + 1
        x0_new = self.x0 + 0.5 * lp

        def average(y: jax.Array) -> jax.Array:
            return _moving_average(y, float(np.asarray(self.dx)), lp, n_new)

        return Profile(
            average(self.elevation),
            None if self.alignment is None else average(self.alignment),
            x0_new,
            self.dx,
            self.omega_max,
        )

    # -- time series --------------------------------------------------------------------------

    def sample(
        self,
        speed: Any,
        dt: Any,
        n_steps: int,
        x_start: Any = None,
        component: str = "elevation",
    ) -> tuple[jax.Array, jax.Array]:
        r"""Irregularity and its rate seen at constant speed along ``x_k = x_start + V·k·dt``.

        Args:
            speed: vehicle speed ``V``, m/s, > 0 (may be traced, e.g. ``vmap`` over speeds:
                checked at run time, below).
            dt: time step, s, > 0. Must resolve the profile: the highest wavenumber
                ``omega_max`` appears at the temporal frequency ``V·omega_max`` rad/s, which
                must not exceed the sampling Nyquist ``π/dt``; otherwise ``ValueError`` naming
                ``dt`` with the largest allowed ``dt = π/(V·omega_max)`` (for the default
                ``omega_max = π/dx``: ``dt <= dx/V``, at most one grid step per time step).
                Band-limit the profile (``synthesize(..., omega_max=...)``) to use a coarser dt.
            n_steps: number of samples (static Python int >= 1).
            x_start: start position, m (default ``x0``).
            component: ``"elevation"`` or ``"alignment"``.

        Returns:
            ``(value, rate)``, each shape ``(n_steps,)``: ``value = profile.value(x_k)`` in m and
            ``rate = V·profile.slope(x_k)`` in m/s. The traversed span
            ``[x_start, x_start + V·(n_steps − 1)·dt]`` must lie inside the profile
            (``ValueError`` naming ``n_steps``/``speed`` when concrete).

        Traced ``speed``/``dt``/``x_start`` (``jit``, ``vmap`` over speeds, a sweep): the same
        conditions (speed and dt finite and > 0, the dt limit, ``x_start`` and the span inside
        the profile) are checked at run time, once per call (docs/errors.md): an
        ``equinox.EquinoxRuntimeError`` (``jax.errors.JaxRuntimeError`` under a plain
        ``jax.jit``) naming the argument, or NaN samples under ``EQX_ON_ERROR=nan``; valid
        values give the same samples as before, bit for bit, and stay differentiable.
        """
        if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 1:
            raise ValueError(f"n_steps must be a Python int >= 1; got {n_steps!r}")
        for name, v in (("speed", speed), ("dt", dt), ("x_start", x_start)):
            if np.ndim(v) != 0:
                raise ValueError(f"{name} must be a scalar (vmap for several); got {np.shape(v)}")
        check_positive("speed", speed, unit="m/s")
        check_positive("dt", dt, unit="s")
        y = self._samples(component)
        # concreteness of the arguments as given: inside jit the conversion below is staged, so a
        # Python number would look traced after it
        given = (speed, dt, self.x0 if x_start is None else x_start)
        v_c, dt_c, xs_c = (_concrete_float(a) for a in given)
        speed = _float_array(speed)
        dt = _float_array(dt)
        x_start = self.x0 if x_start is None else _float_array(x_start)

        w_c = _concrete_float(self.omega_max)
        if v_c is not None and dt_c is not None and w_c is not None:
            dt_max = np.pi / (v_c * w_c)
            if dt_c > dt_max * (1 + 1e-12):
                raise ValueError(
                    f"dt must be <= pi/(speed*omega_max) = {dt_max!r} s so that the profile's "
                    f"highest wavenumber omega_max = {w_c!r} rad/m (temporal frequency "
                    f"{v_c * w_c!r} rad/s at speed {v_c!r} m/s) stays below the sampling Nyquist "
                    f"pi/dt; got dt = {dt_c!r} s"
                )
        x0_c, dx_c = (_concrete_float(a) for a in (self.x0, self.dx))
        if None not in (v_c, dt_c, xs_c, x0_c, dx_c):
            hi = x0_c + (self.n - 1) * dx_c
            tol = _RANGE_RTOL * max(abs(x0_c), abs(hi), dx_c)
            if xs_c < x0_c - tol or xs_c > hi + tol:
                raise ValueError(
                    f"x_start must lie in the profile's range [{x0_c!r}, {hi!r}] m; got {xs_c!r}"
                )
            x_end = xs_c + v_c * (n_steps - 1) * dt_c
            if x_end > hi + tol:
                n_max = int(math.floor((hi + tol - xs_c) / (v_c * dt_c))) + 1
                raise ValueError(
                    f"n_steps/speed: the traversed span [{xs_c!r}, {x_end!r}] m leaves the "
                    f"profile's range [{x0_c!r}, {hi!r}] m; at speed {v_c!r} m/s and dt "
                    f"{dt_c!r} s use n_steps <= {n_max}"
                )
        if None in (v_c, dt_c, xs_c, x0_c, dx_c, w_c):
            # the run-time tier (docs/errors.md): the same conditions on traced values, checked
            # once per call and attached to the speed, which every sample depends on
            w_txt = f"omega_max = {w_c!r} rad/m" if w_c is not None else "the profile's omega_max"
            alias_tol = max(1e-12, 8.0 * float(jnp.finfo(jnp.result_type(speed, dt)).eps))
            speed = runtime_checks(
                speed,
                [
                    (~jnp.isfinite(speed) | (speed <= 0), positive_message("speed", unit="m/s")),
                    (~jnp.isfinite(dt) | (dt <= 0), positive_message("dt", unit="s")),
                    (
                        dt * speed * self.omega_max > np.pi * (1 + alias_tol),
                        f"dt must be <= pi/(speed*omega_max) s ({w_txt}) so that the profile's "
                        "highest wavenumber stays below the sampling Nyquist pi/dt (run-time "
                        "check of a traced value: reduce dt or band-limit the profile)",
                    ),
                    *_span_checks(
                        self,
                        x_start,
                        speed,
                        dt * (n_steps - 1),
                        "n_steps/speed",
                        "x_start + speed*(n_steps - 1)*dt",
                    ),
                ],
            )
        return _sample(y, self.x0, self.dx, x_start, speed, dt, int(n_steps))


class Traverse(eqx.Module):
    r"""The irregularity under a vehicle moving at constant speed: ``t ↦ (h(x), V·h'(x))`` with
    ``x = x_start + V·t``, for the ``args`` of a nonlinear model's ``vector_field``
    (constructor arguments as the fields below; ``x_start`` defaults to the profile's start).

    Calling it at t [s] returns ``(value [m], rate [m/s])``. Source: the moving-vehicle mapping
    of RIDE.md's PSD conventions (x = V·t, ω = Ω·V) on the Hermite lookup of :class:`Profile`.

    Checks. ``speed`` must be finite and > 0 and ``x_start`` inside the profile; pass ``t_end``
    [s], the end of the simulation, to have the whole span ``x_start + V·[0, t_end]`` checked
    too. Concrete values raise ``ValueError`` naming the argument at construction; traced ones
    (a speed under ``jit``/``vmap``/a sweep) are checked at run time, once, at construction
    (docs/errors.md: an error naming the argument, or NaN under ``EQX_ON_ERROR=nan``), never in
    :meth:`__call__`, which a solver calls at every stage of every step — including diffrax's
    initial step-size probe, which may evaluate past ``t_end``, so a per-call range check would
    fire on a legitimate solve. Without ``t_end`` the end of the span is not checked, and a
    position past the profile's end is clipped (the value held, the rate that of the last
    interval): size the profile for ``x_start + V·t_end`` or pass ``t_end``.
    """

    profile: Profile
    """Nested structure: the :class:`Profile` (pad-average it first with
    :meth:`Profile.averaged`); units on its fields."""
    speed: jax.Array
    """Vehicle speed V [m/s] (may be traced: ``vmap`` over speeds)."""
    x_start: jax.Array
    """Position at t = 0 [m]."""
    component: str = eqx.field(static=True)
    """``"elevation"`` or ``"alignment"`` (static structure)."""
    t_end: jax.Array | None
    """End of the traversal [s] whose span was checked against the profile, or ``None``."""

    def __init__(self, profile, speed, x_start=None, component="elevation", t_end=None):
        for name, v in (("speed", speed), ("x_start", x_start), ("t_end", t_end)):
            if v is not None and np.ndim(v) != 0:
                raise ValueError(f"{name} must be a scalar (vmap for several); got {np.shape(v)}")
        check_positive("speed", speed, unit="m/s")
        check_choice("component", component, _COMPONENTS)
        if t_end is not None:
            check_positive("t_end", t_end, unit="s")
        profile._samples(component)  # the component exists
        # concreteness as given (inside jit the conversions below are staged)
        v_c, xs_c, d_c, x0_c, dx_c = (
            _concrete_float(a)
            for a in (
                speed,
                profile.x0 if x_start is None else x_start,
                0.0 if t_end is None else t_end,
                profile.x0,
                profile.dx,
            )
        )
        speed = _float_array(speed)
        x_start = _float_array(profile.x0 if x_start is None else x_start)
        t_end = None if t_end is None else _float_array(t_end)
        duration = 0.0 if t_end is None else t_end
        if None not in (v_c, xs_c, d_c, x0_c, dx_c):
            hi = x0_c + (profile.n - 1) * dx_c
            tol = _RANGE_RTOL * max(abs(x0_c), abs(hi), dx_c)
            if not (x0_c - tol <= xs_c <= hi + tol):
                raise ValueError(
                    f"x_start must lie in the profile's range [{x0_c!r}, {hi!r}] m; got {xs_c!r}"
                )
            x_end = xs_c + v_c * d_c
            if x_end > hi + tol:
                raise ValueError(
                    f"t_end/speed: the traversed span [{xs_c!r}, {x_end!r}] m leaves the "
                    f"profile's range [{x0_c!r}, {hi!r}] m; at speed {v_c!r} m/s use "
                    f"t_end <= {(hi + tol - xs_c) / v_c!r} s (or a longer profile)"
                )
        else:
            # the run-time tier (docs/errors.md), once here and not per call: attached to the
            # speed, which every call depends on
            speed = runtime_checks(
                speed,
                [
                    (~jnp.isfinite(speed) | (speed <= 0), positive_message("speed", unit="m/s")),
                    *_span_checks(
                        profile, x_start, speed, duration, "t_end/speed", "x_start + speed*t_end"
                    ),
                ],
            )
        self.profile = profile
        self.speed = speed
        self.x_start = x_start
        self.component = component
        self.t_end = t_end

    def __call__(self, t):
        x = self.x_start + self.speed * t
        y = self.profile._samples(self.component)
        p = self.profile
        return (
            _hermite(y, p.x0, p.dx, x, derivative=False),
            self.speed * _hermite(y, p.x0, p.dx, x, derivative=True),
        )


# --------------------------------------------------------------------------------------------
# Synthesis from a PSD
# --------------------------------------------------------------------------------------------


def _band(n_fft: int, dx: float, omega_min: float, omega_max: float) -> tuple[np.ndarray, int, int]:
    """In-band FFT wavenumbers Ω_k (k = 1..N/2) and their 0-based index range [k_lo, k_hi)."""
    d_omega = 2.0 * np.pi / (n_fft * dx)
    omega_k = d_omega * np.arange(1, n_fft // 2 + 1)
    rtol = 1e-12
    in_band = (omega_k >= omega_min * (1 - rtol)) & (omega_k <= omega_max * (1 + rtol))
    if not np.any(in_band):
        raise ValueError(
            f"omega_min/omega_max: the band [{omega_min!r}, {omega_max!r}] rad/m contains no "
            f"wavenumber of the grid Ω_k = k·{d_omega!r} rad/m, k = 1..{n_fft // 2} (lengthen the "
            "profile or widen the band)"
        )
    band = np.nonzero(in_band)[0]  # contiguous
    return omega_k[band], int(band[0]), int(band[-1]) + 1


def _spectrum_values(spectrum: Callable, omega: np.ndarray, name: str) -> jax.Array:
    """``spectrum(Ω)`` as a float array, checked (shape; finite and >= 0 when concrete)."""
    g = _float_array(spectrum(_float_array(omega)))
    if g.shape != omega.shape:
        raise ValueError(
            f"{name} must map an array of wavenumbers to PSD values of the same shape; got "
            f"shape {g.shape} for input shape {omega.shape}"
        )
    if is_concrete(g):
        gv = np.asarray(g)
        if not np.all(np.isfinite(gv) & (gv >= 0)):
            raise ValueError(
                f"{name} must be finite and >= 0 on the synthesised band; got values in "
                f"[{np.nanmin(gv)!r}, {np.nanmax(gv)!r}]"
            )
    return g


def _phases(key: jax.Array, n_bins: int) -> jax.Array:
    """φ_k = 2π·U(0, 1) for every bin k = 1..N/2 (not only the band, so that band limits select
    components of the same realisation instead of redrawing it)."""
    return 2.0 * np.pi * jax.random.uniform(key, (n_bins,), dtype=jnp.result_type(float))


def _cosine_sum(
    phase: jax.Array, g: jax.Array, n_fft: int, dx: float, k_lo: int, k_hi: int, method: str
) -> jax.Array:
    """N + 1 samples of Σ_k a_k cos(Ω_k x_j + φ_k), x_j = j·dx, for the bins k_lo..k_hi−1
    (0-based) of k = 1..N/2; the last sample repeats the first (period N·dx)."""
    n_bins = n_fft // 2
    d_omega = 2.0 * np.pi / (n_fft * dx)
    amp_band = jnp.sqrt(2.0 * g * d_omega)  # RIDE.md: a_k = sqrt(2 G(Ω_k) ΔΩ)
    amp = jnp.zeros((n_bins,), amp_band.dtype).at[k_lo:k_hi].set(amp_band)

    if method == "sum":
        x = dx * np.arange(n_fft)
        omega_k = d_omega * np.arange(1, n_bins + 1)
        h = jnp.cos(jnp.asarray(x)[:, None] * jnp.asarray(omega_k)[None, :] + phase) @ amp
        return jnp.concatenate([h, h[:1]])

    # irfft: x_j = (1/N)[X_0 + 2 Σ_{0<k<N/2} Re(X_k e^{2πikj/N}) + X_{N/2}(−1)^j (N even)], so
    # X_k = (N/2) a_k e^{iφ_k}, and the (real) Nyquist bin X_{N/2} = N a cos φ gives
    # a cos(πj + φ) exactly like the sum.
    spec = 0.5 * n_fft * amp * jnp.exp(1j * phase)
    if n_fft % 2 == 0:
        spec = spec.at[-1].set(n_fft * amp[-1] * jnp.cos(phase[-1]))
    spec = jnp.concatenate([jnp.zeros((1,), spec.dtype), spec])
    h = jnp.fft.irfft(spec, n=n_fft)
    return jnp.concatenate([h, h[:1]])


@functools.partial(jax.jit, static_argnames=("n_fft", "dx", "k_lo", "k_hi", "method"))
def _synthesis_kernel(
    key: jax.Array,
    g_elevation: jax.Array,
    g_alignment: jax.Array | None,
    n_fft: int,
    dx: float,
    k_lo: int,
    k_hi: int,
    method: str,
) -> tuple[jax.Array, jax.Array | None]:
    # Always split, so the elevation does not depend on whether an alignment is requested.
    keys = jax.random.split(key)  # (elevation, alignment)
    grid = (n_fft, dx, k_lo, k_hi, method)
    if g_alignment is None:
        return _cosine_sum(_phases(keys[0], n_fft // 2), g_elevation, *grid), None
    # Both phase sets in one (batched) draw: identical values, half the compiled PRNG code.
    phases = jax.vmap(_phases, in_axes=(0, None))(keys, n_fft // 2)
    return (
        _cosine_sum(phases[0], g_elevation, *grid),
        _cosine_sum(phases[1], g_alignment, *grid),
    )


def synthesize(
    key: Any,
    spectrum: Callable[[jax.Array], Any],
    length: float,
    dx: float,
    *,
    omega_min: float | None = None,
    omega_max: float | None = None,
    alignment: Callable[[jax.Array], Any] | None = None,
    method: str = "ifft",
    x0: float = 0.0,
) -> Profile:
    r"""Random-phase synthesis of a profile from a one-sided spatial PSD (RIDE.md).

    ``h(x) = Σ_k sqrt(2·G(Ω_k)·ΔΩ)·cos(Ω_k (x − x0) + φ_k)``, ``φ_k ~ U(0, 2π)`` iid, on the FFT
    grid ``Ω_k = k·ΔΩ``, ``ΔΩ = 2π/(N·dx)``, ``k = 1..⌊N/2⌋`` (``k = 0`` excluded: zero mean),
    ``N = round(length/dx)``; bins outside ``[omega_min, omega_max]`` get zero amplitude.
    Ensemble variance at every ``x``: ``E[h²] = Σ_k G(Ω_k)ΔΩ`` (the midpoint-rule value of
    ``∫ G dΩ`` over ``[ΔΩ/2, (K + ½)ΔΩ]`` for the included bins). The amplitudes are
    deterministic and only the phases are random (Shinozuka's method), so each realisation's
    periodogram equals ``G(Ω_k)`` exactly and the ensemble is Gaussian only asymptotically (many
    bins, central limit theorem).

    Samples: ``N + 1`` points ``x_j = x0 + j·dx``, ``j = 0..N``, so ``Profile.length = N·dx``
    (``= length`` when ``length/dx`` is an integer). The profile is **periodic with period
    N·dx**: the last sample repeats the first (drop it for spectral estimates), and its lowest
    wavenumber is ``ΔΩ`` — choose ``length`` several times the longest wavelength of interest.

    Args:
        key: a JAX PRNG key (``jax.random.key`` or legacy ``jax.random.PRNGKey``); anything
            else raises ``TypeError`` naming ``key``. Split internally into an elevation and an
            alignment key (elevation does not depend on whether ``alignment`` is requested).
            ``jax.vmap`` over keys works (no value checks are made on the key).
        spectrum: callable ``Ω ↦ G_Ω`` (one-sided, m²/(rad/m)), evaluated on an array of the
            in-band ``Ω_k``, e.g. ``functools.partial(spectra.german, level="low")``. It may
            close over traced parameters (gradients flow to the profile).
        length: profile length, m, > 0 (static Python float).
        dx: sample spacing, m, ``0 < dx < length`` (static).
        omega_min: lower band limit, rad/m, >= 0 (default: none, i.e. from ``ΔΩ``).
        omega_max: upper band limit, rad/m, ``<= π/dx`` (default ``π/dx``); stored as the
            profile's ``omega_max``.
        alignment: optional second spectrum callable for the lateral component (independent
            phases).
        method: ``"ifft"`` (default; ``jnp.fft.irfft``, O(N log N)) or ``"sum"`` (the explicit
            cosine sum, O(N·K), the reference for tests on small N). They agree to rounding.
        x0: grid origin, m (default 0).

    Returns:
        A :class:`Profile` with ``N + 1`` samples.
    """
    _check_key(key)
    if not callable(spectrum):
        raise TypeError(f"spectrum must be a callable Ω ↦ G_Ω; got {type(spectrum).__name__}")
    if alignment is not None and not callable(alignment):
        raise TypeError(
            f"alignment must be None or a callable Ω ↦ G_Ω; got {type(alignment).__name__}"
        )
    check_choice("method", method, _METHODS)
    length = _static_positive("length", length, "m")
    dx = _static_positive("dx", dx, "m")
    n_fft = _grid_count(length, dx)
    if n_fft < 2:
        raise ValueError(f"length/dx must be >= 2 (at least one wavenumber); got {length / dx!r}")
    nyquist = np.pi / dx
    if omega_max is None:
        omega_max = nyquist
    else:
        omega_max = _static_positive("omega_max", omega_max, "rad/m")
        if omega_max > nyquist * (1 + 1e-12):
            raise ValueError(
                f"omega_max must be <= pi/dx = {nyquist!r} rad/m (the grid's Nyquist); "
                f"got {omega_max!r}"
            )
    if omega_min is None:
        omega_min = 0.0
    else:
        if not is_concrete(omega_min):
            raise TypeError("omega_min must be a concrete number; got a traced value")
        check_positive("omega_min", omega_min, allow_zero=True, unit="rad/m")
        omega_min = float(np.asarray(omega_min))
        if not omega_min < omega_max:
            raise ValueError(
                f"omega_min must be < omega_max = {omega_max!r} rad/m; got {omega_min!r}"
            )

    omega_band, k_lo, k_hi = _band(n_fft, dx, omega_min, omega_max)
    g_elevation = _spectrum_values(spectrum, omega_band, "spectrum")
    g_alignment = (
        None if alignment is None else _spectrum_values(alignment, omega_band, "alignment")
    )
    elevation, lateral = _synthesis_kernel(
        key, g_elevation, g_alignment, n_fft, dx, k_lo, k_hi, method
    )
    return Profile(elevation, lateral, x0, dx, omega_max)


# --------------------------------------------------------------------------------------------
# Guideway modules with joint errors
# --------------------------------------------------------------------------------------------


def random_walk_modules(
    key: Any,
    length: float,
    dx: float,
    sigma: Any,
    module_length: float,
    *,
    joints: str = "random_walk",
    x0: float = 0.0,
) -> Profile:
    r"""Guideway of straight modules between joints with random joint elevation errors.

    Joints every ``L = module_length`` at ``p_m = x0 + (m − U)·L``, ``U ~ U(0, 1)`` (a random
    joint phase, so the process is stationary in ``x``), elevation linear between joints:

    * ``joints="random_walk"`` (default): joint elevations are the cumulative sum of iid
      ``N(0, σ²)`` increments. Its one-sided spatial PSD is
      :func:`maglev_jax.guideway.spectra.random_walk_modules_spatial`,
      ``G_Ω = σ²/(πLΩ²)·[sin(ΩL/2)/(ΩL/2)]²`` (GA Urban Maglev eq. 2). A random walk has
      stationary increments but unbounded variance, so the mean of the samples is subtracted
      (the profile's values stay near 0; this removes only the ``Ω → 0`` part — wavelengths of
      the profile's length — and leaves the PSD elsewhere unchanged).
    * ``joints="independent"``: iid ``N(0, σ²)`` joint errors (no mean removal). The elevation
      is ``Σ_m z_m Λ((x − p_m)/L)`` with the hat function ``Λ`` of half-width ``L``, whose
      Fourier transform is ``L·sinc²(ΩL/2)`` (``sinc u = sin u/u``); with iid ``z_m`` and the
      random phase the two-sided PSD is ``σ²|L sinc²|²/(2πL)``, so the one-sided PSD is
      ``G_Ω = σ²L/π·[sin(ΩL/2)/(ΩL/2)]⁴`` and the variance ``∫₀^∞ G_Ω dΩ = 2σ²/3`` (also
      directly: ``σ²E[(1 − u)² + u²] = 2σ²/3`` for ``u ~ U(0, 1)``).

    The continuous process is sampled on the uniform grid (``N = round(length/dx)`` intervals,
    ``N + 1`` samples ``x0 + j·dx``); :class:`Profile` interpolates the samples, so the kinks at
    the joints are rounded over about one ``dx`` (choose ``dx ≪ L``).

    Args:
        key: a JAX PRNG key (typed or legacy); ``TypeError`` naming ``key`` otherwise.
            ``vmap`` over keys works.
        length: profile length, m, > 0 (static).
        dx: sample spacing, m, ``0 < dx < length`` (static).
        sigma: std of the joint-to-joint increment (``random_walk``) or of the joint error
            (``independent``), m, > 0 (may be traced: the profile is linear in it).
        module_length: joint spacing ``L``, m, > 0 (static: it fixes the number of joints).
        joints: ``"random_walk"`` or ``"independent"``.
        x0: grid origin, m (default 0).

    Returns:
        A :class:`Profile` (elevation only, ``omega_max = π/dx``).
    """
    _check_key(key)
    check_choice("joints", joints, _JOINTS)
    length = _static_positive("length", length, "m")
    dx = _static_positive("dx", dx, "m")
    module_length = _static_positive("module_length", module_length, "m")
    check_positive("sigma", sigma, unit="m")
    n_intervals = _grid_count(length, dx)

    elevation = _joints_kernel(key, _float_array(sigma), n_intervals, dx, module_length, joints)
    return Profile(elevation, None, x0, dx)


@functools.partial(jax.jit, static_argnames=("n_intervals", "dx", "module_length", "joints"))
def _joints_kernel(
    key: jax.Array, sigma: jax.Array, n_intervals: int, dx: float, module_length: float, joints: str
) -> jax.Array:
    n_joints = int(math.ceil(n_intervals * dx / module_length)) + 2  # p_0 <= 0, p_last >= N·dx
    dtype = jnp.result_type(float)
    # One draw of n_joints + 1 iid standard normals: the first gives the joint phase through the
    # probability integral transform (u = Φ(ζ₀) ~ U(0, 1), independent of the rest), the others
    # the joint increments/errors. (One PRNG call instead of split + uniform + normal.)
    zeta = jax.random.normal(key, (n_joints + 1,), dtype=dtype)
    u = jax.scipy.special.ndtr(zeta[0])
    z = sigma * zeta[1:]
    if joints == "random_walk":
        z = jnp.cumsum(z)
    # Joint m sits at (m − u)·L, so x lies in module m = floor(x/L + u), at fraction x/L + u − m.
    s = dx * jnp.arange(n_intervals + 1, dtype=dtype) / module_length + u
    m = jnp.clip(jnp.floor(s), 0, n_joints - 2)
    frac = s - m
    m = m.astype(jnp.int32)
    elevation = z[m] * (1.0 - frac) + z[m + 1] * frac
    if joints == "random_walk":
        elevation = elevation - jnp.mean(elevation)
    return elevation
