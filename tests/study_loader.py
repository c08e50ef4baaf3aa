"""Load a study script (``studies/<name>.py``) as a module, for the tests that run studies."""

import importlib.util
import sys
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load_study(name: str):
    """``studies/<name>.py`` imported as module ``name`` (registered in ``sys.modules``, which
    dataclasses need to resolve a script's annotations)."""
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
