r"""Optimal active secondary suspension of a repulsive maglev vehicle (Nagai, Moran & Tanaka
1990; docs/PAPERS.md §2) with the differentiable LQR of ``maglev_jax.control.lqr``.

1. Step responses (guideway step x0 = 1(t)) of car body and truck, passive against LQR-active:
   the laboratory model (Table 1) at the paper's H = 3.2e12 and the full-size MLU001 (Table 2)
   at H = 0.5e14, 1e14, 5e14, 10e14 (μ = 1). Overshoot, undershoot, 2 % settling and 10–90 % rise
   time with python-control's definitions (``lti.step_info``).
2. MLU001 car-body acceleration PSD at 300 km/h on the guideway of eq. 7 (Φ = A·v/ω²,
   A = 1.5e-6 m: a white guideway velocity of PSD A·v), per H, with the common fixed point — at
   ω1 = √(k1/m1) the truck equation pins the secondary force to k1·X0 whatever the control — and
   the gap (Δx1/x0) frequency response.
3. The mass-ratio study: α = m2/m1 from 0.5 to 5 in one batched (``vmap``) call, holding m2, the
   primary and secondary undamped frequencies, c2 and the actuator (so its cut-off and the
   paper's coefficient b) fixed — the paper's recipe — at H = 1e14, μ = 1: gap step peak, settling
   and rise time, gap frequency response, Wk RMS and Sperling Wz.
4. Wk-weighted RMS (ISO 2631-1, 0.1–100 Hz) and Sperling Wz of every MLU001 design at 300 km/h.
5. Tuning of the LQR weights (H, μ) — not the gain matrix: every iterate is then an optimal,
   stable regulator — with ``maglev_jax.tune`` (gradients through the Riccati solver) to minimise
   the Wk RMS car-body acceleration subject to 3σ gap variation ≤ ``--gap-limit-mm`` (20 mm by
   default: a fifth of the ~100 mm levitation height of the MLU001 — the paper gives no limit),
   against a dense grid over (H, μ) in one compiled call and against the paper's designs.

Every closed loop's poles are checked; an unstable design is reported as UNSTABLE (in the table,
``summary.json`` and the exit message), never plotted as if it were a result.

Writes ``nagai_step_responses.png``, ``nagai_psd.png``, ``nagai_mass_ratio.png``,
``nagai_tuning.png`` and ``summary.json`` to ``--out`` (default
``results/nagai_active_suspension/``) and prints the headline table.
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import lti, plotting, ride, study, tune
from maglev_jax.models import active_heave as ah
from maglev_jax.study import check, holds, monotonic, near, ours_only, within

STUDY = study.Study("nagai_active_suspension", paper="nagai", kind="reproduction", order=1)

LAB_H = 3.2e12  # the paper's largest laboratory weight (Fig. 4)
MLU_H = (0.5e14, 1e14, 5e14, 10e14)  # Table 3
MU = 1.0  # the paper does not print μ: equal weight on the two suspensions' energies
SPEED = 300 / 3.6  # m/s
ROUGHNESS_A = 1.5e-6  # m (eq. 7)
MASS_RATIO_H = 1e14
F_MIN_HZ, F_MAX_HZ = 0.1, 100.0
STEP_DT = 1e-3  # s
STEP_DURATION = 5.0  # s
RESONANCE_BAND_HZ = (0.5, 3.0)  # where "around the resonances" is judged (f2 = 1.5, f1 = 2.05 Hz)
HIGH_FREQ_HZ = 10.0
H_BOUNDS = (1e8, 1e16)
MU_BOUNDS = (1e-4, 1e3)
H_SCAN_DECADES = (9.0, 15.0)  # log10 H of the scan that shows where the trends with H happen


# --------------------------------------------------------------------------- building blocks


def frequency_grid(n):
    f = jnp.geomspace(F_MIN_HZ, F_MAX_HZ, n)
    return f, 2 * jnp.pi * f


def spectra(sys, f_hz, omega):
    """Car-body acceleration PSD per Hz [(m/s²)²/Hz], gap transmissibility |Δx1/x0| [-], gap RMS
    [m], Wk a_w [m/s²] and Sperling Wz at 300 km/h on the eq. 7 guideway."""
    G = lti.freqresp(sys.select(outputs=("carbody_acc", "gap")), omega, method="solve")[:, 0]
    vel_psd = ah.guideway_velocity_psd(ROUGHNESS_A, SPEED)
    acc_psd_hz = ride.psd_per_hz(jnp.abs(G[0]) ** 2 * vel_psd)
    gap_rms = jnp.sqrt(jnp.trapezoid(jnp.abs(G[1]) ** 2 * vel_psd, omega))
    return {
        "acc_psd_hz": acc_psd_hz,
        "gap_tf": jnp.abs(G[1] * 1j * omega),  # per unit guideway displacement X0 = V0/jω
        "gap_rms": gap_rms,
        "wk_rms": ride.iso2631.weighted_rms(f_hz, acc_psd_hz, "Wk"),
        "wz": ride.sperling.wz(f_hz, acc_psd_hz),
    }


def stability(sys):
    """Poles, the largest real part [1/s] and a stable flag of one closed loop."""
    poles = np.asarray(lti.poles(sys))
    return {
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "max_real_pole": float(np.max(poles.real)),
        "stable": bool(np.all(poles.real < 0)),
    }


def step_metrics(sys, duration=STEP_DURATION):
    r = ah.guideway_step(sys, duration=duration, dt=STEP_DT)
    out = {"t": np.asarray(r["t"])}
    for body in ("carbody", "truck"):
        info = lti.step_info(r["t"], r[body], 1.0)
        out[body] = np.asarray(r[body])
        out[body + "_info"] = {k: float(v) for k, v in info.items()}
    return out


def design(params, H, mu=MU):
    K = ah.lqr_gain(params, H, mu)
    return K, ah.closed_loop(params, K)


def mass_ratio_params(alpha, base=None):
    """MLU001 at mass ratio α = m2/m1: m2, k2, c2, the actuator and √(k1/m1) held."""
    base = ah.Params.mlu001() if base is None else base
    m1 = base.m2 / alpha
    return base.replace(m1=m1, k1=base.k1 / base.m1 * m1)


# --------------------------------------------------------------------------- the study parts


def run_steps():
    lab, mlu = ah.Params.nagai_lab(), ah.Params.mlu001()
    cases = {"lab_passive": ah.passive(lab), "mlu_passive": ah.passive(mlu)}
    gains = {}
    K, cases["lab_active"] = design(lab, LAB_H)
    gains["lab_active"] = K
    for H in MLU_H:
        K, cases[f"mlu_H{H:.1e}"] = design(mlu, H)
        gains[f"mlu_H{H:.1e}"] = K
    steps = {name: step_metrics(sys) for name, sys in cases.items()}
    stab = {name: stability(sys) for name, sys in cases.items()}
    return cases, gains, steps, stab


def crossings_hz(f, a, b):
    """Frequencies where log(a/b) changes sign (linear interpolation in log f)."""
    d = np.log(a) - np.log(b)
    i = np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]
    lf = np.log(f)
    return np.exp(lf[i] - d[i] * (lf[i + 1] - lf[i]) / (d[i + 1] - d[i]))


def run_psd(cases, n_freq):
    f, w = frequency_grid(n_freq)
    mlu = ah.Params.mlu001()
    names = ["mlu_passive"] + [f"mlu_H{H:.1e}" for H in MLU_H]
    sp = {name: {k: np.asarray(v) for k, v in spectra(cases[name], f, w).items()} for name in names}
    f = np.asarray(f)
    f1 = float(ah.natural_frequencies_hz(mlu)[1])
    passive = sp["mlu_passive"]["acc_psd_hz"]
    band = (f >= RESONANCE_BAND_HZ[0]) & (f <= RESONANCE_BAND_HZ[1])
    ihf = int(np.searchsorted(f, HIGH_FREQ_HZ))
    per_h, crossings = {}, []
    for H, name in zip(MLU_H, names[1:], strict=True):
        act = sp[name]["acc_psd_hz"]
        cr = crossings_hz(f, act, passive)
        near = cr[np.argmin(np.abs(cr - f1))] if cr.size else np.nan
        crossings.append(near)
        per_h[f"{H:.1e}"] = {
            "psd_peak_reduction": float(passive[band].max() / act[band].max()),
            "psd_ratio_at_10hz": float(act[ihf] / passive[ihf]),
            "crossing_near_f1_hz": float(near),
        }
    # the value at ω1 itself, evaluated exactly there for every design
    w1 = jnp.asarray([2 * np.pi * f1])
    at_f1 = np.array(
        [
            float(np.abs(lti.freqresp(cases[n]["carbody_acc"], w1, method="solve")[0, 0, 0]))
            for n in names
        ]
    )
    fixed = {
        "predicted_hz": f1,
        "crossings_hz": [float(c) for c in crossings],
        "fixed_point_hz": float(np.mean(crossings)),
        "spread_at_f1_rel": float(at_f1.max() / at_f1.min() - 1.0),
        "closed_form_acc_per_velocity": float(mlu.k1 / (mlu.m2 * 2 * np.pi * f1)),
        "acc_per_velocity_at_f1": [float(x) for x in at_f1],
    }
    return f, sp, per_h, fixed


def run_h_scan(n_h, n_freq):
    """Peak PSD reduction, PSD ratio at 10 Hz and Wk a_w against H (μ = 1), one compiled call."""
    f, w = frequency_grid(n_freq)
    mlu = ah.Params.mlu001()
    band = (f >= RESONANCE_BAND_HZ[0]) & (f <= RESONANCE_BAND_HZ[1])
    ihf = int(np.searchsorted(np.asarray(f), HIGH_FREQ_HZ))
    ref = spectra(ah.passive(mlu), f, w)["acc_psd_hz"]

    def one(log10_h):
        _, cl = design(mlu, 10.0**log10_h)
        s = spectra(cl, f, w)
        a = s["acc_psd_hz"]
        return jnp.stack([jnp.max(jnp.where(band, ref, 0)) / jnp.max(jnp.where(band, a, 0)),
                          a[ihf] / ref[ihf], s["wk_rms"]])  # fmt: skip

    lh = np.linspace(*H_SCAN_DECADES, n_h)
    r = np.asarray(jax.jit(lambda x: jax.lax.map(one, x))(jnp.asarray(lh)))
    return {"H": (10.0**lh).tolist(), "psd_peak_reduction": r[:, 0].tolist(),
            "psd_ratio_at_10hz": r[:, 1].tolist(), "wk_rms": r[:, 2].tolist()}  # fmt: skip


def run_mass_ratio(alphas, n_freq):
    f, w = frequency_grid(n_freq)
    n = int(round(STEP_DURATION / STEP_DT))

    def one(alpha):
        p = mass_ratio_params(alpha)
        out = {}
        for kind, sys in (("passive", ah.passive(p)), ("active", design(p, MASS_RATIO_H)[1])):
            r = ah.guideway_step(sys, duration=STEP_DURATION, dt=STEP_DT)
            info = lti.step_info(r["t"], r["truck"], 1.0)
            s = spectra(sys, f, w)
            out[kind] = {
                "gap_step": r["gap"],
                "truck_info": info,
                "gap_tf": s["gap_tf"],
                "wk_rms": s["wk_rms"],
                "wz": s["wz"],
                "gap_rms": s["gap_rms"],
                "max_real_pole": jnp.max(jnp.real(lti.poles(sys))),
            }
        return out

    t0 = time.perf_counter()
    res = jax.jit(jax.vmap(one))(jnp.asarray(alphas))
    res = jax.tree.map(np.asarray, res)
    elapsed = time.perf_counter() - t0
    return np.asarray(f), np.arange(n) * STEP_DT, res, elapsed


def tuning(n_grid, steps, gap_limit, progress):
    mlu = ah.Params.mlu001()
    f, w = frequency_grid(600)

    def measures(weights):  # the LQR weights {"H", "mu"} of active_heave.performance_weights
        _, cl = design(mlu, weights["H"], weights["mu"])
        s = spectra(cl, f, w)
        return s["wk_rms"], s["gap_rms"]

    def loss(weights):
        return measures(weights)[0]

    def gap_constraint(weights):
        return 3.0 * measures(weights)[1] - gap_limit

    start = {"H": 1e14, "mu": 1.0}  # arguments of the LQR design, not fields: a dict
    t0 = time.perf_counter()
    res = tune.minimize(
        loss,
        start,
        free={"H": H_BOUNDS, "mu": MU_BOUNDS},
        constraints=(gap_constraint,),
        steps=steps,
        progress=progress,
    )
    t_tune = time.perf_counter() - t0
    # the dense grid over the same box, one compiled call (lax.map: one design at a time)
    lh = np.linspace(np.log10(H_BOUNDS[0]), np.log10(H_BOUNDS[1]), n_grid)
    lm = np.linspace(np.log10(MU_BOUNDS[0]), np.log10(MU_BOUNDS[1]), n_grid)
    LH, LM = np.meshgrid(lh, lm, indexing="ij")
    t0 = time.perf_counter()
    grid = jax.jit(
        lambda a, b: jax.lax.map(lambda x: jnp.stack(measures({"H": 10.0 ** x[0],
                                                               "mu": 10.0 ** x[1]})),
                                 jnp.stack([a, b], axis=-1))
    )(jnp.asarray(LH.ravel()), jnp.asarray(LM.ravel()))  # fmt: skip
    grid = np.asarray(grid).reshape(n_grid, n_grid, 2)
    t_grid = time.perf_counter() - t0
    feasible = 3 * grid[..., 1] <= gap_limit
    masked = np.where(feasible, grid[..., 0], np.inf)
    i, j = np.unravel_index(np.argmin(masked), masked.shape)
    tuned = res.params
    K, cl = design(mlu, tuned["H"], tuned["mu"])
    aw, gap = (float(x) for x in measures(tuned))
    wz = float(spectra(cl, f, w)["wz"])
    st = step_metrics(cl)
    return {
        "result": res,
        "time_s": t_tune,
        "grid": {
            "log10_H": lh,
            "log10_mu": lm,
            "wk_rms": grid[..., 0],
            "gap_rms": grid[..., 1],
            "time_s": t_grid,
        },  # fmt: skip
        "grid_best": {
            "H": float(10 ** LH[i, j]),
            "mu": float(10 ** LM[i, j]),
            "wk_rms": float(grid[i, j, 0]),
            "gap_3sigma_mm": float(3e3 * grid[i, j, 1]),
        },
        "tuned": {
            "H": float(tuned["H"]),
            "mu": float(tuned["mu"]),
            "K": np.asarray(K).ravel().tolist(),
            "wk_rms": aw,
            "wz": wz,
            "gap_3sigma_mm": 3e3 * gap,
            "gap_limit_mm": 1e3 * gap_limit,
            "carbody_overshoot_pct": st["carbody_info"]["overshoot_pct"],
            "carbody_undershoot_pct": st["carbody_info"]["undershoot_pct"],
            "converged": bool(res.converged),
            "reason": res.reason,
            "n_loss_evals": int(res.n_loss_evals),
            **stability(cl),
        },
    }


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


def summarise(steps, stab, gains, per_h, fixed, sp, alphas, mr, tun, scan):
    lab_p, lab_a = steps["lab_passive"], steps["lab_active"]
    mlu_names = [f"mlu_H{H:.1e}" for H in MLU_H]
    mr_a = mr["active"]
    i_min = int(np.argmin(mr_a["truck_info"]["overshoot_pct"]))
    designs = {}
    for name in ["mlu_passive"] + mlu_names:
        designs[name] = {
            "wk_rms": float(sp[name]["wk_rms"]),
            "wz": float(sp[name]["wz"]),
            "gap_3sigma_mm": float(3e3 * sp[name]["gap_rms"]),
            "comfort": ride.iso2631.comfort_label(float(sp[name]["wk_rms"])),
            "sperling": ride.sperling.rating_label(float(sp[name]["wz"])),
        }
    unstable = [n for n, s in stab.items() if not s["stable"]]
    for k in ("passive", "active"):
        poles = mr[k]["max_real_pole"]
        unstable += [
            f"mass_ratio_{a:.3g}_{k}" for a, m in zip(alphas, poles, strict=True) if m >= 0
        ]
    if not tun["tuned"]["stable"]:
        unstable.append("tuned")
    return {
        "overshoot_passive": lab_p["carbody_info"]["overshoot_pct"],
        "overshoot_active": lab_a["carbody_info"]["overshoot_pct"],
        "settling_reduction": 1.0
        - lab_a["carbody_info"]["settling_time_s"] / lab_p["carbody_info"]["settling_time_s"],
        "lab": {
            "H": LAB_H,
            "mu": MU,
            "K": np.asarray(gains["lab_active"]).ravel().tolist(),
            **{
                f"{kind}_{body}": lab[body + "_info"]
                for kind, lab in (("passive", lab_p), ("active", lab_a))
                for body in ("carbody", "truck")
            },  # fmt: skip
        },
        "mlu001_steps": {
            name: {"carbody": steps[name]["carbody_info"], "truck": steps[name]["truck_info"]}
            for name in ["mlu_passive"] + mlu_names
        },
        "mlu001_gains": {n: np.asarray(gains[n]).ravel().tolist() for n in mlu_names},
        "psd_peak_reduction": {h: v["psd_peak_reduction"] for h, v in per_h.items()},
        "psd_ratio_at_10hz": {h: v["psd_ratio_at_10hz"] for h, v in per_h.items()},
        "psd_h_scan": {
            **scan,
            "mu": MU,
            **saturation(scan),
        },
        "fixed_point_hz": fixed["fixed_point_hz"],
        "fixed_point": fixed,
        "designs_300kmh": designs,
        "mass_ratio_trend": {
            "H": MASS_RATIO_H,
            "alpha": [float(a) for a in alphas],
            "gap_step_peak_pct": mr_a["truck_info"]["overshoot_pct"].tolist(),
            "gap_settling_s": mr_a["truck_info"]["settling_time_s"].tolist(),
            "gap_rise_time_s": mr_a["truck_info"]["rise_time_s"].tolist(),
            "alpha_min_gap_peak": float(alphas[i_min]),
            "wk_rms": mr_a["wk_rms"].tolist(),
            "wz": mr_a["wz"].tolist(),
            "wk_rms_passive": mr["passive"]["wk_rms"].tolist(),
            "wk_rms_falls_with_alpha": monotone(mr_a["wk_rms"], increasing=False),
            "rise_time_grows_with_alpha": monotone(mr_a["truck_info"]["rise_time_s"]),
            "gap_tf_peak_hz": mr["gap_tf_peak_hz"].tolist(),
        },
        "tuned_design": tun["tuned"],
        "tuning_grid_best": tun["grid_best"],
        "tuning_time_s": tun["time_s"],
        "tuning_grid_time_s": tun["grid"]["time_s"],
        "mass_ratio_batch_time_s": mr["time_s"],
        "stability": {n: {k: s[k] for k in ("max_real_pole", "stable")} for n, s in stab.items()},
        "unstable_designs": unstable,
    }


def plot(out, steps, f, sp, fixed, alphas, f_mr, t_mr, mr, tun, gap_limit):
    plt = plotting.use_agg()
    paths = []
    # 1. step responses
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for col, model, names in (
        (0, "laboratory model (Table 1)", [("lab_passive", "passive"),
                                           ("lab_active", f"active H={LAB_H:.1e}")]),
        (1, "MLU001 (Table 2)", [("mlu_passive", "passive")]
         + [(f"mlu_H{H:.1e}", f"active H={H:.1e}") for H in MLU_H]),
    ):  # fmt: skip
        for row, body in ((0, "carbody"), (1, "truck")):
            ax = axes[row, col]
            for name, label in names:
                ls = "--" if "passive" in name else "-"
                ax.plot(steps[name]["t"], steps[name][body], ls, label=label)
            ax.axhline(1.0, color="k", lw=0.6)
            ax.set_title(f"{model}: {'car body x2' if body == 'carbody' else 'truck x1'}")
            ax.set_ylabel("displacement per unit guideway step [-]")
            ax.grid(alpha=0.3)
            if row == 1:
                ax.set_xlabel("time [s]")
        axes[0, col].legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_step_responses.png"))
    # 2. PSD and gap transmissibility
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    for name, s in sp.items():
        ls = "--" if "passive" in name else "-"
        label = "passive" if "passive" in name else "active H=" + name.split("H")[1]
        a1.loglog(f, s["acc_psd_hz"], ls, label=label)
        a2.loglog(f, s["gap_tf"], ls, label=label)
    k = np.abs(f - fixed["predicted_hz"]).argmin()
    a1.plot(fixed["predicted_hz"], sp["mlu_passive"]["acc_psd_hz"][k], "ko", mfc="none", ms=10,
            label=f"fixed point √(k1/m1)/2π = {fixed['predicted_hz']:.2f} Hz")  # fmt: skip
    a1.set_xlabel("frequency [Hz]")
    a1.set_ylabel("car-body acceleration PSD [(m/s²)²/Hz]")
    a1.set_title("MLU001, 300 km/h, Φ = A·v/ω², A = 1.5e-6 m")
    a1.set_ylim(1e-7, None)
    a2.set_xlabel("frequency [Hz]")
    a2.set_ylabel("|Δx1 / x0| gap transmissibility [-]")
    a2.set_title("MLU001 gap frequency response")
    for ax in (a1, a2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_psd.png"))
    # 3. mass ratio
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    pick = np.unique(np.linspace(0, len(alphas) - 1, 5).round().astype(int))
    cmap = plt.get_cmap("viridis")
    for i in pick:
        c = cmap(i / max(len(alphas) - 1, 1))
        axes[0, 0].plot(t_mr, mr["active"]["gap_step"][i], color=c, label=f"α={alphas[i]:.2f}")
        axes[0, 1].loglog(f_mr, mr["active"]["gap_tf"][i], color=c, label=f"α={alphas[i]:.2f}")
    axes[0, 0].set_xlim(0, 3)
    axes[0, 0].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("gap variation Δx1 per unit step [-]")
    axes[0, 0].set_title(f"gap step response, active H={MASS_RATIO_H:.0e}")
    axes[0, 1].set_xlabel("frequency [Hz]")
    axes[0, 1].set_ylabel("|Δx1 / x0| [-]")
    axes[0, 1].set_title("gap frequency response")
    ax = axes[1, 0]
    ax.plot(alphas, mr["active"]["truck_info"]["overshoot_pct"], "o-", label="peak (overshoot) %")
    ax.set_xlabel("mass ratio α = m2/m1")
    ax.set_ylabel("gap step peak [%]")
    ax2 = ax.twinx()
    ax2.plot(alphas, mr["active"]["truck_info"]["settling_time_s"], "s--", color="C1",
             label="2 % settling time")  # fmt: skip
    ax2.plot(alphas, mr["active"]["truck_info"]["rise_time_s"], "^:", color="C2", label="rise time")
    ax2.set_ylabel("time [s]")
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper right", fontsize=8)
    ax = axes[1, 1]
    ax.plot(alphas, mr["active"]["wk_rms"], "o-", label="active Wk a_w")
    ax.plot(alphas, mr["passive"]["wk_rms"], "o--", label="passive Wk a_w")
    ax.set_xlabel("mass ratio α = m2/m1")
    ax.set_ylabel("Wk RMS acceleration [m/s²]")
    ax2 = ax.twinx()
    ax2.plot(alphas, mr["active"]["wz"], "s:", color="C3", label="active Sperling Wz")
    ax2.set_ylabel("Sperling Wz [-]")
    ax.legend(loc="upper right", fontsize=8)
    ax2.legend(loc="center right", fontsize=8)
    for a in axes.ravel():
        a.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    paths.append(plotting.save(fig, out / "nagai_mass_ratio.png"))
    # 4. tuning landscape
    g = tun["grid"]
    res = tun["result"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    cs = a1.contourf(g["log10_H"], g["log10_mu"], np.log10(g["wk_rms"]).T, 30, cmap="viridis")
    fig.colorbar(cs, ax=a1, label="log10 Wk a_w [m/s²]")
    a1.contour(g["log10_H"], g["log10_mu"], 3 * g["gap_rms"].T, [gap_limit], colors="w")
    a1.plot(np.log10(res.param_history["H"]), np.log10(res.param_history["mu"]), "r.-",
            label="optimiser path")  # fmt: skip
    a1.plot(np.log10(MLU_H), np.log10([MU] * len(MLU_H)), "ks", mfc="none", label="paper's H, μ=1")
    a1.plot(np.log10(tun["tuned"]["H"]), np.log10(tun["tuned"]["mu"]), "r*", ms=14, label="tuned")
    a1.set_xlabel("log10 H [Pa²/J]")
    a1.set_ylabel("log10 μ [-]")
    gb = tun["grid_best"]
    a1.plot(np.log10(gb["H"]), np.log10(gb["mu"]), "wx", ms=10, mew=2, label="grid best")
    a1.set_title(f"Wk a_w at 300 km/h; white: 3σ gap = {gap_limit * 1e3:.0f} mm (feasible: right)")
    a1.legend(fontsize=8, loc="upper right")
    a2.semilogy(res.loss_history, "o-")
    a2.set_xlabel("iteration")
    a2.set_ylabel("Wk a_w [m/s²]")
    a2.grid(alpha=0.3)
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


def run(args) -> dict:
    """The study (``--smoke``: coarse grids, a short tuning): its summary."""
    n_freq = 400 if args.smoke else 2000
    alphas = np.linspace(0.5, 5.0, 7 if args.smoke else 19)
    n_grid, steps = (8, 15) if args.smoke else (40, 60)
    gap_limit = args.gap_limit_mm * 1e-3

    t0 = time.perf_counter()
    cases, gains, steps_r, stab = run_steps()
    f, sp, per_h, fixed = run_psd(cases, n_freq)
    f_mr, t_mr, mr, t_batch = run_mass_ratio(alphas, n_freq)
    mr["time_s"] = t_batch
    mr["gap_tf_peak_hz"] = f_mr[np.argmax(mr["active"]["gap_tf"], axis=-1)]
    scan = run_h_scan(7 if args.smoke else 25, n_freq)
    tun = tuning(n_grid, steps, gap_limit, progress=not args.no_progress)
    s = summarise(steps_r, stab, gains, per_h, fixed, sp, alphas, mr, tun, scan)
    s["total_time_s"] = time.perf_counter() - t0
    s["smoke"] = bool(args.smoke)
    paths = plot(args.out, steps_r, f, sp, fixed, alphas, f_mr, t_mr, mr, tun, gap_limit)

    lab = s["lab"]
    print("Nagai et al. 1990: LQR active secondary suspension (μ = 1 unless stated)")
    print(f"  laboratory model, guideway step, H = {LAB_H:.1e} "
          "(paper: 85 % -> < 25 %, settling -25 %):")  # fmt: skip
    print(f"    car-body overshoot  passive {s['overshoot_passive']:6.1f} %   active "
          f"{s['overshoot_active']:6.1f} %")  # fmt: skip
    print(f"    2 % settling time   passive {lab['passive_carbody']['settling_time_s']:6.2f} s   "
          f"active {lab['active_carbody']['settling_time_s']:6.2f} s  "
          f"(reduction {100 * s['settling_reduction']:.0f} %)")  # fmt: skip
    print(f"    rise time           passive {lab['passive_carbody']['rise_time_s']:6.3f} s   "
          f"active {lab['active_carbody']['rise_time_s']:6.3f} s")  # fmt: skip
    print(f"    truck overshoot     passive {lab['passive_truck']['overshoot_pct']:6.1f} %   "
          f"active {lab['active_truck']['overshoot_pct']:6.1f} %")  # fmt: skip
    print("  MLU001 at 300 km/h (A = 1.5e-6 m):")
    print("    design          car body OS/US [%]   peak PSD cut   PSD×@10Hz   Wk a_w [m/s²]   Wz"
          "     3σ gap [mm]  stable")  # fmt: skip
    for name in ["mlu_passive"] + [f"mlu_H{H:.1e}" for H in MLU_H]:
        st = s["mlu001_steps"][name]["carbody"]
        d = s["designs_300kmh"][name]
        h = name.split("H")[1] if "H" in name else None
        cut = f"{s['psd_peak_reduction'][h]:8.3f}×" if h else "        -"
        hf = f"{s['psd_ratio_at_10hz'][h]:9.0f}" if h else "        -"
        flag = "yes" if stab[name]["stable"] else "UNSTABLE"
        label = "passive" if h is None else f"H={h}"
        print(f"    {label:<14}  {st['overshoot_pct']:6.1f} / {st['undershoot_pct']:5.1f}      "
              f"{cut}     {hf}     {d['wk_rms']:8.3f}      {d['wz']:5.2f}   "
              f"{d['gap_3sigma_mm']:7.1f}     {flag}")  # fmt: skip
    fp = s["fixed_point"]
    print(f"    fixed point: curves cross passive at {fp['fixed_point_hz']:.3f} Hz "
          f"(√(k1/m1)/2π = {fp['predicted_hz']:.3f} Hz; spread of |ẍ2| there "
          f"{fp['spread_at_f1_rel']:.1e})")  # fmt: skip
    sc = s["psd_h_scan"]
    print(
        f"    H scan (μ = 1): peak PSD cut {sc['psd_peak_reduction'][0]:.2f}× at "
        f"H = {sc['H'][0]:.0e}, rising monotonically "
        f"({sc['peak_reduction_grows_with_H_to_max']}) to {max(sc['psd_peak_reduction']):.2f}× "
        f"at H = {sc['peak_reduction_rises_to_H']:.1e}, then flat (drop "
        f"{sc['peak_reduction_drop_after_max_rel']:.1e}); 99 % of it from H = "
        f"{sc['H_at_99pct_of_max_reduction']:.1e}"
    )
    print(f"    high-frequency rise: active/passive PSD at 10 Hz > 1 from H = "
          f"{sc['hf_rise_from_H']:.1e}, {sc['psd_ratio_at_10hz'][-1]:.0f}× at "
          f"H = {sc['H'][-1]:.0e}")  # fmt: skip
    m = s["mass_ratio_trend"]
    print(f"  mass ratio 0.5..5 ({len(alphas)} designs, one batched call, {t_batch:.1f} s), "
          f"H = {MASS_RATIO_H:.0e}:")  # fmt: skip
    print("    α      gap peak [%]  settling [s]  rise [s]  Wk a_w  Wz")
    for i, a in enumerate(alphas):
        print(f"    {a:4.2f}   {m['gap_step_peak_pct'][i]:8.1f}     "
              f"{m['gap_settling_s'][i]:7.2f}      {m['gap_rise_time_s'][i]:6.3f}   "
              f"{m['wk_rms'][i]:6.3f}  {m['wz'][i]:4.2f}")  # fmt: skip
    print(f"    gap step peak smallest at α = {m['alpha_min_gap_peak']:.2f} (paper: about 2.5)")
    tu = s["tuned_design"]
    gb = s["tuning_grid_best"]
    print(
        f"  tuned (H, μ) for min Wk a_w s.t. 3σ gap ≤ {args.gap_limit_mm:g} mm "
        f"({tu['n_loss_evals']} evaluations, {s['tuning_time_s']:.1f} s):"
    )
    print(f"    {tu['reason']}")  # fmt: skip
    print(f"    H = {tu['H']:.3e}, μ = {tu['mu']:.3g}: a_w = {tu['wk_rms']:.3f} m/s², "
          f"Wz = {tu['wz']:.2f}, 3σ gap = {tu['gap_3sigma_mm']:.1f} mm, "
          f"{'stable' if tu['stable'] else 'UNSTABLE'}")  # fmt: skip
    print(f"    grid best ({n_grid}×{n_grid}, {s['tuning_grid_time_s']:.1f} s): H = {gb['H']:.3e}, "
          f"μ = {gb['mu']:.3g}, a_w = {gb['wk_rms']:.3f} m/s²")  # fmt: skip
    if s["unstable_designs"]:
        print(f"  UNSTABLE designs: {', '.join(s['unstable_designs'])}")
    else:
        print("  every closed loop is stable (all poles in the open left half-plane)")
    print(f"  wrote {', '.join(str(p) for p in paths)} and {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """The report's rows for Nagai, Moran & Tanaka 1990 from the summary."""
    m = s["mass_ratio_trend"]
    st = s["mlu001_steps"]
    active = [k for k in st if k != "mlu_passive"]  # Table 3's H, ascending
    under = [st[k]["carbody"]["undershoot_pct"] for k in active]
    over = [st[k]["carbody"]["overshoot_pct"] for k in active]
    red = list(s["psd_peak_reduction"].values())
    fp = s["fixed_point"]
    lab = s["lab"]
    truck = (lab["passive_truck"]["overshoot_pct"], lab["active_truck"]["overshoot_pct"])
    settle = m["gap_settling_s"]
    i_min = min(range(len(settle)), key=settle.__getitem__)
    return [
        near(
            "lab model car-body overshoot, passive",
            "85 %",
            85.0,
            5.0,
            s["overshoot_passive"],
            "%",
            note="Table 1 values; the paper rounds to 5 %",
        ),
        within(
            "lab model car-body overshoot, active",
            "< 25 %",
            s["overshoot_active"],
            0.0,
            25.0,
            "%",
            note="at the paper's H = 3.2e12; μ = 1 assumed (not printed)",
        ),
        near(
            "settling-time reduction",
            "25 %",
            25.0,
            5.0,
            100 * s["settling_reduction"],
            "%",
        ),
        holds(
            "truck overshoot almost the same active as passive",
            "almost the same",
            f"{truck[0]:.3g} → {truck[1]:.3g} %",
            abs(truck[1] - truck[0]) <= 5.0,
            "within ± 5 % points, the paper's rounding step",
        ),
        holds(
            "PSD cut around the resonances (MLU001, 0.5–3 Hz)",
            "lower",
            f"{min(red):.3g}–{max(red):.3g}× cut",
            min(red) > 1.0,
            "cut > 1 at every H",
        ),
        holds(
            "… and more with larger H (Table 3's H)",
            "increases with H",
            " → ".join(f"{x:.4g}" for x in red)
            + "× over H = "
            + ", ".join(k for k in s["psd_peak_reduction"]),
            monotonic(red, increasing=True),
            "the cut grows with H",
        ),
        holds(
            "PSD raised at high frequency",
            "raised",
            f"{min(s['psd_ratio_at_10hz'].values()):.3g}× passive at 10 Hz",
            min(s["psd_ratio_at_10hz"].values()) > 1.0,
            "ratio > 1",
        ),
        check(
            "fixed point of all PSD curves at √(k1/m1)/2π",
            f"{s['fixed_point_hz']:.4g} Hz against {fp['predicted_hz']:.4g} Hz "
            f"(spread {fp['spread_at_f1_rel']:.1e})",
            abs(s["fixed_point_hz"] / fp["predicted_hz"] - 1) <= 0.01,
            "within 1 %",
            paper="a common point (no frequency given)",
            note="the compared value is our model's own √(k1/m1), not a number of the paper",
        ),
        holds(
            "MLU001 car body: undershoot grows, overshoot falls with H",
            "yes",
            f"undershoot {' → '.join(f'{x:.3g}' for x in under)} %, overshoot "
            f"{' → '.join(f'{x:.3g}' for x in over)} %",
            min(under) > 5.0 and monotonic(under, True) and monotonic(over, False),
            "undershoot > 5 %, rising; overshoot falling",
        ),
        near(
            "mass ratio with the smallest gap-step peak",
            "about 2.5",
            2.5,
            0.5,
            m["alpha_min_gap_peak"],
            note=f"on the α grid {m['alpha'][0]:g}–{m['alpha'][-1]:g} ({len(m['alpha'])} values)",
        ),
        holds(
            "gap settling falls with mass ratio up to 2.5, then rises",
            "falls, then rises",
            " → ".join(f"{x:.2f}" for x in settle) + " s",
            0 < i_min < len(settle) - 1,
            "minimum inside the α range",
        ),
        holds(
            "higher mass ratio improves ride comfort",
            "markedly",
            f"Wk {m['wk_rms'][0]:.3g} → {m['wk_rms'][-1]:.3g} m/s²",
            m["wk_rms_falls_with_alpha"] and m["wk_rms"][-1] <= 0.5 * m["wk_rms"][0],
            "Wk falls with α, at least halved",
        ),
        ours_only(
            "tuned (H, μ) under a 3σ gap limit",
            f"a_w {s['tuned_design']['wk_rms']:.3g} m/s², "
            f"gap {s['tuned_design']['gap_3sigma_mm']:.3g} mm",
        ),
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
