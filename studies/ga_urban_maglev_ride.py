r"""GA Urban Maglev ride quality (GA paper Fig. 2, §3.3–3.4; docs/PAPERS.md §1a;
docs/design-notes.md "GA ride levels", "One GA vehicle").

Car-body acceleration of the two-dof heave model at 20 m/s for the two roughness models — the
constrained random walk of 15 m modules (GA eq. 2) and its power-law limit A/k², A = 2σ²/L (GA
eqs. 3/4), σ = 3 mm — with and without pad averaging over Lp = 3.6 m (GA eq. 7), against the ISO
2631 (1978) 1 h and 8 h boundaries, for the empty, half-full and full vehicle. All cases are one
batched, compiled call.

Two level definitions, both shown:

* **the paper's** (GA §3.1, the RMS line under eq. 1): a2(ω) = [ω·a22(ω)]^½ at the 1/3-octave
  band centres, a22 in the paper's φ convention (``ride.ga_rms_at``) — what Fig. 2 plots and
  what its claims (§3.4) are about; for a smooth spectrum it is 5.22× the true band RMS;
* **ISO 2631's** 1/3-octave band RMS (``ride.band_rms``), the quantity the ISO boundaries are
  defined for — our own assessment.

Two primary stiffnesses, both shown: the **one GA vehicle** (``vehicles.ga_urban_maglev``: k1
from the Halbach + LSM force law at the speed and load, 1.27e7 N/m at 20 m/s half full), which
every GA study uses, and **eq. 8's printed k1** = 2.728e7 N/m (the paper's own conditions for
Fig. 2; the two cannot both hold). Also k1 against speed for the three loads.

Conventions: roughness PSDs are one-sided temporal per rad/s (the paper's φ divided by 2π,
``guideway.spectra.ga_phi_to_one_sided``); car-body acceleration PSD = |H_acc(jω)|²·G_r(ω)
(GA eq. 1 with H_acc = −ω² T).

Writes ``ga_urban_maglev_ride.png`` and ``summary.json`` to ``--out``
(default ``results/ga_urban_maglev_ride/``) and prints the headline table.
"""

from __future__ import annotations

import functools
import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, lti, plotting, ride, study
from maglev_jax.models import heave2dof
from maglev_jax.study import fmt, holds, near, ours_only, within
from maglev_jax.vehicles import ga_urban_maglev as ga

STUDY = study.Study("ga_urban_maglev_ride", paper="ga", kind="reproduction", order=1)

SPEED = 20.0  # m/s (GA Fig. 2)
SIGMA = 3e-3  # m, module-joint elevation error (GA: ±3 mm)
MODULE_LENGTH = 15.0  # m
PAD_LENGTH = 3.6  # m, nine 0.4 m Halbach wavelengths
LOADS = ("empty", "half", "full")
ROUGHNESS = ("random_walk", "power_law")


def roughness_psd(omega, speed, model, *, sigma=SIGMA, module_length=MODULE_LENGTH):
    """One-sided temporal guideway-elevation PSD [m²/(rad/s)] for ``model`` at ``speed``."""
    sp = guideway.spectra
    if model == "random_walk":
        return sp.random_walk_modules(omega, speed, sigma, module_length)
    A = 2 * sigma**2 / module_length  # GA eq. 4, in the paper's φ convention
    return sp.ga_phi_to_one_sided(sp.temporal(functools.partial(sp.power_law, A=A), omega, speed))


def carbody_acc_psd(params, omega, input_psd):
    """Car-body acceleration PSD [(m/s²)²/(rad/s)] (GA eq. 1) for a guideway PSD."""
    H = heave2dof.freqresp_guideway(params, omega, outputs=("carbody_acc",))
    return ride.response_psd(H, input_psd)[0]


def find_peaks_hz(f_hz, mag):
    """Local maxima of ``mag`` on the grid, refined by a parabola in log f."""
    i = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])) + 1
    out = []
    for k in i:
        x = np.log(f_hz[k - 1 : k + 2])
        y = np.log(mag[k - 1 : k + 2])
        a, b, _ = np.polyfit(x, y, 2)
        out.append(float(np.exp(-b / (2 * a))))
    return out


