"""A sweep on two ``jax.distributed`` processes on this host (CPU, gloo collectives), started by
``maglev_jax.launch``: equal to the single-process sweep, each process writing its own chunks of
the shared zarr store, a killed process resumed by relaunching both; and the environment
handling of ``maglev_jax.distributed.initialize``."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from maglev_jax import distributed, launch
from maglev_jax.sweep import open_store, sweep

HELPERS = Path(__file__).resolve().parent / "sweep_helpers"
sys.path.insert(0, str(HELPERS))
import sweep_cases  # noqa: E402
from store_files import finished  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
N_CHUNKS = 6  # sweep_cases: 12 cases in blocks of 1 x 3


@pytest.fixture(scope="module")
def reference():
    return sweep(
        sweep_cases.ride_case,
        sweep_cases.AXES,
        chunk_size=sweep_cases.CHUNK,
        progress=False,
        units=sweep_cases.UNITS,
    )


def launch_two(mode, out, store=None, n=2):
    out.mkdir(exist_ok=True)
    cmd = [sys.executable, str(HELPERS / "run_distributed.py"), mode, str(out)]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MAGLEV_", "JAX_"))}
    env.update({"JAX_PLATFORMS": "cpu", "PYTHONPATH": str(ROOT)})
    return launch.launch(cmd + ([str(store)] if store else []), n, timeout_s=120, env=env)


def results(out, n=2):
    got = []
    for p in range(n):
        with np.load(out / f"p{p}.npz") as z:
            got.append({k: z[k] for k in z.files} | {"attrs": json.loads(str(z["attrs"]))})
    return got


def assert_matches(got, reference):
    for name in ("rms", "curve"):
        want = reference[name].values
        np.testing.assert_allclose(got[name], want, rtol=1e-12, atol=1e-15)


def test_two_processes_with_a_store_equal_one(tmp_path, reference):
    store, out = tmp_path / "store", tmp_path / "out"
    assert launch_two("store", out, store) == 0  # each process exits 0
    p0, p1 = results(out)
    for p in (p0, p1):  # every process returns the whole dataset, lazily over the store
        assert_matches(p, reference)
        assert p["attrs"]["n_processes"] == 2 and p["attrs"]["lazy"]
        assert p["attrs"]["source"] == "maglev" and p["attrs"]["chunks_computed"] == N_CHUNKS
    # each process computed and wrote its own chunks: every second one
    assert p0["computed"].tolist() == [0, 2, 4] and p1["computed"].tolist() == [1, 3, 5]
    assert finished(store) == list(range(N_CHUNKS)) and not (store / ".lock").exists()
    opened = open_store(store, verify=True)
    xr.testing.assert_allclose(opened, reference, rtol=1e-12, atol=1e-15)
    zarr_ds = xr.open_zarr(store, chunks=None)  # xarray opens it too, lazily
    assert all(not isinstance(v.variable._data, np.ndarray) for v in zarr_ds.data_vars.values())
    xr.testing.assert_allclose(zarr_ds[["rms", "curve"]], reference, rtol=1e-12, atol=1e-15)
    assert zarr_ds["rms"].attrs["units"] == "m/s^2" and zarr_ds.attrs["n_chunks"] == N_CHUNKS
    assert launch_two("store", out, store) == 0  # a finished store: both processes load it
    for p in results(out):
        assert_matches(p, reference)
        assert p["attrs"]["chunks_loaded"] == N_CHUNKS and p["computed"].size == 0


def test_two_processes_without_a_store_gather_in_memory(tmp_path, reference):
    out = tmp_path / "out"
    assert launch_two("memory", out) == 0
    for p in results(out):
        assert_matches(p, reference)
        assert not p["attrs"]["lazy"] and p["attrs"]["n_processes"] == 2


def test_killed_process_then_relaunch_resumes(tmp_path, reference):
    store, out = tmp_path / "store", tmp_path / "out"
    rc = launch_two("kill", out, store)
    assert rc == 128 + signal.SIGKILL  # process 1 killed; the launcher ended process 0 too
    done = finished(store)
    assert 1 in done and 0 < len(done) < N_CHUNKS, done  # chunks of both, not all
    # process 0 either saw its peer vanish in the final collective (and released the lock) or
    # was ended by the launcher (leaving a stale lock, taken over on relaunch)
    assert launch_two("store", out, store) == 0  # relaunch both
    p0, p1 = results(out)
    for p in (p0, p1):
        assert_matches(p, reference)
        assert p["attrs"]["chunks_loaded"] == len(done)
    redone = sorted(p0["computed"].tolist() + p1["computed"].tolist())
    assert redone == sorted(set(range(N_CHUNKS)) - set(done))
    xr.testing.assert_allclose(open_store(store, verify=True), reference, rtol=1e-12, atol=1e-15)


def test_launcher_command_line_runs_n_processes(tmp_path):
    script = tmp_path / "who.py"
    script.write_text(
        "import os, sys\n"
        "p = os.environ['MAGLEV_PROCESS_ID']; n = os.environ['MAGLEV_NUM_PROCESSES']\n"
        "addr = os.environ['MAGLEV_COORDINATOR_ADDRESS']\n"
        "open(sys.argv[1] + f'/p{p}', 'w').write(n + ' ' + addr)\n"
        "sys.exit(3 if sys.argv[2] == 'fail' and p == '1' else 0)\n"
    )
    run = [sys.executable, "-m", "maglev_jax.launch", "-n", "3", str(script), str(tmp_path)]
    ok = subprocess.run([*run, "ok"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    seen = [(tmp_path / f"p{i}").read_text().split() for i in range(3)]
    assert {s[0] for s in seen} == {"3"} and len({s[1] for s in seen}) == 1
    assert seen[0][1].startswith("127.0.0.1:")
    bad = subprocess.run([*run, "fail"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 3


@pytest.mark.parametrize(
    "env, match",
    [
        ({"MAGLEV_COORDINATOR_ADDRESS": "127.0.0.1:1"}, "must be set together"),
        (
            {
                "MAGLEV_COORDINATOR_ADDRESS": "127.0.0.1:1",
                "MAGLEV_NUM_PROCESSES": "2",
                "MAGLEV_PROCESS_ID": "2",
            },
            r"process_id must be in 0 \.\.\. 1",
        ),
        ({"JAX_NUM_PROCESSES": "two", "JAX_COORDINATOR_ADDRESS": "x:1"}, "JAX_NUM_PROCESSES"),
    ],
)
def test_initialize_refuses_inconsistent_environment(monkeypatch, env, match):
    for k in list(os.environ):
        if k.startswith(("MAGLEV_", "JAX_COORDINATOR", "JAX_NUM_PROC", "JAX_PROCESS", "SLURM")):
            monkeypatch.delenv(k)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    with pytest.raises(ValueError, match=match):
        distributed.initialize()


def test_initialize_single_process_does_nothing(monkeypatch):
    for k in list(os.environ):
        if k.startswith(("MAGLEV_", "JAX_COORDINATOR", "JAX_NUM_PROC", "JAX_PROCESS", "SLURM")):
            monkeypatch.delenv(k)
    info = distributed.initialize()
    assert (info.process_id, info.num_processes, info.multiprocess) == (0, 1, False)
    with pytest.raises(ValueError, match="give all of"):
        distributed.initialize(coordinator_address="127.0.0.1:1")
    with pytest.raises(ValueError, match="num_processes must be >= 1"):
        distributed.initialize("127.0.0.1:1", 0, 0)
