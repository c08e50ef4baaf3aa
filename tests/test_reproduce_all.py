"""studies/reproduce_all.py: finds every study script that declares a STUDY, runs each in a
subprocess, reports each paper's headline rows (from the study's own ``headline(summary)``), and
reports (does not hide) a failing study in the report and the exit code. Every row declares its
kind; the headline counts reproduced rows only (calibrated rows and own checks apart). The rows
of each study are tested in its tests/test_study_<name>.py."""

import json
import math
from pathlib import Path

import pytest
from study_loader import load_study

from maglev_jax import study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def mod():
    return load_study("reproduce_all")


def load():
    return load_study("reproduce_all")


# ------------------------------------------------------------------------ discovery


#: the scripts under studies/ that are not studies (they declare no STUDY), and why
NOT_STUDIES = {
    "reproduce_all": "the main job itself",
    "readme_benchmarks": "writes the README's Benchmarks block from the benchmarks' summaries",
}


def test_every_study_script_is_discovered(mod):
    assert not hasattr(mod, "STUDY")  # neither declares a STUDY: never run as a study
    assert mod.load_entry(STUDIES / "readme_benchmarks.py") is None
    scripts = {p.stem for p in STUDIES.glob("*.py")} - set(NOT_STUDIES)
    entries = mod.discover()
    assert {e.name for e in entries} == scripts
    assert len(entries) == len(scripts)  # each once
    papers = list(mod.PAPERS)
    keys = [(papers.index(e.study.paper), e.study.order) for e in entries]
    assert keys == sorted(keys)  # the report's order: the papers', then each study's
    assert entries[0].name == "ga_urban_maglev_ride"
    for e in entries:
        assert isinstance(e.study, study.Study) and callable(e.headline)
        assert e.path == STUDIES / f"{e.name}.py"


_SCRIPT = """
from maglev_jax import study

STUDY = study.Study({name!r}, paper="tools", kind="benchmark")
"""


def test_a_study_script_without_headline_fails_clearly(mod, tmp_path):
    (tmp_path / "no_rows.py").write_text(_SCRIPT.format(name="no_rows"))
    with pytest.raises(TypeError, match=r"studies/no_rows.py declares STUDY but no headline"):
        mod.discover(tmp_path)


def test_discovery_skips_private_files_and_scripts_without_study(mod, tmp_path):
    rows = "\ndef headline(s):\n    return [study.ours_only('x', s['x'])]\n"
    (tmp_path / "a_study.py").write_text(_SCRIPT.format(name="a_study") + rows)
    (tmp_path / "_helper.py").write_text("raise RuntimeError('never imported')\n")
    (tmp_path / "plain_script.py").write_text("X = 1\n")
    (entry,) = mod.discover(tmp_path)
    assert entry.name == "a_study" and entry.notes is None
    assert entry.headline({"x": 2.0})[0].ours == "2"


def test_a_study_must_be_named_after_its_file(mod, tmp_path):
    (tmp_path / "one.py").write_text(_SCRIPT.format(name="other") + "headline = list\n")
    with pytest.raises(TypeError, match="named after its file"):
        mod.discover(tmp_path)


# ------------------------------------------------------------------------ rows and their kinds


def test_rows_compute_agreement_from_the_tolerance():
    assert study.rel("x", 2.0, 2.1, 0.1).agrees and not study.rel("x", 2.0, 2.3, 0.1).agrees
    assert study.within("x", "1–2", 1.5, 1.0, 2.0).agrees
    assert not study.within("x", "1–2", 2.5, 1.0, 2.0).agrees
    assert not study.within("x", "1–2", None, 1.0, 2.0).agrees  # no value: no agreement
    assert not study.within("x", "1–2", math.nan, 0.0, 2.0).agrees
    assert study.ours_only("x", 3.0).verdict == "—"
    # near(): ± one unit of the paper's last digit, the band stated in the row
    r = study.near("gap swing", "±1.2 mm", 1.2, 0.1, 1.25, "mm")
    assert r.agrees and "1.1–1.3 mm" in r.how
    assert not study.near("gap swing", "±1.2 mm", 1.2, 0.1, 0.39, "mm").agrees


