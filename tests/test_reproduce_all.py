"""studies/reproduce_all.py: runs studies in subprocesses, reports each paper's headline rows, and
reports (does not hide) a failing study in the report and the exit code. Every row declares its
kind; the headline counts reproduced rows only (calibrated rows and own checks apart)."""

import json
import math
from pathlib import Path

import pytest
from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def mod():
    return load_study("reproduce_all")


def load():
    return load_study("reproduce_all")


def test_every_study_script_is_in_the_report():
    mod = load()
    scripts = {p.stem for p in STUDIES.glob("*.py")} - {"reproduce_all"}
    assert {s.name for s in mod.STUDIES} == scripts
    assert {s.paper for s in mod.STUDIES} <= set(mod.PAPERS)


def test_rows_compute_agreement_from_the_tolerance(mod):
    assert mod.rel("x", 2.0, 2.1, 0.1).agrees and not mod.rel("x", 2.0, 2.3, 0.1).agrees
    assert mod.within("x", "1–2", 1.5, 1.0, 2.0).agrees
    assert not mod.within("x", "1–2", 2.5, 1.0, 2.0).agrees
    assert not mod.within("x", "1–2", None, 1.0, 2.0).agrees  # no value: no agreement
    assert not mod.within("x", "1–2", math.nan, 0.0, 2.0).agrees
    assert mod.ours_only("x", 3.0).verdict == "—"
    # near(): ± one unit of the paper's last digit, the band stated in the row
    r = mod.near("gap swing", "±1.2 mm", 1.2, 0.1, 1.25, "mm")
    assert r.agrees and "1.1–1.3 mm" in r.how
    assert not mod.near("gap swing", "±1.2 mm", 1.2, 0.1, 0.39, "mm").agrees


# ------------------------------------------------------------------------ a builder per kind


def test_reproduced_row_builder(mod):
    r = mod.near("lift-off", "about 2.9 s", 2.9, 0.1, 2.76, "s")
    assert r.kind == mod.REPRODUCED and r.counted and r.agrees is False
    assert r.verdict.startswith("no (") and "2.8–3 s" in r.verdict
    ok = mod.holds("x", "lower", "3 → 2", True, "lower")
    assert ok.kind == mod.REPRODUCED and ok.counted and ok.verdict == "yes (lower)"
    with pytest.raises(ValueError, match="needs a verdict"):
        mod.Row("x", "p", "o", None)  # a reproduced row must compare


def test_calibrated_row_builder(mod):
    r = mod.rel("heave", 63.0, 63.2, 0.02, "Hz", kind=mod.CALIBRATED, note="mass chosen")
    assert r.kind == mod.CALIBRATED and r.agrees and not r.counted
    assert "not counted" in r.verdict and not r.verdict.startswith("yes")
    with pytest.raises(ValueError, match="must say what was fitted"):
        mod.rel("heave", 63.0, 63.2, 0.02, kind=mod.CALIBRATED)


def test_own_check_row_builder(mod):
    r = mod.check("autodiff vs FD", "1e-6", True, "< 1e-3")
    assert r.kind == mod.OWN_CHECK and not r.counted and r.verdict == "pass (< 1e-3)"
    assert mod.check("autodiff vs FD", "0.1", False).verdict == "fail"


def test_reported_row_builder(mod):
    r = mod.ours_only("speed-up", 12.0, "×")
    assert r.kind == mod.REPORTED and r.agrees is None and not r.counted
    with pytest.raises(ValueError, match="no verdict"):
        mod.Row("x", "p", "o", True, kind=mod.REPORTED)
    with pytest.raises(ValueError, match="not in"):
        mod.Row("x", "p", "o", True, kind="agrees-ish")


# ------------------------------------------------------------------------ the count


def test_count_is_of_reproduced_rows_only(mod):
    rows = [
        mod.holds("a", "p", "o", True),
        mod.holds("b", "p", "o", False),
        mod.rel("c", 63.0, 63.0, 0.02, kind=mod.CALIBRATED, note="fitted"),
        mod.rel("d", 1.0, 5.0, 0.02, kind=mod.CALIBRATED, note="fitted"),
        mod.check("e", "o", True),
        mod.check("f", "o", False),
        mod.ours_only("g", 1.0),
    ]
    t = mod.tally(rows)
    assert (t["agree"], t["reproduced"]) == (1, 2)
    assert [r.quantity for r in t["calibrated"]] == ["c", "d"]
    assert (t["checks_pass"], t["checks"], t["reported"]) == (1, 2, 1)
    # turning a calibrated row that fits into a reproduced one changes the count: it is not
    # counted while calibrated
    rows[2].kind = mod.REPRODUCED
    assert mod.tally(rows)["agree"] == 2 and mod.tally(rows)["reproduced"] == 3


