"""The studies run in smoke mode and show the papers' headline results."""

import json
from pathlib import Path

import numpy as np
import pytest
from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load(name):
    return load_study(name)


@pytest.fixture(scope="module")
def ga(tmp_path_factory):
    out = tmp_path_factory.mktemp("ga")
    load("ga_urban_maglev_ride").main(["--smoke", "--out", str(out)])
    return out, json.loads((out / "summary.json").read_text())


def test_ga_outputs_written(ga):
    out, s = ga
    png = out / "ga_urban_maglev_ride.png"
    assert png.stat().st_size > 50_000
    assert len(s["bands"]["nominal_hz"]) == 20
    for load in ("empty", "half", "full"):
        for pad in ("pad_averaged", "no_pad"):
            for model in ("random_walk", "power_law"):
                v = np.asarray(s["band_rms_m_s2"][load][pad][model])
                assert v.shape == (20,) and np.all(np.isfinite(v)) and np.all(v > 0)


def test_ga_headline_results(ga):
    """PAPERS.md §1a: peaks near 0.8-0.9 and 11-12 Hz; pad averaging lowers the primary band
    about tenfold; below the ISO 1 h reduced-comfort boundary; full rides smoother than empty."""
    _, s = ga
    secondary, primary = sorted(s["peak_hz"])
    assert len(s["peak_hz"]) == 2
    assert 0.7 < secondary < 0.95
    assert 11.0 < primary < 12.5
    assert 5.0 < s["pad_reduction_primary_band"] < 20.0
    assert s["iso_1h_margin"] > 1.0
    assert s["full_smoother_than_empty"]
    # the power law is the rougher guideway in every band (GA: the upper curve of Fig. 2)
    half = s["band_rms_m_s2"]["half"]["pad_averaged"]
    assert np.all(np.asarray(half["power_law"]) > np.asarray(half["random_walk"]))


def test_bench_freqresp_smoke(tmp_path):
    s = load("bench_freqresp").main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("speedup_vs_control", "designs_x_freqs_per_s", "compile_s"):
        assert saved[key] == s[key] and saved[key] >= 0
    assert s["max_rel_diff_vs_control"] < 1e-9


def test_speed_roughness_sweep_smoke_and_resume(tmp_path):
    from maglev_jax.sweep import open_store

    study = load("speed_roughness_sweep")
    argv = ["--smoke", "--out", str(tmp_path), "--no-progress"]
    s = study.main(argv)
    assert (tmp_path / "speed_roughness_sweep.png").stat().st_size > 30_000
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["cases"] == 32 and saved["chunks_loaded"] == 0
    td = np.asarray(saved["time_domain"]["rms_acc"]["median"])
    fd = np.asarray(saved["frequency_domain"]["rms_acc"])
    assert td.shape == fd.shape == (8,) and np.all(td > 0) and np.all(fd > 0)
    # the car body shakes more the faster it goes, in both domains
    assert fd[-1] > 10 * fd[0] and td[-1] > 10 * td[0]
    ds = open_store(saved["store"])
    assert ds["rms_acc"].shape == (8, 4)
    np.testing.assert_allclose(ds["rms_acc"].median("seed"), td, rtol=1e-12)
    again = study.main(argv)  # everything comes back from the store
    assert again["chunks_loaded"] == 2
    assert again["time_domain"] == s["time_domain"]


def test_bench_sweep_smoke(tmp_path):
    s = load("bench_sweep").main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "speedup_linear",
        "speedup_nonlinear",
        "trajectories_per_s_linear",
        "trajectories_per_s_nonlinear",
        "compile_s",
        "accuracy_measure",
        "device_count",
    ):
        assert key in saved
    for kind in ("linear", "nonlinear"):
        acc = s["accuracy"][kind]
        assert 0 < acc["ours"] < 1e-3 and 0 < acc["baseline"] < 1e-3


def check_tuning_headlines(s):
    """Issue acceptance: within 1 % of the grid's best feasible loss (or better), at least 10x
    fewer evaluations than the grid and fewer than Nelder-Mead, constraints holding."""
    assert s["loss_tuned"] <= 1.01 * s["loss_grid_best"]
    assert s["loss_tuned"] < s["loss_paper"]
    assert 10 * s["evals_gradient"] <= s["evals_grid"]
    assert s["evals_gradient"] < s["evals_nelder_mead"]
    assert s["constraints_hold"]
    assert all(g <= 1e-6 for g in s["constraints_tuned_mm"].values())


def test_tune_secondary_suspension_smoke(tmp_path):
    s = load("tune_secondary_suspension").main(
        ["--smoke", "--td-sets", "0", "--out", str(tmp_path), "--no-progress"]
    )
    assert (tmp_path / "tune_secondary_suspension.png").stat().st_size > 50_000
    check_tuning_headlines(s)
    assert s["time_domain"] is None


@pytest.mark.slow
def test_tune_secondary_suspension_time_domain_smoke(tmp_path):
    s = load("tune_secondary_suspension").main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    check_tuning_headlines(s)
    assert all(s["time_domain"]["fd_optimum_within_3se"].values())


@pytest.fixture(scope="module")
def nagai(tmp_path_factory):
    out = tmp_path_factory.mktemp("nagai")
    load("nagai_active_suspension").main(["--smoke", "--out", str(out), "--no-progress"])
    return out, json.loads((out / "summary.json").read_text())


def test_nagai_headline_results(nagai):
    """PAPERS.md §2: lab overshoot about 85 % -> under 25 %, shorter settling; PSD cut around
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

    mod = load("nagai_active_suspension")
    p = ah.Params.mlu001()
    K = np.array([[0.0, 0.0, 0.0, -3e8, 0.0]])  # u = +3e8·ẋ2 [Pa per m/s]: negative damping
    cl = ah.closed_loop(p, K)
    st = mod.stability(cl)
    ref = np.linalg.eigvals(np.asarray(cl.A))
    assert st["stable"] is bool(np.all(ref.real < 0)) is False
    np.testing.assert_allclose(st["max_real_pole"], ref.real.max(), rtol=1e-9)
    assert mod.stability(ah.closed_loop(p, ah.lqr_gain(p, 1e14)))["stable"]


def test_ga_takeoff_stability_smoke(tmp_path):
    """PAPERS.md §1c: lift-off near 2.9 s; oscillations persist without motor damping and decay
    with b = 20 000; the stability map's boundary agrees with simulations on both sides."""
    s = load("ga_takeoff_stability").main(["--smoke", "--out", str(tmp_path)])
    for name in ("ga_takeoff.png", "ga_stability_map.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 1000
    assert 2.0 < s["liftoff_s"] < 3.5
    assert s["osc_amplitude_b0"] > 20 * s["osc_amplitude_b20000"] > 0
    assert 400.0 < s["critical_b_at_9mps"] < 20000.0
    assert s["checks_agree"] and s["solver_ok"]
    for e in s["energy_balance"].values():
        assert e["residual_rel"] < 1e-2
