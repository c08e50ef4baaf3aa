r"""Benchmark: batched exact ``lti.lsim`` against the numpy recurrence, ``scipy.signal.lsim``,
``control.forced_response`` and the machine's own matrix-product rate.

The batch: the GA heave model (half load) from its guideway elevation and rate to the car-body
acceleration (4 states, 2 inputs, 1 output), ``--cases`` cases (2 048) × ``--steps`` samples
(20 001, 20 s at 1 kHz), first-order hold, float64, the inputs already in memory (a random walk
per case and its rate), compile time excluded and reported apart.

- ours: ``jax.jit(jax.vmap(lti.lsim))`` with its default blocks (the lifted recurrence of
  ``lti.lsim``'s docstring, ``lti.lsim_block``), and with ``block=1`` (sample by sample, the
  kernel before the blocks) for the kernel's own gain;
- numpy: what a careful user writes with the same discrete matrices, the recurrence vectorised
  over the cases (four small products per sample);
- ``scipy.signal.lsim`` and ``control.forced_response``: a loop over the cases, timed on
  ``--baseline-cases`` cases and scaled to the batch;
- the roofline: a 2 048² float64 matrix product, jax and numpy, in the same run; the faster is
  ``machine_gflops``. ``gflops`` is XLA's own FLOP count of the compiled batch (``cost_analysis``)
  over its time, so it counts the FLOPs executed (the block Toeplitz products multiply zeros
  above the diagonal); ``useful_gflops`` counts only the recurrence's
  2·(n² + n·m + n·p + m·p) FLOPs per sample.

Every time is the best of ``--repeats`` calls after a warm-up (``block_until_ready``). All four
results are compared with ours (largest difference over the largest |acceleration|).

Memory: writing a fresh 300 MB result costs XLA more than the products when the kernel backs it
with 4 KiB pages (numpy asks for transparent huge pages for its own large arrays). Run as a
script this benchmark therefore re-executes itself with ``GLIBC_TUNABLES=glibc.malloc.hugetlb=1``
(glibc ≥ 2.35: malloc asks for huge pages too) unless ``--no-hugepages``; numpy runs in the same
process. ``ours_s_default_malloc`` times ours once more in a child process without it.
``docs/performance.md`` explains.

Writes ``summary.json`` (``speedup_vs_numpy_batched``, ``speedup_vs_scipy_lsim``,
``speedup_vs_control``, ``gflops``, ``machine_gflops``, ``fraction_of_roofline``, …) to ``--out``
(default ``results/bench_lti/``).
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import lti, study
from maglev_jax.models import heave2dof
from maglev_jax.study import ours_only

STUDY = study.Study("bench_lti", paper="tools", kind="benchmark", order=0)

DT = 1e-3  # [s]
HUGEPAGES = "glibc.malloc.hugetlb=1"


def system():
    p = heave2dof.Params.ga_urban_maglev("half")
    return heave2dof.state_space(p).select(outputs="carbody_acc")


def inputs(n_cases: int, n_steps: int, seed: int = 0) -> np.ndarray:
    """A random-walk elevation (1 mm/√m-ish steps) and its rate per case: (cases, steps, 2)."""
    rng = np.random.default_rng(seed)
    r = np.cumsum(rng.normal(scale=2e-5, size=(n_cases, n_steps)), axis=1)
    rdot = np.gradient(r, DT, axis=1)
    return np.stack([r, rdot], axis=-1)


def numpy_batched(d, u: np.ndarray) -> np.ndarray:
    """The numpy recurrence vectorised over the cases, with ``lti.discretize``'s matrices."""
    Ad, Bd, Cd, Dd, G2 = (np.asarray(x) for x in (d.Ad, d.Bd, d.Cd, d.Dd, d.Gamma2))
    AdT, BdT, CdT, DdT = Ad.T.copy(), Bd.T.copy(), Cd.T.copy(), Dd.T.copy()
    xi = -u[:, 0] @ G2.T  # the first-order-hold state shift at x0 = 0
    y = np.empty((u.shape[0], u.shape[1], Cd.shape[0]))
    for k in range(u.shape[1]):
        uk = u[:, k]
        y[:, k] = xi @ CdT + uk @ DdT
        xi = xi @ AdT + uk @ BdT
    return y


def machine_gflops(repeats: int) -> dict:
    n = 2048
    rng = np.random.default_rng(1)
    a, b = rng.random((n, n)), rng.random((n, n))
    best_np = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        a @ b
        best_np = min(best_np, time.perf_counter() - t0)
    ja, jb = jnp.asarray(a), jnp.asarray(b)
    dot = jax.jit(jnp.dot)
    jax.block_until_ready(dot(ja, jb))
    best_jax = study.best_time(dot, ja, jb, repeats=repeats)
    flop = 2.0 * n**3
    return {"matmul_gflops_numpy": flop / best_np / 1e9, "matmul_gflops_jax": flop / best_jax / 1e9}


