r"""Benchmark: a batched time-domain sweep in maglev_jax vs a ``scipy.integrate.solve_ivp`` loop.

The batch: the GA heave model (half-full) on pad-averaged random-walk guideways (15 m modules,
σ = 3 mm, Lp = 3.6 m), 64 speeds (5–45 m/s) × 32 seeds, 20 s each with 1 kHz output; the result
per case is the RMS car-body acceleration after 5 s and the largest gap deviation.

(a) linear model — ours: exact first-order-hold discretisation (``lti.lsim``) of the profile
    sampled at 1 kHz, all cases in one ``maglev_jax.sweep``;
(b) cubic-primary nonlinear model (GA §3.3) — ours: diffrax Tsit5 with a PID controller through
    ``maglev_jax.simulate``, driven by the continuous (C¹ Hermite) profile, in one sweep.

Baseline: what a user would otherwise write — a loop of ``solve_ivp`` (RK45, the default) over
the same cases, on the *same* profiles (the identical C¹ Hermite interpolant rebuilt with
``scipy.interpolate.CubicHermiteSpline`` from the profile's samples and node slopes), with the
model's right-hand side in numpy and ``t_eval`` at 1 kHz.

Matched accuracy: on a few accuracy cases, every solution is compared with a tight reference
(``solve_ivp`` DOP853, rtol 1e-11, on the continuous profile); the error measure is the largest
car-body-acceleration error over the record divided by the largest |acceleration|. Ours is run at
its default settings; the baseline's tolerance is the loosest of rtol = 1e-3 … 1e-9 (atol =
rtol·1e-3 m) whose error does not exceed ours. The baseline is timed on a subset of cases at that
tolerance and scaled to the whole batch (said in ``summary.json``). Compile time is reported apart
(``sweep``'s ``compile_time_s``); ``trajectories_per_s`` excludes it.

Writes ``summary.json`` to ``--out`` (default ``results/bench_sweep/``).
"""

from __future__ import annotations

import os
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, lti, study
from maglev_jax.models import heave2dof
from maglev_jax.simulate import simulate
from maglev_jax.sweep import sweep

SIGMA, MODULE_LENGTH, PAD_LENGTH, DX = 3e-3, 15.0, 3.6, 0.05
RTOL_NONLINEAR, ATOL_NONLINEAR = 1e-6, 1e-10  # ours (b): diffrax defaults for this study
LADDER = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)

STUDY = study.Study("bench_sweep", paper="tools", kind="benchmark", order=2)


class Setup:
    def __init__(self, t_end, dt, t_settle, v_max):
        self.t_end, self.dt, self.t_settle = t_end, dt, t_settle
        self.n_steps = int(round(t_end / dt)) + 1
        self.ts = np.arange(self.n_steps) * dt
        self.i0 = int(round(t_settle / dt))
        self.length = v_max * t_end + PAD_LENGTH + 4 * DX

    def profile(self, seed):
        return guideway.profiles.random_walk_modules(
            jax.random.key(seed), self.length, DX, SIGMA, MODULE_LENGTH
        ).averaged(PAD_LENGTH)


def summary_of(acc, gap, i0):
    return {"rms_acc": jnp.sqrt(jnp.mean(acc[i0:] ** 2)), "max_gap": jnp.max(jnp.abs(gap[i0:]))}


def linear_case(setup, params):
    sys = heave2dof.state_space(params).select(outputs=("carbody_acc", "gap"))

    def trajectory(speed, seed):
        r, rdot = setup.profile(seed).sample(speed, setup.dt, setup.n_steps)
        x0 = jnp.stack([r[0], r[0], rdot[0], rdot[0]])
        y = lti.lsim(sys, jnp.stack([r, rdot], axis=1), setup.dt, x0)
        return y[:, 0], y[:, 1]

    return trajectory


