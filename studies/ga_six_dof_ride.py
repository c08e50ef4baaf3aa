r"""GA Urban Maglev six-dof ride at 20 m/s over a rough guideway (GA §5.3–5.4; docs/PAPERS.md §1a,
§1d).

The six-dof rigid vehicle (``models.eds_rigid6dof``: car body on four corner spring–dampers over
the magnetic frame, Halbach forces at 1/3 and 2/3 of each of the four pads, LSM guidance/lift and
thrust with motor damping b = 20 000 N·s/m) cruises at 20 m/s over the GA random-walk guideway
(15 m modules, σ = 3 mm per joint, GA eq. 2) with **independent left and right rails** and a
random-walk alignment of the guideway/LSM centreline (σ = 3 mm per module as well — assumed: the
paper gives no lateral irregularity). Each force point sees its rail averaged over half a pad
(1.8 m), each LSM point the alignment averaged over a pad (``Guideway.seen_by_pads``).

Two routes, one answer:

* **frequency domain** — the linearisation about the cruise equilibrium (jacfwd), the responses to
  each rail and the alignment with the points' time delays (``rail_responses``), the output PSD
  |H_L|²G + |H_R|²G + |H_A|²G_a;
* **time domain** — the nonlinear model (Halbach law at every point) for several seeds in one
  ``vmap``-ed, compiled diffrax solve; band RMS from seed-averaged Welch PSDs after a settling time.

The vehicle is the one GA vehicle (``vehicles.ga_urban_maglev``), fully loaded as the paper's
six-dof model: 4 860 kg frame (the levitation primary) under 11 640 kg sprung (car body, base
and payload), the paper's eight corner springs and dampers (8 × 57 600 N/m, 8 × 5 500 N·s/m,
two per corner of our rigid body), Halbach lift plus the LSM attraction that grows with the gap
(GA §2).

Cabin-centre vertical and lateral (floor accelerometer, including g·roll) 1/3-octave band RMS
against the ISO 2631 (1978) boundaries (vertical and horizontal), ISO 2631-1 Wk/Wd a_w, the car
body's heave/pitch/roll/sway PSDs, and the comparison with the two-dof heave model: (i) matched
— the six-dof's masses, secondary (4 k_z, 4 c_z) and linearised levitation heave stiffness
(Halbach + LSM), driven by the mean of the eight point elevations (the model check: ratio ≈ 1);
(ii) the paper's two-dof case (GA Fig. 2: half full, pad-averaged over 3.6 m at one point),
``heave2dof.Params.ga_urban_maglev("half")`` with the force-law primary k1 (1.27e7 N/m at
20 m/s), and beside it the same with eq. 8's printed k1 = 2.728e7 N/m (``k1="eq8"``).

Writes ``ga_six_dof_bands.png``, ``ga_six_dof_spectra.png`` and ``summary.json`` to ``--out``
(default ``results/ga_six_dof_ride/``) and prints the headline table.
"""

from __future__ import annotations

import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import drives, guideway, plotting, ride, study
from maglev_jax.models import eds_rigid6dof as six
from maglev_jax.models import heave2dof
from maglev_jax.study import CALIBRATED, holds, ours_only, rel

STUDY = study.Study("ga_six_dof_ride", paper="ga", kind="reproduction", order=3)

SPEED = 20.0  # m/s
SIGMA = 3e-3  # m, module-joint elevation error (GA: ±3 mm)
ALIGN_SIGMA = 3e-3  # m, alignment joint error (assumed, as the elevation)
MODULE_LENGTH = 15.0  # m
DX = 0.05  # m, profile grid (pi/dx = 62.8 rad/m: 200 Hz at 20 m/s)
FS = 256.0  # Hz, saved samples of the time-domain runs
# Bosh3 (3rd order) at rtol 1e-6: compiles in ~7 s instead of Tsit5's ~10 s (the smoke run's
# budget) and agrees with Tsit5 at rtol 1e-7 to 1e-4 (relative RMS of the cabin acceleration)
SOLVER = diffrax.Bosh3()
RTOL = 1e-6
OUTPUTS = (
    "cabin_vert_acc",
    "cabin_lat_acc",
    "carbody_heave",
    "carbody_pitch",
    "carbody_roll",
    "carbody_sway",
)
MOTIONS = ("carbody_heave", "carbody_pitch", "carbody_roll", "carbody_sway")


