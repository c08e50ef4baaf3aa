"""Regression test of issue 24: a vmapped frequency-response design batch used to hang forever,
intermittently, on CPU (jaxlib 0.10's batch-parallel LAPACK kernels wedging the intra-op thread
pool; docs/known-issues.md). The default Hessenberg path calls no LAPACK kernel, so it cannot."""

import subprocess
import sys
from pathlib import Path

import numpy as np

SCRIPT = Path(__file__).with_name("freqresp_batch_reproducer.py")
RUNS = 20
TIMEOUT_S = 120  # a normal run takes about 3 s here; a wedged one never ends


def test_vmapped_freqresp_batch_never_hangs():
    peaks, hung = [], 0
    for _ in range(RUNS):
        try:
            r = subprocess.run(
                [sys.executable, str(SCRIPT)], capture_output=True, text=True, timeout=TIMEOUT_S
            )
        except subprocess.TimeoutExpired:
            hung += 1
            continue
        assert r.returncode == 0, r.stderr[-2000:]
        peaks.append(float(r.stdout.split()[-1]))
    assert hung == 0, f"{hung} of {RUNS} runs did not finish within {TIMEOUT_S} s"
    # every run computes the same finite peak (|H| of the car-body acceleration [1/s²])
    assert np.all(np.isfinite(peaks)) and np.ptp(peaks) <= 1e-9 * abs(peaks[0])
