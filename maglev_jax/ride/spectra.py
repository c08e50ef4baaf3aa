r"""Response spectra, RMS values and one-third-octave band RMS.

Conventions (docs/RIDE.md, "PSD conventions"): every PSD here is **one-sided**. Temporal PSDs are
per rad/s unless the name says ``_hz``: :math:`\sigma^2 = \int_0^\infty G_\omega\,d\omega
= \int_0^\infty G_f\,df` with :math:`G_f(f) = 2\pi\,G_\omega(2\pi f)`. Angular frequency ``omega``
is in rad/s, frequency ``f`` in Hz.

This module knows nothing of vehicle models: it takes frequency responses (complex arrays shaped
``(n_out, n_in, n_omega)`` like ``lti.freqresp``), PSD arrays and frequency grids. Everything is
pure ``jax.numpy``, so it can be ``jit``-compiled, ``vmap``-batched and differentiated; argument
value checks run only on concrete (non-traced) values, shape checks always.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_positive, is_concrete

__all__ = [
    "Bands",
    "third_octave_bands",
    "band_rms",
    "rms",
    "response_psd",
    "psd_per_hz",
    "psd_per_rad_s",
    "ga_rms_at",
    "peak_frequency_hz",
]

# ISO 266 R10 preferred numbers: the nominal label of the band with exact centre 10^(n/10) Hz is
# _R10[n mod 10] * 10^(n // 10).
_R10 = ("1", "1.25", "1.6", "2", "2.5", "3.15", "4", "5", "6.3", "8")

# A nominal limit passed to third_octave_bands (e.g. 80 Hz for the exact 79.43 Hz centre) lies
# within 0.031 band steps of the exact centre; accept centres within 0.1 step (about 2.3 %), far
# less than the half step (0.5) that separates neighbouring bands.
_NOMINAL_TOL_STEPS = 0.1


class Bands(NamedTuple):
    r"""One-third-octave bands (base-10 system, docs/RIDE.md / ISO 266, IEC 61260).

    Band ``n`` has the exact centre :math:`f_m = 10^{n/10}` Hz and the edges
    :math:`f_m\,10^{\mp 1/20}` Hz, so neighbouring bands share an edge and
    ``upper_hz / lower_hz`` = :math:`10^{0.1}` (one tenth of a decade).

    Attributes:
        nominal_hz: ISO 266 nominal labels [Hz] (0.5, 0.63, 0.8, 1, 1.25, ..., 63, 80, 100, ...).
        center_hz: exact centres :math:`10^{n/10}` [Hz] (numpy float array).
        lower_hz: lower band edges [Hz] (numpy float array).
        upper_hz: upper band edges [Hz] (numpy float array).
    """

    nominal_hz: tuple[float, ...]
    center_hz: np.ndarray
    lower_hz: np.ndarray
    upper_hz: np.ndarray


def _nominal_label(n: int) -> float:
    # Built from the decimal string so that labels are exactly 0.63, 31.5, 315, ... (no 314.99..).
    return float(f"{_R10[n % 10]}e{n // 10}")


def third_octave_bands(f_min_hz: float, f_max_hz: float) -> Bands:
    r"""All one-third-octave bands whose exact centre :math:`10^{n/10}` Hz lies in
    ``[f_min_hz, f_max_hz]``.

    The limits may be given as nominal ISO 266 values: a centre within 0.1 band step (about 2.3 %)
    of a limit counts as inside, so ``(1, 80)`` gives the 20 bands 1 ... 80 Hz (the exact 80 Hz
    centre is 79.43 Hz) and ``(0.5, 80)`` the 23 bands 0.5 ... 80 Hz. Source: docs/RIDE.md
    ("One-third-octave bands"), ISO 266.

    Args:
        f_min_hz: lowest band centre to include, Hz (> 0).
        f_max_hz: highest band centre to include, Hz (>= ``f_min_hz``).

    Returns:
        :class:`Bands` (numpy arrays; band definitions are static data, not traced values).
    """
    check_positive("f_min_hz", f_min_hz, unit="Hz")
    check_positive("f_max_hz", f_max_hz, unit="Hz")
    f_min_hz, f_max_hz = float(f_min_hz), float(f_max_hz)
    if f_max_hz < f_min_hz:
        raise ValueError(
            f"f_max_hz must be >= f_min_hz; got f_min_hz={f_min_hz!r}, f_max_hz={f_max_hz!r}"
        )
    n_lo = math.ceil(10.0 * math.log10(f_min_hz) - _NOMINAL_TOL_STEPS)
    n_hi = math.floor(10.0 * math.log10(f_max_hz) + _NOMINAL_TOL_STEPS)
    if n_hi < n_lo:
        raise ValueError(
            "no one-third-octave band centre lies in [f_min_hz, f_max_hz] = "
            f"[{f_min_hz!r}, {f_max_hz!r}] Hz; widen the range"
        )
    n = np.arange(n_lo, n_hi + 1)
    # Edges from the integer 2n -/+ 1 so that upper_hz[i] == lower_hz[i + 1] bit for bit.
    return Bands(
        nominal_hz=tuple(_nominal_label(int(k)) for k in n),
        center_hz=10.0 ** (n / 10.0),
        lower_hz=10.0 ** ((2 * n - 1) / 20.0),
        upper_hz=10.0 ** ((2 * n + 1) / 20.0),
    )


def _band_edges_hz(bands: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(bands, Bands):
        lower, upper = bands.lower_hz, bands.upper_hz
    else:
        try:
            lower, upper = bands
        except (TypeError, ValueError):
            raise ValueError(
                "bands must be a Bands (from third_octave_bands) or a (lower_hz, upper_hz) pair "
                f"of arrays; got {type(bands).__name__}"
            ) from None
    lower, upper = jnp.atleast_1d(jnp.asarray(lower)), jnp.atleast_1d(jnp.asarray(upper))
    if lower.ndim != 1 or lower.shape != upper.shape:
        raise ValueError(
            "bands (lower_hz, upper_hz) must be 1-D arrays of equal length; got shapes "
            f"{lower.shape} and {upper.shape}"
        )
    if is_concrete((lower, upper)):
        lo, up = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(up)) or np.any(up < lo):
            raise ValueError("bands must have finite edges with upper_hz >= lower_hz")
    return lower, upper


def _check_grid(omega: jnp.ndarray, psd: jnp.ndarray) -> None:
    if omega.ndim != 1 or omega.shape[0] < 2:
        raise ValueError(f"omega must be a 1-D grid of >= 2 frequencies (rad/s); got {omega.shape}")
    if psd.ndim < 1 or psd.shape[-1] != omega.shape[0]:
        raise ValueError(
            f"psd must be shaped (..., n_omega) with n_omega = len(omega) = {omega.shape[0]}; "
            f"got psd shape {psd.shape}"
        )
    if is_concrete(omega):
        w = np.asarray(omega, dtype=float)
        if not np.all(np.isfinite(w)) or np.any(np.diff(w) <= 0):
            raise ValueError("omega must be finite and strictly ascending (rad/s)")


def _cumulative_at(omega: jnp.ndarray, psd: jnp.ndarray, x: jnp.ndarray) -> jnp.ndarray:
    r"""Exact integral :math:`\int_{\omega_0}^{x} \tilde G\,d\omega` of the piecewise-linear
    interpolant :math:`\tilde G` of ``psd``, for each point of ``x`` (within the grid).

    At the grid nodes this is the cumulative trapezoid rule; between nodes it adds the area of the
    linearly interpolated PSD up to ``x``, so differences give band integrals that are consistent
    with the trapezoid total and smooth (piecewise quadratic) in the band edges.
    """
    dw = jnp.diff(omega)
    cum = jnp.concatenate(
        [
            jnp.zeros(psd.shape[:-1] + (1,), psd.dtype),
            jnp.cumsum(0.5 * (psd[..., 1:] + psd[..., :-1]) * dw, axis=-1),
        ],
        axis=-1,
    )
    k = jnp.clip(jnp.searchsorted(omega, x, side="right") - 1, 0, omega.shape[0] - 2)
    h = dw[k]
    d = x - omega[k]
    g0, g1 = psd[..., k], psd[..., k + 1]
    return cum[..., k] + g0 * d + (g1 - g0) * d**2 / (2.0 * h)


@jax.jit
def _band_rms_kernel(
    omega: jnp.ndarray, psd: jnp.ndarray, lo: jnp.ndarray, up: jnp.ndarray
) -> jnp.ndarray:
    # Compiled once per shape so that eager calls do not dispatch op by op; inlined under an
    # outer jit/vmap/grad.
    return jnp.sqrt(_cumulative_at(omega, psd, up) - _cumulative_at(omega, psd, lo))


def _abs2(H: jnp.ndarray) -> jnp.ndarray:
    # |H|^2 without the square root, so the gradient stays finite where H = 0.
    return jnp.real(H) ** 2 + jnp.imag(H) ** 2 if jnp.iscomplexobj(H) else H**2


def band_rms(omega: Any, psd: Any, bands: Any) -> jnp.ndarray:
    r"""RMS value in each frequency band: :math:`\sqrt{\int_{2\pi f_{l}}^{2\pi f_{u}} G(\omega)
    \,d\omega}` (docs/RIDE.md, "One-third-octave bands").

    The integral is the trapezoid rule on the grid with the band edges inserted by linear
    interpolation of the PSD (the exact integral of the piecewise-linear PSD), evaluated as a
    difference of one cumulative integral. It is therefore exact for a PSD linear between grid
    points, accurate on arbitrary (e.g. logarithmic) grids, and differentiable in ``psd`` and
    ``omega``; mean squares of contiguous bands add up to the trapezoid integral over their span.

    Args:
        omega: 1-D strictly ascending angular-frequency grid [rad/s]; it must cover every band
            edge :math:`2\pi f` (checked when concrete).
        psd: one-sided PSD per rad/s on ``omega``, shaped ``(..., n_omega)``, in [u²/(rad/s)]
            for a signal in [u] (e.g. [(m/s²)²/(rad/s)] for acceleration).
        bands: a :class:`Bands` from :func:`third_octave_bands`, or a ``(lower_hz, upper_hz)``
            pair of 1-D arrays of band edges [Hz].

    Returns:
        band RMS values [u] (e.g. [m/s²] for an acceleration PSD), shaped ``(..., n_bands)``.
    """
    omega, psd = jnp.asarray(omega), jnp.asarray(psd)
    _check_grid(omega, psd)
    lower_hz, upper_hz = _band_edges_hz(bands)
    lo, up = 2.0 * jnp.pi * lower_hz, 2.0 * jnp.pi * upper_hz
    if is_concrete((omega, lo, up)):
        w0, w1 = float(omega[0]), float(omega[-1])
        lo_n, up_n = np.asarray(lo, dtype=float), np.asarray(up, dtype=float)
        # Relative slack so that a grid built from the same edges (2*pi*f) is accepted.
        slack = 1e-12 * max(abs(w0), abs(w1))
        if np.min(lo_n) < w0 - slack or np.max(up_n) > w1 + slack:
            raise ValueError(
                "omega must cover the band edges: bands span "
                f"[{np.min(lo_n):.6g}, {np.max(up_n):.6g}] rad/s "
                f"([{np.min(lo_n) / (2 * np.pi):.6g}, {np.max(up_n) / (2 * np.pi):.6g}] Hz) but "
                f"omega spans [{w0:.6g}, {w1:.6g}] rad/s; extend the grid"
            )
    return _band_rms_kernel(omega, psd, lo, up)


def rms(omega: Any, psd: Any) -> jnp.ndarray:
    r"""RMS value :math:`\sqrt{\int G(\omega)\,d\omega}` over the grid (trapezoid rule).

    Args:
        omega: 1-D strictly ascending angular-frequency grid [rad/s].
        psd: one-sided PSD per rad/s on ``omega`` [u²/(rad/s)], shaped ``(..., n_omega)``.

    Returns:
        RMS [u] shaped ``(...,)`` (source: docs/RIDE.md, "PSD conventions").
    """
    omega, psd = jnp.asarray(omega), jnp.asarray(psd)
    _check_grid(omega, psd)
    return jnp.sqrt(jnp.trapezoid(psd, omega, axis=-1))


def response_psd(H: Any, input_psd: Any, *, full: bool = False) -> jnp.ndarray:
    r"""One-sided output PSD(s) of a linear system driven by stationary random inputs.

    :math:`G_y(\omega) = H(j\omega)\,G_r(\omega)\,H(j\omega)^{\mathsf H}` (docs/RIDE.md, "PSD
    conventions"); for a single input this is :math:`G_y = |H|^2 G_r`.

    Accepted forms (``n_omega`` is always the last axis; the PSD unit is preserved, so per rad/s
    in gives per rad/s out):

    * ``input_psd`` shaped ``(n_omega,)`` (single input):
        - ``H`` shaped ``(n_out, 1, n_omega)`` (``lti.freqresp`` of a one-input system) returns
          ``(n_out, n_omega)`` (or ``(n_out, n_out, n_omega)`` with ``full=True``);
        - any other ``H`` shaped ``(..., n_omega)`` returns :math:`|H|^2 G_r` shaped
          ``(..., n_omega)`` (``full`` is not available for this form).
    * ``input_psd`` shaped ``(n_in, n_omega)``: mutually uncorrelated inputs with auto-PSDs
      :math:`G_k`; ``H`` shaped ``(n_out, n_in, n_omega)``;
      :math:`G_{y,ij} = \sum_k H_{ik} G_k H_{jk}^*`.
    * ``input_psd`` shaped ``(n_in, n_in, n_omega)``: cross-spectral matrix of the inputs
      (Hermitian in its first two axes); ``H`` shaped ``(n_out, n_in, n_omega)``.

    Args:
        H: complex frequency response (dimensionless or output unit per input unit).
        input_psd: one-sided input (cross-)PSD, see above.
        full: return the full complex output cross-spectral matrix ``(n_out, n_out, n_omega)``
            instead of the real auto-PSDs ``(n_out, n_omega)``.

    Returns:
        the output auto-PSDs (real) or the cross-spectral matrix (complex, ``full=True``).
    """
    H, G = jnp.asarray(H), jnp.asarray(input_psd)
    if H.ndim < 1:
        raise ValueError(f"H must have a frequency axis (..., n_omega); got shape {H.shape}")
    if G.ndim not in (1, 2, 3):
        raise ValueError(
            "input_psd must be shaped (n_omega,), (n_in, n_omega) or (n_in, n_in, n_omega); "
            f"got shape {G.shape}"
        )
    n_omega = G.shape[-1]
    if H.shape[-1] != n_omega:
        raise ValueError(
            f"H and input_psd must share the last (frequency) axis: H has n_omega = {H.shape[-1]} "
            f"(shape {H.shape}), input_psd has n_omega = {n_omega} (shape {G.shape})"
        )
    if G.ndim == 1:
        if H.ndim == 3 and H.shape[1] == 1:
            G = G[None, :]  # one uncorrelated input: fall through to the (n_in, n_omega) form
        elif full:
            raise ValueError(
                "full=True needs H shaped (n_out, n_in, n_omega); got H shape "
                f"{H.shape} with a single-input input_psd"
            )
        else:
            return _abs2(H) * G
    if H.ndim != 3:
        raise ValueError(
            "for several inputs H must be shaped (n_out, n_in, n_omega); got H shape "
            f"{H.shape} with input_psd shape {G.shape}"
        )
    n_in = H.shape[1]
    expected = (n_in, n_omega) if G.ndim == 2 else (n_in, n_in, n_omega)
    if G.shape != expected:
        raise ValueError(
            f"input_psd shape {G.shape} does not match H shape {H.shape}: H has n_in = {n_in} "
            f"inputs, so input_psd must be shaped {expected}"
        )
    if G.ndim == 2:
        if full:
            return jnp.einsum("ikw,kw,jkw->ijw", H, G, jnp.conj(H))
        return jnp.einsum("ikw,kw->iw", _abs2(H), G)
    if full:
        return jnp.einsum("ikw,klw,jlw->ijw", H, G, jnp.conj(H))
    # Diagonal of H G H^H; real for a Hermitian G (the imaginary part is round-off).
    return jnp.real(jnp.einsum("ikw,klw,ilw->iw", H, G, jnp.conj(H)))


def psd_per_hz(psd_omega: Any) -> jnp.ndarray:
    r"""Convert a one-sided PSD per rad/s to per Hz: :math:`G_f(f) = 2\pi\,G_\omega(2\pi f)`.

    The values are rescaled only; the caller evaluates both on matching grids
    (:math:`f = \omega/2\pi`): [u²/(rad/s)] in, [u²/Hz] out. Source: docs/RIDE.md, "PSD
    conventions".
    """
    return 2.0 * jnp.pi * jnp.asarray(psd_omega)


def psd_per_rad_s(psd_hz: Any) -> jnp.ndarray:
    r"""Convert a one-sided PSD per Hz to per rad/s: :math:`G_\omega(\omega) = G_f(\omega/2\pi)
    / 2\pi`: [u²/Hz] in, [u²/(rad/s)] out. Inverse of :func:`psd_per_hz`. Source: docs/RIDE.md, "PSD
    conventions"."""
    return jnp.asarray(psd_hz) / (2.0 * jnp.pi)


def ga_rms_at(omega: Any, psd_omega: Any) -> jnp.ndarray:
    r"""The GA Urban Maglev paper's "RMS acceleration" at a frequency [u]: GA eq. 1's companion
    :math:`a_2(\omega) = [\omega\,a_{22}(\omega)]^{1/2}`, its acceleration PSD :math:`a_{22}`
    in the paper's φ convention (σ² = (1/2π)∫φ dω, i.e. φ = 2π·G for the one-sided PSD per rad/s
    G), so :math:`a_2 = \sqrt{2\pi\,\omega\,G(\omega)}`, evaluated at the 1/3-octave band
    centres of GA Fig. 2 (docs/design-notes.md "GA ride levels").

    It is not a band RMS: for a PSD flat across a third-octave band it is
    :math:`\sqrt{2\pi/(10^{1/20} - 10^{-1/20})} = 5.22` times the band RMS
    :func:`band_rms` (the mean square of a band 27 times a third octave wide), so levels drawn
    this way against the ISO 2631 (1978) band boundaries read 5.2 times high.

    Args:
        omega: angular frequencies [rad/s] (the band centres 2π f_c).
        psd_omega: one-sided PSD per rad/s of the signal at ``omega`` [u²/(rad/s)].

    Returns:
        :math:`\sqrt{2\pi\,\omega\,G(\omega)}` [u]. Source: GA Urban Maglev §3.1 (the RMS line
        under eq. 1), docs/PAPERS.md §1a.
    """
    return jnp.sqrt(2.0 * jnp.pi * jnp.asarray(omega) * jnp.asarray(psd_omega))


def peak_frequency_hz(t: Any, x: Any, f_expected: Any, *, window: float = 0.1, pad: int = 16):
    r"""Frequency [Hz] of the largest spectral line of a uniformly sampled record ``x`` (any unit)
    at times ``t`` [s] within ±``window`` [-] (relative) of ``f_expected`` [Hz]: the linear trend
    is removed, a Hann window applied, the DFT zero-padded ``pad``-fold, and the top bin refined
    by a parabola through the log-amplitudes of it and its neighbours (Gaussian interpolation,
    exact for a Gaussian-shaped peak). Resolution well below the record's 1/T: a 2 s record of
    one sine is located to about 1e-4 of its frequency. Source: standard spectral peak
    interpolation (e.g. Smith, *Spectral Audio Signal Processing*, "quadratic interpolation of
    spectral peaks"); used for the Transrapid v/λ peaks (Hägele & Dignath 2008, Fig. 13)."""
    t = jnp.asarray(t, dtype=jnp.result_type(float))
    x = jnp.asarray(x, dtype=t.dtype)
    if t.ndim != 1 or x.shape != t.shape or t.shape[0] < 8:
        raise ValueError(f"t and x must be 1-d of the same length >= 8; got {t.shape}, {x.shape}")
    if not 0 < window < 1 or int(pad) < 1:
        raise ValueError(f"window must lie in (0, 1) and pad >= 1; got {window}, {pad}")
    tc = t - jnp.mean(t)
    slope = jnp.sum(tc * (x - jnp.mean(x))) / jnp.sum(tc**2)
    x = x - jnp.mean(x) - slope * tc
    n = int(pad) * x.shape[0]
    a = jnp.abs(jnp.fft.rfft(x * jnp.hanning(x.shape[0]), n))
    df = 1.0 / (n * (t[1] - t[0]))
    f = jnp.arange(a.shape[0]) * df
    inside = (f > (1 - window) * f_expected) & (f < (1 + window) * f_expected)
    j = jnp.clip(jnp.argmax(jnp.where(inside, a, -jnp.inf)), 1, a.shape[0] - 2)
    y0, y1, y2 = jnp.log(jax.lax.dynamic_slice(a, (j - 1,), (3,)))
    return f[j] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * df