def input_psds(omega, params):
    """One-sided temporal PSDs [m²/(rad/s)] of a rail's elevation under a force point and of
    the alignment under an LSM point (random walk, GA eq. 2, times the window factors)."""
    sp = guideway.spectra
    lp = float(params.pad_length)
    rail = sp.random_walk_modules(omega, SPEED, SIGMA, MODULE_LENGTH)
    rail = rail * sp.pad_averaging(omega, SPEED, lp / 2)
    align = sp.random_walk_modules(omega, SPEED, ALIGN_SIGMA, MODULE_LENGTH)
    align = align * sp.pad_averaging(omega, SPEED, lp)
    return rail, align


def frequency_domain(params, f_hz):
    omega = jnp.asarray(2 * np.pi * f_hz)
    H = six.rail_responses(params, SPEED, omega, outputs=OUTPUTS)  # (n_out, 3, n)
    g_rail, g_align = input_psds(omega, params)
    G = jnp.stack([g_rail, g_rail, g_align])
    psd = np.asarray(ride.response_psd(H, G))  # (n_out, n) per rad/s
    psd_no_align = np.asarray(ride.response_psd(H[:, :2], G[:2]))

    # matched two-dof: same masses, secondary, magnetic heave stiffness; input = mean of the
    # eight point elevations of two independent rails
    xs = np.asarray(six.point_positions(params)["magnet"][:, 0])
    lead = np.exp(1j * np.asarray(omega)[None, :] * xs[:, None] / SPEED) / 8.0
    left, right = np.array([0, 1, 4, 5]), np.array([2, 3, 6, 7])
    g_eq = (np.abs(lead[left].sum(0)) ** 2 + np.abs(lead[right].sum(0)) ** 2) * np.asarray(g_rail)
    matched = heave2dof.Params(**six.matched_heave(params, SPEED))
    H2 = heave2dof.freqresp_guideway(matched, omega, outputs=("carbody_acc",))[0, 0]
    psd_2dof = np.abs(np.asarray(H2)) ** 2 * g_eq

    # the paper's two-dof case (GA Fig. 2, half full), pad-averaged over 3.6 m at one point:
    # the force-law primary, and eq. 8's printed k1
    g_ga = guideway.spectra.random_walk_modules(omega, SPEED, SIGMA, MODULE_LENGTH)
    g_ga = g_ga * guideway.spectra.pad_averaging(omega, SPEED, float(params.pad_length))

    def paper_case(k1):
        ga = heave2dof.Params.ga_urban_maglev("half", speed=SPEED, k1=k1)
        H_ga = heave2dof.freqresp_guideway(ga, omega, outputs=("carbody_acc",))[0, 0]
        return np.abs(np.asarray(H_ga)) ** 2 * np.asarray(g_ga)

    return {
        "omega": np.asarray(omega),
        "psd": dict(zip(OUTPUTS, psd, strict=True)),
        "lat_no_alignment": psd_no_align[OUTPUTS.index("cabin_lat_acc")],
        "two_dof_matched": psd_2dof,
        "two_dof_ga": paper_case("force_law"),
        "two_dof_ga_eq8": paper_case("eq8"),
        "k_magnetic": float(matched.k1),
    }


