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
or not), and says "yes" or "no" with the measured difference. A band around a number of a paper
follows the precision the paper gives it: ± one unit of its last printed digit (± 0.1 mm for
"±1.2 mm", ± 1 mm for "±4 mm"), or the step it rounds to where that is coarser (± 5 % points for
"85 %"); "an order of magnitude" is read as 10× within a factor 2.

Each row declares its kind, and only one kind is counted:

* *reproduced* — an independent prediction of a number or statement of the paper: the headline
  "N of M reproduced results agree" counts these rows only;
* *calibrated* — a model parameter was set from this very number (or the number is read off a
  curve fitted to it): shown with its fit residual, listed apart, never counted as agreement;
  the row's note says which parameter was fitted and where that is documented;
* *own check* — an internal consistency check (time against frequency domain, autodiff against
  finite differences, our model's own analytic value, a benchmark, our own tuning): pass/fail;
* *reported* — a number of ours with no paper value and no test.

Usage::

    python studies/reproduce_all.py                 # everything (about 13 min on 2 cores)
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
# rows of the report: paper value, ours, agreement (computed from the stated tolerance), kind

#: An independent prediction of the paper's number or statement: counted in the headline.
REPRODUCED = "reproduced"
#: A model parameter was set from this very number (or the number is read off a curve that was
#: fitted to it): shown with its fit residual, never counted as agreement.
CALIBRATED = "calibrated"
#: An internal consistency check (time against frequency domain, autodiff against finite
#: differences, a benchmark, our own tuning): pass or fail, not an agreement with a paper.
OWN_CHECK = "own check"
#: A number of ours shown for information: no paper value and no test.
REPORTED = "reported"
KINDS = (REPRODUCED, CALIBRATED, OWN_CHECK, REPORTED)
KIND_MEANING = {
    REPRODUCED: "an independent prediction of the paper's number or statement (counted)",
    CALIBRATED: "a model parameter was set from this number: shown, not counted as agreement",
    OWN_CHECK: "an internal consistency check, benchmark or our own tuning (pass/fail)",
    REPORTED: "a number of ours shown for information (no paper value, no test)",
}
_WORDS = {REPRODUCED: ("yes", "no"), CALIBRATED: ("fits", "misses"), OWN_CHECK: ("pass", "fail")}


@dataclass
class Row:
    quantity: str
    paper: str
    ours: str
    agrees: bool | None  # None: reported only (no paper value to compare with)
    how: str = ""  # the tolerance or test behind "agrees"
    kind: str = REPRODUCED
    note: str = ""  # why the row has its kind (required for calibrated rows)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"row {self.quantity!r}: kind {self.kind!r} not in {KINDS}")
        if self.kind == REPORTED and self.agrees is not None:
            raise ValueError(f"row {self.quantity!r}: a reported row has no verdict")
        if self.kind == REPRODUCED and self.agrees is None:
            raise ValueError(f"row {self.quantity!r}: a reproduced row needs a verdict")
        if self.kind == CALIBRATED and not self.note:
            raise ValueError(f"row {self.quantity!r}: a calibrated row must say what was fitted")
        if self.agrees is not None:
            self.agrees = bool(self.agrees)

    @property
    def counted(self) -> bool:
        """Whether the row enters the headline count (reproduced rows only)."""
        return self.kind == REPRODUCED and self.agrees is not None

    @property
    def verdict(self) -> str:
        if self.agrees is None:
            return "—"
        yes, no = _WORDS[self.kind]
        word = yes if self.agrees else no
        if self.kind == CALIBRATED:
            word += ", not counted"
        return word + (f" ({self.how})" if self.how else "")


def _fmt(x, digits=3) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def rel(quantity, paper, ours, tol, unit="", digits=3, *, kind=REPRODUCED, note="") -> Row:
    """Agreement when |ours/paper − 1| ≤ tol."""
    d = ours / paper - 1.0
    u = f" {unit}" if unit else ""
    return Row(
        quantity,
        f"{_fmt(paper, digits)}{u}",
        f"{_fmt(ours, digits)}{u}",
        abs(d) <= tol,
        f"{d:+.0%}, tol ±{tol:.0%}",
        kind,
        note,
    )


def within(
    quantity, paper_text, ours, lo, hi, unit="", digits=3, *, basis="", kind=REPRODUCED, note=""
) -> Row:
    """Agreement when lo ≤ ours ≤ hi (the paper's value or statement as text); ``basis`` says
    where the band comes from (it is printed with the band)."""
    u = f" {unit}" if unit else ""
    ok = ours is not None and math.isfinite(ours) and lo <= ours <= hi
    sep = " to " if lo < 0 else "–"  # "-1.8 to -1.6 mm", not "-1.8–-1.6 mm"
    how = f"band {_fmt(lo)}{sep}{_fmt(hi)}{u}" + (f": {basis}" if basis else "")
    ours_text = "none" if ours is None else f"{_fmt(ours, digits)}{u}"
    return Row(quantity, paper_text, ours_text, ok, how, kind, note)


def near(quantity, paper_text, value, step, ours, unit="", digits=3, **kw) -> Row:
    """Agreement within ± ``step`` of the paper's ``value``: one unit of the last digit the paper
    prints (the precision it states its number to; the step it rounds to where that is
    coarser, e.g. 5 for "85 %")."""
    return within(
        quantity,
        paper_text,
        ours,
        value - step,
        value + step,
        unit,
        digits,
        basis=f"± {_fmt(step)}{' ' + unit if unit else ''}, the precision of the paper's number",
        **kw,
    )


def holds(quantity, paper_text, ours_text, ok: bool, how="", *, kind=REPRODUCED, note="") -> Row:
    """A qualitative statement of the paper (or a check of ours) that our numbers satisfy or
    not."""
    return Row(quantity, paper_text, ours_text, bool(ok), how, kind, note)


def check(quantity, ours_text, ok: bool, how="", *, paper="(our check)", note="") -> Row:
    """An own check: pass or fail, never counted as agreement with a paper."""
    return Row(quantity, paper, ours_text, bool(ok), how, OWN_CHECK, note)


def ours_only(quantity, ours, unit="", digits=3, paper="not given", note="") -> Row:
    u = f" {unit}" if unit else ""
    return Row(quantity, paper, f"{_fmt(ours, digits)}{u}", None, kind=REPORTED, note=note)


def tally(rows: list[Row]) -> dict:
    """The headline numbers: reproduced rows that agree of all reproduced rows; the calibrated
    rows (listed, not counted) and the own checks (passed of all)."""
    reproduced = [r for r in rows if r.counted]
    checks = [r for r in rows if r.kind == OWN_CHECK and r.agrees is not None]
    return {
        "agree": sum(r.agrees for r in reproduced),
        "reproduced": len(reproduced),
        "calibrated": [r for r in rows if r.kind == CALIBRATED],
        "checks_pass": sum(r.agrees for r in checks),
        "checks": len(checks),
        "reported": sum(r.kind == REPORTED for r in rows),
    }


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


def _speed(x) -> float | None:
    """A contact speed from a summary: None where the study found no contact in its speed range
    (written as null; older summaries wrote NaN)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def speed_text(v: float | None, v_max: float) -> str:
    """A contact speed [km/h], or "> v_max" where there is no contact up to the top speed."""
    return f"> {v_max:g} km/h (no contact in the range)" if v is None else f"{v:.1f} km/h"


def contact_speed_raised(nominal: float | None, tuned: float | None) -> bool:
    """Whether the tuning raises the contact speed (None: no contact up to the top speed): a
    tuned design without contact in the range raises it from any nominal contact speed; with no
    nominal contact in the range either, nothing is shown."""
    if nominal is None:
        return False
    return tuned is None or tuned > nominal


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

#: "an order of magnitude" (GA §3.4) read as a factor 10 within a factor 2
ORDER_OF_MAGNITUDE = (5.0, 20.0)


def x_ga_ride(s):
    half = s["wk_rms_m_s2"]["half"]["pad_averaged"]["random_walk"]
    peaks = s["peak_hz"]
    nopad = s["iso_1h_margin_without_pad_averaging"]
    lo, hi = ORDER_OF_MAGNITUDE
    rows = [
        near("secondary resonance", "~0.9 Hz (§3.3; '~1 Hz' in §3.4)", 0.9, 0.1, peaks[0], "Hz"),
        near("primary resonance", "~11 Hz (§3.3, §3.4)", 11.0, 1.0, peaks[1], "Hz"),
        within(
            "pad averaging: primary-band reduction",
            "an order of magnitude",
            s["pad_reduction_primary_band"],
            lo,
            hi,
            "×",
            basis="10× within a factor 2",
        ),
        holds(
            "pad-averaged vehicle below the ISO 1 h reduced-comfort limit",
            "well below",
            f"margin {s['iso_1h_margin']:.3g}× (power law; random walk "
            f"{s['iso_1h_margin_by_roughness']['random_walk']:.3g}×)",
            s["iso_1h_margin"] > 1.0,
            "margin > 1",
        ),
        holds(
            "without pad averaging the peak is above the ISO 1 h limit",
            "above (§3.4)",
            f"{nopad['power_law']:.3g}× (power law), {nopad['random_walk']:.3g}× (random walk) "
            "below",
            min(nopad.values()) < 1.0,
            "margin < 1 for either roughness model",
        ),
    ]
    sep = s.get("roughness_model_ratio")
    if sep is not None:
        rows.append(
            within(
                "power law over random walk, pad-averaged band RMS",
                "an order of magnitude apart (§3.4)",
                sep["geometric_mean"],
                lo,
                hi,
                "×",
                basis="geometric mean over the 1–80 Hz bands, 10× within a factor 2",
            )
        )
        rows[-1].ours += (
            f" (bands {min(sep['by_band']):.3g}–{max(sep['by_band']):.3g}×, "
            f"primary band {sep['primary_band']:.3g}×)"
        )
    rows += [
        holds(
            "full vehicle smoother than empty",
            "yes",
            _fmt(s["full_smoother_than_empty"]),
            s["full_smoother_than_empty"],
            "every 1–80 Hz band",
        ),
        ours_only("Wk RMS, half load, pad-averaged (random walk)", half, "m/s²"),
    ]
    return rows


def x_sweep(s):
    return [
        check(
            "time domain agrees with the frequency domain",
            f"{100 * s['fraction_within_3_se']:.0f} % of speeds within 3 SE",
            s["fraction_within_3_se"] >= 0.75,
            "≥ 75 % of speeds within 3 SE",
        ),
        ours_only("cases", s["cases"]),
        ours_only("cases per second", s["cases_per_s"], "1/s"),
    ]


def x_tune_secondary(s):
    return [
        check(
            "gradient tuning beats the paper's k2, c2 (Wk RMS, 10–45 m/s)",
            f"tuned {s['loss_tuned']:.4g} m/s² against the paper design's {s['loss_paper']:.4g}",
            s["loss_tuned"] < s["loss_paper"] and s["constraints_hold"],
            "lower, constraints hold",
            paper="(our tuning)",
        ),
        check(
            "gradient tuning against a grid search",
            f"{s['loss_tuned']:.4g} with {s['evals_gradient']} evaluations vs grid best "
            f"{s['loss_grid_best']:.4g} with {s['evals_grid']}",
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
            _mono(red, increasing=True),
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
            min(under) > 5.0 and _mono(under, True) and _mono(over, False),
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


def x_takeoff(s):
    e = s["energy_balance"]["b0"]
    by_gap = s.get("liftoff_s_vs_wheel_gap", {})
    return [
        near(
            "lift-off time",
            f"about {s['paper_liftoff_s']:g} s",
            s["paper_liftoff_s"],
            0.1,
            s["liftoff_s"],
            "s",
            note="wheel clearance 5 mm assumed (not in the paper); "
            + ", ".join(f"{k}: {v:.2f} s" for k, v in by_gap.items()),
        ),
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
        check(
            "Hurwitz stability map confirmed by simulation",
            f"{len(s['stability_checks'])} checks",
            s["checks_agree"],
            "all agree",
        ),
        ours_only("critical motor damping at 9 m/s", s["critical_b_at_9mps"], "N·s/m"),
        ours_only("energy: thrust work (b = 0)", e["work_thrust"], "J"),
    ]


_SIX_DOF_NOTE = (
    "of the two readings of GA §5.3's masses, the car-body base rides on the frame "
    "(models.eds_rigid6dof, base='frame') because that one gives the paper's 1 Hz and 30 %"
)


def x_six_dof(s):
    f = s["secondary_frequencies_hz"]
    z = s["secondary_damping_ratio"]
    m = s["iso_1h_reduced_comfort_margin"]
    return [
        rel(
            "secondary bounce frequency",
            1.0,
            f["bounce"],
            0.1,
            "Hz",
            kind=CALIBRATED,
            note=_SIX_DOF_NOTE,
        ),
        rel(
            "secondary bounce damping ratio",
            0.30,
            z["bounce"],
            0.1,
            kind=CALIBRATED,
            note=_SIX_DOF_NOTE,
        ),
        holds(
            "cruise at 20 m/s is stable",
            "no instabilities in any dof",
            f"max Re λ {s['max_real_pole_1_s']:.3g} 1/s",
            s["stable"],
            "Re λ < 0",
            note="with b = 20 000 N·s/m and the assumed 1.2 m car-body height",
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
    v_swing = max(s["vertical_gap_swing_mm_per_bogie"])
    return [
        near(
            "long-span static deflection",
            "about −1.7 mm",
            -1.7,
            0.1,
            s["static_long_span_mid_mm"],
            "mm",
        ),
        near(
            "long span 1st vertical resonance swing",
            "±2.2 mm",
            2.2,
            0.1,
            v1["dynamic_amplitude_mm"],
            "mm",
        ),
        ours_only(
            "  … its coupled damping / F/(2ζk) prediction",
            f"ζ {v1['coupled_damping_ratio']:.3f} (bare {v1['bare_damping_ratio']:.3f}); "
            f"{v1['steady_resonance_coupled_mm']:.2f} mm",
        ),
        near(
            "long span 1st lateral resonance swing",
            "±3.5 mm",
            3.5,
            0.1,
            l1["dynamic_amplitude_mm"],
            "mm",
        ),
        near(
            "vertical gap swing about 8 mm (largest bogie)",
            "±1.2 mm",
            1.2,
            0.1,
            v_swing,
            "mm",
        ),
        ours_only("vertical gap during the sweep (min–max)", f"{vg['min']:.2f}–{vg['max']:.2f} mm"),
        near("largest lateral gap swing of a bogie", "±4 mm", 4.0, 1.0, lat, "mm"),
        holds(
            "levitation holds through resonance",
            "holds",
            _fmt(s["levitation_holds"]),
            s["levitation_holds"],
            "no contact event",
        ),
    ]


_EMS_FIT_NOTE = (
    "the pole width w_m (and k_y of the air springs) were fitted in least squares "
    "to the measured 6.4, 9.8, 18.6 mm at 5, 15, 25 km/h (models.ems_switch."
    "CALIBRATED_POLE_WIDTH)"
)


def x_ems_contact(s):
    sp = s["speeds_kmh"]
    mx = s["max_lateral_gap_mm"]
    v_max = max(sp)
    vc = _speed(s.get("contact_speed_kmh"))
    vt = _speed(s.get("contact_speed_tuned_kmh"))
    rows = [
        within(
            "contact speed (13.5 mm lateral gap)",
            "about 18 km/h",
            vc,
            17.0,
            19.0,
            "km/h",
            basis="± 1 km/h, the precision of the paper's number",
            kind=CALIBRATED,
            note=_EMS_FIT_NOTE + "; the contact speed is read off that fitted curve",
        ),
        holds(
            "maximum lateral gap grows with speed",
            "roughly linearly",
            " → ".join(f"{x:.1f}" for x in mx) + f" mm (r = {_pearson(sp, mx):.2f})",
            len(mx) > 2 and _pearson(sp, mx) >= 0.9,
            "linear correlation r ≥ 0.9 over ≥ 3 speeds",
            kind=CALIBRATED,
            note=_EMS_FIT_NOTE + "; the curve's trend follows the three fitted points",
        ),
    ]
    rows[0].ours = speed_text(vc, v_max)
    for k, v in s.get("paper_measured_mm", {}).items():
        if float(k) in sp:
            rows.append(
                rel(
                    f"max lateral gap at {k} km/h (measured)",
                    v,
                    mx[sp.index(float(k))],
                    0.3,
                    "mm",
                    kind=CALIBRATED,
                    note=_EMS_FIT_NOTE,
                )
            )
    rows.append(
        check(
            "tuned air springs raise the contact-free speed",
            f"{speed_text(vc, v_max)} → {speed_text(vt, v_max)}",
            contact_speed_raised(vc, vt),
            "re-simulated: higher, or no contact up to the top speed",
            paper="(our tuning)",
        )
    )
    g = s["gradient_at_20kmh"]
    for name, fd in g["grad_fd"].items():
        ad = g["grad"][name]
        rows.append(
            check(
                f"gradient d(max gap)/d{name}: autodiff against finite differences",
                f"{ad:.4g} / {fd:.4g}",
                fd != 0 and abs(ad / fd - 1) <= 0.05,
                "within 5 %",
            )
        )
    return rows


_TRANSRAPID_FIT_NOTE = (
    "the 60 t middle-section mass (sets the bearing stiffness from the 40 µm "
    "compression) and the bearing offset 4.25 m were chosen to give 63 and 100 Hz "
    "(guideway.girders, models.transrapid_vertical)"
)


def x_transrapid_transfer(s):
    e = s["eigenfrequencies_hz"]
    rows = [
        rel(
            "rigid girder heave eigenfrequency",
            63.0,
            e["heave"],
            0.02,
            "Hz",
            kind=CALIBRATED,
            note=_TRANSRAPID_FIT_NOTE,
        ),
        rel(
            "rigid girder pitch eigenfrequency",
            100.0,
            e["pitch"],
            0.02,
            "Hz",
            kind=CALIBRATED,
            note=_TRANSRAPID_FIT_NOTE,
        ),
    ]
    worst = {k: 0.0 for k in ("magnet", "pole", "slot")}
    for by_speed in s["peak_rel_error"].values():
        for k, v in by_speed.items():
            worst[k] = max(worst[k], abs(v))
    for k in ("magnet", "pole"):
        rows.append(
            check(
                f"spectral peaks at v/λ of the {k} period (80, 100, 120 km/h)",
                f"worst {worst[k]:.2%} off",
                worst[k] <= 0.02,
                "within 2 %",
                paper="at v/λ",
                note="against our own λ (magnet length and pole pitch assumed, not in the "
                "paper): the excitation's kinematics and our peak finder",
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
    for soft in s.get("bearing_stiffness_study", []):
        if soft["stiffness_factor"] >= 1.0:
            continue
        f0, f1 = soft["nominal"]["force_pole_N"], soft["force_pole_N"]
        m0, m1 = soft["nominal"]["torque_pole_Nm"], soft["torque_pole_Nm"]
        rows.append(
            holds(
                f"softer bearing (k×{soft['stiffness_factor']:g}): pole-period amplitudes",
                "slightly larger (§5.4)",
                f"force {f0:.3g} → {f1:.3g} N ({f1 / f0 - 1:+.0%}), torque {m0:.3g} → "
                f"{m1:.3g} N·m ({m1 / m0 - 1:+.0%})",
                all(1.0 < b / a <= 1.5 for a, b in ((f0, f1), (m0, m1))),
                "force and torque larger, by at most 50 %",
            )
        )
    rows.append(ours_only("foundation force peak / F0", s["foundation_force_max_over_F0"]))
    return rows


def x_tune_bearing(s):
    g = s["gradient"]
    t = s["tuned"]
    v = s["verification"]
    rows = [
        check(
            "gradient of the pole-band foundation measure against finite differences",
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
        check(
            "tuned bearing lowers the measure at 80/100/120 km/h (re-simulated)",
            " / ".join(
                f"{a:.3g}→{b:.3g}" for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True)
            ),
            all(b < a for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True))
            and s["tuned_within_limits"],
            "all lower, within limits",
            paper="(our tuning)",
        ),
        ours_only(
            "tuned bearing",
            f"{t['bearing_stiffness_N_per_m']:.3g} N/m, {t['bearing_damping_N_s_per_m']:.3g} N·s/m "
            f"({t['static_compression_um']:.0f} µm, ζ {t['damping_ratio_heave']:.2f})",
        ),
    ]


def x_bench_transrapid(s):
    return [
        check(
            "one 100 km/h pass after compilation",
            f"{s['pass_s']:.2f} s (compile {s['compile_s']:.1f} s)",
            s["pass_s"] < 5.0,
            "< 5 s",
            paper="MATLAB/SIMULINK: a few minutes",
            note="a benchmark on this machine, not a result of the paper's model",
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
        limit = s["details"]["contact_limit_mm"]
        rows += [
            holds(
                f"{curve}: the damper lowers the peak yaw acceleration",
                "clearly",
                f"{pk['without_damper']:.3g} → {pk['with_damper']:.3g} rad/s² (−{cut:.0%})",
                cut >= 0.1,
                "clearly: ≥ 10 % lower",
                note="the preset damper (3e5 N·s/m, 20 kN) is assumed: the paper gives its "
                "curve only as a figure",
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
            holds(
                f"{curve}: lateral gap of the bogie next to the damper, with and without it",
                "within the allowable range",
                f"{gap['without_damper']:.3g} / {gap['with_damper']:.3g} mm",
                0.0 <= max(gap["with_damper"], gap["without_damper"]) <= limit,
                f"both ≤ the {limit:g} mm contact limit",
            ),
        ]
    t = s["tuned_damper"]
    g = t["gradient_check"]
    rows += [
        check(
            "tuning loss gradient against finite differences",
            f"max rel. error {g['max_relative_error']:.1e}",
            g["max_relative_error"] < 1e-3,
            "< 1e-3",
        ),
        check(
            "tuned damper re-simulated within the gap limit",
            f"c {t['damper_c']:.3g} N·s/m, F_max {t['damper_force_max']:.3g} N; max gap "
            f"{t['resimulated']['max_lateral_gap_any_bogie_mm']:.2f} mm ≤ {t['gap_limit_mm']:.2f}",
            t["resimulated"]["within_gap_limit"],
            "re-simulated",
            paper="(our tuning)",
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


COLUMNS = ("quantity", "kind", "paper", "ours", "agrees", "note")


def _cells(r: Row) -> list[str]:
    return [r.quantity, r.kind, r.paper, r.ours, r.verdict, r.note]


def _md_table(rows: list[Row]) -> list[str]:
    out = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    for r in rows:
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in _cells(r)) + " |")
    return out


def headline(outcomes: list[Outcome]) -> str:
    """The report's lead sentence: the count of reproduced rows that agree (only those), with
    the calibrated rows, own checks and failures said apart."""
    n_fail = sum(not o.ok for o in outcomes)
    t = tally([r for o in outcomes for r in o.rows])
    return (
        f"{len(outcomes) - n_fail} of {len(outcomes)} studies ran, {n_fail} failed. "
        f"{t['agree']} of {t['reproduced']} reproduced results agree with the papers within the "
        f"tolerance each row states. Not counted: {len(t['calibrated'])} calibrated rows (a model "
        "parameter was set from the paper's number; listed below), "
        f"{t['checks']} own checks ({t['checks_pass']} pass) and {t['reported']} reported numbers."
    )


def _calibrated(outcomes: list[Outcome]) -> list[tuple[Outcome, Row]]:
    return [(o, r) for o in outcomes for r in o.rows if r.kind == CALIBRATED]


def write_report(outcomes: list[Outcome], out_root: Path, wall_s: float) -> tuple[Path, Path]:
    lead = headline(outcomes)
    head = [
        "# maglev_jax — reproductions of the source papers",
        "",
        f"**{lead}**",
        "",
        f"{len(outcomes)} studies in {wall_s:.0f} s ({time.strftime('%Y-%m-%d %H:%M')}, "
        f"{os.cpu_count()} CPU cores). Regenerate with `python studies/reproduce_all.py`.",
        "",
        "Each row declares its kind:",
        "",
        *(f"- *{k}*: {v}" for k, v in KIND_MEANING.items()),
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
    cal = _calibrated(outcomes)
    if cal:
        md += ["## Calibrated rows (shown, not counted as agreement)", ""]
        md += ["| study | quantity | paper | ours | fit | why |", "|" + " --- |" * 6]
        for o, r in cal:
            cells = [f"`{o.study.name}`", r.quantity, r.paper, r.ours, r.verdict, r.note]
            md.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        md += [""]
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
    html_path.write_text(_html(outcomes, out_root, lead, head[4]))
    return md_path, html_path


def _row_class(r: Row) -> str:
    if r.agrees is None:
        return r.kind.replace(" ", "-")
    if r.kind == REPRODUCED:
        return "yes" if r.agrees else "no"
    return r.kind.replace(" ", "-") + (" pass" if r.agrees else " fail-row")


def _html(outcomes, out_root: Path, lead: str, when: str = "") -> str:
    e = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>maglev_jax report</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "text-align:left;vertical-align:top}.yes{background:#e4f6e4}.no{background:#fbe3e3}"
        ".calibrated{background:#eeeeee;color:#444;font-style:italic}"
        ".own-check.pass{background:#e6eef8}.own-check.fail-row{background:#f8ece0}"
        ".lead{font-size:1.15em;font-weight:bold}"
        "img{max-width:100%;border:1px solid #ddd;margin:.5em 0}.fail{color:#b00;font-weight:bold}"
        "</style></head><body>",
        "<h1>maglev_jax — reproductions of the source papers</h1>",
        f"<p class='lead'>{e(lead)}</p><p>{e(when)}</p><ul>",
        *(f"<li><em>{e(k)}</em>: {e(v)}</li>" for k, v in KIND_MEANING.items()),
        "</ul><table><tr><th>study</th><th>mode</th><th>time [s]</th><th>status</th></tr>",
    ]
    for o in outcomes:
        status = "ok" if o.ok else "<span class='fail'>FAILED</span>"
        parts.append(
            f"<tr><td>{e(o.study.name)}</td><td>{o.mode}</td>"
            f"<td>{o.seconds:.0f}</td><td>{status}</td></tr>"
        )
    parts.append("</table>")
    cal = _calibrated(outcomes)
    if cal:
        heads = ("study", "quantity", "paper", "ours", "fit", "why")
        parts.append(
            "<h2>Calibrated rows (shown, not counted as agreement)</h2><table><tr>"
            + "".join(f"<th>{c}</th>" for c in heads)
            + "</tr>"
        )
        for o, r in cal:
            cells = (o.study.name, r.quantity, r.paper, r.ours, r.verdict, r.note)
            parts.append(
                "<tr class='calibrated'>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>"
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
                parts.append("<table><tr>" + "".join(f"<th>{c}</th>" for c in COLUMNS) + "</tr>")
                for r in o.rows:
                    parts.append(
                        f"<tr class='{_row_class(r)}'>"
                        + "".join(f"<td>{e(c)}</td>" for c in _cells(r))
                        + "</tr>"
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
    t = tally([r for o in outcomes for r in o.rows])
    print(f"\n{len(outcomes)} studies in {wall:.0f} s. {headline(outcomes)}")
    print(f"wrote {md} and {html_path}")
    return {
        "outcomes": outcomes,
        "failed": n_fail,
        "wall_s": wall,
        "report": str(md),
        "tally": t,
    }


if __name__ == "__main__":
    sys.exit(1 if main()["failed"] else 0)
