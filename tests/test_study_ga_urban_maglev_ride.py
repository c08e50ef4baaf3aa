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
    for e in (s, s["eq8"]):
        for key in ("paper_rms_m_s2", "band_rms_m_s2"):
            for load in ("empty", "half", "full"):
                for pad in ("pad_averaged", "no_pad"):
                    for model in ("random_walk", "power_law"):
                        v = np.asarray(e[key][load][pad][model])
                        assert v.shape == (20,) and np.all(np.isfinite(v)) and np.all(v > 0)
    for key in ("margin_iso1h_no_pad", "pad_reduction", "roughness_model_ratio", "k1_by_speed"):
        assert key in s


def test_ga_headline_results(ga):
    """docs/PAPERS.md §1a and docs/design-notes.md "GA ride levels": the paper's level is
    √(ω·a22) with a22 in its φ convention, 5.2× the band RMS of a smooth spectrum; with eq. 8's
    k1 every §3.4 level claim holds, the force-law vehicle's primary sits near 8 Hz."""
    _, s = ga
    secondary, primary = sorted(s["peak_hz"])
    assert len(s["peak_hz"]) == 2
    assert 0.85 < secondary < 1.0
    assert 7.0 < primary < 9.5
    assert 11.0 < max(s["eq8"]["peak_hz"]) < 12.5
    assert s["definition_ratio_measured"] == pytest.approx(5.218, rel=0.05)
    e = s["eq8"]
    assert min(e["margin_iso1h_no_pad"].values()) < 1.0 < min(e["margin_iso1h"].values())
    assert 5.0 < max(e["pad_reduction"].values()) < 20.0
    assert min(e["margin_iso8h"].values()) > 1.0
    # by the ISO band RMS the un-averaged vehicle would already be below the 1 h limit
    assert min(s["iso_band_rms"]["margin_iso1h_no_pad"].values()) > 1.0
    # the power law is the rougher guideway in every band (GA: the upper curve of Fig. 2)
    half = s["paper_rms_m_s2"]["half"]["pad_averaged"]
    assert np.all(np.asarray(half["power_law"]) > np.asarray(half["random_walk"]))
    # k1 depends on speed (GA §3.3) and on load
    k = s["k1_by_speed"]
    assert k["half"]["10"] < k["half"]["20"] < k["half"]["45"]
    assert k["empty"]["20"] < k["half"]["20"] < k["full"]["20"]


def test_ga_headline_rows_of_the_run(mod, ga):
    _, s = ga
    rows = mod.headline(s)
    assert all(r.kind in study.KINDS for r in rows)
    names = [r.quantity for r in rows]
    for claim in (
        "without pad averaging the peak is above the ISO 1 h limit",
        "pad averaging lowers the peak about 10×",
        "the two roughness models about 10× apart",
    ):
        hits = [r for r in rows if r.quantity.startswith(claim)]
        assert hits and all(r.kind == study.REPRODUCED for r in hits), claim
    assert "primary resonance (eq. 8's k1)" in names
    assert study.tally(rows)["reproduced"] == 14


def _ga_summary(no_pad_margin, geo_mean):
    claims = {
        "margin_iso1h_no_pad": {"random_walk": 14.0, "power_law": no_pad_margin},
        "margin_iso1h": {"random_walk": 15.0, "power_law": 4.7},
        "margin_iso8h": {"random_walk": 4.0, "power_law": 1.3},
        "pad_reduction": {"random_walk": 9.6, "power_law": 9.6},
        "primary_band_hz": 12.5,
    }
    return {
        **claims,
        "eq8": {**claims, "peak_hz": [0.96, 11.9]},
        "peak_hz": [0.95, 8.15],
        "k1_by_speed": {"half": {"20": 1.27e7}},
        "eq8_k1_n_m": 2.728e7,
        "roughness_model_ratio": {
            "by_band": [3.3, 45.0, 422.0],
            "geometric_mean": geo_mean,
            "of_peaks": 4.2,
        },
        "iso_band_rms": {
            "margin_iso1h_no_pad": {"power_law": 2.5},
            "margin_iso1h": {"power_law": 11.7},
        },
        "definition_ratio_measured": 5.17,
        "wk_rms_m_s2": {"half": {"pad_averaged": {"random_walk": 0.01}}},
        "full_smoother_than_empty": True,
    }


def test_ga_rows_without_pad_averaging_and_roughness_models(mod):
    rows = {r.quantity: r for r in mod.headline(_ga_summary(4.1, 31.0))}
    nopad = rows["without pad averaging the peak is above the ISO 1 h limit (one vehicle)"]
    sep = rows["the two roughness models about 10× apart"]
    assert nopad.agrees is False and sep.agrees is False
    assert rows["secondary resonance"].agrees
    assert rows["primary resonance (one vehicle)"].agrees is False  # 8.15 Hz against ~11 Hz
    assert rows["primary resonance (eq. 8's k1)"].agrees
    assert rows["primary stiffness at 20 m/s, half full: force law vs eq. 8"].agrees is False
    rows = {r.quantity: r for r in mod.headline(_ga_summary(0.5, 9.0))}
    assert rows["without pad averaging the peak is above the ISO 1 h limit (one vehicle)"].agrees
    assert rows["the two roughness models about 10× apart"].agrees
    assert all(r.kind in study.KINDS for r in rows.values())
