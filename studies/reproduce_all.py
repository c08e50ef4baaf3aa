r"""Reproduce every source paper: run each study, then write ``results/REPORT.md`` and
``results/report.html`` with each paper's headline results beside ours (paper value, our value,
agreement), the figures, the benchmark ratios and the tuning results (the README's main job).

Each study runs in its own Python process (``studies/<name>.py --out results/<name>``), in its
default mode, or in ``--smoke`` mode where the default run is too long for a laptop (said so in
the report). Its output is shown live, indented under a ``[k/n] name`` line with the elapsed
time. A study that fails (non-zero exit, time-out, or a summary the report cannot read) is
reported in the report and in the exit code (1), and the others still run.

The agreement column is computed, not written by hand: each row names its tolerance (a
relative band, an absolute range, or a qualitative statement the study's numbers either satisfy
or not), and says "yes" or "no" with the measured difference.

Usage::

    python studies/reproduce_all.py                 # everything (about 12 min on 2 cores)
    python studies/reproduce_all.py --only nagai_active_suspension ems_switch_resonance
    python studies/reproduce_all.py --smoke         # every study in smoke mode (for tests)
    python studies/reproduce_all.py --report-only   # rebuild the report from existing results
"""

from __future__ import annotations

import argparse
import html
import json
import math
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

# ---------------------------------------------------------------------------------------------
# rows of the report: paper value, ours, agreement (computed from the stated tolerance)


@dataclass
class Row:
    quantity: str
    paper: str
    ours: str
    agrees: bool | None  # None: reported only (no paper value to compare with)
    how: str = ""  # the tolerance or test behind "agrees"

    @property
    def verdict(self) -> str:
        if self.agrees is None:
            return "—"
        return ("yes" if self.agrees else "no") + (f" ({self.how})" if self.how else "")


def _fmt(x, digits=3) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def rel(quantity, paper, ours, tol, unit="", digits=3) -> Row:
    """Agreement when |ours/paper − 1| ≤ tol."""
    d = ours / paper - 1.0
    u = f" {unit}" if unit else ""
    return Row(
        quantity,
        f"{_fmt(paper, digits)}{u}",
        f"{_fmt(ours, digits)}{u}",
        abs(d) <= tol,
        f"{d:+.0%}, tol ±{tol:.0%}",
    )


def within(quantity, paper_text, ours, lo, hi, unit="", digits=3) -> Row:
    """Agreement when lo ≤ ours ≤ hi (the paper's value or statement as text)."""
    u = f" {unit}" if unit else ""
    return Row(
        quantity,
        paper_text,
        f"{_fmt(ours, digits)}{u}",
        lo <= ours <= hi,
        f"band {_fmt(lo)}–{_fmt(hi)}{u}",
    )


def holds(quantity, paper_text, ours_text, ok: bool, how="") -> Row:
    """A qualitative statement of the paper that our numbers satisfy or not."""
    return Row(quantity, paper_text, ours_text, bool(ok), how)


def ours_only(quantity, ours, unit="", digits=3, paper="not given") -> Row:
    u = f" {unit}" if unit else ""
    return Row(quantity, paper, f"{_fmt(ours, digits)}{u}", None)


def _pearson(x, y) -> float:
    """Pearson correlation coefficient of two equal-length sequences (nan if either is constant)."""
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def _mono(xs, increasing=True) -> bool:
    pairs = list(zip(xs[:-1], xs[1:], strict=True))
    return all((b > a) if increasing else (b < a) for a, b in pairs)


# ---------------------------------------------------------------------------------------------
# the studies


@dataclass
class Study:
    name: str
    paper: str  # key into PAPERS
    kind: str  # "reproduction", "tuning", "sweep" or "benchmark"
    extract: Callable[[dict], list[Row]]
    smoke_by_default: str | None = None  # why the report runs it in smoke mode
    args: tuple[str, ...] = ()
    timeout_s: float = 1200.0
    extra: Callable[[dict], list[str]] = field(default=lambda s: [])