def make_runner(params, t_end):
    """``run(keys) -> outputs`` for a batch of seeds: one vmapped, compiled solve."""
    lp = float(params.pad_length)
    length = SPEED * t_end + float(params.length) + 2 * lp + 2.0
    ts = jnp.arange(int(round(t_end * FS)) + 1) / FS
    max_steps = int(2000 * t_end) + 10_000  # ~600 steps/s are taken

    def one(key):
        kl, kr, ka = jax.random.split(key, 3)

        def rail(k, sigma):
            return guideway.profiles.random_walk_modules(k, length, DX, sigma, MODULE_LENGTH)

        gw = six.Guideway.seen_by_pads(
            params, rail(kl, SIGMA), rail(kr, SIGMA), rail(ka, ALIGN_SIGMA)
        )
        drive = drives.ConstantSpeed(SPEED, start=six.start_on(params, gw))
        traj = six.run(params, drive, gw, t1=t_end, saveat=ts, throw=False, solver=SOLVER,
                       rtol=RTOL, atol=1e-10, max_steps=max_steps)  # fmt: skip
        out = {k: traj.outputs[k] for k in OUTPUTS}
        out["gap"] = traj.outputs["gap"]
        out["lsm_offset"] = traj.outputs["lsm_offset"]
        return out, traj.ok, traj.stats["num_steps"]

    return jax.jit(jax.vmap(one)), np.asarray(ts)