def test_reproduced_row_builder():
    r = study.near("lift-off", "about 2.9 s", 2.9, 0.1, 2.76, "s")
    assert r.kind == study.REPRODUCED and r.counted and r.agrees is False
    assert r.verdict.startswith("no (") and "2.8–3 s" in r.verdict
    ok = study.holds("x", "lower", "3 → 2", True, "lower")
    assert ok.kind == study.REPRODUCED and ok.counted and ok.verdict == "yes (lower)"
    with pytest.raises(ValueError, match="needs a verdict"):
        study.Row("x", "p", "o", None)  # a reproduced row must compare


def test_calibrated_row_builder():
    r = study.rel("heave", 63.0, 63.2, 0.02, "Hz", kind=study.CALIBRATED, note="mass chosen")
    assert r.kind == study.CALIBRATED and r.agrees and not r.counted
    assert "not counted" in r.verdict and not r.verdict.startswith("yes")
    with pytest.raises(ValueError, match="must say what was fitted"):
        study.rel("heave", 63.0, 63.2, 0.02, kind=study.CALIBRATED)


def test_own_check_row_builder():
    r = study.check("autodiff vs FD", "1e-6", True, "< 1e-3")
    assert r.kind == study.OWN_CHECK and not r.counted and r.verdict == "pass (< 1e-3)"
    assert study.check("autodiff vs FD", "0.1", False).verdict == "fail"


def test_reported_row_builder():
    r = study.ours_only("speed-up", 12.0, "×")
    assert r.kind == study.REPORTED and r.agrees is None and not r.counted
    with pytest.raises(ValueError, match="no verdict"):
        study.Row("x", "p", "o", True, kind=study.REPORTED)
    with pytest.raises(ValueError, match="not in"):
        study.Row("x", "p", "o", True, kind="agrees-ish")


# ------------------------------------------------------------------------ the count


def test_count_is_of_reproduced_rows_only():
    rows = [
        study.holds("a", "p", "o", True),
        study.holds("b", "p", "o", False),
        study.rel("c", 63.0, 63.0, 0.02, kind=study.CALIBRATED, note="fitted"),
        study.rel("d", 1.0, 5.0, 0.02, kind=study.CALIBRATED, note="fitted"),
        study.check("e", "o", True),
        study.check("f", "o", False),
        study.ours_only("g", 1.0),
    ]
    t = study.tally(rows)
    assert (t["agree"], t["reproduced"]) == (1, 2)
    assert [r.quantity for r in t["calibrated"]] == ["c", "d"]
    assert (t["checks_pass"], t["checks"], t["reported"]) == (1, 2, 1)
    # turning a calibrated row that fits into a reproduced one changes the count: it is not
    # counted while calibrated
    rows[2].kind = study.REPRODUCED
    assert study.tally(rows)["agree"] == 2 and study.tally(rows)["reproduced"] == 3


def _entry(mod, name, rows, paper="ga", notes=None):
    return mod.Entry(study.Study(name, paper), STUDIES / f"{name}.py", lambda s: rows, notes)


def test_calibrated_rows_never_counted_in_the_report(mod, tmp_path):
    rows = [
        study.holds("reproduced and agrees", "p", "o", True),
        study.rel("fitted", 63.0, 63.1, 0.02, "Hz", kind=study.CALIBRATED, note="mass chosen"),
        study.check("benchmark", "1 s", True),
    ]
    entry = _entry(mod, "synthetic", rows, notes=lambda s: ["a note of the study"])
    o = mod.Outcome(entry, "smoke", ok=True, rows=entry.headline({}), notes=entry.notes({}))
    md, html_path = mod.write_report([o], tmp_path, 1.0)
    text = md.read_text()
    assert "1 of 1 reproduced results agree" in text
    assert "1 calibrated rows" in text and "1 own checks (1 pass)" in text
    assert "## Calibrated rows (shown, not counted as agreement)" in text
    assert "| fitted | calibrated | 63 Hz | 63.1 Hz |" in text  # the kind column
    assert "| quantity | kind | paper | ours | agrees | note |" in text
    assert "- a note of the study" in text
    page = html_path.read_text()
    assert "<th>kind</th>" in page and "<tr class='calibrated pass'>" in page
    assert "1 of 1 reproduced results agree" in page and "<li>a note of the study</li>" in page


def test_rows_of_a_headline_must_be_rows(mod, tmp_path):
    """A headline that gives anything but study.Row rows is a failure of the study, said so."""
    (tmp_path / "summary.json").write_text(json.dumps({"x": 1.0}))
    res = mod.Outcome(_entry(mod, "synthetic", ["not a row"]), "smoke", ok=True)
    mod.collect(res, tmp_path)
    assert not res.ok and "summary unreadable" in res.error and "study.Row" in res.error


