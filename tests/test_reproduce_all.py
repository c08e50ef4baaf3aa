"""studies/reproduce_all.py: runs studies in subprocesses, reports each paper's headline rows, and
reports (does not hide) a failing study in the report and the exit code."""

import json
from pathlib import Path

from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load():
    return load_study("reproduce_all")


def test_every_study_script_is_in_the_report():
    mod = load()
    scripts = {p.stem for p in STUDIES.glob("*.py")} - {"reproduce_all"}
    assert {s.name for s in mod.STUDIES} == scripts
    assert {s.paper for s in mod.STUDIES} <= set(mod.PAPERS)


def test_rows_compute_agreement_from_the_tolerance():
    mod = load()
    assert mod.rel("x", 2.0, 2.1, 0.1).agrees and not mod.rel("x", 2.0, 2.3, 0.1).agrees
    assert mod.within("x", "1–2", 1.5, 1.0, 2.0).agrees
    assert not mod.within("x", "1–2", 2.5, 1.0, 2.0).agrees
    assert mod.ours_only("x", 3.0).verdict == "—"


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
    assert not bad.ok and "exit code" in bad.error
    report = (tmp_path / "REPORT.md").read_text()
    assert "**FAILED**" in report and "| secondary resonance |" in report
    assert "ga_urban_maglev_ride/ga_urban_maglev_ride.png" in report
    assert "<img" in (tmp_path / "report.html").read_text()
    # a summary the report cannot read is a failure too (rebuilt from the results on disk)
    monkeypatch.setattr(mod, "STUDIES", [unreadable])
    r = mod.main(["--smoke", "--report-only", "--out", str(tmp_path)])
    assert r["failed"] == 1 and "summary unreadable" in r["outcomes"][0].error
    assert json.loads((tmp_path / "ga_urban_maglev_ride" / "summary.json").read_text())
