r"""GA Urban Maglev take-off on the six-dof vehicle (GA §5.3–5.4, Fig. 6; docs/PAPERS.md §1c–1d).

The six-dof rigid vehicle (``models.eds_rigid6dof``, the one GA vehicle fully loaded: 11 640 kg
sprung on the paper's eight corner springs over the 4 860 kg primary, Halbach lift at eight
points, the LSM attraction that grows with the gap, wheels touching at its 20 %-at-rest gap)
takes off from rest on its landing wheels: the LSM thrust of GA eq. 21 (a = 0.5e6 N/m)
commands 1 m/s² to 9 m/s (reached at 9 s), then a cruise, without (b = 0) and with strong motor
damping (b = 20 000 N·s/m). At the passenger-cabin centre: x − x_des, the vertical position z,
vx and ax against time (GA Fig. 6's four panels) and the car-body pitch.

Rows: the lift-off time (first time all four pads' gaps are above the wheels' contact by the
contact's smoothing length — the event of ``eds_takeoff.liftoff_time``, read off dense saves);
the paper's three statements on Fig. 6 — without motor damping oscillations develop in x and
spread to z, "no growth instabilities are observed", with damping they are suppressed except
for an initial kick — from the oscillation amplitudes over the cruise window and the growth rate
of the oscillation envelope there (a least-squares line through the log of the half-cycle peaks
of x − x_des: negative decays).

Comparison with the surge–heave model (``models.eds_takeoff``, its preset, same command): its
take-off, its b = 0 envelope growth and its Hurwitz analysis at 9 m/s (``eds_takeoff.hurwitz``:
the first-order surge without the position gain; with the gain a the surge is an oscillator
growing at about half that rate). The six-dof's surge at b = 0 (the whole vehicle on the LSM's
position gain, ~0.85 Hz) couples to the car body's pitch through the secondary (the car body's
CG ``carbody_height`` = 1.2 m above the traction links, pitch damped by the vertical dampers):
its linearised cruise (``cruise_poles``/``modes`` at 9 m/s) gives the growth rate of that mode,
with the preset and with ``carbody_height`` = 0.01 m (the coupling removed).

Writes ``ga_six_dof_takeoff.png`` and ``summary.json`` to ``--out`` (default
``results/ga_six_dof_takeoff/``) and prints the headline table. ``--smoke``: 16 s runs, coarser
saves.
"""

from __future__ import annotations

import math
import time

import numpy as np

from maglev_jax import drives, plotting, study
from maglev_jax.models import eds_rigid6dof as six
from maglev_jax.models import eds_takeoff as et
from maglev_jax.study import check, holds, near, ours_only

STUDY = study.Study("ga_six_dof_takeoff", paper="ga", kind="reproduction", order=3)

B_VALUES = (0.0, 20000.0)  # N·s/m, GA §5.3
T_END = 24.0  # s (smoke: 14 s); the command reaches 9 m/s at 9 s
WINDOW_START = 12.0  # s: the cruise window (after the kink at 9 s and the damped run's kick)
PAPER_LIFTOFF_S = 2.9
CRUISE_SPEED = 9.0  # m/s
BOUNDED = 1.1  # "no growth": the envelope grows by at most 10 % over the window
KICK_S = 3.0  # s after lift-off: the "initial kick at takeoff" (GA §5.4)


def envelope_growth(t, s, t_from):
    """Growth rate [1/s] of the oscillation envelope of ``s`` after ``t_from`` [s]: the slope of a
    least-squares line through log |peak| of each complete half cycle (between zero crossings of
    s less its window mean) against the peak's time; NaN with fewer than three half cycles."""
    w = t >= t_from
    tt, ss = t[w], s[w] - np.mean(s[w])
    cross = np.flatnonzero(np.sign(ss[1:]) != np.sign(ss[:-1])) + 1
    times, peaks = [], []
    for a, b in zip(cross[:-1], cross[1:], strict=True):
        k = a + int(np.argmax(np.abs(ss[a:b])))
        times.append(tt[k])
        peaks.append(abs(ss[k]))
    if len(peaks) < 3:
        return float("nan")
    return float(np.polyfit(times, np.log(peaks), 1)[0])


