"""The KIMM inter-car yaw damper study in smoke mode: both curves with and without the damper,
the tuning loss's gradient against central finite differences, the constrained tuning and its
re-simulation, the summary's shape and the figures."""

from pathlib import Path

import numpy as np
from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load(name):
    return load_study(name)


def test_kimm_yaw_damper_smoke(tmp_path):
    s = load("kimm_yaw_damper_curving").main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    for png in ("kimm_yaw_acceleration.png", "kimm_lateral_gap.png"):
        assert (tmp_path / png).stat().st_size > 30_000
    assert (tmp_path / "summary.json").exists()
    # the summary's keys, each shaped {"R60": {"with_damper", "without_damper"}, "R180": ...}
    for key in ("peak_yaw_acc", "rms_lateral_acc", "max_lateral_gap_mm", "rms_yaw_acc"):
        assert set(s[key]) == {"R60", "R180"}
        for curve in ("R60", "R180"):
            assert set(s[key][curve]) == {"with_damper", "without_damper"}
    for curve in ("R60", "R180"):
        peak, rms = s["peak_yaw_acc"][curve], s["rms_yaw_acc"][curve]
        assert peak["with_damper"] < 0.97 * peak["without_damper"]
        assert rms["with_damper"] < 0.99 * rms["without_damper"]
        gap = s["max_lateral_gap_mm"][curve]
        assert 1.0 < gap["without_damper"] < 13.5 and 1.0 < gap["with_damper"] < 13.5
        assert 0.05 < s["rms_lateral_acc"][curve]["with_damper"] < 0.5
        assert s["details"]["per_car"]["with_damper"][curve]["solver_ok"]
    # the curving gaps: the 60 m curve needs more than the 180 m one
    assert (
        s["max_lateral_gap_mm"]["R60"]["without_damper"]
        > 2 * (s["max_lateral_gap_mm"]["R180"]["without_damper"])
    )
    td = s["tuned_damper"]
    g = td["gradient_check"]
    for name in ("loss", "smooth_max_gap"):
        np.testing.assert_allclose(g["autodiff"][name], g["central_fd"][name], rtol=1e-3)
    assert g["autodiff"]["loss"][0] < 0  # a stiffer damper lowers the yaw acceleration here
    assert g["autodiff"]["smooth_max_gap"][0] > 0  # ... and costs lateral gap
    assert td["loss_end"] < td["loss_start"]
    rs = td["resimulated"]
    np.testing.assert_allclose(rs["loss"], td["loss_end"], rtol=1e-4)
    assert rs["within_gap_limit"] and td["gap_limit_mm"] <= 13.5
    assert 1e4 <= td["damper_c"] <= 3e6 and 1e3 <= td["damper_force_max"] <= 3e4