#: Primary-stiffness readings: the one GA vehicle's force law, and GA eq. 8's printed value
K1_READINGS = ("force_law", "eq8")
#: Speeds of the k1 table [m/s] (the speed–roughness sweep's range)
K1_SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0)
#: For a PSD flat across a band: the paper's level over the band RMS, √(2π/(10^0.05 − 10^−0.05))
DEFINITION_RATIO = float(np.sqrt(2 * np.pi / (10**0.05 - 10**-0.05)))


def run(n_freq: int):
    bands = ride.third_octave_bands(1.0, 80.0)
    # a log grid that covers the outer band edges (0.89 and 89.1 Hz) and, for the Wk-weighted
    # totals, reaches well below Wk's 0.4 Hz high-pass corner
    f_hz = np.geomspace(0.05, 120.0, n_freq)
    omega = jnp.asarray(2 * np.pi * f_hz)
    omega_c = jnp.asarray(2 * np.pi * bands.center_hz)

    params = [
        heave2dof.Params.ga_urban_maglev(load, speed=SPEED, k1=k1)
        for k1 in K1_READINGS
        for load in LOADS
    ]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *params)

    def inputs_on(w):
        g = jnp.stack([roughness_psd(w, SPEED, m) for m in ROUGHNESS])  # (roughness, n)
        pad = guideway.spectra.pad_averaging(w, SPEED, PAD_LENGTH)
        return jnp.stack([g, g * pad])  # (pad option, roughness, n)

    inputs, inputs_c = inputs_on(omega), inputs_on(omega_c)

    @jax.jit
    def evaluate(batch, inputs, inputs_c):
        def one(p):
            psd = jax.vmap(jax.vmap(lambda g: carbody_acc_psd(p, omega, g)))(inputs)
            psd_c = jax.vmap(jax.vmap(lambda g: carbody_acc_psd(p, omega_c, g)))(inputs_c)
            return psd, ride.band_rms(omega, psd, bands), ride.ga_rms_at(omega_c, psd_c)

        return jax.vmap(one)(batch)

    t0 = time.perf_counter()
    psd, brms, prms = jax.block_until_ready(evaluate(batch, inputs, inputs_c))
    t_eval = time.perf_counter() - t0
    shape = (len(K1_READINGS), len(LOADS))
    psd, brms, prms = (np.asarray(x).reshape(shape + x.shape[1:]) for x in (psd, brms, prms))

    # Wk-weighted and unweighted totals per case (per-Hz PSD for ISO 2631-1), one vehicle
    psd_hz = np.asarray(ride.psd_per_hz(psd[0]))
    a_wk = np.asarray(ride.iso2631.weighted_rms(f_hz, psd_hz, "Wk"))
    wz = np.asarray(ride.sperling.wz(f_hz, psd_hz, "vertical"))

    peaks, modal = {}, {}
    for k, k1 in enumerate(K1_READINGS):
        p = params[k * len(LOADS) + LOADS.index("half")]
        H = np.asarray(heave2dof.freqresp_guideway(p, omega, outputs=("carbody_disp",))[0, 0])
        peaks[k1] = find_peaks_hz(f_hz, np.abs(H))
        lam = np.asarray(lti.poles(heave2dof.state_space(p)))
        modal[k1] = sorted(np.abs(lam[lam.imag > 0]) / (2 * np.pi))  # undamped natural freqs
    k1_table = np.asarray(
        jax.vmap(
            lambda v: jnp.stack(
                [heave2dof.Params.ga_urban_maglev(load, speed=v).k1 for load in LOADS]
            )
        )(jnp.asarray(K1_SPEEDS))
    )  # (speed, load)
    return dict(
        bands=bands,
        f_hz=f_hz,
        psd=psd,
        brms=brms,
        prms=prms,
        a_wk=a_wk,
        wz=wz,
        peaks=peaks,
        modal=modal,
        k1_table=k1_table,
        t_eval=t_eval,
        params={k1: params[k * len(LOADS) + 1] for k, k1 in enumerate(K1_READINGS)},
    )


