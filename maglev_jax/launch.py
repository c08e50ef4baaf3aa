r"""Run one script as several ``jax.distributed`` processes on this host.

    python -m maglev_jax.launch -n 2 script.py [args ...]
    python -m maglev_jax.launch -n 2 -m package.module [args ...]

Starts ``n`` copies of the script, each with ``MAGLEV_COORDINATOR_ADDRESS=127.0.0.1:PORT`` (a
free port), ``MAGLEV_NUM_PROCESSES=n`` and ``MAGLEV_PROCESS_ID=i``, which
:func:`maglev_jax.distributed.initialize` reads; process 0 runs the coordinator. If a process
exits with an error or is killed, the others are ended too (SIGTERM, then SIGKILL after
``--grace`` seconds), as ``srun`` does, because a process of a distributed job that lost a peer
would otherwise wait for it in a collective. The launcher exits with the first failing exit code
(128 + signal for a killed process), or 0 when all succeeded; ``--timeout`` ends all of them
after that many seconds (exit code 124).

A sweep's store keeps every chunk a process finished, so a job that was ended resumes when it
is launched again (docs/scaling.md). For a cluster use the scheduler (``srun``) instead: the
same script reads SLURM's variables. No physical units (times in seconds).
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence

from .distributed import ENV_COORDINATOR, ENV_NUM_PROCESSES, ENV_PROCESS_ID

__all__ = ["launch", "main", "free_port"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now [-]. Source: the OS (bind port 0)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _exit_code(rc: int) -> int:
    return 128 - rc if rc < 0 else rc


def _end(procs: list[subprocess.Popen], grace_s: float) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + grace_s
    for p in procs:
        try:
            p.wait(max(deadline - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def launch(
    command: Sequence[str],
    n: int,
    *,
    port: int | None = None,
    timeout_s: float | None = None,
    grace_s: float = 5.0,
    env: dict[str, str] | None = None,
) -> int:
    """Run ``command`` (an argv list, e.g. ``[sys.executable, "script.py"]``) as ``n``
    processes of one distributed job on this host; return the exit code (module docstring).

    Args:
        command: the program and its arguments, as for :class:`subprocess.Popen`.
        n: number of processes [-], >= 1.
        port: the coordinator's port on 127.0.0.1 [-]; default a free one.
        timeout_s: end all processes after this many seconds [s] (exit code 124); None waits.
        grace_s: seconds [s] between SIGTERM and SIGKILL when ending the others.
        env: environment for the processes (default this one's), plus the launcher's variables.

    Source: the process model of ``jax.distributed.initialize`` (one coordinator, process ids
    0 ... n-1), with the ending-on-failure of SLURM's ``srun``.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n (number of processes) must be an integer >= 1; got {n!r}")
    if not command:
        raise ValueError("command must name a program to run; got an empty command")
    if timeout_s is not None and not timeout_s > 0:
        raise ValueError(f"timeout_s must be positive seconds or None; got {timeout_s!r}")
    port = free_port() if port is None else port
    base = dict(os.environ if env is None else env)
    procs: list[subprocess.Popen] = []
    try:
        for i in range(n):
            e = {
                **base,
                ENV_COORDINATOR: f"127.0.0.1:{port}",
                ENV_NUM_PROCESSES: str(n),
                ENV_PROCESS_ID: str(i),
            }
            procs.append(subprocess.Popen(list(command), env=e))
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            codes = [p.poll() for p in procs]
            failed = [c for c in codes if c not in (None, 0)]
            if failed:
                _end(procs, grace_s)
                return _exit_code(failed[0])
            if all(c == 0 for c in codes):
                return 0
            if deadline is not None and time.monotonic() > deadline:
                _end(procs, grace_s)
                return 124
            time.sleep(0.05)
    except BaseException:  # e.g. Ctrl-C: take the job down with the launcher
        _end(procs, grace_s)
        raise


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (module docstring); returns the exit code (no physical units).

    Source: :func:`launch`, with :mod:`argparse`.
    """
    ap = argparse.ArgumentParser(
        prog="python -m maglev_jax.launch",
        description="Run a script as N jax.distributed processes on this host.",
    )
    ap.add_argument("-n", "--nproc", type=int, required=True, help="number of processes")
    ap.add_argument("--port", type=int, default=None, help="coordinator port (default: free)")
    ap.add_argument("--timeout", type=float, default=None, help="end all after S seconds")
    ap.add_argument("--grace", type=float, default=5.0, help="SIGTERM-to-SIGKILL seconds")
    ap.add_argument("-m", dest="module", default=None, help="run a module (as python -m)")
    ap.add_argument("script", nargs="?", help="the script (unless -m)")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="its arguments")
    a = ap.parse_args(argv)
    if a.nproc < 1:
        ap.error(f"-n must be >= 1; got {a.nproc}")
    if a.module:
        rest = ([a.script] if a.script else []) + a.args
        command = [sys.executable, "-m", a.module, *rest]
    elif a.script:
        command = [sys.executable, a.script, *a.args]
    else:
        ap.error("name a script, or a module with -m")
    return launch(command, a.nproc, port=a.port, timeout_s=a.timeout, grace_s=a.grace)


if __name__ == "__main__":
    sys.exit(main())
