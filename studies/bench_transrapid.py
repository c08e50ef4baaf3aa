r"""Benchmark: one Transrapid pass over three girders on bearings (``models.transrapid_vertical``)
in maglev_jax vs ``scipy.integrate.solve_ivp`` on the same model.

Ours: ``transrapid_vertical.crossing`` at 100 km/h (diffrax Tsit5 with the PID controller,
rtol 1e-6, atol 1e-12, 4096 saved times with all outputs), compiled once with ``jax.jit``; the
compile time is reported apart (``.lower().compile()``), ``pass_s`` is the best of three timed
calls of the compiled pass after a warm-up (``block_until_ready``). Also the three speeds
80/100/120 km/h in one ``vmap``-ed call.

Baseline: what a user would otherwise write — the same equations in numpy (the same force
tables and cubic Hermite lookup, the same kinematics; checked against the JAX vector field to
rounding) integrated by ``solve_ivp`` (RK45, its default). Because a numpy pass takes long, the
baseline runs over the first ``--t-sub`` seconds of the pass (the train running onto the three
girders, all excitations present) and its time is scaled to the whole pass by duration
(said in ``summary.json``).

Matched accuracy: over the first ``--t-acc`` seconds both are compared with a tight reference
(``solve_ivp`` DOP853, rtol 1e-10, atol 1e-16); the error measure is the largest error of the
girders' heave and pitch over the record, each divided by its largest |value|. Ours runs at its
default settings; the baseline's tolerance is the loosest of rtol = 1e-3 … 1e-7 (atol =
rtol·1e-6, ours' ratio) whose error does not exceed ours.

Writes ``summary.json`` (``pass_s``, ``compile_s``, ``speedup_vs_solve_ivp``, …) to ``--out``
(default ``results/bench_transrapid/``).
"""

from __future__ import annotations

import os
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import study
from maglev_jax.models import transrapid_vertical as tv
from maglev_jax.simulate import simulate

SPEED_KMH = 100.0
SPEEDS_KMH = (80.0, 100.0, 120.0)
N_SAVE = 4096
RTOL, ATOL = 1e-6, 1e-12  # crossing()'s defaults
LADDER = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
CHASSIS_OFFSETS = (3.0, 1.0, -1.0, -3.0)  # chassis k holds middle magnet 2k+1 (model docstring)

STUDY = study.Study("bench_transrapid", paper="transrapid", kind="benchmark", order=3)


