r"""Benchmark: ``maglev_jax.sweep`` on several processes and at a million cases, and what a
100-million-case study would take on GPUs.

(a) One time-domain sweep on 1 and on 2 processes. The speed–roughness case of
    ``studies/speed_roughness_sweep.py`` (GA heave model, pad-averaged random-walk guideway,
    exact ``lti.lsim`` at 1 kHz; RMS and Wk-weighted acceleration, gap statistics) over
    64 speeds × 64 seeds × 8 s, chunks of 64 cases. Each run is a child job started with
    ``maglev_jax.launch.launch`` (``n = 1`` and ``n = 2``): every process calls
    ``maglev_jax.distributed.initialize()`` first, then turns float64 on as this study does, and
    runs the same ``sweep`` into a fresh zarr store; each process computes every second chunk.
    The 1- and 2-process jobs alternate, ``--repeats`` (2) times; after each pair the two stores
    are reopened with ``open_store`` and compared (``max_rel_diff_vs_single``: the largest
    |a − b| / max |a| over all outputs, the worst pair). ``cases_per_s_1proc`` / ``_2proc`` are
    the best over the repeats of the sweep's own ``cases_per_s`` (process 0's: all cases over
    the chunk loop's wall time, compile excluded; compile times reported apart). This machine
    has 2 cores and both processes run on them, each with its own XLA thread pool: the ratio
    shows how the multi-process path does on shared cores, not scaling on more hardware.

(b) A million-case frequency-domain design sweep streamed to a zarr store. The GA two-dof heave
    model (half full, 20 m/s: m1, m2, k1, c1 of ``heave2dof.Params.ga_urban_maglev``) over
    secondary stiffness k2 (1000 values, ¼–4 × 3.317e5 N/m) × damping c2 (1000 values,
    0.05–5 × 2.8e4 N·s/m): per case |T(jω)| = |z2/r| at 64 log-spaced frequencies 0.1–20 Hz,
    from the closed form T = (c1 s + k1)(c2 s + k2) / (a d − (c2 s + k2)²), a = m1 s² +
    (c1 + c2) s + k1 + k2, d = m2 s² + c2 s + k2, s = jω, computed and stored in float64
    (512 B per case, 512 MB uncompressed). The closed form, not ``heave2dof.freqresp_guideway``:
    that path balances A in a 40-step ``fori_loop`` whose body XLA's cost analysis would count
    once, spoiling (c)'s FLOP count. It runs in a child process (``chunk_size`` 20 000,
    no progress bar), so the peak resident set size (Linux's ``VmHWM`` at its end) is the sweep's
    own; the acceptance limit is 1500 MB (MB = 10⁶ bytes). Then this process times
    ``open_store`` and the growth of its resident memory while opening (it must not load the
    data), compares three cases read from the store with an independent numpy evaluation of the
    same model (``numpy.linalg.solve`` of (jωI − A) x = B for the state space of
    ``heave2dof.state_space``, ṙ = jω r), reads the whole store block by block for the peak
    transmissibility over (k2, c2) (the figure: the largest of the 64 samples, so a lightly
    damped resonance between two samples shows as stripes; an illustration of reading the
    store, not a tuning) and measures the store's size on disk. The store is deleted afterwards
    unless ``--keep-store`` (the two small stores of (a) stay).

(c) An estimate of a 100-million-case design study (10 000 × 10 000, same case) on 1, 8 and 64
    GPUs. Measured here: FLOPs and bytes accessed per case from XLA's cost analysis of the
    compiled, vmapped case at the sweep's batch size (the case has no loops, checked on the
    compiled HLO: XLA counts a while-loop's body once, which would undercount a time-domain
    case), the pure compute rate (the compiled batch timed after warm-up with
    ``block_until_ready``) and hence the achieved CPU FLOP/s, the streamed rate of (b), whose
    difference is the host's cost per case (transfer, compression, writing), and the store's
    bytes per case on disk. Assumed (in ``summary["estimate_100M"]["assumptions"]``): H100 SXM
    peaks and sustained fractions, device-to-host and per-node file-system bandwidths, 8 GPUs
    per node, one process per GPU with a host as fast per case as this machine. Each term is
    time per GPU (or node); the estimate is their maximum, since the sweep overlaps computing a
    chunk with saving the previous one. These are reported numbers, not agreements.

Writes ``summary.json``, ``bench_scale.png`` (peak transmissibility over k2 × c2) and the stores
under ``stores/`` to ``--out`` (default ``results/bench_scale/``; results are not committed).
``--smoke``: 8 speeds × 4 seeds × 2 s and a 100 × 100 design grid, through the same code paths.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import distributed, launch, plotting, study
from maglev_jax.models import heave2dof
from maglev_jax.study import check, ours_only
from maglev_jax.sweep import STORE_FORMAT, open_store, sweep

STUDY = study.Study("bench_scale", paper="tools", kind="benchmark", order=3)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

N_PROCESSES = 2
K2_SPAN, C2_SPAN = (0.25, 4.0), (0.05, 5.0)  # the grid's range as multiples of the GA k2, c2
F_RANGE_HZ = (0.1, 20.0)
OUTPUT = "transmissibility"  # |z2 / r| [-]
MAX_REL_DIFF = 1e-12  # 1 vs 2 processes
SPOT_TOL = 1e-10  # store vs numpy, relative
RSS_LIMIT_MB = 1500.0
N_100M = 100_000_000

# the GPU estimate's assumptions (c): numbers of the hardware sheets and our stated guesses
ASSUME = {
    "gpu": "NVIDIA H100 SXM5",
    "fp64_peak_flop_s": 34e12,  # non-tensor FP64 (datasheet)
    "fp32_peak_flop_s": 67e12,  # non-tensor FP32 (datasheet)
    "sustained_fraction_of_peak": 0.25,  # fused elementwise complex arithmetic: a guess
    "hbm_bytes_s": 3.35e12,  # HBM3 (datasheet)
    "sustained_fraction_of_hbm": 0.5,  # a guess
    "device_to_host_bytes_s": 20e9,  # PCIe Gen5 x16 sustained per GPU: a guess
    "gpus_per_node": 8,
    "node_write_bytes_s": 2e9,  # per node to a shared parallel file system: a guess
}
GPU_COUNTS = (1, 8, 64)


# ---------------------------------------------------------------------------------------------
# the per-case functions


def _speed_roughness_module():
    """``studies/speed_roughness_sweep.py`` as a module (its ``make_case`` is the case of (a))."""
    name = "speed_roughness_sweep"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def base_params() -> heave2dof.Params:
    """The GA heave model, half full at 20 m/s (its k2 and c2 are swept)."""
    return heave2dof.Params.ga_urban_maglev("half")


def ga_secondary() -> tuple[float, float]:
    """The GA design's secondary (k2 [N/m], c2 [N·s/m]): the centre of the design grid."""
    p = base_params()
    return float(p.k2), float(p.c2)