def welch(x, fs, seg_s):
    """One-sided PSD per rad/s of the rows of ``x`` (Hann, 50 % overlap) and ω [rad/s]; the
    segment is the whole record when shorter than ``seg_s``."""
    x = np.asarray(x)
    n = x.shape[-1]
    nseg = min(n, int(round(seg_s * fs)))
    step = max(nseg // 2, 1)
    w = np.hanning(nseg)
    starts = range(0, n - nseg + 1, step)
    acc = 0.0
    k = 0
    for k, s in enumerate(starts, 1):  # noqa: B007 (k counts the segments)
        seg = x[..., s : s + nseg]
        seg = seg - seg.mean(axis=-1, keepdims=True)
        acc = acc + np.abs(np.fft.rfft(seg * w, axis=-1)) ** 2
    psd_hz = 2 * acc / k / (fs * np.sum(w**2))
    f = np.fft.rfftfreq(nseg, 1 / fs)
    return 2 * np.pi * f[1:], psd_hz[..., 1:] / (2 * np.pi)


def time_domain(params, n_seeds, t_end, t_settle, seg_s):
    run, ts = make_runner(params, t_end)
    keys = jax.random.split(jax.random.key(2024), n_seeds)
    t0 = time.perf_counter()
    out, ok, steps = jax.block_until_ready(run(keys))
    t_first = time.perf_counter() - t0
    keep = ts >= t_settle
    psd = {}
    for k in OUTPUTS:
        omega, p = welch(np.asarray(out[k])[:, keep], FS, seg_s)
        psd[k] = p.mean(axis=0)  # seed average
    dt = 1.0 / FS
    a_w = {
        "Wk_vertical": np.asarray(
            ride.iso2631.weighted_rms_series(np.asarray(out["cabin_vert_acc"])[:, keep], dt, "Wk")
        ),
        "Wd_lateral": np.asarray(
            ride.iso2631.weighted_rms_series(np.asarray(out["cabin_lat_acc"])[:, keep], dt, "Wd")
        ),
    }
    gap = np.asarray(out["gap"])[:, keep]
    return {
        "omega": omega,
        "psd": psd,
        "a_w": a_w,
        "ok": np.asarray(ok),
        "steps": np.asarray(steps),
        "solve_s": t_first,
        "gap_range_m": [float(gap.min()), float(gap.max())],
        "gap_std_m": float(gap.std()),
        "lsm_offset_max_m": float(np.abs(np.asarray(out["lsm_offset"])[:, keep]).max()),
        "record_s": float(t_end - t_settle),
    }


def bands_of(omega, psd, bands):
    return np.asarray(ride.band_rms(jnp.asarray(omega), jnp.asarray(psd), bands))


def summarise(params, fd, td, bands, runtime):
    c = bands.center_hz
    f_hz = fd["omega"] / (2 * np.pi)
    vert = bands_of(fd["omega"], fd["psd"]["cabin_vert_acc"], bands)
    lat = bands_of(fd["omega"], fd["psd"]["cabin_lat_acc"], bands)
    lat_no_align = bands_of(fd["omega"], fd["lat_no_alignment"], bands)
    vert_2 = bands_of(fd["omega"], fd["two_dof_matched"], bands)
    vert_ga = bands_of(fd["omega"], fd["two_dof_ga"], bands)
    vert_eq8 = bands_of(fd["omega"], fd["two_dof_ga_eq8"], bands)
    vert_td = bands_of(td["omega"], td["psd"]["cabin_vert_acc"], bands)
    lat_td = bands_of(td["omega"], td["psd"]["cabin_lat_acc"], bands)
    iso = {
        "vertical_reduced_comfort_1h": np.asarray(
            ride.iso2631.boundary(c, "vertical", 1.0, "reduced_comfort")
        ),
        "vertical_fdp_1h": np.asarray(ride.iso2631.boundary(c, "vertical", 1.0, "fdp")),
        "horizontal_reduced_comfort_1h": np.asarray(
            ride.iso2631.boundary(c, "horizontal", 1.0, "reduced_comfort")
        ),
        "horizontal_fdp_1h": np.asarray(ride.iso2631.boundary(c, "horizontal", 1.0, "fdp")),
    }

    def aw(psd, name):
        return float(ride.iso2631.weighted_rms(f_hz, np.asarray(ride.psd_per_hz(psd)), name))

    total = lambda b: float(np.sqrt(np.sum(b**2)))  # noqa: E731
    y_eq = six.equilibrium(params, SPEED)
    sec = six.secondary_frequencies(params)
    lam = np.asarray(six.cruise_poles(params, SPEED))
    return {
        "speed_m_s": SPEED,
        "sigma_m": SIGMA,
        "alignment_sigma_m": ALIGN_SIGMA,
        "module_length_m": MODULE_LENGTH,
        "equilibrium_gap_m": float(params.halbach.centred_gap + y_eq[2]),
        "equilibrium_surge_lag_m": float(-y_eq[0]),
        "magnetic_heave_stiffness_n_m": fd["k_magnetic"],
        "masses_kg": {"frame": float(params.m_frame), "carbody": float(params.m_carbody)},
        "secondary_frequencies_hz": {k: v for k, v in sec.items() if k != "damping_ratio"},
        "secondary_damping_ratio": sec["damping_ratio"],
        "cruise_modes": six.modes(params, SPEED),
        "max_real_pole_1_s": float(lam.real.max()),
        "stable": bool(lam.real.max() < 0),
        "bands": {"nominal_hz": list(bands.nominal_hz), "center_hz": c.tolist()},
        "band_rms_m_s2": {
            "vertical_6dof": vert.tolist(),
            "vertical_6dof_time_domain": vert_td.tolist(),
            "vertical_2dof_matched": vert_2.tolist(),
            "vertical_2dof_ga_paper": vert_ga.tolist(),
            "vertical_2dof_ga_paper_eq8_k1": vert_eq8.tolist(),
            "lateral_6dof": lat.tolist(),
            "lateral_6dof_time_domain": lat_td.tolist(),
            "lateral_6dof_elevation_only": lat_no_align.tolist(),
        },
        "iso2631_1978_m_s2": {k: v.tolist() for k, v in iso.items()},
        "iso_1h_reduced_comfort_margin": {
            "vertical": float(np.min(iso["vertical_reduced_comfort_1h"] / vert)),
            "lateral": float(np.min(iso["horizontal_reduced_comfort_1h"] / lat)),
        },
        "a_w_m_s2": {
            "Wk_vertical_6dof": aw(fd["psd"]["cabin_vert_acc"], "Wk"),
            "Wk_vertical_2dof_matched": aw(fd["two_dof_matched"], "Wk"),
            "Wk_vertical_2dof_ga_paper": aw(fd["two_dof_ga"], "Wk"),
            "Wk_vertical_2dof_ga_paper_eq8_k1": aw(fd["two_dof_ga_eq8"], "Wk"),
            "Wd_lateral_6dof": aw(fd["psd"]["cabin_lat_acc"], "Wd"),
            "Wd_lateral_6dof_elevation_only": aw(fd["lat_no_alignment"], "Wd"),
            "Wk_vertical_6dof_time_domain_mean": float(td["a_w"]["Wk_vertical"].mean()),
            "Wd_lateral_6dof_time_domain_mean": float(td["a_w"]["Wd_lateral"].mean()),
        },
        "ratio_6dof_vs_2dof": {
            "matched_bands": (vert / vert_2).tolist(),
            "matched_max_abs_dev": float(np.max(np.abs(vert / vert_2 - 1))),
            "matched_total_1_80hz": total(vert) / total(vert_2),
            "ga_paper_bands": (vert / vert_ga).tolist(),
            "ga_paper_total_1_80hz": total(vert) / total(vert_ga),
            "ga_paper_eq8_k1_total_1_80hz": total(vert) / total(vert_eq8),
        },
        "time_vs_frequency_domain": {
            "vertical_total_1_80hz": total(vert_td) / total(vert),
            "lateral_total_1_80hz": total(lat_td) / total(lat),
        },
        "time_domain": {
            "n_seeds": int(td["ok"].size),
            "all_ok": bool(np.all(td["ok"])),
            "record_s": td["record_s"],
            "solver_steps": td["steps"].tolist(),
            "first_call_s": td["solve_s"],
            "gap_range_m": td["gap_range_m"],
            "gap_std_m": td["gap_std_m"],
            "lsm_offset_max_m": td["lsm_offset_max_m"],
            "Wk_vertical_per_seed": td["a_w"]["Wk_vertical"].tolist(),
            "Wd_lateral_per_seed": td["a_w"]["Wd_lateral"].tolist(),
        },
        "runtime_s": runtime,
    }


def plot_bands(s, path):
    plt = plotting.use_agg()
    c = np.asarray(s["bands"]["center_hz"])
    b, iso = s["band_rms_m_s2"], s["iso2631_1978_m_s2"]
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.2))
    ax = axes[0]
    ax.loglog(
        c, iso["vertical_reduced_comfort_1h"], "k--", lw=1.2, label="ISO 2631 reduced comfort 1 h"
    )
    ax.loglog(
        c, iso["vertical_fdp_1h"], "k:", lw=1.2, label="ISO 2631 fatigue-decreased proficiency 1 h"
    )
    plotting.band_chart(
        ax, c, b["vertical_6dof"], label="6-dof, linearised (frequency domain)", color="C0"
    )
    plotting.band_chart(
        ax,
        c,
        b["vertical_6dof_time_domain"],
        label="6-dof, nonlinear (time domain, seed mean)",
        color="C1",
        ls="--",
    )
    plotting.band_chart(
        ax,
        c,
        b["vertical_2dof_matched"],
        label="2-dof, matched parameters and input",
        color="C2",
        ls=":",
    )
    plotting.band_chart(
        ax,
        c,
        b["vertical_2dof_ga_paper"],
        label="2-dof, GA paper case (half full, force-law k1)",
        color="C3",
        alpha=0.7,
    )
    plotting.band_chart(
        ax,
        c,
        b["vertical_2dof_ga_paper_eq8_k1"],
        label="2-dof, GA paper case, eq. 8's k1 = 2.73e7 N/m",
        color="C5",
        ls="-.",
        alpha=0.7,
    )
    ax.set_title(f"Cabin centre, vertical, {SPEED:.0f} m/s")
    ax.set_ylim(1e-7, 10)
    ax = axes[1]
    ax.loglog(
        c,
        iso["horizontal_reduced_comfort_1h"],
        "k--",
        lw=1.2,
        label="ISO 2631 reduced comfort 1 h (horizontal)",
    )
    ax.loglog(c, iso["horizontal_fdp_1h"], "k:", lw=1.2, label="ISO 2631 FDP 1 h (horizontal)")
    plotting.band_chart(
        ax, c, b["lateral_6dof"], label="6-dof, linearised (rails + alignment)", color="C0"
    )
    plotting.band_chart(
        ax,
        c,
        b["lateral_6dof_time_domain"],
        label="6-dof, nonlinear (time domain)",
        color="C1",
        ls="--",
    )
    plotting.band_chart(
        ax,
        c,
        b["lateral_6dof_elevation_only"],
        label="6-dof, rails only (no alignment)",
        color="C4",
        ls=":",
    )
    ax.set_title("Cabin centre, lateral (floor accelerometer)")
    ax.set_ylim(1e-7, 10)
    for ax in axes:
        ax.legend(
            fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False
        )
    return plotting.save(fig, path)


