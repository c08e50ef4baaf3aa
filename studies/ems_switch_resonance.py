r"""EMS vehicle standing on the elastic segmented switch under the shaker (EMS switch paper case 1,
Figs. 13–16, Tables 5 and 8; docs/PAPERS.md §5).

The vehicle levitates at rest with bogies 1–6 over the long span; a force F_a sin(ωt),
F_a = 1e4 N, acts vertically and laterally at the centre of each of the three segments.

1. **Girders** (``guideway.switch_girders``): the segment beams' frequencies and participation
   factors against Table 5 — *calibrated*: the beams' properties were fitted to them.
2. **Controller** (``fit_controller``, full mode): the gap controller's unknowns (the volt and
   time scales G, τ and the unreadable gains K_z, K_g of Table 4) fitted so that the linearised
   coupled model's steady resonance gives the paper's ±2.2 mm at mid long span and ±1.2 mm
   vertical gap swing in its 1st vertical mode — *calibrated*. The model's default
   (``models.ems_switch.CASE1_CONTROLLER``) holds the result; the study refits from the old
   assumption and reports how far the stored values lie from it.
3. **Predictions** (*reproduced*) from the same linearisation about the standing equilibrium
   (Newton), steady-state amplitudes per mode band (what a slow sweep settles to; the paper
   gives neither its sweep rate nor whether its amplitudes are steady): the static deflections
   (paper −1.7 mm long span), the long span's lateral and 2nd-mode swings (±3.5, ±3.7, ±1.1 mm),
   the gap swing in the 2nd vertical mode (±0.7 mm) and over the short spans (bogies 7–8,
   ±0.1 mm), the largest lateral gap swing (±4 mm) and the short spans' swings (Table 8).
4. **Time domain** (nonlinear): a slow sweep through the long span's 1st modes (default 8–16 Hz
   at 0.25 Hz/s; 2 %-damped modes reach their steady resonance only if the sweep takes several
   1/(ζω) ≈ 0.6 s to cross the half-power band 2ζf) from the settled vehicle, with the contact
   event; its amplitudes beside the steady ones (own check), levitation held (reproduced).
5. **One controller per magnet** (``loops="magnet"``): the same gains on each magnet point's
   own loop; the steady swings beside the per-bogie controller's (reported).

Writes ``ems_resonance.png`` (sweep histories), ``ems_resonance_frf.png`` (steady amplitudes per
mode band with the paper's values), ``ems_switch_modes.png`` (the beam mode shapes) and
``summary.json`` to ``--out`` (default ``results/ems_switch_resonance/``).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import drives, plotting, study
from maglev_jax.guideway import girders
from maglev_jax.guideway import switch_girders as sg
from maglev_jax.models import ems_switch as es
from maglev_jax.simulate import simulate

FRONT = 25.5  # m: bogies 1-6 over the long span (8.4-25.9 m)
AMPLITUDE = 1e4  # N
SETTLE_S = 3.0  # s of standing before the sweep
DWELL_S = 10.0  # s of the full-force dwell at the long span's 1st vertical peak
BAND_POINTS = 241
#: Table 8 and the text (docs/PAPERS.md §5): static deflection at the segment centres [mm]
#: (downward negative) and the resonance swings ± [mm] per mode, at the segment's centre in the
#: mode's direction; vertical gap swings ± [mm].
PAPER = {
    "static_mm": {"short1": -0.1, "short2": 0.1, "long": -1.7},
    "swing_mm": {
        "seg0_vertical_1": 0.5,
        "seg1_vertical_1": 0.3,
        "seg2_vertical_1": 2.2,
        "seg2_vertical_2": 1.1,
        "seg0_lateral_1": 1.3,
        "seg1_lateral_1": 1.1,
        "seg2_lateral_1": 3.5,
        "seg2_lateral_2": 3.7,
    },
    "gap_swing_mm": {"seg2_vertical_1": 1.2, "seg2_vertical_2": 0.7},
    "gap_swing_short_span_bogies_mm": 0.1,
    "lateral_gap_swing_mm": 4.0,
}
#: The calibration targets of ``fit_controller`` [mm].
TARGETS = {"girder_swing_mm": 2.2, "gap_swing_mm": 1.2}
#: Table 4's gains and the earlier assumed scales: the fit's start and pull.
PRESET = {"volts_per_metre": 1000.0, "time_unit": 0.14, "K_z": 7.0, "K_g": 7.0}
FIT_KEYS = tuple(PRESET)

STUDY = study.Study("ems_switch_resonance", paper="ems_switch", kind="reproduction", order=1)


def _smax(x, t):
    return t * jax.nn.logsumexp(x / t)


def mode_bands(p: es.Params) -> dict:
    """Per girder mode a frequency grid [Hz] around its bare frequency (0.8–1.15 ×): the
    levitated vehicle lowers the coupled frequencies by up to 15 %."""
    fn = np.asarray(girders.natural_frequencies_hz(p.girders))
    return {
        n: np.linspace(0.8 * f, 1.15 * f, BAND_POINTS)
        for n, f in zip(p.girders.names, fn, strict=True)
    }


def _centre_index(name: str) -> int:
    return int(name[3])  # "seg{k}_..." -> the segment's centre output


def steady_response(p: es.Params, bands: dict, drive=None) -> dict:
    """Steady-state amplitudes [m] under the 1e4 N shaker per mode band, from the linearised
    coupled model about the standing equilibrium: per mode the peak frequency of the girder's
    deflection at its segment centre (its direction), that deflection, and at that frequency the
    vertical gap of each bogie (8,), the lateral offset of each magnet point (8, 2) and the loop
    currents; the static deflections at the segment centres; the largest real part of the
    linearisation's eigenvalues [1/s]. jit-able and differentiable in ``p``."""
    drive = drives.Standing(FRONT) if drive is None else drive
    y = es.equilibrium(p, drive)
    lin = es.linearize(p, drive, y)
    out = es.outputs(0.0, y, (p, drive, None))
    res = {}
    for name, f in bands.items():
        r = es.shaker_response(lin, jnp.asarray(f), AMPLITUDE)
        key = "deflection_vertical" if "vertical" in name else "deflection_lateral"
        g = r[key][:, _centre_index(name)]
        k = jnp.argmax(g)
        res[name] = {
            "hz": jnp.asarray(f)[k],
            "girder": g[k],
            "girder_smooth": _smax(g, 1e-5),
            "weights": jax.nn.softmax(g / 1e-5),
            "vertical_gap": r["vertical_gap"][k],
            "vertical_gap_all": r["vertical_gap"],
            "lateral_offsets": r["lateral_offsets"][k],
            "current": r["current"][k],
            "girder_curve": g,
        }
    return {
        "modes": res,
        "static_vertical": out["deflection_vertical"],
        "static_lateral": out["deflection_lateral"],
        "max_real_eig": jnp.max(jnp.linalg.eigvals(lin["A"]).real),
    }


