r"""One script for a laptop, several local processes and a cluster: :func:`initialize` starts JAX's
distributed runtime when the environment asks for several processes, and does nothing otherwise.

Where the processes come from, in this order (the first that applies wins):

1. the arguments of :func:`initialize`;
2. ``MAGLEV_COORDINATOR_ADDRESS``, ``MAGLEV_NUM_PROCESSES``, ``MAGLEV_PROCESS_ID`` -- set by
   the one-host launcher ``python -m maglev_jax.launch -n N script.py ...``
   (:mod:`maglev_jax.launch`);
3. JAX's own ``JAX_COORDINATOR_ADDRESS`` with ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``;
4. a SLURM job step with more than one task (``SLURM_JOB_ID`` and ``SLURM_NTASKS`` > 1, i.e.
   ``srun``): JAX's SLURM detection derives the coordinator (the first node of the step), the
   number of processes and each one's id; also Open MPI's ``mpirun`` (``OMPI_MCA_orte_hnp_uri``).

With none of them it is one process and :func:`initialize` returns False without touching JAX.
Before starting the runtime it selects gloo CPU collectives (``jax_cpu_collectives_implementation``)
unless one is configured, so that a CPU-only job's collectives work (on GPUs the device
collectives are used as usual). Source: ``jax.distributed.initialize`` (JAX's documentation,
"Multi-process"); the sweep over several processes is in :mod:`maglev_jax.sweep` ("Several
processes") and docs/scaling.md.

No physical units: process counts and ids [-], timeouts [s].
"""

from __future__ import annotations

import os
from dataclasses import dataclass

__all__ = ["initialize", "ProcessInfo", "ENV_COORDINATOR", "ENV_NUM_PROCESSES", "ENV_PROCESS_ID"]

#: Environment variables the launcher sets (and a user may set by hand).
ENV_COORDINATOR = "MAGLEV_COORDINATOR_ADDRESS"
ENV_NUM_PROCESSES = "MAGLEV_NUM_PROCESSES"
ENV_PROCESS_ID = "MAGLEV_PROCESS_ID"


@dataclass(frozen=True)
class ProcessInfo:
    """Where this process stands after :func:`initialize` (no physical units).

    Source: ``jax.process_index()`` / ``jax.process_count()`` and where the settings came from.
    """

    #: this process's index, 0 ... num_processes - 1 [-]
    process_id: int
    #: number of processes of the job [-]
    num_processes: int
    #: ``"single"``, ``"arguments"``, ``"maglev"`` (launcher variables), ``"jax"`` (JAX_*) or
    #: ``"cluster"`` (SLURM / Open MPI detection)
    source: str

    @property
    def multiprocess(self) -> bool:
        """More than one process [-]."""
        return self.num_processes > 1


def _int_env(name: str) -> int | None:
    text = os.environ.get(name, "").strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"${name} must be an integer; got {text!r}") from None


def _check_counts(num_processes, process_id, where: str) -> None:
    for name, v in (("num_processes", num_processes), ("process_id", process_id)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise TypeError(f"{where}: {name} must be an integer; got {v!r}")
    if num_processes < 1:
        raise ValueError(f"{where}: num_processes must be >= 1; got {num_processes}")
    if not 0 <= process_id < num_processes:
        raise ValueError(
            f"{where}: process_id must be in 0 ... {num_processes - 1} (num_processes "
            f"{num_processes}); got {process_id}"
        )


def _settings(coordinator_address, num_processes, process_id):
    """``(coordinator, num_processes, process_id, source)``; coordinator None = let JAX detect
    the cluster; source "single" = one process."""
    given = (coordinator_address, num_processes, process_id)
    if any(v is not None for v in given):
        if any(v is None for v in given):
            raise ValueError(
                "initialize: give all of coordinator_address, num_processes and process_id, or "
                "none of them (to read the environment)"
            )
        _check_counts(num_processes, process_id, "initialize")
        return coordinator_address, num_processes, process_id, "arguments"
    for prefix, source in (("MAGLEV", "maglev"), ("JAX", "jax")):
        addr = os.environ.get(f"{prefix}_COORDINATOR_ADDRESS", "").strip()
        n = _int_env(f"{prefix}_NUM_PROCESSES")
        pid = _int_env(f"{prefix}_PROCESS_ID")
        if addr or n is not None or pid is not None:
            if not addr or n is None or pid is None:
                raise ValueError(
                    f"${prefix}_COORDINATOR_ADDRESS, ${prefix}_NUM_PROCESSES and "
                    f"${prefix}_PROCESS_ID must be set together; got {addr!r}, {n!r}, {pid!r}"
                )
            _check_counts(n, pid, f"${prefix}_* environment")
            return addr, n, pid, source
    slurm_tasks = _int_env("SLURM_NTASKS") if os.environ.get("SLURM_JOB_ID") else None
    if (slurm_tasks or 0) > 1 or os.environ.get("OMPI_MCA_orte_hnp_uri"):
        return None, None, None, "cluster"
    return None, 1, 0, "single"


def initialize(
    coordinator_address: str | None = None,
    num_processes: int | None = None,
    process_id: int | None = None,
    *,
    timeout_s: int = 300,
) -> ProcessInfo:
    """Start JAX's distributed runtime if this job has several processes (module docstring).

    Call it at the top of a script, before any JAX computation. Calling it again after a
    successful start returns the same answer.

    Args:
        coordinator_address: ``host:port`` of process 0's coordinator, or None to read the
            environment (then ``num_processes`` and ``process_id`` must be None too).
        num_processes: number of processes [-].
        process_id: this process's index [-], 0 ... num_processes - 1.
        timeout_s: how long [s] to wait for all processes to connect (JAX's
            ``initialization_timeout``).

    Returns:
        :class:`ProcessInfo` (``process_id``, ``num_processes``, ``source``).

    Raises:
        TypeError / ValueError for inconsistent arguments or environment variables, naming
        them; RuntimeError if JAX has already started its backends in a single process (the
        runtime must come first).

    Source: ``jax.distributed.initialize`` and its cluster detection (SLURM, Open MPI).
    """
    import jax

    if isinstance(timeout_s, bool) or not isinstance(timeout_s, int) or timeout_s < 1:
        raise ValueError(f"timeout_s must be a positive integer of seconds; got {timeout_s!r}")
    if jax.distributed.is_initialized():
        return ProcessInfo(jax.process_index(), jax.process_count(), "already")
    addr, n, pid, source = _settings(coordinator_address, num_processes, process_id)
    if source == "single":
        return ProcessInfo(0, 1, source)
    from jax._src import xla_bridge

    if xla_bridge.backends_are_initialized():
        raise RuntimeError(
            "maglev_jax.distributed.initialize() must be called before any JAX computation "
            "(JAX's backends are already running in this process); call it at the top of the "
            "script"
        )
    if jax.config.jax_cpu_collectives_implementation in (None, "", "none"):
        jax.config.update("jax_cpu_collectives_implementation", "gloo")
    if source == "cluster":
        jax.distributed.initialize(initialization_timeout=timeout_s)
    else:
        jax.distributed.initialize(
            coordinator_address=addr,
            num_processes=n,
            process_id=pid,
            initialization_timeout=timeout_s,
        )
    return ProcessInfo(jax.process_index(), jax.process_count(), source)
