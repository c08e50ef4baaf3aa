"""studies/nagai_active_suspension.py: its smoke run shows the paper's headline results for the
ideal LQR and the controller as built, the Table 3 fit, its stability check against numpy, and
its headline rows from the run and from a hand-made summary."""

import json

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study

H_KEYS = [f"{H:.1e}" for H in (0.5e14, 1e14, 5e14, 1e15)]


@pytest.fixture(scope="module")
def nagai(tmp_path_factory):
    out = tmp_path_factory.mktemp("nagai")
    load_study("nagai_active_suspension").main(["--smoke", "--out", str(out), "--no-progress"])
    return out, json.loads((out / "summary.json").read_text())


def test_nagai_figures_and_required_keys(nagai):
    out, s = nagai
    for name in ("table3", "step_responses", "lab_psd", "psd", "mass_ratio", "tuning"):
        assert (out / f"nagai_{name}.png").stat().st_size > 30_000
    for key in ("settling_reduction_pct_as_built", "psd_reduction_by_H_as_built",
                "gap_settling_by_alpha_as_built", "table3_gains_paper", "table3_gains_ours",
                "H_scale"):  # fmt: skip
        assert key in s


def test_nagai_table3_fit(nagai):
    """The fitted H scale and μ bring all 19 legible gains within ×1.5 (RMS) with equal signs;
    the illegible entry stays out (NaN in the paper's table, a number in ours)."""
    _, s = nagai
    fit = s["table3_fit"]
    paper, ours = np.array(s["table3_gains_paper"], float), np.array(s["table3_gains_ours"])
    assert paper.shape == ours.shape == (5, 4) and np.isnan(paper[0, 1]) and np.isfinite(ours).all()
    legible = np.isfinite(paper)
    r = np.log(np.abs(ours[legible] / paper[legible]))
    np.testing.assert_allclose(np.sqrt(np.mean(r**2)), fit["rms_log_error"], rtol=1e-9)
    assert fit["rms_factor"] < 1.5 and fit["signs_agree"]
    assert 1e-5 < s["H_scale"] < 1e-1  # the paper's H is not ours in Pa²/J


def test_nagai_headline_results(nagai):
    """docs/PAPERS.md §2 under both controllers: the lab car's passive overshoot; the MLU001 PSD
    cut around the resonances growing with H (at the Table 3 scale) with the high-frequency rise;
    the fixed point at √(k1/m1) for the ideal LQR; ride improving with α; every loop stable;
    the tuned designs feasible and better than passive."""
    _, s = nagai
    assert 80.0 < s["overshoot_passive"] < 90.0
    lab = s["lab"]
    # sampling and delay alone barely change the ideal step; the integrated velocities do: they
    # slow the settling and make the step's phase within the period matter
    exact = lab["sampled_exact_velocity"]["carbody"]
    assert abs(exact["overshoot_pct"] - s["overshoot_active"]) < 5.0
    assert lab["as_built_unsaturated"]["carbody"]["settling_time_s"] > 2 * exact["settling_time_s"]
    lo, hi = lab["as_built"]["carbody_range"]["overshoot_pct"]
    assert hi - lo > 20.0 and lo <= s["overshoot_as_built"] <= hi
    for key in ("psd_peak_reduction", "psd_reduction_by_H_as_built"):
        red = [s[key][h] for h in H_KEYS]
        assert min(red) > 5.0 and np.all(np.diff(red) > 0)
    assert all(s["psd_ratio_at_10hz_as_built"][h] > 1.0 for h in H_KEYS)
    fp = s["fixed_point"]
    np.testing.assert_allclose(s["fixed_point_hz"], fp["predicted_hz"], rtol=5e-3)
    assert fp["spread_at_f1_rel"] < 1e-9
    for key in ("mass_ratio_trend", "mass_ratio_trend_as_built"):
        assert s[key]["wk_rms_falls_with_alpha"]
    assert len(s["gap_settling_by_alpha_as_built"]) == len(s["mass_ratio_trend"]["alpha"])
    assert s["unstable_designs"] == [] and all(v["stable"] for v in s["stability"].values())
    passive = s["designs_300kmh"]["mlu_passive"]["wk_rms"]
    for key in ("tuned_design", "tuned_design_as_built"):
        tu = s[key]
        assert tu["stable"] and tu["gap_3sigma_mm"] <= tu["gap_limit_mm"] * (1 + 1e-3)
        assert tu["wk_rms"] < passive
    assert 2e-3 <= s["tuned_design_as_built"]["period"] <= 0.05


def test_nagai_stability_check_flags_unstable_loop():
    """The study's pole check against numpy on a destabilising gain (positive car-body velocity
    feedback on the MLU001), continuous and sampled."""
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
    loop = ah.as_built(p, K, delay=False, velocity="true")
    ref_z = np.abs(np.linalg.eigvals(np.asarray(loop.period_map()[0]))).max()
    sampled = mod.stability_sampled(loop)
    assert sampled["stable"] is False and sampled["max_abs_z"] == pytest.approx(ref_z, rel=1e-9)


