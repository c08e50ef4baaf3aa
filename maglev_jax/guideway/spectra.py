r"""Guideway irregularity power spectral densities (PSDs) and their unit conventions.

Conventions (docs/RIDE.md "PSD conventions"; never mix them)
-------------------------------------------------------
* Spatial wavenumber ``Ω`` (``omega_s``) in rad/m; temporal angular frequency ``ω = Ω·V``
  (``omega``) in rad/s at vehicle speed ``V`` (``speed``) in m/s; frequency ``f = ω/2π`` in Hz
  only where a name says ``_hz``.
* Every function returns a **one-sided** PSD unless a ``convention`` argument says otherwise:

  - spatial, per rad/m:   ``σ² = ∫₀^∞ G_Ω(Ω) dΩ``   (units m²/(rad/m) for an elevation in m);
  - temporal, per rad/s:  ``G_ω(ω) = G_Ω(ω/V)/V``, ``σ² = ∫₀^∞ G_ω dω``  (m²/(rad/s));
  - per cycle/m:          ``G_n(n) = 2π·G_Ω(2πn)``   (:func:`spatial_per_cycle`);
  - per Hz:               ``G_f(f) = 2π·G_ω(2πf)``   (:func:`temporal_to_per_hz`).

* The GA Urban Maglev paper's ``φ`` convention has ``σ² = (1/2π)∫₀^∞ φ(ω) dω``, i.e.
  ``φ = 2π·G_ω`` (and for its spatial ``φ_r(k)``: ``φ_r = 2π·G_Ω``). It is offered only as a
  named ``convention="ga_phi"`` and by the converters :func:`ga_phi_to_one_sided` /
  :func:`one_sided_to_ga_phi`; convert at the boundary.

Everything is pure ``jax.numpy`` and safe under ``jit``/``vmap``/``grad``. Argument checks
(:mod:`maglev_jax._checks`, docs/errors.md) raise ``ValueError`` naming the argument on concrete
values; on traced values (``vmap`` over speeds, a sweep) the scalar parameters that could flip
or break a PSD — ``speed``, ``sigma``, ``module_length``, ``pad_length``, ``A`` — are checked
at run time instead (``equinox.error_if``: an error naming the argument by default, NaN under
``EQX_ON_ERROR=nan``), so a negative, zero or NaN speed never gives a finite (e.g. negative)
PSD. Frequency/wavenumber arguments are not checked. String/int selectors (``level``,
``direction``, ``convention``, ``track_class``) are static Python values.

Sources: GA Urban Maglev ride-quality paper (docs/PAPERS.md §1a: eqs. 2, 3/4, 7), Nagai 1990 eq. 7,
docs/RIDE.md (FRA classes in the Zhai form, German ORE B176 spectra).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax.numpy as jnp
import numpy as np

from maglev_jax._checks import check_choice, check_positive, is_concrete, runtime_positive

__all__ = [
    "FRA_A_V_CM2",
    "FRA_K",
    "FRA_OMEGA_C",
    "GERMAN_A",
    "GERMAN_OMEGA_C",
    "GERMAN_OMEGA_R",
    "german",
    "fra",
    "ga_phi_to_one_sided",
    "one_sided_to_ga_phi",
    "pad_averaging",
    "per_hz_to_temporal",
    "power_law",
    "random_walk_modules",
    "random_walk_modules_spatial",
    "spatial_per_cycle",
    "spatial_per_rad",
    "temporal",
    "temporal_to_per_hz",
    "variance",
]

_TWO_PI = 2.0 * np.pi

#: FRA (Zhai form) scale factor k (dimensionless). docs/RIDE.md.
FRA_K = 0.25
#: FRA (Zhai form) cut-off wavenumber Ω_c in rad/m. docs/RIDE.md.
FRA_OMEGA_C = 0.8245
#: FRA vertical-profile roughness A_v for classes 1..6 in cm²·rad/m (×1e-4 for m²·rad/m).
#: docs/RIDE.md.
FRA_A_V_CM2 = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}

#: German high-speed (ORE B176) cut-off wavenumber Ω_c in rad/m. docs/RIDE.md.
GERMAN_OMEGA_C = 0.8246
#: German high-speed (ORE B176) low-wavenumber corner Ω_r in rad/m. docs/RIDE.md.
GERMAN_OMEGA_R = 0.0206
#: German high-speed (ORE B176) roughness A in m²·rad/m, keyed by (level, direction). docs/RIDE.md.
GERMAN_A = {
    ("low", "vertical"): 4.032e-7,
    ("low", "alignment"): 2.119e-7,
    ("high", "vertical"): 1.080e-6,
    ("high", "alignment"): 6.125e-7,
}

_CONVENTIONS = ("one_sided", "ga_phi")


def _as_float(x: Any) -> jnp.ndarray:
    """``x`` as a JAX array of the default float dtype (integers promoted; floats kept)."""
    x = jnp.asarray(x)
    if not jnp.issubdtype(x.dtype, jnp.inexact):
        x = x.astype(jnp.result_type(float))
    return x


def _sinc2_half(x: jnp.ndarray) -> jnp.ndarray:
    r"""``[sin(x/2)/(x/2)]² = 2(1 − cos x)/x²``, equal to 1 at x = 0 with finite derivatives.

    ``jnp.sinc(y) = sin(πy)/(πy)``, so ``jnp.sinc(x/2π)² = [sin(x/2)/(x/2)]²``; ``jnp.sinc`` has
    a Maclaurin-series rule at 0, so value and gradient are finite there, and the form avoids
    the cancellation of ``1 − cos x`` for small ``x``.
    """
    return jnp.sinc(x / _TWO_PI) ** 2


# --------------------------------------------------------------------------------------------
# Conversions between conventions
# --------------------------------------------------------------------------------------------


def ga_phi_to_one_sided(phi: Any) -> jnp.ndarray:
    r"""GA ``φ`` convention → one-sided PSD: ``G = φ / (2π)``.

    GA's ``φ`` has ``σ² = (1/2π)∫₀^∞ φ dω``; the one-sided ``G`` has ``σ² = ∫₀^∞ G dω``. The
    same factor applies to GA's spatial ``φ_r(k)`` (``G_Ω = φ_r/2π``).

    Args:
        phi: PSD values in GA's φ convention (temporal [m²/(rad/s)]; spatial [m²/(rad/m)]).

    Returns:
        One-sided PSD values in the same units. Source: docs/PAPERS.md §1a, docs/RIDE.md.
    """
    return _as_float(phi) / _TWO_PI


def one_sided_to_ga_phi(G: Any) -> jnp.ndarray:
    r"""One-sided PSD → GA ``φ`` convention: ``φ = 2π·G`` (inverse of :func:`ga_phi_to_one_sided`).

    Args:
        G: one-sided PSD values (temporal [m²/(rad/s)] or spatial [m²/(rad/m)]).

    Returns:
        PSD values in GA's convention ``σ² = (1/2π)∫₀^∞ φ dω``. Source: docs/PAPERS.md §1a,
        docs/RIDE.md.
    """
    return _as_float(G) * _TWO_PI


def spatial_per_cycle(G_Omega_values: Any) -> jnp.ndarray:
    r"""One-sided spatial PSD per rad/m → per cycle/m: ``G_n(n) = 2π·G_Ω(2πn)``.

    Pass the values of ``G_Ω`` [m²/(rad/m)] evaluated at ``Ω = 2πn`` [rad/m]; the result is
    ``G_n`` at the spatial frequencies ``n`` [cycles/m], in [m²/(cycle/m)]. Variance is preserved:
    ``∫G_n dn = ∫G_Ω dΩ``. Source: docs/RIDE.md.
    """
    return _as_float(G_Omega_values) * _TWO_PI


def spatial_per_rad(G_n_values: Any) -> jnp.ndarray:
    r"""One-sided spatial PSD per cycle/m → per rad/m: ``G_Ω(Ω) = G_n(Ω/2π)/(2π)``.

    Inverse of :func:`spatial_per_cycle`: pass ``G_n`` [m²/(cycle/m)] at ``n`` [cycles/m]; the
    result is ``G_Ω`` [m²/(rad/m)] at ``Ω = 2πn`` [rad/m]. Source: docs/RIDE.md.
    """
    return _as_float(G_n_values) / _TWO_PI


def temporal_to_per_hz(G_omega_values: Any) -> jnp.ndarray:
    r"""One-sided temporal PSD per rad/s → per Hz: ``G_f(f) = 2π·G_ω(2πf)``.

    Pass ``G_ω`` [u²/(rad/s)] (u the signal's unit) evaluated at ``ω = 2πf`` [rad/s]; the result
    is ``G_f`` [u²/Hz] at ``f`` [Hz]. Variance is preserved. Source: docs/RIDE.md.
    """
    return _as_float(G_omega_values) * _TWO_PI


def per_hz_to_temporal(G_f_values: Any) -> jnp.ndarray:
    r"""One-sided temporal PSD per Hz → per rad/s: ``G_ω(ω) = G_f(ω/2π)/(2π)``.

    Inverse of :func:`temporal_to_per_hz`: pass ``G_f`` [u²/Hz] (u the signal's unit) at ``f``
    [Hz]; the result is ``G_ω`` [u²/(rad/s)] at ``ω = 2πf`` [rad/s]. Source: docs/RIDE.md.
    """
    return _as_float(G_f_values) / _TWO_PI


def temporal(spatial_psd: Callable[[jnp.ndarray], Any], omega: Any, speed: Any) -> jnp.ndarray:
    r"""Temporal one-sided PSD seen at speed ``V``: ``G_ω(ω) = G_Ω(ω/V) / V``.

    Args:
        spatial_psd: callable ``Ω ↦ G_Ω`` (Ω [rad/m], G_Ω one-sided [m²/(rad/m)]), e.g.
            ``functools.partial(german, level="low")``. It may return an array of any shape
            that broadcasts against ``Ω`` (e.g. stacked spectra).
        omega: angular frequency ω [rad/s].
        speed: vehicle speed V [m/s], > 0 (checked at run time when traced).

    Returns:
        ``G_ω`` [m²/(rad/s)] (one-sided per rad/s). Variance is preserved:
        ``∫_{Va}^{Vb} G_ω dω = ∫_a^b G_Ω dΩ``. Source: docs/RIDE.md ("temporal G_ω(ω) =
        G_Ω(ω/V)/V").
    """
    if not callable(spatial_psd):
        raise TypeError(f"spatial_psd must be a callable Ω ↦ G_Ω; got {type(spatial_psd)!r}")
    check_positive("speed", speed, unit="m/s")
    speed = runtime_positive("speed", _as_float(speed), unit="m/s", given=speed)
    return _as_float(spatial_psd(_as_float(omega) / speed)) / speed


# --------------------------------------------------------------------------------------------
# Spectrum families
# --------------------------------------------------------------------------------------------


def power_law(omega_s: Any, A: Any) -> jnp.ndarray:
    r"""Power-law spatial PSD ``S(Ω) = A / Ω²``.

    GA Urban Maglev eq. 3 (``φ_r(k) = A/k²``), Nagai 1990 eq. 7 (temporal ``Φ(ω) = A·v/ω²``,
    obtained here as ``temporal(partial(power_law, A=A), ω, v)``).

    Args:
        omega_s: spatial wavenumber Ω [rad/m] (> 0; diverges like 1/Ω² at 0).
        A: roughness coefficient [m·rad] (= m²/(rad/m) × (rad/m)²), > 0.

    Returns:
        ``A/Ω²`` [m²/(rad/m)], in whatever convention ``A`` was stated. This function does no
        convention conversion: GA's ``A = 2σ²/L`` (docs/PAPERS.md §1a, eq. 4) is stated in GA's φ
        convention (it is the small-ΩL limit of eq. 2 in that convention), so the one-sided GA
        power law is ``ga_phi_to_one_sided(power_law(Ω, 2σ²/L)) = σ²/(π L Ω²)``. Nagai's
        ``A = 1.5e-6 m`` is used as printed (its convention is not stated in the paper).
    """
    check_positive("A", A, unit="m·rad")
    omega_s = _as_float(omega_s)
    return runtime_positive("A", _as_float(A), unit="m·rad", given=A) / omega_s**2


def fra(omega_s: Any, track_class: int) -> jnp.ndarray:
    r"""FRA track-class vertical-profile PSD (Zhai form), one-sided per rad/m.

    ``S_v(Ω) = k·A_v·Ω_c² / (Ω²·(Ω² + Ω_c²))``, ``k = 0.25``, ``Ω_c = 0.8245 rad/m``,
    ``A_v = 1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm²·rad/m`` for classes 1…6,
    converted to m²·rad/m by ×1e-4 (docs/RIDE.md, "FRA classes 1–6, vertical profile").

    Validity band (not enforced; the formula is evaluated everywhere): wavelengths
    1.524–304.8 m (5–1000 ft), i.e. ``2π/304.8 ≈ 0.0206 ≤ Ω ≤ 2π/1.524 ≈ 4.123 rad/m``.

    Args:
        omega_s: spatial wavenumber Ω [rad/m] (diverges like 1/Ω² at 0).
        track_class: FRA class, a Python ``int`` in 1..6 (static; 6 is the smoothest).

    Returns:
        ``S_v`` [m²/(rad/m)], one-sided (σ² = ∫₀^∞ S_v dΩ).
    """
    if (
        isinstance(track_class, bool)
        or not isinstance(track_class, int | np.integer)
        or int(track_class) not in FRA_A_V_CM2
    ):
        raise ValueError(f"track_class must be an int in 1..6; got {track_class!r}")
    a_v = FRA_A_V_CM2[int(track_class)] * 1e-4  # cm²·rad/m -> m²·rad/m
    omega_s = _as_float(omega_s)
    w2 = omega_s**2
    wc2 = FRA_OMEGA_C**2
    return FRA_K * a_v * wc2 / (w2 * (w2 + wc2))


def german(omega_s: Any, level: str = "low", direction: str = "vertical") -> jnp.ndarray:
    r"""German high-speed track spectrum (ORE B176), one-sided per rad/m.

    ``S(Ω) = A·Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))`` with ``Ω_c = 0.8246 rad/m``,
    ``Ω_r = 0.0206 rad/m`` and ``A`` (m²·rad/m): low disturbance ``A_v = 4.032e-7``,
    ``A_a = 2.119e-7``; high disturbance ``A_v = 1.080e-6``, ``A_a = 6.125e-7``
    (docs/RIDE.md, "German high-speed (ORE B176)"). The cross-level form (with ``Ω_s = 0.4380
    rad/m``
    and ``b = 0.75 m``) is not implemented. Finite at Ω = 0 (``S(0) = A/Ω_r²``) with finite
    gradient; the total variance is ``A·Ω_c²·(π/2)(1/Ω_r − 1/Ω_c)/(Ω_c² − Ω_r²)``.

    Args:
        omega_s: spatial wavenumber Ω [rad/m].
        level: ``"low"`` or ``"high"`` disturbance.
        direction: ``"vertical"`` (profile, A_v) or ``"alignment"`` (lateral, A_a).

    Returns:
        ``S`` [m²/(rad/m)], one-sided (σ² = ∫₀^∞ S dΩ).
    """
    check_choice("level", level, ("low", "high"))
    check_choice("direction", direction, ("vertical", "alignment"))
    a = GERMAN_A[(level, direction)]
    omega_s = _as_float(omega_s)
    w2 = omega_s**2
    wc2 = GERMAN_OMEGA_C**2
    wr2 = GERMAN_OMEGA_R**2
    return a * wc2 / ((w2 + wr2) * (w2 + wc2))


def random_walk_modules_spatial(omega_s: Any, sigma: Any, module_length: Any) -> jnp.ndarray:
    r"""Spatial PSD of guideway modules with independent random-walk joint errors (one-sided).

    ``G_Ω(Ω) = 2σ²(1 − cos ΩL) / (π L³ Ω⁴) = σ²/(π L Ω²) · [sin(ΩL/2)/(ΩL/2)]²``  (per rad/m).

    Derivation (the spatial form of GA Urban Maglev eq. 2): the elevation is linearly
    interpolated between joints every ``L``; the joint-to-joint increments are iid with std
    ``σ``, so the slope is piecewise constant with variance ``σ²/L²`` per module and independent
    between modules. With a random joint phase the slope autocorrelation is triangular,
    ``R_s(ξ) = (σ²/L²)(1 − |ξ|/L)`` for ``|ξ| < L``, whose one-sided PSD is
    ``G_s = 2σ²(1 − cos ΩL)/(π L³ Ω²)``; elevation is the integral of slope, so
    ``G_Ω = G_s/Ω²``. For small ΩL it tends to ``σ²/(π L Ω²)``, the one-sided form of GA's
    power law ``φ_r = A/Ω²`` with ``A = 2σ²/L`` (GA eq. 3/4). It is evaluated in the sinc² form
    (``1 − cos x = 2 sin²(x/2)``) so small ΩL loses no precision; it diverges like 1/Ω² at
    Ω → 0 (a random walk has unbounded variance) but is finite (no NaN) for every Ω > 0.

    Args:
        omega_s: spatial wavenumber Ω [rad/m] (> 0).
        sigma: std of the elevation increment between adjacent joints [m] (> 0). (GA calls it
            the random elevation error at the joints, ±3 mm.)
        module_length: joint spacing L [m] (> 0), e.g. 15 m.

    Returns:
        ``G_Ω`` [m²/(rad/m)], one-sided (σ² = ∫₀^∞ G_Ω dΩ). Source: GA Urban Maglev eq. 2,
        docs/PAPERS.md §1a; derivation above.
    """
    check_positive("sigma", sigma, unit="m")
    check_positive("module_length", module_length, unit="m")
    omega_s = _as_float(omega_s)
    sigma = runtime_positive("sigma", _as_float(sigma), unit="m", given=sigma)
    L = runtime_positive("module_length", _as_float(module_length), unit="m", given=module_length)
    return sigma**2 / (jnp.pi * L * omega_s**2) * _sinc2_half(omega_s * L)


def random_walk_modules(
    omega: Any,
    speed: Any,
    sigma: Any,
    module_length: Any,
    convention: str = "one_sided",
) -> jnp.ndarray:
    r"""Temporal PSD of the random-walk guideway modules (GA Urban Maglev eq. 2).

    GA's φ convention (``σ_r² = (1/2π)∫₀^∞ φ' dω``):
    ``φ'(ω) = 4σ²V³(1 − cos(ωL/V)) / (L³ω⁴)``; one-sided per rad/s:
    ``G_ω = φ'/(2π) = 2σ²V³(1 − cos(ωL/V)) / (π L³ ω⁴)``, which is exactly
    ``temporal(partial(random_walk_modules_spatial, sigma=σ, module_length=L), ω, V)``
    (see :func:`random_walk_modules_spatial` for the derivation: a linearly interpolated random
    walk with iid joint-to-joint increments of std σ). As ``ωL/V → 0`` it tends to the power
    law ``A·V/ω²`` (φ convention) with ``A = 2σ²/L`` (GA eqs. 3/4). Evaluated in sinc² form:
    no NaN for tiny ω > 0; diverges like 1/ω² at ω → 0.

    Args:
        omega: angular frequency ω [rad/s] (> 0).
        speed: vehicle speed V [m/s] (> 0).
        sigma: std of the joint-to-joint elevation increment [m] (> 0).
        module_length: joint spacing L [m] (> 0).
        convention: ``"one_sided"`` (default, [m²/(rad/s)], σ² = ∫₀^∞ G dω) or ``"ga_phi"``
            (GA's φ, [m²/(rad/s)], σ² = (1/2π)∫₀^∞ φ dω).

    Returns:
        The temporal PSD in the requested convention.
    """
    check_choice("convention", convention, _CONVENTIONS)
    check_positive("speed", speed, unit="m/s")
    check_positive("sigma", sigma, unit="m")
    check_positive("module_length", module_length, unit="m")

    def spatial(omega_s: jnp.ndarray) -> jnp.ndarray:
        return random_walk_modules_spatial(omega_s, sigma, module_length)

    g = temporal(spatial, omega, speed)
    return one_sided_to_ga_phi(g) if convention == "ga_phi" else g


def pad_averaging(omega: Any, speed: Any, pad_length: Any) -> jnp.ndarray:
    r"""Pad-averaging (moving-average) factor of GA Urban Maglev eq. 7.

    ``P(ω) = 2(1 − cos x)/x² = [sin(x/2)/(x/2)]²``, ``x = ωL_p/V``: the squared magnitude of
    the transfer function of a moving average of the guideway elevation over a pad of length
    ``L_p``; ``φ_PA = φ·P``. Dimensionless and convention-free (multiplies a PSD in any
    convention). ``P → 1`` as ω → 0 (evaluated as ``jnp.sinc(x/2π)²``, so value and gradient
    are finite at ω = 0); zeros at ``x = 2πn``. For the spatial factor pass ``omega = Ω``
    (rad/m) and ``speed = 1``.

    Args:
        omega: angular frequency ω [rad/s].
        speed: vehicle speed V [m/s] (> 0).
        pad_length: pad (magnet set) length L_p [m] (> 0), e.g. 3.6 m.

    Returns:
        The dimensionless factor P(ω) [-]. Source: GA Urban Maglev eq. 7, docs/PAPERS.md §1a.
    """
    check_positive("speed", speed, unit="m/s")
    check_positive("pad_length", pad_length, unit="m")
    speed = runtime_positive("speed", _as_float(speed), unit="m/s", given=speed)
    pad_length = runtime_positive("pad_length", _as_float(pad_length), unit="m", given=pad_length)
    x = _as_float(omega) * pad_length / speed
    return _sinc2_half(x)


# --------------------------------------------------------------------------------------------
# Integration
# --------------------------------------------------------------------------------------------


def variance(psd: Callable[[jnp.ndarray], Any] | Any, grid: Any) -> jnp.ndarray:
    r"""Variance in a band: ``σ² = ∫_{grid[0]}^{grid[-1]} G(x) dx`` by the trapezoidal rule.

    Args:
        psd: a one-sided PSD, either a callable evaluated on ``grid`` or an array of its values
            on ``grid`` (last axis of the same length as ``grid``; leading axes are batched).
            Per rad/m with a grid of Ω in rad/m, or per rad/s with a grid of ω in rad/s (or per
            Hz with a grid in Hz): the integral is over the grid's own variable.
        grid: ascending 1-D array of at least two abscissae spanning the band ([rad/m],
            [rad/s] or [Hz], matching the PSD).

    Returns:
        σ² over the band ([m²] for an elevation PSD), shape of ``psd`` without its last axis.
        Source: docs/RIDE.md (one-sided convention σ² = ∫₀^∞ G dΩ restricted to the band).
    """
    grid = _as_float(grid)
    if grid.ndim != 1 or grid.shape[0] < 2:
        raise ValueError(f"grid must be a 1-D array of at least 2 points; got shape {grid.shape}")
    if is_concrete(grid) and not bool(np.all(np.diff(np.asarray(grid)) > 0)):
        raise ValueError("grid must be strictly ascending")
    values = _as_float(psd(grid) if callable(psd) else psd)
    if values.ndim == 0 or values.shape[-1] != grid.shape[0]:
        raise ValueError(
            f"psd values must have last-axis length len(grid) = {grid.shape[0]}; "
            f"got shape {values.shape}"
        )
    return jnp.trapezoid(values, grid, axis=-1)