# ------------------------------------------------------------------------ the real thing


def test_a_real_study_and_a_failing_one(tmp_path, monkeypatch):
    mod = load()
    real = next(e for e in mod.discover() if e.name == "ga_urban_maglev_ride")
    broken = _entry(mod, "no_such_study", [], paper="tools")
    unreadable = mod.Entry(real.study, real.path, lambda s: [s["missing"]])
    monkeypatch.setattr(mod, "discover", lambda: [real, broken])
    r = mod.main(["--smoke", "--quiet", "--out", str(tmp_path)])
    assert r["failed"] == 1
    ok, bad = r["outcomes"]
    assert ok.ok and len(ok.rows) >= 5 and ok.figures
    assert all(row.kind in study.KINDS for row in ok.rows)  # every row has a kind
    assert any(row.quantity.startswith("the two roughness models") for row in ok.rows)
    assert not bad.ok and "exit code" in bad.error
    t = r["tally"]
    assert t["reproduced"] == sum(row.counted for row in ok.rows) > 0
    report = (tmp_path / "REPORT.md").read_text()
    assert "**FAILED**" in report and "| secondary resonance | reproduced |" in report
    assert f"{t['agree']} of {t['reproduced']} reproduced results agree" in report
    assert "ga_urban_maglev_ride/ga_urban_maglev_ride.png" in report
    assert "<img" in (tmp_path / "report.html").read_text()
    # a summary the report cannot read is a failure too (rebuilt from the results on disk)
    monkeypatch.setattr(mod, "discover", lambda: [unreadable])
    r = mod.main(["--smoke", "--report-only", "--out", str(tmp_path)])
    assert r["failed"] == 1 and "summary unreadable" in r["outcomes"][0].error
    assert json.loads((tmp_path / "ga_urban_maglev_ride" / "summary.json").read_text())


def test_studies_run_two_at_a_time_and_benchmarks_alone_afterwards(mod, tmp_path, monkeypatch):
    import threading
    import time as _time

    entries = [
        mod.Entry(study.Study("bench_a", "tools", kind="benchmark"), STUDIES / "x.py", list),
        _entry(mod, "s1", []),
        _entry(mod, "s2", []),
        _entry(mod, "s3", []),
        mod.Entry(study.Study("bench_b", "tools", kind="benchmark"), STUDIES / "y.py", list),
    ]
    spans, running, lock = {}, [0], threading.Lock()

    def fake(entry, out_root, smoke, echo, prefix=""):
        with lock:
            running[0] += 1
            spans[entry.name] = [_time.perf_counter(), None, running[0]]
        _time.sleep(0.2)
        with lock:
            running[0] -= 1
            spans[entry.name][1] = _time.perf_counter()
        return mod.Outcome(entry, "smoke", ok=True, seconds=0.2)

    monkeypatch.setattr(mod, "run_study", fake)
    out = mod.run_all(entries, tmp_path, True, False, 2, _time.perf_counter())
    assert [o.entry.name for o in out] == [e.name for e in entries]  # the report's order
    assert max(spans[n][2] for n in ("s1", "s2", "s3")) == 2  # two studies at once
    last_study_end = max(spans[n][1] for n in ("s1", "s2", "s3"))
    for b in ("bench_a", "bench_b"):
        assert spans[b][0] >= last_study_end and spans[b][2] == 1  # after them, alone
    with pytest.raises(SystemExit):
        mod.main(["--jobs", "0", "--out", str(tmp_path)])


def test_a_first_run_starts_the_longest_studies_first(mod, tmp_path):
    """Without earlier summaries the order comes from TYPICAL_SECONDS; a last run's time wins."""
    known = max(mod.TYPICAL_SECONDS, key=mod.TYPICAL_SECONDS.get)
    long_one, short = _entry(mod, known, []), _entry(mod, "not_in_the_table", [])
    assert mod.expected_seconds(long_one, tmp_path) == mod.TYPICAL_SECONDS[known] > 0
    assert mod.expected_seconds(short, tmp_path) == 0.0
    (tmp_path / short.name).mkdir()
    (tmp_path / short.name / "summary.json").write_text(json.dumps({"total_time_s": 1e4}))
    assert mod.expected_seconds(short, tmp_path) == 1e4
    assert set(mod.TYPICAL_SECONDS) <= {e.name for e in mod.discover()}  # no stale names