def _nagai_summary():
    step = {"undershoot_pct": 0.0, "overshoot_pct": 96.0}
    car = {"undershoot_pct": 0.0, "overshoot_pct": 40.0}
    return {
        "H_scale": 7.3e-4,
        "mu_table3": 0.5,
        "table3_fit": {
            "rms_factor": 1.25,
            "signs_agree": True,
            "grows_with_H_ours": [True] * 5,
        },  # fmt: skip
        "overshoot_passive": 84.5,
        "overshoot_active": 15.8,
        "overshoot_as_built": 43.2,
        "settling_reduction": 0.888,
        "settling_reduction_pct_as_built": 29.4,
        "lab": {
            "passive": {"truck": {"overshoot_pct": 47.8}},
            "ideal": {"truck": {"overshoot_pct": 33.0}},
            "as_built": {"truck": {"overshoot_pct": 27.7}},
            "as_built_unsaturated": {"carbody": {"overshoot_pct": 38.7}},
            "sampled_exact_velocity": {"carbody": {"overshoot_pct": 15.7}},
        },
        "lab_psd": {
            "lab_ideal": {"psd_peak_reduction": 15.2, "psd_ratio_at_10hz": 3.3},
            "lab_as_built": {"psd_peak_reduction": 17.0, "psd_ratio_at_10hz": 2.9},
        },
        "mlu001_steps": {
            "mlu_passive": {"carbody": step},
            **{
                f"mlu_{k}_H{h}": {"carbody": {**car, "undershoot_pct": u}}
                for k in ("ideal", "as_built")
                for h, u in zip(H_KEYS, (0.0, 0.0, 6.6, 11.8), strict=True)
            },
        },
        "psd_peak_reduction": dict(zip(H_KEYS, (8.8, 11.0, 14.0, 14.5), strict=True)),
        "psd_reduction_by_H_as_built": dict(zip(H_KEYS, (7.7, 9.7, 13.0, 13.8), strict=True)),
        "psd_ratio_at_10hz_as_built": dict(zip(H_KEYS, (4.2, 9.0, 47.0, 88.0), strict=True)),
        "fixed_point_hz": 2.0550,
        "fixed_point": {
            "predicted_hz": 2.0547,
            "spread_at_f1_rel": 1e-16,
            "fixed_point_hz_as_built": 2.055,
            "spread_at_f1_rel_as_built": 4e-5,
        },
        "mass_ratio_trend": {
            "alpha": [0.5, 2.0, 5.0],
            "alpha_min_gap_peak": 2.0,
            "alpha_min_gap_settling": 1.25,
            "gap_tf_peak_hz": [2.5, 2.0, 1.6],
        },  # fmt: skip
        "mass_ratio_trend_as_built": {
            "alpha_min_gap_peak": 3.5,
            "alpha_min_gap_settling": 1.25,
            "gap_settling_s": [1.0, 0.93, 1.66],
            "wk_rms": [0.985, 0.264, 0.113],
            "wk_rms_falls_with_alpha": True,
            "gap_tf_peak_hz": [2.6, 2.6, 1.7],
        },
        "tuned_design": {"wk_rms": 0.57},
        "tuned_design_as_built": {"wk_rms": 0.55, "period": 0.002},
    }


def test_nagai_rows():
    rows = {r.quantity: r for r in load_study("nagai_active_suspension").headline(_nagai_summary())}
    fit = rows["Table 3's 19 legible gains: H scale and μ of our eq. 6 reading"]
    assert fit.kind == study.CALIBRATED and fit.agrees and not fit.counted
    fp = rows["fixed point of all PSD curves at √(k1/m1)/2π (ideal)"]
    assert fp.kind == study.OWN_CHECK and fp.agrees and not fp.counted
    truck = rows["truck overshoot almost the same active as passive (as built)"]
    assert (
        truck.kind == study.REPRODUCED and truck.agrees is False and "47.8 → 27.7 %" in truck.ours
    )
    assert rows["settling-time reduction (as built)"].agrees  # 29.4 within 25 ± 10
    assert rows["lab model car-body overshoot, active (as built)"].agrees is False  # 43.2 > 25
    assert "15.7 %" in rows["lab model car-body overshoot, active (as built)"].note
    assert rows["… and more with larger H (Table 3's H, as built)"].agrees
    assert rows["gap settling falls with mass ratio up to about 2.5 (as built)"].agrees is False
    assert (
        rows["MLU001 car body: undershoot grows, overshoot falls with H (as built)"].agrees is False
    )
    assert rows["lab model car-body overshoot, passive"].agrees  # 84.5 within 85 ± 5
    assert rows["gap-response peak moves to lower frequency with α (Fig. 9, as built)"].agrees


def test_nagai_headline_rows_of_the_run(nagai):
    _, s = nagai
    rows = load_study("nagai_active_suspension").headline(s)
    assert len(rows) == 18 and all(r.kind in study.KINDS for r in rows)
    t = study.tally(rows)
    assert t["reproduced"] == 15 and len(t["calibrated"]) == 1