def amplitude(t, s, t_from):
    """Half the peak-to-peak of ``s`` after ``t_from`` [s] (the unit of s)."""
    return 0.5 * float(np.ptp(s[t >= t_from]))


def liftoff(t, clearance, width):
    """First time [s] after 0.5 s that every column of ``clearance`` (n_t, n) [m] exceeds
    ``width`` [m], linearly interpolated between saves; NaN if never."""
    c = np.min(clearance, axis=1) - width
    idx = np.flatnonzero((c[1:] > 0) & (c[:-1] <= 0) & (t[1:] > 0.5))
    if idx.size == 0:
        return float("nan")
    i = int(idx[0])
    return float(t[i] + (t[i + 1] - t[i]) * (-c[i]) / (c[i + 1] - c[i]))


def run_six_dof(b, t1, n_save):
    p = six.Params.ga_urban_maglev(thrust_b=b)
    t0 = time.perf_counter()
    tr = six.run(p, drives.TakeOff(), t1=t1, n_save=n_save)
    tr.ys.block_until_ready()
    elapsed = time.perf_counter() - t0
    t, ys = np.asarray(tr.ts), np.asarray(tr.ys)
    o = {k: np.asarray(v) for k, v in tr.outputs.items()}
    x_des = np.asarray(drives.TakeOff()(t)[0])
    gap = o["gap"]  # (n_t, 8), POINTS order: two per pad
    pad_gap = 0.5 * (gap[:, 0::2] + gap[:, 1::2])
    x_err = ys[:, 6] - x_des  # the cabin centre is the car body's CG
    return {
        "t": t,
        "x_err": x_err,
        "z": o["carbody_heave"],
        "vx": ys[:, 18],
        "ax": o["cabin_long_acc"],
        "pitch": o["carbody_pitch"],
        "ok": bool(tr.ok),
        "steps": int(tr.stats["num_steps"]),
        "time_s": elapsed,
        "liftoff_s": liftoff(t, pad_gap - float(p.wheel_gap), float(p.wheel_width)),
        "lsm_share_at_rest": float(o["lsm_lift"][t <= 0.5][-1] / (p.mass * p.gravity)),
    }


def run_surge_heave(b, t1, n_save):
    p = et.Params.ga_urban_maglev(b=b)
    t0 = time.perf_counter()
    tr = et.run(p, drives.TakeOff(), t1=t1, n_save=n_save)
    o = {k: np.asarray(tr.outputs[k]) for k in ("x", "vx", "ax", "gap")}
    elapsed = time.perf_counter() - t0
    t = np.asarray(tr.ts)
    x_des = np.asarray(drives.TakeOff()(t)[0])
    width = float(getattr(p, "wheel_width", 1e-4))
    return {
        "t": t,
        "x_err": o["x"] - x_des,
        "z": o["gap"] - 0.025,  # the body's heave from the centred 25 mm clearance
        "vx": o["vx"],
        "ax": o["ax"],
        "ok": bool(tr.ok),
        "time_s": elapsed,
        "liftoff_s": liftoff(t, (o["gap"] - float(p.wheel_gap))[:, None], width),
    }


def surge_mode(params, v):
    """The six-dof's lowest longitudinal mode at cruise speed v [m/s]: ``modes`` entry."""
    surge = [m for m in six.modes(params, v) if m["dof"] in ("carbody_x", "frame_x")]
    return min(surge, key=lambda m: m["hz"])


