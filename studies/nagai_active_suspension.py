r"""Optimal active secondary suspension of a repulsive maglev vehicle (Nagai, Moran & Tanaka
1990; docs/PAPERS.md §2), with two controllers side by side: the *ideal* continuous full-state
LQR of our eq. 6 reconstruction, and the controller *as built* — the rig's 50 Hz microcomputer
(sampled-data LQR with one sample of computation delay), its four sensors with the velocities
integrated from the accelerations, and the PWM valves as an averaged, saturating command
(``active_heave.as_built``; docs/design-notes.md, "Nagai as built").

0. Table 3: its 19 legible gains (MLU001) pin the scale of H and μ of our eq. 6 reading — a
   least-squares fit in log |gain| (kind *calibrated*); every MLU001 result below uses the paper's
   H values through that scale. The laboratory model keeps u in Pa (H = 3.2e12, μ = 1): Table 3
   is the MLU001's, and its scale applied to the lab leaves the lab car nearly passive (shown).
1. Step responses (guideway step): the laboratory model (Table 1; the rig's 5 mm step, valve
   command limited to ±P0) passive, ideal and as built — Fig. 4; MLU001 per H — Fig. 6.
   Overshoot, undershoot, 2 % settling and rise time by ``lti.step_info``; every as-built metric
   is the mean over the step's phase within the sampling period (20 phases; the range is in the
   summary), since a step is not synchronised with the microcomputer.
2. Car-body acceleration PSD: the lab model under the rig's random excitation (white guideway
   velocity, the ω⁻² displacement spectrum of its shaping filter) — Fig. 5; MLU001 at 300 km/h on
   eq. 7's guideway per H — Fig. 7, with the fixed point at √(k1/m1). The as-built spectra are the
   sampled-data loop's time-averaged PSD by fast-rate lifting (``control.sampled``).
3. Mass ratio α = m2/m1 from 0.5 to 5 (m2, both undamped frequencies, c2 and the actuator held)
   at the paper's H = 5e14, one compiled call — Figs. 8–10: gap step peak and settling, gap
4. Wk-weighted RMS (ISO 2631-1) and Sperling Wz of every MLU001 design at 300 km/h.
5. Tuning under a 3σ gap limit (``--gap-limit-mm``, 20 mm: a fifth of the MLU001's ~100 mm
   levitation height; the paper gives none): the ideal LQR's weights (H, μ), and the as-built
   controller's weights and sampling period (H, μ, T) with gradients through the discrete
   Riccati solver and the lifted spectrum.

Every loop's poles are checked (continuous: Re < 0; sampled: |z| < 1); an unstable design is
reported as UNSTABLE, never plotted as a result.

Writes ``nagai_table3.png``, ``nagai_step_responses.png``, ``nagai_lab_psd.png``,
``nagai_psd.png``, ``nagai_mass_ratio.png``, ``nagai_tuning.png`` and ``summary.json`` to
``--out`` (default ``results/nagai_active_suspension/``) and prints the headline table.
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import lti, plotting, ride, study, tune
from maglev_jax.models import active_heave as ah
from maglev_jax.study import CALIBRATED, REPORTED, Row, check, holds, monotonic, near, within

STUDY = study.Study("nagai_active_suspension", paper="nagai", kind="reproduction", order=1)

LAB_H = 3.2e12  # the paper's largest laboratory weight (Fig. 4), u in Pa
LAB_MU = 1.0  # not printed: equal weight on the two suspensions' energies
LAB_STEP_M = 0.005  # Fig. 4's axis (0…0.01 m with an 85 % overshoot) fits a 5 mm step
LAB_U_MAX = 1.01e5  # Table 1's P0: the valve command cannot drive the chamber below vacuum
MLU_H = ah.TABLE3_H  # the paper's H values; ours = H_scale · H (Table 3 fit)
MASS_RATIO_H = 5e14  # the paper's H of Figs. 8–10
PERIOD = ah.SAMPLING_PERIOD
SPEED = 300 / 3.6  # m/s
ROUGHNESS_A = 1.5e-6  # m (eq. 7)
F_MIN_HZ, F_MAX_HZ = 0.1, 100.0
STEP_DT = 1e-3  # s
STEP_DURATION = 5.0  # s
LAB_STEP_DURATION = 8.0  # s (the passive lab car settles at 4.3 s)
RESONANCE_BAND_HZ = (0.5, 3.0)  # MLU001: f2 = 1.5, f1 = 2.05 Hz
LAB_BAND_HZ = (0.5, 6.0)  # lab: f2 = 1.48, f1 = 4.12 Hz
HIGH_FREQ_HZ = 10.0
H_BOUNDS = (1e8, 1e16)  # our H [Pa²/J]
MU_BOUNDS = (1e-4, 1e3)
PERIOD_BOUNDS = (2e-3, 0.05)  # s: 500 Hz … 20 Hz
H_SCAN_DECADES = (9.0, 15.0)
SCALE_BOUNDS = (-8.0, 2.0)  # log10 of H_ours / H_paper for the Table 3 fit
SUBSTEPS = 20  # plant sub-steps per sampling period (1 ms)
PHASES = np.arange(SUBSTEPS) / SUBSTEPS  # where in the period a step arrives (as-built steps)


# --------------------------------------------------------------------------- building blocks


def frequency_grid(n):
    f = jnp.geomspace(F_MIN_HZ, F_MAX_HZ, n)
    return f, 2 * jnp.pi * f


def _ride(f_hz, omega, acc_psd, gap_psd):
    """Ride and gap measures from one-sided PSDs per rad/s of ẍ2 and Δx1 (white ẋ0 of unit PSD
    scaled by eq. 7's A·v)."""
    vel_psd = ah.guideway_velocity_psd(ROUGHNESS_A, SPEED)
    acc_psd_hz = ride.psd_per_hz(acc_psd * vel_psd)
    return {
        "acc_psd_hz": acc_psd_hz,
        "gap_tf": jnp.sqrt(gap_psd) * omega,  # |Δx1/x0| (X0 = V0/jω)
        "gap_rms": jnp.sqrt(jnp.trapezoid(gap_psd * vel_psd, omega)),
        "wk_rms": ride.iso2631.weighted_rms(f_hz, acc_psd_hz, "Wk"),
        "wz": ride.sperling.wz(f_hz, acc_psd_hz),
    }


def spectra(sys, f_hz, omega):
    """Continuous loop: car-body acceleration PSD per Hz [(m/s²)²/Hz], gap transmissibility
    |Δx1/x0| [-], gap RMS [m], Wk a_w [m/s²] and Sperling Wz at 300 km/h on eq. 7's guideway."""
    G = lti.freqresp(sys.select(outputs=("carbody_acc", "gap")), omega, method="solve")[:, 0]
    return _ride(f_hz, omega, jnp.abs(G[0]) ** 2, jnp.abs(G[1]) ** 2)


def spectra_sampled(loop, f_hz, omega):
    """The same measures for a sampled-data loop (its time-averaged lifted PSD)."""
    S = loop.psd(omega, outputs=("carbody_acc", "gap"))
    return _ride(f_hz, omega, S[0], S[1])


def stability(sys):
    """Poles, the largest real part [1/s] and a stable flag of one continuous closed loop."""
    poles = np.asarray(lti.poles(sys))
    return {
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "max_real_pole": float(np.max(poles.real)),
        "stable": bool(np.all(poles.real < 0)),
    }


def stability_sampled(loop):
    """The largest |z| of a sampled loop's period map, its equivalent rate ln|z|/T [1/s] and a
    stable flag."""
    r = float(np.max(np.abs(np.asarray(loop.poles()))))
    return {"max_abs_z": r, "max_real_pole": float(np.log(r) / PERIOD), "stable": bool(r < 1.0)}


def _infos(t, r, height):
    return {b: {k: float(v) for k, v in lti.step_info(t, r[b] / height, 1.0).items()}
            for b in ("carbody", "truck")}  # fmt: skip


def step_metrics(sys, duration=STEP_DURATION):
    r = ah.guideway_step(sys, duration=duration, dt=STEP_DT)
    info = _infos(r["t"], r, 1.0)
    return {"t": np.asarray(r["t"]), "carbody": np.asarray(r["carbody"]),
            "truck": np.asarray(r["truck"]), "carbody_info": info["carbody"],
            "truck_info": info["truck"]}  # fmt: skip


def _phase_steps(params, loop, n_periods, height):
    """As-built step responses for a step at each sub-step phase of the sampling period (a
    laboratory step is not synchronised with the microcomputer): stacked responses and
    ``lti.step_info`` of car body and truck per phase."""

    def one(phase):
        r = ah.as_built_step(params, loop, height=height, phase=phase, n_periods=n_periods)
        return r, {b: lti.step_info(r["t"], r[b] / height, 1.0) for b in ("carbody", "truck")}

    return jax.vmap(one)(jnp.asarray(PHASES))


def step_metrics_sampled(params, loop, duration=STEP_DURATION, height=1.0):
    """Step metrics of a sampled loop, each the mean over the step's phase (with its range);
    the plotted response is the mid-period phase's."""
    rs, infos = jax.jit(_phase_steps, static_argnums=(2,))(
        params, loop, int(round(duration / PERIOD)), height
    )
    i = int(np.argmin(np.abs(PHASES - 0.5)))
    u = np.asarray(rs["u"])
    lim = float(loop.u_max)
    out = {"t": np.asarray(rs["t"][i]), "carbody": np.asarray(rs["carbody"][i]) / height,
           "truck": np.asarray(rs["truck"][i]) / height, "u": u[i],
           "u_saturated_frac": float(np.mean(np.abs(u) >= 0.999 * lim)) if np.isfinite(lim)
           else 0.0}  # fmt: skip
    for b in ("carbody", "truck"):
        v = {k: np.asarray(x) for k, x in infos[b].items()}
        ok = {k: x[np.isfinite(x)] for k, x in v.items()}  # NaN: did not settle in the record
        out[b + "_info"] = {k: float(x.mean()) if x.size else float("nan") for k, x in ok.items()}
        out[b + "_info_range"] = {k: [float(x.min()), float(x.max())] if x.size else [np.nan] * 2
                                  for k, x in ok.items()}  # fmt: skip
        out[b + "_info_phase_unsettled"] = int(np.sum(~np.isfinite(infos[b]["settling_time_s"])))
    return out


def ideal(params, H, mu):
    K = ah.lqr_gain(params, H, mu)
    return K, ah.closed_loop(params, K)


def as_built(params, H, mu, period=PERIOD, u_max=jnp.inf):
    K = ah.sampled_gain(params, H, mu, period=period, delay=True)
    return K, ah.as_built(params, K, period=period, delay=True, u_max=u_max, substeps=SUBSTEPS)


def mass_ratio_params(alpha, base=None):
    """MLU001 at mass ratio α = m2/m1: m2, k2, c2, the actuator and √(k1/m1) held."""
    base = ah.Params.mlu001() if base is None else base
    m1 = base.m2 / alpha
    return base.replace(m1=m1, k1=base.k1 / base.m1 * m1)


# --------------------------------------------------------------------------- 0. Table 3


def _paper_gains_at(params, H, log10_scale, log10_mu):
    return ah.paper_gains(params, ah.lqr_gain(params, 10.0**log10_scale * H, 10.0**log10_mu))


def fit_table3(n_grid, steps, progress):
    """The H scale and μ that bring our ideal LQR's gains nearest Table 3's in log |gain|."""
    p = ah.Params.mlu001()
    paper = np.asarray(ah.TABLE3_GAINS)
    legible = np.isfinite(paper)
    P = jnp.asarray(np.where(legible, np.abs(paper), 1.0))
    Hs = jnp.asarray(MLU_H)

    def ours(x):
        return jax.vmap(lambda H: _paper_gains_at(p, H, x["log10_scale"], x["log10_mu"]))(Hs).T

    def loss(x):
        r = jnp.log(jnp.abs(ours(x)) / P)
        return jnp.sum(jnp.where(legible, r, 0.0) ** 2) / legible.sum()

    ls = np.linspace(*SCALE_BOUNDS, n_grid)
    lm = np.linspace(np.log10(MU_BOUNDS[0]), np.log10(MU_BOUNDS[1]), n_grid)
    LS, LM = np.meshgrid(ls, lm, indexing="ij")
    grid = np.asarray(jax.jit(lambda a, b: jax.lax.map(
        lambda v: loss({"log10_scale": v[0], "log10_mu": v[1]}), jnp.stack([a, b], -1)))(
        jnp.asarray(LS.ravel()), jnp.asarray(LM.ravel()))).reshape(n_grid, n_grid)  # fmt: skip
    grid = np.where(np.isfinite(grid), grid, np.inf)
    i, j = np.unravel_index(np.argmin(grid), grid.shape)
    res = tune.minimize(
        loss,
        {"log10_scale": float(LS[i, j]), "log10_mu": float(LM[i, j])},
        free={"log10_scale": SCALE_BOUNDS, "log10_mu": (np.log10(MU_BOUNDS[0]),
                                                        np.log10(MU_BOUNDS[1]))},
        steps=steps,
        progress=progress,
    )  # fmt: skip
    x = {k: float(v) for k, v in res.params.items()}
    F = np.asarray(ours(x))
    rms = float(np.sqrt(loss(x)))
    return {
        "H_scale": 10.0 ** x["log10_scale"],
        "mu": 10.0 ** x["log10_mu"],
        "rms_log_error": rms,
        "rms_factor": float(np.exp(rms)),
        "n_legible": int(legible.sum()),
        "signs_agree": bool(np.all(np.sign(F[legible]) == np.sign(paper[legible]))),
        "grows_with_H_ours": [bool(monotonic(np.abs(row), True)) for row in F],
        "grows_with_H_paper": [
            bool(monotonic(np.abs(row[np.isfinite(row)]), True)) for row in paper
        ],  # fmt: skip
        "ratio_ours_to_paper": np.where(legible, F / np.where(legible, paper, 1.0), np.nan),
        "table3_gains_paper": paper,
        "table3_gains_ours": F,
        "grid_best": {"H_scale": float(10 ** LS[i, j]), "mu": float(10 ** LM[i, j])},
        "converged": bool(res.converged),
    }


# --------------------------------------------------------------------------- the study parts


def run_steps(scale, mu):
    lab, mlu = ah.Params.nagai_lab(), ah.Params.mlu001()
    steps, stab, gains, loops, cases = {}, {}, {}, {}, {}
    cases["lab_passive"] = ah.passive(lab)
    cases["mlu_passive"] = ah.passive(mlu)
    K, cases["lab_ideal"] = ideal(lab, LAB_H, LAB_MU)
    gains["lab_ideal"] = K
    K, cases["lab_table3_scale"] = ideal(lab, scale * LAB_H, mu)
    gains["lab_table3_scale"] = K
    gains["lab_as_built"], loops["lab_as_built"] = as_built(lab, LAB_H, LAB_MU, u_max=LAB_U_MAX)
    for H in MLU_H:
        K, cases[f"mlu_ideal_H{H:.1e}"] = ideal(mlu, scale * H, mu)
        gains[f"mlu_ideal_H{H:.1e}"] = K
        gains[f"mlu_as_built_H{H:.1e}"], loops[f"mlu_as_built_H{H:.1e}"] = as_built(
            mlu, scale * H, mu
        )
    for name, sys in cases.items():
        steps[name] = step_metrics(sys, LAB_STEP_DURATION if "lab" in name else STEP_DURATION)
        stab[name] = stability(sys)
    for name, loop in loops.items():
        if name == "lab_as_built":
            steps[name] = step_metrics_sampled(lab, loop, LAB_STEP_DURATION, LAB_STEP_M)
            # the same loop without saturation: what the valve limit costs
            free = ah.as_built(lab, gains[name], period=PERIOD, substeps=SUBSTEPS)
            steps["lab_as_built_unsaturated"] = step_metrics_sampled(lab, free, LAB_STEP_DURATION)
            # ... and with the velocities read exactly: what sampling and delay alone cost
            exact = ah.as_built(lab, gains[name], period=PERIOD, velocity="true", substeps=SUBSTEPS)
            steps["lab_sampled_exact_velocity"] = step_metrics_sampled(
                lab, exact, LAB_STEP_DURATION
            )
        else:
            steps[name] = step_metrics_sampled(mlu, loop)
        stab[name] = stability_sampled(loop)
    return cases, loops, gains, steps, stab


def crossings_hz(f, a, b):
    """Frequencies where log(a/b) changes sign (linear interpolation in log f)."""
    d = np.log(a) - np.log(b)
    i = np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]
    lf = np.log(f)
    return np.exp(lf[i] - d[i] * (lf[i + 1] - lf[i]) / (d[i + 1] - d[i]))


