r"""Grid sweeps: one compiled, device-sharded, chunked and resumable evaluation of a pure JAX
function over the Cartesian product of named axes, returned as an :class:`xarray.Dataset`.

.. math::

    \text{out}[i_1, \dots, i_m] = f(a_1 = x_{1,i_1}, \dots, a_m = x_{m,i_m})

A parameter study (speeds x roughness seeds x designs) is a function of one case,
``fn(speed=..., seed=...) -> {"carbody_acc_rms": ..., "gap_psd": ...}``, and a dict of axes.
:func:`sweep` flattens the product row-major (the last axis varies fastest, axes in the dict's
order) into ``N`` cases, cuts them into chunks of ``chunk_size`` cases and evaluates every chunk
with the *same* compiled ``jax.jit(jax.vmap(fn))``: the program is traced and compiled once
(``.lower().compile()``, timed separately as ``compile_time_s``); the last chunk is padded by
repeating its last case and the padding is dropped.

Devices
    The batch axis of a chunk is sharded over all of ``jax.devices()``: a one-axis
    :class:`jax.sharding.Mesh` named ``"cases"`` and ``NamedSharding(mesh, P("cases"))`` for the
    inputs and outputs. The compiled batch is ``min(chunk_size, N)`` rounded up to a multiple of
    the device count (padding as above), so a chunk in the store always holds exactly
    ``chunk_size`` cases (the last one fewer) whatever the device count: a store written on one
    GPU can be finished on four. With one device the sharding is a no-op. Cases are independent,
    so results agree between device counts to rounding (tested 1 vs 4 forced CPU devices, 1e-12).

Result
    One data variable per output with dims ``(*axis names, f"{output}_dim0", ...)`` (the extra
    dims of array-valued outputs carry no coordinates), coordinates = the axis values with their
    dtypes (integer seeds stay integers, and ``fn`` receives them as integers, so it may call
    ``jax.random.key(seed)``), ``attrs["units"]`` on every variable and coordinate named in
    ``units``. Dataset attrs record the sweep: ``axis_names``, ``axis_sizes``, ``n_cases``,
    ``chunk_size``, ``batch_size``, ``n_chunks``, ``n_devices``, ``n_processes``, ``fn``
    (module:qualname), ``fn_source_sha256``, ``fn_closure_sha256`` (with a store; ``""``
    without), ``fingerprint``, ``store``, ``watchdog_s`` (0 when off), ``wall_time_s``,
    ``compile_time_s`` (0 when nothing was computed), ``cases_per_s`` (cases computed in this call
    per second of the chunk loop; 0 when nothing was computed), ``chunks_loaded``,
    ``chunks_computed``, ``jax_version``, ``backend``, and the caller's ``attrs`` (converted to
    JSON values: numpy scalars/arrays to numbers/lists, tuples to lists, paths to strings, nested
    dicts to JSON strings; ``None`` values are dropped so the dataset stays netCDF-writable).

Store (``store=PATH``, a directory; the store *is* the dataset on disk)
    ``meta.json``: the sweep's identity -- ``format``, ``fn`` (``module``, ``qualname``,
    ``source_sha256`` of ``inspect.getsource(fn)`` or ``null``, ``closure_sha256`` of what ``fn``
    closes over and reads, see below), ``fingerprint``, ``axes`` (names, dtypes, sizes, the values
    themselves) and ``axes_sha256`` (over names, dtypes and value bytes), ``chunk_size``,
    ``n_cases``, ``n_chunks``, and ``identity_sha256``, the SHA-256 of all of these; then
    ``outputs`` (``[{name, shape, dtype}]``; meta.json is written only once ``fn`` has traced, so
    a failed trace leaves an empty, reusable directory) and the presentation fields ``units`` and
    ``attrs`` (not part of the identity; the latest call's win).
    ``chunk_{i:06d}.npz``: one per finished chunk, one array per output shaped
    ``(cases in chunk, *output shape)``, plus ``__identity__`` (the sweep's ``identity_sha256``)
    and ``__chunk__`` (the chunk index ``i``); output names of the form ``__name__`` are reserved.
    Every file is written to a temporary name in the same directory and moved into place with
    :func:`os.replace`, so a killed run leaves only whole files and a reader never sees a
    half-written one. Calling :func:`sweep` again with the same arguments resumes: valid chunks
    are loaded, not recomputed (``chunks_loaded``/``chunks_computed`` in the attrs), and the
    result equals an uninterrupted run exactly (same compiled program and batch; resuming on
    another device count also works, agreeing to rounding). A chunk file that is unreadable
    (e.g. truncated), has other shapes, or records another sweep's identity or another chunk
    index (a file copied or renamed by hand) is recomputed with a :class:`RuntimeWarning`, never
    loaded. A store whose identity differs (other axes or axis values, other fn, other source,
    other closure values or globals, other fingerprint, other chunk_size, other output shapes)
    is refused with a ``ValueError`` naming the field (``'fn closure/globals'`` for what ``fn``
    closes over): a store is never mixed, and a changed parameter never returns old results.
    :func:`open_store` rebuilds the dataset from a complete store; it checks every chunk's
    identity and index and refuses an incomplete or inconsistent store with a ``ValueError``
    naming the chunks. A store of another ``format`` (e.g. ``maglev_jax.sweep/1``, whose chunks
    carry no identity and cannot be verified) is refused by both with a ``ValueError``: rerun
    the sweep into a new store path.

    One writer per store: :func:`sweep` holds ``PATH/.lock`` while it works, created atomically
    (``os.open`` with ``O_CREAT | O_EXCL``) and holding JSON ``{host, pid, since, since_unix,
    token, program}``; it is removed when the call ends, also on an error. A second writer is
    refused at once with :class:`SweepStoreLockedError` naming the holder (host, pid, since
    when); it does not wait. A lock left by a dead process *on this host* (its pid no longer
    exists, e.g. after SIGKILL) is taken over with a :class:`RuntimeWarning`. A lock from another
    host cannot be checked: if you are sure no process uses the store any more, delete
    ``PATH/.lock`` and rerun. Readers (:func:`open_store`) take no lock; they see only whole
    files and refuse an unfinished store.

    The identity of ``fn`` is its module, qualname and source text, plus ``closure_sha256``, a
    hash of the *values* ``fn`` depends on beyond its source, computed once per call with a
    store (without one it is neither computed nor can it refuse anything): its closure
    cells (``fn.__closure__``), its default arguments, the module globals its code reads
    (``LOAD_GLOBAL`` in ``fn.__code__`` and the code nested in it, i.e. the names of
    ``co_names`` that are globals), the arguments and keywords of a :func:`functools.partial`,
    the instance of a bound method or callable object. Values hashed: numbers, strings, bools,
    ``None``, numpy and JAX arrays (dtype, shape, bytes; PRNG keys by their key data) and pytrees
    of them (tuples, lists, dicts, equinox Modules; :func:`jax.tree_util.tree_flatten`, the
    treedef's text with memory addresses blanked, plus every leaf). Modules, classes and
    functions read as globals count by their name only (a global closure made by a factory is
    hashed as below); a function held in a closure cell, a partial or a pytree leaf is hashed by
    its name and source and, recursively, its own closure, defaults and globals -- except
    functions of installed libraries (the standard library, ``site-packages``), which count by
    name only. So two closures made by the same factory over different parameters have
    different identities. A value that cannot be hashed (an arbitrary object, a lock, a file)
    is refused with a ``ValueError`` asking for ``fingerprint=``; with a fingerprint such values
    are skipped (the fingerprint stands for them) and the rest is still hashed. Not covered, so
    put them in ``fingerprint=`` (any string, e.g. ``repr(params)`` or a version tag):
    attributes read through a module (``cfg.GAIN``), the code of the functions ``fn`` calls by
    global name, and library versions.

Watchdog (``watchdog_s``; default 600 s, or ``$MAGLEV_SWEEP_WATCHDOG_S``)
    A vmapped batch can wedge inside XLA on CPU: jaxlib 0.10's batch-parallel LAPACK kernels
    (``jnp.linalg.eig``/``solve``/... over a large batch) block threads of XLA's intra-op pool,
    and two of them at once on a two-core machine wait for each other forever at 0 % CPU
    (docs/known-issues.md, with the upstream references; the library's own ``freqresp`` no longer
    calls LAPACK by default). The user-side workaround for a case function of one's own is the
    environment variable ``PJRT_NPROC=1`` (set before JAX starts; it makes XLA's CPU pool
    single-threaded). So each chunk's computation --
    dispatching the compiled program and waiting for its outputs on the host (the
    device-to-host transfer that blocks until they are ready) -- runs in a daemon worker thread
    while the calling thread waits at most ``watchdog_s`` seconds for it. (The calling thread
    builds the chunk's input arrays, so a thread-local JAX config such as a ``jax.enable_x64``
    context applies; the worker computes chunk ``i + 1`` while the calling thread saves chunk
    ``i``.) Past that, :func:`sweep` raises :class:`SweepStalledError` (a :class:`TimeoutError`)
    naming the chunk, the number of chunks, the time waited and the store; every chunk finished
    before it is already on disk and the lock is released, so a rerun resumes. The stuck XLA
    computation cannot be cancelled, and the process should not go on using JAX: let it exit
    (the worker is a daemon and writes nothing to the store; with a callback stuck forever the
    interpreter exited normally in our tests, but if it hangs at exit, end it with ``os._exit``
    or a signal) and rerun, with ``PJRT_NPROC=1`` or without the LAPACK calls. The default,
    600 s, is far above a chunk of the studies here (seconds) and short enough that a wedged run
    fails within minutes instead of never. Set ``watchdog_s`` higher for chunks that
    legitimately take longer, or ``None`` to wait forever; for scripts that do not pass it, the
    environment variable ``MAGLEV_SWEEP_WATCHDOG_S`` (seconds, or ``off``) replaces the default
    (an explicit argument wins over it). Compilation is not timed by the watchdog.

Progress
    ``progress=True`` shows a ``tqdm`` bar over cases (unit ``"case"``, total ``N``, updated per
    chunk, so it shows cases/s and the time left) with postfix ``"chunk i/n"``; loaded chunks
    count as done from the start. ``on_chunk(i, n_chunks)`` is called after chunk ``i`` has been
    computed and (with a store) saved; loaded chunks do not trigger it. It is meant for tests and
    for custom logging/checkpoint hooks.

Several hosts (written, but untested here: only single-process runs are tested)
    After ``jax.distributed.initialize()`` on every host, every process calls :func:`sweep` with
    the same arguments. ``jax.devices()`` then lists the devices of all hosts and the mesh spans
    them all. Every process builds the same chunk inputs (they are a function of ``axes`` only) and
    makes global arrays with :func:`jax.make_array_from_callback` (each process fills only its
    addressable shards; the single-process path uses the same call); the outputs are gathered to
    every process with :func:`jax.experimental.multihost_utils.process_allgather` (``tiled=True``),
    so every process returns the full dataset. Only ``jax.process_index() == 0`` writes the store,
    holds its lock and shows the progress bar; the watchdog runs in every process (a stalled
    process raises, the others then wait in the next collective: end them all). The store must
    be on a file system all hosts see; which chunks are already done is decided by process 0 and
    broadcast (:func:`~jax.experimental.multihost_utils.broadcast_one_to_all`), and the processes
    synchronise after writing the metadata and at the end
    (:func:`~jax.experimental.multihost_utils.sync_global_devices`). All of this is guarded by
    ``jax.process_count() > 1``.
"""

# The public names, then (as redundant aliases) the private ones tests/test_sweep*.py use: the
# watchdog's environment default and the closure/globals hash.
from ._driver import sweep
from ._errors import SweepStalledError, SweepStoreLockedError
from ._identity import _dependency_sha256 as _dependency_sha256
from ._reader import open_store
from ._store import STORE_FORMAT
from ._watchdog import _WATCHDOG_DEFAULT as _WATCHDOG_DEFAULT
from ._watchdog import DEFAULT_WATCHDOG_S
from ._watchdog import _resolve_watchdog as _resolve_watchdog

__all__ = [
    "sweep",
    "open_store",
    "STORE_FORMAT",
    "DEFAULT_WATCHDOG_S",
    "SweepStalledError",
    "SweepStoreLockedError",
]

# The public objects are defined in private modules; they are documented (and pickled, and
# named in tracebacks) as members of maglev_jax.sweep.
for _obj in (sweep, open_store, SweepStalledError, SweepStoreLockedError):
    _obj.__module__ = __name__
del _obj