def plot_spectra(fd, td, path):
    plt = plotting.use_agg()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    units = {"carbody_heave": "m²/Hz", "carbody_sway": "m²/Hz", "carbody_pitch": "rad²/Hz",
             "carbody_roll": "rad²/Hz"}  # fmt: skip
    for ax, k in zip(axes.ravel(), MOTIONS, strict=True):
        f = fd["omega"] / (2 * np.pi)
        ax.loglog(f, 2 * np.pi * fd["psd"][k], color="C0", label="linearised")
        ft = td["omega"] / (2 * np.pi)
        ax.loglog(ft, 2 * np.pi * td["psd"][k], color="C1", alpha=0.7, label="nonlinear, Welch")
        ax.set_xlim(0.1, 100)
        peak = float(np.max(2 * np.pi * fd["psd"][k][f >= 0.1]))
        ax.set_ylim(peak * 1e-16, peak * 10)  # the Welch estimate's leakage floor lies below
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"PSD [{units[k]}]")
        ax.set_title(k.replace("_", " "))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Car-body motion spectra, six-dof vehicle at {SPEED:.0f} m/s", fontsize=11)
    return plotting.save(fig, path)


def add_arguments(ap):
    ap.add_argument("--n-seeds", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=64.0, help="simulated time per seed [s]")
    ap.add_argument("--t-settle", type=float, default=4.0, help="discarded start [s]")


