"""studies/ga_urban_maglev_ride.py: its smoke run (GA Fig. 2's band RMS, the papers' headline
numbers) and its headline rows, from the run and from hand-made summaries."""

import json

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


@pytest.fixture(scope="module")
def mod():
    return load_study("ga_urban_maglev_ride")


@pytest.fixture(scope="module")
def ga(mod, tmp_path_factory):
    out = tmp_path_factory.mktemp("ga")
    mod.main(["--smoke", "--out", str(out)])
    return out, json.loads((out / "summary.json").read_text())


def test_ga_outputs_written(ga):
    out, s = ga
    png = out / "ga_urban_maglev_ride.png"
    assert png.stat().st_size > 50_000
    assert len(s["bands"]["nominal_hz"]) == 20
    assert s["smoke"] is True and s["total_time_s"] > 0
    for load in ("empty", "half", "full"):
        for pad in ("pad_averaged", "no_pad"):
            for model in ("random_walk", "power_law"):
                v = np.asarray(s["band_rms_m_s2"][load][pad][model])
                assert v.shape == (20,) and np.all(np.isfinite(v)) and np.all(v > 0)


def test_ga_headline_results(ga):
    """docs/PAPERS.md §1a: peaks near 0.8-0.9 and 11-12 Hz; pad averaging lowers the primary band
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


def test_ga_headline_rows_of_the_run(mod, ga):
    _, s = ga
    rows = mod.headline(s)
    assert len(rows) == 8 and all(r.kind in study.KINDS for r in rows)
    assert any(r.quantity.startswith("power law over random walk") for r in rows)
    assert study.tally(rows)["reproduced"] == 7


def _ga_summary(no_pad_margin, geo_mean):
    return {
        "wk_rms_m_s2": {"half": {"pad_averaged": {"random_walk": 0.01}}},
        "peak_hz": [0.77, 11.95],
        "iso_1h_margin_without_pad_averaging": {"random_walk": 106.0, "power_law": no_pad_margin},
        "pad_reduction_primary_band": 13.0,
        "iso_1h_margin": 35.6,
        "iso_1h_margin_by_roughness": {"random_walk": 111.0, "power_law": 35.6},
        "roughness_model_ratio": {
            "by_band": [3.1, 45.0, 259.0],
            "geometric_mean": geo_mean,
            "primary_band": 45.0,
        },
        "full_smoother_than_empty": True,
    }


def test_ga_rows_without_pad_averaging_and_roughness_models(mod):
    rows = {r.quantity: r for r in mod.headline(_ga_summary(4.1, 31.0))}
    nopad = rows["without pad averaging the peak is above the ISO 1 h limit"]
    sep = rows["power law over random walk, pad-averaged band RMS"]
    assert nopad.agrees is False and sep.agrees is False
    assert rows["secondary resonance"].agrees is False  # 0.77 Hz against ~0.9 ± 0.1 Hz
    assert rows["primary resonance"].agrees
    rows = {r.quantity: r for r in mod.headline(_ga_summary(0.5, 9.0))}
    assert rows["without pad averaging the peak is above the ISO 1 h limit"].agrees
    assert rows["power law over random walk, pad-averaged band RMS"].agrees
    assert all(r.kind in study.KINDS for r in rows.values())
