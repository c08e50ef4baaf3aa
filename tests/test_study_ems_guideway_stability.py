"""studies/ems_guideway_stability.py in smoke mode: the summary's keys, the reduced case's
boundary against Routh-Hurwitz, the preset unstable on some girder of the box, the boundary's
and the damping's gradients against finite differences, and the Hopf runs' verdict. (Whether the
short smoke tuning already stabilises the whole box is the default run's business: the main
job reports it.)"""

import json

import pytest
from study_loader import load_study


@pytest.mark.slow  # about 80 s (the tuning compiles for 30 s); the main job runs it in full
def test_ems_guideway_stability_smoke(tmp_path):
    mod = load_study("ems_guideway_stability")
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "critical_girder_hz_preset",
        "min_damping_preset",
        "min_damping_tuned",
        "evals_gradient",
        "evals_grid",
        "hopf_type",
        "designs_per_s",
    ):
        assert key in saved, key
    assert s["reduced"]["rel_diff"] <= 1e-6
    assert s["min_damping_preset"] < 0 and s["preset_unstable_fraction"] > 0
    assert 10.0 < s["critical_girder_hz_preset"] < 80.0
    b = s["boundary_slope_hz_per_kg"]
    assert abs(b["autodiff"] / b["finite_difference"] - 1) < 1e-3
    d = s["dzeta_dKzp"]
    assert abs(d["autodiff"] - d["finite_difference"]) <= 1e-4 * max(
        1.0, abs(d["finite_difference"])
    )
    assert s["energy_ratio_outside"] > 1 > s["energy_ratio_inside"]
    assert s["hopf_type"] in ("supercritical", "subcritical", "undetermined")
    assert s["nonlinear_worst"]["preset"]["growth_rate"] > 0
    assert s["tuned_smooth_min_zeta"] > s["preset_smooth_min_zeta"]
    assert s["evals_grid"] > 0 and s["evals_gradient"] > 0 and s["designs_per_s"] > 0
    assert (tmp_path / "ems_guideway_stability.png").exists()