class NumpyModel:
    """The transrapid_vertical equations in numpy (module docstring of the model)."""

    def __init__(self, p, speed, x0):
        tb = p.tables
        self.Y, self.D = np.asarray(tb.values), np.asarray(tb.tangents)
        self.s0, self.ds, self.n = float(tb.s0), float(tb.ds), self.Y.shape[0]
        self.L = float(tb.length)
        self.ks = 2 * np.pi / float(tb.slot_pitch)
        self.eps, self.xs = float(tb.slot_modulation), float(tb.slot_origin)
        self.C, self.S = float(tb.full[1]), float(tb.full[2])
        g = p.girders
        self.joints = np.asarray(g.joint_positions())
        self.centres = np.asarray(g.centres())
        self.ng = g.n_girders
        self.a, self.k, self.d = (float(x) for x in (g.bearing_offset, g.bearing_stiffness,
                                                     g.bearing_damping))  # fmt: skip
        self.mg, self.Ig = float(g.mass), float(g.pitch_inertia)
        self.offsets = np.asarray(tv.magnet_positions(p, 0.0))
        J = np.zeros((9, 4))
        for k in range(4):
            J[2 * k + 1, k] = 1.0
            J[2 * k, k] = J[2 * k + 2, k] = 0.5
        self.J = J
        self.Msg_inv = np.linalg.inv(float(p.m_chassis) * np.eye(4) + float(p.m_magnet) * J.T @ J)
        self.xk = self.L * np.asarray(CHASSIS_OFFSETS)
        self.fbar, self.fend = float(p.nominal_magnet_force), float(p.end_magnet_load)
        self.c, self.dm = float(p.c_magnet), float(p.d_magnet)
        self.ka, self.da = float(p.k_air), float(p.d_air)
        self.mwk, self.Iwk = float(p.m_carbody), float(p.I_carbody)
        self.v, self.x0 = float(speed), float(x0)

    def lookup(self, s):
        u = np.clip((s - self.s0) / self.ds, 0.0, self.n - 1.0)
        j = np.clip(np.floor(u), 0, self.n - 2).astype(int)
        t = (u - j)[..., None]
        t2, t3 = t * t, t * t * t
        return ((2 * t3 - 3 * t2 + 1) * self.Y[j] + (t3 - 2 * t2 + t) * self.D[j]
                + (-2 * t3 + 3 * t2) * self.Y[j + 1] + (t3 - t2) * self.D[j + 1])  # fmt: skip

    def rhs(self, t, y):
        ng, v = self.ng, self.v
        npos = 6 + 2 * ng
        pos, vel = y[:npos], y[npos:]
        zg, bg, zdg, bdg = pos[6::2], pos[7::2], vel[6::2], vel[7::2]
        x_i = self.x0 + v * t + self.offsets
        psi = self.ks * (x_i - self.xs)
        c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
        tab = self.lookup(x_i[:, None] - self.joints[None, :])
        A = tab[..., 0] + self.eps * (c * tab[..., 1] - s * tab[..., 2])
        B = tab[..., 3] + self.eps * (c * tab[..., 4] - s * tab[..., 5])
        T = 1.0 + self.eps * (np.cos(psi) * self.C - np.sin(psi) * self.S)
        phi, mu = A[:, :-1] - A[:, 1:], B[:, :-1] - B[:, 1:]
        arm = phi * (x_i[:, None] - self.centres[None, :]) + mu
        mid = slice(7, 16)
        w = (phi[mid] @ zg + arm[mid] @ bg) / T[mid]
        wd = (phi[mid] @ (zdg + v * bg) + arm[mid] @ bdg) / T[mid]
        base_mid = self.fbar + self.c * (w - self.J @ pos[:4]) + self.dm * (wd - self.J @ vel[:4])
        base = np.concatenate([np.full(7, self.fend), base_mid, np.full(7, self.fend)])
        load, moment = base @ phi, base @ arm
        air = self.ka * (pos[:4] - pos[4] - self.xk * pos[5]) + self.da * (
            vel[:4] - vel[4] - self.xk * vel[5]
        )
        q_sg = self.J.T @ (T[mid] * base_mid - self.fbar) - air
        lev = np.array([-self.a, self.a])
        wb = zg[:, None] + bg[:, None] * lev
        wdb = zdg[:, None] + bdg[:, None] * lev
        spring = self.k * wb + self.d * wdb
        zdd = (-load - spring.sum(1)) / self.mg
        bdd = (-moment - (spring * lev).sum(1)) / self.Ig
        acc = np.concatenate([self.Msg_inv @ q_sg, [air.sum() / self.mwk,
                              (self.xk * air).sum() / self.Iwk],
                              np.stack([zdd, bdd], 1).ravel()])  # fmt: skip
        return np.concatenate([vel, acc])


def girder_error(ys, ref, ng):
    """max over the girders' heave and pitch of max|y − ref| / max|ref| (ys: (n_t, n_states))."""
    errs = []
    for off in (6, 7):  # heave, pitch
        idx = off + 2 * np.arange(ng)
        errs.append(np.max(np.abs(ys[:, idx] - ref[:, idx])) / np.max(np.abs(ref[:, idx])))
    return float(max(errs))


def add_arguments(ap):
    """The baseline's horizons (``--smoke``: one timed pass, no batch, short baseline horizons,
    for tests)."""
    ap.add_argument("--t-sub", type=float, default=0.8, help="baseline timing horizon [s]")
    ap.add_argument("--t-acc", type=float, default=0.4, help="accuracy horizon [s]")


