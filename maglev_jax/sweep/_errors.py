r"""The errors :func:`~maglev_jax.sweep.sweep` raises beyond ``TypeError``/``ValueError``: a stalled
chunk (the watchdog) and a store held by another writer."""

from __future__ import annotations


class SweepStalledError(TimeoutError):
    r"""A chunk of :func:`sweep` did not finish within ``watchdog_s`` seconds [s].

    Raised by the watchdog (module docstring, "Watchdog"; Source: the jaxlib CPU thread-pool
    deadlock it guards against, docs/known-issues.md). Every chunk finished before it is saved in
    the store and the store's lock is released, so rerunning the same sweep resumes. The stuck XLA
    computation cannot be cancelled: the process should exit (the waiting worker thread is a
    daemon). No physical units besides the times, which are in seconds.

    Attributes:
        chunk: 0-based index of the chunk that stalled [-].
        n_chunks: number of chunks of the sweep [-].
        elapsed_s: time waited for the chunk [s].
        watchdog_s: the limit that was exceeded [s].
        store: the store path, or None without a store.
        chunks_saved: chunks of the store finished, before and in this call [-].
    """

    def __init__(
        self,
        message,
        *,
        chunk=None,
        n_chunks=None,
        elapsed_s=None,
        watchdog_s=None,
        store=None,
        chunks_saved=None,
    ):
        super().__init__(message)
        self.chunk = chunk
        self.n_chunks = n_chunks
        self.elapsed_s = elapsed_s
        self.watchdog_s = watchdog_s
        self.store = store
        self.chunks_saved = chunks_saved


class SweepStoreLockedError(RuntimeError):
    r"""Another writer holds the sweep store's lock ``PATH/.lock``; no physical units.

    Raised by :func:`sweep` at once (it does not wait) when another process or thread is writing
    the same store (module docstring, "Store"; Source: the ``O_CREAT | O_EXCL`` lock-file
    idiom, POSIX ``open(2)``). ``holder`` is the lock's JSON content (``host``, ``pid``,
    ``since``, ...), or ``{}`` if unreadable. Wait for the other writer, or use another store
    path; if no process uses the store any more (a crash on another host, say), delete
    ``PATH/.lock`` and rerun. A lock left by a dead process on this host is taken over
    automatically, with a :class:`RuntimeWarning`.
    """

    def __init__(self, message, *, store=None, holder=None):
        super().__init__(message)
        self.store = store
        self.holder = holder if holder is not None else {}
