r"""The profile type: :class:`Profile` (samples on a uniform grid, Hermite lookup, pad averaging,
time series at constant speed) and :class:`Traverse` (a profile seen at constant speed by a
vector field); ``maglev_jax.guideway.profiles`` module docstring."""

from __future__ import annotations

import functools
import math
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax._checks import (
    check_choice,
    check_finite,
    check_positive,
    is_concrete,
    positive_message,
    runtime_checks,
)
from maglev_jax._interp import hermite_tangents, hermite_value_and_slope

__all__ = ["Profile", "Traverse"]

_COMPONENTS = ("elevation", "alignment")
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


# The numerical kernels are jitted (cached per shape) so eager calls cost one dispatch, not one
# per jnp operation; inside an outer jit/vmap/grad they simply inline.


@functools.partial(jax.jit, static_argnames=("derivative",))
def _hermite(y: jax.Array, x0: Any, dx: Any, x: jax.Array, derivative: bool) -> jax.Array:
    """The C¹ cubic Hermite interpolant of ``y`` (or its x-derivative) at ``x``."""
    return hermite_value_and_slope(y, x0, dx, x)[1 if derivative else 0]


@functools.partial(jax.jit, static_argnames=("dx", "pad_length", "n_new"))
def _moving_average(y: jax.Array, dx: float, pad_length: float, n_new: int) -> jax.Array:
    r"""Samples of the moving average over ``pad_length`` on ``x0 + L_p/2 + j·dx``.

    The window of sample j is ``[x0 + j·dx, x0 + j·dx + L_p]``: its lower end is grid node j and
    its upper end lies the same fraction ``f`` into an interval for every j, so the exact integral
    of the Hermite interpolant is a difference of the node-cumulative integral plus one partial
    interval at the fixed ``f`` — static slices, no gathers (which XLA executes slowly when a
    sweep vmaps over per-case profiles)."""
    d = hermite_tangents(y)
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


@functools.partial(jax.jit, static_argnames=("n_steps",))
def _sample(
    y: jax.Array, x0: Any, dx: Any, x_start: Any, speed: Any, dt: Any, n_steps: int
) -> tuple[jax.Array, jax.Array]:
    x = x_start + speed * (dt * jnp.arange(n_steps))
    value, slope = hermite_value_and_slope(y, x0, dx, x)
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
    of docs/RIDE.md's PSD conventions (x = V·t, ω = Ω·V) on the Hermite lookup of :class:`Profile`.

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
