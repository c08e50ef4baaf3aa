r"""Grid sweeps: one compiled, device-sharded, chunked and resumable evaluation of a pure JAX
function over the Cartesian product of named axes, returned as an :class:`xarray.Dataset`.

.. math::

    \text{out}[i_1, \dots, i_m] = f(a_1 = x_{1,i_1}, \dots, a_m = x_{m,i_m})

A parameter study (speeds x roughness seeds x designs) is a function of one case,
``fn(speed=..., seed=...) -> {"carbody_acc_rms": ..., "gap_psd": ...}``, and a dict of axes.
:func:`sweep` cuts the grid of ``N`` cases (axes in the dict's order) into *chunks*, rectangular
blocks of the grid: the last axes whole while their product fits in ``chunk_size``, then a run
of the next axis, one value of the axes before it (e.g. 1000 x 1000 cases with
``chunk_size=16384`` are blocks of 16 x 1000; ``chunk_size`` is the most cases a chunk holds).
Chunks are numbered row-major over the grid of blocks, the cases of a block row-major within it;
blocks at the grid's far edges are cut short. Every chunk is evaluated with the *same* compiled
``jax.jit(jax.vmap(fn))``: the program is traced and compiled once (``.lower().compile()``, timed
separately as ``compile_time_s``) for a batch of one whole block; a shorter chunk is padded by
repeating its last case and the padding is dropped. A chunk is exactly one zarr chunk of every
output in the store, so every chunk is written whole, by one process, independently of the
others.

Devices
    The batch axis of a chunk is sharded over this process's devices (``jax.local_devices()``):
    a one-axis :class:`jax.sharding.Mesh` named ``"cases"`` and ``NamedSharding(mesh,
    P("cases"))`` for the inputs and outputs. The compiled batch is the block's case count
    rounded up to a multiple of the local device count (padding as above), so the chunks of a
    store do not depend on the device count: a store written on one GPU can be finished on
    four. With one device the sharding is a no-op. Cases are independent, so results agree
    between device counts to rounding (tested 1 vs 4 forced CPU devices, 1e-12).

Result
    One data variable per output with dims ``(*axis names, f"{output}_dim0", ...)`` (the extra
    dims of array-valued outputs carry no coordinates), coordinates = the axis values with their
    dtypes (integer seeds stay integers, and ``fn`` receives them as integers, so it may call
    ``jax.random.key(seed)``), ``attrs["units"]`` on every variable and coordinate named in
    ``units``. Without a store the dataset is in memory. With a store it is the store itself,
    opened lazily (``xarray.open_zarr``, nothing read until used): memory does not grow with the
    number of cases. Dataset attrs record the sweep: ``axis_names``, ``axis_sizes``,
    ``n_cases``, ``chunk_size``, ``chunk_block`` (the block's shape), ``batch_size``,
    ``n_chunks``, ``n_devices`` (all processes'), ``n_local_devices``, ``n_processes``, ``fn``
    (module:qualname), ``fn_source_sha256``, ``fn_closure_sha256`` (with a store; ``""``
    without), ``fingerprint``, ``store``, ``store_format`` (``""`` without a store),
    ``watchdog_s`` (0 when off), ``wall_time_s``, ``compile_time_s`` (0 when nothing was
    computed), ``cases_per_s`` (cases computed in this call, by all processes, per second of the
    chunk loop; 0 when nothing was computed), ``chunks_loaded``, ``chunks_computed``,
    ``jax_version``, ``backend``, and the caller's ``attrs`` (converted to JSON values: numpy
    scalars/arrays to numbers/lists, tuples to lists, paths to strings, nested dicts to JSON
    strings; ``None`` values are dropped so the dataset stays netCDF-writable).

Store (``store=PATH``, a directory; the store *is* the dataset on disk, a zarr v3 group)
    One array per output, shaped ``(*axis sizes, *output shape)`` and chunked as the sweep's
    blocks, with ``dimension_names`` and a ``units`` attribute; one coordinate array per axis;
    the dataset's attrs (the identity attrs and the caller's ``attrs``) as the group's
    attributes; consolidated metadata. ``xarray.open_zarr(PATH)`` opens it as the dataset
    (lazily; with dask installed, ``chunks={}`` gives dask arrays chunked as the sweep).
    Every zarr chunk is compressed (zstd) and carries a CRC-32C, so a damaged file fails to
    decode rather than returning numbers. ``PATH/_sweep/`` holds what makes it a sweep store:
    its attributes hold the sweep's identity -- ``format``, ``fn`` (``module``, ``qualname``,
    ``source_sha256`` of ``inspect.getsource(fn)`` or ``null``, ``closure_sha256`` of what
    ``fn`` closes over and reads, see below), ``fingerprint``, ``axes`` (names, dtypes, sizes,
    the values themselves) and ``axes_sha256`` (over names, dtypes and value bytes),
    ``chunk_size``, ``block``, ``n_cases``, ``n_chunks``, and ``identity_sha256``, the SHA-256
    of all of these; then ``outputs`` (``[{name, shape, dtype}]``; the arrays are created only
    once ``fn`` has traced, so a failed trace leaves an empty, reusable directory) and the
    presentation fields ``units`` and ``attrs`` (not part of the identity; the latest call's
    win). ``_sweep/records`` holds one 72-byte record per chunk -- the identity digest, the
    chunk's index and the SHA-256 of the chunk's data -- written *after* the chunk's data; a
    chunk is finished only when its record matches (output names ``_sweep`` and ``__name__``
    are reserved). Zarr writes every file to a temporary name and renames it into place; a
    killed writer leaves only whole files, plus temporaries that the next writer removes.
    Calling :func:`sweep` again with the same arguments resumes: process 0 reads every finished
    chunk back, one at a time, and checks it against its record; valid chunks are kept, not
    recomputed (``chunks_loaded``/``chunks_computed`` in the attrs), and the result equals an
    uninterrupted run exactly (same compiled program and batch; resuming on another device or
    process count also works, agreeing to rounding). A chunk whose data is unreadable (e.g.
    truncated) or does not match its record (a file copied by hand), or whose record belongs to
    another sweep or another chunk, is recomputed with a :class:`RuntimeWarning`, never used. A
    store whose identity differs (other axes or axis values, other fn, other source, other
    closure values or globals, other fingerprint, other chunk_size, other output shapes) is
    refused with a ``ValueError`` naming the field (``'fn closure/globals'`` for what ``fn``
    closes over): a store is never mixed, and a changed parameter never returns old results.
    :func:`open_store` opens a complete store lazily; it checks every chunk's record (and with
    ``verify=True`` its data) and refuses an incomplete or inconsistent store with a
    ``ValueError`` naming the chunks. A store of another ``format`` (format 2 was one ``.npz``
    per chunk plus ``meta.json``; format 1 had no per-chunk identity) is refused by both with a
    ``ValueError``: rerun the sweep into a new store path.

    One writer per store: :func:`sweep` (process 0 of a multi-process sweep, for all of them)
    holds ``PATH/.lock`` while it works, created atomically (``os.open`` with ``O_CREAT |
    O_EXCL``) and holding JSON ``{host, pid, since, since_unix, token, program}``; it is removed
    when the call ends, also on an error. A second writer is refused at once with
    :class:`SweepStoreLockedError` naming the holder (host, pid, since when); it does not wait.
    A lock left by a dead process *on this host* (its pid no longer exists, e.g. after SIGKILL)
    is taken over with a :class:`RuntimeWarning`. A lock from another host cannot be checked:
    if you are sure no process uses the store any more, delete ``PATH/.lock`` and rerun.
    Readers (:func:`open_store`, ``xarray.open_zarr``) take no lock; :func:`open_store` refuses
    an unfinished store, while ``xarray.open_zarr`` shows the fill value (NaN, or 0 for
    integers) where a chunk is not written yet.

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

Several processes (tested: two ``jax.distributed`` processes on one host, CPU and gloo
collectives, tests/test_sweep_distributed.py; several hosts and GPUs are not tested here)
    After ``jax.distributed.initialize()`` (or :func:`maglev_jax.distributed.initialize`, which
    reads the launcher's, JAX's or SLURM's environment) every process calls :func:`sweep` with
    the same arguments. The chunks left to compute are dealt out round-robin: process ``p`` of
    ``P`` computes chunks ``p, p + P, p + 2P, ...`` of that list, each on its own local devices,
    and writes them to the store itself -- no collective per chunk, no gather, no process-0
    bottleneck. Process 0 takes the lock, checks the store, decides which chunks are finished
    and creates the arrays; the decision is broadcast
    (:func:`~jax.experimental.multihost_utils.broadcast_one_to_all`), and if process 0 fails at
    any of these steps every process raises. At the end the processes exchange whether their
    chunks succeeded (one ``process_allgather`` of a flag); a process that failed re-raises and
    the others raise a ``RuntimeError`` naming it. Every process then returns the whole dataset,
    lazily over the shared store. Without a store each process keeps its chunks in memory and
    they are gathered to every process (``process_allgather``) -- the whole result in memory on
    each, fine for small sweeps only. The store must be on a file system all processes see. A
    process that dies (SIGKILL, a node lost) leaves the others waiting in that final exchange or
    failing in it: end the job (:mod:`maglev_jax.launch` and ``srun`` end the others), then
    launch all processes again: every chunk any process finished is kept. The progress bar
    (process 0 only) counts process 0's own chunks. docs/scaling.md has the launcher, the SLURM
    and the GPU recipes.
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
