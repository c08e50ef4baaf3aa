"""Sweep-store integrity: one writer per store (lock), every chunk's record tagged with the sweep's
identity, its index and its data's digest, the identity covering what fn closes over and reads, no
half-written or mixed store ever read, older formats refused."""

import functools
import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from maglev_jax import sweep as sweep_module
from maglev_jax.sweep import STORE_FORMAT, SweepStoreLockedError, open_store, sweep

HELPERS = Path(__file__).resolve().parent / "sweep_helpers"
sys.path.insert(0, str(HELPERS))
import store_files  # noqa: E402
import sweep_cases  # noqa: E402
from store_files import data_file, record_file, snapshot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
N_CHUNKS = 6  # 12 cases (3 speeds x 4 seeds) in blocks of 1 x 3 seeds


def run(fn=sweep_cases.ride_case, **kw):
    kw = {"chunk_size": sweep_cases.CHUNK, "progress": False, **kw}
    return sweep(fn, sweep_cases.AXES, **kw)


@pytest.fixture(scope="module")
def ride_ref():
    return run()


@pytest.fixture(scope="module")
def other_ref():
    return run(sweep_cases.other_case)


@pytest.fixture
def full_store(tmp_path):
    store = tmp_path / "store"
    run(store=store)
    return store


meta_of = store_files.meta


def chunk_tags(store):
    """(chunk, identity, index) of every chunk whose record is written."""
    return [
        (i, bytes(r[:32]).hex(), int.from_bytes(bytes(r[32:40]), "little"))
        for i, r in enumerate(store_files.records(store))
        if r.any()
    ]


# ---- per-chunk identity


def test_every_chunk_records_identity_and_index(full_store):
    meta = meta_of(full_store)
    assert meta["format"] == STORE_FORMAT == "maglev_jax.sweep/3"
    assert len(meta["identity_sha256"]) == 64 and len(meta["fn"]["closure_sha256"]) == 64
    assert chunk_tags(full_store) == [(i, meta["identity_sha256"], i) for i in range(N_CHUNKS)]
    assert not (full_store / ".lock").exists()


@pytest.mark.parametrize("what", ["record", "data"])
def test_chunk_copied_over_another_is_refused_then_recomputed(full_store, ride_ref, what):
    if what == "record":
        shutil.copyfile(record_file(full_store, 0), record_file(full_store, 2))
        lazy_reason = verify_reason = "its record holds chunk 0, not chunk 2"
    else:  # chunk 0's data file put where chunk 2's belongs: same size, other numbers
        for name in ("rms", "curve"):
            shutil.copyfile(data_file(full_store, name, 0), data_file(full_store, name, 2))
        lazy_reason, verify_reason = None, "its data does not match its record"
    if lazy_reason is not None:
        with pytest.raises(ValueError, match=rf"inconsistent.*chunks 2: chunk 2: {lazy_reason}"):
            open_store(full_store)
    with pytest.raises(ValueError, match=rf"inconsistent.*chunks 2: chunk 2: {verify_reason}"):
        open_store(full_store, verify=True)
    with pytest.warns(RuntimeWarning, match=rf"chunk 2 of store.*{verify_reason}.*recomputing"):
        ds = run(store=full_store)
    assert ds.attrs["chunks_loaded"] == N_CHUNKS - 1 and ds.attrs["chunks_computed"] == 1
    xr.testing.assert_equal(ds, ride_ref)
    xr.testing.assert_equal(open_store(full_store, verify=True), ride_ref)
    assert [t[2] for t in chunk_tags(full_store)] == list(range(N_CHUNKS))


def test_chunk_of_another_sweep_is_refused_then_recomputed(tmp_path, ride_ref):
    mine, theirs = tmp_path / "mine", tmp_path / "theirs"
    run(store=mine)
    run(store=theirs, fingerprint="another design")  # same shapes, another identity
    shutil.copyfile(record_file(theirs, 2), record_file(mine, 2))
    with pytest.raises(ValueError, match="chunks 2: chunk 2: belongs to another sweep"):
        open_store(mine)
    with pytest.warns(RuntimeWarning, match=r"chunk 2 of store.*another sweep"):
        ds = run(store=mine)
    assert ds.attrs["chunks_computed"] == 1
    xr.testing.assert_equal(open_store(mine), ride_ref)