PAPERS = {
    "ga": "GA Urban Maglev (EDS, Halbach arrays): ride quality, take-off stability, six-dof "
    "(PAPERS.md §1)",
    "nagai": "Nagai, Moran & Tanaka 1990: optimal active secondary suspension (PAPERS.md §2)",
    "transrapid": "Hägele & Dignath 2008: Transrapid vertical dynamics over elastic-supported "
    "girders (PAPERS.md §3)",
    "kimm": "KIMM urban maglev: inter-car yaw damper in curves (PAPERS.md §4)",
    "ems_switch": "EMS vehicle over an elastic segmented switch, Korea (PAPERS.md §5)",
    "tools": "Benchmarks and general tools (no paper)",
}


def x_ga_ride(s):
    half = s["wk_rms_m_s2"]["half"]["pad_averaged"]["random_walk"]
    peaks = s["peak_hz"]
    nopad = s["iso_1h_margin_without_pad_averaging"]["random_walk"]
    return [
        within("secondary resonance", "0.8–0.9 Hz", peaks[0], 0.7, 1.0, "Hz"),
        within("primary resonance", "11–12 Hz", peaks[1], 10.5, 12.5, "Hz"),
        within(
            "pad averaging: primary-band reduction",
            "about 10×",
            s["pad_reduction_primary_band"],
            5.0,
            20.0,
            "×",
        ),
        holds(
            "pad-averaged vehicle below the ISO 1 h reduced-comfort limit",
            "well below",
            f"margin {s['iso_1h_margin']:.3g}× (power law; random walk "
            f"{s['iso_1h_margin_by_roughness']['random_walk']:.3g}×)",
            s["iso_1h_margin"] > 1.0,
            "margin > 1",
        ),
        ours_only("ISO 1 h margin without pad averaging (random walk)", nopad, "×"),
        holds(
            "full vehicle smoother than empty",
            "yes",
            _fmt(s["full_smoother_than_empty"]),
            s["full_smoother_than_empty"],
            "every 1–80 Hz band",
        ),
        ours_only("Wk RMS, half load, pad-averaged (random walk)", half, "m/s²"),
    ]


def x_sweep(s):
    return [
        holds(
            "time domain agrees with the frequency domain",
            "(our check)",
            f"{100 * s['fraction_within_3_se']:.0f} % of speeds within 3 SE",
            s["fraction_within_3_se"] >= 0.75,
            "≥ 75 % of speeds within 3 SE",
        ),
        ours_only("cases", s["cases"]),
        ours_only("cases per second", s["cases_per_s"], "1/s"),
    ]


def x_tune_secondary(s):
    return [
        holds(
            "gradient tuning beats the paper's k2, c2 (Wk RMS, 10–45 m/s)",
            f"paper design {s['loss_paper']:.4g} m/s²",
            f"tuned {s['loss_tuned']:.4g} m/s²",
            s["loss_tuned"] < s["loss_paper"] and s["constraints_hold"],
            "lower, constraints hold",
        ),
        holds(
            "gradient tuning against a grid search",
            f"grid best {s['loss_grid_best']:.4g}",
            f"{s['loss_tuned']:.4g} with {s['evals_gradient']} evaluations vs {s['evals_grid']}",
            s["loss_tuned"] <= s["loss_grid_best"] * (1 + 1e-6),
            "≤ grid best",
        ),
        ours_only(
            "tuned k2, c2, c1",
            "{k2:.4g} N/m, {c2:.4g} N·s/m, {c1:.4g} N·s/m".format(**s["params_tuned"]),
        ),
    ]