def run(args) -> dict:
    """The study (``--smoke``: 2 seeds × 8 s on a coarse grid): its summary."""
    if args.smoke:
        args.n_seeds, args.t_end, args.t_settle = 2, 8.0, 2.0
    t0 = time.perf_counter()

    params = six.Params.ga_urban_maglev()
    bands = ride.third_octave_bands(1.0, 80.0)
    f_hz = np.geomspace(0.05, 120.0, 1500 if args.smoke else 6000)
    fd = frequency_domain(params, f_hz)
    seg = min(16.0, args.t_end - args.t_settle)
    td = time_domain(params, args.n_seeds, args.t_end, args.t_settle, seg)
    s = summarise(params, fd, td, bands, None)
    plot_bands(s, args.out / "ga_six_dof_bands.png")
    plot_spectra(fd, td, args.out / "ga_six_dof_spectra.png")
    s["runtime_s"] = time.perf_counter() - t0

    sec = s["secondary_frequencies_hz"]
    r = s["ratio_6dof_vs_2dof"]
    aw = s["a_w_m_s2"]
    print(f"GA six-dof vehicle (16 500 kg: {s['masses_kg']['frame']:.0f} kg frame, "
          f"{s['masses_kg']['carbody']:.0f} kg sprung) cruising at {SPEED:.0f} m/s, "
          f"{args.n_seeds} seeds")  # fmt: skip
    print(f"  equilibrium gap                 : {1e3 * s['equilibrium_gap_m']:.2f} mm")
    print(
        "  secondary (frame held) [Hz]     : " + ", ".join(f"{k} {v:.2f}" for k, v in sec.items())
    )
    print(f"  max Re(pole) in cruise (b = 2e4): {s['max_real_pole_1_s']:.3f} 1/s")
    print(
        "  band [Hz]  vert 6-dof  td/fd   2-dof matched  2-dof GA    lateral 6-dof   ISO RC 1 h v/h"
    )
    b = s["band_rms_m_s2"]
    iso = s["iso2631_1978_m_s2"]
    for i, nom in enumerate(s["bands"]["nominal_hz"]):
        v6, vt = b["vertical_6dof"][i], b["vertical_6dof_time_domain"][i]
        print(
            f"  {nom:6g}    {v6:.2e}  {vt / v6:5.2f}   {b['vertical_2dof_matched'][i]:.2e}"
            f"       {b['vertical_2dof_ga_paper'][i]:.2e}    {b['lateral_6dof'][i]:.2e}"
            f"        {iso['vertical_reduced_comfort_1h'][i]:.2f}/"
            f"{iso['horizontal_reduced_comfort_1h'][i]:.2f}"
        )
    print(
        f"  6-dof / 2-dof matched: max |dev| {r['matched_max_abs_dev']:.2e}, 1-80 Hz total "
        f"{r['matched_total_1_80hz']:.4f};  6-dof / 2-dof GA paper, 1-80 Hz total "
        f"{r['ga_paper_total_1_80hz']:.3f} (eq. 8's k1: {r['ga_paper_eq8_k1_total_1_80hz']:.3f})"
    )
    print(
        f"  a_w: Wk vertical {aw['Wk_vertical_6dof']:.4f}"
        f" (td {aw['Wk_vertical_6dof_time_domain_mean']:.4f}),"
        f" 2-dof matched {aw['Wk_vertical_2dof_matched']:.4f},"
        f" GA {aw['Wk_vertical_2dof_ga_paper']:.4f}; Wd lateral {aw['Wd_lateral_6dof']:.4f}"
        f" (td {aw['Wd_lateral_6dof_time_domain_mean']:.4f}) m/s²"
    )
    mg = s["iso_1h_reduced_comfort_margin"]
    print(
        f"  ISO 1 h reduced-comfort margin: vertical {mg['vertical']:.1f},"
        f" lateral {mg['lateral']:.1f}"
    )
    print(f"  runtime {s['runtime_s']:.1f} s; wrote {args.out}/ga_six_dof_*.png, summary.json")
    return s