def run(args) -> dict:
    if args.smoke:
        args.t_sub, args.t_acc = 0.1, 0.08
    from scipy.integrate import solve_ivp

    p = tv.Params.transrapid()
    v = SPEED_KMH / 3.6
    x_start, x_end = tv.pass_span(p)
    t_pass = float((x_end - x_start) / v) + 0.3  # crossing()'s settling time included

    def one(speed):
        tr = tv.run(p, tv.crossing(p, speed), n_save=N_SAVE, throw=False)
        return tr.ys, tr.outputs, tr.stats["num_steps"], tr.ok

    # ours: compile apart, then the compiled pass (best of three after a warm-up)
    t0 = time.perf_counter()
    compiled = jax.jit(one).lower(jnp.asarray(v)).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(jnp.asarray(v)))
    runs = []
    for _ in range(1 if args.smoke else 3):
        t0 = time.perf_counter()
        out = jax.block_until_ready(compiled(jnp.asarray(v)))
        runs.append(time.perf_counter() - t0)
    pass_s = min(runs)
    n_steps, ok = int(out[2]), bool(out[3])

    batch3 = None
    if not args.smoke:  # the three speeds in one vmapped call
        speeds = jnp.asarray(SPEEDS_KMH) / 3.6
        t0 = time.perf_counter()
        batched = jax.jit(jax.vmap(one)).lower(speeds).compile()
        compile_batch_s = time.perf_counter() - t0
        jax.block_until_ready(batched(speeds))
        t0 = time.perf_counter()
        outb = jax.block_until_ready(batched(speeds))
        batch_s = time.perf_counter() - t0
        ok = ok and bool(np.all(np.asarray(outb[3])))
        batch3 = {
            "speeds_kmh": list(SPEEDS_KMH),
            "batch_s": batch_s,
            "per_pass_s": batch_s / len(SPEEDS_KMH),
            "compile_s": compile_batch_s,
            "steps": np.asarray(outb[2]).tolist(),
        }

    # the numpy model agrees with the JAX vector field
    npm = NumpyModel(p, v, x_start)
    drive = tv.crossing(p, v)
    rng = np.random.default_rng(0)
    rhs_diff = 0.0
    for t in (0.3, 1.1, 2.0, 3.0):
        y = rng.normal(size=24) * np.r_[[1e-4] * 6, [1e-5, 1e-6] * 3, [1e-3] * 6, [1e-3, 1e-4] * 3]
        ref = np.asarray(tv.vector_field(t, jnp.asarray(y), (p, drive, None)))
        rhs_diff = max(rhs_diff, float(np.max(np.abs(npm.rhs(t, y) - ref) / np.max(np.abs(ref)))))

    # matched accuracy over [0, t_acc]
    y0 = np.zeros(24)
    ts_acc = np.linspace(0.0, args.t_acc, 801)
    ref = solve_ivp(npm.rhs, (0.0, args.t_acc), y0, method="DOP853", t_eval=ts_acc, rtol=1e-10,
                    atol=1e-16).y.T  # fmt: skip
    ours_acc = simulate(tv.vector_field, jnp.zeros(24), args.t_acc, args=(p, drive, None),
                        saveat=ts_acc, rtol=RTOL, atol=ATOL, max_steps=200_000)  # fmt: skip
    e_ours = girder_error(np.asarray(ours_acc.ys), ref, 3)
    ladder = {}
    for r in LADDER:
        sol = solve_ivp(npm.rhs, (0.0, args.t_acc), y0, t_eval=ts_acc, rtol=r, atol=r * 1e-6)
        ladder[r] = girder_error(sol.y.T, ref, 3) if sol.success else float("inf")
    matched = [r for r in LADDER if ladder[r] <= e_ours]
    rtol_base = matched[0] if matched else LADDER[-1]

    # baseline timing over [0, t_sub], scaled to the pass
    t0 = time.perf_counter()
    sol = solve_ivp(
        npm.rhs,
        (0.0, args.t_sub),
        y0,
        rtol=rtol_base,
        atol=rtol_base * 1e-6,
        t_eval=np.linspace(0.0, args.t_sub, max(2, int(N_SAVE * args.t_sub / t_pass))),
    )
    t_base_sub = time.perf_counter() - t0  # fmt: skip
    baseline_pass_s = t_base_sub * t_pass / args.t_sub
    # the cost of one solver step on the same right-hand side: Tsit5 and RK45 both evaluate it
    # 6 times a step (accepted or rejected); RK45's steps from nfev (bench_sweep.rk45_steps)
    base_steps = (int(sol.nfev) - 2) / 6
    per_step_us = pass_s / n_steps * 1e6
    per_step_us_base = t_base_sub / base_steps * 1e6
    s = {
        "pass_s": pass_s,
        "compile_s": compile_s,
        "speedup_vs_solve_ivp": baseline_pass_s / pass_s,
        "pass_under_5s": pass_s < 5.0,
        "pass_runs_s": runs,
        "speed_kmh": SPEED_KMH,
        "pass_duration_s": t_pass,
        "solver_steps": n_steps,
        "solver": "diffrax Tsit5, PID controller, rtol 1e-6, atol 1e-12, 4096 saved outputs",
        "batch3": batch3,
        "baseline": "scipy.integrate.solve_ivp RK45 on the same model in numpy, tolerance "
        "matched, timed on the first t_sub seconds and scaled to the pass by duration",
        "baseline_rtol": rtol_base,
        "baseline_s_sub": t_base_sub,
        "baseline_nfev_sub": int(sol.nfev),
        "baseline_steps_sub": base_steps,
        "per_step_us": per_step_us,
        "per_step_us_solve_ivp": per_step_us_base,
        "per_step_speedup_vs_solve_ivp": per_step_us_base / per_step_us,
        "steps_per_second_simulated_ratio": (n_steps / t_pass) / (base_steps / args.t_sub),
        "t_sub_s": args.t_sub,
        "baseline_pass_s_scaled": baseline_pass_s,
        "accuracy_measure": "max over girder heave/pitch of max|y − ref|/max|ref| on "
        f"[0, {args.t_acc:g}] s; reference solve_ivp DOP853 rtol 1e-10, atol 1e-16",
        "accuracy_ours": e_ours,
        "accuracy_baseline": ladder[rtol_base],
        "accuracy_ladder": {f"{r:g}": e for r, e in ladder.items()},
        "numpy_rhs_max_rel_diff": rhs_diff,
        "solver_ok": ok,
        "smoke": bool(args.smoke),
        "backend": jax.default_backend(),
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "jax_version": jax.__version__,
    }
    print(f"Transrapid pass at {SPEED_KMH:g} km/h ({t_pass:.2f} s simulated, {n_steps} steps):")
    runs_txt = ", ".join(f"{r:.2f}" for r in runs)
    print(f"  ours: {pass_s:.2f} s per pass after compilation (runs {runs_txt} s), compile "
          f"{compile_s:.1f} s; error {e_ours:.1e}")  # fmt: skip
    if batch3 is not None:
        print(
            f"  3 speeds in one vmap call: {batch3['batch_s']:.2f} s "
            f"({batch3['per_pass_s']:.2f} s per pass), compile {batch3['compile_s']:.1f} s"
        )
    print(
        f"  solve_ivp RK45 rtol {rtol_base:g} (error {ladder[rtol_base]:.1e}): "
        f"{t_base_sub:.1f} s for {args.t_sub:g} s -> {baseline_pass_s:.0f} s per pass scaled"
    )
    print(
        f"  speedup vs solve_ivp: {s['speedup_vs_solve_ivp']:.0f}x; numpy/JAX vector fields "
        f"agree to {rhs_diff:.1e}; pass under 5 s: {s['pass_under_5s']}"
    )
    print(
        f"  per solver step: ours {per_step_us:.1f} µs, solve_ivp {per_step_us_base:.0f} µs "
        f"({s['per_step_speedup_vs_solve_ivp']:.0f}x); steps per simulated second ours/solve_ivp "
        f"{s['steps_per_second_simulated_ratio']:.2f}"
    )
    print(f"  wrote {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """The pass time after compilation (against the paper's "a few minutes") and the speed-up."""
    return [
        study.check(
            "one 100 km/h pass after compilation",
            f"{s['pass_s']:.2f} s (compile {s['compile_s']:.1f} s)",
            s["pass_s"] < 5.0,
            "< 5 s",
            paper="MATLAB/SIMULINK: a few minutes",
            note="a benchmark on this machine, not a result of the paper's model",
        ),
        study.ours_only(
            "against solve_ivp at matched accuracy",
            s["speedup_vs_solve_ivp"],
            "×",
            paper="solve_ivp",
        ),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