@pytest.mark.parametrize("old", ["maglev_jax.sweep/1", "maglev_jax.sweep/2"])
def test_older_format_is_refused(full_store, tmp_path, old):
    meta = meta_of(full_store)
    meta["format"] = old
    store_files.set_meta(full_store, meta)
    npz_store = tmp_path / "npz_store"  # a format 1/2 store: meta.json and .npz chunks
    npz_store.mkdir()
    (npz_store / "meta.json").write_text(json.dumps(meta))
    (npz_store / "chunk_000000.npz").write_bytes(b"PK\x03\x04")
    for store in (full_store, npz_store):
        before = snapshot(store)
        for call in (open_store, lambda s: run(store=s)):
            with pytest.raises(ValueError, match=rf"format '{old}'.*new store path"):
                call(store)
        assert snapshot(store) == before


def test_edited_meta_identity_is_refused(full_store):
    meta = meta_of(full_store)
    meta["fingerprint"] = "edited"  # the fields no longer match identity_sha256
    store_files.set_meta(full_store, meta)
    with pytest.raises(ValueError, match="identity_sha256 does not match"):
        open_store(full_store)


def test_reader_never_sees_a_half_written_chunk(full_store, ride_ref, monkeypatch):
    # a crash while writing chunk 2: its data written, the disk gone before its record
    from maglev_jax.sweep import _store

    record_file(full_store, 2).unlink()
    real_write = _store._ChunkWriter.write

    def crash_before_the_record(self, i, arrays):
        for name, a in arrays.items():
            self.arrays[name][_store._chunk_slices(self.meta, i)] = 0 * a + 7.0
        raise OSError("disk gone")

    monkeypatch.setattr(_store._ChunkWriter, "write", crash_before_the_record)
    with pytest.raises(OSError, match="disk gone"):
        run(store=full_store)
    monkeypatch.setattr(_store._ChunkWriter, "write", real_write)
    assert [t[0] for t in chunk_tags(full_store)] == [0, 1, 3, 4, 5]
    partial = data_file(full_store, "curve", 2).with_suffix(".abc.partial")
    partial.write_bytes(b"half")  # a temporary file left by a killed writer
    with pytest.raises(ValueError, match=r"incomplete.*chunks 2: chunk 2: missing"):
        open_store(full_store)
    ds = run(store=full_store)
    assert ds.attrs["chunks_computed"] == 1 and not partial.exists()
    xr.testing.assert_equal(open_store(full_store, verify=True), ride_ref)


def test_reserved_output_names(tmp_path):
    for name in ("__chunk__", "_sweep"):
        with pytest.raises(ValueError, match="reserved"):
            sweep(lambda speed, name=name: {name: speed}, {"speed": [1.0]}, progress=False)


# ---- identity of what fn closes over and reads


def test_changed_closure_value_on_complete_store_is_refused(tmp_path):
    store = tmp_path / "store"
    first = run(sweep_cases.make_scaled_case(2.0), store=store)
    before = snapshot(store)
    with pytest.raises(ValueError, match="fn closure/globals") as err:
        run(sweep_cases.make_scaled_case(3.0), store=store)
    assert "new store path" in str(err.value)
    assert snapshot(store) == before
    xr.testing.assert_equal(open_store(store), first)
    # the same values in a new closure object: the same identity, everything loaded
    again = run(sweep_cases.make_scaled_case(2.0), store=store)
    assert again.attrs["chunks_loaded"] == N_CHUNKS
    xr.testing.assert_equal(again, first)


@pytest.mark.parametrize(
    "changed",
    [
        lambda: sweep_cases.make_scaled_case(2.0, weights=(0.5, 1.0, 2.0, 1.0, 0.6)),
        lambda: sweep_cases.make_scaled_case(2.5),
    ],
    ids=["array-in-dict-module-and-nested-closure", "float"],
)
def test_changed_closure_value_on_partial_store_never_mixes(tmp_path, changed):
    store = tmp_path / "store"
    old = sweep_cases.make_scaled_case(2.0)
    want = run(old)  # no store

    def stop_after_first(i, n):
        raise KeyboardInterrupt  # interrupted after chunk 0 was saved

    with pytest.raises(KeyboardInterrupt):
        run(old, store=store, on_chunk=stop_after_first)
    assert [t[2] for t in chunk_tags(store)] == [0] and not (store / ".lock").exists()
    with pytest.raises(ValueError, match="fn closure/globals"):
        run(changed(), store=store)
    ds = run(sweep_cases.make_scaled_case(2.0), store=store)
    assert ds.attrs["chunks_loaded"] == 1 and ds.attrs["chunks_computed"] == N_CHUNKS - 1
    xr.testing.assert_equal(ds, want)
    xr.testing.assert_equal(open_store(store), want)