def _cut(f, passive, active, band):
    sel = (f >= band[0]) & (f <= band[1])
    ihf = int(np.searchsorted(f, HIGH_FREQ_HZ))
    return float(passive[sel].max() / active[sel].max()), float(active[ihf] / passive[ihf])


def run_psd(cases, loops, n_freq):
    f, w = frequency_grid(n_freq)
    mlu = ah.Params.mlu001()
    sp = {"mlu_passive": spectra(cases["mlu_passive"], f, w)}
    for H in MLU_H:
        sp[f"mlu_ideal_H{H:.1e}"] = spectra(cases[f"mlu_ideal_H{H:.1e}"], f, w)
        sp[f"mlu_as_built_H{H:.1e}"] = spectra_sampled(loops[f"mlu_as_built_H{H:.1e}"], f, w)
    sp = {k: {q: np.asarray(v) for q, v in d.items()} for k, d in sp.items()}
    f = np.asarray(f)
    f1 = float(ah.natural_frequencies_hz(mlu)[1])
    passive = sp["mlu_passive"]["acc_psd_hz"]
    per_h = {"ideal": {}, "as_built": {}}
    crossings = {"ideal": [], "as_built": []}
    for H in MLU_H:
        for kind in ("ideal", "as_built"):
            act = sp[f"mlu_{kind}_H{H:.1e}"]["acc_psd_hz"]
            cut, hf = _cut(f, passive, act, RESONANCE_BAND_HZ)
            cr = crossings_hz(f, act, passive)
            near_f1 = cr[np.argmin(np.abs(cr - f1))] if cr.size else np.nan
            crossings[kind].append(float(near_f1))
            per_h[kind][f"{H:.1e}"] = {"psd_peak_reduction": cut, "psd_ratio_at_10hz": hf,
                                       "crossing_near_f1_hz": float(near_f1)}  # fmt: skip
    w1 = jnp.asarray([2 * np.pi * f1])
    names = ["mlu_passive"] + [f"mlu_ideal_H{H:.1e}" for H in MLU_H]
    at_f1 = np.array(
        [
            float(np.abs(lti.freqresp(cases[n]["carbody_acc"], w1, method="solve")[0, 0, 0]))
            for n in names
        ]  # fmt: skip
    )
    at_f1_sampled = np.array(
        [
            float(np.sqrt(loops[f"mlu_as_built_H{H:.1e}"].psd(w1, outputs=("carbody_acc",))[0, 0]))
            for H in MLU_H
        ]
    )
    fixed = {
        "predicted_hz": f1,
        "crossings_hz": crossings["ideal"],
        "crossings_hz_as_built": crossings["as_built"],
        "fixed_point_hz": float(np.mean(crossings["ideal"])),
        "fixed_point_hz_as_built": float(np.nanmean(crossings["as_built"])),
        "spread_at_f1_rel": float(at_f1.max() / at_f1.min() - 1.0),
        "spread_at_f1_rel_as_built": float(np.max(np.abs(at_f1_sampled / at_f1[0] - 1.0))),
        "closed_form_acc_per_velocity": float(mlu.k1 / (mlu.m2 * 2 * np.pi * f1)),
        "acc_per_velocity_at_f1": [float(x) for x in at_f1],
    }
    return f, sp, per_h, fixed


