r"""Ride and suspension-travel measures used as tuning losses and constraints.

Both are model-agnostic: a model enters as a function, so the same measures serve every linear
model (frequency domain) and every model with a state-space form (time domain).

Frequency domain (:func:`frequency_domain_rms`). For speed V the guideway's one-sided temporal
PSD is :math:`G_\omega(\omega) = G_\Omega(\omega/V)/V` (docs/RIDE.md), optionally times the
pad-averaging
factor (GA eq. 7); an output y with frequency response :math:`H_y` has

.. math:: \sigma_y^2(V) = \int_{\omega_1}^{\omega_2} |W(\omega/2\pi)|^2\,|H_y(j\omega)|^2\,
          G_\omega(\omega)\,d\omega

with W an ISO 2631-1 weighting (or 1), integrated by the trapezoid rule on a log grid from
``f_min_hz`` to ``f_max_hz``. ``vmap`` over speeds; differentiable in the parameters.

Time domain (:func:`time_domain_rms`). The same quantities from ``lti.lsim`` runs on pad-averaged
profiles (one per seed) traversed at each speed: RMS over the record after a settling time,
weighted by :func:`maglev_jax.ride.iso2631.weighted_rms_series` where asked. Differentiable
through the exact discretisation and the scan (gradients through the simulation).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import lti
from ._checks import check_positive
from .guideway import spectra
from .ride import iso2631

__all__ = ["frequency_domain_rms", "time_domain_rms", "guideway_inputs", "speed_average"]


def frequency_domain_rms(
    freqresp: Callable,
    params,
    speeds,
    spatial_psd: Callable,
    *,
    outputs: Sequence[str],
    weightings: dict | None = None,
    pad_length=None,
    f_min_hz: float = 0.1,
    f_max_hz: float = 100.0,
    n_freq: int = 1500,
) -> dict:
    r"""RMS of each output per speed from the frequency domain (module docstring).

    Arguments:
        freqresp: ``freqresp(params, omega) -> H`` shaped ``(len(outputs), 1, n_omega)``: the
            responses of ``outputs`` (in that order) to the guideway elevation [per m], e.g.
            ``functools.partial(heave2dof.freqresp_guideway, outputs=outputs)``.
        params: the model parameters (may be traced).
        speeds: 1-D speeds [m/s] (> 0).
        spatial_psd: one-sided spatial PSD Ω ↦ G_Ω [m²/(rad/m)], e.g.
            ``functools.partial(guideway.spectra.german, level="high")``.
        outputs: output names (keys of the result).
        weightings: ``{output: "Wk" | "Wd" | "Wb"}`` ISO 2631 weightings (others unweighted).
        pad_length: pad/magnet length Lp [m] for the averaging factor (None: none).
        f_min_hz, f_max_hz, n_freq: the integration band [Hz] and grid size (log-spaced).

    Returns:
        ``{output: (n_speeds,) RMS}`` in the output's unit (m/s² for accelerations, m for
        displacements).
    """
    weightings = dict(weightings or {})
    unknown = set(weightings) - set(outputs)
    if unknown:
        raise ValueError(f"weightings names outputs {sorted(unknown)} not in outputs {outputs!r}")
    check_positive("f_min_hz", f_min_hz, unit="Hz")
    if not f_max_hz > f_min_hz:
        raise ValueError(f"f_max_hz must exceed f_min_hz = {f_min_hz}; got {f_max_hz}")
    if pad_length is not None:
        check_positive("pad_length", pad_length, unit="m")
    speeds = jnp.atleast_1d(jnp.asarray(speeds, dtype=jnp.result_type(float)))
    check_positive("speeds", speeds, unit="m/s")
    f_hz = np.geomspace(f_min_hz, f_max_hz, n_freq)
    omega = jnp.asarray(2 * np.pi * f_hz)
    w2 = jnp.stack(
        [
            iso2631.weighting_magnitude(f_hz, weightings[o]) ** 2
            if o in weightings
            else jnp.ones_like(omega)
            for o in outputs
        ]
    )  # (n_out, n_omega)
    H = freqresp(params, omega)
    if H.shape != (len(outputs), 1, omega.shape[0]):
        raise ValueError(
            f"freqresp must return shape ({len(outputs)}, 1, n_omega) for outputs {outputs!r}; "
            f"got {H.shape}"
        )
    gain2 = jnp.real(H[:, 0]) ** 2 + jnp.imag(H[:, 0]) ** 2  # (n_out, n_omega)

    def at_speed(v):
        g = spectra.temporal(spatial_psd, omega, v)
        if pad_length is not None:
            g = g * spectra.pad_averaging(omega, v, pad_length)
        return jnp.sqrt(jnp.trapezoid(w2 * gain2 * g, omega, axis=-1))

    rms = jax.vmap(at_speed)(speeds)  # (n_speeds, n_out)
    return {o: rms[:, i] for i, o in enumerate(outputs)}


def guideway_inputs(profile, speed, dt, n_steps: int) -> jax.Array:
    r"""The default ``drive_inputs`` of :func:`time_domain_rms`: the guideway value r [m] and
    rate ṙ [m/s] a vehicle sees at constant ``speed`` [m/s], sampled every ``dt`` [s]
    (``profile.sample``: r = h(V t), ṙ = V h'(V t), the moving-vehicle mapping of docs/RIDE.md), as
    ``(n_steps, 2)`` = (r, ṙ) for the inputs ``("guideway", "guideway_rate")``."""
    r, rdot = profile.sample(speed, dt, n_steps)
    return jnp.stack([r, rdot], axis=1)


def _seed_keys(keys) -> jax.Array:
    """``keys`` as a batch of ``jax.random`` keys: typed keys and raw ``uint32`` keys (n, 2)
    pass through unchanged; an integer array (n,) of seeds becomes ``jax.random.key(seed)``."""
    if isinstance(keys, (bool, float, complex, str)) or keys is None:
        raise TypeError(
            f"keys must be a batch of jax.random keys or a 1-D array of integer seeds; got "
            f"{type(keys).__name__}"
        )
    if not isinstance(keys, jax.Array):
        keys = jnp.asarray(keys)
    dtype = keys.dtype
    if jax.dtypes.issubdtype(dtype, jax.dtypes.prng_key):
        if keys.ndim != 1:
            raise ValueError(f"keys must be a 1-D batch of keys (one per seed); got {keys.shape}")
        return keys
    if not jnp.issubdtype(dtype, jnp.integer) or jnp.issubdtype(dtype, jnp.bool_):
        raise TypeError(
            f"keys must be jax.random keys or integer seeds; got an array of dtype {dtype}"
        )
    if keys.ndim == 2 and keys.shape[1] == 2 and dtype == jnp.uint32:
        return keys  # raw (legacy jax.random.PRNGKey) keys, one row per seed
    if keys.ndim != 1:
        raise ValueError(
            f"keys: integer seeds must be a 1-D array (one per seed), raw keys uint32 shaped "
            f"(n_seeds, 2); got shape {keys.shape}"
        )
    return jax.vmap(jax.random.key)(keys)


def time_domain_rms(
    state_space: Callable,
    params,
    speeds,
    profile: Callable,
    keys,
    *,
    outputs: Sequence[str],
    weightings: dict | None = None,
    dt: float,
    t_end: float,
    t_settle: float,
    inputs: Sequence[str] = ("guideway", "guideway_rate"),
    drive_inputs: Callable = guideway_inputs,
    rate_inputs: Sequence[str] | None = None,
) -> dict:
    r"""RMS of each output per (speed, seed) from exact ``lti.lsim`` runs (module docstring).

    Arguments:
        state_space: ``state_space(params) -> lti.StateSpace`` (e.g. ``heave2dof.state_space``)
            with (at least) the inputs named by ``inputs``.
        params: the model parameters (may be traced).
        speeds: 1-D speeds [m/s].
        profile: ``profile(key) -> guideway.profiles.Profile``, already pad-averaged if wanted
            and long enough for ``max(speeds)·t_end`` (built inside the batch, once per seed and
            shared by all speeds).
        keys: one per seed: a batch of ``jax.random`` keys (e.g. ``jax.random.split``; typed
            or raw ``uint32`` (n_seeds, 2)), or a 1-D integer array of seeds (as
            :func:`maglev_jax.sweep.sweep` hands them out), each turned into
            ``jax.random.key(seed)``.
        outputs, weightings: as for :func:`frequency_domain_rms`.
        dt, t_end, t_settle: time step, record length and discarded start [s].
        inputs: the names of the ``state_space`` inputs driven, in the column order of
            ``drive_inputs``' result (the other inputs are held at zero). Default: the guideway
            value and rate.
        drive_inputs: ``drive_inputs(profile, speed, dt, n_steps) -> (n_steps, len(inputs))``,
            the input samples at ``t_k = k·dt`` [each input's unit] for one profile and speed
            [m/s]. Default :func:`guideway_inputs`: ``(r, ṙ)`` from ``profile.sample``.
        rate_inputs: the ``inputs`` that are rates, held at zero in the initial equilibrium
            (below). Default: those whose name ends in ``"_rate"`` (the library's naming, e.g.
            ``"guideway_rate"``).

    Each run starts at the static equilibrium for the first input sample with the rates set
    to zero, x0 = −A⁻¹ B u0 (default layout: u0 = (r0, 0)), which removes most of the start-up
    transient; the RMS is taken over t ≥ t_settle.

    Returns:
        ``{output: (n_speeds, n_seeds) RMS}`` in the output's unit ([m/s²] for accelerations,
        [m] for displacements). Source: exact discretisation in ``lti.lsim``; ISO 2631-1
        weightings as in docs/RIDE.md.
    """
    weightings = dict(weightings or {})
    unknown = set(weightings) - set(outputs)
    if unknown:
        raise ValueError(f"weightings names outputs {sorted(unknown)} not in outputs {outputs!r}")
    check_positive("dt", dt, unit="s")
    check_positive("t_end", t_end, unit="s")
    if not 0 <= t_settle < t_end:
        raise ValueError(f"t_settle must lie in [0, t_end = {t_end}) s; got {t_settle}")
    if isinstance(inputs, str) or not all(isinstance(n, str) for n in inputs) or not inputs:
        raise ValueError(f"inputs must be a non-empty tuple of input names; got {inputs!r}")
    inputs = tuple(inputs)
    if len(set(inputs)) != len(inputs):
        raise ValueError(f"inputs must not repeat a name; got {inputs!r}")
    if not callable(drive_inputs):
        raise TypeError(
            f"drive_inputs must be callable drive_inputs(profile, speed, dt, n_steps) -> "
            f"(n_steps, {len(inputs)}); got {drive_inputs!r}"
        )
    if rate_inputs is None:
        rate_inputs = tuple(n for n in inputs if n.endswith("_rate"))
    elif isinstance(rate_inputs, str) or not set(rate_inputs) <= set(inputs):
        raise ValueError(f"rate_inputs must be a tuple of names in inputs {inputs!r}; "
                         f"got {rate_inputs!r}")  # fmt: skip
    keys = _seed_keys(keys)
    n_steps = int(round(t_end / dt)) + 1
    i0 = int(round(t_settle / dt))
    full = state_space(params)
    missing = [n for n in inputs if n not in full.inputs]
    if missing:
        raise ValueError(f"inputs {missing!r} are not inputs of the system {full.inputs!r}")
    sys = full.select(outputs=tuple(outputs), inputs=inputs)
    at_rest = np.array([n not in rate_inputs for n in inputs])
    speeds = jnp.atleast_1d(jnp.asarray(speeds, dtype=jnp.result_type(float)))

    def one(profile, v):
        u = drive_inputs(profile, v, dt, n_steps)
        if jnp.shape(u) != (n_steps, len(inputs)):
            raise ValueError(
                f"drive_inputs must return shape (n_steps, len(inputs)) = ({n_steps}, "
                f"{len(inputs)}) for inputs {inputs!r}; got {jnp.shape(u)}"
            )
        u0 = jnp.where(at_rest, u[0], jnp.zeros_like(u[0]))
        x0 = -jnp.linalg.solve(sys.A, sys.B @ u0)
        y = lti.lsim(sys, u, dt, x0)[i0:]
        out = []
        for i, o in enumerate(outputs):
            if o in weightings:
                out.append(iso2631.weighted_rms_series(y[:, i], dt, weightings[o]))
            else:
                out.append(jnp.sqrt(jnp.mean(y[:, i] ** 2)))
        return jnp.stack(out)

    def per_seed(key):
        prof = profile(key)
        return jax.vmap(lambda v: one(prof, v))(speeds)  # (n_speeds, n_out)

    rms = jnp.moveaxis(jax.vmap(per_seed)(keys), 0, 1)  # (n_speeds, n_seeds, n_out)
    return {o: rms[..., i] for i, o in enumerate(outputs)}


def speed_average(rms_by_speed, weights=None):
    r"""Mean of a per-speed measure over speeds (optionally weighted: Σ w_i x_i / Σ w_i), along
    axis 0.

    The result has the measure's unit (e.g. [m/s²] for an RMS acceleration); ``weights`` are
    relative [-]. Source: assumed — a plain arithmetic mean over the chosen speed grid, our
    scalarisation of a per-speed loss for ``tune``.
    """
    x = jnp.asarray(rms_by_speed)
    if weights is None:
        return jnp.mean(x, axis=0)
    w = jnp.asarray(weights, dtype=x.dtype)
    return jnp.tensordot(w, x, axes=1) / jnp.sum(w)