def by_case(values):
    """``{load: {pad option: {roughness: value}}}`` from an array shaped (load, pad, roughness)."""
    return {
        load: {
            ("pad_averaged" if k else "no_pad"): {
                m: float(values[i, k, j]) for j, m in enumerate(ROUGHNESS)
            }
            for k in (0, 1)
        }
        for i, load in enumerate(LOADS)
    }


def table(values):
    """``{load: {pad option: {roughness: [band values]}}}`` from (load, pad, roughness, band)."""
    return {
        load: {
            ("pad_averaged" if k else "no_pad"): {
                m: values[i, k, j].tolist() for j, m in enumerate(ROUGHNESS)
            }
            for k in (0, 1)
        }
        for i, load in enumerate(LOADS)
    }


def iso_curves(centers):
    out = {}
    for kind, key in (("reduced_comfort", "reduced_comfort"), ("fdp", "fdp")):
        for T in (1, 8):
            out[f"{key}_{T}h"] = np.asarray(
                ride.iso2631.boundary(centers, "vertical", exposure_h=T, kind=kind)
            )
    return out


def claims(levels, iso, primary_band):
    """GA §3.4's level claims for one vehicle from its levels (load, pad, roughness, band):
    ISO margins (boundary / level, minimum over the bands; > 1 is below the boundary), the pad
    averaging's reduction in the band of the un-averaged peak, the roughness models' ratio."""
    half = LOADS.index("half")
    pl, rw = ROUGHNESS.index("power_law"), ROUGHNESS.index("random_walk")

    def margin(T, pad):
        return {
            m: float(np.min(iso[f"reduced_comfort_{T}h"] / levels[half, pad, j]))
            for j, m in enumerate(ROUGHNESS)
        }

    ratio = levels[half, 1, pl] / levels[half, 1, rw]
    return {
        "margin_iso1h_no_pad": margin(1, 0),
        "margin_iso1h": margin(1, 1),
        "margin_iso8h": margin(8, 1),
        "pad_reduction": {
            m: float(levels[half, 0, j, primary_band] / levels[half, 1, j, primary_band])
            for j, m in enumerate(ROUGHNESS)
        },
        "roughness_model_ratio": {
            "what": "power law / random walk, half-full, pad-averaged",
            "by_band": ratio.tolist(),
            "geometric_mean": float(np.exp(np.mean(np.log(ratio)))),
            "of_peaks": float(levels[half, 1, pl].max() / levels[half, 1, rw].max()),
            "primary_band": float(ratio[primary_band]),
        },
    }