def x_nagai(s):
    m = s["mass_ratio_trend"]
    st = s["mlu001_steps"]
    under = [st[k]["carbody"]["undershoot_pct"] for k in st if k != "mlu_passive"]
    red = list(s["psd_peak_reduction"].values())
    return [
        rel("lab model car-body overshoot, passive", 85.0, s["overshoot_passive"], 0.05, "%"),
        within(
            "lab model car-body overshoot, active", "< 25 %", s["overshoot_active"], 0.0, 25.0, "%"
        ),
        rel("settling-time reduction", 25.0, 100 * s["settling_reduction"], 0.25, "%"),
        holds(
            "PSD cut around the resonances (MLU001, 0.5–3 Hz)",
            "lower, more with larger H",
            f"{min(red):.3g}–{max(red):.3g}× cut",
            min(red) > 1.0,
            "cut > 1",
        ),
        holds(
            "PSD raised at high frequency",
            "raised",
            f"{min(s['psd_ratio_at_10hz'].values()):.3g}× passive at 10 Hz",
            min(s["psd_ratio_at_10hz"].values()) > 1.0,
            "ratio > 1",
        ),
        rel(
            "fixed point of all PSD curves",
            s["fixed_point"]["predicted_hz"],
            s["fixed_point_hz"],
            0.01,
            "Hz",
        ),
        holds(
            "MLU001 car body shows undershoot",
            "yes",
            f"{min(under):.3g}–{max(under):.3g} %",
            min(under) > 5.0,
            "> 5 %",
        ),
        within(
            "mass ratio with the smallest gap-step peak",
            "about 2.5",
            m["alpha_min_gap_peak"],
            1.5,
            3.5,
        ),
        holds(
            "gap settling falls with mass ratio up to 2.5",
            "falls, then rises",
            " → ".join(f"{x:.2f}" for x in m["gap_settling_s"]) + " s",
            not _mono(m["gap_settling_s"], increasing=True),
            "not monotonic rising",
        ),
        holds(
            "higher mass ratio improves ride comfort",
            "markedly",
            f"Wk {m['wk_rms'][0]:.3g} → {m['wk_rms'][-1]:.3g} m/s²",
            m["wk_rms_falls_with_alpha"],
            "Wk falls with α",
        ),
        ours_only(
            "tuned (H, μ) under a 3σ gap limit",
            f"a_w {s['tuned_design']['wk_rms']:.3g} m/s², "
            f"gap {s['tuned_design']['gap_3sigma_mm']:.3g} mm",
        ),
    ]


def x_takeoff(s):
    e = s["energy_balance"]["b0"]
    return [
        rel("lift-off time", s["paper_liftoff_s"], s["liftoff_s"], 0.1, "s"),
        holds(
            "motor damping suppresses the longitudinal oscillation",
            "suppressed",
            f"vx amplitude {s['osc_amplitude_b0']:.3g} → {s['osc_amplitude_b20000']:.3g} m/s",
            s["osc_amplitude_b20000"] < 0.2 * s["osc_amplitude_b0"],
            "< 20 % of b = 0",
        ),
        holds(
            "without damping the oscillation spreads to the vertical",
            "spreads",
            "gap amplitude {b0:.3g} mm (b = 0) vs {b20000:.3g} mm".format(
                **s["osc_gap_amplitude_mm"]
            ),
            s["osc_gap_amplitude_mm"]["b0"] > 3 * s["osc_gap_amplitude_mm"]["b20000"],
            "> 3× the damped",
        ),
        holds(
            "Hurwitz stability map confirmed by simulation",
            "(our check)",
            f"{len(s['stability_checks'])} checks",
            s["checks_agree"],
            "all agree",
        ),
        ours_only("critical motor damping at 9 m/s", s["critical_b_at_9mps"], "N·s/m"),
        ours_only("energy: thrust work (b = 0)", e["work_thrust"], "J"),
    ]


def x_six_dof(s):
    f = s["secondary_frequencies_hz"]
    z = s["secondary_damping_ratio"]
    m = s["iso_1h_reduced_comfort_margin"]
    return [
        rel("secondary bounce frequency", 1.0, f["bounce"], 0.1, "Hz"),
        rel("secondary bounce damping ratio", 0.30, z["bounce"], 0.1),
        holds(
            "cruise at 20 m/s is stable",
            "(implied)",
            f"max Re λ {s['max_real_pole_1_s']:.3g} 1/s",
            s["stable"],
            "Re λ < 0",
        ),
        ours_only(
            "6-dof / matched 2-dof vertical 1–80 Hz RMS",
            s["ratio_6dof_vs_2dof"]["matched_total_1_80hz"],
        ),
        ours_only(
            "ISO 1 h reduced-comfort margin, vertical / lateral",
            f"{m['vertical']:.3g} / {m['lateral']:.3g}",
        ),
    ]