def calibration_metrics(p: es.Params, bands: dict) -> jax.Array:
    """The two fitted quantities [mm]: the long span's 1st vertical steady swing at mid span and
    the largest vertical gap swing of bogies 1–6 at that resonance (smooth maxima, so that the
    fit's Jacobian is continuous)."""
    r = steady_response(p, {"seg2_vertical_1": bands["seg2_vertical_1"]})["modes"]
    m = r["seg2_vertical_1"]
    gap = m["weights"] @ m["vertical_gap_all"][:, :6]
    return 1e3 * jnp.stack([m["girder_smooth"], _smax(gap, 1e-5)])


_TABLE5_ORDER = (
    ("short1", "vertical", 0),
    ("short2", "vertical", 0),
    ("long", "vertical", 0),
    ("long", "vertical", 1),
    ("short1", "lateral", 0),
    ("short2", "lateral", 0),
    ("long", "lateral", 0),
    ("long", "lateral", 1),
)


def table6_reading(g: girders.ModalGirders, damping_ratio=0.02) -> girders.ModalGirders:
    """The same shapes and frequencies with Table 5's modal masses taken as the modal masses of
    the unit-amplitude shapes, k̂ = m̂ω² (what Table 6 lists). Table 5's masses are effective
    masses (guideway.switch_girders): for the long span's 2nd modes 4.6–5.2 × lighter than the
    generalized masses of a consistent beam, for the 1st modes 1.6–1.8 × heavier."""
    m = jnp.asarray([sg.TABLE5[(seg, d)][k][1] for seg, d, k in _TABLE5_ORDER])
    w2 = g.modal_stiffness / g.modal_mass
    return g.replace(
        modal_mass=m, modal_stiffness=m * w2, modal_damping=2 * damping_ratio * m * jnp.sqrt(w2)
    )