def make_ours(sys_, block):
    return jax.jit(jax.vmap(lambda u: lti.lsim(sys_, u, DT, block=block)))


def time_ours(sys_, u, block, repeats):
    fn = make_ours(sys_, block)
    ju = jnp.asarray(u)
    t0 = time.perf_counter()
    compiled = fn.lower(ju).compile()
    compile_s = time.perf_counter() - t0
    y = jax.block_until_ready(compiled(ju))  # warm-up
    run_s = study.best_time(compiled, ju, repeats=repeats)
    cost = compiled.cost_analysis()
    cost = cost[0] if isinstance(cost, (list, tuple)) else cost
    return y, run_s, compile_s, float(cost["flops"])


def ours_without_hugepages(args) -> float | None:
    """Ours once more in a child process whose malloc does not ask for huge pages."""
    env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
    env["MAGLEV_BENCH_LTI_CHILD"] = "1"
    cmd = [sys.executable, __file__, "--kernel-only", str(args.cases), str(args.steps),
           str(args.repeats)]  # fmt: skip
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        print(f"  (the child without huge pages failed: {done.stderr[-400:]})")
        return None
    return float(json.loads(done.stdout.strip().splitlines()[-1])["ours_s"])


def add_arguments(ap):
    ap.add_argument("--cases", type=int, default=2048, help="cases in the batch (2048)")
    ap.add_argument("--steps", type=int, default=20_001, help="samples per case (20 001)")
    ap.add_argument("--baseline-cases", type=int, default=16, help="cases timed per loop (16)")
    ap.add_argument("--repeats", type=int, default=3, help="timed calls, best taken (3)")
    ap.add_argument("--no-hugepages", action="store_true", help="do not re-execute with "
                    "GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (see the module docstring)")  # fmt: skip


def run(args) -> dict:
    """The benchmark (``--smoke``: 64 cases × 2 001 samples): its summary."""
    if args.smoke:
        args.cases, args.steps, args.baseline_cases, args.repeats = 64, 2001, 4, 2
    sys_ = system()
    u = inputs(args.cases, args.steps)
    import control
    import scipy.signal

    n, m, p = sys_.n_states, sys_.n_inputs, sys_.n_outputs
    block = lti.lsim_block(n, m, p, args.steps)
    y, ours_s, compile_s, flops = time_ours(sys_, u, None, args.repeats)
    y1, scan_s, scan_compile_s, _ = time_ours(sys_, u, 1, args.repeats)
    y = np.asarray(y)
    scale = float(np.max(np.abs(y)))

    def rel(other):
        return float(np.max(np.abs(np.asarray(other) - y[: len(other)])) / scale)

    d = lti.discretize(sys_, DT, "foh")
    numpy_s = np.inf
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        y_np = numpy_batched(d, u)
        numpy_s = min(numpy_s, time.perf_counter() - t0)

    mats = tuple(np.asarray(M) for M in (sys_.A, sys_.B, sys_.C, sys_.D))
    t = np.arange(args.steps) * DT
    k = min(args.baseline_cases, args.cases)
    t0 = time.perf_counter()
    y_sp = [scipy.signal.lsim(mats, u[i], t)[1] for i in range(k)]
    scipy_s = (time.perf_counter() - t0) / k * args.cases
    plant = control.ss(*mats)
    t0 = time.perf_counter()
    y_ct = [control.forced_response(plant, t, u[i].T).outputs for i in range(k)]
    control_s = (time.perf_counter() - t0) / k * args.cases
    y_sp = np.stack(y_sp).reshape(k, args.steps, p)
    y_ct = np.stack(y_ct).reshape(k, args.steps, p)

    roof = machine_gflops(max(args.repeats, 3))
    machine = max(roof.values())
    useful_flop = 2.0 * (n * n + n * m + n * p + m * p) * args.cases * args.steps
    hugepages = HUGEPAGES in os.environ.get("GLIBC_TUNABLES", "")
    default_malloc_s = ours_without_hugepages(args) if hugepages and not args.smoke else None
    summary = {
        "cases": args.cases,
        "steps": args.steps,
        "states_inputs_outputs": [n, m, p],
        "block": block,
        "ours_s": ours_s,
        "compile_s": compile_s,
        "ours_sample_by_sample_s": scan_s,
        "ours_sample_by_sample_compile_s": scan_compile_s,
        "numpy_batched_s": numpy_s,
        "scipy_lsim_s": scipy_s,
        "control_s": control_s,
        "baseline_cases_timed": k,
        "speedup_vs_numpy_batched": numpy_s / ours_s,
        "speedup_vs_scipy_lsim": scipy_s / ours_s,
        "speedup_vs_control": control_s / ours_s,
        "speedup_vs_sample_by_sample": scan_s / ours_s,
        "executed_gflop": flops / 1e9,
        "gflops": flops / ours_s / 1e9,
        "useful_gflops": useful_flop / ours_s / 1e9,
        "machine_gflops": machine,
        **roof,
        "fraction_of_roofline": flops / ours_s / 1e9 / machine,
        "useful_fraction_of_roofline": useful_flop / ours_s / 1e9 / machine,
        "max_rel_diff_vs_numpy_batched": rel(y_np),
        "max_rel_diff_vs_sample_by_sample": rel(y1),
        "max_rel_diff_vs_scipy_lsim": rel(y_sp),
        "max_rel_diff_vs_control": rel(y_ct),
        "hugepages": hugepages,
        "ours_s_default_malloc": default_malloc_s,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "jax": jax.__version__,
    }
    print(f"bench_lti: {args.cases} cases × {args.steps} samples, block {block}")
    print(f"  maglev_jax lsim       : {ours_s:.3f} s (compile {compile_s:.2f} s), "
          f"{summary['gflops']:.1f} GFLOP/s executed, "
          f"{summary['useful_gflops']:.1f} useful")  # fmt: skip
    print(
        f"  sample by sample      : {scan_s:.3f} s ({summary['speedup_vs_sample_by_sample']:.1f}x)"
    )
    print(f"  numpy batched         : {numpy_s:.3f} s "
          f"(ours {summary['speedup_vs_numpy_batched']:.1f}x)")  # fmt: skip
    print(f"  scipy.signal.lsim loop: {scipy_s:.1f} s ({summary['speedup_vs_scipy_lsim']:.0f}x)")
    print(f"  control loop          : {control_s:.1f} s ({summary['speedup_vs_control']:.0f}x)")
    print(f"  matmul roofline       : {machine:.1f} GFLOP/s; fraction "
          f"{summary['fraction_of_roofline']:.2f} "
          f"(useful {summary['useful_fraction_of_roofline']:.2f})")  # fmt: skip
    if default_malloc_s is not None:
        print(f"  without huge pages    : {default_malloc_s:.3f} s")
    print(f"  max rel diff: numpy {summary['max_rel_diff_vs_numpy_batched']:.1e}, scipy "
          f"{summary['max_rel_diff_vs_scipy_lsim']:.1e}, control "
          f"{summary['max_rel_diff_vs_control']:.1e}")  # fmt: skip
    return summary