def design_axes(n_k2: int, n_c2: int, n_freq: int):
    """(k2 [N/m], c2 [N·s/m], frequencies [Hz]) of the design grid."""
    k2_ga, c2_ga = ga_secondary()
    k2 = k2_ga * np.geomspace(*K2_SPAN, n_k2)
    c2 = c2_ga * np.geomspace(*C2_SPAN, n_c2)
    return k2, c2, np.geomspace(*F_RANGE_HZ, n_freq)


def make_design_case(params: heave2dof.Params, f_hz):
    """``case(k2, c2) -> {"transmissibility": |z2/r| at f_hz}`` (closed form, module docstring)."""
    m1, m2, k1, c1 = (float(getattr(params, n)) for n in ("m1", "m2", "k1", "c1"))
    omega = 2 * np.pi * np.asarray(f_hz, dtype=float)

    def case(k2, c2):
        s = 1j * jnp.asarray(omega)
        b = c2 * s + k2
        a = m1 * s**2 + (c1 + c2) * s + (k1 + k2)
        d = m2 * s**2 + b
        return {OUTPUT: jnp.abs((c1 * s + k1) * b / (a * d - b * b))}

    return case


def numpy_transmissibility(params: heave2dof.Params, k2: float, c2: float, f_hz) -> np.ndarray:
    """|z2/r| from the state space of ``heave2dof.state_space`` solved with numpy (the check)."""
    sys_ = heave2dof.state_space(params.replace(k2=k2, c2=c2)).select(outputs=("carbody_disp",))
    A, B, C, D = (np.asarray(m) for m in (sys_.A, sys_.B, sys_.C, sys_.D))
    out = []
    for w in 2 * np.pi * np.asarray(f_hz):
        b = B[:, 0] + 1j * w * B[:, 1]  # r and its rate jω r
        x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, b)
        out.append(abs((C @ x)[0] + D[0, 0] + 1j * w * D[0, 1]))
    return np.asarray(out)


# ---------------------------------------------------------------------------------------------
# the child processes


def _peak_rss_mb() -> float:
    """This process's peak resident set size [MB]: Linux's ``VmHWM`` (of this program's own
    address space: ``ru_maxrss`` also counts the parent's pages at the fork, so a child of a big
    process, e.g. a test worker, would report the parent's size), else ``ru_maxrss`` (KiB on
    Linux, bytes on macOS)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024 / 1e6
    except (OSError, ValueError, IndexError):
        pass
    scale = 1 if sys.platform == "darwin" else 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale / 1e6


def _rss_now_mb() -> float | None:
    """This process's current resident set size [MB] (Linux ``/proc``; None elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


