r"""Gradient-based tuning of the GA heave model's suspension, against a grid and Nelder–Mead.

Minimise the ISO 2631-1 Wk-weighted RMS car-body acceleration averaged over 10, 20, 30 and
45 m/s on the German high-disturbance vertical spectrum (ORE B176, docs/RIDE.md) with pad averaging
(Lp = 3.6 m), over the secondary stiffness k2, secondary damping c2 and primary damping c1:

- bounds: secondary undamped frequency √(k2/m2)/2π in 0.6–1.5 Hz, c2 in 1e3–3e5 N·s/m,
  c1 in 0–1e5 N·s/m;
- constraints at every speed: 3σ secondary stroke ≤ 15 mm and 3σ gap variation ≤ 5 mm;
- every RMS integrated over 0.1–100 Hz, one-sided PSDs (docs/RIDE.md); start: the paper's design.

The vehicle is the one GA vehicle, half full (``vehicles.ga_urban_maglev``): at each speed its
primary stiffness k1 is the Halbach + LSM force law's at the levitated gap (1.05e7 N/m at 10 m/s
to 1.34e7 N/m at 45 m/s), held fixed while the secondary and c1 are tuned.

Compared with (a) a dense 100 × 100 grid over k2 × c2 at c1 = 0 and a coarser 3-D grid (each one
compiled call), and (b) ``scipy.optimize.minimize(method="Nelder-Mead")`` on the same penalised
loss. A time-domain variant (RMS from ``lsim`` runs over 16 seeds of synthesised guideway, the
gradient through the simulation) is tuned on independent seed sets, and its optimum is compared
with the frequency-domain one within the spread of those sets.

Writes ``tune_secondary_suspension.png`` (loss landscape with constraint boundaries and the
optimiser path; loss history) and ``summary.json`` to ``--out``.
"""

from __future__ import annotations

import functools
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, losses, plotting, study, tune
from maglev_jax.models import heave2dof
from maglev_jax.study import check, ours_only

STUDY = study.Study(
    "tune_secondary_suspension",
    paper="ga",
    kind="tuning",
    order=5,
    smoke_by_default="the default adds a time-domain tuning over four seed sets (about 7 min "
    "on 2 cores); smoke keeps the frequency-domain tuning against the grids",
)

SPEEDS = (10.0, 20.0, 30.0, 45.0)
PAD_LENGTH = 3.6
OUTPUTS = ("carbody_acc", "stroke", "gap")
STROKE_MAX, GAP_MAX = 15e-3, 5e-3  # 3σ limits [m]
F2_BOUNDS_HZ = (0.6, 1.5)
C2_BOUNDS = (1e3, 3e5)
C1_BOUNDS = (0.0, 1e5)
SPECTRUM = functools.partial(guideway.spectra.german, level="high", direction="vertical")
CONSTRAINT_NAMES = [f"stroke_3sigma@{v:g}m/s" for v in SPEEDS] + [
    f"gap_3sigma@{v:g}m/s" for v in SPEEDS
]


def k2_bounds(m2):
    return tuple(m2 * (2 * np.pi * f) ** 2 for f in F2_BOUNDS_HZ)


# ---------------------------------------------------------------- frequency-domain problem


@functools.cache
def k1_by_speed() -> dict:
    """The half-full vehicle's primary stiffness at each speed [N/m] (force law); evaluated
    eagerly even when first called inside a trace."""
    with jax.ensure_compile_time_eval():
        return {v: float(heave2dof.Params.ga_urban_maglev("half", speed=v).k1) for v in SPEEDS}


def per_speed(measure, params):
    """``measure(params with k1 of the vehicle at v, [v])`` for every speed, batched (``vmap``)
    over the speeds: ``{name: (n_speeds, ...)}``."""
    k1 = jnp.asarray([k1_by_speed()[v] for v in SPEEDS])

    def one(k1_v, v):
        out = measure(params.replace(k1=k1_v), v[None])
        return {k: x[0] for k, x in out.items()}

    return jax.vmap(one)(k1, jnp.asarray(SPEEDS))