def headline(s: dict) -> list[study.Row]:
    """The report's rows (speed-ups over numpy, scipy and python-control; roofline fraction)."""
    return [
        ours_only(
            "batched lsim vs the numpy recurrence",
            s["speedup_vs_numpy_batched"],
            "×",
            paper="numpy batched recurrence",
        ),  # fmt: skip
        ours_only(
            "batched lsim vs a scipy.signal.lsim loop",
            s["speedup_vs_scipy_lsim"],
            "×",
            paper="scipy loop",
        ),  # fmt: skip
        ours_only(
            "batched lsim vs a control.forced_response loop",
            s["speedup_vs_control"],
            "×",
            paper="python-control loop",
        ),  # fmt: skip
        ours_only(
            "batched lsim: fraction of the matmul roofline",
            s["fraction_of_roofline"],
            paper="measured matmul GFLOP/s",
        ),  # fmt: skip
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


def _reexec_with_hugepages() -> None:
    """Restart this script with malloc asking for transparent huge pages (module docstring)."""
    tunables = os.environ.get("GLIBC_TUNABLES", "")
    if (
        "--no-hugepages" in sys.argv
        or HUGEPAGES in tunables
        or not sys.platform.startswith("linux")
    ):
        return
    if os.environ.get("MAGLEV_BENCH_LTI_CHILD"):
        return
    env = dict(os.environ, GLIBC_TUNABLES=":".join(x for x in (tunables, HUGEPAGES) if x))
    os.execve(sys.executable, [sys.executable, *sys.argv], env)


def _kernel_only(cases: str, steps: str, repeats: str) -> None:
    """The child of :func:`ours_without_hugepages`: ours alone, its time printed as JSON."""
    jax.config.update("jax_enable_x64", True)
    _, run_s, _, _ = time_ours(system(), inputs(int(cases), int(steps)), None, int(repeats))
    print(json.dumps({"ours_s": run_s}))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--kernel-only"]:
        _kernel_only(*sys.argv[2:5])
    else:
        _reexec_with_hugepages()
        main()