_ATTRS = ("cases_per_s", "compile_time_s", "wall_time_s", "n_processes", "n_chunks",
          "chunks_computed", "chunks_loaded", "batch_size", "store_format")  # fmt: skip


def worker(argv) -> dict:
    """A child job's process (``bench_scale.py --worker KIND ...``): start the distributed
    runtime if the launcher asked for several processes, float64 as the parent, one sweep into
    ``--store``, and a JSON of its attrs (and peak memory) to ``--json`` with the process id."""
    info = distributed.initialize()  # first: before any JAX computation
    ap = argparse.ArgumentParser(prog="bench_scale.py --worker")
    ap.add_argument("kind", choices=("speed_roughness", "design"))
    ap.add_argument("--store", type=Path, required=True)
    ap.add_argument("--json", type=Path, required=True, help="PATH; process i writes PATH.i")
    ap.add_argument("--x64", type=int, choices=(0, 1), required=True)
    ap.add_argument("--chunk-size", type=int, required=True)
    for name in ("--n-speeds", "--n-seeds", "--n-k2", "--n-c2", "--n-freq"):
        ap.add_argument(name, type=int, default=0)
    for name in ("--t-end", "--dt", "--t-settle"):
        ap.add_argument(name, type=float, default=0.0)
    a = ap.parse_args(argv)
    jax.config.update("jax_enable_x64", bool(a.x64))
    rss_start = _peak_rss_mb()
    t0 = time.perf_counter()
    if a.kind == "speed_roughness":
        srs = _speed_roughness_module()
        speeds = np.linspace(5.0, 45.0, a.n_speeds)
        case, _, _ = srs.make_case(a.t_end, a.dt, a.t_settle, float(speeds.max()))
        ds = sweep(
            case,
            {"speed": speeds, "seed": np.arange(a.n_seeds)},
            chunk_size=a.chunk_size,
            store=a.store,
            progress=False,
            fingerprint=f"t_end={a.t_end} dt={a.dt} t_settle={a.t_settle} dx={srs.DX}",
        )
    else:
        k2, c2, f_hz = design_axes(a.n_k2, a.n_c2, a.n_freq)
        ds = sweep(
            make_design_case(base_params(), f_hz),
            {"k2": k2, "c2": c2},
            chunk_size=a.chunk_size,
            store=a.store,
            progress=False,
            units={"k2": "N/m", "c2": "N*s/m", OUTPUT: "1"},
            attrs={"model": "heave2dof GA half full, 20 m/s; |z2/r|", "f_hz": f_hz},
        )
    result = {k: ds.attrs[k] for k in _ATTRS}
    result.update(
        process_id=info.process_id,
        num_processes=info.num_processes,
        source=info.source,
        x64=bool(jax.config.jax_enable_x64),
        dtypes={k: str(v.dtype) for k, v in ds.data_vars.items()},
        sweep_call_s=time.perf_counter() - t0,
        peak_rss_before_sweep_mb=rss_start,
        peak_rss_mb=_peak_rss_mb(),  # at the end: the whole process's peak
    )
    Path(f"{a.json}.{info.process_id}").write_text(json.dumps(study.to_json(result), indent=2))
    return result


def _child(kind: str, n: int, store: Path, options: list[str], timeout_s: float) -> list[dict]:
    """Run ``bench_scale.py --worker kind`` as ``n`` launched processes (``n`` = 0: one plain
    subprocess, no launcher) on a fresh ``store``; return each process's JSON and the wall
    time."""
    if store.exists():
        shutil.rmtree(store)  # a fresh store: nothing resumed, everything timed
    store.parent.mkdir(parents=True, exist_ok=True)
    out = store.parent / f"{store.name}.json"
    for old in store.parent.glob(f"{out.name}.*"):
        old.unlink()
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", kind, "--store", str(store),
           "--json", str(out), "--x64", str(int(jax.config.jax_enable_x64)), *options]  # fmt: skip
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    if n == 0:
        rc = subprocess.run(cmd, env=env, timeout=timeout_s, check=False).returncode
    else:
        rc = launch.launch(cmd, n, timeout_s=timeout_s, env=env)
    wall = time.perf_counter() - t0
    if rc != 0:
        raise RuntimeError(f"bench_scale child ({n or 'plain'} process(es)) exited with {rc}: "
                           f"{' '.join(cmd)}")  # fmt: skip
    results = [json.loads(Path(f"{out}.{i}").read_text()) for i in range(max(n, 1))]
    for r in results:
        r["launch_wall_s"] = wall
    return results