def bare_steady_mm(g: girders.ModalGirders) -> dict:
    """Each mode's steady resonance amplitude at its segment centre [mm] under the shaker there
    without the vehicle: F_a ψ_c² / (2ζ k̂), ψ_c the shape at the centre."""
    centres = g.segment_starts() + g.segment_lengths / 2
    zeta = np.asarray(girders.damping_ratios(g))
    out = {}
    for j, n in enumerate(g.names):
        d = "vertical" if "vertical" in n else "lateral"
        psi = float(girders.mode_shapes(g, centres[_centre_index(n)][None], d)[0, j])
        out[n] = 1e3 * AMPLITUDE * psi**2 / (2 * zeta[j] * float(g.modal_stiffness[j]))
    return out


def _with_controller(p: es.Params, values: dict) -> es.Params:
    return p.replace(controller=p.controller.replace(**values))


def fit_controller(p: es.Params, bands: dict, start=PRESET, pull=0.3, max_nfev=200) -> dict:
    """Least squares (scipy, Jacobian by forward-mode autodiff) on log(G, τ, K_z, K_g): the two
    :func:`calibration_metrics` against :data:`TARGETS` (relative, per cent), plus ``pull`` ×
    the log distance from ``start`` (the four unknowns outnumber the two targets), within
    e^±2.5 of the start. Returns the fitted values, the metrics there, the evaluation count."""
    from scipy.optimize import least_squares

    theta0 = np.log([start[k] for k in FIT_KEYS])
    target = np.array([TARGETS["girder_swing_mm"], TARGETS["gap_swing_mm"]])

    def metrics(theta):
        e = jnp.exp(theta)
        return calibration_metrics(_with_controller(p, dict(zip(FIT_KEYS, e, strict=True))), bands)

    f, jac = jax.jit(metrics), jax.jit(jax.jacfwd(metrics))
    count = {"n": 0}

    def resid(theta):
        count["n"] += 1
        return np.r_[(np.asarray(f(theta)) / target - 1) / 0.01, pull * (theta - theta0)]

    def jacobian(theta):
        return np.vstack(
            [np.asarray(jac(theta)) / target[:, None] / 0.01, pull * np.eye(theta0.size)]
        )

    sol = least_squares(
        resid,
        theta0,
        jac=jacobian,
        bounds=(theta0 - 2.5, theta0 + 2.5),
        max_nfev=max_nfev,
        xtol=1e-10,
        ftol=1e-10,
    )
    values = dict(zip(FIT_KEYS, np.exp(sol.x).tolist(), strict=True))
    return {
        "values": values,
        "metrics_mm": np.asarray(f(sol.x)).tolist(),
        "n_evals": count["n"],
        "status": int(sol.status),
    }


def _shaken(p, y0, shaker, t1, n_save, max_steps=2_000_000):
    """The standing vehicle from ``y0`` under ``shaker`` for ``t1`` [s], with the contact event."""
    return simulate(
        es.vector_field,
        y0,
        t1,
        args=(p, drives.Standing(FRONT), shaker),
        n_save=n_save,
        outputs=es.outputs,
        rtol=1e-6,
        atol=1e-9,
        max_steps=max_steps,
        throw=False,
        event=es.contact_margin,
    )


def _sweep(p, y0, f0, f1, rate):
    t1 = (f1 - f0) / rate
    shaker = es.Shaker(amplitude=AMPLITUDE, f0_hz=f0, rate_hz_s=rate)
    return _shaken(p, y0, shaker, t1, int(min(40001, max(2001, 400 * t1))))


def add_arguments(ap):
    """The sweep (``--smoke``: a fast 9-14 Hz sweep at 2 Hz/s and no refit, for tests)."""
    ap.add_argument("--f0", type=float, default=8.0, help="sweep start [Hz] (default 8)")
    ap.add_argument("--f1", type=float, default=16.0, help="sweep end [Hz] (default 16)")
    ap.add_argument(
        "--rate",
        type=float,
        default=0.25,
        help="sweep rate [Hz/s] (default 0.25: slow enough for the 2 %%-damped "
        "modes to build up to near their steady resonance)",
    )


def _mm(x):
    return 1e3 * np.asarray(x)