def x_ems_resonance(s):
    v1 = s["modes"]["seg2_vertical_1"]
    l1 = s["modes"]["seg2_lateral_1"]
    lat = max(s["lateral_gap_swing_mm_per_bogie"])
    vg = s["vertical_gap_mm"]
    return [
        rel("long-span static deflection", -1.7, s["static_long_span_mid_mm"], 0.15, "mm"),
        within(
            "long span 1st vertical resonance swing",
            "±2.2 mm",
            v1["dynamic_amplitude_mm"],
            2.2 / 3,
            2.2 * 3,
            "mm",
        ),
        ours_only(
            "  … its coupled damping / F/(2ζk) prediction",
            f"ζ {v1['coupled_damping_ratio']:.3f} (bare {v1['bare_damping_ratio']:.3f}); "
            f"{v1['steady_resonance_coupled_mm']:.2f} mm",
        ),
        within(
            "long span 1st lateral resonance swing",
            "±3.5 mm",
            l1["dynamic_amplitude_mm"],
            3.5 / 2,
            3.5 * 2,
            "mm",
        ),
        within("vertical gap during the sweep (min)", "8 ± 1.2 mm", vg["min"], 6.0, 8.0, "mm"),
        within("vertical gap during the sweep (max)", "8 ± 1.2 mm", vg["max"], 8.0, 10.0, "mm"),
        within("largest lateral gap swing of a bogie", "±4 mm", lat, 2.0, 6.0, "mm"),
        holds(
            "levitation holds through resonance",
            "holds",
            _fmt(s["levitation_holds"]),
            s["levitation_holds"],
            "no contact event",
        ),
    ]


def x_ems_contact(s):
    sp = s["speeds_kmh"]
    mx = s["max_lateral_gap_mm"]
    rows = [
        within(
            "contact speed (13.5 mm lateral gap)",
            "about 18 km/h",
            s["contact_speed_kmh"],
            14.0,
            22.0,
            "km/h",
        ),
        holds(
            "maximum lateral gap grows with speed",
            "roughly linearly",
            " → ".join(f"{x:.1f}" for x in mx) + f" mm (r = {_pearson(sp, mx):.2f})",
            len(mx) > 2 and _pearson(sp, mx) >= 0.9,
            "linear correlation r ≥ 0.9",
        ),
    ]
    for k, v in s.get("paper_measured_mm", {}).items():
        if float(k) in sp:
            rows.append(
                rel(f"max lateral gap at {k} km/h (measured)", v, mx[sp.index(float(k))], 0.3, "mm")
            )
    rows.append(
        holds(
            "tuned air springs raise the contact-free speed",
            "(our tuning)",
            f"{s['contact_speed_kmh']:.1f} → {s['contact_speed_tuned_kmh']:.1f} km/h",
            s["contact_speed_tuned_kmh"] > s["contact_speed_kmh"],
            "re-simulated",
        )
    )
    g = s["gradient_at_20kmh"]
    name = next(iter(g["grad"]))
    rows.append(
        ours_only(
            f"gradient d(max gap)/d{name}: autodiff / finite difference",
            f"{g['grad'][name]:.4g} / {g['grad_fd'][name]:.4g}",
        )
    )
    return rows


def x_transrapid_transfer(s):
    e = s["eigenfrequencies_hz"]
    rows = [
        rel("rigid girder heave eigenfrequency", 63.0, e["heave"], 0.02, "Hz"),
        rel("rigid girder pitch eigenfrequency", 100.0, e["pitch"], 0.02, "Hz"),
    ]
    worst = {k: 0.0 for k in ("magnet", "pole", "slot")}
    for by_speed in s["peak_rel_error"].values():
        for k, v in by_speed.items():
            worst[k] = max(worst[k], abs(v))
    for k in ("magnet", "pole"):
        rows.append(
            holds(
                f"spectral peaks at v/λ of the {k} period (80, 100, 120 km/h)",
                "at v/λ",
                f"worst {worst[k]:.2%} off",
                worst[k] <= 0.02,
                "within 2 %",
            )
        )
    ch = s["damping_change_first_to_last"]
    keys = ("force_pole_N", "torque_pole_Nm", "force_magnet_N", "torque_magnet_Nm",
            "force_magnet_harmonic_N", "torque_magnet_harmonic_Nm")  # fmt: skip
    for k in (k for k in keys if k in ch):
        what = k.rsplit("_", 1)[0].replace("_", "-")
        rows.append(
            holds(
                f"more bearing damping lowers the {what} amplitude",
                "lower",
                f"{ch[k]:+.1%} (lowest to highest damping)",
                ch[k] <= -0.05,
                "falls by ≥ 5 %",
            )
        )
    rows.append(ours_only("foundation force peak / F0", s["foundation_force_max_over_F0"]))
    return rows


