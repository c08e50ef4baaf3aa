"""studies/ga_six_dof_ride.py: its smoke run reports consistent headline numbers, and its
headline rows (the secondary frequency and damping are calibrated)."""

import json

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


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
    for key in ("Wk_vertical_6dof", "Wd_lateral_6dof", "Wk_vertical_2dof_matched",
                "Wk_vertical_2dof_ga_paper", "Wk_vertical_2dof_ga_paper_eq8_k1"):  # fmt: skip
        assert saved["a_w_m_s2"][key] > 0


def test_headline_numbers(six_dof):
    _, _, s = six_dof
    assert abs(s["equilibrium_gap_m"] - 0.025) < 3.5e-3  # near the nominal 25 mm
    # GA §5.3: "a nominal natural frequency of 1 Hz and 30 % damping" (11 640 kg sprung)
    assert abs(s["secondary_frequencies_hz"]["bounce"] - 1.0) < 0.02
    assert abs(s["secondary_damping_ratio"]["bounce"] - 0.30) < 0.02
    assert s["masses_kg"] == {"frame": 4860.0, "carbody": 6800.0 + 4840.0}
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


def test_headline_rows_of_the_run(six_dof):
    _, _, saved = six_dof
    rows = load_study("ga_six_dof_ride").headline(saved)
    assert len(rows) == 5 and all(r.kind in study.KINDS for r in rows)


def test_six_dof_secondary_is_calibrated():
    s = {
        "secondary_frequencies_hz": {"bounce": 1.00},
        "secondary_damping_ratio": {"bounce": 0.30},
        "max_real_pole_1_s": -0.1,
        "stable": True,
        "ratio_6dof_vs_2dof": {"matched_total_1_80hz": 1.0},
        "iso_1h_reduced_comfort_margin": {"vertical": 200.0, "lateral": 100.0},
    }
    rows = load_study("ga_six_dof_ride").headline(s)
    assert [r.kind for r in rows[:2]] == [study.CALIBRATED] * 2
    assert all(r.agrees for r in rows[:2]) and study.tally(rows)["reproduced"] == 1
    assert all(r.note for r in rows if r.kind == study.CALIBRATED)