def test_calibrated_rows_never_counted_in_the_report(mod, tmp_path):
    st = mod.Study(
        "synthetic",
        "ga",
        "reproduction",
        lambda s: [
            mod.holds("reproduced and agrees", "p", "o", True),
            mod.rel("fitted", 63.0, 63.1, 0.02, "Hz", kind=mod.CALIBRATED, note="mass chosen"),
            mod.check("benchmark", "1 s", True),
        ],
    )
    o = mod.Outcome(st, "smoke", ok=True, rows=st.extract({}))
    md, html_path = mod.write_report([o], tmp_path, 1.0)
    text = md.read_text()
    assert "1 of 1 reproduced results agree" in text
    assert "1 calibrated rows" in text and "1 own checks (1 pass)" in text
    assert "## Calibrated rows (shown, not counted as agreement)" in text
    assert "| fitted | calibrated | 63 Hz | 63.1 Hz |" in text  # the kind column
    assert "| quantity | kind | paper | ours | agrees | note |" in text
    page = html_path.read_text()
    assert "<th>kind</th>" in page and "<tr class='calibrated pass'>" in page
    assert "1 of 1 reproduced results agree" in page


# ------------------------------------------------------------------------ synthetic summaries


def _contact_summary(nominal, tuned):
    return {
        "speeds_kmh": [5.0, 15.0, 25.0],
        "max_lateral_gap_mm": [6.5, 10.9, 21.1],
        "contact_speed_kmh": nominal,
        "contact_speed_tuned_kmh": tuned,
        "paper_measured_mm": {"5.0": 6.4, "15.0": 9.8, "25.0": 18.6},
        "gradient_at_20kmh": {
            "grad": {"k_air_y": 1.0, "c_air_y": 2.0},
            "grad_fd": {"c_air_y": 2.01},
        },
    }


def test_contact_speed_without_contact_in_the_range(mod):
    """A tuned design with no contact up to the top speed raises the contact speed (the old
    report compared NaN > x, False); NaN (older summaries) and null both mean "none"."""
    for none in (None, float("nan")):
        rows = {r.quantity: r for r in mod.x_ems_contact(_contact_summary(18.3, none))}
        raised = rows["tuned air springs raise the contact-free speed"]
        assert raised.agrees and raised.kind == mod.OWN_CHECK
        assert raised.ours == "18.3 km/h → > 25 km/h (no contact in the range)"
    lower = mod.x_ems_contact(_contact_summary(18.3, 16.0))
    assert not next(r for r in lower if r.quantity.startswith("tuned air springs")).agrees
    higher = mod.x_ems_contact(_contact_summary(18.3, 21.0))
    assert next(r for r in higher if r.quantity.startswith("tuned air springs")).agrees
    # no nominal contact either: nothing raised is shown
    assert not mod.contact_speed_raised(None, None)
    assert mod.contact_speed_raised(18.0, None) and not mod.contact_speed_raised(18.0, 17.0)
    assert mod.speed_text(None, 25.0).startswith("> 25 km/h")


def test_ems_contact_rows_are_calibrated(mod):
    rows = mod.x_ems_contact(_contact_summary(18.3, None))
    kinds = {r.quantity: r.kind for r in rows}
    assert kinds["contact speed (13.5 mm lateral gap)"] == mod.CALIBRATED
    for v in ("5.0", "15.0", "25.0"):
        assert kinds[f"max lateral gap at {v} km/h (measured)"] == mod.CALIBRATED
    # only the finite-difference gradients computed are checked (smoke: c_air_y only)
    grads = [r for r in rows if r.quantity.startswith("gradient")]
    assert len(grads) == 1 and grads[0].agrees and grads[0].kind == mod.OWN_CHECK
    assert mod.tally(rows)["reproduced"] == 0