def summarise(r):
    bands = r["bands"]
    centers = bands.center_hz
    iso = iso_curves(centers)
    out = {
        "speed_m_s": SPEED,
        "sigma_m": SIGMA,
        "module_length_m": MODULE_LENGTH,
        "pad_length_m": PAD_LENGTH,
        "definitions": {
            "paper_rms": "GA §3.1: a2(w) = sqrt(w * a22(w)) at the band centres, a22 in the "
            "paper's phi convention (ride.ga_rms_at): what Fig. 2 plots",
            "band_rms": "ISO 2631 1/3-octave band RMS (ride.band_rms)",
            "flat_spectrum_ratio": DEFINITION_RATIO,
        },
    }
    for k, k1 in enumerate(K1_READINGS):
        peaks = r["peaks"][k1]
        primary_hz = max(peaks)
        band = int(
            np.flatnonzero((bands.lower_hz <= primary_hz) & (primary_hz < bands.upper_hz))[0]
        )
        p = r["params"][k1]
        entry = {
            "k1_n_m": float(p.k1),
            "m1_kg": float(p.m1),
            "m2_kg": float(p.m2),
            "k2_n_m": float(p.k2),
            "c2_n_s_m": float(p.c2),
            "peak_hz": peaks,
            "modal_hz": [float(x) for x in r["modal"][k1]],
            "primary_band_hz": bands.nominal_hz[band],
            "paper_rms_m_s2": table(r["prms"][k]),
            "band_rms_m_s2": table(r["brms"][k]),
            **claims(r["prms"][k], iso, band),
            "iso_band_rms": claims(r["brms"][k], iso, band),
        }
        if k1 == "force_law":
            out.update(entry)
        else:
            out["eq8"] = entry
    # the definitions' ratio, measured: paper level / band RMS for the smooth power law without
    # pad averaging (median over the bands)
    half = LOADS.index("half")
    pl = ROUGHNESS.index("power_law")
    out["definition_ratio_measured"] = float(
        np.median(r["prms"][0, half, 0, pl] / r["brms"][0, half, 0, pl])
    )
    out["k1_by_speed"] = {
        load: {f"{v:g}": float(r["k1_table"][i, j]) for i, v in enumerate(K1_SPEEDS)}
        for j, load in enumerate(LOADS)
    }
    out["eq8_k1_n_m"] = ga.EQ8_K1
    out["sperling_wz"] = by_case(r["wz"])
    out["wk_rms_m_s2"] = by_case(r["a_wk"])
    full, empty = LOADS.index("full"), LOADS.index("empty")
    out["full_smoother_than_empty"] = bool(np.all(r["prms"][0, full] < r["prms"][0, empty]))
    out["bands"] = {
        "nominal_hz": list(bands.nominal_hz),
        "center_hz": centers.tolist(),
        "lower_hz": bands.lower_hz.tolist(),
        "upper_hz": bands.upper_hz.tolist(),
    }
    out["iso2631_vertical_m_s2"] = {k: v.tolist() for k, v in iso.items()}
    out["evaluate_s"] = r["t_eval"]
    out["n_freq"] = int(r["f_hz"].size)
    return out


NAMES = {"random_walk": "random-walk modules (eq. 2)", "power_law": "power law A/k² (eq. 3)"}
COLORS = {"random_walk": "C0", "power_law": "C3"}


