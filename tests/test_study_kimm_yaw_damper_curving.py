"""studies/kimm_yaw_damper_curving.py (docs/PAPERS.md §4) in smoke mode: both curves with and
without the damper, the tuning loss's gradient against central finite differences, the
constrained tuning and its re-simulation, the summary's shape and the figures; and its headline
rows on a hand-made summary."""

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("kimm_yaw_damper_curving")


@pytest.mark.slow  # about 40 s: the smoke run's compiled curving batches and tuning
def test_kimm_yaw_damper_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path), "--no-progress"])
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
    rows = mod.headline(s)
    assert len(rows) == 10 and all(r.kind in study.KINDS for r in rows)


def _summary():
    def pair(without, with_):
        return {"without_damper": without, "with_damper": with_}

    curve = {
        "peak_yaw_acc": pair(0.5, 0.3),
        "rms_yaw_acc": pair(0.1, 0.08),
        "rms_lateral_acc": pair(0.3, 0.2),
        "max_lateral_gap_mm": pair(6.0, 6.3),
    }
    s = {k: {"R60": dict(v), "R180": dict(v)} for k, v in curve.items()}
    s["details"] = {"contact_limit_mm": 13.5}
    s["tuned_damper"] = {
        "damper_c": 4.2e5,
        "damper_force_max": 2.5e4,
        "gap_limit_mm": 7.0,
        "gradient_check": {"max_relative_error": 3e-6},
        "resimulated": {"max_lateral_gap_any_bogie_mm": 6.9, "within_gap_limit": True},
    }
    return s


def test_kimm_rows():
    """Four reproduced rows per curve (the paper's statements on the damper's effect), then the
    gradient check and the re-simulated tuning as own checks."""
    mod = load()
    s = _summary()
    rows = mod.headline(s)
    assert [r.kind for r in rows] == [study.REPRODUCED] * 8 + [study.OWN_CHECK] * 2
    assert all(r.agrees for r in rows)
    assert rows[0].ours == "0.5 → 0.3 rad/s² (−40%)"
    s["peak_yaw_acc"]["R180"]["with_damper"] = 0.48  # only 4 % lower: not "clearly"
    s["max_lateral_gap_mm"]["R60"]["with_damper"] = 14.0  # beyond the contact limit
    by = {r.quantity: r for r in mod.headline(s)}
    assert not by["R180: the damper lowers the peak yaw acceleration"].agrees
    assert not by["R60: lateral gap of the bogie next to the damper, with and without it"].agrees
    assert study.tally(rows)["reproduced"] == 8
