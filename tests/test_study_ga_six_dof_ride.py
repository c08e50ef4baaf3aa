"""The six-dof ride study runs in smoke mode and reports consistent headline numbers."""

import json
from pathlib import Path

import numpy as np
import pytest
from study_loader import load_study

STUDY = Path(__file__).resolve().parents[1] / "studies" / "ga_six_dof_ride.py"


@pytest.fixture(scope="module")
def six_dof(tmp_path_factory):
    out = tmp_path_factory.mktemp("six_dof")
    mod = load_study("ga_six_dof_ride")
    s = mod.main(["--smoke", "--out", str(out)])
    return out, s, json.loads((out / "summary.json").read_text())


def test_outputs_written(six_dof):
    out, s, saved = six_dof
    for name in ("ga_six_dof_bands.png", "ga_six_dof_spectra.png"):
        assert (out / name).stat().st_size > 30_000
    assert saved["equilibrium_gap_m"] == s["equilibrium_gap_m"]
    assert len(saved["bands"]["nominal_hz"]) == 20
    for key, v in saved["band_rms_m_s2"].items():
        v = np.asarray(v)
        assert v.shape == (20,) and np.all(np.isfinite(v)) and np.all(v > 0), key
    for key in ("Wk_vertical_6dof", "Wd_lateral_6dof", "Wk_vertical_2dof_matched"):
        assert saved["a_w_m_s2"][key] > 0


def test_headline_numbers(six_dof):
    _, _, s = six_dof
    assert abs(s["equilibrium_gap_m"] - 0.02330) < 1e-4
    assert 0.9 < s["secondary_frequencies_hz"]["bounce"] < 1.0
    assert s["stable"] and s["max_real_pole_1_s"] < 0
    # the six-dof cabin heave is the matched two-dof heave (independent rails, same input mean)
    assert s["ratio_6dof_vs_2dof"]["matched_max_abs_dev"] < 0.05
    # every seed solved; nonlinear time domain near the linearised prediction (2 short seeds)
    td = s["time_domain"]
    assert td["all_ok"] and td["n_seeds"] == 2
    for v in s["time_vs_frequency_domain"].values():
        assert 0.5 < v < 2.0
    assert 0.0 < td["gap_range_m"][0] < td["gap_range_m"][1] < 0.05
    # well inside the ISO 2631 1 h reduced-comfort boundaries (GA: "well below")
    assert s["iso_1h_reduced_comfort_margin"]["vertical"] > 1
    assert s["iso_1h_reduced_comfort_margin"]["lateral"] > 1