def plot(r, s, path):
    plt = plotting.use_agg()
    c = r["bands"].center_hz
    half = LOADS.index("half")
    iso = s["iso2631_vertical_m_s2"]

    def draw_iso(ax, which=("1h", "8h")):
        for T, shade in (("1h", "0.15"), ("8h", "0.55")):
            if T not in which:
                continue
            for key, ls, what in (
                ("reduced_comfort", "--", "reduced comfort"),
                ("fdp", ":", "fatigue-decreased proficiency"),
            ):
                ax.loglog(
                    c,
                    iso[f"{key}_{T}"],
                    color=shade,
                    ls=ls,
                    lw=1.3,
                    label=f"ISO 2631 {what} {T[:-1]} h",
                )

    def fig2(ax, k, title):
        draw_iso(ax)
        for j, m in enumerate(ROUGHNESS):
            plotting.band_chart(
                ax, c, r["prms"][k, half, 1, j], label=f"{NAMES[m]}, pad-averaged", color=COLORS[m]
            )
            plotting.band_chart(
                ax,
                c,
                r["prms"][k, half, 0, j],
                color=COLORS[m],
                ls=":",
                alpha=0.7,
                label=f"{NAMES[m]}, no pad averaging",
            )
        ax.set_ylabel("paper's RMS acceleration √(ω·a22) [m/s²]")
        ax.set_title(title, fontsize=10)
        ax.set_ylim(1e-6, 30)

    fig, axes = plt.subplots(2, 3, figsize=(18, 12))
    k1_fl = s["k1_n_m"]
    fig2(
        axes[0, 0],
        0,
        f"One GA vehicle (k1 = {k1_fl:.3g} N/m, force law), half full, {SPEED:.0f} m/s",
    )
    fig2(axes[0, 1], 1, f"Eq. 8's k1 = {s['eq8']['k1_n_m']:.3g} N/m (GA Fig. 2's conditions)")

    ax = axes[0, 2]
    draw_iso(ax, which=("1h",))
    for j, m in enumerate(ROUGHNESS):
        plotting.band_chart(
            ax,
            c,
            r["prms"][0, half, 0, j],
            color=COLORS[m],
            label=f"{NAMES[m]}, no pad: paper's √(ω·a22)",
        )
        plotting.band_chart(
            ax,
            c,
            r["brms"][0, half, 0, j],
            color=COLORS[m],
            ls="--",
            label=f"{NAMES[m]}, no pad: ISO 1/3-octave band RMS",
        )
    ax.set_ylabel("level [m/s²]")
    ax.set_title(
        f"The two level definitions (one vehicle; flat spectrum: {DEFINITION_RATIO:.2f}×)",
        fontsize=10,
    )
    ax.set_ylim(1e-7, 30)

    ax = axes[1, 0]
    draw_iso(ax, which=("1h",))
    for i, load in enumerate(LOADS):
        for j, m in enumerate(ROUGHNESS):
            aw = s["wk_rms_m_s2"][load]["pad_averaged"][m] * 1e3
            plotting.band_chart(
                ax,
                c,
                r["prms"][0, i, 1, j],
                color=f"C{i + 4}",
                ls="-" if j == 0 else "--",
                label=f"{load}, {m.replace('_', ' ')} (a_w,Wk = {aw:.1f} mm/s²)",
            )
    ax.set_ylabel("paper's RMS acceleration √(ω·a22) [m/s²]")
    ax.set_title("Load cases (one vehicle, pad-averaged): empty, half, full", fontsize=10)
    ax.set_ylim(1e-6, 30)

    ax = axes[1, 1]
    for j, load in enumerate(LOADS):
        ax.plot(
            K1_SPEEDS,
            r["k1_table"][:, j] / 1e7,
            "o-",
            color=f"C{j + 4}",
            label=f"{load} (Halbach + LSM force law)",
        )
    ax.plot([20.0], [s["eq8_k1_n_m"] / 1e7], "k*", ms=14, label="GA eq. 8, 20 m/s (printed)")
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("primary stiffness k1 [1e7 N/m]")
    ax.set_title("k1 at the levitated gap against speed", fontsize=10)
    ax.set_ylim(0, 3.0)
    ax.grid(alpha=0.3)

    ax = axes[1, 2]
    f = r["f_hz"]
    for j, m in enumerate(ROUGHNESS):
        for k, ls in ((0, "-"), (1, ":")):
            ax.loglog(
                f,
                r["psd"][k, half, 1, j] * 2 * np.pi,
                color=COLORS[m],
                ls=ls,
                label=f"{NAMES[m]}, pad-averaged, {K1_READINGS[k]}",
            )
    for pk in s["peak_hz"]:
        ax.axvline(pk, color="0.5", lw=0.8)
        ax.annotate(
            f"{pk:.2f} Hz",
            (pk, 1.0),
            xytext=(3, 0),
            textcoords="offset points",
            rotation=90,
            fontsize=8,
            va="top",
        )
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("car-body acceleration PSD, one-sided [(m/s²)²/Hz]")
    ax.set_title("Half-full vehicle: acceleration PSD (one-vehicle resonances marked)", fontsize=10)
    ax.set_ylim(1e-9, 3.0)
    ax.grid(True, which="both", alpha=0.3)
    for ax in axes.ravel():
        if ax.get_legend_handles_labels()[0]:
            ax.legend(
                fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False
            )
    return plotting.save(fig, path)