def _steady_summary(r: dict) -> dict:
    out = {}
    for name, m in r["modes"].items():
        lat = _mm(m["lateral_offsets"])
        out[name] = {
            "hz": float(m["hz"]),
            "girder_swing_mm": float(_mm(m["girder"])),
            "gap_swing_mm_per_bogie": _mm(m["vertical_gap"]).tolist(),
            "lateral_gap_swing_mm_per_bogie": lat.max(axis=1).tolist(),
            "current_swing_a": np.asarray(m["current"]).tolist(),
        }
    return out


def run(args) -> dict:
    if not 0 < args.f0 < args.f1 or not args.rate > 0:
        raise SystemExit("ems_switch_resonance: need 0 < --f0 < --f1 and --rate > 0")
    f0, f1, rate = (9.0, 14.0, 2.0) if args.smoke else (args.f0, args.f1, args.rate)
    t_start = time.perf_counter()
    p = es.Params.korea_urban()
    bands = mode_bands(p)
    names = p.girders.names
    table5 = sg.table5_comparison()

    # 2. the controller's calibration (full mode refits from the preset)
    t0 = time.perf_counter()
    stored = {k: float(getattr(p.controller, k)) for k in FIT_KEYS}
    metrics_stored = np.asarray(jax.jit(calibration_metrics)(p, bands)).tolist()
    fit = None if args.smoke else fit_controller(p, bands)
    if fit is not None:
        fit["time_s"] = time.perf_counter() - t0
        fit["max_rel_diff_stored"] = max(abs(fit["values"][k] / stored[k] - 1) for k in FIT_KEYS)

    # 3. steady amplitudes, per bogie and per magnet loop
    t0 = time.perf_counter()
    r = jax.jit(steady_response)(p, bands)
    t_frf = time.perf_counter() - t0
    steady = _steady_summary(r)
    pm = p.replace(loops="magnet")
    r_mag = jax.jit(steady_response)(pm, bands)
    steady_mag = _steady_summary(r_mag)
    # the paper's Table 6 reading: Table 5's (effective) modal masses on unit-amplitude shapes
    pt = p.replace(girders=table6_reading(p.girders))
    r_t6 = jax.jit(steady_response)(pt, bands)
    steady_t6 = _steady_summary(r_t6)
    bare = bare_steady_mm(p.girders)
    static = {seg: -float(_mm(r["static_vertical"][k])) for k, seg in enumerate(sg.SEGMENTS)}

    # 4. the nonlinear sweep from the settled vehicle
    still = drives.Standing(FRONT)
    settle = simulate(
        es.vector_field,
        es.initial_state(p, still),
        SETTLE_S,
        args=(p, still, None),
        n_save=2,
        outputs=es.outputs,
        rtol=1e-6,
        atol=1e-9,
        throw=False,
    )
    y0 = jax.tree.map(lambda a: a[-1], settle.ys)
    ref = {k: np.asarray(v[-1]) for k, v in settle.outputs.items()}
    t0 = time.perf_counter()
    tr = _sweep(p, y0, f0, f1, rate)
    jax.block_until_ready(tr.ys)
    t_sim = time.perf_counter() - t0
    o = {k: np.asarray(v) for k, v in tr.outputs.items()}
    t = np.asarray(tr.ts)
    freq = f0 + rate * t
    dq = o["q"] - np.asarray(y0["q"])[None, :]
    vg = _mm(o["vertical_gap"] - ref["vertical_gap"][None])
    dl = _mm(o["lateral_offsets"] - ref["lateral_offsets"][None])
    lat_sweep = np.abs(dl).max(axis=(0, 2))
    dv = _mm(o["deflection_vertical"] - ref["deflection_vertical"][None])
    dlat = _mm(o["deflection_lateral"] - ref["deflection_lateral"][None])
    swept = {n: bool(bands[n][0] <= f1 and bands[n][-1] >= f0) for n in names}
    sweep = {
        "sweep_hz": [f0, f1],
        "sweep_rate_hz_s": rate,
        "girder_swing_mm": {
            "seg2_vertical_1": float(np.abs(dv[:, 2]).max()),
            "seg2_lateral_1": float(np.abs(dlat[:, 2]).max()),
        },
        "gap_swing_mm_per_bogie": np.abs(vg).max(axis=0).tolist(),
        "lateral_gap_swing_mm_per_bogie": lat_sweep.tolist(),
        "vertical_gap_mm": {
            "min": float(_mm(o["vertical_gap"]).min()),
            "max": float(_mm(o["vertical_gap"]).max()),
        },
        "levitation_holds": bool(
            np.isnan(float(tr.event_time)) and bool(tr.ok) and bool(settle.ok)
        ),
        "contact_event_s": float(tr.event_time),
        "solver_steps": int(tr.stats["num_steps"]),
        "sim_time_s": t_sim,
        "swept_modes": [n for n in names if swept[n]],
    }

    # a dwell at the long span's coupled 1st vertical peak at the full force (full mode)
    dwell = None
    if not args.smoke:
        y_eq = es.equilibrium(p, still)
        f_peak = steady["seg2_vertical_1"]["hz"]
        shaker = es.Shaker(amplitude=AMPLITUDE, f0_hz=f_peak, rate_hz_s=0.0)
        trd = _shaken(p, y_eq, shaker, DWELL_S, 2001, max_steps=1_000_000)
        w = _mm(trd.outputs["deflection_vertical"][:, 2])
        ok = np.isfinite(w)
        dwell = {
            "hz": f_peak,
            "duration_s": DWELL_S,
            "contact_s": float(trd.event_time),
            "max_swing_mm": float(np.max(np.abs(w[ok] - w[0]))),
        }
    v1, v2 = steady["seg2_vertical_1"], steady["seg2_vertical_2"]
    s = {
        "mode_participation": table5,
        "paper": PAPER,
        "controller": {
            "stored": stored,
            "preset": PRESET,
            "metrics_stored_mm": metrics_stored,
            "targets_mm": TARGETS,
            "fit": fit,
        },
        "nominal_current_a": float(p.nominal_current),
        "static_mid_mm": static,
        "static_long_span_mid_mm": static["long"],
        "steady": steady,
        "steady_per_magnet": steady_mag,
        "steady_table6_reading": steady_t6,
        "static_long_span_table6_reading_mm": -float(_mm(r_t6["static_vertical"][2])),
        "bare_girder_steady_mm": bare,
        "max_real_eig": float(r["max_real_eig"]),
        "girder_swing_mm": v1["girder_swing_mm"],
        "gap_swing_mm": max(v1["gap_swing_mm_per_bogie"][:6]),
        "shaker_2nd_mode_mm": {
            "vertical": v2["girder_swing_mm"],
            "lateral": steady["seg2_lateral_2"]["girder_swing_mm"],
        },
        "sweep": sweep,
        "dwell": dwell,
        "levitation_holds": sweep["levitation_holds"],
        "frf_time_s": t_frf,
        "smoke": bool(args.smoke),
    }
    s["total_time_s"] = time.perf_counter() - t_start
    _plots(args.out, p, s, bands, r, freq, dq, vg, dl, names)
    _print(s)
    return s