_SIX_DOF_NOTE = (
    "GA §5.3's springs read as eight on the vehicle (two half-vehicles × four corners, two per "
    "corner of models.eds_rigid6dof) on the 11 640 kg sprung mass: the reading that gives the "
    "paper's 1 Hz and 30 % (four on the vehicle would give 0.71 Hz, ζ = 0.21)"
)


def headline(s: dict) -> list[study.Row]:
    """The report's rows for GA §5 (the six-dof vehicle) from the summary."""
    f = s["secondary_frequencies_hz"]
    z = s["secondary_damping_ratio"]
    m = s["iso_1h_reduced_comfort_margin"]
    return [
        rel(
            "secondary bounce frequency",
            1.0,
            f["bounce"],
            0.1,
            "Hz",
            kind=CALIBRATED,
            note=_SIX_DOF_NOTE,
        ),
        rel(
            "secondary bounce damping ratio",
            0.30,
            z["bounce"],
            0.1,
            kind=CALIBRATED,
            note=_SIX_DOF_NOTE,
        ),
        holds(
            "cruise at 20 m/s is stable",
            "no instabilities in any dof",
            f"max Re λ {s['max_real_pole_1_s']:.3g} 1/s",
            s["stable"],
            "Re λ < 0",
            note="with b = 20 000 N·s/m and the assumed 1.2 m car-body height",
        ),
        ours_only(
            "6-dof / matched 2-dof vertical 1–80 Hz RMS",
            s["ratio_6dof_vs_2dof"]["matched_total_1_80hz"],
        ),
        ours_only(
            "ISO 1 h reduced-comfort margin, vertical / lateral",
            f"{m['vertical']:.3g} / {m['lateral']:.3g}",
        ),
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