def test_transrapid_eigenfrequencies_are_calibrated_and_the_softer_bearing_row(mod):
    nominal = {"force_pole_N": 785.0, "torque_pole_Nm": 900.0}
    s = {
        "eigenfrequencies_hz": {"heave": 63.2, "pitch": 100.0},
        "peak_rel_error": {"100": {"magnet": 0.001, "pole": 0.002, "slot": 0.003}},
        "damping_change_first_to_last": {"force_pole_N": -0.5},
        "bearing_stiffness_study": [
            {
                "stiffness_factor": 0.5,
                "force_pole_N": 112.0,
                "torque_pole_Nm": 150.0,
                "nominal": nominal,
            },
        ],
        "foundation_force_max_over_F0": 1.6,
    }
    rows = {r.quantity: r for r in mod.x_transrapid_transfer(s)}
    for k in ("heave", "pitch"):
        r = rows[f"rigid girder {k} eigenfrequency"]
        assert r.kind == mod.CALIBRATED and r.agrees and not r.counted
    soft = rows["softer bearing (k×0.5): pole-period amplitudes"]
    assert soft.kind == mod.REPRODUCED and soft.agrees is False and "785 → 112 N" in soft.ours
    s["bearing_stiffness_study"][0].update(force_pole_N=850.0, torque_pole_Nm=950.0)
    assert next(r for r in mod.x_transrapid_transfer(s) if r.quantity.startswith("softer")).agrees


def test_six_dof_secondary_is_calibrated(mod):
    s = {
        "secondary_frequencies_hz": {"bounce": 0.926},
        "secondary_damping_ratio": {"bounce": 0.278},
        "max_real_pole_1_s": -0.1,
        "stable": True,
        "ratio_6dof_vs_2dof": {"matched_total_1_80hz": 1.0},
        "iso_1h_reduced_comfort_margin": {"vertical": 200.0, "lateral": 100.0},
    }
    rows = mod.x_six_dof(s)
    assert [r.kind for r in rows[:2]] == [mod.CALIBRATED] * 2
    assert all(r.agrees for r in rows[:2]) and mod.tally(rows)["reproduced"] == 1


def _nagai_summary():
    step = {"undershoot_pct": 0.0, "overshoot_pct": 96.0}
    return {
        "overshoot_passive": 84.5,
        "overshoot_active": 15.8,
        "settling_reduction": 0.888,
        "lab": {"passive_truck": {"overshoot_pct": 47.8}, "active_truck": {"overshoot_pct": 33.0}},
        "mlu001_steps": {
            "mlu_passive": {"carbody": step},
            **{
                f"mlu_H{h}": {"carbody": {"undershoot_pct": u, "overshoot_pct": o}}
                for h, u, o in (("5e13", 32.0, 43.0), ("1e14", 33.0, 42.0), ("5e14", 34.0, 41.0))
            },
        },
        "psd_peak_reduction": {"5e13": 14.04, "1e14": 14.05, "5e14": 14.03},
        "psd_ratio_at_10hz": {"5e13": 300.0},
        "fixed_point_hz": 2.0550,
        "fixed_point": {"predicted_hz": 2.0547, "spread_at_f1_rel": 1e-16},
        "mass_ratio_trend": {
            "alpha": [0.5, 2.0, 5.0],
            "alpha_min_gap_peak": 2.0,
            "gap_settling_s": [1.0, 1.4, 2.1],
            "wk_rms": [1.75, 0.47, 0.17],
            "wk_rms_falls_with_alpha": True,
        },
        "tuned_design": {"wk_rms": 0.1, "gap_3sigma_mm": 20.0},
    }


def test_nagai_rows(mod):
    rows = {r.quantity: r for r in mod.x_nagai(_nagai_summary())}
    fp = rows["fixed point of all PSD curves at √(k1/m1)/2π"]
    assert fp.kind == mod.OWN_CHECK and fp.agrees and not fp.counted
    truck = rows["truck overshoot almost the same active as passive"]
    assert truck.kind == mod.REPRODUCED and truck.agrees is False and "47.8 → 33 %" in truck.ours
    assert rows["… and more with larger H (Table 3's H)"].agrees is False  # 14.04 → 14.05 → 14.03
    assert rows["gap settling falls with mass ratio up to 2.5, then rises"].agrees is False
    assert rows["settling-time reduction"].agrees is False  # 89 % against 25 ± 5 %
    assert rows["lab model car-body overshoot, passive"].agrees  # 84.5 within 85 ± 5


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
    rows = {r.quantity: r for r in mod.x_ga_ride(_ga_summary(4.1, 31.0))}
    nopad = rows["without pad averaging the peak is above the ISO 1 h limit"]
    sep = rows["power law over random walk, pad-averaged band RMS"]
    assert nopad.agrees is False and sep.agrees is False
    assert rows["secondary resonance"].agrees is False  # 0.77 Hz against ~0.9 ± 0.1 Hz
    assert rows["primary resonance"].agrees
    rows = {r.quantity: r for r in mod.x_ga_ride(_ga_summary(0.5, 9.0))}
    assert rows["without pad averaging the peak is above the ISO 1 h limit"].agrees
    assert rows["power law over random walk, pad-averaged band RMS"].agrees