def _plots(out, p, s, bands, r, freq, dq, vg, dl, names):
    plt = plotting.use_agg()
    # sweep histories
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    fn = np.asarray(girders.natural_frequencies_hz(p.girders))
    for j, n in enumerate(names):
        if n in s["sweep"]["swept_modes"]:
            axes[0].plot(freq, 1e3 * dq[:, j], lw=0.6, label=f"{n} ({fn[j]:.1f} Hz bare)")
    axes[0].set_ylabel("modal coordinate − settled [mm]")
    axes[0].legend(fontsize=7, ncol=2)
    lat = dl[:, np.arange(dl.shape[1]), np.abs(dl).max(axis=0).argmax(axis=1)]
    for b in range(vg.shape[1]):
        axes[1].plot(freq, vg[:, b], lw=0.6, label=f"bogie {b + 1}")
        axes[2].plot(freq, lat[:, b], lw=0.6)
    axes[1].set_ylabel("vertical gap − settled [mm]")
    axes[2].set_ylabel("lateral offset − settled [mm]")
    axes[2].set_xlabel("shaker frequency [Hz] (swept in time)")
    axes[1].legend(fontsize=7, ncol=4)
    axes[0].set_title(
        f"vehicle standing on the switch, {AMPLITUDE:.0e} N swept at each segment "
        "centre (nonlinear model)"
    )
    for a in axes:
        a.grid(alpha=0.3)
    plotting.save(fig, out / "ems_resonance.png")
    # steady amplitudes per band
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5))
    for ax, n in zip(axes.ravel(), names, strict=True):
        m = r["modes"][n]
        ax.plot(bands[n], _mm(m["girder_curve"]), label="girder at segment centre")
        ax.plot(bands[n], _mm(m["vertical_gap_all"]).max(axis=1), label="largest gap swing")
        ax.axhline(PAPER["swing_mm"][n], color="k", ls="--", lw=0.8, label="paper (girder)")
        ax.set_title(n, fontsize=9)
        ax.set_xlabel("Hz", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("steady amplitude [mm]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("steady resonance under the 1e4 N shaker (linearised coupled model)")
    plotting.save(fig, out / "ems_resonance_frf.png")
    # the beam mode shapes
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    x = jnp.linspace(0.0, float(jnp.sum(p.girders.segment_lengths)) + 0.6, 800)
    sine = girders.ModalGirders.korea_switch(long_lateral_2nd="corrected")
    for ax, d in zip(axes, ("vertical", "lateral"), strict=True):
        psi = np.asarray(girders.mode_shapes(p.girders, x, d))
        psi_s = np.asarray(girders.mode_shapes(sine, x, d))
        for j, n in enumerate(names):
            if d in n:
                (line,) = ax.plot(x, psi[:, j], label=f"{n} (beam)")
                ax.plot(x, psi_s[:, j], ls=":", color=line.get_color(), lw=0.8)
        ax.set_ylabel(f"{d} shape [-]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[1].set_xlabel("position along the switch [m] (dotted: the earlier sine shapes)")
    plotting.save(fig, out / "ems_switch_modes.png")


def _print(s):
    print("EMS vehicle standing on the segmented switch under the shaker (case 1)")
    for r in s["mode_participation"]:
        tag = "" if r["kept"] else "  (not modelled)"
        print(
            f"  Table 5 {r['segment']:6s} {r['direction']:8s} mode {r['mode']}: "
            f"{r['paper_hz']:6.2f} / {r['ours_hz']:6.2f} Hz, participation "
            f"{100 * r['paper_participation']:.1f} / {100 * r['ours_participation']:.1f} %{tag}"
        )
    c = s["controller"]
    print(f"  controller (stored): {c['stored']}; calibration metrics {c['metrics_stored_mm']} mm")
    if c["fit"]:
        print(
            f"  refit from the preset: {c['fit']['values']} ({c['fit']['n_evals']} evaluations,"
            f" {c['fit']['time_s']:.0f} s); max rel. diff. to stored "
            f"{c['fit']['max_rel_diff_stored']:.1e}"
        )
    print(
        f"  nominal current {s['nominal_current_a']:.2f} A; static mid-span deflection "
        + ", ".join(f"{k} {v:.2f}" for k, v in s["static_mid_mm"].items())
        + " mm"
    )
    print("    mode              coupled f [Hz]  girder swing [mm]  paper   gap swing b1-6 [mm]")
    for n, m in s["steady"].items():
        print(
            f"    {n:17s} {m['hz']:8.2f}        {m['girder_swing_mm']:8.3f}       "
            f"{PAPER['swing_mm'][n]:4.1f}    {max(m['gap_swing_mm_per_bogie'][:6]):.3f}"
        )
    sw = s["sweep"]
    print(
        f"  sweep {sw['sweep_hz'][0]:g}-{sw['sweep_hz'][1]:g} Hz at {sw['sweep_rate_hz_s']:g} Hz/s:"
        f" {sw['sim_time_s']:.1f} s, {sw['solver_steps']} steps; girder "
        f"{sw['girder_swing_mm']}; levitation holds: {sw['levitation_holds']}"
    )


# ---------------------------------------------------------------------------------------------
# headline rows

_GIRDER_NOTE = (
    "the segment beams' properties were fitted to Table 5's frequencies and "
    "participations (guideway.switch_girders)"
)
_CTRL_NOTE = (
    "G, τ, K_z and K_g were fitted to these two numbers (models.ems_switch.CASE1_CONTROLLER)"
)


def headline(s: dict) -> list[study.Row]:
    """Table 5 (calibrated), the controller fit (calibrated), the static deflections, swings and
    gaps (reproduced), the sweep (own check, reproduced) and the per-magnet loops (reported)."""
    rows = []
    for seg in sg.SEGMENTS:
        for d in ("vertical", "lateral"):
            kept = [
                r
                for r in s["mode_participation"]
                if r["segment"] == seg and r["direction"] == d and r["kept"]
            ]
            ok = all(
                abs(r["ours_hz"] / r["paper_hz"] - 1) <= 0.01
                and abs(r["ours_participation"] - r["paper_participation"]) <= 0.01
                for r in kept
            )
            rows.append(
                study.holds(
                    f"Table 5, {seg} {d}: frequency / participation",
                    "; ".join(
                        f"{r['paper_hz']:g} Hz / {100 * r['paper_participation']:.1f} %"
                        for r in kept
                    ),
                    "; ".join(
                        f"{r['ours_hz']:.2f} Hz / {100 * r['ours_participation']:.1f} %"
                        for r in kept
                    ),
                    ok,
                    "within 1 % and 1 point",
                    kind=study.CALIBRATED,
                    note=_GIRDER_NOTE,
                )
            )
    dropped = [r for r in s["mode_participation"] if not r["kept"]]
    rows.append(
        study.ours_only(
            "short spans' 2nd modes (not modelled)",
            "; ".join(
                f"{r['segment']} {r['direction'][:4]}. {r['ours_hz']:.0f} Hz" for r in dropped
            ),
            paper="; ".join(f"{r['paper_hz']:g} Hz" for r in dropped),
            note="Table 5's lie at 1.06–1.39 × the 1st modes with ≤ 1.8 % participation: torsional "
            "or local modes a bending beam does not have; the paper's model drops them too",
        )
    )
    rows.append(
        study.near(
            "operating current carrying the bogie at 8 mm",
            "24 A (Table 4)",
            24.0,
            1.0,
            s["nominal_current_a"],
            "A",
            kind=study.CALIBRATED,
            note="eq. 10's factors are read relative to their nominal value so that Table 4's "
            "force constant carries the load (models.ems_switch, operating_point='table4')",
        )
    )
    c = s["controller"]
    m = c["metrics_stored_mm"]
    rows.append(
        study.near(
            "long span 1st vertical resonance swing (steady)",
            "±2.2 mm",
            2.2,
            0.1,
            m[0],
            "mm",
            kind=study.CALIBRATED,
            note=_CTRL_NOTE,
        )
    )
    rows.append(
        study.near(
            "vertical gap swing, bogies 1–6, 1st vertical mode (steady)",
            "±1.2 mm",
            1.2,
            0.1,
            m[1],
            "mm",
            kind=study.CALIBRATED,
            note=_CTRL_NOTE,
        )
    )
    if c.get("fit"):
        f = c["fit"]
        rows.append(
            study.check(
                "controller refit from the preset reproduces the stored values",
                f"G {f['values']['volts_per_metre']:.0f} V/m, τ {f['values']['time_unit']:.4f} s, "
                f"K_z {f['values']['K_z']:.2f}, K_g {f['values']['K_g']:.2f}; max rel. diff. "
                f"{f['max_rel_diff_stored']:.1e}",
                f["max_rel_diff_stored"] <= 0.02,
                "within 2 %",
            )
        )
    st = s["static_mid_mm"]
    rows.append(
        study.near("long-span static deflection", "about −1.7 mm", -1.7, 0.1, st["long"], "mm")
    )
    rows.append(
        study.holds(
            "short spans' static deflection",
            "−0.1 / 0.1 mm (Table 8)",
            f"{st['short1']:.2f} / {st['short2']:.2f} mm",
            all(abs(st[k]) <= 0.15 for k in ("short1", "short2")),
            "|deflection| ≤ 0.15 mm",
            note="bogies 7–8 stand on them",
        )
    )
    steady = s["steady"]
    for n in (
        "seg2_lateral_1",
        "seg2_vertical_2",
        "seg2_lateral_2",
        "seg0_vertical_1",
        "seg1_vertical_1",
        "seg0_lateral_1",
        "seg1_lateral_1",
    ):
        pv = PAPER["swing_mm"][n]
        rows.append(
            study.near(
                f"{n} resonance swing at its segment centre (steady)",
                f"±{pv:g} mm",
                pv,
                0.1,
                steady[n]["girder_swing_mm"],
                "mm",
            )
        )
    rows.append(
        study.near(
            "vertical gap swing, bogies 1–6, 2nd vertical mode (steady)",
            "±0.7 mm",
            0.7,
            0.1,
            max(steady["seg2_vertical_2"]["gap_swing_mm_per_bogie"][:6]),
            "mm",
        )
    )
    short = max(steady["seg2_vertical_1"]["gap_swing_mm_per_bogie"][6:])
    rows.append(
        study.near(
            "vertical gap swing of bogies 7–8 (on the short spans), 1st mode",
            "about ±0.1 mm",
            0.1,
            0.1,
            short,
            "mm",
        )
    )
    lat = max(max(steady[n]["lateral_gap_swing_mm_per_bogie"]) for n in steady)
    rows.append(
        study.near("largest lateral gap swing of a bogie (steady)", "±4 mm", 4.0, 1.0, lat, "mm")
    )
    t6 = s.get("steady_table6_reading")
    if t6:
        rows.append(
            study.ours_only(
                "Table 6 reading (Table 5's masses on unit shapes): 2nd vertical / lateral swing, "
                "gap swing in the 2nd vertical mode",
                f"{t6['seg2_vertical_2']['girder_swing_mm']:.2f} / "
                f"{t6['seg2_lateral_2']['girder_swing_mm']:.2f} / "
                f"{max(t6['seg2_vertical_2']['gap_swing_mm_per_bogie'][:6]):.2f} mm",
                paper="±1.1 / ±3.7 / ±0.7 mm",
                note="the paper's 2nd modes are 4.6-5.2 x lighter than a consistent beam's; "
                "its 1st modes heavier (1st vertical "
                f"{t6['seg2_vertical_1']['girder_swing_mm']:.2f} mm, "
                f"static {s['static_long_span_table6_reading_mm']:.2f} mm in this reading)",
            )
        )
    bare = s.get("bare_girder_steady_mm")
    if bare:
        rows.append(
            study.ours_only(
                "bare girder (no vehicle) steady resonance: long span 1st vertical / lateral, 2nd "
                "vertical / lateral",
                " / ".join(
                    f"{bare[n]:.2f}"
                    for n in (
                        "seg2_vertical_1",
                        "seg2_lateral_1",
                        "seg2_vertical_2",
                        "seg2_lateral_2",
                    )
                )
                + " mm",
                note="F_a ψ_c²/(2ζk̂) with Table 6's 2 % damping",
            )
        )
    sw = s["sweep"]
    if sw["sweep_rate_hz_s"] <= 0.5:  # a slow sweep: near the steady resonance
        for n, g in sw["girder_swing_mm"].items():
            ref = steady[n]["girder_swing_mm"]
            rows.append(
                study.check(
                    f"sweep against steady resonance, {n}",
                    f"{g:.3f} / {ref:.3f} mm (sweep {sw['sweep_rate_hz_s']:g} Hz/s / steady)",
                    0.7 * ref <= g <= 1.05 * ref,
                    "sweep within 70–105 % of steady",
                )
            )
    rows.append(
        study.holds(
            "levitation holds through resonance (nonlinear sweep)",
            "holds",
            study.fmt(sw["levitation_holds"]),
            sw["levitation_holds"],
            "no contact event",
        )
    )
    dw = s.get("dwell")
    if dw:
        touch = dw["contact_s"]
        rows.append(
            study.ours_only(
                "dwell at the 1st vertical peak, full 1e4 N (nonlinear)",
                (f"contact after {touch:.1f} s" if np.isfinite(touch) else "no contact")
                + f" in {dw['duration_s']:g} s; largest swing {dw['max_swing_mm']:.2f} mm",
                note="the steady linear swing is ±2.2 mm; at a 1.2 mm gap swing the magnet force "
                "is nonlinear and the resonance grows past it",
            )
        )
    pm = s["steady_per_magnet"]
    rows.append(
        study.ours_only(
            "one gap controller per magnet: gap swing / girder swing, long span 1st vertical",
            f"{max(pm['seg2_vertical_1']['gap_swing_mm_per_bogie'][:6]):.4f} / "
            f"{pm['seg2_vertical_1']['girder_swing_mm']:.4f} mm (per bogie "
            f"{max(steady['seg2_vertical_1']['gap_swing_mm_per_bogie'][:6]):.4f} / "
            f"{steady['seg2_vertical_1']['girder_swing_mm']:.4f})",
            note="our bogies have no pitch: the two loops of a bogie differ only through the "
            "girder under its front and rear magnets",
        )
    )
    rows.append(
        study.ours_only(
            "one gap controller per magnet: gap swing, long span 2nd vertical",
            f"{max(pm['seg2_vertical_2']['gap_swing_mm_per_bogie'][:6]):.3f} mm (per bogie "
            f"{max(steady['seg2_vertical_2']['gap_swing_mm_per_bogie'][:6]):.3f})",
        )
    )
    return rows


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