def test_changed_module_global_is_refused(tmp_path, monkeypatch):
    store = tmp_path / "store"
    first = run(sweep_cases.global_case, store=store)
    monkeypatch.setattr(sweep_cases, "GAIN", 2.0)
    with pytest.raises(ValueError, match="fn closure/globals"):
        run(sweep_cases.global_case, store=store)
    monkeypatch.undo()
    assert run(sweep_cases.global_case, store=store).attrs["chunks_loaded"] == N_CHUNKS
    xr.testing.assert_equal(open_store(store), first)


def test_changed_partial_keyword_is_refused(tmp_path):
    store = tmp_path / "store"
    run(functools.partial(sweep_cases.keyword_case, gain=2.0), store=store)
    with pytest.raises(ValueError, match="fn closure/globals"):
        run(functools.partial(sweep_cases.keyword_case, gain=3.0), store=store)
    same = run(functools.partial(sweep_cases.keyword_case, gain=2.0), store=store)
    assert same.attrs["chunks_loaded"] == N_CHUNKS


def test_unhashable_closure_value_needs_a_fingerprint(tmp_path):
    lock = threading.Lock()

    def case(speed, seed):
        with lock:  # an object sweep cannot hash
            return {"y": speed * seed}

    with pytest.raises(ValueError, match=r"fn closure/globals.*'lock'.*fingerprint="):
        run(case, store=tmp_path / "a")
    assert not (tmp_path / "a").exists()
    ds = run(case, store=tmp_path / "a", fingerprint="lock v1")
    assert ds.attrs["fingerprint"] == "lock v1" and len(ds.attrs["fn_closure_sha256"]) == 64
    assert run(case).attrs["fn_closure_sha256"] == ""  # no store: not hashed, not refused


def test_dependency_hash_rules():
    digest = sweep_module._dependency_sha256

    def defaults(x, gain=1.0):
        return x * gain

    def other_default(x, gain=2.0):
        return x * gain

    assert digest(defaults, None) != digest(other_default, None)
    # a global read only inside a comprehension (nested code) still counts
    f = sweep_cases.global_case
    g = eval("lambda speed, seed: [GAIN * s for s in (speed, seed)]", vars(sweep_cases))
    d_f, d_g = digest(f, None), digest(g, None)
    old = sweep_cases.GAIN
    try:
        sweep_cases.GAIN = 5.0
        assert digest(f, None) != d_f and digest(g, None) != d_g
    finally:
        sweep_cases.GAIN = old
    # equal values, distinct objects: equal digests; library functions count by name
    assert digest(sweep_cases.make_scaled_case(1.0), None) == digest(
        sweep_cases.make_scaled_case(1.0), None
    )
    assert digest(functools.partial(sweep_cases.keyword_case, gain=np.float64(2.0)), None) != (
        digest(functools.partial(sweep_cases.keyword_case, gain=2.0), None)
    )
    assert digest(lambda x: np.sin(x), None) == digest(lambda x: np.sin(x), None)


# ---- one writer per store