def run_study(args) -> dict:
    """The study (``--smoke``: a coarser frequency grid): its summary."""
    r = run(n_freq=1500 if args.smoke else 6000)
    s = summarise(r)
    plot(r, s, args.out / "ga_urban_maglev_ride.png")

    print(f"GA Urban Maglev ride quality at {SPEED:.0f} m/s (half-full unless stated)")
    for key, name in (("force_law", "one vehicle"), ("eq8", "eq. 8's k1")):
        e = s if key == "force_law" else s["eq8"]
        print(
            f"  {name}: k1 = {e['k1_n_m']:.4g} N/m, m1 = {e['m1_kg']:.0f} kg, "
            f"m2 = {e['m2_kg']:.0f} kg; resonances {', '.join(f'{x:.2f}' for x in e['peak_hz'])}"
            " Hz   [paper ~0.9 and ~11 Hz]"
        )
        print(
            "    paper's level: ISO 1 h margin no pad "
            + ", ".join(f"{m} {v:.3g}" for m, v in e["margin_iso1h_no_pad"].items())
            + "; pad-averaged 1 h "
            + ", ".join(f"{v:.3g}" for v in e["margin_iso1h"].values())
            + ", 8 h "
            + ", ".join(f"{v:.3g}" for v in e["margin_iso8h"].values())
            + f"; pad reduction ({e['primary_band_hz']} Hz band) "
            + ", ".join(f"{v:.3g}x" for v in e["pad_reduction"].values())
        )
        b = e["iso_band_rms"]
        print(
            "    ISO band RMS : ISO 1 h margin no pad "
            + ", ".join(f"{m} {v:.3g}" for m, v in b["margin_iso1h_no_pad"].items())
            + "; pad-averaged 1 h "
            + ", ".join(f"{v:.3g}" for v in b["margin_iso1h"].values())
        )
    rr = s["roughness_model_ratio"]
    print(
        f"  power law / random walk (paper's level): geometric mean {rr['geometric_mean']:.1f}x, "
        f"{min(rr['by_band']):.1f}-{max(rr['by_band']):.1f}x, of the peaks "
        f"{rr['of_peaks']:.1f}x   [paper: an order of magnitude]"
    )
    print(
        f"  paper's level / band RMS (smooth spectrum): {s['definition_ratio_measured']:.3f} "
        f"(flat-spectrum value {DEFINITION_RATIO:.3f})"
    )
    print("  k1 [1e7 N/m] by speed:   " + "  ".join(f"{v:>5g}" for v in K1_SPEEDS))
    for load in LOADS:
        print(
            f"    {load:6s}                "
            + "  ".join(f"{x / 1e7:5.3f}" for x in s["k1_by_speed"][load].values())
        )
    print("  pad-averaged, random walk / power law (one vehicle):")
    print("    load    Wk a_w 0.05-120 Hz [m/s²]   Sperling Wz")
    for load in LOADS:
        w = s["wk_rms_m_s2"][load]["pad_averaged"]
        z = s["sperling_wz"][load]["pad_averaged"]
        print(
            f"    {load:6s}  {w['random_walk']:.4f} / {w['power_law']:.4f}"
            f"             {z['random_walk']:.2f} / {z['power_law']:.2f}"
        )
    print(f"  full smoother than empty in every 1-80 Hz band: {s['full_smoother_than_empty']}")
    print(f"  wrote {args.out / 'ga_urban_maglev_ride.png'} and {args.out / 'summary.json'}")
    return s


#: "an order of magnitude" (GA §3.4) read as a factor 10 within a factor 2
ORDER_OF_MAGNITUDE = (5.0, 20.0)


def level_rows(e: dict, which: str, note: str = "") -> list[study.Row]:
    """GA §3.4's level claims (and the abstract's 8 h) for one vehicle reading ``e``."""
    lo, hi = ORDER_OF_MAGNITUDE
    nopad, pad = e["margin_iso1h_no_pad"], e["margin_iso1h"]
    red = e["pad_reduction"]
    tag = f" ({which})"
    return [
        holds(
            "without pad averaging the peak is above the ISO 1 h limit" + tag,
            "above (§3.4)",
            f"margin {nopad['power_law']:.3g}× (power law), {nopad['random_walk']:.3g}× "
            "(random walk)",
            min(nopad.values()) < 1.0,
            "margin < 1 for either roughness model (paper's level, §3.1)",
            note=note,
        ),
        within(
            "pad averaging lowers the peak about 10×" + tag,
            "an order of magnitude (§3.4)",
            max(red.values()),
            lo,
            hi,
            "×",
            basis=f"10× within a factor 2, in the {e['primary_band_hz']} Hz band of the "
            "un-averaged peak",
            note=f"random walk {red['random_walk']:.3g}×, power law {red['power_law']:.3g}×",
        ),
        holds(
            "pad-averaged vehicle below the ISO 1 h reduced-comfort limit" + tag,
            "well below (§3.4)",
            f"margin {min(pad.values()):.3g}× (power law; random walk {pad['random_walk']:.3g}×)",
            min(pad.values()) > 1.0,
            "margin > 1 (paper's level)",
        ),
        holds(
            "pad-averaged vehicle meets the ISO 8 h comfort limit" + tag,
            "could meet (abstract)",
            f"margin {min(e['margin_iso8h'].values()):.3g}× (power law)",
            min(e["margin_iso8h"].values()) > 1.0,
            "margin > 1 (paper's level)",
        ),
    ]


