r"""GA Urban Maglev ride quality (GA paper Fig. 2; docs/PAPERS.md §1a).

1/3-octave band RMS car-body acceleration (1–80 Hz) of the two-dof heave model at 20 m/s for the
two roughness models — the constrained random walk of 15 m modules (GA eq. 2) and its power-law
limit A/k², A = 2σ²/L (GA eqs. 3/4), σ = 3 mm — with and without pad averaging over Lp = 3.6 m
(GA eq. 7), against the ISO 2631 (1978) 1 h and 8 h boundaries; the same for the empty, half-full
and full vehicle. Also the ratio of the two roughness models' band RMS (GA §3.4: "an order of
magnitude separates them") and the ISO 1 h margin without pad averaging (GA §3.4: above the
limit). All load cases × roughness models × pad options are one batched, compiled call.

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


def run(n_freq: int):
    bands = ride.third_octave_bands(1.0, 80.0)
    # a log grid that covers the outer band edges (0.89 and 89.1 Hz) and, for the Wk-weighted
    # totals, reaches well below Wk's 0.4 Hz high-pass corner
    f_hz = np.geomspace(0.05, 120.0, n_freq)
    omega = jnp.asarray(2 * np.pi * f_hz)

    params = [heave2dof.Params.ga_urban_maglev(load) for load in LOADS]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *params)
    inputs = jnp.stack([roughness_psd(omega, SPEED, m) for m in ROUGHNESS])  # (2, n)
    pad = guideway.spectra.pad_averaging(omega, SPEED, PAD_LENGTH)
    inputs = jnp.stack([inputs, inputs * pad])  # (pad option, roughness, n)

    @jax.jit
    def evaluate(batch, inputs):
        def one_load(p):
            psd = jax.vmap(jax.vmap(lambda g: carbody_acc_psd(p, omega, g)))(inputs)
            return psd, ride.band_rms(omega, psd, bands)

        return jax.vmap(one_load)(batch)

    t0 = time.perf_counter()
    psd, brms = jax.block_until_ready(evaluate(batch, inputs))
    t_eval = time.perf_counter() - t0
    psd, brms = np.asarray(psd), np.asarray(brms)  # (load, pad, roughness, ...)

    # Wk-weighted and unweighted totals per case (per-Hz PSD for ISO 2631-1)
    psd_hz = np.asarray(ride.psd_per_hz(psd))
    a_wk = np.asarray(ride.iso2631.weighted_rms(f_hz, psd_hz, "Wk"))
    wz = np.asarray(ride.sperling.wz(f_hz, psd_hz, "vertical"))
    total = np.sqrt(np.sum(brms**2, axis=-1))  # 1–80 Hz bands

    H_disp = np.asarray(
        heave2dof.freqresp_guideway(params[1], omega, outputs=("carbody_disp",))[0, 0]
    )
    peak_hz = find_peaks_hz(f_hz, np.abs(H_disp))
    lam = np.asarray(lti.poles(heave2dof.state_space(params[1])))
    modal_hz = sorted(np.abs(lam[lam.imag > 0]) / (2 * np.pi))  # undamped natural frequencies
    return dict(
        bands=bands,
        f_hz=f_hz,
        psd=psd,
        brms=brms,
        a_wk=a_wk,
        wz=wz,
        total=total,
        peak_hz=peak_hz,
        modal_hz=modal_hz,
        t_eval=t_eval,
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


def summarise(r):
    bands, brms = r["bands"], r["brms"]
    half = LOADS.index("half")
    centers = bands.center_hz
    iso = {
        f"reduced_comfort_{T}h": np.asarray(
            ride.iso2631.boundary(centers, "vertical", exposure_h=T, kind="reduced_comfort")
        )
        for T in (1, 8)
    }
    iso.update(
        {
            f"fdp_{T}h": np.asarray(
                ride.iso2631.boundary(centers, "vertical", exposure_h=T, kind="fdp")
            )
            for T in (1, 8)
        }
    )
    primary_hz = max(r["peak_hz"])
    primary_band = int(
        np.flatnonzero((bands.lower_hz <= primary_hz) & (primary_hz < bands.upper_hz))[0]
    )
    pad_reduction = {
        m: float(brms[half, 0, j, primary_band] / brms[half, 1, j, primary_band])
        for j, m in enumerate(ROUGHNESS)
    }
    margin_1h = {
        m: float(np.min(iso["reduced_comfort_1h"] / brms[half, 1, j]))
        for j, m in enumerate(ROUGHNESS)
    }
    margin_1h_no_pad = {
        m: float(np.min(iso["reduced_comfort_1h"] / brms[half, 0, j]))
        for j, m in enumerate(ROUGHNESS)
    }
    # GA §3.4: "an order of magnitude separates" the power-law and random-walk curves of Fig. 2
    # (half-full, pad-averaged): their band-by-band ratio, its geometric mean over the 1–80 Hz
    # bands (the mean vertical distance of the two curves on the chart's log scale)
    ratio = (
        brms[half, 1, ROUGHNESS.index("power_law")] / brms[half, 1, ROUGHNESS.index("random_walk")]
    )

    def table(load_index):
        return {
            ("pad_averaged" if k else "no_pad"): {
                m: brms[load_index, k, j].tolist() for j, m in enumerate(ROUGHNESS)
            }
            for k in (0, 1)
        }

    return {
        "speed_m_s": SPEED,
        "sigma_m": SIGMA,
        "module_length_m": MODULE_LENGTH,
        "pad_length_m": PAD_LENGTH,
        "peak_hz": r["peak_hz"],
        "modal_hz": [float(x) for x in r["modal_hz"]],
        "primary_band_hz": bands.nominal_hz[primary_band],
        "pad_reduction_primary_band": pad_reduction["random_walk"],
        "pad_reduction_primary_band_by_roughness": pad_reduction,
        "iso_1h_margin": min(margin_1h.values()),
        "iso_1h_margin_by_roughness": margin_1h,
        "iso_1h_margin_without_pad_averaging": margin_1h_no_pad,
        "roughness_model_ratio": {
            "what": "power law / random walk, half-full, pad-averaged, 1/3-octave band RMS",
            "by_band": ratio.tolist(),
            "geometric_mean": float(np.exp(np.mean(np.log(ratio)))),
            "primary_band": float(ratio[primary_band]),
        },
        "sperling_wz": by_case(r["wz"]),
        "wk_rms_m_s2": by_case(r["a_wk"]),
        # the paper's comparison is of the 1–80 Hz band charts against ISO 2631 (1978)
        "full_smoother_than_empty": bool(
            np.all(brms[LOADS.index("full")] < brms[LOADS.index("empty")])
        ),
        "total_1_80hz_rms_m_s2": by_case(r["total"]),
        "bands": {
            "nominal_hz": list(bands.nominal_hz),
            "center_hz": bands.center_hz.tolist(),
            "lower_hz": bands.lower_hz.tolist(),
            "upper_hz": bands.upper_hz.tolist(),
        },
        "band_rms_m_s2": {load: table(i) for i, load in enumerate(LOADS)},
        "iso2631_vertical_m_s2": {k: v.tolist() for k, v in iso.items()},
        "evaluate_s": r["t_eval"],
        "n_freq": int(r["f_hz"].size),
    }


def plot(r, s, path):
    plt = plotting.use_agg()
    bands, brms = r["bands"], r["brms"]
    c = bands.center_hz
    half = LOADS.index("half")
    iso = s["iso2631_vertical_m_s2"]
    names = {"random_walk": "random-walk modules (eq. 2)", "power_law": "power law A/k² (eq. 3)"}
    colors = {"random_walk": "C0", "power_law": "C3"}

    def draw_iso(ax, which=("1h", "8h")):
        for T, shade in (("1h", "0.15"), ("8h", "0.55")):
            if T not in which:
                continue
            for key, ls, what in (("reduced_comfort", "--", "reduced comfort"),
                                  ("fdp", ":", "fatigue-decreased proficiency")):  # fmt: skip
                ax.loglog(c, iso[f"{key}_{T}"], color=shade, ls=ls, lw=1.3,
                          label=f"ISO 2631 {what} {T[:-1]} h")  # fmt: skip

    fig, axes = plt.subplots(1, 3, figsize=(17, 6.6))
    ax = axes[0]
    draw_iso(ax)
    for j, m in enumerate(ROUGHNESS):
        plotting.band_chart(
            ax, c, brms[half, 1, j], label=f"{names[m]}, pad-averaged", color=colors[m]
        )
        plotting.band_chart(
            ax,
            c,
            brms[half, 0, j],
            label=f"{names[m]}, no pad averaging",
            color=colors[m],
            ls=":",
            alpha=0.7,
        )
    ax.set_title(f"Half-full vehicle at {SPEED:.0f} m/s (cf. GA Fig. 2)")
    ax.set_ylim(1e-6, 30)

    ax = axes[1]
    draw_iso(ax, which=("1h",))
    for i, load in enumerate(LOADS):
        for j, m in enumerate(ROUGHNESS):
            aw = s["wk_rms_m_s2"][load]["pad_averaged"][m] * 1e3
            plotting.band_chart(
                ax,
                c,
                brms[i, 1, j],
                color=f"C{i + 4}",
                ls="-" if j == 0 else "--",
                label=f"{load}, {m.replace('_', ' ')} (a_w,Wk = {aw:.1f} mm/s²)",
            )
    ax.set_title("Load cases (pad-averaged): empty, half, full")
    ax.set_ylim(1e-6, 30)

    ax = axes[2]
    f = r["f_hz"]
    for j, m in enumerate(ROUGHNESS):
        ax.loglog(
            f, r["psd"][half, 1, j] * 2 * np.pi, color=colors[m], label=f"{names[m]}, pad-averaged"
        )
        ax.loglog(
            f,
            r["psd"][half, 0, j] * 2 * np.pi,
            color=colors[m],
            ls=":",
            alpha=0.7,
            label=f"{names[m]}, no pad averaging",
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
    ax.set_title("Half-full vehicle: acceleration PSD (resonances marked)")
    ax.set_ylim(1e-9, 3.0)
    ax.grid(True, which="both", alpha=0.3)
    for ax in axes:
        ax.legend(
            fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False
        )
    return plotting.save(fig, path)


def run_study(args) -> dict:
    """The study (``--smoke``: a coarser frequency grid): its summary."""
    r = run(n_freq=1500 if args.smoke else 6000)
    s = summarise(r)
    plot(r, s, args.out / "ga_urban_maglev_ride.png")

    print(f"GA Urban Maglev ride quality at {SPEED:.0f} m/s (half-full unless stated)")
    print(
        f"  resonance peaks (|T|)            : {', '.join(f'{x:.2f}' for x in s['peak_hz'])} Hz"
        "   [paper ~0.9 and ~11 Hz]"
    )
    print(
        f"  pad-averaging reduction, {s['primary_band_hz']} Hz band: "
        + ", ".join(
            f"{k} {v:.1f}x" for k, v in s["pad_reduction_primary_band_by_roughness"].items()
        )
        + "   [paper ~10x]"
    )
    print(
        "  ISO 1 h reduced-comfort margin   : "
        + ", ".join(f"{k} {v:.2f}" for k, v in s["iso_1h_margin_by_roughness"].items())
        + " (pad-averaged; > 1 is below the boundary)"
    )
    print(
        "  ... without pad averaging        : "
        + ", ".join(f"{k} {v:.2f}" for k, v in s["iso_1h_margin_without_pad_averaging"].items())
        + "   [paper: above the 1 h limit]"
    )
    rr = s["roughness_model_ratio"]
    print(
        f"  power law / random walk (bands)  : geometric mean {rr['geometric_mean']:.1f}x, "
        f"{min(rr['by_band']):.1f}-{max(rr['by_band']):.1f}x, primary band "
        f"{rr['primary_band']:.1f}x   [paper: an order of magnitude]"
    )
    print("  pad-averaged, random walk / power law:")
    print("    load    1-80 Hz RMS [m/s²]   Wk a_w 0.05-120 Hz [m/s²]   Sperling Wz")
    for load in LOADS:
        t = s["total_1_80hz_rms_m_s2"][load]["pad_averaged"]
        w = s["wk_rms_m_s2"][load]["pad_averaged"]
        z = s["sperling_wz"][load]["pad_averaged"]
        print(
            f"    {load:6s}  {t['random_walk']:.4f} / {t['power_law']:.4f}"
            f"      {w['random_walk']:.4f} / {w['power_law']:.4f}"
            f"             {z['random_walk']:.2f} / {z['power_law']:.2f}"
        )
    print(f"  full smoother than empty in every 1-80 Hz band: {s['full_smoother_than_empty']}")
    print(f"  wrote {args.out / 'ga_urban_maglev_ride.png'} and {args.out / 'summary.json'}")
    return s


#: "an order of magnitude" (GA §3.4) read as a factor 10 within a factor 2
ORDER_OF_MAGNITUDE = (5.0, 20.0)


def headline(s: dict) -> list[study.Row]:
    """The report's rows for GA Fig. 2 and §3.3–3.4 from the summary."""
    half = s["wk_rms_m_s2"]["half"]["pad_averaged"]["random_walk"]
    peaks = s["peak_hz"]
    nopad = s["iso_1h_margin_without_pad_averaging"]
    lo, hi = ORDER_OF_MAGNITUDE
    rows = [
        near("secondary resonance", "~0.9 Hz (§3.3; '~1 Hz' in §3.4)", 0.9, 0.1, peaks[0], "Hz"),
        near("primary resonance", "~11 Hz (§3.3, §3.4)", 11.0, 1.0, peaks[1], "Hz"),
        within(
            "pad averaging: primary-band reduction",
            "an order of magnitude",
            s["pad_reduction_primary_band"],
            lo,
            hi,
            "×",
            basis="10× within a factor 2",
        ),
        holds(
            "pad-averaged vehicle below the ISO 1 h reduced-comfort limit",
            "well below",
            f"margin {s['iso_1h_margin']:.3g}× (power law; random walk "
            f"{s['iso_1h_margin_by_roughness']['random_walk']:.3g}×)",
            s["iso_1h_margin"] > 1.0,
            "margin > 1",
        ),
        holds(
            "without pad averaging the peak is above the ISO 1 h limit",
            "above (§3.4)",
            f"{nopad['power_law']:.3g}× (power law), {nopad['random_walk']:.3g}× (random walk) "
            "below",
            min(nopad.values()) < 1.0,
            "margin < 1 for either roughness model",
        ),
    ]
    sep = s.get("roughness_model_ratio")
    if sep is not None:
        rows.append(
            within(
                "power law over random walk, pad-averaged band RMS",
                "an order of magnitude apart (§3.4)",
                sep["geometric_mean"],
                lo,
                hi,
                "×",
                basis="geometric mean over the 1–80 Hz bands, 10× within a factor 2",
            )
        )
        rows[-1].ours += (
            f" (bands {min(sep['by_band']):.3g}–{max(sep['by_band']):.3g}×, "
            f"primary band {sep['primary_band']:.3g}×)"
        )
    rows += [
        holds(
            "full vehicle smoother than empty",
            "yes",
            fmt(s["full_smoother_than_empty"]),
            s["full_smoother_than_empty"],
            "every 1–80 Hz band",
        ),
        ours_only("Wk RMS, half load, pad-averaged (random walk)", half, "m/s²"),
    ]
    return rows


def main(argv=None):
    return study.main(STUDY, run_study, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
