"""The Transrapid studies in smoke mode (PAPERS.md §3): the girder-transfer study's peaks,
trends and figures, the benchmark's summary keys and speed, and the bearing tuning's gradient
against finite differences."""

import json
from pathlib import Path

import numpy as np
import pytest
from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load(name):
    return load_study(name)


def test_bench_transrapid_smoke(tmp_path):
    s = load("bench_transrapid").main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("pass_s", "compile_s", "speedup_vs_solve_ivp"):
        assert saved[key] == s[key] and s[key] > 0
    assert s["solver_ok"] and s["pass_s"] < 5.0
    assert s["numpy_rhs_max_rel_diff"] < 1e-12  # the baseline integrates the same model
    assert s["accuracy_baseline"] <= s["accuracy_ours"] < 1e-5


@pytest.mark.slow  # about 25 s: two batched compiles (three speeds, three bearing designs)
def test_transfer_smoke(tmp_path):
    s = load("transrapid_girder_transfer").main(["--smoke", "--out", str(tmp_path)])
    for name in ("factors", "foundation_loads", "spectra", "bearing_study"):
        assert (tmp_path / f"transrapid_{name}.png").stat().st_size > 30_000
    assert s["solver_ok"] and s["peaks_within_2pct"]
    for v in ("80", "100", "120"):
        for period in ("magnet", "pole", "slot"):
            assert abs(s["peak_rel_error"][v][period]) < 0.02
    np.testing.assert_allclose(list(s["eigenfrequencies_hz"].values()), [63.0, 100.0], rtol=0.01)
    assert 1.5 < s["foundation_force_max_over_F0"] < 1.7
    t = s["damping_trend_falls"]
    assert t["force_pole_N"] and t["torque_pole_Nm"] and t["pitch_pole_rad"]
    assert t["pitch_magnet_rad"]


@pytest.mark.slow  # about 75 s: reverse-mode gradient, finite differences, two tuning steps
def test_tune_bearing_smoke(tmp_path):
    s = load("tune_bearing_damping").main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "tune_bearing_damping.png").stat().st_size > 30_000
    g = s["gradient"]
    np.testing.assert_allclose(g["grad"]["bearing_damping"], g["grad_fd"]["bearing_damping"],
                               rtol=1e-3)  # fmt: skip
    assert g["grad"]["bearing_damping"] < 0  # more damping, less pole-period vibration
    assert s["tuning"]["measure_end"] < s["tuning"]["measure_start"]
    assert s["verification"]["solver_ok"] and s["verification"]["resimulated_matches_tuning"]