def nonlinear_case(setup, params):
    ts = jnp.asarray(setup.ts)

    def trajectory(speed, seed):
        prof = setup.profile(seed)
        road = guideway.profiles.Traverse(prof, speed, t_end=setup.t_end)
        r0, rd0 = road(0.0)
        traj = simulate(
            heave2dof.vector_field,
            jnp.stack([r0, r0, rd0, rd0]),
            setup.t_end,
            args=(params, None, road),
            saveat=ts,
            outputs=heave2dof.outputs,
            rtol=RTOL_NONLINEAR,
            atol=ATOL_NONLINEAR,
            max_steps=200_000,
            throw=False,
        )
        return traj.outputs["carbody_acc"], traj.outputs["gap"], traj.ok, traj.stats["num_steps"]

    return trajectory


# ---------------------------------------------------------------- the scipy baseline


def scipy_problem(setup, params, speed, seed, nonlinear):
    from scipy.interpolate import CubicHermiteSpline

    prof = setup.profile(seed)
    x = np.asarray(prof.x)
    spline = CubicHermiteSpline(x, np.asarray(prof.elevation), np.asarray(prof.slope(prof.x)))
    dspline = spline.derivative()
    x0 = float(prof.x0)
    m1, m2, k1, c1, k2, c2, a2, a3 = (
        float(getattr(params, f)) for f in ("m1", "m2", "k1", "c1", "k2", "c2", "k1_2", "k1_3")
    )
    if not nonlinear:
        a2 = a3 = 0.0

    def road(t):
        xi = x0 + speed * t
        return float(spline(xi)), speed * float(dspline(xi))

    def rhs(t, y):
        z1, z2, v1, v2 = y
        r, rd = road(t)
        d = z1 - r
        f1 = -(k1 * d + a2 * d * d + a3 * d * d * d) - c1 * (v1 - rd)
        f2 = k2 * (z1 - z2) + c2 * (v1 - v2)
        return [v1, v2, (f1 - f2) / m1, f2 / m2]

    def outputs(sol_y):
        z1, z2, v1, v2 = sol_y
        r = spline(x0 + speed * setup.ts)
        f2 = k2 * (z1 - z2) + c2 * (v1 - v2)
        return f2 / m2, z1 - r

    r0, rd0 = road(0.0)
    return rhs, np.array([r0, r0, rd0, rd0]), outputs


def rk45_steps(nfev):
    """The steps (accepted and rejected) of a ``solve_ivp`` RK45 run from its ``nfev``: six
    evaluations per step (the 5 stages after the first, FSAL, and the new end point) after two
    for the start (f(t0, y0) and the initial step-size estimate) — scipy's ``RungeKutta``."""
    return (int(nfev) - 2) / 6