def measure(r, t_from):
    t = r["t"]
    out = {
        "x_amplitude_m": amplitude(t, r["x_err"], t_from),
        "z_amplitude_mm": 1e3 * amplitude(t, r["z"], t_from),
        "vx_amplitude_m_s": amplitude(t, r["vx"], t_from),
        "x_growth_1_s": envelope_growth(t, r["x_err"], t_from),
    }
    if "pitch" in r:
        out["pitch_amplitude_mrad"] = 1e3 * amplitude(t, r["pitch"], t_from)
    out["ax_amplitude_m_s2"] = amplitude(t, r["ax"], t_from)
    # the initial kick at take-off: the largest departure of ax from the commanded acceleration
    # in the KICK_S after lift-off
    seg = (t >= r["liftoff_s"]) & (t < r["liftoff_s"] + KICK_S)
    a_cmd = np.where(t < CRUISE_SPEED / 1.0, 1.0, 0.0)
    dev = (r["ax"] - a_cmd)[seg]
    out["kick_ax_m_s2"] = float(np.max(np.abs(dev))) if dev.size else float("nan")
    return out


def plot(path, runs, sh0):
    plt = plotting.use_agg()
    fig, axes = plt.subplots(5, 1, figsize=(9, 12), sharex=True)
    panels = (("x_err", 1.0, "x − x_des [m]"), ("z", 1e3, "cabin z [mm]"), ("vx", 1.0, "vx [m/s]"),
              ("ax", 1.0, "ax [m/s²]"), ("pitch", 1e3, "car-body pitch [mrad]"))  # fmt: skip
    for ax, (key, scale, label) in zip(axes, panels, strict=True):
        for (b, r), color in zip(runs.items(), ("C0", "C1"), strict=True):
            ax.plot(
                r["t"], scale * r[key], color=color, lw=1.1, label=f"six-dof, b = {b:.0f} N·s/m"
            )
        if key in sh0:
            ax.plot(sh0["t"], scale * sh0[key], color="k", lw=0.6, alpha=0.6,
                    label="surge–heave model, b = 0")  # fmt: skip
        ax.axvline(runs[B_VALUES[0]]["liftoff_s"], color="k", ls=":", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].set_title("cabin z: six-dof car-body heave; surge–heave: gap − 25 mm", fontsize=8)
    axes[0].set_title("GA take-off, six-dof vehicle: 1 m/s² to 9 m/s on LSM eq. 21, a = 0.5e6 N/m")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time [s]  (dotted: six-dof lift-off)")
    return plotting.save(fig, path)