def run_lab_psd(cases, loops, n_freq):
    """Fig. 5: the lab car-body acceleration PSD per unit white guideway-velocity PSD."""
    f, w = frequency_grid(n_freq)
    out = {}
    for name in ("lab_passive", "lab_ideal"):
        G = lti.freqresp(cases[name]["carbody_acc"], w, method="solve")[0, 0]
        out[name] = np.asarray(ride.psd_per_hz(jnp.abs(G) ** 2))
    S = loops["lab_as_built"].psd(w, outputs=("carbody_acc",))[0]
    out["lab_as_built"] = np.asarray(ride.psd_per_hz(S))
    f = np.asarray(f)
    res = {}
    for name in ("lab_ideal", "lab_as_built"):
        cut, hf = _cut(f, out["lab_passive"], out[name], LAB_BAND_HZ)
        res[name] = {"psd_peak_reduction": cut, "psd_ratio_at_10hz": hf}
    return f, out, res


def run_h_scan(n_h, n_freq):
    """Ideal LQR: peak PSD reduction, PSD ratio at 10 Hz and Wk a_w against our H (μ = 1)."""
    f, w = frequency_grid(n_freq)
    mlu = ah.Params.mlu001()
    band = (f >= RESONANCE_BAND_HZ[0]) & (f <= RESONANCE_BAND_HZ[1])
    ihf = int(np.searchsorted(np.asarray(f), HIGH_FREQ_HZ))
    ref = spectra(ah.passive(mlu), f, w)["acc_psd_hz"]

    def one(log10_h):
        _, cl = ideal(mlu, 10.0**log10_h, 1.0)
        s = spectra(cl, f, w)
        a = s["acc_psd_hz"]
        return jnp.stack([jnp.max(jnp.where(band, ref, 0)) / jnp.max(jnp.where(band, a, 0)),
                          a[ihf] / ref[ihf], s["wk_rms"]])  # fmt: skip

    lh = np.linspace(*H_SCAN_DECADES, n_h)
    r = np.asarray(jax.jit(lambda x: jax.lax.map(one, x))(jnp.asarray(lh)))
    return {"H": (10.0**lh).tolist(), "psd_peak_reduction": r[:, 0].tolist(),
            "psd_ratio_at_10hz": r[:, 1].tolist(), "wk_rms": r[:, 2].tolist()}  # fmt: skip