def _max_rel_diff(a, b) -> float:
    """max over variables of max |a − b| / max |a| (coordinates must be equal)."""
    for name in a.coords:
        if not np.array_equal(a[name].values, b[name].values):
            raise RuntimeError(f"the two stores have different {name!r} coordinates")
    if set(a.data_vars) != set(b.data_vars):
        raise RuntimeError(f"the two stores hold {sorted(a.data_vars)} and {sorted(b.data_vars)}")
    worst = 0.0
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        scale = float(np.max(np.abs(x)))
        d = float(np.max(np.abs(x - y)))
        worst = max(worst, d / scale if scale > 0 else d)
    return worst


def _dir_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


# ---------------------------------------------------------------------------------------------
# (a) one and two processes


def bench_processes(args) -> dict:
    """The speed–roughness sweep on 1 and on 2 processes, alternating, ``--repeats`` times (fresh
    stores each time); the best rate of each, and the largest difference between the pairs."""
    options = ["--n-speeds", str(args.n_speeds), "--n-seeds", str(args.n_seeds),
               "--t-end", str(args.t_end), "--dt", str(args.dt), "--t-settle", str(args.t_settle),
               "--chunk-size", str(args.chunk_size)]  # fmt: skip
    stores = {n: args.out / "stores" / f"speed_roughness_{n}proc" for n in (1, N_PROCESSES)}
    runs = {1: [], N_PROCESSES: []}  # process 0's record per repeat
    compile_2proc, diffs = [], []
    for _ in range(args.repeats):
        for n in (1, N_PROCESSES):
            results = _child("speed_roughness", n, stores[n], options, args.child_timeout)
            counts = [r["n_processes"] for r in results]
            if len(results) != n or set(counts) != {n}:
                raise RuntimeError(f"the {n}-process sweep reports n_processes {counts}")
            runs[n].append(results[0])
            if n == N_PROCESSES:
                compile_2proc.append([float(r["compile_time_s"]) for r in results])
        diffs.append(_max_rel_diff(open_store(stores[1]), open_store(stores[N_PROCESSES])))
    rate = {n: [float(r["cases_per_s"]) for r in runs[n]] for n in runs}
    best = {n: int(np.argmax(rate[n])) for n in runs}
    p1, p2 = runs[1][best[1]], runs[N_PROCESSES][best[N_PROCESSES]]
    return {
        "cases": int(args.n_speeds * args.n_seeds),
        "grid": f"{args.n_speeds} speeds × {args.n_seeds} seeds × {args.t_end:g} s at "
        f"{1 / args.dt:g} Hz, chunks of {args.chunk_size}",
        "n_chunks": int(p1["n_chunks"]),
        "processes": int(p2["n_processes"]),
        "repeats": int(args.repeats),
        "max_rel_diff_vs_single": max(diffs),
        "cases_per_s_1proc": rate[1][best[1]],
        "cases_per_s_2proc": rate[N_PROCESSES][best[N_PROCESSES]],
        "cases_per_s_1proc_all": rate[1],
        "cases_per_s_2proc_all": rate[N_PROCESSES],
        "ratio_2proc_to_1proc": rate[N_PROCESSES][best[N_PROCESSES]] / rate[1][best[1]],
        "compile_s_1proc": [float(r["compile_time_s"]) for r in runs[1]],
        "compile_s_2proc": compile_2proc,
        "sweep_wall_s_1proc": float(p1["wall_time_s"]),
        "sweep_wall_s_2proc": float(p2["wall_time_s"]),
        "job_wall_s_1proc": float(p1["launch_wall_s"]),
        "job_wall_s_2proc": float(p2["launch_wall_s"]),
        "x64": all(r["x64"] for rs in runs.values() for r in rs),
        "stores": {str(n): str(s) for n, s in stores.items()},
        "note": f"on this {os.cpu_count()}-core machine the {N_PROCESSES} processes share the "
        "same cores (each with its own XLA thread pool), so the ratio shows how the "
        "multi-process path does on shared cores, not scaling over more hardware",
    }


# ---------------------------------------------------------------------------------------------
# (b) a million cases into a store


