r"""Profile synthesis: random-phase synthesis from a PSD (:func:`synthesize`, docs/RIDE.md "Profile
synthesis") and guideway modules with joint errors (:func:`random_walk_modules`, GA Urban Maglev
eq. 2); ``maglev_jax.guideway.profiles`` module docstring."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import jax.scipy.special
import numpy as np

from maglev_jax._checks import (
    check_choice,
    check_positive,
    is_concrete,
)

from .profile import (
    Profile,
    _check_key,
    _float_array,
    _grid_count,
    _static_positive,
)

__all__ = ["random_walk_modules", "synthesize"]

_METHODS = ("ifft", "sum")
_JOINTS = ("random_walk", "independent")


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
    amp_band = jnp.sqrt(2.0 * g * d_omega)  # docs/RIDE.md: a_k = sqrt(2 G(Ω_k) ΔΩ)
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
    r"""Random-phase synthesis of a profile from a one-sided spatial PSD (docs/RIDE.md).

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