def headline(s: dict) -> list[study.Row]:
    """The report's rows for GA Fig. 2 and §3.3–3.4 from the summary."""
    lo, hi = ORDER_OF_MAGNITUDE
    peaks = s["peak_hz"]
    eq8 = s["eq8"]
    k1_20 = s["k1_by_speed"]["half"]["20"]
    rows = [
        near("secondary resonance", "~0.9 Hz (§3.3; '~1 Hz' in §3.4)", 0.9, 0.1, peaks[0], "Hz"),
        near(
            "primary resonance (one vehicle)",
            "~11 Hz (§3.3, §3.4)",
            11.0,
            1.0,
            peaks[1],
            "Hz",
            note="k1 from the Halbach + LSM force law at 20 m/s",
        ),
        near(
            "primary resonance (eq. 8's k1)",
            "~11 Hz (§3.3, §3.4)",
            11.0,
            1.0,
            eq8["peak_hz"][1],
            "Hz",
            note="k1 = 2.728e7 N/m as printed, m1 = 4 860 kg",
        ),
        study.rel(
            "primary stiffness at 20 m/s, half full: force law vs eq. 8",
            s["eq8_k1_n_m"],
            k1_20,
            0.2,
            "N/m",
            note="eq. 8 is the magnetic spring in series with the support and track, so "
            "at most the magnetic stiffness; the force law gives less: they cannot "
            "both hold (docs/design-notes.md 'One GA vehicle')",
        ),
        *level_rows(s, "one vehicle"),
    ]
    sep = s["roughness_model_ratio"]
    rows.append(
        within(
            "the two roughness models about 10× apart",
            "an order of magnitude (§3.4)",
            sep["geometric_mean"],
            lo,
            hi,
            "×",
            basis="geometric mean over the 1–80 Hz bands of the pad-averaged power law over "
            "the random walk (paper's level), 10× within a factor 2",
            note=f"bands {min(sep['by_band']):.3g}–{max(sep['by_band']):.3g}×, of the peaks "
            f"{sep['of_peaks']:.3g}×: with eqs. 2 and 4 as printed the ratio is "
            "(x/2)/|sin(x/2)|, x = ωL/V, growing with frequency",
        )
    )
    rows += level_rows(eq8, "eq. 8's k1", note="GA Fig. 2's own conditions")
    iso = s["iso_band_rms"]
    rows += [
        holds(
            "full vehicle smoother than empty",
            "yes (§3.4)",
            fmt(s["full_smoother_than_empty"]),
            s["full_smoother_than_empty"],
            "every 1–80 Hz band (one vehicle, paper's level)",
        ),
        study.check(
            "paper's level over the ISO band RMS (smooth spectrum)",
            f"{s['definition_ratio_measured']:.3f}×",
            abs(s["definition_ratio_measured"] / DEFINITION_RATIO - 1) < 0.05,
            f"within 5 % of √(2π/(10^0.05 − 10^−0.05)) = {DEFINITION_RATIO:.3f}",
        ),
        ours_only(
            "ISO 1 h margin by ISO band RMS, no pad averaging (one vehicle)",
            min(iso["margin_iso1h_no_pad"].values()),
            "×",
        ),
        ours_only(
            "ISO 1 h margin by ISO band RMS, pad-averaged (one vehicle)",
            min(iso["margin_iso1h"].values()),
            "×",
        ),
        ours_only(
            "Wk RMS, half load, pad-averaged (random walk)",
            s["wk_rms_m_s2"]["half"]["pad_averaged"]["random_walk"],
            "m/s²",
        ),
    ]
    return rows


def main(argv=None):
    return study.main(STUDY, run_study, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
