r"""The writer's lock ``PATH/.lock``: created with ``O_CREAT | O_EXCL``, holding JSON ``{host, pid,
since, since_unix, token, program}``; a dead local writer's lock is taken over
(``maglev_jax.sweep`` module docstring, "Store")."""

from __future__ import annotations

import json
import os
import socket
import sys
import time
import uuid
import warnings
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ._errors import SweepStoreLockedError

_LOCK = ".lock"


_TAKEOVER = ".lock.takeover"


def _lock_record() -> dict[str, Any]:
    now = time.time()
    return {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "since": datetime.fromtimestamp(now, UTC).isoformat(timespec="seconds"),
        "since_unix": now,
        "token": uuid.uuid4().hex,
        "program": sys.argv[0] if sys.argv and sys.argv[0] else "",
    }


def _create_exclusive(file: Path, record: dict) -> bool:
    try:
        fd = os.open(file, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    with os.fdopen(fd, "w") as f:
        json.dump(record, f)
        f.flush()
        os.fsync(f.fileno())
    return True


def _read_lock(file: Path, wait_s: float = 0.5) -> dict | None:
    """The lock's record; None if there is no lock; ``{}`` if it stays unreadable (a writer
    between creating and filling it gets ``wait_s`` to finish)."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            text = file.read_text()
        except FileNotFoundError:
            return None
        except OSError:
            text = ""
        try:
            record = json.loads(text)
            if isinstance(record, dict):
                return record
        except ValueError:
            pass
        if time.monotonic() >= deadline:
            return {}
        time.sleep(0.02)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError, OverflowError):
        return True  # exists (another user's), or cannot tell: assume alive
    return True


def _is_stale(holder: dict) -> bool:
    pid = holder.get("pid")
    return (
        holder.get("host") == socket.gethostname()
        and isinstance(pid, int)
        and not isinstance(pid, bool)
        and pid > 0
        and not _pid_alive(pid)
    )


def _take_over(path: Path, stale: dict, record: dict) -> bool:
    """Replace a stale lock by ours; False if another process got in first."""
    mutex = path / _TAKEOVER
    if not _create_exclusive(mutex, record):
        try:  # its maker died inside this tiny section: clear it for the next try
            if time.time() - mutex.stat().st_mtime > 30:
                mutex.unlink()
        except OSError:
            pass
        time.sleep(0.05)
        return False
    try:
        if _read_lock(path / _LOCK) != stale:
            return False  # released or taken over meanwhile
        (path / _LOCK).unlink()
        return _create_exclusive(path / _LOCK, record)
    finally:
        try:
            mutex.unlink()
        except OSError:
            pass


def _holder_text(holder: dict) -> str:
    if not holder:
        return "an unknown writer (the lock file is empty or unreadable)"
    since = holder.get("since", "?")
    age = ""
    if isinstance(holder.get("since_unix"), int | float):
        age = f", {time.time() - holder['since_unix']:.0f} s ago"
    program = f", program {holder['program']!r}" if holder.get("program") else ""
    return f"host {holder.get('host')!r}, pid {holder.get('pid')}, since {since}{age}{program}"


def _acquire_lock(path: Path) -> dict:
    """Create ``path/.lock`` for this writer (taking over a dead local writer's); return ours."""
    file = path / _LOCK
    record = _lock_record()
    for _ in range(50):
        if _create_exclusive(file, record):
            return record
        holder = _read_lock(file)
        if holder is None:
            continue  # released meanwhile: try again
        if holder and _is_stale(holder):
            if _take_over(path, holder, record):
                warnings.warn(
                    f"sweep store {str(path)!r}: took over the stale lock of a writer that no "
                    f"longer runs ({_holder_text(holder)}; no such process on this host)",
                    RuntimeWarning,
                    stacklevel=3,
                )
                return record
            continue
        raise SweepStoreLockedError(
            f"store {str(path)!r} is being written by another sweep: {_holder_text(holder)}. "
            "Only one writer per store: wait for it to finish, or use another store path. If "
            f"no such process runs any more (e.g. it crashed on another host), delete "
            f"{str(file)!r} after making sure of that, then rerun; a lock left by a dead "
            "process on this host is taken over automatically.",
            store=os.fspath(path),
            holder=holder,
        )
    raise SweepStoreLockedError(
        f"store {str(path)!r}: could not take its lock {str(file)!r} (it keeps changing hands); "
        "is another sweep starting on it?",
        store=os.fspath(path),
        holder=_read_lock(file) or {},
    )


def _release_lock(path: Path, record: dict) -> None:
    file = path / _LOCK
    holder = _read_lock(file, wait_s=0.0)
    if holder and holder.get("token") == record["token"]:
        try:
            file.unlink()
        except FileNotFoundError:
            pass
