r"""The watchdog: each chunk is computed in a daemon worker thread while the calling thread waits
at most ``watchdog_s`` seconds [s] for it (``maglev_jax.sweep`` module docstring, "Watchdog"; the
jaxlib CPU thread-pool deadlock it guards against is in docs/known-issues.md)."""

from __future__ import annotations

import math
import os
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ._errors import SweepStalledError

#: Seconds :func:`sweep` waits for one chunk before raising :class:`SweepStalledError`, unless
#: ``watchdog_s`` or ``$MAGLEV_SWEEP_WATCHDOG_S`` says otherwise.
DEFAULT_WATCHDOG_S = 600.0


_WATCHDOG_ENV = "MAGLEV_SWEEP_WATCHDOG_S"


class _DefaultWatchdog:
    """The default of ``watchdog_s``: ``$MAGLEV_SWEEP_WATCHDOG_S`` if set, else 600 s."""

    def __repr__(self) -> str:
        return f"{DEFAULT_WATCHDOG_S:g} (or ${_WATCHDOG_ENV})"


_WATCHDOG_DEFAULT: Any = _DefaultWatchdog()


def _check_watchdog(value: Any, name: str = "watchdog_s") -> float | None:
    if value is None:
        return None
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:
        raise ValueError(
            f"{name} must be a positive, finite number of seconds or None (no watchdog); "
            f"got {value!r}"
        )
    return float(value)


def _resolve_watchdog(value: Any) -> float | None:
    """The watchdog in seconds (None = off): the argument, else the environment, else 600 s."""
    if value is not _WATCHDOG_DEFAULT:
        return _check_watchdog(value)
    env = os.environ.get(_WATCHDOG_ENV, "").strip()
    if not env:
        return DEFAULT_WATCHDOG_S
    if env.lower() in ("none", "off"):
        return None
    try:
        seconds = float(env)
    except ValueError:
        seconds = env  # reported below
    return _check_watchdog(seconds, f"${_WATCHDOG_ENV} (seconds, or 'off')")


class _Job:
    __slots__ = ("job_input", "started", "done", "started_at", "result", "error")

    def __init__(self, job_input: Any):
        self.job_input = job_input
        self.started = threading.Event()
        self.done = threading.Event()
        self.started_at = 0.0
        self.result: Any = None
        self.error: BaseException | None = None


class _ChunkWorker:
    """Computes chunks one after another in a daemon thread, so that the caller can stop waiting
    for one that hangs (the watchdog); a wedged XLA call cannot be cancelled, only abandoned."""

    def __init__(self, compute: Callable[[Any], Any]):
        self._compute = compute
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._closed = threading.Event()
        self._thread = threading.Thread(
            target=self._run, name="maglev_jax.sweep chunk worker", daemon=True
        )
        self._thread.start()

    def submit(self, job_input: Any) -> _Job:
        job = _Job(job_input)
        self._queue.put(job)
        return job

    def _run(self) -> None:
        while True:
            job = self._queue.get()
            if job is None or self._closed.is_set():
                return
            job.started_at = time.monotonic()
            job.started.set()
            try:
                job.result = self._compute(job.job_input)
                job.job_input = None  # free the inputs
            except BaseException as exc:  # handed to the waiting thread
                job.error = exc
            job.done.set()

    def close(self) -> None:
        """Stop after the current job (a stuck one keeps its daemon thread; nothing is saved)."""
        self._closed.set()
        self._queue.put(None)


def _wait(job: _Job, watchdog_s: float | None) -> float | None:
    """Wait for ``job``; None when it finished, else the seconds waited when the watchdog fired."""
    if watchdog_s is None:
        job.done.wait()
        return None
    t0 = time.monotonic()
    limit = min(watchdog_s, threading.TIMEOUT_MAX)
    if not job.started.wait(limit):  # the worker is still busy with an earlier job
        return time.monotonic() - t0
    remaining = job.started_at + limit - time.monotonic()
    if job.done.wait(max(remaining, 0.0)):
        return None
    return time.monotonic() - job.started_at


def _run_pipelined(todo, *, inputs, compute, finish, watchdog_s, stalled) -> None:
    """Compute the chunks ``todo`` in a :class:`_ChunkWorker`: the worker computes chunk
    ``i + 1`` while this thread saves and reports chunk ``i`` (``finish``); a chunk that takes
    longer than ``watchdog_s`` raises ``stalled(i, waited)``, an error in ``compute`` is
    re-raised here."""
    if not todo:
        return
    worker = _ChunkWorker(compute)
    try:
        job = worker.submit(inputs(todo[0]))
        for k, i in enumerate(todo):
            waited = _wait(job, watchdog_s)
            if waited is not None:
                raise stalled(i, waited)
            if job.error is not None:
                raise job.error
            arrays = job.result
            if k + 1 < len(todo):
                job = worker.submit(inputs(todo[k + 1]))
            finish(i, arrays)
    finally:
        worker.close()


def _stalled_error(i, n_chunks, waited, watchdog, path, n_saved) -> SweepStalledError:
    """The watchdog's error for chunk ``i``, saying what is saved and how to go on."""
    where = (
        f"the {n_saved} finished chunks are saved in store {os.fspath(path)!r} and a rerun "
        "of the same sweep resumes from them"
        if path is not None
        else "no store was given, so nothing is saved (pass store=PATH to keep finished "
        "chunks across runs)"
    )
    return SweepStalledError(
        f"sweep stalled: chunk {i} (0-based) of {n_chunks} has not finished after "
        f"{waited:.1f} s (watchdog_s={watchdog:g}); {where}. The stuck XLA computation "
        "cannot be cancelled: end this process (the waiting thread is a daemon; if the "
        "interpreter hangs at exit, kill it) and rerun. If a chunk legitimately takes this "
        f"long, raise watchdog_s (or ${_WATCHDOG_ENV}) or lower chunk_size. A chunk that "
        "sits at 0 % CPU is the jaxlib CPU LAPACK thread-pool deadlock: rerun with the "
        "environment variable PJRT_NPROC=1 (docs/known-issues.md; 'Watchdog' in the "
        "maglev_jax.sweep module docstring).",
        chunk=i,
        n_chunks=n_chunks,
        elapsed_s=waited,
        watchdog_s=watchdog,
        store=os.fspath(path) if path is not None else None,
        chunks_saved=n_saved,
    )
