"""The README's tours run as written (in a scratch directory, so their sweep stores land there),
and its Benchmarks block is what ``studies/readme_benchmarks.py`` renders from the benchmarks'
summaries stored in docs/benchmarks.json (no figure in it typed by hand)."""

import copy
import json
import re
from pathlib import Path

import pytest
from study_loader import load_study

ROOT = Path(__file__).resolve().parents[1]


def block(heading: str) -> str:
    text = (ROOT / "README.md").read_text()
    m = re.search(re.escape(heading) + r".*?```python\n(.*?)```", text, re.S)
    assert m, f"README has no python block under {heading!r}"
    return m.group(1)


def run(code: str, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "readme_tour"}
    exec(compile(code, "README.md", "exec"), ns)  # noqa: S102 - the README's own code
    return ns


def test_short_tour_runs_and_its_time_domain_agrees_with_the_frequency_domain(
    tmp_path, monkeypatch
):
    code = block("## A short tour")
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 25  # "a 20-line tour"
    ns = run(code, tmp_path, monkeypatch)
    td = float(ns["ds"].wk_rms.sel(speed=20, method="nearest").mean())
    fd = float(ns["wk_rms"](ns["p"], float(ns["ds"].speed.sel(speed=20, method="nearest"))))
    assert abs(td / fd - 1) < 0.15  # 16 seeds × 25 s: a few % sampling error
    res = ns["res"]
    assert res.converged and res.loss < ns["wk_rms"](ns["p"])
    assert (tmp_path / "results" / "tour").exists()


@pytest.mark.slow  # the 64 × 32 × 20 s sweep and the 900-design batch: about 40 s
def test_longer_tour_runs(tmp_path, monkeypatch):
    ns = run(block("### A longer tour"), tmp_path, monkeypatch)
    assert ns["H_all"].shape[:3] == (900, 1, 2)
    assert ns["ds"].wk_rms.shape == (64, 32)


# ------------------------------------------------------------------------ the Benchmarks block


@pytest.fixture(scope="module")
def rb():
    return load_study("readme_benchmarks")


def stored() -> dict:
    """docs/benchmarks.json: benchmark name -> the summary the README's block was rendered from."""
    return json.loads((ROOT / "docs" / "benchmarks.json").read_text())


def as_full_runs() -> dict:
    """The stored summaries, marked as from full runs (for the tests of the refusals)."""
    s = copy.deepcopy(stored())
    for summary in s.values():
        summary["smoke"] = False
    return s


def test_the_benchmarks_block_is_rendered_from_the_stored_summaries(rb):
    readme = (ROOT / "README.md").read_text()
    s = stored()
    block = rb.readme_block(readme)
    assert block == rb.render(s, allow_smoke=True)  # nothing in it typed by hand
    assert f"## Benchmarks\n\n{rb.BEGIN}\n" in readme
    # the stored file holds what the rendering reads (and the machine and versions), no more
    assert rb.render_and_store(s, allow_smoke=True)[1] == s
    assert (ROOT / "docs" / "benchmarks.json").read_text() == rb.dump(s)
    # one paragraph per benchmark, in the formatters' order, each smoke run marked
    paragraphs = block.rstrip("\n").split("\n\n")
    assert len(paragraphs) == len(rb.FORMATTERS)
    for name, paragraph in zip(rb.FORMATTERS, paragraphs, strict=True):
        assert f"`python studies/{name}.py`" in paragraph
        assert paragraph.startswith(rb.SMOKE_MARK) == bool(s[name]["smoke"])
    assert max(len(line) for line in block.splitlines()) <= rb.WIDTH


def test_the_readme_quotes_full_benchmark_runs():
    """Fails while docs/benchmarks.json holds smoke runs (rendered with --allow-smoke, for
    development): run the benchmarks in full, then ``python studies/readme_benchmarks.py``."""
    smoke = sorted(name for name, s in stored().items() if s["smoke"])
    assert not smoke, (
        f"docs/benchmarks.json holds smoke runs of {smoke}: run them without --smoke, then "
        "python studies/readme_benchmarks.py"
    )


