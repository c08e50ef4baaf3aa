r"""GA Urban Maglev take-off and surge–heave stability (GA §5.2–5.4, Fig. 6; docs/PAPERS.md §1c).

1. Take-off from rest on the landing wheels, LSM thrust eq. 21 (a = 0.5e6 N/m) commanding 1 m/s²
   to 9 m/s, without (b = 0) and with strong motor damping (b = 20 000 N·s/m): x, z, vx, ax
   against time (Fig. 6), the lift-off time (a ``simulate`` event), the oscillation amplitude after
   lift-off, and the work–energy balance. The LSM attraction grows with the gap (GA §2: 20 % of the
   weight at rest, 40 % at 25 mm; ``halbach.LSMLift``), and its 20 % at rest fixes the clearance
   on the wheels, 2.94 mm (the paper gives none). Lift-off sensitivity: the lift-off time for
   wheel clearances of 2, 2.94, 4 and 5 mm, and for the constant LSM law (40 % at every gap), with
   the quasi-static lift-off speed (Halbach lift + LSM attraction at the wheel clearance = weight,
   solved by ``scipy.optimize.brentq``) beside it. This is the surge–heave lift-off; the six-dof
   study reports its own.
2. GA Fig. 5, drag against speed (§5.4): the quasi-static drag, at the wheel clearance up to the
   lift-off speed and at the levitated gap (``halbach.levitated_gap``) beyond, to 45 m/s, with the
   Halbach lift/drag ratio along the same path and the drag of the b = 20 000 take-off overlaid;
   the paper: the drag builds up on the wheels, then declines with speed once the vehicle is in
   equilibrium with the velocity-determined gap.
3. The (v0, b) stability map of the levitated cruise (constant thrust plus motor damping, as the
   paper's Hurwitz analysis): the largest real part of the linearised system's eigenvalues on a
   grid, one batched (``vmap``) call, with the closed-form boundary — eq. 20 with the drag's
   derivative along the levitated equilibrium — and eq. 20's partial-derivative form, confirmed by
   nonlinear simulations at points on both sides of the boundary.

Writes ``ga_takeoff.png``, ``ga_drag_speed.png``, ``ga_stability_map.png`` and ``summary.json`` to
``--out`` (default ``results/ga_takeoff_stability/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq

from maglev_jax import drives, plotting, study
from maglev_jax.magnets import halbach
from maglev_jax.models import eds_takeoff as et
from maglev_jax.simulate import simulate
from maglev_jax.study import check, holds, near, ours_only

STUDY = study.Study("ga_takeoff_stability", paper="ga", kind="reproduction", order=2)

B_VALUES = (0.0, 20000.0)
T_END = 20.0
OSC_WINDOW = (15.0, 20.0)  # s: the amplitude after lift-off is measured here (cruise at 9 m/s)
WHEEL_GAPS = (2e-3, None, 4e-3, 5e-3)  # m; None: the preset, the LSM's rest gap (2.94 mm)
V_MAX_DRAG = 45.0  # m/s: the end of the drag-speed curve
LD_SPEEDS = (20.0, 45.0)  # m/s: lift/drag reported at these speeds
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


def liftoff_speed_quasi_static(p):
    """Speed [m/s] at which Halbach lift plus LSM attraction at the wheel clearance carry the
    weight (GA eqs. 9–10, §2): the quasi-static lift-off, by ``brentq`` (independent of the
    simulation and of ``halbach.levitated_gap``)."""
    g, weight = float(p.wheel_gap), float(p.mass * p.gravity)
    f_lsm = float(halbach.lsm_attraction(p.lsm, g))
    return brentq(lambda v: float(halbach.lift(p.magnets, g, v)) + f_lsm - weight, 0.05, 40.0,
                  xtol=1e-12)  # fmt: skip


def liftoff_sensitivity():
    """Lift-off time [s] against the wheel clearance (gap law) and against the LSM law (at the
    preset clearance; and the constant law at 5 mm, the earlier model), with the quasi-static
    lift-off speed of each [m/s]."""
    by_gap, v_by_gap = {}, {}
    for g in WHEEL_GAPS:
        kw = {} if g is None else {"wheel_gap": g}
        p = et.Params.ga_urban_maglev(**kw)
        key = f"{1e3 * float(p.wheel_gap):.3g}mm"
        by_gap[key] = float(et.liftoff_time(p, t1=10.0))
        v_by_gap[key] = liftoff_speed_quasi_static(p)
    rest = float(et.Params.ga_urban_maglev().wheel_gap)
    laws = {
        "gap": et.Params.ga_urban_maglev(),
        "constant": et.Params.ga_urban_maglev(lsm=halbach.LSMLift.ga_urban_maglev("constant"),
                                              wheel_gap=rest),
        "constant_wheel_gap_5mm": et.Params.ga_urban_maglev(
            lsm=halbach.LSMLift.ga_urban_maglev("constant"), wheel_gap=5e-3),
    }  # fmt: skip
    by_law = {k: float(et.liftoff_time(p, t1=10.0)) for k, p in laws.items()}
    v_by_law = {k: liftoff_speed_quasi_static(p) for k, p in laws.items()}
    return by_gap, v_by_gap, by_law, v_by_law


def drag_speed(p, n):
    """GA Fig. 5 quasi-static: drag [N] and Halbach lift [N] against speed [m/s] at the wheel
    clearance from rest to the quasi-static lift-off speed, then at the levitated gap
    (``halbach.levitated_gap`` through ``et.levitated_gap``) to ``V_MAX_DRAG``; and the Inductrack
    form of lift/drag, (v/v_t)·(B01 e^{ky'} + B02 e^{−ky'})/(B01 e^{ky'} − B02 e^{−ky'})
    (halbach module docstring), as an own check."""
    v_lo = liftoff_speed_quasi_static(p)
    m = p.magnets
    v_w = np.linspace(0.0, v_lo, n)
    # dense near lift-off, where the levitated gap opens steeply with speed (about 20 mm per m/s)
    v_l = v_lo + (V_MAX_DRAG - v_lo) * np.linspace(0.0, 1.0, 4 * n)[1:] ** 2
    gap_l = np.asarray(jax.jit(jax.vmap(lambda v: et.levitated_gap(p, v)))(jnp.asarray(v_l)))
    gap_w = np.full_like(v_w, float(p.wheel_gap))
    v, gap = np.concatenate([v_w, v_l]), np.concatenate([gap_w, gap_l])
    drag = np.asarray(halbach.drag(m, gap, v))
    lift = np.asarray(halbach.lift(m, gap, v))
    k, yp = float(m.k), float(m.centred_gap) - gap
    a, b = float(m.B01) * np.exp(k * yp), float(m.B02) * np.exp(-k * yp)
    ld_inductrack = v / float(m.v_t) * (a + b) / (a - b)
    i_peak = int(np.argmax(drag))
    lev = v > v_lo
    # held at the wheel clearance (a vehicle that could not lift): the fixed-gap drag, whose
    # peak is at v_t exactly (halbach module docstring)
    v_fixed = np.linspace(0.0, V_MAX_DRAG, 8 * n)
    drag_fixed = np.asarray(halbach.drag(m, float(p.wheel_gap), v_fixed))
    with np.errstate(divide="ignore", invalid="ignore"):
        ld = np.where(v > 0, lift / drag, 0.0)
    ld_err = float(np.max(np.abs(ld[v > 0] / ld_inductrack[v > 0] - 1.0)))
    return {
        "v": v, "gap": gap, "drag": drag, "lift": lift, "lift_to_drag": ld, "levitated": lev,
        "v_liftoff": v_lo, "v_peak": float(v[i_peak]), "drag_peak": float(drag[i_peak]),
        "rises_on_wheels": study.monotonic(list(drag[v <= v_lo])),
        "declines_levitated": study.monotonic(list(drag[i_peak:]), increasing=False),
        "lift_to_drag_at": {f"{s:g}": float(np.interp(s, v, ld)) for s in LD_SPEEDS},
        "inductrack_rel_error": ld_err, "v_t": float(m.v_t),
        "v_fixed": v_fixed, "drag_fixed": drag_fixed,
        "v_peak_fixed_gap": float(v_fixed[int(np.argmax(drag_fixed))]),
    }  # fmt: skip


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


def plot_drag(out, runs, d):
    """GA Fig. 5: drag and Halbach lift/drag against speed (quasi-static; simulation overlaid)."""
    plt = plotting.use_agg()
    fig, axes = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    v, lev = d["v"], d["levitated"]
    axes[0].plot(v[~lev], d["drag"][~lev] / 1e3, "C0-", lw=2, label="quasi-static, on the wheels")
    i0 = int(np.argmax(lev)) - 1  # the lift-off point starts the levitated branch
    axes[0].plot(v[i0:], d["drag"][i0:] / 1e3, "C1-", lw=2, label="quasi-static, levitated gap")
    axes[0].plot(d["v_fixed"], d["drag_fixed"] / 1e3, "C0--", lw=1,
                 label="held at the wheel clearance (peaks at v_t)")  # fmt: skip
    r = runs[B_VALUES[-1]]
    axes[0].plot(r["o"]["vx"], r["o"]["drag"] / 1e3, "k-", lw=0.7, alpha=0.7,
                 label=f"take-off simulation, b = {B_VALUES[-1]:.0f} N·s/m")  # fmt: skip
    axes[1].plot(v[v > 0], d["lift_to_drag"][v > 0], "C2-", lw=2, label="Halbach lift / drag")
    axes[1].plot(v, v / d["v_t"], "k:", lw=1, label="v / v_t (single-array Inductrack)")
    for ax in axes:
        ax.axvline(d["v_t"], color="C3", ls="--", lw=1, label=f"v_t = {d['v_t']:.2f} m/s")
        ax.axvline(d["v_peak"], color="C4", ls=":", lw=1.5,
                   label=f"drag peak {d['v_peak']:.2f} m/s (lift-off)")  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("drag [kN]")
    axes[1].set_ylabel("lift / drag [-]")
    axes[1].set_xlabel("speed [m/s]")
    axes[0].set_title("GA Fig. 5: drag builds up on the wheels, declines once levitated")
    return plotting.save(fig, out / "ga_drag_speed.png")


def plot(out, runs, m, d):
    plt = plotting.use_agg()
    paths = [plot_drag(out, runs, d)]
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
    liftoff_vs_wheel, v_lo_vs_wheel, liftoff_vs_law, v_lo_vs_law = liftoff_sensitivity()
    p0 = et.Params.ga_urban_maglev()
    d = drag_speed(p0, 60 if args.smoke else 300)
    m = run_map(n_v, n_b, t_check)
    r0, r1 = runs[0.0], runs[20000.0]
    o1 = r1["o"]
    s = {
        "liftoff_s": r0["liftoff_s"],
        "liftoff_s_b20000": r1["liftoff_s"],
        "paper_liftoff_s": PAPER_LIFTOFF_S,
        "wheel_gap_mm": 1e3 * float(p0.wheel_gap),
        "liftoff_speed_quasi_static_m_s": d["v_liftoff"],
        "liftoff_vx_simulated_m_s": float(np.interp(r0["liftoff_s"], r0["t"], r0["o"]["vx"])),
        "liftoff_s_vs_wheel_gap": liftoff_vs_wheel,
        "liftoff_speed_quasi_static_vs_wheel_gap": v_lo_vs_wheel,
        "liftoff_s_vs_lsm_law": liftoff_vs_law,
        "liftoff_speed_quasi_static_vs_lsm_law": v_lo_vs_law,
        "drag_peak_speed_m_s": d["v_peak"],
        "drag_peak_N": d["drag_peak"],
        "drag_peak_speed_fixed_gap_m_s": d["v_peak_fixed_gap"],
        "v_t_m_s": d["v_t"],
        "drag_rises_on_wheels": d["rises_on_wheels"],
        "drag_declines_levitated": d["declines_levitated"],
        "lift_to_drag": d["lift_to_drag_at"],
        "lift_to_drag_inductrack_rel_error": d["inductrack_rel_error"],
        "drag_peak_speed_simulated_b20000_m_s": float(o1["vx"][np.argmax(o1["drag"])]),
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
    paths = plot(args.out, runs, m, d)

    print("GA Urban Maglev take-off (1 m/s² to 9 m/s, a = 0.5e6 N/m) and surge–heave stability")
    print(f"  lift-off at {s['liftoff_s']:.2f} s, {s['liftoff_vx_simulated_m_s']:.2f} m/s (paper: "
          f"about {PAPER_LIFTOFF_S} s; quasi-static lift-off speed "
          f"{s['liftoff_speed_quasi_static_m_s']:.2f} m/s; wheel clearance "
          f"{s['wheel_gap_mm']:.2f} mm, the LSM's rest gap)")  # fmt: skip
    for what, by in (("wheel clearance", liftoff_vs_wheel), ("LSM law", liftoff_vs_law)):
        print(f"    {what}: " + ", ".join(f"{k} {v:.2f} s" for k, v in by.items()))
    print(f"  drag peaks at {s['drag_peak_speed_m_s']:.2f} m/s ({1e-3 * s['drag_peak_N']:.1f} kN; "
          f"v_t = {s['v_t_m_s']:.2f} m/s), declines to {V_MAX_DRAG:g} m/s once levitated: "
          f"{s['drag_declines_levitated']}; lift/drag "
          + ", ".join(f"{v:.1f} at {k} m/s" for k, v in s["lift_to_drag"].items()))  # fmt: skip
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
    by_law = s.get("liftoff_s_vs_lsm_law", {})
    v_qs, v_sim = s["liftoff_speed_quasi_static_m_s"], s["liftoff_vx_simulated_m_s"]
    ld = s["lift_to_drag"]
    return [
        near(
            "lift-off time",
            f"about {s['paper_liftoff_s']:g} s",
            s["paper_liftoff_s"],
            0.1,
            s["liftoff_s"],
            "s",
            note=f"surge–heave model (the six-dof study reports its own); wheel clearance "
            f"{s['wheel_gap_mm']:.2f} mm, the LSM's rest gap (GA §2: 20 % at rest); by wheel "
            "clearance: "
            + ", ".join(f"{k}: {v:.2f} s" for k, v in by_gap.items())
            + "; by LSM law (gap: 20→40 %, constant: 40 %): "
            + ", ".join(f"{k}: {v:.2f} s" for k, v in by_law.items()),
        ),
        check(
            "lift-off at the quasi-static lift-off speed",
            f"vx {v_sim:.3f} m/s at the event, quasi-static {v_qs:.3f} m/s",
            abs(v_sim / v_qs - 1.0) <= 0.03,
            "±3 % (the contact still carries 1.9 % of the weight at the event)",
        ),
        holds(
            "drag builds up on the wheels and peaks at lift-off",
            "Fig. 5: builds up on the wheels, declines at the velocity-determined gap",
            f"peak {1e-3 * s['drag_peak_N']:.1f} kN at {s['drag_peak_speed_m_s']:.2f} m/s; "
            f"quasi-static lift-off {v_qs:.2f} m/s",
            s["drag_rises_on_wheels"] and abs(s["drag_peak_speed_m_s"] / v_qs - 1.0) <= 0.02,
            "rises on the wheels; peak within ±2 % of the lift-off speed",
            note=f"at a fixed gap the drag peaks at v_t = {s['v_t_m_s']:.2f} m/s (Inductrack); "
            f"the levitated gap opens with speed fast enough that the drag already falls at "
            f"lift-off, {s['drag_peak_speed_m_s'] / s['v_t_m_s']:.2f} v_t",
        ),
        check(
            "drag at a fixed gap peaks at v_t",
            f"{s['drag_peak_speed_fixed_gap_m_s']:.3f} m/s at the wheel clearance, "
            f"v_t = {s['v_t_m_s']:.3f} m/s",
            abs(s["drag_peak_speed_fixed_gap_m_s"] / s["v_t_m_s"] - 1.0) <= 0.01,
            "within 1 % (the speed grid's resolution)",
        ),
        holds(
            "drag declines with speed once levitated",
            "declining drag force with increasing velocity",
            f"monotone from the peak to {V_MAX_DRAG:g} m/s: "
            f"{'yes' if s['drag_declines_levitated'] else 'no'}",
            s["drag_declines_levitated"],
            "strictly decreasing on the quasi-static levitated path",
        ),
        ours_only("Halbach lift/drag at 20 m/s", ld["20"], "", note="at the levitated gap"),
        ours_only("Halbach lift/drag at 45 m/s", ld["45"], "", note="at the levitated gap"),
        check(
            "lift/drag is the Inductrack v/v_t × geometric factor",
            f"largest relative deviation {s['lift_to_drag_inductrack_rel_error']:.1e}",
            s["lift_to_drag_inductrack_rel_error"] < 1e-9,
            "< 1e-9 along the path",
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
