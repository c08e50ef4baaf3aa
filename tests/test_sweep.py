"""Grid sweeps: vmap+jit once against a Python loop, chunking, sharding over 4 forced CPU
devices, and the resumable per-chunk store (SIGKILL mid-run, foreign stores, corrupt chunks)."""

import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from maglev_jax import sweep as sweep_module
from maglev_jax.sweep import SweepStalledError, open_store, sweep

HELPERS = Path(__file__).resolve().parent / "sweep_helpers"
sys.path.insert(0, str(HELPERS))
import sweep_cases  # noqa: E402
from store_files import data_file, finished, meta, record_file, set_meta, snapshot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
N_CHUNKS = 6  # 12 cases (3 speeds x 4 seeds) in blocks of 1 x 3 seeds: 2 per speed


def run_shared(**kw):
    kw = {"chunk_size": sweep_cases.CHUNK, "progress": False, "units": sweep_cases.UNITS, **kw}
    return sweep(sweep_cases.ride_case, sweep_cases.AXES, **kw)


@pytest.fixture(scope="module")
def reference():
    """The shared sweep, uninterrupted, no store."""
    return run_shared()


def run_helper(*args, extra_env=None):
    env = {**os.environ, "JAX_ENABLE_X64": "1", **(extra_env or {})}
    return subprocess.run(
        [sys.executable, str(HELPERS / "run_sweep.py"), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_matches_python_loop_with_array_output(reference):
    ds = reference
    speeds, seeds = sweep_cases.AXES["speed"], sweep_cases.AXES["seed"]
    assert ds["rms"].dims == ("speed", "seed")
    assert ds["curve"].dims == ("speed", "seed", "curve_dim0")
    assert ds["curve"].shape == (3, 4, 5)
    np.testing.assert_array_equal(ds["speed"].values, speeds)
    np.testing.assert_array_equal(ds["seed"].values, seeds)
    assert ds["seed"].dtype == seeds.dtype and ds["seed"].dtype.kind == "i"
    for (i, v), (j, s) in itertools.product(enumerate(speeds), enumerate(seeds)):
        want = sweep_cases.ride_case(speed=v, seed=s)
        np.testing.assert_allclose(ds["rms"].values[i, j], want["rms"], rtol=1e-12, atol=0)
        np.testing.assert_allclose(ds["curve"].values[i, j], want["curve"], rtol=1e-12, atol=1e-15)
    assert ds["speed"].attrs["units"] == "m/s"
    assert ds["rms"].attrs["units"] == "m/s^2" and ds["curve"].attrs["units"] == "m/s^2"
    assert "units" not in ds["seed"].attrs
    a = ds.attrs
    assert a["axis_names"] == ["speed", "seed"] and a["axis_sizes"] == [3, 4]
    assert a["n_cases"] == 12 and a["chunk_size"] == 3 and a["n_chunks"] == N_CHUNKS
    assert a["chunk_block"] == [1, 3] and a["batch_size"] == 3
    assert a["chunks_computed"] == N_CHUNKS and a["chunks_loaded"] == 0
    assert a["fn"] == "sweep_cases:ride_case" and len(a["fn_source_sha256"]) == 64
    assert a["n_devices"] == len(jax.devices()) and a["compile_time_s"] > 0
    assert a["cases_per_s"] > 0 and a["wall_time_s"] > 0


def test_three_axis_product_is_row_major():
    axes = {"speed": [10.0, 30.0], "seed": [3, 1, 4], "damping": np.linspace(1e3, 4e3, 4)}

    def case(speed, seed, damping):
        noise = jax.random.uniform(jax.random.key(seed))
        return {"acc": speed**2 / damping + noise, "label": speed * 100 + seed + damping * 1e-5}

    ds = sweep(case, axes, chunk_size=5, progress=False)
    assert ds["acc"].dims == ("speed", "seed", "damping") and ds["acc"].shape == (2, 3, 4)
    assert ds["seed"].dtype.kind == "i"
    for idx in itertools.product(*(range(len(v)) for v in axes.values())):
        kw = {n: np.asarray(v)[k] for (n, v), k in zip(axes.items(), idx, strict=True)}
        want = case(**kw)
        for name in ("acc", "label"):
            np.testing.assert_allclose(ds[name].values[idx], want[name], rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    "chunk_size, block, n_chunks",
    [(1, [1, 1], 12), (3, [1, 3], 6), (7, [1, 4], 3), (8, [2, 4], 2), (1000, [3, 4], 1)],
)
def test_independent_of_chunk_size(reference, chunk_size, block, n_chunks):
    # a chunk is a block of the grid: the last axis whole while it fits, then a run of speeds
    ds = run_shared(chunk_size=chunk_size)
    xr.testing.assert_allclose(ds, reference, rtol=1e-12, atol=1e-15)
    assert ds.attrs["chunk_block"] == block and ds.attrs["chunks_computed"] == n_chunks
    n_dev = len(jax.devices())
    assert ds.attrs["batch_size"] == -(-(block[0] * block[1]) // n_dev) * n_dev


@pytest.mark.parametrize("seed", range(20))
def test_blocks_cover_every_case_once(seed):
    from maglev_jax.sweep._grid import _block_shape, _chunk_slices

    rng = np.random.default_rng(seed)
    sizes = tuple(int(s) for s in rng.integers(1, 9, size=rng.integers(1, 4)))
    chunk_size = int(rng.integers(1, 40))
    block = _block_shape(sizes, chunk_size)
    assert np.prod(block) <= chunk_size or block == (1,) * len(sizes)
    grid = tuple(-(-s // b) for s, b in zip(sizes, block, strict=True))
    ident = {"axes": {"sizes": list(sizes)}, "block": list(block)}
    count = np.zeros(sizes, int)
    for i in range(int(np.prod(grid))):
        count[_chunk_slices(ident, i)] += 1
    assert (count == 1).all()


def test_traced_and_compiled_once_for_all_chunks():
    traces = []

    def case(speed, seed):
        traces.append(1)  # runs only while tracing
        return {"y": speed * seed}

    calls = []
    ds = sweep(
        case,
        {"speed": np.arange(6.0), "seed": [1, 2]},
        chunk_size=5,  # 12 cases -> blocks of 2 speeds x 2 seeds: 3 chunks
        progress=False,
        on_chunk=lambda i, n: calls.append((i, n)),
    )
    assert len(traces) == 1
    assert calls == [(0, 3), (1, 3), (2, 3)]
    np.testing.assert_array_equal(ds["y"].values, np.arange(6.0)[:, None] * np.array([1, 2]))


def test_four_devices_match_one_device(tmp_path, reference):
    flags = (os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4").strip()
    out = tmp_path / "four.npz"
    r = run_helper("devices", str(out), extra_env={"XLA_FLAGS": flags, "JAX_PLATFORMS": "cpu"})
    assert r.returncode == 0, r.stderr[-3000:]
    with np.load(out) as z:
        assert int(z["n_devices"]) == 4
        assert int(z["batch"]) == 4  # the block of 3 cases rounded up to a multiple of 4
        for name in ("rms", "curve"):
            np.testing.assert_allclose(z[name], reference[name].values, rtol=1e-12, atol=1e-15)


def test_sigkill_then_resume_equals_uninterrupted_run(tmp_path, reference):
    store = tmp_path / "store"
    r = run_helper("kill", str(store))
    assert r.returncode == -signal.SIGKILL, (r.returncode, r.stderr[-3000:])
    assert finished(store) == [0, 1]
    assert (store / "zarr.json").exists()

    lock = json.loads((store / ".lock").read_text())  # left by the killed writer
    assert lock["host"] and lock["pid"] > 0 and lock["since"]
    calls = []
    with pytest.warns(RuntimeWarning, match=rf"took over the stale lock.*pid {lock['pid']}"):
        ds = run_shared(store=store, on_chunk=lambda i, n: calls.append(i))
    assert not (store / ".lock").exists()
    assert ds.attrs["chunks_loaded"] == 2 and ds.attrs["chunks_computed"] == N_CHUNKS - 2
    assert calls == list(range(2, N_CHUNKS))
    assert finished(store) == list(range(N_CHUNKS))
    xr.testing.assert_equal(ds, reference)  # exact: same compiled program, same batch

    again = run_shared(store=store)
    assert again.attrs["chunks_loaded"] == N_CHUNKS and again.attrs["chunks_computed"] == 0
    assert again.attrs["compile_time_s"] == 0.0
    xr.testing.assert_equal(again, reference)

    opened = open_store(store)
    xr.testing.assert_equal(opened, reference)
    for name in ("speed", "rms", "curve"):
        assert opened[name].attrs == reference[name].attrs
    assert opened.attrs["fn"] == reference.attrs["fn"]
    assert opened.attrs["chunks_loaded"] == N_CHUNKS


@pytest.fixture
def full_store(tmp_path):
    store = tmp_path / "store"
    run_shared(store=store)
    return store


@pytest.mark.parametrize(
    "change, field",
    [
        ({"axes": {"speed": np.array([20.0, 35.0, 51.0]), "seed": np.arange(4)}}, "axes_sha256"),
        ({"axes": {"speed": np.array([20.0, 35.0]), "seed": np.arange(4)}}, "axes.sizes"),
        ({"axes": {"seed": np.arange(4), "speed": np.array([20.0, 35.0, 50.0])}}, "axes.names"),
        ({"fn": sweep_cases.other_case}, "fn.qualname"),
        ({"fingerprint": "damper c=3 kNs/m"}, "fingerprint"),
        ({"chunk_size": 4}, "chunk_size"),
    ],
)
def test_foreign_store_refused(full_store, reference, change, field):
    kw = {"fn": sweep_cases.ride_case, "axes": sweep_cases.AXES, "chunk_size": 3, **change}
    before = snapshot(full_store)
    with pytest.raises(ValueError, match=field.replace("(", r"\(")) as err:
        sweep(kw.pop("fn"), kw.pop("axes"), store=full_store, progress=False, **kw)
    assert "new store path" in str(err.value)
    assert snapshot(full_store) == before
    xr.testing.assert_equal(open_store(full_store), reference)


def test_truncated_chunk_is_recomputed(full_store, reference):
    bad = data_file(full_store, "curve", 1)
    data = bad.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"chunks 1: .*unreadable"):
        open_store(full_store, verify=True)
    lazy = open_store(full_store)  # records only: the damage shows when the data is read
    with pytest.raises(Exception, match="(?i)checksum|crc|decompress|size|frame"):
        np.asarray(lazy["curve"])
    with pytest.warns(RuntimeWarning, match=r"chunk 1 of store.*unreadable.*recomputing"):
        ds = run_shared(store=full_store)
    assert ds.attrs["chunks_loaded"] == N_CHUNKS - 1 and ds.attrs["chunks_computed"] == 1
    xr.testing.assert_equal(ds, reference)
    assert bad.read_bytes() == data
    xr.testing.assert_equal(open_store(full_store), reference)


def test_open_store_names_missing_chunks(full_store, tmp_path):
    record_file(full_store, 2).unlink()
    with pytest.raises(ValueError, match=r"incomplete.*chunks 2"):
        open_store(full_store)
    with pytest.raises(ValueError, match="not a sweep store"):
        open_store(tmp_path / "nowhere")


def test_store_refuses_unrelated_directory(tmp_path):
    (tmp_path / "notes.txt").write_text("not a sweep")
    with pytest.raises(ValueError, match="holds no sweep store"):
        run_shared(store=tmp_path)


def test_progress_bar_and_attrs(capsys):
    ds = sweep(
        lambda speed: {"y": 2.0 * speed},
        {"speed": np.arange(10.0)},
        chunk_size=4,
        progress=True,
        attrs={"design": {"mass_kg": np.float64(2.5e4)}, "seeds": np.arange(3), "note": "x"},
    )
    err = capsys.readouterr().err
    assert "10/10" in err and "case/s" in err and "chunk 3/3" in err
    assert ds.attrs["seeds"] == [0, 1, 2] and ds.attrs["note"] == "x"
    assert ds.attrs["design"] == '{"mass_kg": 25000.0}'
    sweep(lambda speed: {"y": speed}, {"speed": [1.0]}, progress=False)
    assert capsys.readouterr().err == ""


def good_fn(speed):
    return {"y": speed}


@pytest.mark.parametrize(
    "fn, axes, kw, exc, match",
    [
        (good_fn, {}, {}, ValueError, "axes"),
        (good_fn, [1.0, 2.0], {}, TypeError, "axes must be a dict"),
        (good_fn, {"speed": []}, {}, ValueError, r"axes\['speed'\].*length 0"),
        (good_fn, {"speed": np.ones((2, 2))}, {}, ValueError, r"axes\['speed'\] must be 1-D"),
        (good_fn, {"speed": ["a", "b"]}, {}, TypeError, r"axes\['speed'\]"),
        (good_fn, {"speed": [1.0, np.nan]}, {}, ValueError, r"axes\['speed'\] must be finite"),
        (good_fn, {"speed": [1.0]}, {"chunk_size": 0}, ValueError, "chunk_size must be .* >= 1"),
        (good_fn, {"speed": [1.0]}, {"chunk_size": 2.5}, TypeError, "chunk_size"),
        ("not a function", {"speed": [1.0]}, {}, TypeError, "fn must be callable"),
        (lambda speed: [speed], {"speed": [1.0]}, {}, TypeError, "fn must return a dict"),
        (lambda speed: {}, {"speed": [1.0]}, {}, ValueError, "at least one output"),
        (lambda speed: {"speed": speed}, {"speed": [1.0]}, {}, ValueError, "clashes with the axis"),
        (good_fn, {"speed": [1.0]}, {"units": {"gap": "m"}}, ValueError, "units names"),
        (good_fn, {"speed": [1.0]}, {"units": {"y": 3}}, TypeError, "units"),
        (good_fn, {"speed": [1.0]}, {"attrs": {"p": object()}}, TypeError, r"attrs\['p'\]"),
        (good_fn, {"speed": [1.0]}, {"attrs": {"n_cases": 3}}, ValueError, r"attrs\['n_cases'\]"),
        (good_fn, {"speed": [1.0]}, {"fingerprint": 3}, TypeError, "fingerprint"),
        (good_fn, {"speed": [1.0]}, {"on_chunk": 3}, TypeError, "on_chunk"),
    ],
)
def test_bad_input_names_the_argument(fn, axes, kw, exc, match):
    with pytest.raises(exc, match=match):
        sweep(fn, axes, progress=False, **kw)


def test_wrong_keyword_explains_the_call():
    with pytest.raises(TypeError) as err:
        sweep(lambda velocity: {"y": velocity}, {"speed": [1.0]}, progress=False)
    assert any("fn(speed=...)" in note for note in getattr(err.value, "__notes__", []))


def test_public_surface():
    import maglev_jax

    assert maglev_jax.sweep is sweep_module and "sweep" in maglev_jax.__all__
    assert jnp.asarray(sweep(good_fn, {"speed": [3.0]}, progress=False)["y"].values).shape == (1,)


def test_store_with_other_output_shapes_refused(full_store):
    m = meta(full_store)
    m["outputs"][1]["shape"] = [6]  # as if fn's curve had had 6 points
    set_meta(full_store, m)
    for call in (lambda: run_shared(store=full_store), lambda: open_store(full_store)):
        with pytest.raises(ValueError, match="output 'curve' is stored as"):
            call()


def test_failed_trace_leaves_the_store_reusable(tmp_path, reference):
    store = tmp_path / "store"
    with pytest.raises(TypeError, match="fn must return a dict"):
        sweep(lambda speed, seed: [speed], sweep_cases.AXES, store=store, progress=False)
    assert not (store / "zarr.json").exists()
    xr.testing.assert_equal(run_shared(store=store), reference)


# ---- the watchdog

GATE = threading.Event()  # closed: chunk 2 of gated_case blocks


def _gated(x):
    if np.any(x >= 4.0):  # chunk 2 of arange(6) in chunks of 2
        GATE.wait(timeout=30)  # the test opens it; 30 s bounds a broken watchdog
    return 2.0 * x


def gated_case(x):
    shape = jax.ShapeDtypeStruct(x.shape, x.dtype)
    return {"y": jax.pure_callback(_gated, shape, x, vmap_method="broadcast_all")}


def test_watchdog_raises_on_a_stalled_chunk_and_a_rerun_resumes(tmp_path):
    store, axes = tmp_path / "store", {"x": np.arange(6.0)}
    GATE.clear()
    t0 = time.perf_counter()
    with pytest.raises(SweepStalledError) as err:
        sweep(gated_case, axes, chunk_size=2, store=store, progress=False, watchdog_s=1.0)
    assert time.perf_counter() - t0 < 8
    e = err.value
    assert isinstance(e, TimeoutError)
    assert (e.chunk, e.n_chunks, e.chunks_saved, e.store, e.watchdog_s) == (2, 3, 2, str(store), 1)
    assert 1.0 <= e.elapsed_s < 5
    for part in (
        "chunk 2 (0-based) of 3",
        repr(str(store)),
        "saved",
        "rerun",
        "resumes",
        "watchdog_s=1",
        "cannot be cancelled",
        "Watchdog",
    ):
        assert part in str(e), part
    assert finished(store) == [0, 1]  # saved before
    assert not (store / ".lock").exists()
    GATE.set()  # the stuck computation finishes in its abandoned thread; nothing is saved
    ds = sweep(gated_case, axes, chunk_size=2, store=store, progress=False, watchdog_s=1.0)
    assert ds.attrs["chunks_loaded"] == 2 and ds.attrs["chunks_computed"] == 1
    np.testing.assert_array_equal(ds["y"].values, 2.0 * np.arange(6.0))
    xr.testing.assert_equal(open_store(store), ds)


def _boom(x):
    raise ValueError("boom in chunk")


def test_error_in_a_chunk_reaches_the_caller():
    def case(x):
        return {
            "y": jax.pure_callback(
                _boom, jax.ShapeDtypeStruct(x.shape, x.dtype), x, vmap_method="broadcast_all"
            )
        }

    with pytest.raises(Exception, match="boom in chunk"):
        sweep(case, {"x": [1.0, 2.0]}, progress=False, watchdog_s=30.0)


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "10", True])
def test_bad_watchdog_is_refused(bad):
    with pytest.raises(ValueError, match="watchdog_s must be a positive, finite number"):
        sweep(good_fn, {"speed": [1.0]}, progress=False, watchdog_s=bad)


def test_watchdog_default_and_environment(monkeypatch):
    env = "MAGLEV_SWEEP_WATCHDOG_S"
    monkeypatch.delenv(env, raising=False)
    assert sweep(good_fn, {"speed": [1.0]}, progress=False).attrs["watchdog_s"] == 600.0
    monkeypatch.setenv(env, "2.5")
    assert sweep(good_fn, {"speed": [1.0]}, progress=False).attrs["watchdog_s"] == 2.5
    assert (
        sweep(good_fn, {"speed": [1.0]}, progress=False, watchdog_s=None).attrs["watchdog_s"] == 0.0
    )  # the argument wins; 0 = off
    monkeypatch.setenv(env, "off")
    assert sweep_module._resolve_watchdog(sweep_module._WATCHDOG_DEFAULT) is None
    for bad in ("soon", "-3"):
        monkeypatch.setenv(env, bad)
        with pytest.raises(ValueError, match=env):
            sweep(good_fn, {"speed": [1.0]}, progress=False)


def test_thread_local_jax_config_reaches_the_chunks():
    # the worker thread does not inherit a jax.enable_x64 context; the inputs are made here
    with jax.enable_x64(False):
        ds = sweep(
            lambda speed: {"y": 2.0 * speed},
            {"speed": np.arange(5.0)},
            chunk_size=2,
            progress=False,
        )
    assert ds["y"].dtype == np.float32
    np.testing.assert_array_equal(ds["y"].values, 2.0 * np.arange(5.0))


def test_store_streams_in_bounded_memory(tmp_path):
    # 100 000 cases x 64 float64 = 51 MB of outputs; with a store only a few chunks are held
    import tracemalloc

    axes = {"k2": np.linspace(1e5, 1e6, 200), "c2": np.linspace(1e3, 1e5, 500)}

    def case(k2, c2):
        return {"h": jnp.sin(k2 * 1e-6 * jnp.arange(64.0)) + c2}

    peaks = {}
    for where in ("store", "memory"):
        tracemalloc.start()
        store = tmp_path / "store" if where == "store" else None
        ds = sweep(case, axes, chunk_size=5000, store=store, progress=False)
        peaks[where] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        if where == "store":
            assert not isinstance(ds["h"].variable._data, np.ndarray)  # lazy over the store
            np.testing.assert_allclose(
                ds["h"].isel(k2=17, c2=401).values, case(axes["k2"][17], axes["c2"][401])["h"]
            )
    assert peaks["memory"] > 51e6  # the whole result, in memory
    assert peaks["store"] < 20e6, peaks  # a chunk is 2.6 MB; about 3 are alive at a time