def run(args) -> dict:
    """The study (``--smoke``: 16 s, coarser saves): its summary."""
    t1, n_save = (16.0, 1601) if args.smoke else (T_END, 4801)
    t0 = time.perf_counter()
    runs = {b: run_six_dof(b, t1, n_save) for b in B_VALUES}
    sh = {b: run_surge_heave(b, t1, n_save) for b in B_VALUES}
    window = t1 - WINDOW_START
    m6 = {b: measure(r, WINDOW_START) for b, r in runs.items()}
    msh = {b: measure(r, WINDOW_START) for b, r in sh.items()}

    p0 = six.Params.ga_urban_maglev(thrust_b=0.0)
    surge = surge_mode(p0, CRUISE_SPEED)
    surge_flat = surge_mode(p0.replace(carbody_height=0.01), CRUISE_SPEED)
    surge_damped = surge_mode(six.Params.ga_urban_maglev(), CRUISE_SPEED)
    hw = et.hurwitz(et.Params.ga_urban_maglev(b=0.0), CRUISE_SPEED, 0.0)
    hurwitz_max = float(np.max(np.real(np.asarray(hw["eigenvalues"]))))

    r0, r1 = m6[0.0], m6[20000.0]
    s = {
        "t_end_s": t1,
        "window_s": [WINDOW_START, t1],
        "liftoff_s_six_dof": runs[0.0]["liftoff_s"],
        "liftoff_s_six_dof_b20000": runs[20000.0]["liftoff_s"],
        "liftoff_s_surge_heave": sh[0.0]["liftoff_s"],
        "paper_liftoff_s": PAPER_LIFTOFF_S,
        "lsm_share_at_rest": runs[0.0]["lsm_share_at_rest"],
        "takeoff_b0_growth": r0["x_growth_1_s"],
        "takeoff_b20000_growth": r1["x_growth_1_s"],
        "amplitudes_six_dof": {"b0": r0, "b20000": r1},
        "amplitudes_surge_heave": {"b0": msh[0.0], "b20000": msh[20000.0]},
        "x_amplitude_b0_m": r0["x_amplitude_m"],
        "x_amplitude_b20000_m": r1["x_amplitude_m"],
        "z_amplitude_b0_mm": r0["z_amplitude_mm"],
        "z_amplitude_b20000_mm": r1["z_amplitude_mm"],
        "surge_heave_b0_growth": msh[0.0]["x_growth_1_s"],
        "hurwitz_max_re_9mps_b0": hurwitz_max,
        "six_dof_surge_mode_9mps": {
            "b0": surge,
            "b0_carbody_height_0.01m": surge_flat,
            "b20000": surge_damped,
        },
        "bounded_growth_limit_1_s": math.log(BOUNDED) / window,
        "solver_ok": all(r["ok"] for r in runs.values()) and all(r["ok"] for r in sh.values()),
        "solver_steps_six_dof": {f"b{b:.0f}": r["steps"] for b, r in runs.items()},
        "run_time_s": {
            "six_dof": {f"b{b:.0f}": r["time_s"] for b, r in runs.items()},
            "surge_heave": {f"b{b:.0f}": r["time_s"] for b, r in sh.items()},
        },
    }
    plot(args.out / "ga_six_dof_takeoff.png", runs, sh[0.0])
    s["total_time_s"] = time.perf_counter() - t0

    print("GA take-off on the six-dof vehicle (1 m/s² to 9 m/s, a = 0.5e6 N/m)")
    print(f"  lift-off {s['liftoff_s_six_dof']:.2f} s (b = 2e4: "
          f"{s['liftoff_s_six_dof_b20000']:.2f} s; surge–heave model "
          f"{s['liftoff_s_surge_heave']:.2f} s; paper about {PAPER_LIFTOFF_S} s); LSM share at "
          f"rest {s['lsm_share_at_rest']:.3f}")  # fmt: skip
    print(f"  window {WINDOW_START:g}-{t1:g} s      x amp [m]  z amp [mm]  growth [1/s]  ax amp"
          f"  kick ax [m/s²]")  # fmt: skip
    for name, mm in (
        ("six-dof b = 0", r0),
        ("six-dof b = 2e4", r1),
        ("surge-heave b = 0", msh[0.0]),
        ("surge-heave b = 2e4", msh[20000.0]),
    ):
        print(f"  {name:20s}  {mm['x_amplitude_m']:9.4f}  {mm['z_amplitude_mm']:9.4f}  "
              f"{mm['x_growth_1_s']:+11.4f}  {mm['ax_amplitude_m_s2']:6.3f}  "
              f"{mm['kick_ax_m_s2']:6.3f}")  # fmt: skip
    print(f"  six-dof surge mode at 9 m/s, b = 0: {surge['hz']:.3f} Hz, Re λ {surge['real']:+.4f}"
          f" 1/s; carbody_height 0.01 m: Re λ {surge_flat['real']:+.4f} 1/s; b = 2e4: Re λ "
          f"{surge_damped['real']:+.4f} 1/s")  # fmt: skip
    print(
        f"  surge–heave Hurwitz at 9 m/s, b = 0: max Re λ {hurwitz_max:+.4f} 1/s (half: "
        f"{hurwitz_max / 2:+.4f}, the oscillator with the position gain)"
    )
    print(f"  runtime {s['total_time_s']:.1f} s; wrote {args.out}/ga_six_dof_takeoff.png")
    return s