def fd_measures(params):
    def measure(p, speeds):
        return losses.frequency_domain_rms(
            functools.partial(heave2dof.freqresp_guideway, outputs=OUTPUTS),
            p,
            speeds,
            SPECTRUM,
            outputs=OUTPUTS,
            weightings={"carbody_acc": "Wk"},
            pad_length=PAD_LENGTH,
            f_min_hz=0.1,
            f_max_hz=100.0,
        )

    return per_speed(measure, params)


def fd_loss(params):
    """Speed-averaged Wk RMS car-body acceleration [m/s²]."""
    return jnp.mean(fd_measures(params)["carbody_acc"])


def fd_constraints(params):
    """g ≤ 0: 3σ stroke − 15 mm and 3σ gap − 5 mm at each speed, scaled to mm."""
    m = fd_measures(params)
    return 1e3 * jnp.concatenate([3 * m["stroke"] - STROKE_MAX, 3 * m["gap"] - GAP_MAX])


def penalised(params, rho=1e3):
    """The penalised loss both the grid-free baselines see: loss + ρ·Σ max(0, g)²."""
    return fd_loss(params) + rho * jnp.sum(jnp.maximum(fd_constraints(params), 0.0) ** 2)


def grid_search(base, n2, n_c2, n_c1, c1_fixed=0.0):
    """Best feasible design on a grid (f2 log-spaced, c2 log-spaced, c1 linear; c1 = c1_fixed
    when n_c1 = 1), one compiled call."""
    m2 = float(base.m2)
    k2s = m2 * (2 * np.pi * np.geomspace(*F2_BOUNDS_HZ, n2)) ** 2
    c2s = np.geomspace(*C2_BOUNDS, n_c2)
    c1s = np.linspace(*C1_BOUNDS, n_c1) if n_c1 > 1 else np.array([float(c1_fixed)])
    K, C, C1 = np.meshgrid(k2s, c2s, c1s, indexing="ij")

    # one vmapped call: the default freqresp path is the same for every design
    @jax.jit
    def evaluate(k, c, c1):
        def one(x):
            p = base.replace(k2=x[0], c2=x[1], c1=x[2])
            return fd_loss(p), fd_constraints(p)

        return jax.vmap(one)((k, c, c1))

    t0 = time.perf_counter()
    L, G = jax.block_until_ready(
        evaluate(jnp.asarray(K.ravel()), jnp.asarray(C.ravel()), jnp.asarray(C1.ravel()))
    )
    wall = time.perf_counter() - t0
    L, G = np.asarray(L).reshape(K.shape), np.asarray(G).reshape(K.shape + (-1,))
    feasible = np.all(G <= 0, axis=-1)
    Lf = np.where(feasible, L, np.inf)
    i = np.unravel_index(np.argmin(Lf), L.shape)
    return {
        "k2s": k2s,
        "c2s": c2s,
        "c1s": c1s,
        "L": L,
        "G": G,
        "wall_s": wall,
        "best": {"loss": float(Lf[i]), "k2": float(K[i]), "c2": float(C[i]), "c1": float(C1[i])},
        "evals": int(L.size),
    }


