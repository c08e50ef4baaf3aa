"""The README's tours run as written (in a scratch directory, so their sweep stores land there)."""

import re
from pathlib import Path

import pytest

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