def test_render_refuses_a_smoke_summary_and_a_missing_benchmark(rb):
    s = as_full_runs()
    assert rb.SMOKE_MARK not in rb.render(s)
    s["bench_sweep"]["smoke"] = True
    with pytest.raises(ValueError, match="bench_sweep: from a --smoke run"):
        rb.render(s)
    assert rb.render(s, allow_smoke=True).count(rb.SMOKE_MARK) == 1  # marked, for development
    del s["bench_lti"]
    with pytest.raises(ValueError, match="no summary of bench_lti"):
        rb.render(s, allow_smoke=True)
    s = as_full_runs()
    del s["bench_scale"]["smoke"]
    with pytest.raises(ValueError, match="bench_scale: no 'smoke' field"):
        rb.render(s)
    s = as_full_runs()
    del s["bench_transrapid"]["per_step_us"]
    with pytest.raises(ValueError, match="bench_transrapid has no field 'per_step_us'"):
        rb.render(s)
    s = as_full_runs()
    s["bench_unknown"] = {"smoke": False}
    with pytest.raises(ValueError, match="no formatter for bench_unknown"):
        rb.render(s)


def test_every_benchmark_has_a_formatter(rb):
    scripts = {p.stem for p in (ROOT / "studies").glob("bench_*.py")}
    assert set(rb.FORMATTERS) == scripts  # a new benchmark cannot be left out silently
    assert rb.benchmark_names() == list(rb.FORMATTERS)
    assert next(iter(rb.FORMATTERS)) == "bench_lti"  # the README's first paragraph
    assert set(stored()) == scripts


def test_the_command_line_writes_checks_and_names_what_it_refuses(rb, tmp_path, capsys):
    root, results = tmp_path / "repo", tmp_path / "results"
    (root / "docs").mkdir(parents=True)
    readme = root / "README.md"
    readme.write_text(f"# x\n\n## Benchmarks\n\n{rb.BEGIN}\nold text\n{rb.END}\n\n## After\n")
    s = as_full_runs()
    for name, summary in s.items():
        (results / name).mkdir(parents=True)
        (results / name / "summary.json").write_text(json.dumps(summary))
    assert rb.main(["--results", str(results)], root=root) == 0
    text = readme.read_text()
    assert rb.readme_block(text) == rb.render(s) and text.endswith(f"{rb.END}\n\n## After\n")
    assert json.loads((root / "docs" / "benchmarks.json").read_text()) == s
    assert rb.main(["--check"], root=root) == 0
    readme.write_text(text.replace("≈", "~", 1))  # a number edited by hand
    assert rb.main(["--check"], root=root) == 1
    capsys.readouterr()
    smoke = dict(s["bench_freqresp"], smoke=True)
    (results / "bench_freqresp" / "summary.json").write_text(json.dumps(smoke))
    assert rb.main(["--results", str(results)], root=root) == 2
    assert "bench_freqresp/summary.json: from a --smoke run" in capsys.readouterr().err
    (results / "bench_sweep" / "summary.json").unlink()
    assert rb.main(["--results", str(results), "--allow-smoke"], root=root) == 2
    assert "bench_sweep/summary.json: missing" in capsys.readouterr().err


def test_numbers_are_written_to_sensible_significant_digits(rb):
    def txt(s):
        return s.replace(rb._NB, " ")

    assert [txt(rb._x(v)) for v in (1.43, 86.4, 99.7, 147.3, 1306.2)] == [
        "≈ 1.4×", "≈ 86×", "≈ 100×", "≈ 147×", "≈ 1 310×"
    ]  # fmt: skip
    assert [txt(rb._t(v)) for v in (0.0512, 0.213, 1.63, 28.4, 220.0, 9000.0)] == [
        "51 ms", "0.21 s", "1.6 s", "28 s", "3.7 min", "2.5 h"
    ]  # fmt: skip
    assert [rb._e(6.2e-14), rb._e(4.63e-5, 2), rb._e(1.2e7, 2), rb._e(0.0)] == [
        "6e-14", "4.6e-5", "1.2e7", "0"
    ]  # fmt: skip
    assert [txt(rb._int(10_000)), txt(rb._big(10**8)), rb._g(20.0), rb._g(0.8)] == [
        "10 000", "100 million", "20", "0.8"
    ]  # fmt: skip
    assert txt(rb._hz(1 / 1e-3)) == "1 kHz" and txt(rb._pct(0.409)) == "41 %"