def nelder_mead(base, start):
    """scipy Nelder–Mead on the penalised loss in (log k2, log c2, c1/1e5), bounded."""
    from scipy.optimize import minimize

    kb = k2_bounds(float(base.m2))
    f = jax.jit(
        lambda z: penalised(base.replace(k2=jnp.exp(z[0]), c2=jnp.exp(z[1]), c1=1e5 * z[2]))
    )
    z0 = np.array([np.log(start[0]), np.log(start[1]), start[2] / 1e5])
    bounds = [(np.log(kb[0]), np.log(kb[1])), tuple(np.log(C2_BOUNDS)), (0.0, 1.0)]
    t0 = time.perf_counter()
    res = minimize(
        lambda z: float(f(jnp.asarray(z))),
        z0,
        method="Nelder-Mead",
        bounds=bounds,
        options={"xatol": 1e-6, "fatol": 1e-9, "maxfev": 20000},
    )
    wall = time.perf_counter() - t0
    k2, c2, c1 = float(np.exp(res.x[0])), float(np.exp(res.x[1])), float(1e5 * res.x[2])
    p = base.replace(k2=k2, c2=c2, c1=c1)
    return {
        "loss": float(fd_loss(p)),
        "penalised": float(res.fun),
        "evals": int(res.nfev),
        "k2": k2,
        "c2": c2,
        "c1": c1,
        "max_constraint": float(jnp.max(fd_constraints(p))),
        "wall_s": wall,
        "message": str(res.message),
    }


def free_bounds(base):
    return {"k2": k2_bounds(float(base.m2)), "c2": C2_BOUNDS, "c1": C1_BOUNDS}


# ---------------------------------------------------------------- time-domain variant


def td_problem(n_seeds, t_end, dt, t_settle, dx):
    length = max(SPEEDS) * t_end + PAD_LENGTH + 4 * dx

    def profile(key):
        return guideway.profiles.synthesize(key, SPECTRUM, length, dx).averaged(PAD_LENGTH)

    def measures(params, keys):
        def measure(p, speeds):
            return losses.time_domain_rms(
                heave2dof.state_space,
                p,
                speeds,
                profile,
                keys,
                outputs=OUTPUTS,
                weightings={"carbody_acc": "Wk"},
                dt=dt,
                t_end=t_end,
                t_settle=t_settle,
            )

        return per_speed(measure, params)

    def make(keys):
        def loss(params):
            return jnp.mean(measures(params, keys)["carbody_acc"])

        def constraints(params):
            m = measures(params, keys)
            # RMS over the seeds (mean square averaged), then the 3σ limits
            stroke = jnp.sqrt(jnp.mean(m["stroke"] ** 2, axis=1))
            gap = jnp.sqrt(jnp.mean(m["gap"] ** 2, axis=1))
            return 1e3 * jnp.concatenate([3 * stroke - STROKE_MAX, 3 * gap - GAP_MAX])

        return loss, constraints

    return make