def x_tune_bearing(s):
    g = s["gradient"]
    t = s["tuned"]
    v = s["verification"]
    rows = [
        holds(
            "gradient of the pole-band foundation measure against finite differences",
            "(our check)",
            ", ".join(f"{k} {d:.1e}" for k, d in g["rel_diff"].items()),
            max(g["rel_diff"].values()) < 1e-3,
            "rel. diff < 1e-3",
        ),
    ]
    if s.get("smoke"):
        # two optimiser steps only: a check that the tuning runs, not a tuned design
        return rows + [
            ours_only(
                "tuning (smoke: 2 optimiser steps, not a converged design; the full run is "
                "`python studies/tune_bearing_damping.py`, about 8 min)",
                f"J {s['tuning']['measure_start']:.3g} → {s['tuning']['measure_end']:.3g}",
            )
        ]
    return rows + [
        holds(
            "tuned bearing lowers the measure at 80/100/120 km/h (re-simulated)",
            "higher damping cuts foundation vibration",
            " / ".join(
                f"{a:.3g}→{b:.3g}" for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True)
            ),
            all(b < a for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True))
            and s["tuned_within_limits"],
            "all lower, within limits",
        ),
        ours_only(
            "tuned bearing",
            f"{t['bearing_stiffness_N_per_m']:.3g} N/m, {t['bearing_damping_N_s_per_m']:.3g} N·s/m "
            f"({t['static_compression_um']:.0f} µm, ζ {t['damping_ratio_heave']:.2f})",
        ),
    ]


def x_bench_transrapid(s):
    return [
        holds(
            "one 100 km/h pass after compilation",
            "MATLAB/SIMULINK: a few minutes",
            f"{s['pass_s']:.2f} s (compile {s['compile_s']:.1f} s)",
            s["pass_s"] < 5.0,
            "< 5 s",
        ),
        ours_only(
            "against solve_ivp at matched accuracy",
            s["speedup_vs_solve_ivp"],
            "×",
            paper="solve_ivp",
        ),
    ]


def x_kimm(s):
    rows = []
    for curve in ("R60", "R180"):
        pk, rm = s["peak_yaw_acc"][curve], s["rms_yaw_acc"][curve]
        la, gap = s["rms_lateral_acc"][curve], s["max_lateral_gap_mm"][curve]
        cut = 1 - pk["with_damper"] / pk["without_damper"]
        rows += [
            holds(
                f"{curve}: the damper lowers the peak yaw acceleration",
                "clearly",
                f"{pk['without_damper']:.3g} → {pk['with_damper']:.3g} rad/s² (−{cut:.0%})",
                cut >= 0.1,
                "clearly: ≥ 10 % lower",
            ),
            holds(
                f"{curve}: the damper lowers the RMS yaw acceleration",
                "lower",
                f"{rm['without_damper']:.3g} → {rm['with_damper']:.3g} rad/s²",
                rm["with_damper"] < rm["without_damper"],
                "lower",
            ),
            holds(
                f"{curve}: RMS lateral acceleration lower with the damper",
                "markedly lower",
                f"{la['without_damper']:.3g} → {la['with_damper']:.3g} m/s² "
                f"({la['with_damper'] / la['without_damper'] - 1:+.1%})",
                la["with_damper"] < 0.9 * la["without_damper"],
                "≥ 10 % lower",
            ),
            within(
                f"{curve}: lateral gap of the bogie next to the damper (with damper)",
                "within the allowable range",
                gap["with_damper"],
                0.0,
                s["details"]["contact_limit_mm"],
                "mm",
            ),
        ]
    t = s["tuned_damper"]
    g = t["gradient_check"]
    rows += [
        holds(
            "tuning loss gradient against finite differences",
            "(our check)",
            f"max rel. error {g['max_relative_error']:.1e}",
            g["max_relative_error"] < 1e-3,
            "< 1e-3",
        ),
        holds(
            "tuned damper re-simulated within the gap limit",
            "(our tuning)",
            f"c {t['damper_c']:.3g} N·s/m, F_max {t['damper_force_max']:.3g} N; max gap "
            f"{t['resimulated']['max_lateral_gap_any_bogie_mm']:.2f} mm ≤ {t['gap_limit_mm']:.2f}",
            t["resimulated"]["within_gap_limit"],
            "re-simulated",
        ),
    ]
    return rows