def scipy_solve(setup, params, speed, seed, nonlinear, rtol, method="RK45", nfev=None):
    """The baseline's car-body acceleration and gap; ``nfev`` (a list) collects its RHS count."""
    from scipy.integrate import solve_ivp

    rhs, y0, outputs = scipy_problem(setup, params, speed, seed, nonlinear)
    sol = solve_ivp(
        rhs, (0.0, setup.t_end), y0, method=method, t_eval=setup.ts, rtol=rtol, atol=rtol * 1e-3
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    if nfev is not None:
        nfev.append(sol.nfev)
    return outputs(sol.y)


def rel_err(acc, ref):
    return float(np.max(np.abs(np.asarray(acc) - ref)) / np.max(np.abs(ref)))


def bench(kind, setup, params, speeds, seeds, args):
    nonlinear = kind == "nonlinear"
    trajectory = (nonlinear_case if nonlinear else linear_case)(setup, params)

    def case(speed, seed):
        out = trajectory(speed, seed)
        s = summary_of(out[0], out[1], setup.i0)
        if nonlinear:
            s["solver_ok"] = out[2].astype(float)
            s["solver_steps"] = out[3].astype(float)
        return s

    ds = sweep(
        case,
        {"speed": speeds, "seed": seeds},
        chunk_size=args.chunk_size,
        progress=not args.no_progress,
    )
    n_cases = speeds.size * seeds.size
    if nonlinear and not bool(np.all(ds["solver_ok"].values == 1.0)):
        raise RuntimeError("a diffrax solve failed in the nonlinear batch")

    # accuracy cases: spread over the speed range
    rng = np.random.default_rng(1)
    acc_cases = [
        (float(v), int(rng.integers(seeds.size)))
        for v in np.linspace(speeds.min(), speeds.max(), args.accuracy_cases)
    ]
    traj_jit = jax.jit(trajectory)
    ours_err, ladder_err = [], {r: [] for r in LADDER}
    for v, seed in acc_cases:
        ref, _ = scipy_solve(setup, params, v, seed, nonlinear, 1e-11, method="DOP853")
        ours_err.append(rel_err(traj_jit(v, seed)[0], ref))
        for r in LADDER:
            ladder_err[r].append(rel_err(scipy_solve(setup, params, v, seed, nonlinear, r)[0], ref))
    e_ours = max(ours_err)
    matched = [r for r in LADDER if max(ladder_err[r]) <= e_ours]
    rtol_base = matched[0] if matched else LADDER[-1]

    idx = np.unique(np.linspace(0, n_cases - 1, args.baseline_cases).astype(int))
    timing_cases = [(float(speeds[i // seeds.size]), int(seeds[i % seeds.size])) for i in idx]
    nfev = []
    t0 = time.perf_counter()
    for v, seed in timing_cases:
        scipy_solve(setup, params, v, seed, nonlinear, rtol_base, nfev=nfev)
    t_base_sub = time.perf_counter() - t0
    t_base = t_base_sub / len(timing_cases) * n_cases
    t_ours = n_cases / ds.attrs["cases_per_s"]
    per_step = {}
    if nonlinear:  # the cost of one solver step on the same right-hand side (6 RHS calls each)
        steps_ours = float(ds["solver_steps"].values.sum())
        steps_base = sum(rk45_steps(n) for n in nfev)
        per_step = {
            "solver_steps": steps_ours,
            "per_step_us": t_ours / steps_ours * 1e6,
            "solve_ivp_steps_timed": steps_base,
            "per_step_us_solve_ivp": t_base_sub / steps_base * 1e6,
            "per_step_speedup": (t_base_sub / steps_base) / (t_ours / steps_ours),
            "steps_per_case_ratio": (steps_ours / n_cases) / (steps_base / len(timing_cases)),
        }
    return {
        **per_step,
        "cases": int(n_cases),
        "ours_s": t_ours,
        "compile_s": float(ds.attrs["compile_time_s"]),
        "trajectories_per_s": float(ds.attrs["cases_per_s"]),
        "baseline_s_scaled": t_base,
        "baseline_cases_timed": len(timing_cases),
        "baseline_rtol": rtol_base,
        "speedup": t_base / t_ours,
        "accuracy_ours": e_ours,
        "accuracy_baseline": max(ladder_err[rtol_base]),
        "accuracy_ladder": {f"{r:g}": max(e) for r, e in ladder_err.items()},
        "accuracy_cases": acc_cases,
    }


def add_arguments(ap):
    """The batch's sizes and the baseline's cases (``--smoke``: tiny sizes, for tests)."""
    ap.add_argument("--n-speeds", type=int, default=64)
    ap.add_argument("--n-seeds", type=int, default=32)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--t-settle", type=float, default=5.0)
    ap.add_argument("--chunk-size", type=int, default=256)
    ap.add_argument("--accuracy-cases", type=int, default=3)
    ap.add_argument("--baseline-cases", type=int, default=12)
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    if args.smoke:
        args.n_speeds, args.n_seeds, args.t_end, args.t_settle = 4, 2, 2.0, 0.5
        args.accuracy_cases, args.baseline_cases, args.chunk_size = 2, 2, 8

    speeds = np.linspace(5.0, 45.0, args.n_speeds)
    seeds = np.arange(args.n_seeds)
    setup = Setup(args.t_end, args.dt, args.t_settle, speeds.max())
    results = {
        "linear": bench("linear", setup, heave2dof.Params.ga_urban_maglev(), speeds, seeds, args),
        "nonlinear": bench(
            "nonlinear",
            setup,
            heave2dof.Params.ga_urban_maglev(primary="cubic"),
            speeds,
            seeds,
            args,
        ),
    }
    lin, nl = results["linear"], results["nonlinear"]
    summary = {
        "speedup_linear": lin["speedup"],
        "speedup_nonlinear": nl["speedup"],
        "trajectories_per_s_linear": lin["trajectories_per_s"],
        "trajectories_per_s_nonlinear": nl["trajectories_per_s"],
        "compile_s": {"linear": lin["compile_s"], "nonlinear": nl["compile_s"]},
        "per_step_us_nonlinear": nl["per_step_us"],
        "per_step_us_solve_ivp_nonlinear": nl["per_step_us_solve_ivp"],
        "per_step_speedup_nonlinear": nl["per_step_speedup"],
        "per_step_note": "wall time per solver step (accepted + rejected; Tsit5 and RK45 both "
        "evaluate the right-hand side 6 times a step): ours over the whole batch, solve_ivp over "
        "its timed cases (steps from nfev)",
        "accuracy_measure": "max |car-body acc - reference| / max |reference acc| over the record; "
        "reference: solve_ivp DOP853 rtol 1e-11 on the continuous profile",
        "accuracy": {
            "linear": {"ours": lin["accuracy_ours"], "baseline": lin["accuracy_baseline"]},
            "nonlinear": {"ours": nl["accuracy_ours"], "baseline": nl["accuracy_baseline"]},
        },
        "baseline": "scipy.integrate.solve_ivp RK45 loop, tolerance matched, timed on a subset "
        "and scaled",
        "batch": {
            "speeds": int(speeds.size),
            "seeds": int(seeds.size),
            "t_end_s": args.t_end,
            "dt_s": args.dt,
        },
        "details": results,
        "device_count": jax.device_count(),
        "backend": jax.default_backend(),
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "jax_version": jax.__version__,
    }
    print(
        f"time-domain batch: {speeds.size} speeds × {seeds.size} seeds × {args.t_end:g} s "
        f"at {1 / args.dt:g} Hz ({jax.device_count()} device(s))"
    )
    for kind, r in results.items():
        print(
            f"  {kind:9s}: ours {r['ours_s']:.2f} s ({r['trajectories_per_s']:.1f} traj/s, "
            f"compile {r['compile_s']:.1f} s, error {r['accuracy_ours']:.1e}); solve_ivp RK45 "
            f"rtol {r['baseline_rtol']:g}: {r['baseline_s_scaled']:.0f} s scaled from "
            f"{r['baseline_cases_timed']} cases (error {r['accuracy_baseline']:.1e}) "
            f"-> {r['speedup']:.0f}x"
        )
    print(
        f"  per solver step (nonlinear): ours {nl['per_step_us']:.2f} µs, solve_ivp "
        f"{nl['per_step_us_solve_ivp']:.1f} µs ({nl['per_step_speedup']:.0f}x); steps per case "
        f"ours/solve_ivp {nl['steps_per_case_ratio']:.2f}"
    )
    return summary


def headline(s: dict) -> list[study.Row]:
    """The batches' speed-ups over a solve_ivp loop at matched accuracy."""
    return [
        study.ours_only(
            "linear time-domain batch vs solve_ivp",
            s["speedup_linear"],
            "×",
            paper="solve_ivp loop",
        ),
        study.ours_only(
            "nonlinear time-domain batch vs solve_ivp",
            s["speedup_nonlinear"],
            "×",
            paper="solve_ivp loop",
        ),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
