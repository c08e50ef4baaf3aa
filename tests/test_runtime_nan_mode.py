"""The runtime tier's second mode (docs/errors.md): with EQX_ON_ERROR=nan (read by equinox at
import, hence a subprocess) a traced bad value becomes NaN instead of raising."""

import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).with_name("runtime_nan_mode.py")


def test_lti_and_simulate_bad_times_become_nan_under_eqx_on_error_nan():
    env = dict(os.environ, EQX_ON_ERROR="nan")
    r = subprocess.run(
        [sys.executable, str(SCRIPT)], capture_output=True, text=True, timeout=300, env=env
    )
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == {"lsim_all_nan": True, "simulate_ok": False, "simulate_all_nan": True}