def x_bench_freqresp(s):
    return [
        ours_only(
            "frequency responses vs a python-control loop",
            s["speedup_vs_control"],
            "×",
            paper="python-control loop",
        )
    ]


def x_bench_sweep(s):
    return [
        ours_only(
            "linear time-domain batch vs solve_ivp",
            s["speedup_linear"],
            "×",
            paper="solve_ivp loop",
        ),
        ours_only(
            "nonlinear time-domain batch vs solve_ivp",
            s["speedup_nonlinear"],
            "×",
            paper="solve_ivp loop",
        ),
    ]


STUDIES: list[Study] = [
    Study("ga_urban_maglev_ride", "ga", "reproduction", x_ga_ride),
    Study("ga_takeoff_stability", "ga", "reproduction", x_takeoff),
    Study("ga_six_dof_ride", "ga", "reproduction", x_six_dof),
    Study("speed_roughness_sweep", "ga", "sweep", x_sweep),
    Study(
        "tune_secondary_suspension",
        "ga",
        "tuning",
        x_tune_secondary,
        smoke_by_default="the default adds a time-domain tuning over four seed sets (about 7 min "
        "on 2 cores); smoke keeps the frequency-domain tuning against the grids",
    ),
    Study("nagai_active_suspension", "nagai", "reproduction", x_nagai),
    Study("ems_switch_resonance", "ems_switch", "reproduction", x_ems_resonance),
    Study(
        "ems_switch_contact_speed",
        "ems_switch",
        "reproduction",
        x_ems_contact,
        args=("--no-progress",),
    ),
    Study("transrapid_girder_transfer", "transrapid", "reproduction", x_transrapid_transfer),
    Study(
        "tune_bearing_damping",
        "transrapid",
        "tuning",
        x_tune_bearing,
        smoke_by_default="the full tuning takes about 8 min on 2 cores (two smoke steps check "
        "that it runs and that its gradient matches finite differences)",
    ),
    Study("bench_transrapid", "transrapid", "benchmark", x_bench_transrapid),
    Study("kimm_yaw_damper_curving", "kimm", "reproduction", x_kimm, args=("--no-progress",)),
    Study(
        "bench_freqresp",
        "tools",
        "benchmark",
        x_bench_freqresp,
        smoke_by_default="the full 10 000 × 2 000 benchmark takes about 70 s; the README quotes it",
    ),
    Study("bench_sweep", "tools", "benchmark", x_bench_sweep),
]


# ---------------------------------------------------------------------------------------------
# running


@dataclass
class Outcome:
    study: Study
    mode: str
    ok: bool = False
    seconds: float = 0.0
    error: str = ""
    rows: list[Row] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    log: Path | None = None


def _stream(proc, log_file, echo: bool):
    for line in proc.stdout:
        log_file.write(line)
        log_file.flush()
        if echo:
            print("    │ " + line.rstrip("\n"), flush=True)


