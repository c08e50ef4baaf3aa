r"""Transrapid train over elastic girders beside the rigid ones: the first bending modes, the
magnet- and pole-period amplitudes of the foundation loads, the joint (bearing) forces of the
validation case, the bearing-stiffness trend and the section-load and girder-inertia studies
(Hägele & Dignath 2008 §5.1, §5.3, §5.4, Figs. 9–11; docs/PAPERS.md §3; design notes:
docs/transrapid-elastic-girders.md).

1. Modes of one girder on its two bearings (``guideway.elastic.ElasticGirders.transrapid``:
   EI = 5.95e9 N·m², μ = 35 t / 9.3 m, the rigid model's bearings): the first bending mode
   against the paper's 20–30 Hz (§5.3; §2.2.2: "about 30 Hz"), and the stiff-girder limit
   (EI = 1e13 N·m²) against the rigid model's 63 / 100 Hz.
2. Passes with both girder models (one batched ``vmap`` call per model; the elastic one at
   rtol 1e-5, ``ELASTIC_TOL``), at 100 km/h (smoke) or 80/100/120 km/h: band RMS (ideal FFT
   band-pass ±10 % around v/λ, ``transrapid_vertical.band_rms``) of the foundation force and
   torque at the magnet (λ = 3.1 m) and pole (0.258 m) periods and at the magnet period's
   harmonic nearest each model's heave mode.
3. Validation case (§5.1, Figs. 9–11): the middle girder's incoming (rear) and outgoing
   (front) joint forces at 100 km/h, raw and band-filtered at the magnet and pole periods; the
   peak bearing compression against the paper's "in the range of 50 µm for the full vehicle
   weight"; the vehicle's motion frozen (magnet law c, d → 0: the magnets' nominal forces only)
   against the coupled pass (§5.1: the vehicle's motion has no significant influence on the
   joint forces).
4. §5.4 parameter studies at 100 km/h, one parameter at a time (the others at their nominal
   values): the bearing stiffness ×0.5 (and ×2; also at 80 and 120 km/h in the full run) with
   the damping kept, for both models — against "the softer spring leads to slightly larger
   amplitudes at frequencies corresponding to the pole periods"; the middle-section load
   (60 t → 54 / 66 t through the car body) and the girder mass and inertia (×0.8 / ×1.2, the
   bearings kept) — against "an important influence".

The paper's stiffness comparison keeps "the same deflection" by a pretension in the springs.
In a linear spring–damper bearing a pretension is a constant force that keeps the girder at the
same height: it changes no band amplitude (checked on the nominal pass's bearing force) — the
summary's ``stiffness_trend`` states what each model gives and why.

Writes ``transrapid_elastic_modes.png``, ``transrapid_elastic_validation.png``,
``transrapid_elastic_spectra.png``, ``transrapid_elastic_parameters.png`` and ``summary.json``
to ``--out`` (default ``results/transrapid_elastic_girders/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import plotting, study
from maglev_jax.guideway import beams, elastic, girders
from maglev_jax.models import transrapid_vertical as tv

N_SAVE = 4096
SPEED_KMH = 100.0
#: (name, speed [km/h], bearing stiffness ×, middle-section load ×, girder mass ×, magnet law ×)
CASES = (
    ("nominal", 100.0, 1.0, 1.0, 1.0, 1.0),
    ("k×0.5", 100.0, 0.5, 1.0, 1.0, 1.0),
    ("k×2", 100.0, 2.0, 1.0, 1.0, 1.0),
    ("section 54 t", 100.0, 1.0, 0.9, 1.0, 1.0),
    ("section 66 t", 100.0, 1.0, 1.1, 1.0, 1.0),
    ("girder mass ×0.8", 100.0, 1.0, 1.0, 0.8, 1.0),
    ("girder mass ×1.2", 100.0, 1.0, 1.0, 1.2, 1.0),
    ("vehicle frozen", 100.0, 1.0, 1.0, 1.0, 1e-9),
    ("nominal 80", 80.0, 1.0, 1.0, 1.0, 1.0),
    ("k×0.5 80", 80.0, 0.5, 1.0, 1.0, 1.0),
    ("nominal 120", 120.0, 1.0, 1.0, 1.0, 1.0),
    ("k×0.5 120", 120.0, 0.5, 1.0, 1.0, 1.0),
)
SMOKE_CASES = ("nominal", "k×0.5", "section 66 t", "girder mass ×1.2", "vehicle frozen")
BANDS = ("magnet", "pole", "magnet_harmonic")
STIFF_EI = 1e13  # [N·m²]: the rigid limit
COMPRESSION_BAND_UM = (37.5, 62.5)  # "in the range of 50 µm": ±25 %
FROZEN_TOL = 0.10  # "no significant influence": band amplitudes within 10 %
ELASTICITY_MIN = 0.5  # "an important influence": |Δln A / Δln p| ≥ 0.5 for some amplitude
#: (rtol, atol) of the elastic-girder passes (the rigid ones keep ``transrapid_vertical.run``'s
#: 1e-6, 1e-12): the nominal 100 km/h pass's band amplitudes, bearing compression and bearing
#: force RMS agree with a rtol 1e-8 pass to 2.3e-7 relative (1e-6: 1.1e-7) in 26 359 steps
#: against 43 189 (tests/test_study_transrapid_elastic_girders.py, docs/performance.md)
ELASTIC_TOL = (1e-5, 1e-11)

STUDY = study.Study("transrapid_elastic_girders", paper="transrapid", kind="reproduction",
                    order=2)  # fmt: skip


def models(p):
    """The rigid (preset) and the elastic girder models with the same bearings."""
    ge = elastic.ElasticGirders.transrapid(full_load=3 * p.nominal_magnet_force)
    return {"rigid": p, "elastic": p.replace(girders=ge)}


def _case_params(p, kf, sf, gf, cf):
    """``p`` with the bearing stiffness ×kf (damping kept), the middle section's mass changed by
    (sf − 1)·60 t through the car body (inertia scaled with it), the girder mass ×gf (and its
    inertia) and the magnet law ×cf."""
    g = p.girders
    if isinstance(g, elastic.ElasticGirders):
        g = g.replace(bearing_stiffness=g.bearing_stiffness * kf,
                      mass_per_length=g.mass_per_length * gf)  # fmt: skip
    else:
        g = g.replace(bearing_stiffness=g.bearing_stiffness * kf, mass=g.mass * gf,
                      pitch_inertia=g.pitch_inertia * gf)  # fmt: skip
    m_new = p.m_carbody + (sf - 1.0) * p.middle_section_mass
    return p.replace(girders=g, m_carbody=m_new, I_carbody=p.I_carbody * m_new / p.m_carbody,
                     c_magnet=p.c_magnet * cf, d_magnet=p.d_magnet * cf)  # fmt: skip


def batch(p, cases, tol=None):
    """Every case of ``cases`` for the girder model of ``p`` in one vmapped call, at ``tol`` =
    (rtol, atol) (``None``: ``transrapid_vertical.run``'s defaults); numpy out."""
    kw = {} if tol is None else {"rtol": tol[0], "atol": tol[1]}

    def one(v, kf, sf, gf, cf):
        q = _case_params(p, kf, sf, gf, cf)
        tr = tv.run(q, tv.crossing(q, v), n_save=N_SAVE, throw=False, **kw)
        amps = tv.vibration_amplitudes(q, tr, v)
        o = tr.outputs
        keep = {
            "bearing": o["bearing_forces"][:, 1, :],  # middle girder: incoming (rear), outgoing
            "force": o["foundation_force"][:, 0],
            "torque": o["foundation_torque"][:, 0],
            "compression": -jnp.min(o["bearing_deflection"][:, 1, :], axis=0),
        }
        return tr.ts, amps, keep, tr.ok, tr.stats["num_steps"]

    cols = [jnp.asarray([c[i] for c in cases]) for i in range(1, 6)]
    cols[0] = cols[0] / 3.6
    t0 = time.perf_counter()
    out = jax.block_until_ready(jax.jit(jax.vmap(one))(*cols))
    elapsed = time.perf_counter() - t0
    ts, amps, keep, ok, steps = jax.tree.map(np.asarray, out)
    return ts, amps, keep, ok, steps, elapsed


def band_pass(t, x, f_lo, f_hi):
    """``x`` through an ideal FFT band-pass [f_lo, f_hi] [Hz] (mean removed), same unit."""
    X = np.fft.rfft(x - x.mean())
    f = np.fft.rfftfreq(x.size, t[1] - t[0])
    return np.fft.irfft(np.where((f >= f_lo) & (f <= f_hi), X, 0.0), n=x.size)


def band_amp(t, x, f0, band=0.1):
    """Band RMS [unit of x] of ``x`` within ±band around f0 [Hz] (``tv.band_rms``)."""
    fs = (t.size - 1) / (t[-1] - t[0])
    return float(tv.band_rms(jnp.asarray(x), fs, (1 - band) * f0, (1 + band) * f0))


def modes_table(p, ge):
    """The elastic girder's modes and the stiff limit against the rigid model."""
    f = np.asarray(elastic.natural_frequencies_hz(ge))
    stiff = elastic.ElasticGirders.transrapid(full_load=3 * p.nominal_magnet_force,
                                              EI=STIFF_EI, n_modes=2)  # fmt: skip
    e = float(0.5 * ge.length - ge.bearing_offset)
    span = float(2 * ge.bearing_offset)
    pin = ("free", "pin", "pin", "free")
    pinned = beams.modes(beams.Beam([e, span, e], ge.EI, ge.mass_per_length, pin), 1)
    zeta = np.diag(np.asarray(ge.modal_damping)) / (2 * np.asarray(ge.omega))
    return {
        "frequencies_hz": f.tolist(),
        "effective_mass_fraction": np.asarray(ge.effective_mass_fraction).tolist(),
        "damping_ratio_diagonal": zeta.tolist(),
        "bending_hz": float(f[0]),
        "bending_pinned_hz": float(pinned.frequencies_hz[0]),
        "EI_N_m2": float(ge.EI),
        "mass_per_length_kg_per_m": float(ge.mass_per_length),
        "structural_damping_ratio": float(ge.structural_damping_ratio),
        "n_modes": ge.n_modes,
        "stiff_limit_hz": np.asarray(elastic.natural_frequencies_hz(stiff)).tolist(),
        "rigid_hz": np.asarray(girders.rigid_natural_frequencies_hz(p.girders)).tolist(),
    }


def _amps_row(amps, i):
    out = {}
    for band in BANDS:
        out[f"force_{band}_N"] = float(amps[f"force_{band}"][i])
        out[f"torque_{band}_Nm"] = float(amps[f"torque_{band}"][i])
        out[f"heave_{band}_m"] = float(amps[f"heave_{band}"][i])
        out[f"pitch_{band}_rad"] = float(amps[f"pitch_{band}"][i])
    return out


def nearest_modes(f_exc, f_modes):
    """The mode frequencies [Hz] just below and above ``f_exc`` [Hz] (None beyond the set)."""
    below = [f for f in f_modes if f <= f_exc]
    above = [f for f in f_modes if f > f_exc]
    return (max(below) if below else None, min(above) if above else None)


def stiffness_trend(res, freqs, lams):
    """Each model's pole- and magnet-period amplitude change for k×0.5 (and ×2) against the
    nominal bearing, per speed, and the explanation (the mode frequencies around v/τ_p)."""
    out = {"paper": "§5.4: the softer spring (with a pretension for the same deflection) gives "
                    "slightly larger amplitudes at the pole periods"}  # fmt: skip
    keys = ("force_pole_N", "torque_pole_Nm", "heave_pole_m", "pitch_pole_rad",
            "force_magnet_N", "torque_magnet_Nm")  # fmt: skip
    for model, r in res.items():
        rows = {}
        for name, a in r["amplitudes"].items():
            kf = r["cases"][name][2]
            if kf == 1.0:
                continue
            speed = r["cases"][name][1]
            nom = next(n for n, c in r["cases"].items() if c[1] == speed and c[2:] == (1.0,) * 4)
            b = r["amplitudes"][nom]
            f_pole = speed / 3.6 / lams["pole"]
            rows[name] = {
                "speed_kmh": speed,
                "stiffness_factor": kf,
                "pole_hz": f_pole,
                "modes_nominal_hz": freqs[model]["1"],
                "modes_hz": freqs[model][f"{kf:g}"],
                "around_pole_nominal_hz": nearest_modes(f_pole, freqs[model]["1"]),
                "around_pole_hz": nearest_modes(f_pole, freqs[model][f"{kf:g}"]),
                "nominal": {k: b[k] for k in keys},
                "changed": {k: a[k] for k in keys},
                "change": {k: a[k] / b[k] - 1.0 for k in keys},
            }
        out[model] = rows
    return out


def pretension_check(t, fb, f_pole, f_mag):
    """Band amplitudes [N] of a bearing force with and without a constant pretension (a linear
    bearing's pretension adds a constant): their largest relative difference [-]."""
    pre = 0.5 * float(np.max(fb))
    diffs = [abs(band_amp(t, fb + pre, f) / band_amp(t, fb, f) - 1.0) for f in (f_pole, f_mag)]
    return float(max(diffs))


def parameter_study(res, base="nominal"):
    """§5.4 section load and girder mass: relative amplitude changes and elasticities."""
    keys = ("force_magnet_N", "torque_magnet_Nm", "force_pole_N", "torque_pole_Nm",
            "force_magnet_harmonic_N", "torque_magnet_harmonic_Nm")  # fmt: skip
    out = {}
    for model, r in res.items():
        b = r["amplitudes"][base]
        rows = {}
        for name, a in r["amplitudes"].items():
            c = r["cases"][name]
            if name == base or c[1] != SPEED_KMH or c[2] != 1.0 or c[5] != 1.0:
                continue
            factor = c[3] if c[3] != 1.0 else c[4]
            what = "section_load" if c[3] != 1.0 else "girder_mass"
            change = {k: a[k] / b[k] - 1.0 for k in keys}
            rows[name] = {
                "parameter": what,
                "factor": factor,
                "change": change,
                "elasticity": {k: float(np.log(a[k] / b[k]) / np.log(factor)) for k in keys},
            }
        out[model] = rows
    return out


# ---------------------------------------------------------------------------------------------
# figures


def plot_modes(plt, p, ge, path):
    s = np.linspace(0.0, 9.3, 400)
    psi, _ = (np.asarray(a) for a in elastic.shapes(ge, s))
    f = np.asarray(elastic.natural_frequencies_hz(ge))
    fig, ax = plt.subplots(figsize=(10, 4.8))
    for j in range(ge.n_modes):
        y = psi[:, j] / np.max(np.abs(psi[:, j]))
        ax.plot(s, y + 2.2 * j, lw=1.2)
        ax.text(9.45, 2.2 * j, f"{f[j]:.1f} Hz", va="center", fontsize=8)
    for xb in (0.5 * 9.3 - 4.25, 0.5 * 9.3 + 4.25):
        ax.axvline(xb, color="k", lw=0.6, ls="--")
    fr = np.asarray(girders.rigid_natural_frequencies_hz(p.girders))
    ax.set_title(f"Elastic 9.3 m girder on its bearings (dashed), EI = {float(ge.EI):.3g} N·m²: "
                 f"modes (rigid: {fr[0]:.1f} / {fr[1]:.1f} Hz)", fontsize=10)  # fmt: skip
    ax.set_xlabel("position along the girder [m]")
    ax.set_ylabel("normalised shape (offset per mode)")
    ax.set_xlim(0, 10.6)
    ax.set_yticks([])
    return plotting.save(fig, path)


def plot_validation(plt, res, lams, path):
    fig, axes = plt.subplots(3, 2, figsize=(12, 8.5), sharex=True)
    v = SPEED_KMH / 3.6
    for model, r in res.items():
        i = list(r["cases"]).index("nominal")
        t = r["ts"][i]
        for col, side in enumerate(("incoming (rear)", "outgoing (front)")):
            fb = r["keep"]["bearing"][i][:, col]
            axes[0, col].plot(t, fb / 1e3, lw=0.8, label=model)
            for row, name in ((1, "magnet"), (2, "pole")):
                f0 = v / lams[name]
                axes[row, col].plot(t, band_pass(t, fb, 0.9 * f0, 1.1 * f0), lw=0.6, label=model)
            axes[0, col].set_title(f"middle girder, {side} joint, 100 km/h (Fig. 9)", fontsize=9)
    for col in range(2):
        axes[0, col].set_ylabel("bearing force [kN]")
        axes[1, col].set_ylabel("magnet band [N] (Fig. 10)")
        axes[2, col].set_ylabel("pole band [N] (Fig. 11)")
        axes[2, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    return plotting.save(fig, path)


def plot_spectra(plt, res, freqs, lams, path):
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    v = SPEED_KMH / 3.6
    for model, r in res.items():
        i = list(r["cases"]).index("nominal")
        t = r["ts"][i]
        for ax, key in zip(axes, ("force", "torque"), strict=True):
            x = r["keep"][key][i]
            x = x - np.polyval(np.polyfit(t, x, 1), t)
            w = np.hanning(x.size)
            f = np.fft.rfftfreq(x.size, t[1] - t[0])
            ax.semilogy(f, 2 * np.abs(np.fft.rfft(x * w)) / w.sum(), lw=0.8, label=model)
    for ax in axes:
        for name, ls in (("magnet", "--"), ("pole", "-.")):
            ax.axvline(v / lams[name], color="k", ls=ls, lw=0.7)
        for model, c in (("rigid", "C0"), ("elastic", "C1")):
            for fm in freqs[model]["1"]:
                ax.axvline(fm, color=c, lw=1.0, alpha=0.35)
        ax.set_xlim(0, 350)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("foundation force [N]")
    axes[1].set_ylabel("foundation torque [N·m]")
    axes[1].set_xlabel("frequency [Hz]  (-- magnet, -. pole period; faint: each model's modes)")
    axes[0].set_title("Foundation loads at 100 km/h: rigid and elastic girders")
    return plotting.save(fig, path)


def plot_parameters(plt, trend, params, path):
    labels, rigid, elast = [], [], []
    keys = ("force_pole_N", "torque_pole_Nm", "force_magnet_N", "torque_magnet_Nm")
    for source, at_speed in ((trend, True), (params, False)):
        for model_rows, store in ((source["rigid"], rigid), (source["elastic"], elast)):
            for name, r in model_rows.items():
                if at_speed and r["speed_kmh"] != SPEED_KMH:
                    continue
                store.append([100 * r["change"][k] for k in keys])
                if store is rigid:
                    labels.append(name)
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    y = np.arange(len(labels))
    names = ("force, pole", "torque, pole", "force, magnet", "torque, magnet")
    for ax, data, title in ((axes[0], rigid, "rigid girders"), (axes[1], elast, "elastic")):
        data = np.asarray(data)
        for j in range(4):
            ax.barh(y + 0.2 * (j - 1.5), data[:, j], height=0.2, label=names[j])
        ax.axvline(0, color="k", lw=0.6)
        ax.set_xscale("symlog", linthresh=10)
        ticks = [-80, -40, -20, -10, -5, 0, 5, 10, 20, 40, 80]
        ax.set_xticks(ticks, [f"{t:+d}" if t else "0" for t in ticks])
        ax.set_xlim(-100, 100)
        ax.set_title(f"{title}: amplitude change at 100 km/h (§5.4)", fontsize=10)
        ax.set_xlabel("change against the nominal design [%]")
        ax.grid(alpha=0.3)
    axes[0].set_yticks(y, labels)
    axes[0].legend(fontsize=7)
    return plotting.save(fig, path)


# ---------------------------------------------------------------------------------------------


def run(args) -> dict:
    """The study (``--smoke``: 100 km/h only, five cases per model, for tests)."""
    p = tv.Params.transrapid()
    mods = models(p)
    mt = modes_table(p, mods["elastic"].girders)
    names = SMOKE_CASES if args.smoke else tuple(c[0] for c in CASES)
    cases = [c for c in CASES if c[0] in names]
    lams = {"magnet": float(p.tables.length), "pole": float(p.tables.pole_pitch)}
    res, timing = {}, {}
    for model, q in mods.items():
        ts, amps, keep, ok, steps, elapsed = batch(q, cases, ELASTIC_TOL if model == "elastic"
                                                   else None)  # fmt: skip
        res[model] = {
            "cases": {c[0]: c for c in cases},
            "ts": ts,
            "keep": keep,
            "ok": ok,
            "steps": steps,
            "amplitudes": {c[0]: _amps_row(amps, i) for i, c in enumerate(cases)},
        }
        timing[model] = elapsed
        print(f"  {model}: {len(cases)} passes in one batched call, {elapsed:.1f} s (with "
              f"compile), steps {int(steps.min())}–{int(steps.max())}")  # fmt: skip
    # mode frequencies of each model for the nominal, softer and stiffer bearings
    freqs = {}
    for model, q in mods.items():
        freqs[model] = {}
        for kf in (0.5, 1.0, 2.0):
            g = q.girders.replace(bearing_stiffness=q.girders.bearing_stiffness * kf)
            f = (elastic.natural_frequencies_hz(g) if model == "elastic"
                 else girders.rigid_natural_frequencies_hz(g))  # fmt: skip
            freqs[model][f"{kf:g}"] = [float(x) for x in np.asarray(f)]
    trend = stiffness_trend(res, freqs, lams)
    params = parameter_study(res)
    # validation case: joint forces at 100 km/h
    v = SPEED_KMH / 3.6
    f_mag, f_pole = v / lams["magnet"], v / lams["pole"]
    validation = {}
    for model, r in res.items():
        i = list(r["cases"]).index("nominal")
        t = r["ts"][i]
        d = {"compression_peak_um": (1e6 * r["keep"]["compression"][i]).tolist()}
        for col, side in enumerate(("incoming", "outgoing")):
            fb = r["keep"]["bearing"][i][:, col]
            d[f"{side}_max_N"] = float(fb.max())
            d[f"{side}_min_N"] = float(fb.min())
            for band, f0 in (("magnet", f_mag), ("pole", f_pole)):
                d[f"{side}_{band}_rms_N"] = band_amp(t, fb, f0)
                d[f"{side}_{band}_peak_N"] = float(np.max(np.abs(
                    band_pass(t, fb, 0.9 * f0, 1.1 * f0))))  # fmt: skip
        d["pretension_band_change"] = pretension_check(t, r["keep"]["bearing"][i][:, 0],
                                                       f_pole, f_mag)  # fmt: skip
        if "vehicle frozen" in r["cases"]:
            j = list(r["cases"]).index("vehicle frozen")
            ch = {}
            for col, side in enumerate(("incoming", "outgoing")):
                for band, f0 in (("magnet", f_mag), ("pole", f_pole)):
                    a = band_amp(t, r["keep"]["bearing"][i][:, col], f0)
                    b = band_amp(r["ts"][j], r["keep"]["bearing"][j][:, col], f0)
                    ch[f"{side}_{band}"] = b / a - 1.0
            d["frozen_vehicle_change"] = ch
        validation[model] = d

    def amplitudes(model):
        r = res[model]
        by_speed = {f"{c[1]:g}": r["amplitudes"][n] for n, c in r["cases"].items()
                    if c[2:] == (1.0,) * 4}  # fmt: skip
        return {"speed_kmh": SPEED_KMH, **r["amplitudes"]["nominal"], "by_speed": by_speed}

    F0, M0 = (float(x) for x in tv.reference_loads(p))
    s = {
        "bending_hz": mt["bending_hz"],
        "modes": mt,
        "stiffness_trend": trend,
        "magnet_amplitudes_rigid": amplitudes("rigid"),
        "magnet_amplitudes_elastic": amplitudes("elastic"),
        "validation": validation,
        "parameter_study": params,
        "mode_frequencies_by_stiffness_hz": freqs,
        "cases": {m: list(r["cases"]) for m, r in res.items()},
        "solver_ok": bool(all(np.all(r["ok"]) for r in res.values())),
        "batch_time_s": timing,
        "F0_N": F0,
        "M0_Nm": M0,
        "excitation_hz": {"magnet": f_mag, "pole": f_pole},
        "amplitude_measure": "band RMS over the pass, ideal FFT band-pass ±10 % around v/λ "
        "(transrapid_vertical.band_rms); foundation under joint 1",
    }
    plt = plotting.use_agg()
    paths = [
        plot_modes(plt, p, mods["elastic"].girders, args.out / "transrapid_elastic_modes.png"),
        plot_validation(plt, res, lams, args.out / "transrapid_elastic_validation.png"),
        plot_spectra(plt, res, freqs, lams, args.out / "transrapid_elastic_spectra.png"),
        plot_parameters(plt, trend, params, args.out / "transrapid_elastic_parameters.png"),
    ]
    _print(s)
    print(f"  wrote {', '.join(str(x) for x in paths)} and {args.out / 'summary.json'}")
    return s


def _print(s):
    m = s["modes"]
    print(f"  elastic girder modes [Hz]: {', '.join(f'{f:.1f}' for f in m['frequencies_hz'])}"
          f" (pinned at the bearings: {m['bending_pinned_hz']:.1f}); stiff limit "
          f"{m['stiff_limit_hz'][0]:.2f} / {m['stiff_limit_hz'][1]:.2f} Hz, rigid "
          f"{m['rigid_hz'][0]:.2f} / {m['rigid_hz'][1]:.2f}")  # fmt: skip
    print("  band RMS at 100 km/h            rigid        elastic")
    for k in ("force_magnet_N", "torque_magnet_Nm", "force_pole_N", "torque_pole_Nm",
              "force_magnet_harmonic_N", "torque_magnet_harmonic_Nm"):  # fmt: skip
        print(f"    {k:28s} {s['magnet_amplitudes_rigid'][k]:10.4g}   "
              f"{s['magnet_amplitudes_elastic'][k]:10.4g}")  # fmt: skip
    for model in ("rigid", "elastic"):
        for name, r in s["stiffness_trend"][model].items():
            c = r["change"]
            print(f"  {model} {name} ({r['speed_kmh']:g} km/h): pole force "
                  f"{r['nominal']['force_pole_N']:.3g} → {r['changed']['force_pole_N']:.3g} N "
                  f"({100 * c['force_pole_N']:+.0f} %), torque {100 * c['torque_pole_Nm']:+.0f} %,"
                  f" heave {100 * c['heave_pole_m']:+.0f} %, pitch {100 * c['pitch_pole_rad']:+.0f}"
                  f" %; modes around v/τ_p = {r['pole_hz']:.0f} Hz: "
                  f"{r['around_pole_nominal_hz']} → {r['around_pole_hz']}")  # fmt: skip
        for name, r in s["parameter_study"][model].items():
            print(f"  {model} {name}: " + ", ".join(f"{k} {100 * v:+.1f} %"
                                                   for k, v in r["change"].items()))  # fmt: skip
        val = s["validation"][model]
        print(
            f"  {model} validation: compression peak {val['compression_peak_um']} µm; joint "
            + ", ".join(f"{k} {v:.3g}" for k, v in val.items() if k.endswith("_rms_N"))
        )
        if "frozen_vehicle_change" in val:
            print(
                f"  {model} vehicle frozen: "
                + ", ".join(
                    f"{k} {100 * v:+.1f} %" for k, v in val["frozen_vehicle_change"].items()
                )
            )


# ---------------------------------------------------------------------------------------------
# headline rows

_EI_NOTE = ("the girder's bending stiffness EI = 5.95e9 N·m² (E = 35 GPa, I = 0.17 m⁴; the "
            "paper gives no section) was chosen to put the first mode inside 20–30 Hz "
            "(guideway.elastic, docs/transrapid-elastic-girders.md)")  # fmt: skip


def _where(f_exc, around):
    lo, hi = around
    parts = []
    if lo is not None:
        parts.append(f"{f_exc / lo:.2f}× the mode at {lo:.0f} Hz")
    if hi is not None:
        parts.append(f"{f_exc / hi:.2f}× the one at {hi:.0f} Hz")
    return " and ".join(parts)


def _why(model, r):
    """Where the pole excitation sits against the girder modes, nominal and changed bearing."""
    f = r["pole_hz"]
    return (
        f"{model}: v/τ_p = {f:.0f} Hz is {_where(f, r['around_pole_nominal_hz'])}; with "
        f"k×{r['stiffness_factor']:g} {_where(f, r['around_pole_hz'])}"
    )


def headline(s: dict) -> list[study.Row]:
    """The bending frequency (calibrated), the stiff limit, the rigid/elastic amplitude rows,
    the §5.4 stiffness trend per model, the §5.1 validation rows and the §5.4 section-load and
    girder-inertia rows."""
    m = s["modes"]
    rows = [
        study.within(
            "elastic girder: first bending mode on its bearings",
            "about 20–30 Hz (§5.3; §2.2.2: about 30 Hz)",
            s["bending_hz"],
            20.0,
            30.0,
            "Hz",
            basis="the paper's range",
            kind=study.CALIBRATED,
            note=_EI_NOTE,
        ),  # fmt: skip
    ]
    if "stiff_limit_hz" in m:
        err = max(abs(a / b - 1.0) for a, b in zip(m["stiff_limit_hz"], m["rigid_hz"],
                                                   strict=True))  # fmt: skip
        rows.append(study.check(
            "elastic girder, EI → 1e13 N·m²: rigid heave and pitch",
            f"{m['stiff_limit_hz'][0]:.2f} / {m['stiff_limit_hz'][1]:.2f} Hz (rigid "
            f"{m['rigid_hz'][0]:.2f} / {m['rigid_hz'][1]:.2f}), {err:.2%} off",
            err <= 2e-3, "within 0.2 %"))  # fmt: skip
    ra, ea = s["magnet_amplitudes_rigid"], s["magnet_amplitudes_elastic"]
    for key, what, unit in (("force_magnet_N", "foundation force, magnet period", "N"),
                            ("torque_magnet_Nm", "foundation torque, magnet period", "N·m"),
                            ("force_pole_N", "foundation force, pole period", "N"),
                            ("torque_pole_Nm", "foundation torque, pole period", "N·m"),
                            ("force_magnet_harmonic_N", "foundation force, magnet harmonic "
                             "nearest the heave mode", "N")):  # fmt: skip
        rows.append(study.ours_only(
            f"{what}, 100 km/h (band RMS): rigid / elastic",
            f"{ra[key]:.3g} / {ea[key]:.3g} {unit} (×{ea[key] / ra[key]:.2f})"))  # fmt: skip
    trend = s["stiffness_trend"]
    val = s.get("validation", {})
    for model in ("rigid", "elastic"):
        for r in trend.get(model, {}).values():
            if r["stiffness_factor"] >= 1.0 or r["speed_kmh"] != SPEED_KMH:
                c = r["change"]
                rows.append(study.ours_only(
                    f"{model} girders, bearing k×{r['stiffness_factor']:g} at "
                    f"{r['speed_kmh']:g} km/h: pole-period amplitude changes",
                    f"force {c['force_pole_N']:+.0%}, torque {c['torque_pole_Nm']:+.0%}, girder "
                    f"heave {c['heave_pole_m']:+.0%}, pitch {c['pitch_pole_rad']:+.0%}",
                    note=_why(model, r)))  # fmt: skip
                continue
            c = r["change"]
            pre = val.get(model, {}).get("pretension_band_change")
            pre_txt = "" if pre is None else f"; a pretension changes the bands by {pre:.0e}"
            rows.append(study.holds(
                f"{model} girders, softer bearing (k×{r['stiffness_factor']:g}, same deflection):"
                " pole-period amplitudes",
                "slightly larger (§5.4)",
                f"force {r['nominal']['force_pole_N']:.3g} → {r['changed']['force_pole_N']:.3g} N"
                f" ({c['force_pole_N']:+.0%}), torque {c['torque_pole_Nm']:+.0%}; girder heave "
                f"{c['heave_pole_m']:+.0%}, pitch {c['pitch_pole_rad']:+.0%}{pre_txt}",
                all(0.0 < c[k] <= 0.5 for k in ("force_pole_N", "torque_pole_Nm")),
                "force and torque larger, by at most 50 %",
                note=_why(model, r) + "; a linear bearing's pretension only adds a constant "
                "force (the girder keeps its height), so it cannot explain the trend"))  # fmt: skip
    lo, hi = COMPRESSION_BAND_UM
    for model, d in val.items():
        rows.append(study.within(
            f"{model} girders: peak bearing compression in a pass, 100 km/h",
            "in the range of 50 µm for the full vehicle weight (§5.1)",
            max(d["compression_peak_um"]), lo, hi, "µm", basis="±25 %",
            note="the bearing stiffness was set from §2.2.2's 40 µm under the middle section "
            "(not from this number)"))  # fmt: skip
        if "frozen_vehicle_change" in d:
            worst = max(abs(x) for x in d["frozen_vehicle_change"].values())
            rows.append(study.holds(
                f"{model} girders: joint forces with the vehicle's motion frozen",
                "the vehicle's motion has no significant influence (§5.1)",
                f"magnet/pole band RMS of the incoming/outgoing joints change by at most "
                f"{worst:.1%}", worst <= FROZEN_TOL, f"within {FROZEN_TOL:.0%}"))  # fmt: skip
        for side in ("incoming", "outgoing"):
            rows.append(study.ours_only(
                f"{model} girders: {side} joint force band RMS, magnet / pole period",
                f"{d[f'{side}_magnet_rms_N']:.3g} / {d[f'{side}_pole_rms_N']:.3g} N",
                paper="Figs. 10–11 (no numbers)"))  # fmt: skip
    for model, prow in s.get("parameter_study", {}).items():
        for r in prow.values():
            el = r["elasticity"]
            best = max(el, key=lambda k: abs(el[k]))
            what = {"section_load": "middle-section load", "girder_mass": "girder mass and "
                    "inertia"}[r["parameter"]]  # fmt: skip
            rows.append(study.holds(
                f"{model} girders, {what} ×{r['factor']:g}: foundation-load amplitudes",
                "an important influence (§5.4)",
                ", ".join(f"{k.rsplit('_', 1)[0].replace('_', ' ')} {v:+.0%}"
                          for k, v in r["change"].items()),
                abs(el[best]) >= ELASTICITY_MIN,
                f"|Δln A/Δln p| ≥ {ELASTICITY_MIN:g} for some amplitude (largest: {best} "
                f"{el[best]:+.2f})"))  # fmt: skip
    return rows


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, argv=argv)


if __name__ == "__main__":
    main()