@pytest.mark.parametrize("offset", [0.0, 0.05, 0.2, None], ids=["0s", "0.05s", "0.2s", "after"])
def test_two_sweeps_racing_on_a_fresh_store(tmp_path, ride_ref, other_ref, offset):
    store = tmp_path / "store"
    outcome = {}

    def writer(name, fn):
        try:
            outcome[name] = run(fn, store=store, on_chunk=lambda i, n: time.sleep(0.05))
        except BaseException as exc:  # reported below
            outcome[name] = exc

    first = threading.Thread(target=writer, args=("ride", sweep_cases.ride_case))
    second = threading.Thread(target=writer, args=("other", sweep_cases.other_case))
    first.start()
    if offset is None:
        first.join()
    else:
        time.sleep(offset)
    second.start()
    first.join()
    second.join()

    won = [k for k, v in outcome.items() if isinstance(v, xr.Dataset)]
    assert len(won) == 1, outcome
    (lost,) = set(outcome) - set(won)
    err = outcome[lost]
    assert isinstance(err, SweepStoreLockedError | ValueError), repr(err)
    if isinstance(err, SweepStoreLockedError):
        assert f"pid {os.getpid()}" in str(err) and ".lock" in str(err)
    else:
        assert "holds a different sweep" in str(err)
    want = {"ride": ride_ref, "other": other_ref}[won[0]]
    meta = meta_of(store)
    assert meta["fn"]["qualname"] == {"ride": "ride_case", "other": "other_case"}[won[0]]
    xr.testing.assert_equal(outcome[won[0]], want)
    xr.testing.assert_equal(open_store(store), want)
    assert chunk_tags(store) == [(i, meta["identity_sha256"], i) for i in range(N_CHUNKS)]
    names = ["_sweep", "curve", "rms", "seed", "speed", "zarr.json"]
    assert sorted(p.name for p in store.iterdir()) == names  # no lock, nothing of the loser


def write_lock(store, **holder):
    store.mkdir(parents=True, exist_ok=True)
    record = {"host": socket.gethostname(), "since": "2026-01-01T00:00:00+00:00", **holder}
    (store / ".lock").write_text(json.dumps(record))


@pytest.mark.parametrize("host", ["this", "elsewhere.example"])
def test_live_or_foreign_lock_is_refused(tmp_path, host):
    store = tmp_path / "store"
    write_lock(store, pid=os.getpid(), **({} if host == "this" else {"host": host}))
    before = snapshot(store)
    with pytest.raises(SweepStoreLockedError) as err:
        run(store=store)
    msg = str(err.value)
    assert f"pid {os.getpid()}" in msg and "since 2026-01-01T00:00:00+00:00" in msg
    assert repr(host if host != "this" else socket.gethostname()) in msg
    assert str(store / ".lock") in msg and "delete" in msg
    assert err.value.holder["pid"] == os.getpid()
    assert snapshot(store) == before  # nothing written, the other writer's lock kept


def test_stale_lock_of_a_dead_local_process_is_taken_over(tmp_path, ride_ref):
    dead = subprocess.Popen(["true"])
    dead.wait()
    store = tmp_path / "store"
    write_lock(store, pid=dead.pid)
    with pytest.warns(RuntimeWarning, match=rf"stale lock.*pid {dead.pid}"):
        ds = run(store=store)
    xr.testing.assert_equal(ds, ride_ref)
    assert not (store / ".lock").exists() and not (store / ".lock.takeover").exists()


def test_lock_released_after_an_error_and_reader_refuses_a_store_being_written(tmp_path):
    store = tmp_path / "store"
    seen = []

    def read_while_writing(i, n):
        assert (store / ".lock").exists()
        with pytest.raises(ValueError, match=r"incomplete.*is writing it now") as err:
            open_store(store)
        seen.append(str(err.value))
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        run(store=store, on_chunk=read_while_writing)
    assert seen and f"pid {os.getpid()}" in seen[0]
    assert not (store / ".lock").exists()


def test_another_process_holding_the_lock(tmp_path):
    """A writer in another process: refused while it runs; its closure's identity is the same
    in this process, so its chunks are loaded here afterwards."""
    store, go = tmp_path / "store", tmp_path / "go"
    env = {**os.environ, "JAX_ENABLE_X64": "1"}
    child = subprocess.Popen(
        [sys.executable, str(HELPERS / "run_sweep.py"), "hold", str(store), str(go)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 90
        while not record_file(store, 0).exists():
            assert child.poll() is None, child.communicate()[1][-3000:]
            assert time.monotonic() < deadline, "the helper never saved chunk 0"
            time.sleep(0.05)
        with pytest.raises(SweepStoreLockedError, match=f"pid {child.pid}") as err:
            run(sweep_cases.other_case, store=store)
        assert err.value.holder["program"].endswith("run_sweep.py")
    finally:
        go.touch()
        _, stderr = child.communicate(timeout=90)
    assert child.returncode == 0, stderr[-3000:]
    ds = run(sweep_cases.make_scaled_case(2.0), store=store)
    assert ds.attrs["chunks_loaded"] == N_CHUNKS and ds.attrs["chunks_computed"] == 0
    xr.testing.assert_equal(ds, run(sweep_cases.make_scaled_case(2.0)))
