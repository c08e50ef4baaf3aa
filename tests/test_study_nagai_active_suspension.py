"""studies/nagai_active_suspension.py: its smoke run shows the paper's headline results, its
stability check against numpy, and its headline rows from the run and a hand-made summary."""

import json

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


@pytest.fixture(scope="module")
def nagai(tmp_path_factory):
    out = tmp_path_factory.mktemp("nagai")
    load_study("nagai_active_suspension").main(["--smoke", "--out", str(out), "--no-progress"])
    return out, json.loads((out / "summary.json").read_text())


def test_nagai_headline_results(nagai):
    """docs/PAPERS.md §2: lab overshoot about 85 % -> under 25 %, shorter settling; PSD cut around
    the resonances that grows with H and a rise at high frequency; the common fixed point at
    √(k1/m1); MLU001 undershoot growing with H; gap peak smallest near α = 2.5 and ride comfort
    improving with α; every closed loop stable; the tuned design feasible and better."""
    out, s = nagai
    for name in ("step_responses", "psd", "mass_ratio", "tuning"):
        assert (out / f"nagai_{name}.png").stat().st_size > 30_000
    assert 80.0 < s["overshoot_passive"] < 90.0
    assert s["overshoot_active"] < 25.0
    assert s["settling_reduction"] > 0.25
    assert all(r > 5.0 for r in s["psd_peak_reduction"].values())
    assert all(r > 10.0 for r in s["psd_ratio_at_10hz"].values())  # the high-frequency rise
    scan = s["psd_h_scan"]
    assert scan["peak_reduction_grows_with_H_to_max"] and scan["peak_reduction_rises_to_H"] > 1e12
    fp = s["fixed_point"]
    np.testing.assert_allclose(s["fixed_point_hz"], fp["predicted_hz"], rtol=5e-3)
    assert fp["spread_at_f1_rel"] < 1e-9
    steps = s["mlu001_steps"]
    under = [
        steps[f"mlu_H{H:.1e}"]["carbody"]["undershoot_pct"] for H in (0.5e14, 1e14, 5e14, 1e15)
    ]
    over = [steps[f"mlu_H{H:.1e}"]["carbody"]["overshoot_pct"] for H in (0.5e14, 1e14, 5e14, 1e15)]
    assert np.all(np.diff(under) > 0) and np.all(np.diff(over) < 0) and under[0] > 10.0
    m = s["mass_ratio_trend"]
    assert 1.5 <= m["alpha_min_gap_peak"] <= 3.0
    assert m["wk_rms_falls_with_alpha"] and m["rise_time_grows_with_alpha"]
    assert np.all(np.diff(m["gap_tf_peak_hz"]) <= 0)  # high ratios move the gap peak left
    assert s["unstable_designs"] == [] and all(v["stable"] for v in s["stability"].values())
    tu = s["tuned_design"]
    assert tu["stable"] and tu["gap_3sigma_mm"] <= tu["gap_limit_mm"] * (1 + 1e-6)
    assert tu["wk_rms"] < s["designs_300kmh"]["mlu_passive"]["wk_rms"]
    assert tu["wk_rms"] <= s["tuning_grid_best"]["wk_rms"] * (1 + 1e-3)


def test_nagai_stability_check_flags_unstable_loop():
    """The study's pole check against numpy on a destabilising gain (positive car-body velocity
    feedback on the MLU001)."""
    from maglev_jax.models import active_heave as ah

    mod = load_study("nagai_active_suspension")
    p = ah.Params.mlu001()
    K = np.array([[0.0, 0.0, 0.0, -3e8, 0.0]])  # u = +3e8·ẋ2 [Pa per m/s]: negative damping
    cl = ah.closed_loop(p, K)
    st = mod.stability(cl)
    ref = np.linalg.eigvals(np.asarray(cl.A))
    assert st["stable"] is bool(np.all(ref.real < 0)) is False
    np.testing.assert_allclose(st["max_real_pole"], ref.real.max(), rtol=1e-9)
    assert mod.stability(ah.closed_loop(p, ah.lqr_gain(p, 1e14)))["stable"]


def _nagai_summary():
    step = {"undershoot_pct": 0.0, "overshoot_pct": 96.0}
    return {
        "overshoot_passive": 84.5,
        "overshoot_active": 15.8,
        "settling_reduction": 0.888,
        "lab": {"passive_truck": {"overshoot_pct": 47.8}, "active_truck": {"overshoot_pct": 33.0}},
        "mlu001_steps": {
            "mlu_passive": {"carbody": step},
            **{
                f"mlu_H{h}": {"carbody": {"undershoot_pct": u, "overshoot_pct": o}}
                for h, u, o in (("5e13", 32.0, 43.0), ("1e14", 33.0, 42.0), ("5e14", 34.0, 41.0))
            },
        },
        "psd_peak_reduction": {"5e13": 14.04, "1e14": 14.05, "5e14": 14.03},
        "psd_ratio_at_10hz": {"5e13": 300.0},
        "fixed_point_hz": 2.0550,
        "fixed_point": {"predicted_hz": 2.0547, "spread_at_f1_rel": 1e-16},
        "mass_ratio_trend": {
            "alpha": [0.5, 2.0, 5.0],
            "alpha_min_gap_peak": 2.0,
            "gap_settling_s": [1.0, 1.4, 2.1],
            "wk_rms": [1.75, 0.47, 0.17],
            "wk_rms_falls_with_alpha": True,
        },
        "tuned_design": {"wk_rms": 0.1, "gap_3sigma_mm": 20.0},
    }


def test_nagai_rows():
    rows = {r.quantity: r for r in load_study("nagai_active_suspension").headline(_nagai_summary())}
    fp = rows["fixed point of all PSD curves at √(k1/m1)/2π"]
    assert fp.kind == study.OWN_CHECK and fp.agrees and not fp.counted
    truck = rows["truck overshoot almost the same active as passive"]
    assert truck.kind == study.REPRODUCED and truck.agrees is False and "47.8 → 33 %" in truck.ours
    assert rows["… and more with larger H (Table 3's H)"].agrees is False  # 14.04 → 14.05 → 14.03
    assert rows["gap settling falls with mass ratio up to 2.5, then rises"].agrees is False
    assert rows["settling-time reduction"].agrees is False  # 89 % against 25 ± 5 %
    assert rows["lab model car-body overshoot, passive"].agrees  # 84.5 within 85 ± 5


def test_nagai_headline_rows_of_the_run(nagai):
    _, s = nagai
    rows = load_study("nagai_active_suspension").headline(s)
    assert len(rows) == 13 and all(r.kind in study.KINDS for r in rows)
    assert study.tally(rows)["reproduced"] == 11
