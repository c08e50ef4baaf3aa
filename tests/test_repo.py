"""Repository hygiene: the README's quickstart and .ci/run agree."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def quickstart_lines():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Quickstart.*?```bash\n(.*?)```", text, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def test_quickstart_has_exactly_two_commands_and_ci_runs_the_second():
    lines = quickstart_lines()
    assert len(lines) == 2
    assert "studies/reproduce_all.py" in lines[0]
    assert "pytest" in lines[1]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert lines[1] in ci


def test_studies_extra_covers_what_the_studies_import():
    """The main job installs ``.[studies]``: every third-party package a study imports must be a
    core dependency or in that extra (the baselines: scipy, python-control)."""
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {re.split(r"[<>=\[ ]", d)[0].lower() for d in project["dependencies"]}
    names |= {
        re.split(r"[<>=\[ ]", d)[0].lower() for d in project["optional-dependencies"]["studies"]
    }
    module_of = {"control": "control", "scipy": "scipy", "xarray": "xarray", "tqdm": "tqdm"}
    for path in (ROOT / "studies").glob("*.py"):
        text = path.read_text()
        for mod, dist in module_of.items():
            if re.search(rf"^\s*(import|from) {mod}\b", text, re.M):
                assert dist in names, f"{path.name} imports {mod}: add {dist} to the studies extra"
    assert "studies/reproduce_all.py" in quickstart_lines()[0]
    assert '".[studies]"' in quickstart_lines()[0]
