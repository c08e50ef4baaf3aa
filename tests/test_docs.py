"""The repository carries its own documents: every ``*.md`` the code cites exists in the repo,
and the tutorial (docs/tutorial.md) runs as written."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITED = re.compile(r"(?<![\w/.-])((?:[\w-]+/)*[\w-]+\.md)\b")
# documents the code writes (its outputs), not documents it cites
WRITTEN = {"REPORT.md", "results/REPORT.md"}


def cited_documents():
    for folder in ("maglev_jax", "studies", "tests"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path == Path(__file__).resolve():  # this file names missing documents on purpose
                continue
            for lineno, line in enumerate(path.read_text().splitlines(), 1):
                for name in CITED.findall(line):
                    yield path.relative_to(ROOT), lineno, name


def test_every_cited_document_is_in_the_repository():
    missing = [
        f"{path}:{lineno} cites {name}"
        for path, lineno, name in cited_documents()
        if name not in WRITTEN and not (ROOT / name).is_file()
    ]
    assert not missing, "citations of documents not in the repository:\n" + "\n".join(missing)


def test_the_check_finds_a_missing_document(tmp_path):
    line = "Source: PAPERS.md §1 and docs/RIDE.md"
    names = CITED.findall(line)
    assert names == ["PAPERS.md", "docs/RIDE.md"]
    assert not (ROOT / "PAPERS.md").is_file() and (ROOT / "docs/RIDE.md").is_file()


def tutorial_code() -> str:
    text = (ROOT / "docs" / "tutorial.md").read_text()
    return "\n".join(re.findall(r"```python\n(.*?)```", text, re.S))


def test_tutorial_runs_and_its_time_domain_agrees_with_its_frequency_domain(
    tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "tutorial"}
    exec(compile(tutorial_code(), "docs/tutorial.md", "exec"), ns)  # noqa: S102 - our own docs
    import numpy as np

    td = ns["ds"].acc_rms.mean("seed").values
    fd = ns["fd_rms"]
    # the rest state is exact, and the ride gets rougher with speed in both domains
    assert float(np.max(np.abs(ns["vector_field"](0.0, ns["y0"], (ns["p"], None, 0.0))))) < 1e-8
    assert np.all(np.diff(td) > 0) and np.all(np.diff(fd) > 0)
    # two seeds × 4 s: the time-domain RMS scatters by some 10 % about the PSD's (0.4-7 % seen)
    np.testing.assert_allclose(td, fd, rtol=0.2)
    res = ns["res"]
    c = float(res.params.suspension.c)
    assert 5e2 <= c <= 5e4 and c != 6e3
    assert float(res.loss) < float(ns["wk_rms"](ns["p"]))
    assert (tmp_path / "tutorial.png").stat().st_size > 10_000