def test_ems_resonance_gap_swing_band_follows_the_paper(mod):
    s = {
        "modes": {
            "seg2_vertical_1": {
                "dynamic_amplitude_mm": 0.64,
                "coupled_damping_ratio": 0.06,
                "bare_damping_ratio": 0.02,
                "steady_resonance_coupled_mm": 0.62,
            },
            "seg2_lateral_1": {"dynamic_amplitude_mm": 1.7},
        },
        "static_long_span_mid_mm": -1.91,
        "vertical_gap_mm": {"min": 7.6, "max": 8.4},
        "vertical_gap_swing_mm_per_bogie": [0.1, 0.39],
        "lateral_gap_swing_mm_per_bogie": [2.28],
        "levitation_holds": True,
    }
    rows = {r.quantity: r for r in mod.x_ems_resonance(s)}
    swing = rows["vertical gap swing about 8 mm (largest bogie)"]
    assert swing.agrees is False and "1.1–1.3 mm" in swing.how  # ±0.39 mm is not ±1.2 mm
    s["vertical_gap_swing_mm_per_bogie"] = [1.22]
    rows = {r.quantity: r for r in mod.x_ems_resonance(s)}
    assert rows["vertical gap swing about 8 mm (largest bogie)"].agrees


# ------------------------------------------------------------------------ the real thing


def test_a_real_study_and_a_failing_one(tmp_path, monkeypatch):
    mod = load()
    broken = mod.Study("no_such_study", "tools", "benchmark", lambda s: [])
    unreadable = mod.Study("ga_urban_maglev_ride", "ga", "reproduction", lambda s: [s["missing"]])
    real = next(s for s in mod.STUDIES if s.name == "ga_urban_maglev_ride")
    monkeypatch.setattr(mod, "STUDIES", [real, broken])
    r = mod.main(["--smoke", "--quiet", "--out", str(tmp_path)])
    assert r["failed"] == 1
    ok, bad = r["outcomes"]
    assert ok.ok and len(ok.rows) >= 5 and ok.figures
    assert all(row.kind in mod.KINDS for row in ok.rows)  # every row has a kind
    assert any(row.quantity.startswith("power law over random walk") for row in ok.rows)
    assert not bad.ok and "exit code" in bad.error
    t = r["tally"]
    assert t["reproduced"] == sum(row.counted for row in ok.rows) > 0
    report = (tmp_path / "REPORT.md").read_text()
    assert "**FAILED**" in report and "| secondary resonance | reproduced |" in report
    assert f"{t['agree']} of {t['reproduced']} reproduced results agree" in report
    assert "ga_urban_maglev_ride/ga_urban_maglev_ride.png" in report
    assert "<img" in (tmp_path / "report.html").read_text()
    # a summary the report cannot read is a failure too (rebuilt from the results on disk)
    monkeypatch.setattr(mod, "STUDIES", [unreadable])
    r = mod.main(["--smoke", "--report-only", "--out", str(tmp_path)])
    assert r["failed"] == 1 and "summary unreadable" in r["outcomes"][0].error
    assert json.loads((tmp_path / "ga_urban_maglev_ride" / "summary.json").read_text())


def test_every_extractor_gives_every_row_a_kind(mod):
    """Rows built from the synthetic summaries above all carry a valid kind (Row refuses any
    other), and the calibrated ones say why."""
    rows = (
        mod.x_ems_contact(_contact_summary(18.3, None))
        + mod.x_nagai(_nagai_summary())
        + mod.x_ga_ride(_ga_summary(4.1, 31.0))
    )
    assert rows and all(r.kind in mod.KINDS for r in rows)
    assert all(r.note for r in rows if r.kind == mod.CALIBRATED)