def headline(s: dict) -> list[study.Row]:
    """The report's rows for GA §5.4 (Fig. 6 on the six-dof vehicle) from the summary."""
    a0, a1 = s["amplitudes_six_dof"]["b0"], s["amplitudes_six_dof"]["b20000"]
    lim = s["bounded_growth_limit_1_s"]
    sm = s["six_dof_surge_mode_9mps"]
    sh0, sh1 = s["amplitudes_surge_heave"]["b0"], s["amplitudes_surge_heave"]["b20000"]
    return [
        near(
            "six-dof lift-off time",
            f"about {s['paper_liftoff_s']:g} s",
            s["paper_liftoff_s"],
            0.1,
            s["liftoff_s_six_dof"],
            "s",
            note="wheels touch at the LSM's 20 %-at-rest gap, 2.94 mm (GA §2); the surge–heave "
            f"model's preset gives {s['liftoff_s_surge_heave']:.2f} s",
        ),
        holds(
            "without motor damping oscillations develop in x and spread to z",
            "develop in x, spread to z",
            f"x {a0['x_amplitude_m']:.3g} m vs {a1['x_amplitude_m']:.3g} m, z "
            f"{a0['z_amplitude_mm']:.3g} mm vs {a1['z_amplitude_mm']:.3g} mm (b = 0 vs 20 000)",
            a0["x_amplitude_m"] > 3 * a1["x_amplitude_m"]
            and a0["z_amplitude_mm"] > 3 * a1["z_amplitude_mm"],
            "b = 0 > 3× the damped, in x and in z, over the cruise window",
        ),
        holds(
            "no growth instabilities at b = 0",
            "no growth instabilities are observed",
            f"envelope growth {s['takeoff_b0_growth']:+.3g} 1/s",
            s["takeoff_b0_growth"] <= lim,
            f"≤ {lim:.2g} 1/s (at most +10 % over the window)",
        ),
        holds(
            "with damping oscillations suppressed except an initial kick",
            "suppressed, except an initial kick",
            f"x {a1['x_amplitude_m']:.3g} m (b = 0: {a0['x_amplitude_m']:.3g} m) in the window; "
            f"ax kick {a1['kick_ax_m_s2']:.3g} m/s² after lift-off, {a1['ax_amplitude_m_s2']:.2g} "
            "m/s² in the window",
            a1["x_amplitude_m"] < 0.2 * a0["x_amplitude_m"]
            and a1["kick_ax_m_s2"] > 3 * a1["ax_amplitude_m_s2"],
            "x < 20 % of b = 0 in the window; the kick (ax − command, 3 s after lift-off) > 3× "
            "the window's ax amplitude",
        ),
        check(
            "b = 0 envelope growth is the six-dof's linearised surge mode",
            f"{s['takeoff_b0_growth']:+.3g} vs Re λ {sm['b0']['real']:+.3g} 1/s",
            abs(s["takeoff_b0_growth"] - sm["b0"]["real"]) < 0.3 * abs(sm["b0"]["real"]) + 0.005,
            "within 30 % + 0.005 1/s",
        ),
        check(
            "surge–heave model agrees in the damped case",
            f"x amplitude {sh1['x_amplitude_m']:.3g} m (six-dof {a1['x_amplitude_m']:.3g} m)",
            sh1["x_amplitude_m"] < 0.2 * sh0["x_amplitude_m"]
            and 0.5 < sh1["x_amplitude_m"] / a1["x_amplitude_m"] < 2.0,
            "both < 20 % of their b = 0, within a factor 2 of each other",
        ),
        ours_only(
            "surge growth at 9 m/s, b = 0: six-dof / six-dof without pitch coupling / surge–heave "
            "Hurwitz",
            f"{sm['b0']['real']:+.3g} / {sm['b0_carbody_height_0.01m']['real']:+.3g} / "
            f"{s['hurwitz_max_re_9mps_b0']:+.3g}",
            "1/s",
            note="the car body's pitch on the secondary (CG 1.2 m above the traction links) damps "
            "the six-dof's surge; with the position gain the surge–heave surge grows at about "
            f"half its Hurwitz rate (simulated {s['surge_heave_b0_growth']:+.3g} 1/s)",
        ),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
