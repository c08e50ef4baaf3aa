r"""Benchmark: frequency responses of many heave2dof designs in one batched call vs python-control.

10 000 designs of the GA two-dof heave model (secondary stiffness k2 × damping c2 on a 100 × 100
grid) at 2 000 frequencies (0.05–200 Hz, log-spaced): car-body acceleration per guideway input.

- ours: ``jax.vmap(heave2dof.state_space)`` → one batched ``lti.freqresp``, jit-compiled, with
  each method: ``"auto"`` (the default: Hessenberg reduction once per design, one Hessenberg
  solve per frequency, no LAPACK call), ``"modal"`` (eigen-decomposition and residue sum, the
  cheapest per frequency) and ``"solve"`` (a LAPACK LU per frequency, the reference); compile
  time reported apart; the second and later calls are timed (``block_until_ready``), best of
  ``--repeats``.
- baseline: what a user would otherwise write: a Python loop of
  ``control.frequency_response(control.ss(A, B, C, D), omega)`` over the designs. A random subset
  (``--baseline-designs``) is timed and scaled linearly to all designs; on that subset both results
  are compared (max relative difference) so that the speed-up is at equal results.

Writes ``summary.json`` (``speedup_vs_control``, ``designs_x_freqs_per_s``, ``compile_s``, ...)
to ``--out`` (default ``results/bench_freqresp/``).
"""

from __future__ import annotations

import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import lti, study
from maglev_jax.models import heave2dof
from maglev_jax.study import ours_only

STUDY = study.Study(
    "bench_freqresp",
    paper="tools",
    kind="benchmark",
    order=1,
)


def designs(n_side: int) -> heave2dof.Params:
    base = heave2dof.Params.ga_urban_maglev()
    k2, c2 = np.meshgrid(np.geomspace(1e5, 1e6, n_side), np.geomspace(5e3, 1e5, n_side))
    k2, c2 = jnp.asarray(k2.ravel()), jnp.asarray(c2.ravel())
    return jax.vmap(lambda k, c: base.replace(k2=k, c2=c))(k2, c2)


def batched_system(params):
    return jax.vmap(lambda p: heave2dof.state_space(p).select(outputs=("carbody_acc",)))(params)


def make_ours(method):
    @jax.jit
    def ours(params, omega):
        return lti.freqresp(batched_system(params), omega, method=method)

    return ours


def add_arguments(ap):
    ap.add_argument("--designs-side", type=int, default=100, help="k2 × c2 grid side (100²)")
    ap.add_argument("--n-freq", type=int, default=2000)
    ap.add_argument("--baseline-designs", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)


def run(args) -> dict:
    """The benchmark (``--smoke``: tiny sizes): its summary."""
    if args.smoke:
        args.designs_side, args.n_freq, args.baseline_designs, args.repeats = 10, 200, 10, 2
    import control

    params = designs(args.designs_side)
    n_designs = args.designs_side**2
    omega = jnp.asarray(2 * np.pi * np.geomspace(0.05, 200.0, args.n_freq))

    results = {}
    for method in ("auto", "modal", "solve"):
        fn = make_ours(method)
        t0 = time.perf_counter()
        H = jax.block_until_ready(fn(params, omega))
        first = time.perf_counter() - t0
        # the solve path is the slow reference: fewer repeats keep the benchmark short
        repeats = args.repeats if method != "solve" else min(args.repeats, 2)
        run_s = study.best_time(fn, params, omega, repeats=repeats)
        results[method] = dict(H=H, compile_s=max(first - run_s, 0.0), run_s=run_s)

    rng = np.random.default_rng(0)
    subset = rng.choice(n_designs, size=min(args.baseline_designs, n_designs), replace=False)
    sys_np = jax.tree.map(np.asarray, batched_system(params))
    omega_np = np.asarray(omega)
    t0 = time.perf_counter()
    ref = []
    for i in subset:
        s = control.ss(sys_np.A[i], sys_np.B[i], sys_np.C[i], sys_np.D[i])
        ref.append(control.frequency_response(s, omega_np).complex)
    t_base = (time.perf_counter() - t0) / subset.size * n_designs
    ref = np.stack(ref)
    ours_sub = np.asarray(results["auto"]["H"])[subset]
    # relative to each design's peak |H| per input (the guideway_rate column is zero for c1 = 0)
    scale = np.maximum(np.max(np.abs(ref), axis=-1, keepdims=True), 1e-300)
    max_rel = float(np.max(np.abs(ours_sub - ref) / scale))
    max_rel_solve = float(np.max(np.abs(np.asarray(results["solve"]["H"])[subset] - ref) / scale))
    max_rel_modal = float(np.max(np.abs(np.asarray(results["modal"]["H"])[subset] - ref) / scale))

    evals = n_designs * args.n_freq
    summary = {
        "designs": n_designs,
        "n_freq": args.n_freq,
        "speedup_vs_control": t_base / results["auto"]["run_s"],
        "speedup_solve_path_vs_control": t_base / results["solve"]["run_s"],
        "speedup_modal_path_vs_control": t_base / results["modal"]["run_s"],
        "auto_over_modal_time": results["auto"]["run_s"] / results["modal"]["run_s"],
        "designs_x_freqs_per_s": evals / results["auto"]["run_s"],
        "compile_s": results["auto"]["compile_s"],
        "ours_s": results["auto"]["run_s"],
        "ours_solve_path_s": results["solve"]["run_s"],
        "compile_solve_path_s": results["solve"]["compile_s"],
        "ours_modal_path_s": results["modal"]["run_s"],
        "compile_modal_path_s": results["modal"]["compile_s"],
        "control_s_scaled": t_base,
        "control_designs_timed": int(subset.size),
        "max_rel_diff_vs_control": max_rel,
        "max_rel_diff_solve_path_vs_control": max_rel_solve,
        "max_rel_diff_modal_path_vs_control": max_rel_modal,
        "control_version": control.__version__,
        "jax_version": jax.__version__,
        "backend": jax.default_backend(),
        "machine": platform.machine(),
    }
    print(f"freqresp of {n_designs} heave2dof designs × {args.n_freq} frequencies")
    print(
        f"  maglev_jax (auto: Hessenberg): {summary['ours_s']:.3f} s "
        f"(compile {summary['compile_s']:.2f} s), "
        f"{summary['designs_x_freqs_per_s']:.3g} design·freqs/s"
    )
    print(f"  maglev_jax (modal path)      : {summary['ours_modal_path_s']:.3f} s")
    print(f"  maglev_jax (solve path)      : {summary['ours_solve_path_s']:.3f} s")
    print(f"  python-control loop        : {t_base:.1f} s (scaled from {subset.size} designs)")
    print(
        f"  speed-up vs python-control : {summary['speedup_vs_control']:.0f}x "
        f"(modal {summary['speedup_modal_path_vs_control']:.0f}x, "
        f"solve {summary['speedup_solve_path_vs_control']:.0f}x); "
        f"max rel diff {max_rel:.1e}"
    )
    return summary


def headline(s: dict) -> list[study.Row]:
    """The report's row (the speed-up over a python-control loop) from the summary."""
    return [
        ours_only(
            "frequency responses vs a python-control loop",
            s["speedup_vs_control"],
            "×",
            paper="python-control loop",
        )
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