def run_study(st: Study, out_root: Path, smoke: bool, echo: bool) -> Outcome:
    mode = "smoke" if smoke or st.smoke_by_default else "default"
    out = out_root / st.name
    out.mkdir(parents=True, exist_ok=True)
    log = out / "run.log"
    cmd = [sys.executable, str(HERE / f"{st.name}.py"), "--out", str(out), *st.args]
    if mode == "smoke":
        cmd.append("--smoke")
    res = Outcome(st, mode, log=log)
    t0 = time.perf_counter()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    try:
        with open(log, "w") as fh:
            fh.write("$ " + " ".join(cmd) + "\n")
            proc = subprocess.Popen(
                cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
            )
            reader = threading.Thread(target=_stream, args=(proc, fh, echo), daemon=True)
            reader.start()
            try:
                rc = proc.wait(timeout=st.timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = None
            reader.join(timeout=10)
    except OSError as e:
        res.error = f"could not start: {e}"
        return res
    res.seconds = time.perf_counter() - t0
    if rc is None:
        res.error = f"timed out after {st.timeout_s:.0f} s"
    elif rc != 0:
        res.error = f"exit code {rc}: " + _tail(log)
    else:
        res.ok = True
    collect(res, out)
    return res


def _tail(log: Path, n=12) -> str:
    try:
        return "\n".join(log.read_text().splitlines()[-n:])
    except OSError:
        return ""


def collect(res: Outcome, out: Path) -> None:
    """Read the study's summary.json into report rows (a failure to read is a study failure)."""
    res.figures = sorted(out.glob("*.png"))
    path = out / "summary.json"
    if not path.exists():
        if res.ok:
            res.ok, res.error = False, "no summary.json written"
        return
    try:
        summary = json.loads(path.read_text())
        res.rows = res.study.extract(summary)
        if "smoke" in summary:  # the mode the summary was written in
            res.mode = "smoke" if summary["smoke"] else "default"
    except Exception as e:  # noqa: BLE001 - any unreadable summary is reported, not raised
        res.ok = False
        res.error = (res.error + "; " if res.error else "") + f"summary unreadable: {e!r}"


# ---------------------------------------------------------------------------------------------
# the report


def _md_table(rows: list[Row]) -> list[str]:
    out = ["| quantity | paper | ours | agrees |", "| --- | --- | --- | --- |"]
    for r in rows:
        cells = [r.quantity, r.paper, r.ours, r.verdict]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return out


def write_report(outcomes: list[Outcome], out_root: Path, wall_s: float) -> tuple[Path, Path]:
    n_fail = sum(not o.ok for o in outcomes)
    rows_all = [r for o in outcomes for r in o.rows if r.agrees is not None]
    n_yes = sum(r.agrees for r in rows_all)
    head = [
        "# maglev_jax — reproductions of the source papers",
        "",
        f"{len(outcomes)} studies in {wall_s:.0f} s ({time.strftime('%Y-%m-%d %H:%M')}, "
        f"{os.cpu_count()} CPU cores); {len(outcomes) - n_fail} ran, {n_fail} failed. "
        f"{n_yes} of {len(rows_all)} compared headline results agree with the papers within the "
        "stated tolerance. Regenerate with `python studies/reproduce_all.py`.",
        "",
        "| study | paper | mode | time [s] | status |",
        "| --- | --- | --- | --- | --- |",
    ]
    for o in outcomes:
        status = "ok" if o.ok else "**FAILED**"
        head.append(
            f"| `{o.study.name}` | {o.study.paper} | {o.mode} | {o.seconds:.0f} | {status} |"
        )
    md = head + [""]
    for key, title in PAPERS.items():
        group = [o for o in outcomes if o.study.paper == key]
        if not group:
            continue
        md += [f"## {title}", ""]
        for o in group:
            md += [f"### `{o.study.name}` ({o.study.kind}, {o.mode} mode, {o.seconds:.0f} s)", ""]
            if o.study.smoke_by_default:
                md += [f"_Smoke mode: {o.study.smoke_by_default}_", ""]
            if not o.ok:
                md += ["**FAILED**: " + o.error.splitlines()[0] if o.error else "**FAILED**", ""]
                if "\n" in o.error:
                    md += ["```", *o.error.splitlines()[1:], "```", ""]
            if o.rows:
                md += _md_table(o.rows) + [""]
            for fig in o.figures:
                rel_path = fig.relative_to(out_root)
                md += [f"![{fig.stem}]({rel_path.as_posix()})", ""]
    md_path = out_root / "REPORT.md"
    md_path.write_text("\n".join(md) + "\n")
    html_path = out_root / "report.html"
    html_path.write_text(_html(outcomes, out_root, head[2]))
    return md_path, html_path


def _html(outcomes, out_root: Path, lead: str) -> str:
    e = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>maglev_jax report</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "text-align:left;vertical-align:top}.yes{background:#e4f6e4}.no{background:#fbe3e3}"
        "img{max-width:100%;border:1px solid #ddd;margin:.5em 0}.fail{color:#b00;font-weight:bold}"
        "</style></head><body>",
        "<h1>maglev_jax — reproductions of the source papers</h1>",
        f"<p>{e(lead)}</p><table><tr><th>study</th><th>mode</th><th>time [s]</th>"
        "<th>status</th></tr>",
    ]
    for o in outcomes:
        status = "ok" if o.ok else "<span class='fail'>FAILED</span>"
        parts.append(
            f"<tr><td>{e(o.study.name)}</td><td>{o.mode}</td>"
            f"<td>{o.seconds:.0f}</td><td>{status}</td></tr>"
        )
    parts.append("</table>")
    for key, title in PAPERS.items():
        group = [o for o in outcomes if o.study.paper == key]
        if not group:
            continue
        parts.append(f"<h2>{e(title)}</h2>")
        for o in group:
            parts.append(
                f"<h3>{e(o.study.name)} ({o.study.kind}, {o.mode} mode, {o.seconds:.0f} s)</h3>"
            )
            if o.study.smoke_by_default:
                parts.append(f"<p><em>Smoke mode: {e(o.study.smoke_by_default)}</em></p>")
            if not o.ok:
                parts.append(f"<pre class='fail'>FAILED: {e(o.error)}</pre>")
            if o.rows:
                parts.append(
                    "<table><tr><th>quantity</th><th>paper</th><th>ours</th><th>agrees</th></tr>"
                )
                for r in o.rows:
                    cls = "" if r.agrees is None else ("yes" if r.agrees else "no")
                    parts.append(
                        f"<tr class='{cls}'><td>{e(r.quantity)}</td><td>{e(r.paper)}</td>"
                        f"<td>{e(r.ours)}</td><td>{e(r.verdict)}</td></tr>"
                    )
                parts.append("</table>")
            for fig in o.figures:
                src = fig.relative_to(out_root).as_posix()
                parts.append(f"<a href='{e(src)}'><img src='{e(src)}' alt='{e(fig.stem)}'></a>")
    parts.append("</body></html>")
    return "\n".join(parts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("results"),
        help="results folder: results/<study>/ and REPORT.md (default results/)",
    )
    ap.add_argument("--smoke", action="store_true", help="run every study in smoke mode")
    ap.add_argument("--only", nargs="+", metavar="STUDY", help="run only these studies")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="do not run; rebuild the report from the summaries in --out",
    )
    ap.add_argument("--quiet", action="store_true", help="do not echo the studies' output")
    args = ap.parse_args(argv)
    names = {s.name for s in STUDIES}
    if args.only:
        unknown = sorted(set(args.only) - names)
        if unknown:
            ap.error(f"--only: unknown studies {unknown}; choose from {sorted(names)}")
    todo = [s for s in STUDIES if not args.only or s.name in args.only]
    out_root = args.out.resolve()
    out_root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    outcomes = []
    for k, st in enumerate(todo, 1):
        if args.report_only:
            res = Outcome(st, "smoke" if args.smoke or st.smoke_by_default else "default", ok=True)
            collect(res, out_root / st.name)
            outcomes.append(res)
            continue
        mode = "smoke" if args.smoke or st.smoke_by_default else "default"
        print(f"[{k}/{len(todo)}] {st.name} ({mode}) …", flush=True)
        res = run_study(st, out_root, args.smoke, echo=not args.quiet)
        status = "ok" if res.ok else "FAILED: " + res.error.splitlines()[0] if res.error else "?"
        print(
            f"[{k}/{len(todo)}] {st.name}: {status} in {res.seconds:.0f} s "
            f"(total {time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
        outcomes.append(res)
    wall = time.perf_counter() - t0
    md, html_path = write_report(outcomes, out_root, wall)
    n_fail = sum(not o.ok for o in outcomes)
    rows = [r for o in outcomes for r in o.rows if r.agrees is not None]
    print(
        f"\n{len(outcomes)} studies in {wall:.0f} s: {len(outcomes) - n_fail} ok, {n_fail} failed;"
        f" {sum(r.agrees for r in rows)}/{len(rows)} headline comparisons agree"
    )
    print(f"wrote {md} and {html_path}")
    return {"outcomes": outcomes, "failed": n_fail, "wall_s": wall, "report": str(md)}


if __name__ == "__main__":
    sys.exit(1 if main()["failed"] else 0)
