r"""Transrapid train crossing rigid girders on elastomer bearings: foundation force and torque,
spectra of the girder motion, and the bearing stiffness/damping study (Hägele & Dignath 2008,
Figs. 8, 12–14; docs/PAPERS.md §3).

1. The magnet's force and torque factors over one 9.3 m girder (the paper's Fig. 8) from the
   precomputed tables of ``magnets.transrapid``.
2. Passes at 80, 100 and 120 km/h in one batched (``vmap``) call of
   ``models.transrapid_vertical.crossing``. At 100 km/h: the force and torque on the two
   internal foundations, (F − F0)/F0 and M/M0 (Fig. 12; F0 the foundation's dead-weight force,
   M0 the torque with one girder of the pair covered by the middle section).
3. Spectra (Fig. 13): Hann-windowed amplitude spectra of the middle girder's heave and pitch
   while the train covers it, with v/λ marked for the magnet (λ = 3.1 m), pole (0.258 m) and
   slot (86.1 mm) periods and the rigid girder's 63 / 100 Hz. The peak nearest each v/λ
   (largest amplitude within ±10 %, zero-padded DFT with a parabolic refinement): pitch for
   the magnet and pole periods, heave for the slot period.
4. Bearing study (Fig. 14): the bearing damping ×0.25 … ×8 and the stiffness ×0.5, ×2 (the
   damping kept; smoke: damping ×0.5 … ×2, stiffness ×0.5) at 100 km/h in one batched call;
   per design the band RMS (ideal FFT band-pass ±10 % around v/λ over the pass,
   ``transrapid_vertical.band_rms``) of the foundation force and torque and of the girder motion
   at the magnet and pole periods; each stiffness design's pole-period amplitudes against the
   nominal bearing's (§5.4: the softer spring gives "slightly larger" ones).

Writes ``transrapid_factors.png``, ``transrapid_foundation_loads.png``,
``transrapid_spectra.png``, ``transrapid_bearing_study.png`` and ``summary.json`` to ``--out``
(default ``results/transrapid_girder_transfer/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import plotting, study
from maglev_jax.guideway import girders
from maglev_jax.magnets import transrapid as mt
from maglev_jax.models import transrapid_vertical as tv
from maglev_jax.ride.spectra import peak_frequency_hz

SPEEDS_KMH = (80.0, 100.0, 120.0)
N_SAVE = 4096
DAMPING_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
STIFFNESS_FACTORS = (0.5, 2.0)
SMOKE_DAMPING_FACTORS = (0.5, 1.0, 2.0)
SMOKE_STIFFNESS_FACTORS = (0.5,)  # the paper's "softer spring" comparison, in smoke mode too
KEYS = ("force", "torque", "pitch", "heave")

STUDY = study.Study("transrapid_girder_transfer", paper="transrapid", kind="reproduction",
                    order=1)  # fmt: skip


def periods(p):
    """Wavelengths [m] of the magnet, pole and slot periods."""
    return {
        "magnet": float(p.tables.length),
        "pole": float(p.tables.pole_pitch),
        "slot": float(p.tables.slot_pitch),
    }


def batched_speeds(p, speeds_kmh):
    """The passes at every speed in one vmapped call; numpy outputs."""

    def one(v):
        tr = tv.run(p, tv.crossing(p, v), n_save=N_SAVE, throw=False)
        keep = ("foundation_force", "foundation_torque", "girder_pitch", "girder_heave", "position")
        return tr.ts, {k: tr.outputs[k] for k in keep}, tr.ok, tr.stats["num_steps"]

    t0 = time.perf_counter()
    out = jax.block_until_ready(jax.jit(jax.vmap(one))(jnp.asarray(speeds_kmh) / 3.6))
    elapsed = time.perf_counter() - t0
    ts, outs, ok, steps = jax.tree.map(np.asarray, out)
    return ts, outs, ok, steps, elapsed


def bearing_sweep(p, designs, speed):
    """Band amplitudes of every (stiffness factor, damping factor) design in one vmapped call;
    also the pole-band-passed foundation torque."""

    def one(kf, df):
        g = p.girders  # the bearing scaled by the design's factors, validated by its replace
        q = p.replace(girders=g.replace(bearing_stiffness=g.bearing_stiffness * kf,
                                        bearing_damping=g.bearing_damping * df))  # fmt: skip
        tr = tv.run(q, tv.crossing(q, speed), n_save=N_SAVE, throw=False)
        amps = tv.vibration_amplitudes(q, tr, speed)
        x = tr.outputs["foundation_torque"][:, 0]
        X = jnp.fft.rfft(x - jnp.mean(x))
        f = jnp.fft.rfftfreq(x.shape[0]) * (x.shape[0] - 1) / tr.ts[-1]
        fp = speed / p.tables.pole_pitch
        band = (f >= 0.9 * fp) & (f <= 1.1 * fp)
        filtered = jnp.fft.irfft(jnp.where(band, X, 0.0), n=x.shape[0])
        return amps, filtered, tr.ts, tr.ok

    kf = jnp.asarray([d[0] for d in designs])
    df = jnp.asarray([d[1] for d in designs])
    t0 = time.perf_counter()
    out = jax.block_until_ready(jax.jit(jax.vmap(one))(kf, df))
    elapsed = time.perf_counter() - t0
    amps, filtered, ts, ok = jax.tree.map(np.asarray, out)
    return amps, filtered, ts, ok, elapsed


def peak_hz(t, x, f_expected):
    """The spectral line [Hz] nearest ``f_expected`` (``ride.spectra.peak_frequency_hz``)."""
    return float(peak_frequency_hz(t, x, f_expected))


def amplitude_spectrum(t, x):
    """One-sided amplitude spectrum (Hann window, amplitude-corrected) [unit of x] and f [Hz]."""
    x = x - np.polyval(np.polyfit(t, x, 1), t)
    w = np.hanning(x.size)
    return np.fft.rfftfreq(x.size, t[1] - t[0]), 2 * np.abs(np.fft.rfft(x * w)) / w.sum()


def covered(p, x):
    """Mask of the saved times at which the train covers the middle girder."""
    lo, hi = np.asarray(p.girders.joint_positions())[1:3]
    reach = -float(p.tables.s0)
    half = float(p.tables.length) * 11
    return (x + half > hi + reach) & (x - half < lo - reach)


def plot_factors(plt, p, path):
    x = np.linspace(-2.5, 11.8, 5721)
    phi, torque = (np.asarray(a) for a in mt.girder_factors(p.tables, x, 0.0, 9.3))
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), gridspec_kw={"width_ratios": [2, 1]})
    for row, (y, name) in enumerate(((phi, "force factor [-]"), (torque, "torque factor [-]"))):
        axes[row, 0].plot(x, y, lw=0.9)
        axes[row, 0].set_ylabel(name)
        zoom = (x > -1.8) & (x < 1.8)
        axes[row, 1].plot(x[zoom], y[zoom], lw=0.9)
        for ax in axes[row]:
            ax.axvline(0.0, color="k", lw=0.5)
            ax.grid(alpha=0.3)
    axes[1, 0].set_xlabel("magnet centre from the girder start [m] (girder 0 … 9.3 m)")
    axes[1, 1].set_xlabel("run-on: 12 pole steps over 3.1 m")
    axes[0, 0].set_title("One magnet over a 9.3 m girder (Fig. 8): force and torque factors")
    return plotting.save(fig, path)


def plot_foundation(plt, p, ts, outs, i100, path):
    F0, M0 = (float(v) for v in tv.reference_loads(p))
    t = ts[i100]
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for j in range(outs["foundation_force"].shape[2]):
        axes[0].plot(t, 100 * (outs["foundation_force"][i100, :, j] - F0) / F0, lw=0.8,
                     label=f"foundation under joint {j + 1}")  # fmt: skip
        axes[1].plot(t, 100 * outs["foundation_torque"][i100, :, j] / M0, lw=0.8)
    axes[0].set_ylabel("(F − F0)/F0 [%]")
    axes[1].set_ylabel("M/M0 [%]")
    axes[1].set_xlabel("time [s]")
    axes[0].set_title(
        f"Foundation force and torque, 100 km/h (Fig. 12); F0 = {F0 / 1e3:.0f} kN, "
        f"M0 = {M0 / 1e3:.1f} kN·m"
    )
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    return plotting.save(fig, path)


def plot_spectra(plt, p, ts, outs, speeds, path):
    lams = periods(p)
    f_eig = np.asarray(girders.rigid_natural_frequencies_hz(p.girders))
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True)
    for i, v_kmh in enumerate(speeds):
        m = covered(p, outs["position"][i])
        t = ts[i][m]
        for ax, key, scale in ((axes[0], "girder_heave", 1e6), (axes[1], "girder_pitch", 1e6)):
            f, a = amplitude_spectrum(t, outs[key][i][m, 1])
            line = ax.semilogy(f, scale * a, lw=0.8, label=f"{v_kmh:g} km/h")[0]
            for name, lam in lams.items():
                ls = {"magnet": "--", "pole": "-.", "slot": ":"}[name]
                ax.axvline(v_kmh / 3.6 / lam, color=line.get_color(), ls=ls, lw=0.7, alpha=0.8)
    for ax in axes:
        for fe, name in zip(f_eig, ("f_e,trans", "f_e,rot"), strict=True):
            ax.axvline(fe, color="k", lw=1.0, alpha=0.4)
            ax.text(fe, ax.get_ylim()[1], name, fontsize=7, ha="center", va="bottom")
        ax.set_xlim(0, 420)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("middle girder heave [µm]")
    axes[1].set_ylabel("middle girder pitch [µrad]")
    axes[1].set_xlabel("frequency [Hz]   (v/λ: -- magnet 3.1 m, -. pole 0.258 m, : slot 86 mm)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Spectra of the girder motion while the train covers it (Fig. 13)", pad=14)
    return plotting.save(fig, path)


def plot_bearings(plt, p, designs, amps, filtered, ts, path):
    F0, M0 = (float(v) for v in tv.reference_loads(p))
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.6))
    dmp = [i for i, d in enumerate(designs) if d[0] == 1.0]
    dfs = np.array([designs[i][1] for i in dmp])
    titles = {"magnet": "magnet period", "pole": "pole period",
              "magnet_harmonic": "magnet-period harmonic nearest the heave mode"}  # fmt: skip
    for ax, period in zip(axes[:3], titles, strict=True):
        ax.semilogx(dfs, 100 * amps[f"force_{period}"][dmp] / F0, "o-", label="force / F0")
        ax.semilogx(dfs, 100 * amps[f"torque_{period}"][dmp] / M0, "s-", label="torque / M0")
        for i, d in enumerate(designs):
            if d[0] != 1.0:
                ax.plot(d[1], 100 * amps[f"force_{period}"][i] / F0, "C0^", mfc="none")
                ax.plot(d[1], 100 * amps[f"torque_{period}"][i] / M0, "C1^", mfc="none")
                ax.annotate(f"k×{d[0]:g}", (d[1], 100 * amps[f"torque_{period}"][i] / M0),
                            fontsize=7)  # fmt: skip
        ax.set_yscale("log")
        ax.set_xticks(dfs, [f"×{d:g}" for d in dfs], minor=False)
        ax.set_xticks([], minor=True)
        ax.set_xlabel("bearing damping / nominal (5 % of critical in heave)")
        ax.set_ylabel("band RMS [% of F0, M0]")
        ax.set_title(f"{titles[period]}, 100 km/h", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    for i in dmp:
        if designs[i][1] in (0.25, 0.5, 1.0, 4.0):
            axes[3].plot(ts[i], 100 * filtered[i] / M0, lw=0.7, label=f"d×{designs[i][1]:g}")
    axes[3].set_xlabel("time [s]")
    axes[3].set_ylabel("pole-band torque M/M0 [%]")
    axes[3].set_title("Foundation torque, pole band (Fig. 14)")
    axes[3].legend(fontsize=8)
    axes[3].grid(alpha=0.3)
    return plotting.save(fig, path)


def run(args) -> dict:
    """The study (``--smoke``: three damping designs and the softer bearing, for tests)."""
    t_start = time.perf_counter()
    p = tv.Params.transrapid()
    F0, M0 = (float(v) for v in tv.reference_loads(p))
    g = p.girders
    f_eig = np.asarray(girders.rigid_natural_frequencies_hz(g))

    ts, outs, ok, steps, t_batch = batched_speeds(p, SPEEDS_KMH)
    i100 = SPEEDS_KMH.index(100.0)

    lams = periods(p)
    expected, found, rel = {}, {}, {}
    for i, v_kmh in enumerate(SPEEDS_KMH):
        m = covered(p, outs["position"][i])
        t = ts[i][m]
        key = f"{v_kmh:g}"
        expected[key], found[key], rel[key] = {}, {}, {}
        for name, lam in lams.items():
            fe = v_kmh / 3.6 / lam
            signal = outs["girder_heave" if name == "slot" else "girder_pitch"][i][m, 1]
            fp = peak_hz(t, signal, fe)
            expected[key][name], found[key][name], rel[key][name] = fe, fp, fp / fe - 1.0
    within = all(abs(rel[k][n]) < 0.02 for k in rel for n in ("magnet", "pole"))

    dfs = SMOKE_DAMPING_FACTORS if args.smoke else DAMPING_FACTORS
    kfs = SMOKE_STIFFNESS_FACTORS if args.smoke else STIFFNESS_FACTORS
    designs = [(1.0, d) for d in dfs] + [(k, 1.0) for k in kfs]
    amps, filtered, ts_b, ok_b, t_sweep = bearing_sweep(p, designs, 100.0 / 3.6)
    table = []
    for i, (kf, df) in enumerate(designs):
        k, d = float(g.bearing_stiffness) * kf, float(g.bearing_damping) * df
        row = {
            "stiffness_factor": kf,
            "damping_factor": df,
            "bearing_stiffness_N_per_m": k,
            "bearing_damping_N_s_per_m": d,
            "damping_ratio_heave": d / np.sqrt(2 * k * float(g.mass)),
            "static_compression_um": 1e6 * 3 * float(p.nominal_magnet_force) / (2 * k),
        }
        for period in ("magnet", "pole", "magnet_harmonic"):
            row[f"force_{period}_N"] = float(amps[f"force_{period}"][i])
            row[f"torque_{period}_Nm"] = float(amps[f"torque_{period}"][i])
            row[f"pitch_{period}_rad"] = float(amps[f"pitch_{period}"][i])
            row[f"heave_{period}_m"] = float(amps[f"heave_{period}"][i])
        table.append(row)
    nominal_k = [r for r in table if r["stiffness_factor"] == 1.0]

    def falls(key):
        a = [r[key] for r in nominal_k]
        return bool(np.all(np.diff(a) < 0))

    trend = {key: falls(key) for key in nominal_k[0] if key.split("_")[0] in KEYS}
    change = {
        key: nominal_k[-1][key] / nominal_k[0][key] - 1.0
        for key in nominal_k[0]
        if key.split("_")[0] in KEYS
    }
    # §5.4: "the softer spring leads to slightly larger amplitudes at frequencies corresponding
    # to the pole periods": each stiffness design against the nominal one (damping kept)
    nominal = next(r for r in table if r["stiffness_factor"] == 1.0 and r["damping_factor"] == 1.0)
    pole_keys = ("force_pole_N", "torque_pole_Nm", "pitch_pole_rad", "heave_pole_m")
    stiffness_study = [
        {
            "stiffness_factor": r["stiffness_factor"],
            **{k: r[k] for k in pole_keys},
            "nominal": {k: nominal[k] for k in pole_keys},
            "change": {k: r[k] / nominal[k] - 1.0 for k in pole_keys},
        }
        for r in table
        if r["stiffness_factor"] != 1.0
    ]

    s = {
        "speeds_kmh": list(SPEEDS_KMH),
        "wavelengths_m": lams,
        "expected_hz": expected,
        "peak_hz": found,
        "peak_rel_error": rel,
        "peak_signal": {"magnet": "girder pitch", "pole": "girder pitch", "slot": "girder heave"},
        "peaks_within_2pct": within,
        "eigenfrequencies_hz": {"heave": float(f_eig[0]), "pitch": float(f_eig[1])},
        "bearing_stiffness_N_per_m": float(g.bearing_stiffness),
        "bearing_damping_N_s_per_m": float(g.bearing_damping),
        "bearing_compression_um": 1e6
        * 3
        * float(p.nominal_magnet_force)
        / (2 * float(g.bearing_stiffness)),
        "F0_N": F0,
        "M0_Nm": M0,
        "foundation_force_max_over_F0": float(outs["foundation_force"][i100].max() / F0),
        "foundation_torque_maxabs_over_M0": float(
            np.abs(outs["foundation_torque"][i100]).max() / M0
        ),
        "amplitudes_per_bearing_design": table,
        "amplitude_measure": "band RMS over the pass, ideal FFT band-pass ±10 % around v/λ "
        "(magnet_harmonic: (n ± 1/2)·v/L, n·v/L nearest the girder heave eigenfrequency), "
        "100 km/h; force/torque of the foundation under joint 1, pitch/heave of the middle girder",
        "damping_trend_falls": trend,
        "damping_change_first_to_last": change,
        "bearing_stiffness_study": stiffness_study,
        "solver_ok": bool(np.all(ok) and np.all(ok_b)),
        "solver_steps": steps.tolist(),
        "batch_time_s": t_batch,
        "sweep_time_s": t_sweep,
        "smoke": bool(args.smoke),
    }
    s["total_time_s"] = time.perf_counter() - t_start

    plt = plotting.use_agg()
    paths = [
        plot_factors(plt, p, args.out / "transrapid_factors.png"),
        plot_foundation(plt, p, ts, outs, i100, args.out / "transrapid_foundation_loads.png"),
        plot_spectra(plt, p, ts, outs, SPEEDS_KMH, args.out / "transrapid_spectra.png"),
        plot_bearings(
            plt, p, designs, amps, filtered, ts_b, args.out / "transrapid_bearing_study.png"
        ),  # fmt: skip
    ]

    print("Transrapid over rigid girders on elastomer bearings (Hägele & Dignath 2008)")
    print(f"  girders: k = {s['bearing_stiffness_N_per_m']:.4g} N/m per end "
          f"({s['bearing_compression_um']:.1f} µm under the middle section), "
          f"f = {f_eig[0]:.2f} / {f_eig[1]:.2f} Hz (paper: 63 / 100)")  # fmt: skip
    print(f"  3 speeds in one batched call: {t_batch:.1f} s (with compile); "
          f"foundation F/F0 max {s['foundation_force_max_over_F0']:.3f}, "
          f"|M|/M0 max {s['foundation_torque_maxabs_over_M0']:.3f} at 100 km/h")  # fmt: skip
    print("  spectral peaks [Hz] (expected v/λ, relative error):")
    print("    speed    magnet                   pole                     slot")
    for k in expected:
        cells = [f"{found[k][n]:7.2f} ({expected[k][n]:7.2f}, {100 * rel[k][n]:+.2f} %)"
                 for n in ("magnet", "pole", "slot")]  # fmt: skip
        print(f"    {k:>5s}   " + "   ".join(cells))
    print(f"  magnet and pole peaks within 2 %: {within}")
    print(f"  bearing designs at 100 km/h ({len(designs)} in one batched call, {t_sweep:.1f} s):")
    print("    k×    d×     ζ      F_mag/F0  M_mag/M0  F_pole/F0  M_pole/M0  pitch_mag  pitch_pole"
          "  F_harm/F0  M_harm/M0")  # fmt: skip
    for r in table:
        print(f"    {r['stiffness_factor']:<4g}  {r['damping_factor']:<5g} "
              f"{r['damping_ratio_heave']:.3f}  {100 * r['force_magnet_N'] / F0:7.4f}%  "
              f"{100 * r['torque_magnet_Nm'] / M0:7.3f}%  {100 * r['force_pole_N'] / F0:8.4f}%  "
              f"{100 * r['torque_pole_Nm'] / M0:8.3f}%  {r['pitch_magnet_rad']:.3e}  "
              f"{r['pitch_pole_rad']:.3e}  {100 * r['force_magnet_harmonic_N'] / F0:8.4f}%  "
              f"{100 * r['torque_magnet_harmonic_Nm'] / M0:8.3f}%")  # fmt: skip
    print(f"  damping ×{dfs[0]:g} -> ×{dfs[-1]:g}: "
          + ", ".join(f"{k} {100 * v:+.2f} %" for k, v in change.items()
                      if k.endswith(("_N", "_Nm")) or "pitch" in k))  # fmt: skip
    for r in stiffness_study:
        print(f"  stiffness ×{r['stiffness_factor']:g} (damping kept): pole-band force "
              f"{r['nominal']['force_pole_N']:.3g} -> {r['force_pole_N']:.3g} N "
              f"({100 * r['change']['force_pole_N']:+.1f} %), torque "
              f"{r['nominal']['torque_pole_Nm']:.3g} -> {r['torque_pole_Nm']:.3g} N·m "
              f"({100 * r['change']['torque_pole_Nm']:+.1f} %); "
              "paper: slightly larger")  # fmt: skip
    print(f"  wrote {', '.join(str(x) for x in paths)} and {args.out / 'summary.json'}")
    return s


# ---------------------------------------------------------------------------------------------
# headline rows

_TRANSRAPID_FIT_NOTE = (
    "the 60 t middle-section mass (sets the bearing stiffness from the 40 µm "
    "compression) and the bearing offset 4.25 m were chosen to give 63 and 100 Hz "
    "(guideway.girders, models.transrapid_vertical)"
)


def headline(s: dict) -> list[study.Row]:
    """The girder eigenfrequencies (calibrated), the spectral peaks, the damping trends, the
    softer bearing (§5.4) and the foundation force."""
    e = s["eigenfrequencies_hz"]
    rows = [
        study.rel(
            "rigid girder heave eigenfrequency",
            63.0,
            e["heave"],
            0.02,
            "Hz",
            kind=study.CALIBRATED,
            note=_TRANSRAPID_FIT_NOTE,
        ),
        study.rel(
            "rigid girder pitch eigenfrequency",
            100.0,
            e["pitch"],
            0.02,
            "Hz",
            kind=study.CALIBRATED,
            note=_TRANSRAPID_FIT_NOTE,
        ),
    ]
    worst = {k: 0.0 for k in ("magnet", "pole", "slot")}
    for by_speed in s["peak_rel_error"].values():
        for k, v in by_speed.items():
            worst[k] = max(worst[k], abs(v))
    for k in ("magnet", "pole"):
        rows.append(
            study.check(
                f"spectral peaks at v/λ of the {k} period (80, 100, 120 km/h)",
                f"worst {worst[k]:.2%} off",
                worst[k] <= 0.02,
                "within 2 %",
                paper="at v/λ",
                note="against our own λ (magnet length and pole pitch assumed, not in the "
                "paper): the excitation's kinematics and our peak finder",
            )
        )
    ch = s["damping_change_first_to_last"]
    keys = ("force_pole_N", "torque_pole_Nm", "force_magnet_N", "torque_magnet_Nm",
            "force_magnet_harmonic_N", "torque_magnet_harmonic_Nm")  # fmt: skip
    for k in (k for k in keys if k in ch):
        what = k.rsplit("_", 1)[0].replace("_", "-")
        rows.append(
            study.holds(
                f"more bearing damping lowers the {what} amplitude",
                "lower",
                f"{ch[k]:+.1%} (lowest to highest damping)",
                ch[k] <= -0.05,
                "falls by ≥ 5 %",
            )
        )
    for soft in s.get("bearing_stiffness_study", []):
        if soft["stiffness_factor"] >= 1.0:
            continue
        f0, f1 = soft["nominal"]["force_pole_N"], soft["force_pole_N"]
        m0, m1 = soft["nominal"]["torque_pole_Nm"], soft["torque_pole_Nm"]
        rows.append(
            study.holds(
                f"softer bearing (k×{soft['stiffness_factor']:g}): pole-period amplitudes",
                "slightly larger (§5.4)",
                f"force {f0:.3g} → {f1:.3g} N ({f1 / f0 - 1:+.0%}), torque {m0:.3g} → "
                f"{m1:.3g} N·m ({m1 / m0 - 1:+.0%})",
                all(1.0 < b / a <= 1.5 for a, b in ((f0, f1), (m0, m1))),
                "force and torque larger, by at most 50 %",
            )
        )
    rows.append(study.ours_only("foundation force peak / F0", s["foundation_force_max_over_F0"]))
    return rows


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