def run_mass_ratio(alphas, n_freq, scale, mu):
    f, w = frequency_grid(n_freq)
    n = int(round(STEP_DURATION / STEP_DT))
    H = scale * MASS_RATIO_H

    def one(alpha):
        p = mass_ratio_params(alpha)
        out = {}
        for kind in ("passive", "ideal", "as_built"):
            if kind == "as_built":
                _, loop = as_built(p, H, mu)
                rs, infos = _phase_steps(p, loop, int(round(STEP_DURATION / PERIOD)), 1.0)
                r = jax.tree.map(lambda x: x[len(PHASES) // 2], rs)  # plotted: mid-period
                info = {k: jnp.nanmean(v) for k, v in infos["truck"].items()}  # over the phase
                s = spectra_sampled(loop, f, w)
                margin = jnp.log(jnp.max(jnp.abs(loop.poles()))) / PERIOD
            else:
                sys = ah.passive(p) if kind == "passive" else ideal(p, H, mu)[1]
                r = ah.guideway_step(sys, duration=STEP_DURATION, dt=STEP_DT)
                info = lti.step_info(r["t"], r["truck"], 1.0)
                s = spectra(sys, f, w)
                margin = jnp.max(jnp.real(lti.poles(sys)))
            out[kind] = {
                "gap_step": r["gap"][:: max(1, r["gap"].shape[0] // n)],
                "truck_info": info,
                "gap_tf": s["gap_tf"],
                "wk_rms": s["wk_rms"],
                "wz": s["wz"],
                "gap_rms": s["gap_rms"],
                "max_real_pole": margin,
            }
        return out

    t0 = time.perf_counter()
    # lax.map, not vmap: the designs' Riccati and eigen solves stay unbatched LAPACK calls, which
    # cannot meet in jaxlib 0.10's CPU thread-pool wedge (docs/known-issues.md)
    res = jax.jit(lambda a: jax.lax.map(one, a))(jnp.asarray(alphas))
    res = jax.tree.map(np.asarray, res)
    elapsed = time.perf_counter() - t0
    f = np.asarray(f)
    for kind in ("passive", "ideal", "as_built"):
        res[kind]["gap_tf_peak_hz"] = f[np.argmax(res[kind]["gap_tf"], axis=-1)]
    return f, np.arange(n) * STEP_DT, res, elapsed


def _tune(measures, start, free, n_grid, steps, gap_limit, progress, grid_keys):
    """Minimise Wk a_w s.t. 3σ gap ≤ limit with tune.minimize; a dense grid over two weights."""

    def loss(x):
        return measures(x)[0]

    def gap_constraint(x):
        return 3.0 * measures(x)[1] - gap_limit

    t0 = time.perf_counter()
    res = tune.minimize(loss, start, free=free, constraints=(gap_constraint,), steps=steps,
                        progress=progress)  # fmt: skip
    t_tune = time.perf_counter() - t0
    out = {"result": res, "time_s": t_tune}
    if n_grid:
        a, b = grid_keys
        la = np.linspace(np.log10(free[a][0]), np.log10(free[a][1]), n_grid)
        lb = np.linspace(np.log10(free[b][0]), np.log10(free[b][1]), n_grid)
        LA, LB = np.meshgrid(la, lb, indexing="ij")
        t0 = time.perf_counter()
        grid = jax.jit(
            lambda u, v: jax.lax.map(
                lambda x: jnp.stack(measures({**start, a: 10.0 ** x[0], b: 10.0 ** x[1]})),
                jnp.stack([u, v], axis=-1),
            )
        )(jnp.asarray(LA.ravel()), jnp.asarray(LB.ravel()))
        grid = np.asarray(grid).reshape(n_grid, n_grid, 2)  # fmt: skip
        feasible = 3 * grid[..., 1] <= gap_limit
        masked = np.where(feasible & np.isfinite(grid[..., 0]), grid[..., 0], np.inf)
        i, j = np.unravel_index(np.argmin(masked), masked.shape)
        out["grid"] = {"log10_H": la, "log10_mu": lb, "wk_rms": grid[..., 0],
                       "gap_rms": grid[..., 1], "time_s": time.perf_counter() - t0}  # fmt: skip
        out["grid_best"] = {"H": float(10 ** LA[i, j]), "mu": float(10 ** LB[i, j]),
                            "wk_rms": float(grid[i, j, 0]),
                            "gap_3sigma_mm": float(3e3 * grid[i, j, 1])}  # fmt: skip
    return out


def tuning(
    n_grid, steps, gap_limit, progress, scale, mu, *, steps_built, n_freq_built, substeps_built
):
    mlu = ah.Params.mlu001()
    f, w = frequency_grid(600)

    def measures_ideal(x):  # the LQR weights {"H", "mu"} of active_heave.performance_weights
        s = spectra(ideal(mlu, x["H"], x["mu"])[1], f, w)
        return s["wk_rms"], s["gap_rms"]

    fb, wb = frequency_grid(n_freq_built)

    def measures_built(x):  # and the sampling period
        K = ah.sampled_gain(mlu, x["H"], x["mu"], period=x["period"], delay=True)
        loop = ah.as_built(mlu, K, period=x["period"], substeps=substeps_built)
        s = spectra_sampled(loop, fb, wb)
        return s["wk_rms"], s["gap_rms"]

    start = {"H": scale * 1e14, "mu": mu}
    tid = _tune(measures_ideal, start, {"H": H_BOUNDS, "mu": MU_BOUNDS}, n_grid, steps,
                gap_limit, progress, ("H", "mu"))  # fmt: skip
    tb = _tune(measures_built, {**start, "period": PERIOD},
               {"H": H_BOUNDS, "mu": MU_BOUNDS, "period": PERIOD_BOUNDS}, 0, steps_built,
               gap_limit, progress, None)  # fmt: skip
    out = {"ideal": tid, "as_built": tb}
    for kind, t in out.items():
        x = {k: float(v) for k, v in t["result"].params.items()}
        if kind == "ideal":
            _, cl = ideal(mlu, x["H"], x["mu"])
            s, st, stab = spectra(cl, f, w), step_metrics(cl), stability(cl)
        else:
            _, loop = as_built(mlu, x["H"], x["mu"], period=x["period"])
            s, st = spectra_sampled(loop, f, w), step_metrics_sampled(mlu, loop)
            stab = stability_sampled(loop)
        res = t["result"]
        t["tuned"] = {
            **x,
            "wk_rms": float(s["wk_rms"]),
            "wz": float(s["wz"]),
            "gap_3sigma_mm": 3e3 * float(s["gap_rms"]),
            "gap_limit_mm": 1e3 * gap_limit,
            "carbody_overshoot_pct": st["carbody_info"]["overshoot_pct"],
            "carbody_undershoot_pct": st["carbody_info"]["undershoot_pct"],
            "converged": bool(res.converged),
            "reason": res.reason,
            "n_loss_evals": int(res.n_loss_evals),
            **{k: v for k, v in stab.items() if k != "poles"},
        }
    return out


# --------------------------------------------------------------------------- summary and plots


def monotone(x, increasing=True):
    d = np.diff(np.asarray(x))
    return bool(np.all(d > 0) if increasing else np.all(d < 0))


def saturation(scan):
    """Peak PSD reduction against H: rises monotonically to its maximum, then flat (cheap-control
    limit: the slow closed-loop poles stop moving); and where the high-frequency rise starts."""
    r = np.asarray(scan["psd_peak_reduction"])
    q = np.asarray(scan["psd_ratio_at_10hz"])
    i = int(np.argmax(r))
    above = np.nonzero(q > 1.0)[0]
    return {
        "peak_reduction_rises_to_H": scan["H"][i],
        "peak_reduction_grows_with_H_to_max": monotone(r[: i + 1]),
        "peak_reduction_drop_after_max_rel": float(1.0 - r[i:].min() / r[i]),
        "H_at_99pct_of_max_reduction": scan["H"][int(np.nonzero(r >= 0.99 * r[i])[0][0])],
        "hf_rise_from_H": scan["H"][int(above[0])] if above.size else float("nan"),
    }


def _lab_summary(steps, kind):
    p, a = steps["lab_passive"], steps[f"lab_{kind}"]
    return {
        "overshoot_pct": a["carbody_info"]["overshoot_pct"],
        "settling_reduction_pct": 100.0 * (1.0 - a["carbody_info"]["settling_time_s"]
                                           / p["carbody_info"]["settling_time_s"]),
        "carbody": a["carbody_info"],
        "truck": a["truck_info"],
        **({"carbody_range": a["carbody_info_range"], "truck_range": a["truck_info_range"],
            "unsettled_phases": a["carbody_info_phase_unsettled"]}
           if "carbody_info_range" in a else {}),
    }  # fmt: skip


def _mass_ratio_summary(alphas, mr, kind):
    m = mr[kind]
    i_min = int(np.argmin(m["truck_info"]["overshoot_pct"]))
    settle = m["truck_info"]["settling_time_s"]
    return {
        "gap_step_peak_pct": m["truck_info"]["overshoot_pct"].tolist(),
        "gap_settling_s": settle.tolist(),
        "gap_rise_time_s": m["truck_info"]["rise_time_s"].tolist(),
        "alpha_min_gap_peak": float(alphas[i_min]),
        "alpha_min_gap_settling": float(alphas[int(np.nanargmin(settle))]),
        "wk_rms": m["wk_rms"].tolist(),
        "wz": m["wz"].tolist(),
        "wk_rms_falls_with_alpha": monotone(m["wk_rms"], increasing=False),
        "rise_time_grows_with_alpha": monotone(m["truck_info"]["rise_time_s"]),
        "gap_tf_peak_hz": m["gap_tf_peak_hz"].tolist(),
    }


def summarise(fit, steps, stab, gains, per_h, fixed, sp, lab_psd, alphas, mr, tun, scan):
    mlu_names = {k: [f"mlu_{k}_H{H:.1e}" for H in MLU_H] for k in ("ideal", "as_built")}
    designs = {}
    for name in ["mlu_passive"] + mlu_names["ideal"] + mlu_names["as_built"]:
        designs[name] = {
            "wk_rms": float(sp[name]["wk_rms"]),
            "wz": float(sp[name]["wz"]),
            "gap_3sigma_mm": float(3e3 * sp[name]["gap_rms"]),
            "comfort": ride.iso2631.comfort_label(float(sp[name]["wk_rms"])),
            "sperling": ride.sperling.rating_label(float(sp[name]["wz"])),
        }
    unstable = [n for n, s in stab.items() if not s["stable"]]
    for k in ("passive", "ideal", "as_built"):
        unstable += [f"mass_ratio_{a:.3g}_{k}" for a, m
                     in zip(alphas, mr[k]["max_real_pole"], strict=True) if m >= 0]  # fmt: skip
    unstable += [f"tuned_{k}" for k in ("ideal", "as_built") if not tun[k]["tuned"]["stable"]]
    mass = {k: _mass_ratio_summary(alphas, mr, k) for k in ("ideal", "as_built")}
    lab = {k: _lab_summary(steps, k) for k in ("ideal", "as_built", "table3_scale")}
    lab["passive"] = {"carbody": steps["lab_passive"]["carbody_info"],
                      "truck": steps["lab_passive"]["truck_info"]}  # fmt: skip
    unsat = steps["lab_as_built_unsaturated"]["carbody_info"]
    lab["as_built_unsaturated"] = {"carbody": unsat}
    lab["sampled_exact_velocity"] = {
        "carbody": steps["lab_sampled_exact_velocity"]["carbody_info"],
        "truck": steps["lab_sampled_exact_velocity"]["truck_info"],
    }
    lab["as_built"]["u_saturated_frac"] = steps["lab_as_built"]["u_saturated_frac"]
    return {
        "H_scale": fit["H_scale"],
        "mu_table3": fit["mu"],
        "table3_fit": {
            k: v for k, v in fit.items() if k not in ("table3_gains_paper", "table3_gains_ours")
        },  # fmt: skip
        "table3_gains_paper": fit["table3_gains_paper"],
        "table3_gains_ours": fit["table3_gains_ours"],
        "table3_states": list(ah.PAPER_GAIN_STATES),
        "overshoot_passive": steps["lab_passive"]["carbody_info"]["overshoot_pct"],
        "overshoot_active": lab["ideal"]["overshoot_pct"],
        "overshoot_as_built": lab["as_built"]["overshoot_pct"],
        "settling_reduction": lab["ideal"]["settling_reduction_pct"] / 100.0,
        "settling_reduction_pct_as_built": lab["as_built"]["settling_reduction_pct"],
        "lab": {
            "H": LAB_H,
            "mu": LAB_MU,
            "step_m": LAB_STEP_M,
            "u_max_pa": LAB_U_MAX,
            "period_s": PERIOD,
            "washout_s": float(ah.default_washout(ah.Params.nagai_lab())),
            "K_ideal": np.asarray(gains["lab_ideal"]).ravel().tolist(),
            "K_as_built": np.asarray(gains["lab_as_built"]).ravel().tolist(),
            **lab,
        },  # fmt: skip
        "lab_psd": lab_psd,
        "mlu001_steps": {
            name: {"carbody": steps[name]["carbody_info"], "truck": steps[name]["truck_info"]}
            for name in ["mlu_passive"] + mlu_names["ideal"] + mlu_names["as_built"]
        },
        "mlu001_gains": {
            n: np.asarray(gains[n]).ravel().tolist()
            for n in mlu_names["ideal"] + mlu_names["as_built"]
        },  # fmt: skip
        "psd_peak_reduction": {h: v["psd_peak_reduction"] for h, v in per_h["ideal"].items()},
        "psd_ratio_at_10hz": {h: v["psd_ratio_at_10hz"] for h, v in per_h["ideal"].items()},
        "psd_reduction_by_H_as_built": {
            h: v["psd_peak_reduction"] for h, v in per_h["as_built"].items()
        },  # fmt: skip
        "psd_ratio_at_10hz_as_built": {
            h: v["psd_ratio_at_10hz"] for h, v in per_h["as_built"].items()
        },  # fmt: skip
        "psd_h_scan": {**scan, "mu": 1.0, **saturation(scan)},
        "fixed_point_hz": fixed["fixed_point_hz"],
        "fixed_point": fixed,
        "designs_300kmh": designs,
        "mass_ratio_trend": {
            "H_paper": MASS_RATIO_H,
            "H": fit["H_scale"] * MASS_RATIO_H,
            "alpha": [float(a) for a in alphas],
            **mass["ideal"],
        },  # fmt: skip
        "mass_ratio_trend_as_built": mass["as_built"],
        "gap_settling_by_alpha_as_built": dict(
            zip((f"{a:.3g}" for a in alphas), mass["as_built"]["gap_settling_s"], strict=True)
        ),
        "wk_rms_passive_by_alpha": mr["passive"]["wk_rms"].tolist(),
        "tuned_design": tun["ideal"]["tuned"],
        "tuned_design_as_built": tun["as_built"]["tuned"],
        "tuning_grid_best": tun["ideal"]["grid_best"],
        "tuning_time_s": tun["ideal"]["time_s"],
        "tuning_time_s_as_built": tun["as_built"]["time_s"],
        "tuning_grid_time_s": tun["ideal"]["grid"]["time_s"],
        "mass_ratio_batch_time_s": mr["time_s"],
        "stability": {n: {k: v for k, v in s.items() if k != "poles"} for n, s in stab.items()},
        "unstable_designs": unstable,
    }


def plot(out, fit, steps, f, sp, fixed, f_lab, lab_psd, alphas, f_mr, t_mr, mr, tun, gap_limit):
    plt = plotting.use_agg()
    paths = []
    # 0. Table 3
    fig, axes = plt.subplots(1, 5, figsize=(16, 3.6))
    for i, (ax, name) in enumerate(zip(axes, ah.PAPER_GAIN_STATES, strict=True)):
        ax.loglog(MLU_H, np.abs(fit["table3_gains_paper"][i]), "ks", mfc="none", label="Table 3")
        ax.loglog(MLU_H, np.abs(fit["table3_gains_ours"][i]), "o-", label="ours (fitted scale)")
        ax.set_title(f"|f{i + 1}| on {name}", fontsize=9)
        ax.set_xlabel("paper's H")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|gain| [Pa per state unit]")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Table 3 (MLU001): H_ours = {fit['H_scale']:.3g}·H, μ = {fit['mu']:.3g}; "
                 f"RMS factor {fit['rms_factor']:.3g} over {fit['n_legible']} gains")  # fmt: skip
    paths.append(plotting.save(fig, out / "nagai_table3.png"))
    # 1. step responses
    fig, axes = plt.subplots(2, 3, figsize=(15, 7))
    lab = [("lab_passive", "passive", "--"), ("lab_ideal", "ideal LQR", "-"),
           ("lab_as_built", "as built (50 Hz, delay, integrated v, ±P0)", "-"),
           ("lab_as_built_unsaturated", "as built, no valve limit", ":")]  # fmt: skip
    for row, body in ((0, "carbody"), (1, "truck")):
        ax = axes[row, 0]
        for name, label, ls in lab:
            ax.plot(steps[name]["t"], steps[name][body], ls, label=label)
        ax.set_title(
            f"lab model (Table 1), {LAB_STEP_M * 1e3:g} mm step: "
            f"{'car body x2' if body == 'carbody' else 'truck x1'}",
            fontsize=9,
        )
        for col, kind in ((1, "ideal"), (2, "as_built")):
            ax = axes[row, col]
            ax.plot(steps["mlu_passive"]["t"], steps["mlu_passive"][body], "--", label="passive")
            for H in MLU_H:
                name = f"mlu_{kind}_H{H:.1e}"
                ax.plot(steps[name]["t"], steps[name][body], label=f"H={H:.1e}")
            ax.set_title(
                f"MLU001 {kind.replace('_', ' ')}: {'car body' if body == 'carbody' else 'truck'}",
                fontsize=9,
            )
    for ax in axes.ravel():
        ax.axhline(1.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("per unit guideway step [-]")
        ax.legend(fontsize=7)
    paths.append(plotting.save(fig, out / "nagai_step_responses.png"))
    # 2a. Fig. 5
    fig, ax = plt.subplots(figsize=(7, 4.8))
    labels = {"lab_as_built": "as built (50 Hz, delay, integrated v; linear: no valve limit)"}
    for name, label, ls in lab[:3]:
        ax.loglog(f_lab, lab_psd[name], ls, label=labels.get(name, label))
    ax.set_xlim(0.3, 30)
    ax.set_ylim(1e-3, None)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("car-body acceleration PSD per unit ẋ0 PSD\n[(m/s²)²/Hz per (m/s)²/(rad/s)]")
    ax.set_title("lab model under the rig's random excitation (Fig. 5)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_lab_psd.png"))
    # 2b. Fig. 7
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, kind in zip(axes[:2], ("ideal", "as_built"), strict=True):
        ax.loglog(f, sp["mlu_passive"]["acc_psd_hz"], "k--", label="passive")
        for H in MLU_H:
            ax.loglog(f, sp[f"mlu_{kind}_H{H:.1e}"]["acc_psd_hz"], label=f"H={H:.1e}")
        k = np.abs(f - fixed["predicted_hz"]).argmin()
        ax.plot(fixed["predicted_hz"], sp["mlu_passive"]["acc_psd_hz"][k], "ko", mfc="none",
                ms=10, label=f"√(k1/m1)/2π = {fixed['predicted_hz']:.2f} Hz")  # fmt: skip
        ax.set_title(f"MLU001 300 km/h, {kind.replace('_', ' ')} (Fig. 7)")
        ax.set_ylabel("car-body acceleration PSD [(m/s²)²/Hz]")
        ax.set_ylim(1e-7, None)
    for H in MLU_H:
        axes[2].loglog(f, sp[f"mlu_as_built_H{H:.1e}"]["gap_tf"], label=f"as built H={H:.1e}")
    axes[2].loglog(f, sp["mlu_passive"]["gap_tf"], "k--", label="passive")
    axes[2].set_ylabel("|Δx1 / x0| [-]")
    axes[2].set_title("MLU001 gap frequency response")
    for ax in axes:
        ax.set_xlabel("frequency [Hz]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    paths.append(plotting.save(fig, out / "nagai_psd.png"))
    # 3. mass ratio
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    pick = np.unique(np.linspace(0, len(alphas) - 1, 5).round().astype(int))
    cmap = plt.get_cmap("viridis")
    for i in pick:
        c = cmap(i / max(len(alphas) - 1, 1))
        t = np.linspace(0, STEP_DURATION, mr["as_built"]["gap_step"].shape[1], endpoint=False)
        axes[0, 0].plot(t, mr["as_built"]["gap_step"][i], color=c, label=f"α={alphas[i]:.2f}")
        axes[0, 1].loglog(f_mr, mr["as_built"]["gap_tf"][i], color=c, label=f"α={alphas[i]:.2f}")
    axes[0, 0].set_xlim(0, 3)
    axes[0, 0].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("gap variation Δx1 per unit step [-]")
    axes[0, 0].set_title(f"as built, paper's H = {MASS_RATIO_H:.0e} (Fig. 8)")
    axes[0, 1].set_xlabel("frequency [Hz]")
    axes[0, 1].set_ylabel("|Δx1 / x0| [-]")
    axes[0, 1].set_title("gap frequency response, as built (Fig. 9)")
    ax = axes[1, 0]
    for kind, ls in (("ideal", "--"), ("as_built", "-")):
        ax.plot(alphas, mr[kind]["truck_info"]["overshoot_pct"], "o" + ls, color="C0",
                label=f"gap peak %, {kind}")  # fmt: skip
    ax.set_xlabel("mass ratio α = m2/m1")
    ax.set_ylabel("gap step peak [%]")
    ax2 = ax.twinx()
    for kind, ls in (("ideal", "--"), ("as_built", "-")):
        ax2.plot(alphas, mr[kind]["truck_info"]["settling_time_s"], "s" + ls, color="C1",
                 label=f"2 % settling, {kind}")  # fmt: skip
    ax2.set_ylabel("settling time [s]")
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper right", fontsize=8)
    ax = axes[1, 1]
    for kind, ls in (("passive", ":"), ("ideal", "--"), ("as_built", "-")):
        ax.plot(alphas, mr[kind]["wk_rms"], "o" + ls, label=f"Wk a_w, {kind}")
    ax.set_xlabel("mass ratio α = m2/m1")
    ax.set_ylabel("Wk RMS acceleration [m/s²] (Fig. 10)")
    ax.legend(fontsize=8)
    for a in axes.ravel():
        a.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_mass_ratio.png"))
    # 4. tuning landscape (ideal) and both loss histories
    t = tun["ideal"]
    g = t["grid"]
    res = t["result"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    cs = a1.contourf(g["log10_H"], g["log10_mu"], np.log10(g["wk_rms"]).T, 30, cmap="viridis")
    fig.colorbar(cs, ax=a1, label="log10 Wk a_w [m/s²]")
    a1.contour(g["log10_H"], g["log10_mu"], 3 * g["gap_rms"].T, [gap_limit], colors="w")
    a1.plot(np.log10(res.param_history["H"]), np.log10(res.param_history["mu"]), "r.-",
            label="optimiser path (ideal)")  # fmt: skip
    a1.plot(np.log10(fit["H_scale"] * np.asarray(MLU_H)), np.log10([fit["mu"]] * len(MLU_H)), "ks",
            mfc="none", label="paper's H, Table-3 scale")  # fmt: skip
    tb = tun["as_built"]["tuned"]
    a1.plot(np.log10(t["tuned"]["H"]), np.log10(t["tuned"]["mu"]), "r*", ms=14, label="tuned ideal")
    a1.plot(np.log10(tb["H"]), np.log10(tb["mu"]), "m*", ms=14,
            label=f"tuned as built (T = {tb['period'] * 1e3:.1f} ms)")  # fmt: skip
    gb = t["grid_best"]
    a1.plot(np.log10(gb["H"]), np.log10(gb["mu"]), "wx", ms=10, mew=2, label="grid best (ideal)")
    a1.set_xlabel("log10 H [Pa²/J]")
    a1.set_ylabel("log10 μ [-]")
    a1.set_title(f"ideal Wk a_w at 300 km/h; white: 3σ gap = {gap_limit * 1e3:.0f} mm")
    a1.legend(fontsize=7, loc="upper right")
    a2.semilogy(res.loss_history, "o-", label="ideal (H, μ)")
    a2.semilogy(tun["as_built"]["result"].loss_history, "s-", label="as built (H, μ, T)")
    a2.set_xlabel("iteration")
    a2.set_ylabel("Wk a_w [m/s²]")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_tuning.png"))
    return paths


def _gap_limit_mm(text):
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError("--gap-limit-mm must be > 0")
    return value


def add_arguments(ap):
    ap.add_argument("--gap-limit-mm", type=_gap_limit_mm, default=20.0,
                    help="3σ gap-variation limit of the tuning [mm] (default 20)")  # fmt: skip
    ap.add_argument("--no-progress", action="store_true", help="no tuning progress bar")


def _print(s, args, stab, alphas, paths):
    fit = s["table3_fit"]
    print("Nagai et al. 1990: active secondary suspension, ideal LQR against the rig as built")
    print(f"  Table 3 fit: H_ours = {s['H_scale']:.4g}·H_paper, μ = {s['mu_table3']:.3g}; "
          f"RMS factor {fit['rms_factor']:.3f} over {fit['n_legible']} gains; signs agree "
          f"{fit['signs_agree']}")  # fmt: skip
    lab = s["lab"]
    print(
        f"  lab model, {LAB_STEP_M * 1e3:g} mm guideway step, H = {LAB_H:.1e} "
        "(paper: 85 % -> < 25 %, settling -25 %, truck overshoot almost the same):"
    )
    print("    controller        car OS [%]  settling [s] (cut)  rise [s]  truck OS [%]")
    for kind in ("passive", "ideal", "as_built", "table3_scale"):
        c, t = lab[kind]["carbody"], lab[kind]["truck"]
        cut = "" if kind == "passive" else f"({lab[kind]['settling_reduction_pct']:4.0f} %)"
        print(f"    {kind:<16} {c['overshoot_pct']:8.1f}    {c['settling_time_s']:6.2f} {cut:>9}"
              f"   {c['rise_time_s']:6.3f}   {t['overshoot_pct']:8.1f}")  # fmt: skip
    print(
        f"    as built without the ±P0 valve limit: car OS "
        f"{lab['as_built_unsaturated']['carbody']['overshoot_pct']:.1f} %; 50 Hz + delay with "
        f"exact velocities, no limit: "
        f"{lab['sampled_exact_velocity']['carbody']['overshoot_pct']:.1f} %; the command "
        f"saturates in {100 * lab['as_built']['u_saturated_frac']:.0f} % of the samples"
    )
    lp = s["lab_psd"]
    print(f"  lab PSD (Fig. 5): peak cut ideal {lp['lab_ideal']['psd_peak_reduction']:.2f}×, "
          f"as built {lp['lab_as_built']['psd_peak_reduction']:.2f}×; at 10 Hz "
          f"{lp['lab_ideal']['psd_ratio_at_10hz']:.2f}× / "
          f"{lp['lab_as_built']['psd_ratio_at_10hz']:.2f}× passive")  # fmt: skip
    print("  MLU001 at 300 km/h (A = 1.5e-6 m), the paper's H through the Table 3 scale:")
    print("    design                 car OS/US [%]   peak PSD cut   PSD×@10Hz  Wk a_w   3σ gap"
          "  stable")  # fmt: skip
    for name in s["mlu001_steps"]:
        st = s["mlu001_steps"][name]["carbody"]
        d = s["designs_300kmh"][name]
        if name == "mlu_passive":
            cut, hf = "-", "-"
        else:
            h = name.split("_H")[1]
            src = "psd_peak_reduction" if "ideal" in name else "psd_reduction_by_H_as_built"
            q = "psd_ratio_at_10hz" if "ideal" in name else "psd_ratio_at_10hz_as_built"
            cut, hf = f"{s[src][h]:.3f}×", f"{s[q][h]:.1f}"
        flag = "yes" if stab[name]["stable"] else "UNSTABLE"
        print(
            f"    {name:<22} {st['overshoot_pct']:6.1f}/{st['undershoot_pct']:5.1f}   "
            f"{cut:>10}   {hf:>8}   {d['wk_rms']:6.3f}  {d['gap_3sigma_mm']:6.1f}  {flag}"
        )
    fp = s["fixed_point"]
    print(f"    fixed point: ideal curves cross passive at {fp['fixed_point_hz']:.3f} Hz "
          f"(√(k1/m1)/2π = {fp['predicted_hz']:.3f} Hz, spread {fp['spread_at_f1_rel']:.1e}); "
          f"as built at {fp['fixed_point_hz_as_built']:.3f} Hz (spread "
          f"{fp['spread_at_f1_rel_as_built']:.1e})")  # fmt: skip
    print(
        f"  mass ratio 0.5..5 ({len(alphas)} designs, one compiled call, "
        f"{s['mass_ratio_batch_time_s']:.1f} s), paper's H = {MASS_RATIO_H:.0e}:"
    )
    print("    α     gap peak [%] ideal/built   settling [s] ideal/built   Wk ideal/built")
    mi, mb = s["mass_ratio_trend"], s["mass_ratio_trend_as_built"]
    for i, a in enumerate(alphas):
        peak = f"{mi['gap_step_peak_pct'][i]:6.1f} / {mb['gap_step_peak_pct'][i]:6.1f}"
        print(f"    {a:4.2f}   {peak}"
              f"            {mi['gap_settling_s'][i]:5.2f} / {mb['gap_settling_s'][i]:5.2f}"
              f"           {mi['wk_rms'][i]:.3f} / {mb['wk_rms'][i]:.3f}")  # fmt: skip
    for kind, key in (("ideal", "tuned_design"), ("as built", "tuned_design_as_built")):
        tu = s[key]
        per = f", T = {tu['period'] * 1e3:.2f} ms" if "period" in tu else ""
        print(f"  tuned {kind} for min Wk s.t. 3σ gap ≤ {args.gap_limit_mm:g} mm "
              f"({tu['n_loss_evals']} evaluations): H = {tu['H']:.3e}, μ = {tu['mu']:.3g}{per}: "
              f"a_w = {tu['wk_rms']:.3f} m/s², 3σ gap = {tu['gap_3sigma_mm']:.1f} mm, "
              f"{'stable' if tu['stable'] else 'UNSTABLE'}; {tu['reason']}")  # fmt: skip
    if s["unstable_designs"]:
        print(f"  UNSTABLE designs: {', '.join(s['unstable_designs'])}")
    else:
        print("  every loop is stable (continuous: Re < 0; sampled: |z| < 1)")
    print(f"  wrote {', '.join(str(p) for p in paths)} and {args.out / 'summary.json'}")


def run(args) -> dict:
    """The study (``--smoke``: coarse grids, short tunings): its summary."""
    n_freq = 300 if args.smoke else 1500
    alphas = np.linspace(0.5, 5.0, 7 if args.smoke else 19)
    n_grid, steps = (8, 15) if args.smoke else (40, 60)
    gap_limit = args.gap_limit_mm * 1e-3
    progress = not args.no_progress

    t0 = time.perf_counter()
    fit = fit_table3(13 if args.smoke else 31, 30 if args.smoke else 80, progress)
    scale, mu = fit["H_scale"], fit["mu"]
    cases, loops, gains, steps_r, stab = run_steps(scale, mu)
    f, sp, per_h, fixed = run_psd(cases, loops, n_freq)
    f_lab, lab_psd_curves, lab_psd = run_lab_psd(cases, loops, n_freq)
    f_mr, t_mr, mr, t_batch = run_mass_ratio(alphas, n_freq, scale, mu)
    mr["time_s"] = t_batch
    scan = run_h_scan(7 if args.smoke else 25, n_freq)
    # the as-built tuning differentiates the discrete Riccati solve and the lifted spectrum: a
    # coarser grid (checked against the report's 1 500-point, 20-sub-step spectra below)
    tun = tuning(n_grid, steps, gap_limit, progress, scale, mu, steps_built=6 if args.smoke else 25,
                 n_freq_built=200 if args.smoke else 400, substeps_built=10)  # fmt: skip
    s = summarise(fit, steps_r, stab, gains, per_h, fixed, sp, lab_psd, alphas, mr, tun, scan)
    s["total_time_s"] = time.perf_counter() - t0
    s["smoke"] = bool(args.smoke)
    paths = plot(args.out, fit, steps_r, f, sp, fixed, f_lab, lab_psd_curves, alphas, f_mr, t_mr,
                 mr, tun, gap_limit)  # fmt: skip
    _print(s, args, stab, alphas, paths)
    return s


def headline(s: dict) -> list[study.Row]:
    """The report's rows for Nagai, Moran & Tanaka 1990 from the summary: every reproduced row
    judges the controller as built; the ideal LQR's value is in the row's note."""
    fit = s["table3_fit"]
    lab = s["lab"]
    st = s["mlu001_steps"]
    built = [k for k in st if k.startswith("mlu_as_built")]  # Table 3's H, ascending
    ideal_ = [k for k in st if k.startswith("mlu_ideal")]
    under = [st[k]["carbody"]["undershoot_pct"] for k in built]
    over = [st[k]["carbody"]["overshoot_pct"] for k in built]
    under_i = [st[k]["carbody"]["undershoot_pct"] for k in ideal_]
    red = list(s["psd_reduction_by_H_as_built"].values())
    red_i = list(s["psd_peak_reduction"].values())
    hf = list(s["psd_ratio_at_10hz_as_built"].values())
    fp = s["fixed_point"]
    truck = (lab["passive"]["truck"]["overshoot_pct"], lab["as_built"]["truck"]["overshoot_pct"])
    truck_i = lab["ideal"]["truck"]["overshoot_pct"]
    m, mi = s["mass_ratio_trend_as_built"], s["mass_ratio_trend"]
    lp = s["lab_psd"]
    arrow = " → ".join
    return [
        Row(
            "Table 3's 19 legible gains: H scale and μ of our eq. 6 reading",
            "f1…f5 at H = 0.5e14…10e14",
            f"H_ours = {s['H_scale']:.3g}·H, μ = {s['mu_table3']:.3g}: RMS factor "
            f"{fit['rms_factor']:.3g}, signs agree {fit['signs_agree']}",
            fit["rms_factor"] <= 1.5 and fit["signs_agree"],
            "RMS of |ours/paper| within ×1.5, every sign equal",
            CALIBRATED,
            "the two weights are fitted to these very gains; every MLU001 row below uses them",
        ),
        holds(
            "Table 3: every gain's magnitude grows with H",
            "yes (each row)",
            f"{sum(fit['grows_with_H_ours'])} of 5 rows grow",
            all(fit["grows_with_H_ours"]),
            "all five rows monotonic",
            note="the trend, not the level, is what the fitted scale leaves free",
        ),
        near(
            "lab model car-body overshoot, passive",
            "85 %",
            85.0,
            5.0,
            s["overshoot_passive"],
            "%",
            note="Table 1 values",
        ),  # fmt: skip
        within(
            "lab model car-body overshoot, active (as built)",
            "< 25 %",
            s["overshoot_as_built"],
            0.0,
            25.0,
            "%",
            note=f"ideal LQR {s['overshoot_active']:.3g} %; 50 Hz + delay with exact velocities "
            f"{lab['sampled_exact_velocity']['carbody']['overshoot_pct']:.3g} %; + integrated "
            f"velocities {lab['as_built_unsaturated']['carbody']['overshoot_pct']:.3g} %; + the "
            "±P0 valve limit: the row's value",
        ),
        near(
            "settling-time reduction (as built)",
            "25 %",
            25.0,
            10.0,
            s["settling_reduction_pct_as_built"],
            "%",
            note=f"ideal LQR {100 * s['settling_reduction']:.3g} %; mean over the step's phase"
            + (
                ", settling {:.2g}–{:.2g} s over it".format(
                    *lab["as_built"]["carbody_range"]["settling_time_s"]
                )
                if "carbody_range" in lab["as_built"]
                else ""
            ),
        ),
        holds(
            "truck overshoot almost the same active as passive (as built)",
            "almost the same",
            f"{truck[0]:.3g} → {truck[1]:.3g} %",
            abs(truck[1] - truck[0]) <= 5.0,
            "within ± 5 % points",
            note=f"ideal LQR {truck_i:.3g} %",
        ),
        holds(
            "lab PSD peak reduced significantly (Fig. 5, as built)",
            "significantly",
            f"{lp['lab_as_built']['psd_peak_reduction']:.3g}× cut",
            lp["lab_as_built"]["psd_peak_reduction"] >= 2.0,
            "peak PSD at least halved",
            note=f"ideal LQR {lp['lab_ideal']['psd_peak_reduction']:.3g}×",
        ),
        holds(
            "lab PSD similar to passive at high frequency (Fig. 5, as built)",
            "similar",
            f"{lp['lab_as_built']['psd_ratio_at_10hz']:.3g}× passive at 10 Hz",
            0.5 <= lp["lab_as_built"]["psd_ratio_at_10hz"] <= 2.0,
            "within a factor 2",
            note=f"ideal LQR {lp['lab_ideal']['psd_ratio_at_10hz']:.3g}×",
        ),
        holds(
            "MLU001 PSD cut around the resonances (0.5–3 Hz, as built)",
            "lower",
            f"{min(red):.3g}–{max(red):.3g}× cut",
            min(red) > 1.0,
            "cut > 1 at every H",
        ),
        holds(
            "… and more with larger H (Table 3's H, as built)",
            "increases with H",
            arrow(f"{x:.4g}" for x in red) + "×",
            monotonic(red, increasing=True),
            "the cut grows with H",
            note="ideal LQR " + arrow(f"{x:.4g}" for x in red_i) + "×",
        ),
        holds(
            "PSD raised at high frequency (as built)",
            "raised",
            f"{min(hf):.3g}× passive at 10 Hz",
            min(hf) > 1.0,
            "ratio > 1",
        ),
        check(
            "fixed point of all PSD curves at √(k1/m1)/2π (ideal)",
            f"{s['fixed_point_hz']:.4g} Hz against {fp['predicted_hz']:.4g} Hz "
            f"(spread {fp['spread_at_f1_rel']:.1e})",
            abs(s["fixed_point_hz"] / fp["predicted_hz"] - 1) <= 0.01,
            "within 1 %",
            paper="a common point (no frequency given)",
            note=f"as built {fp['fixed_point_hz_as_built']:.4g} Hz, spread at f1 "
            f"{fp['spread_at_f1_rel_as_built']:.1e} (sampling aliases break the identity)",
        ),
        holds(
            "MLU001 car body: undershoot grows, overshoot falls with H (as built)",
            "yes",
            f"undershoot {arrow(f'{x:.3g}' for x in under)} %, overshoot "
            f"{arrow(f'{x:.3g}' for x in over)} %",
            min(under) > 5.0 and monotonic(under, True) and monotonic(over, False),
            "undershoot > 5 %, rising; overshoot falling",
            note="ideal LQR undershoot " + arrow(f"{x:.3g}" for x in under_i) + " %",
        ),
        near(
            "mass ratio with the smallest gap-step peak (as built)",
            "about 2.5",
            2.5,
            0.5,
            m["alpha_min_gap_peak"],
            note=f"ideal LQR {mi['alpha_min_gap_peak']:.3g}; α grid {mi['alpha'][0]:g}–"
            f"{mi['alpha'][-1]:g} ({len(mi['alpha'])} values)",
        ),
        near(
            "gap settling falls with mass ratio up to about 2.5 (as built)",
            "about 2.5",
            2.5,
            0.5,
            m["alpha_min_gap_settling"],
            note="settling " + arrow(f"{x:.2f}" for x in m["gap_settling_s"]) + " s; ideal LQR "
            f"minimum at α = {mi['alpha_min_gap_settling']:.3g}",
        ),
        holds(
            "gap-response peak moves to lower frequency with α (Fig. 9, as built)",
            "to the left",
            arrow(f"{x:.3g}" for x in m["gap_tf_peak_hz"]) + " Hz",
            all(
                b <= a
                for a, b in zip(m["gap_tf_peak_hz"][:-1], m["gap_tf_peak_hz"][1:], strict=True)
            )
            and m["gap_tf_peak_hz"][-1] < m["gap_tf_peak_hz"][0],
            "never rises, lower at α = 5 than at 0.5 (on the frequency grid)",
            note="ideal LQR " + arrow(f"{x:.3g}" for x in mi["gap_tf_peak_hz"]) + " Hz",
        ),
        holds(
            "higher mass ratio improves ride comfort (as built)",
            "markedly",
            f"Wk {m['wk_rms'][0]:.3g} → {m['wk_rms'][-1]:.3g} m/s²",
            m["wk_rms_falls_with_alpha"] and m["wk_rms"][-1] <= 0.5 * m["wk_rms"][0],
            "Wk falls with α, at least halved",
        ),
        Row(
            "tuned under a 3σ gap limit: ideal (H, μ) / as built (H, μ, T)",
            "not given",
            f"a_w {s['tuned_design']['wk_rms']:.3g} / {s['tuned_design_as_built']['wk_rms']:.3g}"
            f" m/s² (T = {1e3 * s['tuned_design_as_built']['period']:.3g} ms)",
            None,
            kind=REPORTED,
        ),
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
