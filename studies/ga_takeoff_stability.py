r"""GA Urban Maglev take-off and surge–heave stability (GA §5.2–5.4, Fig. 6; docs/PAPERS.md §1c).

1. Take-off from rest on the landing wheels, LSM thrust eq. 21 (a = 0.5e6 N/m) commanding 1 m/s²
   to 9 m/s, without (b = 0) and with strong motor damping (b = 20 000 N·s/m): x, z, vx, ax
   against time (Fig. 6), the lift-off time (a ``simulate`` event), the oscillation amplitude after
   lift-off, and the work–energy balance. The landing-wheel clearance is not in the paper (5 mm
   here); the lift-off time is also given for 3, 5 and 7 mm.
2. The (v0, b) stability map of the levitated cruise (constant thrust plus motor damping, as the
   paper's Hurwitz analysis): the largest real part of the linearised system's eigenvalues on a
   grid, one batched (``vmap``) call, with the closed-form boundary — eq. 20 with the drag's
   derivative along the levitated equilibrium — and eq. 20's partial-derivative form, confirmed by
   nonlinear simulations at points on both sides of the boundary.

Writes ``ga_takeoff.png``, ``ga_stability_map.png`` and ``summary.json`` to ``--out`` (default
``results/ga_takeoff_stability/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import drives, plotting, study
from maglev_jax.models import eds_takeoff as et
from maglev_jax.simulate import simulate
from maglev_jax.study import check, holds, near, ours_only

STUDY = study.Study("ga_takeoff_stability", paper="ga", kind="reproduction", order=2)

B_VALUES = (0.0, 20000.0)
T_END = 20.0
OSC_WINDOW = (15.0, 20.0)  # s: the amplitude after lift-off is measured here (cruise at 9 m/s)
WHEEL_GAPS = (3e-3, 5e-3, 7e-3)
CHECK_SPEEDS = (5.0, 9.0, 15.0)
PAPER_LIFTOFF_S = 2.9


def run_takeoff(n_save):
    out = {}
    for b in B_VALUES:
        p = et.Params.ga_urban_maglev(b=b)
        t0 = time.perf_counter()
        tr = et.run(p, drives.TakeOff(), t1=T_END, n_save=n_save)
        tr.ys.block_until_ready()
        elapsed = time.perf_counter() - t0
        o = {k: np.asarray(v) for k, v in tr.outputs.items()}
        t = np.asarray(tr.ts)
        w = (t >= OSC_WINDOW[0]) & (t <= OSC_WINDOW[1])
        out[b] = {
            "t": t,
            "o": o,
            "ok": bool(tr.ok),
            "steps": int(tr.stats["num_steps"]),
            "time_s": elapsed,
            "liftoff_s": float(et.liftoff_time(p, t1=10.0)),
            "osc_vx": 0.5 * float(np.ptp(o["vx"][w])),
            "osc_x": 0.5
            * float(np.ptp((o["x"] - np.asarray(et.commanded_motion(t, 1.0, 9.0)[0]))[w])),
            "osc_gap": 0.5 * float(np.ptp(o["gap"][w])),
            "energy": et.energy_balance(tr, p),
        }
    return out


def growth_rate(p, v0, b, t1):
    """Asymptotic growth rate [1/s] of the nonlinear cruise model after a small kick (1e-4 m/s):
    the slope of log e(t) between the first and last sixth of the run, e the perturbation norm
    √(Δv² + (ω_h Δz)² + Δż²) with ω_h the heave frequency (so heave and surge modes both count)."""
    gap0 = float(et.levitated_gap(p, v0))
    f = et.cruise_vector_field(p, v0, b, gap0)
    z0 = gap0 - float(p.magnets.centred_gap)
    y0 = jnp.array([v0 + 1e-4, z0, 0.0])
    tr = simulate(f, y0, t1, n_save=4001, rtol=1e-10, atol=1e-13, throw=False)
    t, y = np.asarray(tr.ts), np.asarray(tr.ys)
    w_h = np.sqrt(-float(et.critical_damping(p, v0)["dL_dgap"]) / float(p.mass))
    e = np.sqrt((y[:, 0] - v0) ** 2 + (w_h * (y[:, 1] - z0)) ** 2 + y[:, 2] ** 2)
    span = t1 / 6
    return float(np.log(e[t > t1 - span].max() / e[t < span].max()) / (t1 - span)), bool(tr.ok)


def run_map(n_v, n_b, t_check):
    p = et.Params.ga_urban_maglev()
    v = np.linspace(3.0, 20.0, n_v)
    b = np.linspace(0.0, 25e3, n_b)
    V, B = np.meshgrid(v, b, indexing="ij")

    def one(v0, b0):
        h = et.hurwitz(p, v0, b0)
        return jnp.max(jnp.real(h["eigenvalues"])), h["stable"]

    t0 = time.perf_counter()
    growth, stable = jax.jit(jax.vmap(one))(jnp.asarray(V.ravel()), jnp.asarray(B.ravel()))
    growth = np.asarray(growth).reshape(V.shape)
    stable = np.asarray(stable).reshape(V.shape)
    t_map = time.perf_counter() - t0
    vb = np.linspace(3.0, 20.0, 200)
    crit = jax.vmap(lambda x: et.critical_damping(p, x))(jnp.asarray(vb))
    checks = []
    for v0 in CHECK_SPEEDS:
        bc = float(et.critical_damping(p, v0)["b_critical"])
        for factor in (0.5, 2.0):
            b0 = factor * bc
            h = et.hurwitz(p, v0, b0)
            pred = float(np.max(np.real(np.asarray(h["eigenvalues"]))))
            rate, ok = growth_rate(p, v0, b0, float(np.clip(6.0 / abs(pred), 20.0, t_check)))
            checks.append({
                "v0": v0, "b": b0, "b_over_b_critical": factor,
                "predicted_growth": float(np.max(np.real(np.asarray(h["eigenvalues"])))),
                "simulated_growth": rate, "hurwitz_stable": bool(h["stable"]),
                "simulation_stable": rate < 0, "solver_ok": ok,
            })  # fmt: skip
    c9 = et.critical_damping(p, 9.0)
    return {
        "v": v, "b": b, "growth": growth, "stable": stable, "time_s": t_map,
        "v_boundary": vb, "b_critical": np.asarray(crit["b_critical"]),
        "b_eq20_partial": np.asarray(crit["b_eq20_partial"]), "checks": checks,
        "critical_b_at_9mps": float(c9["b_critical"]),
        "eq20_partial_b_at_9mps": float(c9["b_eq20_partial"]),
    }  # fmt: skip


def plot(out, runs, m):
    plt = plotting.use_agg()
    paths = []
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for b, r in runs.items():
        t, o = r["t"], r["o"]
        x_des = np.asarray(et.commanded_motion(t, 1.0, 9.0)[0])
        label = f"b = {b:.0f} N·s/m"
        axes[0].plot(t, o["x"] - x_des, label=label)
        axes[1].plot(t, 1e3 * o["gap"], label=label)
        axes[2].plot(t, o["vx"], label=label)
        axes[3].plot(t, o["ax"], label=label)
    for ax in axes:
        ax.axvline(runs[B_VALUES[0]]["liftoff_s"], color="k", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("x − x_des [m]")
    axes[1].set_ylabel("upper clearance (z) [mm]")
    axes[2].set_ylabel("vx [m/s]")
    axes[3].set_ylabel("ax [m/s²]")
    axes[3].set_xlabel("time [s]  (dotted: lift-off)")
    axes[0].set_title("GA take-off: 1 m/s² to 9 m/s on LSM eq. 21, a = 0.5e6 N/m")
    axes[0].legend()
    paths.append(plotting.save(fig, out / "ga_takeoff.png"))
    fig, ax = plt.subplots(figsize=(9, 5.5))
    g = np.clip(m["growth"], -0.3, 0.3)
    cs = ax.contourf(m["v"], m["b"] / 1e3, g.T, 41, cmap="RdBu_r", vmin=-0.3, vmax=0.3)
    fig.colorbar(cs, ax=ax, label="max Re(eigenvalue) [1/s] (clipped ±0.3)")
    ax.contour(m["v"], m["b"] / 1e3, m["stable"].T.astype(float), [0.5], colors="k")
    ax.plot(m["v_boundary"], m["b_critical"] / 1e3, "y--", lw=2,
            label="b = −dD/dv along the equilibrium (exact)")  # fmt: skip
    ax.plot(m["v_boundary"], np.maximum(m["b_eq20_partial"], 0) / 1e3, "m:", lw=2,
            label="eq. 20 with ∂D/∂v at fixed gap")  # fmt: skip
    for c in m["checks"]:
        mk = "o" if c["simulation_stable"] else "x"
        ax.plot(c["v0"], c["b"] / 1e3, mk, color="k", ms=9, mfc="none", mew=2)
    ax.plot([], [], "ko", mfc="none", label="simulation decays")
    ax.plot([], [], "kx", label="simulation grows")
    ax.set_ylim(0, m["b"][-1] / 1e3)
    ax.set_xlabel("cruise speed v0 [m/s]")
    ax.set_ylabel("motor damping b [kN·s/m]")
    ax.set_title("surge–heave stability of the levitated cruise (black: Hurwitz boundary)")
    ax.legend(fontsize=8, loc="upper right")
    paths.append(plotting.save(fig, out / "ga_stability_map.png"))
    return paths


def run(args) -> dict:
    """The study (``--smoke``: a coarse map, short checks): its summary."""
    n_v, n_b, t_check = (12, 10, 150.0) if args.smoke else (80, 60, 400.0)
    t0 = time.perf_counter()
    runs = run_takeoff(1001 if args.smoke else 4001)
    liftoff_vs_wheel = {
        f"{1e3 * g:g}mm": float(et.liftoff_time(et.Params.ga_urban_maglev(wheel_gap=g), t1=10.0))
        for g in WHEEL_GAPS
    }
    m = run_map(n_v, n_b, t_check)
    r0, r1 = runs[0.0], runs[20000.0]
    s = {
        "liftoff_s": r0["liftoff_s"],
        "liftoff_s_b20000": r1["liftoff_s"],
        "paper_liftoff_s": PAPER_LIFTOFF_S,
        "liftoff_s_vs_wheel_gap": liftoff_vs_wheel,
        "osc_amplitude_b0": r0["osc_vx"],
        "osc_amplitude_b20000": r1["osc_vx"],
        "osc_amplitude_units": "m/s, half peak-to-peak of vx over 15-20 s",
        "osc_gap_amplitude_mm": {"b0": 1e3 * r0["osc_gap"], "b20000": 1e3 * r1["osc_gap"]},
        "osc_position_amplitude_m": {"b0": r0["osc_x"], "b20000": r1["osc_x"]},
        "critical_b_at_9mps": m["critical_b_at_9mps"],
        "eq20_partial_b_at_9mps": m["eq20_partial_b_at_9mps"],
        "levitated_gap_at_9mps_mm": 1e3 * float(et.levitated_gap(et.Params.ga_urban_maglev(), 9.0)),
        "energy_balance": {"b0": r0["energy"], "b20000": r1["energy"]},
        "stability_checks": m["checks"],
        "checks_agree": all(c["hurwitz_stable"] == c["simulation_stable"] for c in m["checks"]),
        "map_points": int(m["growth"].size),
        "map_time_s": m["time_s"],
        "takeoff_solver_steps": {"b0": r0["steps"], "b20000": r1["steps"]},
        "solver_ok": r0["ok"] and r1["ok"],
        "smoke": bool(args.smoke),
    }
    s["total_time_s"] = time.perf_counter() - t0
    paths = plot(args.out, runs, m)

    print("GA Urban Maglev take-off (1 m/s² to 9 m/s, a = 0.5e6 N/m) and surge–heave stability")
    print(f"  lift-off at {s['liftoff_s']:.2f} s (paper: about {PAPER_LIFTOFF_S} s; wheel "
          f"clearance 5 mm; 3/5/7 mm: "
          + ", ".join(f"{v:.2f}" for v in liftoff_vs_wheel.values()) + " s)")  # fmt: skip
    print("    b [N·s/m]   vx amplitude 15-20 s [m/s]   gap amplitude [mm]   energy residual")
    for b, r in runs.items():
        print(f"    {b:8.0f}    {r['osc_vx']:12.4f}                  {1e3 * r['osc_gap']:8.4f}"
              f"          {r['energy']['residual_rel']:.1e}")  # fmt: skip
    print(f"  levitated gap at 9 m/s: {s['levitated_gap_at_9mps_mm']:.2f} mm; critical motor "
          f"damping there {s['critical_b_at_9mps']:.0f} N·s/m (eq. 20 at fixed gap: "
          f"{s['eq20_partial_b_at_9mps']:.0f})")  # fmt: skip
    print(f"  stability map: {s['map_points']} (v0, b) points in one batched call, "
          f"{s['map_time_s']:.2f} s")  # fmt: skip
    print("    v0 [m/s]  b/b_crit  predicted growth [1/s]  simulated [1/s]  agree")
    for c in m["checks"]:
        print(f"    {c['v0']:6.1f}    {c['b_over_b_critical']:5.1f}     "
              f"{c['predicted_growth']:+.4f}               {c['simulated_growth']:+.4f}        "
              f"{c['hurwitz_stable'] == c['simulation_stable']}")  # fmt: skip
    print(f"  wrote {', '.join(str(p) for p in paths)} and {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """The report's rows for GA §4 (take-off and surge–heave stability) from the summary."""
    e = s["energy_balance"]["b0"]
    by_gap = s.get("liftoff_s_vs_wheel_gap", {})
    return [
        near(
            "lift-off time",
            f"about {s['paper_liftoff_s']:g} s",
            s["paper_liftoff_s"],
            0.1,
            s["liftoff_s"],
            "s",
            note="wheel clearance 5 mm assumed (not in the paper); "
            + ", ".join(f"{k}: {v:.2f} s" for k, v in by_gap.items()),
        ),
        holds(
            "motor damping suppresses the longitudinal oscillation",
            "suppressed",
            f"vx amplitude {s['osc_amplitude_b0']:.3g} → {s['osc_amplitude_b20000']:.3g} m/s",
            s["osc_amplitude_b20000"] < 0.2 * s["osc_amplitude_b0"],
            "< 20 % of b = 0",
        ),
        holds(
            "without damping the oscillation spreads to the vertical",
            "spreads",
            "gap amplitude {b0:.3g} mm (b = 0) vs {b20000:.3g} mm".format(
                **s["osc_gap_amplitude_mm"]
            ),
            s["osc_gap_amplitude_mm"]["b0"] > 3 * s["osc_gap_amplitude_mm"]["b20000"],
            "> 3× the damped",
        ),
        check(
            "Hurwitz stability map confirmed by simulation",
            f"{len(s['stability_checks'])} checks",
            s["checks_agree"],
            "all agree",
        ),
        ours_only("critical motor damping at 9 m/s", s["critical_b_at_9mps"], "N·s/m"),
        ours_only("energy: thrust work (b = 0)", e["work_thrust"], "J"),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
