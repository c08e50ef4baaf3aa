r"""ISO 2631 whole-body vibration: frequency weightings, weighted RMS and the 1978 boundaries.

* Frequency weightings Wk, Wd (ISO 2631-1:1997, realised as in ISO 8041) and Wb (ISO 2631-4, or
  the EN 12299 variant) as the analogue cascade of docs/RIDE.md, "ISO 2631-1:1997 / ISO 8041".
* Weighted RMS :math:`a_w = \sqrt{\int |W(f)|^2 G_a(f)\,df}` from a one-sided acceleration PSD
  per Hz, the combined vibration total value and the ISO 2631-1 comfort phrases.
* The ISO 2631 (1978/1985) one-third-octave band limits (fatigue-decreased proficiency, reduced
  comfort, exposure limit) used by the seed papers.

Frequencies are in Hz here (the arguments say ``_hz``); accelerations in m/s², acceleration PSDs
one-sided in (m/s²)²/Hz (convert a per-rad/s PSD with :func:`maglev_jax.ride.psd_per_hz`).
All numerical functions are pure ``jax.numpy`` (jit/vmap/grad-safe); value checks run only on
concrete values.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax.numpy as jnp
import numpy as np

from .._checks import check_choice, check_positive, check_range, concrete_scalar, is_concrete

__all__ = [
    "WEIGHTINGS",
    "WB_VARIANTS",
    "COMFORT_SCALE",
    "weighting",
    "weighting_magnitude",
    "weighted_rms",
    "weighted_rms_series",
    "boundary",
    "comfort_label",
    "vibration_total",
]

_Q_BUTTERWORTH = 1.0 / math.sqrt(2.0)  # Q1 = Q2 of the band-limiting high- and low-pass


class _Cascade(NamedTuple):
    # Corner frequencies in Hz (math.inf removes the stage), quality factors, gain K.
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    k: float


# docs/RIDE.md table (ISO 2631-1:1997 Annex A / ISO 8041; Wb from ISO 2631-4).
_CASCADES: dict[tuple[str, str | None], _Cascade] = {
    ("Wk", None): _Cascade(0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0),
    ("Wd", None): _Cascade(0.4, 100.0, 2.0, 2.0, 0.63, math.inf, 1.0, math.inf, 1.0, 1.0),
    ("Wb", "iso2631-4"): _Cascade(0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95, 1.024),
    # EN 12299: same corners and gain, Q4 = 0.63, Q5 = Q6 = 0.8 (docs/RIDE.md); differs from the
    # ISO 2631-4 curve by up to about 13 % (near 17 Hz).
    ("Wb", "en12299"): _Cascade(0.4, 100.0, 16.0, 16.0, 0.63, 2.5, 0.8, 4.0, 0.8, 1.024),
}

#: Weighting names accepted by :func:`weighting`.
WEIGHTINGS = ("Wk", "Wd", "Wb")
#: Variants of Wb accepted by :func:`weighting` (the first is the default).
WB_VARIANTS = ("iso2631-4", "en12299")


def _cascade(name: str, variant: str | None) -> _Cascade:
    check_choice("name", name, WEIGHTINGS)
    if name == "Wb":
        variant = WB_VARIANTS[0] if variant is None else variant
        check_choice("variant", variant, WB_VARIANTS)
    elif variant is not None:
        raise ValueError(
            f"variant must be None for name={name!r} (variants exist only for 'Wb': "
            f"{WB_VARIANTS!r}); got {variant!r}"
        )
    return _CASCADES[(name, variant)]


def weighting(f_hz: Any, name: str, *, variant: str | None = None) -> jnp.ndarray:
    r"""Complex frequency weighting :math:`W(j2\pi f)` of ISO 2631-1:1997 / ISO 8041.

    With :math:`s = j2\pi f`, :math:`\omega_i = 2\pi f_i`, :math:`Q_1 = Q_2 = 1/\sqrt2`:

    .. math::
        H_h &= 1 / (1 + \omega_1/(Q_1 s) + (\omega_1/s)^2)  \quad\text{(high-pass)}\\
        H_l &= 1 / (1 + s/(Q_2\omega_2) + (s/\omega_2)^2)  \quad\text{(low-pass)}\\
        H_t &= K (1 + s/\omega_3) / (1 + s/(Q_4\omega_4) + (s/\omega_4)^2)
            \quad\text{(acceleration-velocity transition)}\\
        H_s &= \frac{1 + s/(Q_5\omega_5) + (s/\omega_5)^2}{1 + s/(Q_6\omega_6) + (s/\omega_6)^2}
            (\omega_5/\omega_6)^2 \quad\text{(upward step)}\\
        W &= H_h H_l H_t H_s

    with the corners of docs/RIDE.md's table (an infinite corner removes its stage; Wd has no step):

    ======  ====  ===  ====  ====  ====  ====  ====  ====  ====  =====
    W       f1    f2   f3    f4    Q4    f5    Q5    f6    Q6    K
    ======  ====  ===  ====  ====  ====  ====  ====  ====  ====  =====
    Wk      0.4   100  12.5  12.5  0.63  2.37  0.91  3.35  0.91  1
    Wd      0.4   100  2     2     0.63  ∞     –     ∞     –     1
    Wb      0.4   100  16    16    0.55  2.5   0.9   4     0.95  1.024
    ======  ====  ===  ====  ====  ====  ====  ====  ====  ====  =====

    Asymptotes: :math:`|W| \to K(f_5/f_6)^2 (f/f_1)^2` (+40 dB/decade) for :math:`f \ll f_1`;
    :math:`|W| \propto f^{-3}` (−60 dB/decade: −40 from the low-pass, −20 from the transition)
    for :math:`f \gg f_2`.

    Args:
        f_hz: frequency in Hz (> 0, checked when concrete), any shape.
        name: ``"Wk"`` (vertical z, seated/standing, ISO 2631-1), ``"Wd"`` (horizontal x, y,
            ISO 2631-1) or ``"Wb"`` (vertical, rail vehicles).
        variant: only for ``"Wb"``: ``"iso2631-4"`` (default; Q4 = 0.55, Q5 = 0.9, Q6 = 0.95,
            K = 1.024, ISO 2631-4) or ``"en12299"`` (Q4 = 0.63, Q5 = Q6 = 0.8, same corners and
            K, EN 12299). Must be ``None`` for Wk and Wd.

    Returns:
        complex weighting (dimensionless), shaped like ``f_hz``.
    """
    c = _cascade(name, variant)
    check_positive("f_hz", f_hz, unit="Hz")
    f = jnp.asarray(f_hz)
    f = f.astype(jnp.result_type(f, 1.0))

    def ratio(fc: float) -> jnp.ndarray:  # s / omega_c = j f / f_c
        return 1j * f / fc

    # High-pass written as u^2 / (u^2 + u/Q + 1) (u = s/omega_1), equal to the standard form but
    # finite at f = 0 (traced values are not checked).
    u1 = ratio(c.f1)
    w = u1**2 / (u1**2 + u1 / _Q_BUTTERWORTH + 1.0)
    u2 = ratio(c.f2)
    w = w / (1.0 + u2 / _Q_BUTTERWORTH + u2**2)
    if math.isfinite(c.f3) and math.isfinite(c.f4):
        u3, u4 = ratio(c.f3), ratio(c.f4)
        w = w * c.k * (1.0 + u3) / (1.0 + u4 / c.q4 + u4**2)
    else:
        w = w * c.k
    if math.isfinite(c.f5) and math.isfinite(c.f6):
        u5, u6 = ratio(c.f5), ratio(c.f6)
        w = w * (1.0 + u5 / c.q5 + u5**2) / (1.0 + u6 / c.q6 + u6**2) * (c.f5 / c.f6) ** 2
    return w


def weighting_magnitude(f_hz: Any, name: str, *, variant: str | None = None) -> jnp.ndarray:
    r"""Magnitude :math:`|W(j2\pi f)|` [-] of :func:`weighting` (same arguments; ``f_hz`` [Hz]):
    the ISO 2631-1:1997 / ISO 8041 weighting cascade of docs/RIDE.md (Wb: ISO 2631-4 or EN
    12299)."""
    return jnp.abs(weighting(f_hz, name, variant=variant))


def check_psd_grid_hz(f_hz: Any, acc_psd_hz: Any) -> tuple[jnp.ndarray, jnp.ndarray]:
    """Validate a per-Hz PSD on a 1-D strictly ascending grid of at least 2 frequencies (the
    trapezoid rule needs an interval: an empty or one-point grid would integrate to 0); returns
    both as arrays."""
    f = jnp.asarray(f_hz)
    g = jnp.asarray(acc_psd_hz)
    if f.ndim != 1:
        raise ValueError(f"f_hz must be a 1-D frequency grid [Hz]; got shape {f.shape}")
    if f.shape[0] < 2:
        raise ValueError(
            "f_hz must hold at least 2 frequencies (the integral over the grid needs an "
            f"interval; an empty or one-point grid would give 0); got {f.shape[0]}"
        )
    if g.ndim < 1 or g.shape[-1] != f.shape[0]:
        raise ValueError(
            "acc_psd_hz must be shaped (..., n_f) with n_f = len(f_hz) and f_hz 1-D; got f_hz "
            f"shape {f.shape}, acc_psd_hz shape {g.shape}"
        )
    if is_concrete(f) and np.any(np.diff(np.asarray(f, dtype=float)) <= 0):
        raise ValueError("f_hz must be strictly ascending (Hz)")
    return f, g


def weighted_rms(
    f_hz: Any, acc_psd_hz: Any, name: str, *, variant: str | None = None
) -> jnp.ndarray:
    r"""Frequency-weighted RMS acceleration :math:`a_w = \sqrt{\int |W(f)|^2 G_a(f)\,df}`
    (ISO 2631-1:1997 eq. 1 in the frequency domain; trapezoid rule on the given grid).

    Args:
        f_hz: 1-D strictly ascending frequency grid [Hz] (> 0), at least 2 frequencies.
        acc_psd_hz: one-sided acceleration PSD per Hz on ``f_hz`` [(m/s²)²/Hz], shaped
            ``(..., n_f)``.
        name, variant: the weighting, see :func:`weighting`.

    Returns:
        :math:`a_w` [m/s²], shaped ``(...,)``.

    Raises:
        ValueError naming the argument: ``f_hz`` not 1-D, with fewer than 2 frequencies (an
        empty grid would silently give 0), not strictly ascending or not > 0; ``acc_psd_hz``
        not shaped ``(..., n_f)``.
    """
    f, g = check_psd_grid_hz(f_hz, acc_psd_hz)
    w = weighting(f, name, variant=variant)
    w2 = jnp.real(w) ** 2 + jnp.imag(w) ** 2
    return jnp.sqrt(jnp.trapezoid(w2 * g, f, axis=-1))


def weighted_rms_series(
    acc: Any, dt: Any, name: str, *, variant: str | None = None, axis: int = -1
) -> jnp.ndarray:
    r"""Frequency-weighted RMS :math:`a_w` of a sampled acceleration time series [m/s²].

    The record is weighted in the frequency domain: with :math:`A_k` its discrete Fourier
    transform at :math:`f_k = k/(N\,\Delta t)`, Parseval gives

    .. math:: a_w^2 = \frac{1}{N^2}\sum_{k} |W(f_k)|^2 |A_k|^2

    over the two-sided spectrum (W(0) = 0: the band-limiting high-pass removes the mean). This is
    the time-domain counterpart of :func:`weighted_rms` (ISO 2631-1:1997 §6.4.2 with the weighting
    applied as an ideal, zero-phase filter); it treats the record as periodic, so use records much
    longer than the weighting's 0.4 Hz high-pass time constant.

    Args:
        acc: acceleration samples [m/s²], time along ``axis``.
        dt: sample spacing [s] (> 0).
        name, variant: the weighting, see :func:`weighting`.
        axis: the time axis.

    Returns:
        :math:`a_w` in m/s² with ``axis`` removed.
    """
    check_positive("dt", dt, unit="s")
    a = jnp.moveaxis(jnp.asarray(acc), axis, -1)
    n = a.shape[-1]
    if n < 2:
        raise ValueError(f"acc must hold at least 2 samples along axis {axis}; got {n}")
    spec = jnp.fft.rfft(a, axis=-1)
    f = jnp.fft.rfftfreq(n, dt)
    w = weighting(f[1:], name, variant=variant)
    w2 = jnp.concatenate([jnp.zeros(1), jnp.real(w) ** 2 + jnp.imag(w) ** 2])
    # one-sided sum: every bin but DC (and Nyquist for even n) counts twice
    mult = jnp.full(f.shape, 2.0).at[0].set(1.0)
    if n % 2 == 0:
        mult = mult.at[-1].set(1.0)
    power = mult * w2 * (jnp.real(spec) ** 2 + jnp.imag(spec) ** 2)
    return jnp.sqrt(jnp.sum(power, axis=-1)) / n


# ISO 2631 (1978/1985) fatigue-decreased-proficiency levels (docs/RIDE.md table): exposure time in
# hours -> a_z0 (vertical, 4-8 Hz) and a_h0 (horizontal, 1-2 Hz), m/s² RMS per 1/3-octave band.
_EXPOSURE_H = np.array([1 / 60, 16 / 60, 25 / 60, 1.0, 2.5, 4.0, 8.0, 16.0, 24.0])
_A_Z0 = np.array([2.80, 2.12, 1.80, 1.18, 0.71, 0.53, 0.315, 0.212, 0.14])
_A_H0 = np.array([2.0, 1.50, 1.25, 0.85, 0.50, 0.355, 0.224, 0.15, 0.10])
_KIND_FACTOR = {"fdp": 1.0, "reduced_comfort": 1.0 / 3.15, "exposure_limit": 2.0}


def boundary(
    f_hz: Any, axis: str = "vertical", exposure_h: Any = 1.0, kind: str = "fdp"
) -> jnp.ndarray:
    r"""ISO 2631 (1978/1985) limit of the RMS acceleration in a one-third-octave band.

    Fatigue-decreased proficiency (FDP), valid 1–80 Hz (docs/RIDE.md, "ISO 2631 (1978/1985)
    boundaries"):

    * vertical (z): :math:`a_{z0}(T)\sqrt{4/f}` for :math:`1 \le f < 4` Hz, :math:`a_{z0}(T)` for
      4–8 Hz, :math:`a_{z0}(T)\,f/8` above 8 Hz, i.e.
      :math:`a_{z0}\max(\sqrt{4/f}, 1, f/8)`;
    * horizontal (x, y): :math:`a_{h0}(T)` for 1–2 Hz, :math:`a_{h0}(T)\,f/2` above 2 Hz, i.e.
      :math:`a_{h0}\max(1, f/2)`.

    Reduced comfort = FDP / 3.15, exposure limit = 2 · FDP. :math:`a_{z0}(T)`, :math:`a_{h0}(T)`
    are interpolated linearly in :math:`(\log T, \log a)` between the tabulated exposure times
    1 min, 16 min, 25 min, 1 h, 2.5 h, 4 h, 8 h, 16 h, 24 h. The table is the commonly
    reproduced one; the primary table rounds to preferred numbers (allow about 3 %).

    Args:
        f_hz: band centre frequency, Hz, in [1, 80] (checked when concrete), any shape.
        axis: ``"vertical"`` or ``"horizontal"``.
        exposure_h: daily exposure time T in hours, in [1/60, 24] (checked when concrete).
        kind: ``"fdp"``, ``"reduced_comfort"`` or ``"exposure_limit"``.

    Returns:
        the limit in m/s² (band RMS), shaped like ``f_hz`` broadcast with ``exposure_h``.
    """
    check_choice("axis", axis, ("vertical", "horizontal"))
    check_choice("kind", kind, tuple(_KIND_FACTOR))
    check_range("exposure_h", exposure_h, float(_EXPOSURE_H[0]), float(_EXPOSURE_H[-1]), unit="h")
    check_range("f_hz", f_hz, 1.0, 80.0, unit="Hz")
    f = jnp.asarray(f_hz)
    f = f.astype(jnp.result_type(f, 1.0))
    t = jnp.asarray(exposure_h)
    table = _A_Z0 if axis == "vertical" else _A_H0
    a0 = jnp.exp(jnp.interp(jnp.log(t), jnp.log(_EXPOSURE_H), jnp.log(table)))
    if axis == "vertical":
        shape = jnp.maximum(jnp.maximum(jnp.sqrt(4.0 / f), 1.0), f / 8.0)
    else:
        shape = jnp.maximum(1.0, f / 2.0)
    return _KIND_FACTOR[kind] * a0 * shape


#: ISO 2631-1:1997 C.2.3 comfort phrases: (upper limit of the range in m/s², phrase). The
#: published ranges overlap; :func:`comfort_label` uses the upper limits (see there).
COMFORT_SCALE = (
    (0.315, "not uncomfortable"),
    (0.63, "a little uncomfortable"),
    (1.0, "fairly uncomfortable"),
    (1.6, "uncomfortable"),
    (2.5, "very uncomfortable"),
    (math.inf, "extremely uncomfortable"),
)


def comfort_label(a_w: float) -> str:
    r"""ISO 2631-1:1997 (Annex C.2.3) comfort phrase for a weighted (or total) RMS acceleration.

    Published ranges (m/s²): < 0.315 not uncomfortable; 0.315–0.63 a little uncomfortable;
    0.5–1 fairly uncomfortable; 0.8–1.6 uncomfortable; 1.25–2.5 very uncomfortable; > 2
    extremely uncomfortable. The ranges overlap; this function returns the **lower** (milder) of
    the overlapping phrases, i.e. a value is given the first phrase whose range contains it, so
    the thresholds are the upper limits 0.315, 0.63, 1, 1.6 and 2.5 m/s² (a value equal to a
    threshold takes the harsher phrase). See :data:`COMFORT_SCALE`.

    Args:
        a_w: weighted RMS acceleration [m/s²] (a concrete number >= 0, not a traced value).

    Returns:
        the phrase (a ``str``, no physical units).
    """
    value = concrete_scalar("a_w", a_w, caller="comfort_label", unit="m/s²")
    for upper, phrase in COMFORT_SCALE:
        if value < upper:
            return phrase
    return COMFORT_SCALE[-1][1]


def vibration_total(
    a_wx: Any, a_wy: Any, a_wz: Any, k: tuple[float, float, float] = (1.4, 1.4, 1.0)
) -> jnp.ndarray:
    r"""Vibration total value :math:`a_v = \sqrt{k_x^2 a_{wx}^2 + k_y^2 a_{wy}^2 +
    k_z^2 a_{wz}^2}` (ISO 2631-1:1997 eq. 9).

    Args:
        a_wx, a_wy, a_wz: weighted RMS accelerations along x, y, z [m/s²] (broadcastable).
        k: multiplying factors [-]; the default (1.4, 1.4, 1) is for a seated person's floor
            vibration in comfort assessment (docs/RIDE.md). Must be >= 0.

    Returns:
        :math:`a_v` [m/s²].
    """
    if len(k) != 3:
        raise ValueError(f"k must be three factors (k_x, k_y, k_z); got {k!r}")
    check_positive("k", k, allow_zero=True)
    kx, ky, kz = k
    ax, ay, az = jnp.asarray(a_wx), jnp.asarray(a_wy), jnp.asarray(a_wz)
    return jnp.sqrt((kx * ax) ** 2 + (ky * ay) ** 2 + (kz * az) ** 2)