def add_arguments(ap):
    ap.add_argument("--grid", type=int, default=100, help="k2 × c2 grid side (at c1 = 0)")
    ap.add_argument("--grid3", type=int, nargs=3, default=(25, 25, 11), help="3-D grid")
    ap.add_argument("--td-seeds", type=int, default=16)
    ap.add_argument(
        "--td-sets",
        type=int,
        default=4,
        help="independent seed sets for the time-domain variant (0: skip it)",
    )
    ap.add_argument("--td-t-end", type=float, default=30.0)
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    """The tuning (``--smoke``: small grids, a short time domain): its summary."""
    if args.smoke:
        args.grid, args.grid3 = 40, (12, 12, 6)
        args.td_seeds, args.td_t_end = 4, 8.0
        args.td_sets = min(args.td_sets, 2)

    base = heave2dof.Params.ga_urban_maglev("half")
    loss_paper = float(fd_loss(base))
    g_paper = np.asarray(fd_constraints(base))

    # gradient-based tuning (frequency domain)
    t0 = time.perf_counter()
    res = tune.minimize(
        fd_loss,
        base,
        free=free_bounds(base),
        constraints=(fd_constraints,),
        progress=not args.no_progress,
    )
    t_tune = time.perf_counter() - t0
    g_tuned = np.asarray(fd_constraints(res.params))
    tuned = {k: float(getattr(res.params, k)) for k in ("k2", "c2", "c1")}

    grid2 = grid_search(base, args.grid, args.grid, 1)
    grid3 = grid_search(base, *args.grid3)
    grid_best = min(grid2["best"]["loss"], grid3["best"]["loss"])
    nm = nelder_mead(base, (float(base.k2), float(base.c2), float(base.c1)))

    # time-domain variant: tune on independent seed sets, compare with the FD optimum
    make = td_problem(args.td_seeds, args.td_t_end, dt=2e-3, t_settle=5.0, dx=0.1)
    td = []
    for s in range(args.td_sets):
        keys = jax.random.split(jax.random.key(1000 + s), args.td_seeds)
        loss_td, cons_td = make(keys)
        t1 = time.perf_counter()
        r = tune.minimize(
            loss_td,
            res.params,
            free=free_bounds(base),
            constraints=(cons_td,),
            progress=not args.no_progress,
            steps=60,
        )
        td.append(
            {
                "k2": float(r.params.k2),
                "c2": float(r.params.c2),
                "c1": float(r.params.c1),
                "loss_td": float(r.loss),
                "loss_fd_at_td_optimum": float(fd_loss(r.params)),
                "evals": int(r.n_loss_evals),
                "wall_s": time.perf_counter() - t1,
                "reason": r.reason,
            }
        )
    time_domain = None
    if td:
        td_mean = {k: float(np.mean([t[k] for t in td])) for k in ("k2", "c2", "c1")}
        td_sd = {
            k: float(np.std([t[k] for t in td], ddof=1)) if len(td) > 1 else float("nan")
            for k in ("k2", "c2", "c1")
        }
        # statistical error of the mean of the sets' optima; a bound that binds has no spread
        td_se = {k: td_sd[k] / np.sqrt(len(td)) for k in td_sd}
        td_within = {
            k: bool(abs(td_mean[k] - tuned[k]) <= max(3 * td_se[k], 1e-6 * abs(tuned[k]) + 1e-9))
            for k in tuned
        }
        time_domain = {
            "sets": td,
            "mean": td_mean,
            "sd": td_sd,
            "se_of_mean": td_se,
            "fd_optimum_within_3se": td_within,
            "seeds_per_set": args.td_seeds,
            "t_end_s": args.td_t_end,
        }

    active = [n for n, g in zip(CONSTRAINT_NAMES, g_tuned, strict=True) if g > -1e-3]
    bounds_active = [
        k
        for k, (lo, hi) in free_bounds(base).items()
        if min(abs(tuned[k] - lo), abs(tuned[k] - hi)) <= 1e-4 * (hi - lo)
    ]
    summary = {
        "loss_paper": loss_paper,
        "loss_tuned": float(res.loss),
        "loss_grid_best": grid_best,
        "loss_grid2d_best": grid2["best"]["loss"],
        "loss_grid3d_best": grid3["best"]["loss"],
        "loss_nelder_mead": nm["loss"],
        "tuned_vs_grid_best": float(res.loss) / grid_best,
        "evals_gradient": int(res.n_loss_evals),
        "grad_evals_gradient": int(res.n_grad_evals),
        "evals_grid": grid2["evals"] + grid3["evals"],
        "evals_grid2d": grid2["evals"],
        "evals_grid3d": grid3["evals"],
        "evals_nelder_mead": nm["evals"],
        "params_paper": {k: float(getattr(base, k)) for k in ("k2", "c2", "c1")},
        "params_tuned": tuned,
        "secondary_frequency_tuned_hz": float(np.sqrt(tuned["k2"] / float(base.m2)) / (2 * np.pi)),
        "params_grid2d_best": grid2["best"],
        "params_grid3d_best": grid3["best"],
        "params_nelder_mead": {k: nm[k] for k in ("k2", "c2", "c1")},
        "active_constraints": active,
        "active_bounds": bounds_active,
        "constraints_paper_mm": dict(zip(CONSTRAINT_NAMES, g_paper.tolist(), strict=True)),
        "constraints_tuned_mm": dict(zip(CONSTRAINT_NAMES, g_tuned.tolist(), strict=True)),
        "constraints_hold": bool(np.all(g_tuned <= 1e-6)),
        "termination": res.reason,
        "tune_wall_s": t_tune,
        "grid_wall_s": grid2["wall_s"] + grid3["wall_s"],
        "nelder_mead_wall_s": nm["wall_s"],
        "time_domain": time_domain,
    }
    # the landscape is drawn at the tuned c1 (a picture only: not counted in evals_grid)
    slice_at_tuned = grid_search(base, args.grid, args.grid, 1, c1_fixed=tuned["c1"])
    plot(base, res, slice_at_tuned, nm, td, summary, args.out / "tune_secondary_suspension.png")

    print("GA heave model: Wk RMS car-body acceleration averaged over 10/20/30/45 m/s, German high")
    print(f"  paper design     {loss_paper:.5f} m/s²  (max constraint {g_paper.max():+.2f} mm)")
    print(
        f"  gradient (L-BFGS, augmented Lagrangian) {res.loss:.5f} m/s² in {res.n_loss_evals} "
        f"loss evaluations ({res.n_grad_evals} gradients), {t_tune:.1f} s"
    )
    print(
        f"    k2 = {tuned['k2']:.4g} N/m ({summary['secondary_frequency_tuned_hz']:.3f} Hz), "
        f"c2 = {tuned['c2']:.4g} N·s/m, c1 = {tuned['c1']:.4g} N·s/m; active: "
        f"{', '.join(active + bounds_active) or 'none'}"
    )
    print(
        f"  grid 2-D {args.grid}² at c1 = 0: {grid2['best']['loss']:.5f}; 3-D "
        f"{'×'.join(map(str, args.grid3))}: {grid3['best']['loss']:.5f} "
        f"({summary['evals_grid']} evaluations)"
    )
    print(
        f"  Nelder–Mead (penalised): {nm['loss']:.5f} in {nm['evals']} evaluations "
        f"(max constraint {nm['max_constraint']:+.3f} mm)"
    )
    print(f"  tuned / grid best = {summary['tuned_vs_grid_best']:.4f}")
    if time_domain:
        m, se = time_domain["mean"], time_domain["se_of_mean"]
        print(
            f"  time domain ({len(td)} sets × {args.td_seeds} seeds): k2 {m['k2']:.4g} ± "
            f"{se['k2']:.2g}, c2 {m['c2']:.4g} ± {se['c2']:.2g}, c1 {m['c1']:.4g} ± "
            f"{se['c1']:.2g}; FD optimum within 3 SE: {time_domain['fd_optimum_within_3se']}"
        )
    return summary


