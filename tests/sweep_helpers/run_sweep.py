"""Subprocess driver for tests/test_sweep.py.

usage: run_sweep.py devices OUT.npz   run the shared sweep on the visible devices, save arrays
       run_sweep.py kill STORE        run it into STORE and SIGKILL this process after 2 chunks
       run_sweep.py hold STORE GO     run make_scaled_case(2.0) into STORE, holding its lock
                                      after chunk 0 until the file GO exists (at most 60 s)
"""

import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import sweep_cases  # noqa: E402

from maglev_jax.sweep import sweep  # noqa: E402


def main(mode: str, target: str) -> None:
    common = dict(chunk_size=sweep_cases.CHUNK, progress=False, units=sweep_cases.UNITS)
    if mode == "devices":
        assert len(jax.devices()) == 4, jax.devices()
        ds = sweep(sweep_cases.ride_case, sweep_cases.AXES, **common)
        arrays = {k: ds[k].values for k in ds.data_vars}
        np.savez(target, n_devices=ds.attrs["n_devices"], batch=ds.attrs["batch_size"], **arrays)
    elif mode == "kill":
        saved = []

        def on_chunk(i, n_chunks):
            saved.append(i)
            if len(saved) == 2:
                os.kill(os.getpid(), signal.SIGKILL)

        sweep(sweep_cases.ride_case, sweep_cases.AXES, store=target, on_chunk=on_chunk, **common)
        raise SystemExit("sweep finished without being killed")
    elif mode == "hold":
        go = Path(sys.argv[3])

        def hold(i, n_chunks):
            deadline = time.monotonic() + 60
            while i == 0 and not go.exists() and time.monotonic() < deadline:
                time.sleep(0.02)

        case = sweep_cases.make_scaled_case(2.0)
        sweep(case, sweep_cases.AXES, store=target, on_chunk=hold, **common)
    else:
        raise SystemExit(f"unknown mode {mode!r}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
