"""One process of a multi-process sweep, for tests/test_sweep_distributed.py; started by
``python -m maglev_jax.launch -n N run_distributed.py MODE OUT [STORE]``.

MODE ``store``: the shared sweep into STORE; ``memory``: without a store; ``kill``: into STORE,
process 1 SIGKILLs itself once its first chunk is saved (process 0 is slowed down so that it
is still running then). Each process writes ``OUT/p{i}.npz``: its dataset's arrays, the chunks
it computed and its attrs.
"""

import json
import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from maglev_jax import distributed  # noqa: E402

info = distributed.initialize(timeout_s=60)  # first: before any JAX computation

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import sweep_cases  # noqa: E402

from maglev_jax.sweep import sweep  # noqa: E402


def main(mode: str, out: str, store: str | None) -> None:
    computed = []

    def on_chunk(i, n_chunks):
        computed.append(i)
        if mode == "kill":
            if info.process_id == 1:
                os.kill(os.getpid(), signal.SIGKILL)
            time.sleep(1.0)  # process 0: still busy when process 1 dies

    ds = sweep(
        sweep_cases.ride_case,
        sweep_cases.AXES,
        chunk_size=sweep_cases.CHUNK,
        progress=False,
        units=sweep_cases.UNITS,
        store=store if mode != "memory" else None,
        on_chunk=on_chunk,
    )
    attrs = {k: ds.attrs[k] for k in ("n_processes", "chunks_loaded", "chunks_computed")}
    lazy = all(not isinstance(ds[k].variable._data, np.ndarray) for k in ds.data_vars)
    np.savez(
        Path(out) / f"p{info.process_id}.npz",
        computed=np.array(computed, int),
        attrs=json.dumps({**attrs, "lazy": lazy, "source": info.source}),
        **{k: ds[k].values for k in ds.data_vars},
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