def bench_million(args) -> dict:
    store = args.out / "stores" / "design"
    options = ["--n-k2", str(args.n_k2), "--n-c2", str(args.n_c2), "--n-freq", str(args.n_freq),
               "--chunk-size", str(args.design_chunk_size)]  # fmt: skip
    (child,) = _child("design", 0, store, options, args.child_timeout)
    n_cases = args.n_k2 * args.n_c2
    store_bytes = _dir_bytes(store)

    # reopen lazily: time it and watch this process's resident memory
    rss0 = _rss_now_mb()
    t0 = time.perf_counter()
    ds = open_store(store)
    open_s = time.perf_counter() - t0
    rss1 = _rss_now_mb()
    data_bytes = int(ds[OUTPUT].nbytes)
    open_rss_growth_mb = None if rss0 is None or rss1 is None else rss1 - rss0

    # three cases read from the store against numpy
    k2, c2, f_hz = design_axes(args.n_k2, args.n_c2, args.n_freq)
    params = base_params()
    spots = [(0, 0), (args.n_k2 // 2, args.n_c2 // 3), (args.n_k2 - 1, args.n_c2 - 1)]
    spot_err = 0.0
    for i, j in spots:
        got = ds[OUTPUT].isel(k2=i, c2=j).values
        ref = numpy_transmissibility(params, float(k2[i]), float(c2[j]), f_hz)
        spot_err = max(spot_err, float(np.max(np.abs(got - ref) / np.abs(ref))))

    # the whole store, block by block: peak transmissibility over frequency per design
    rows = max(1, args.design_chunk_size // args.n_c2)
    peak = np.empty((args.n_k2, args.n_c2))
    t0 = time.perf_counter()
    for a in range(0, args.n_k2, rows):
        peak[a : a + rows] = ds[OUTPUT].isel(k2=slice(a, a + rows)).values.max(axis=-1)
    read_s = time.perf_counter() - t0
    ib, jb = np.unravel_index(np.argmin(peak), peak.shape)
    ga_peak = float(np.max(numpy_transmissibility(params, *ga_secondary(), f_hz)))
    best = (float(k2[ib]), float(c2[jb]))
    plot(k2, c2, peak, best, args.n_freq, args.out / "bench_scale.png")

    kept = bool(args.keep_store)
    if not kept:
        shutil.rmtree(store)
    return {
        "cases": int(n_cases),
        "grid": f"k2 {args.n_k2} × c2 {args.n_c2}, {args.n_freq} frequencies "
        f"{F_RANGE_HZ[0]:g}–{F_RANGE_HZ[1]:g} Hz",
        "chunk_size": int(args.design_chunk_size),
        "n_chunks": int(child["n_chunks"]),
        "batch_size": int(child["batch_size"]),
        "dtype": child["dtypes"][OUTPUT],
        "peak_rss_mb": float(child["peak_rss_mb"]),
        "peak_rss_before_sweep_mb": float(child["peak_rss_before_sweep_mb"]),
        "sweep_wall_s": float(child["wall_time_s"]),
        "compile_s": float(child["compile_time_s"]),
        "cases_per_s": float(child["cases_per_s"]),
        "child_wall_s": float(child["launch_wall_s"]),
        "data_bytes": data_bytes,
        "store_bytes_on_disk": store_bytes,
        "store_bytes_per_case": store_bytes / n_cases,
        "store_format": child["store_format"],
        "open_store_s": open_s,
        "open_store_rss_growth_mb": open_rss_growth_mb,
        "full_read_s": read_s,
        "full_read_mb_s": data_bytes / 1e6 / read_s,
        "spot_cases": [[float(k2[i]), float(c2[j])] for i, j in spots],
        "spot_max_rel_err_vs_numpy": spot_err,
        "lowest_peak_transmissibility": float(peak[ib, jb]),
        "lowest_peak_at": {"k2_n_m": float(k2[ib]), "c2_ns_m": float(c2[jb])},
        "ga_design_peak_transmissibility": ga_peak,
        "store": str(store),
        "store_kept": kept,
    }


def plot(k2, c2, peak, best, n_freq, path):
    plt = plotting.use_agg()
    fig, ax = plt.subplots(figsize=(7.2, 5.6))
    mesh = ax.pcolormesh(c2, k2, np.log10(peak), shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="log10 peak |z2 / r| over 0.1–20 Hz")
    ax.set_xscale("log")
    ax.set_yscale("log")
    k2_ga, c2_ga = ga_secondary()
    ax.plot(c2_ga, k2_ga, "w^", ms=8, label="GA design (half full)")
    ax.plot(best[1], best[0], "r*", ms=11, label="lowest peak on the grid")
    ax.set_xlabel("secondary damping c2 [N·s/m]")
    ax.set_ylabel("secondary stiffness k2 [N/m]")
    ax.set_title(f"GA heave model: peak |z2/r| over the {n_freq} sampled frequencies, "
                 f"{peak.size:,} designs\n(read from the store; the stripes at low damping are "
                 "resonances falling between the samples)", fontsize=9)  # fmt: skip
    ax.legend(fontsize=8, loc="lower left")
    return plotting.save(fig, path)


# ---------------------------------------------------------------------------------------------
# (c) 100 million cases on GPUs


def _cost(compiled) -> dict:
    ca = compiled.cost_analysis()
    if isinstance(ca, list | tuple):  # older jax: one dict per program
        ca = ca[0]
    return dict(ca or {})


def estimate_100m(args, million: dict) -> dict:
    """Per-case cost measured here, and the 100-million-case estimate (module docstring, (c))."""
    k2, c2, f_hz = design_axes(args.n_k2, args.n_c2, args.n_freq)
    case = make_design_case(base_params(), f_hz)
    batch = million["batch_size"]
    dt = jnp.result_type(float)
    jitted = jax.jit(jax.vmap(case))
    t0 = time.perf_counter()
    compiled = jitted.lower(jax.ShapeDtypeStruct((batch,), dt),
                            jax.ShapeDtypeStruct((batch,), dt)).compile()  # fmt: skip
    compile_s = time.perf_counter() - t0
    cost = _cost(compiled)
    n_while = len(re.findall(r"\bwhile\(", compiled.as_text()))
    flops = (float(cost.get("flops", 0.0)) + float(cost.get("transcendentals", 0.0))) / batch
    bytes_accessed = float(cost.get("bytes accessed", 0.0)) / batch

    # pure compute rate: the compiled batch after warm-up, at least 3 calls and 1 s
    rng = np.random.default_rng(0)
    x = jnp.asarray(rng.choice(k2, batch)), jnp.asarray(rng.choice(c2, batch))
    jax.block_until_ready(compiled(*x))
    calls, t0 = 0, time.perf_counter()
    while calls < 3 or time.perf_counter() - t0 < 1.0:
        jax.block_until_ready(compiled(*x))
        calls += 1
    compute_rate = calls * batch / (time.perf_counter() - t0)
    streamed_rate = million["cases_per_s"]
    host_s_per_case = max(1.0 / streamed_rate - 1.0 / compute_rate, 0.0)
    out_bytes = args.n_freq * np.dtype(million["dtype"]).itemsize
    disk_bytes = million["store_bytes_per_case"]

    A = ASSUME
    fp64 = million["dtype"] == "float64"
    peak = A["fp64_peak_flop_s"] if fp64 else A["fp32_peak_flop_s"]
    hbm = A["hbm_bytes_s"] * A["sustained_fraction_of_hbm"]
    by_gpus = {}
    for n in GPU_COUNTS:
        nodes = math.ceil(n / A["gpus_per_node"])
        per_gpu = N_100M / n
        terms = {
            "compute_flops_s": per_gpu * flops / (peak * A["sustained_fraction_of_peak"]),
            "compute_memory_s": per_gpu * bytes_accessed / hbm,
            "device_to_host_s": per_gpu * out_bytes / A["device_to_host_bytes_s"],
            "host_s": per_gpu * host_s_per_case,
            "write_s": N_100M * disk_bytes / (nodes * A["node_write_bytes_s"]),
        }
        bound = max(terms, key=terms.get)
        by_gpus[str(n)] = {"nodes": nodes, **terms, "estimate_s": terms[bound], "bound_by": bound}
    return {
        "cases": N_100M,
        "case": "the design case of (b) on a 10 000 × 10 000 (k2, c2) grid",
        "measured": {
            "xla_flops_per_case": flops,
            "xla_bytes_accessed_per_case": bytes_accessed,
            "xla_while_loops": n_while,
            "cpu_compute_cases_per_s": compute_rate,
            "cpu_achieved_flop_s": compute_rate * flops,
            "cpu_streamed_cases_per_s": streamed_rate,
            "host_s_per_case": host_s_per_case,
            "output_bytes_per_case": out_bytes,
            "store_bytes_per_case_on_disk": disk_bytes,
            "compile_s_cpu": compile_s,
            "cpu_this_machine_s": N_100M / streamed_rate,
        },
        "assumptions": {
            **A,
            "precision": million["dtype"],
            "text": (
                f"FLOPs (plus transcendentals) and bytes per case from XLA's cost analysis of the "
                f"compiled vmapped case on this CPU ({n_while} while loops: a loop body would be "
                f"counted once); {A['gpu']}: {A['fp64_peak_flop_s'] / 1e12:g} TFLOP/s FP64 / "
                f"{A['fp32_peak_flop_s'] / 1e12:g} FP32 peak at "
                f"{A['sustained_fraction_of_peak']:.0%} sustained, HBM "
                f"{A['hbm_bytes_s'] / 1e12:g} TB/s at {A['sustained_fraction_of_hbm']:.0%}; "
                f"device to host {A['device_to_host_bytes_s'] / 1e9:g} GB/s per GPU; one "
                "process per GPU whose host work per case (transfer, zstd, zarr writes: the "
                "streamed minus the pure compute time per case measured here) is as fast as this "
                f"{os.cpu_count()}-core machine; {A['gpus_per_node']} GPUs per node, each node "
                f"writing {A['node_write_bytes_s'] / 1e9:g} GB/s to a shared file system "
                "(aggregate grows with nodes) at the store's measured compressed bytes per case; "
                "estimate = the largest term (chunks are computed while the previous one is "
                "saved); compile time (once per process) and start-up not included. Not measured "
                "on a GPU."
            ),
        },
        "by_gpus": by_gpus,
    }


# ---------------------------------------------------------------------------------------------
# the study


def add_arguments(ap):
    """The two benchmarks' sizes (``--smoke``: small sizes, same code paths)."""
    ap.add_argument("--n-speeds", type=int, default=64)
    ap.add_argument("--n-seeds", type=int, default=64)
    ap.add_argument("--t-end", type=float, default=8.0, help="simulated time per case [s]")
    ap.add_argument("--dt", type=float, default=1e-3, help="time step [s]")
    ap.add_argument("--t-settle", type=float, default=3.0, help="discarded start [s]")
    ap.add_argument("--chunk-size", type=int, default=64, help="speed–roughness chunk [cases]")
    ap.add_argument("--repeats", type=int, default=2, help="1- and 2-process runs, alternating")
    ap.add_argument("--n-k2", type=int, default=1000)
    ap.add_argument("--n-c2", type=int, default=1000)
    ap.add_argument("--n-freq", type=int, default=64)
    ap.add_argument("--design-chunk-size", type=int, default=20_000)
    ap.add_argument("--keep-store", action="store_true", help="keep the design store")
    ap.add_argument("--child-timeout", type=float, default=900.0, help="per child job [s]")


def run(args) -> dict:
    if args.smoke:
        args.n_speeds, args.n_seeds, args.t_end, args.t_settle = 8, 4, 2.0, 0.5
        args.chunk_size, args.repeats = 8, 1
        args.n_k2, args.n_c2, args.design_chunk_size = 100, 100, 1000

    proc = bench_processes(args)
    million = bench_million(args)
    est = estimate_100m(args, million)
    summary = {
        "processes": proc["processes"],
        "max_rel_diff_vs_single": proc["max_rel_diff_vs_single"],
        "cases_per_s_1proc": proc["cases_per_s_1proc"],
        "cases_per_s_2proc": proc["cases_per_s_2proc"],
        "million_cases_peak_rss_mb": million["peak_rss_mb"],
        "million_cases_s": million["sweep_wall_s"],
        "store_format": million["store_format"],
        "processes_note": proc["note"],
        "speed_roughness": proc,
        "million": million,
        "estimate_100M": est,
        "store_format_expected": STORE_FORMAT,
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "backend": jax.default_backend(),
        "jax_version": jax.__version__,
    }
    print_table(summary)
    return summary


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    return f"{s / 3600:.3g} h"


def _list(xs) -> str:
    return "/".join(f"{x:.3g}" for x in xs)


def _mb(x) -> str:
    return "not measured" if x is None else f"{x:.1f} MB"


def print_table(s: dict) -> None:
    p, m, e = s["speed_roughness"], s["million"], s["estimate_100M"]
    me = e["measured"]
    lines = [
        f"(a) speed–roughness sweep, {p['cases']} cases ({p['grid']})",
        f"    1 process  : {p['cases_per_s_1proc']:8.1f} cases/s (best of "
        f"{_list(p['cases_per_s_1proc_all'])}), compile {_list(p['compile_s_1proc'])} s, job "
        f"{p['job_wall_s_1proc']:.1f} s",
        f"    2 processes: {p['cases_per_s_2proc']:8.1f} cases/s (best of "
        f"{_list(p['cases_per_s_2proc_all'])}), compile "
        f"{_list(max(c) for c in p['compile_s_2proc'])} s, job {p['job_wall_s_2proc']:.1f} s; "
        f"ratio {p['ratio_2proc_to_1proc']:.2f}",
        f"    max rel. diff 2 vs 1 process: {p['max_rel_diff_vs_single']:.2e}",
        f"    note: {p['note']}",
        f"(b) design sweep, {m['cases']:,} cases ({m['grid']}, {m['dtype']}), "
        f"chunks of {m['chunk_size']}",
        f"    sweep {m['sweep_wall_s']:.1f} s (compile {m['compile_s']:.2f} s, "
        f"{m['cases_per_s']:.0f} cases/s streamed), child peak RSS {m['peak_rss_mb']:.0f} MB "
        f"(limit {RSS_LIMIT_MB:g}; {m['peak_rss_before_sweep_mb']:.0f} MB before the sweep)",
        f"    store {m['store_bytes_on_disk'] / 1e6:.1f} MB on disk "
        f"({m['data_bytes'] / 1e6:.1f} MB of data), {m['store_format']}",
        f"    open_store {1e3 * m['open_store_s']:.0f} ms, RSS growth "
        f"{_mb(m['open_store_rss_growth_mb'])}; full read {m['full_read_s']:.1f} s "
        f"({m['full_read_mb_s']:.0f} MB/s); spot check vs numpy "
        f"{m['spot_max_rel_err_vs_numpy']:.1e}",
        f"    lowest peak |z2/r| {m['lowest_peak_transmissibility']:.3f} at k2 "
        f"{m['lowest_peak_at']['k2_n_m']:.3g} N/m, c2 {m['lowest_peak_at']['c2_ns_m']:.3g} "
        f"N·s/m (GA design: {m['ga_design_peak_transmissibility']:.3f})",
        f"(c) 100 M cases: {me['xla_flops_per_case']:.0f} FLOP/case, "
        f"{me['xla_bytes_accessed_per_case']:.0f} B/case accessed (XLA); CPU "
        f"{me['cpu_compute_cases_per_s']:.3g} cases/s compute = "
        f"{me['cpu_achieved_flop_s'] / 1e9:.2f} GFLOP/s, {me['cpu_streamed_cases_per_s']:.3g} "
        f"streamed; this machine: {_duration(me['cpu_this_machine_s'])}",
    ]
    for n, r in e["by_gpus"].items():
        lines.append(f"    {n:>3} GPU(s), {r['nodes']} node(s): {_duration(r['estimate_s'])} "
                     f"(bound by {r['bound_by']})")  # fmt: skip
    print("\n".join(lines))


def headline(s: dict) -> list[study.Row]:
    """Own checks (equal results on 1 and 2 processes, peak memory, the store against numpy,
    lazy reopening) and reported numbers (throughputs, times, the 100-million-case estimate)."""
    p, m, e = s["speed_roughness"], s["million"], s["estimate_100M"]
    growth = m["open_store_rss_growth_mb"]
    lazy = m["open_store_s"] < 2.0 and (growth is None or growth < 0.1 * m["data_bytes"] / 1e6)
    rows = [
        check(
            "sweep on 2 processes equals 1 process",
            f"max rel. diff {s['max_rel_diff_vs_single']:.1e}",
            s["max_rel_diff_vs_single"] <= MAX_REL_DIFF,
            f"≤ {MAX_REL_DIFF:g}",
        ),
        check(
            f"peak memory of a {m['cases']:,}-case sweep into a store",
            f"{s['million_cases_peak_rss_mb']:.0f} MB",
            0 < s["million_cases_peak_rss_mb"] < RSS_LIMIT_MB,
            f"< {RSS_LIMIT_MB:g} MB (data {m['data_bytes'] / 1e6:.0f} MB)",
        ),
        check(
            "design store vs numpy state-space solve",
            f"max rel. err {m['spot_max_rel_err_vs_numpy']:.1e} (3 cases)",
            m["spot_max_rel_err_vs_numpy"] <= SPOT_TOL,
            f"≤ {SPOT_TOL:g}",
        ),
        check(
            "open_store is lazy",
            f"{1e3 * m['open_store_s']:.0f} ms, RSS growth {_mb(growth)}",
            lazy,
            "< 2 s and RSS growth < 10 % of the data",
        ),
        ours_only("speed–roughness cases/s, 1 process", s["cases_per_s_1proc"], "1/s"),
        ours_only(
            "speed–roughness cases/s, 2 processes",
            s["cases_per_s_2proc"],
            "1/s",
            note=f"{p['ratio_2proc_to_1proc']:.2f}× the 1-process rate; both processes share "
            "this machine's cores: not a scaling measurement",
        ),
        ours_only(f"{m['cases']:,}-case design sweep into a store", s["million_cases_s"], "s"),
        ours_only("design sweep cases/s (streamed)", m["cases_per_s"], "1/s"),
    ]
    for n, r in e["by_gpus"].items():
        rows.append(ours_only(f"estimate: 100 M design cases on {n} H100 GPU(s)",
                              r["estimate_s"], "s", note=f"bound by {r['bound_by']}; "
                              "assumptions in summary.json"))  # fmt: skip
    return rows


def main(argv=None):
    given = sys.argv[1:] if argv is None else list(argv)
    if given[:1] == ["--worker"]:  # a child process of this study (module docstring)
        return worker(given[1:])
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