def plot(base, res, grid2, nm, td, s, path):
    plt = plotting.use_agg()
    m2 = float(base.m2)
    f2 = np.sqrt(grid2["k2s"] / m2) / (2 * np.pi)
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.5))
    ax = axes[0]
    L = grid2["L"][:, :, 0].T  # (c2, k2)
    from matplotlib.colors import LogNorm

    c1_slice = float(grid2["c1s"][0])
    cs = ax.contourf(
        f2,
        grid2["c2s"],
        L,
        levels=np.geomspace(L.min(), L.max(), 30),
        norm=LogNorm(),
        cmap="viridis",
    )
    fig.colorbar(
        cs, ax=ax, label="speed-averaged Wk RMS car-body acceleration [m/s²]", format="%.3f"
    )
    G = grid2["G"][:, :, 0, :]
    stroke = G[..., : len(SPEEDS)].max(axis=-1).T
    gap = G[..., len(SPEEDS) :].max(axis=-1).T
    ax.contour(f2, grid2["c2s"], stroke, levels=[0], colors="w", linewidths=2)
    ax.contour(f2, grid2["c2s"], gap, levels=[0], colors="orange", linewidths=2)
    ax.contourf(
        f2, grid2["c2s"], np.maximum(stroke, gap), levels=[0, np.inf], colors="none", hatches=["//"]
    )
    path_p = res.param_history
    if path_p is not None:
        ax.plot(
            np.sqrt(np.asarray(path_p["k2"]) / m2) / (2 * np.pi),
            path_p["c2"],
            "r.-",
            ms=4,
            lw=1,
            label="gradient path (all iterates)",
        )
    pp, pt = s["params_paper"], s["params_tuned"]
    ax.plot(np.sqrt(pp["k2"] / m2) / (2 * np.pi), pp["c2"], "ws", ms=8, label="paper design")
    ax.plot(
        np.sqrt(pt["k2"] / m2) / (2 * np.pi),
        pt["c2"],
        "r*",
        ms=16,
        label=f"tuned (c1 = {pt['c1']:.3g} N·s/m)",
    )
    gb = s["params_grid2d_best"]
    ax.plot(
        np.sqrt(gb["k2"] / m2) / (2 * np.pi),
        gb["c2"],
        "c^",
        ms=9,
        label="best feasible 2-D grid point",
    )
    ax.plot(np.sqrt(nm["k2"] / m2) / (2 * np.pi), nm["c2"], "mx", ms=10, mew=2, label="Nelder–Mead")
    for t in td:
        ax.plot(np.sqrt(t["k2"] / m2) / (2 * np.pi), t["c2"], "o", mfc="none", mec="pink", ms=7)
    ax.plot([], [], "o", mfc="none", mec="pink", label="time-domain optima (seed sets)")
    ax.plot([], [], color="w", lw=2, label="3σ stroke = 15 mm (hatched: infeasible)")
    ax.plot([], [], color="orange", lw=2, label="3σ gap = 5 mm")
    ax.set_yscale("log")
    ax.set_xlabel("secondary undamped frequency √(k2/m2)/2π [Hz]")
    ax.set_ylabel("secondary damping c2 [N·s/m]")
    ax.set_title(f"Loss landscape at the tuned c1 = {c1_slice:.3g} N·s/m, constraints, path")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1]
    ax.semilogy(res.loss_history, "r.-", label="gradient: loss per iteration")
    ax.axhline(s["loss_grid_best"], color="c", ls="--", label="best feasible grid point")
    ax.axhline(s["loss_paper"], color="k", ls=":", label="paper design")
    ax.set_xlabel("iteration (all augmented-Lagrangian rounds)")
    ax.set_ylabel("speed-averaged Wk RMS [m/s²]")
    ax.set_title(
        f"{s['evals_gradient']} loss evaluations vs {s['evals_grid']} (grids), "
        f"{s['evals_nelder_mead']} (Nelder–Mead)"
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return plotting.save(fig, path)


def headline(s: dict) -> list[study.Row]:
    """The report's rows (our tuning against the paper's design and the grids) from the
    summary."""
    return [
        check(
            "gradient tuning beats the paper's k2, c2 (Wk RMS, 10–45 m/s)",
            f"tuned {s['loss_tuned']:.4g} m/s² against the paper design's {s['loss_paper']:.4g}",
            s["loss_tuned"] < s["loss_paper"] and s["constraints_hold"],
            "lower, constraints hold",
            paper="(our tuning)",
        ),
        check(
            "gradient tuning against a grid search",
            f"{s['loss_tuned']:.4g} with {s['evals_gradient']} evaluations vs grid best "
            f"{s['loss_grid_best']:.4g} with {s['evals_grid']}",
            s["loss_tuned"] <= s["loss_grid_best"] * (1 + 1e-6),
            "≤ grid best",
        ),
        ours_only(
            "tuned k2, c2, c1",
            "{k2:.4g} N/m, {c2:.4g} N·s/m, {c1:.4g} N·s/m".format(**s["params_tuned"]),
        ),
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
