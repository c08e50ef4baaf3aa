r"""GA heave model in the time domain over speeds × random-walk guideway seeds (one batched sweep).

For every (speed, seed): a random-walk guideway of 15 m modules (σ = 3 mm per module, GA eq. 2's
process) is generated from the seed, pad-averaged over Lp = 3.6 m in space, traversed at the
speed, and the linear two-dof heave model of the one GA vehicle (half full; its primary stiffness
k1 from the Halbach + LSM force law at that speed, ``vehicles.ga_urban_maglev``: 0.62e7 N/m at
5 m/s, 1.34e7 N/m at 45 m/s) is simulated exactly (first-order hold, ``lti.lsim``) at 1 kHz for
20 s. After a 5 s settling time it records the RMS and the
ISO 2631-1 Wk-weighted RMS car-body acceleration and the largest gap deviation.

The whole grid is one ``maglev_jax.sweep`` — one compiled, vmapped function over chunks of cases,
persisted per chunk (interrupt and rerun: finished chunks are not recomputed). The frequency-domain
prediction (same PSD, same band) is overlaid: RMS from ∫|H|²G dω, Wk from the weighted PSD, and
for the gap maximum the Rice estimate σ·√(2 ln(ν₀T)) of a Gaussian record's largest peak.

Writes ``speed_roughness_sweep.png``, ``summary.json`` and the sweep's store
``sweep/<grid and settings>/`` (the dataset; reopen it with ``maglev_jax.sweep.open_store``) to
``--out``; an interrupted run resumes from it.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import guideway, lti, plotting, ride, study
from maglev_jax.models import heave2dof
from maglev_jax.study import check, ours_only
from maglev_jax.sweep import STORE_FORMAT, sweep

STUDY = study.Study("speed_roughness_sweep", paper="ga", kind="sweep", order=4)

SIGMA = 3e-3  # m per module (GA)
MODULE_LENGTH = 15.0  # m
PAD_LENGTH = 3.6  # m
DX = 0.05  # m, profile grid: omega_max = pi/dx = 62.8 rad/m, 450 Hz at 45 m/s (< 500 Hz Nyquist)


def make_case(t_end, dt, t_settle, v_max):
    """The single-case function ``fn(speed, seed) -> dict`` of the sweep."""
    n_steps = int(round(t_end / dt)) + 1
    length = v_max * t_end + PAD_LENGTH + 4 * DX  # the fastest case stays on the profile
    i0 = int(round(t_settle / dt))

    def case(speed, seed):
        # the vehicle at this speed: k1 from the force law at its levitated gap
        params = heave2dof.Params.ga_urban_maglev("half", speed=speed)
        sys = heave2dof.state_space(params).select(outputs=("carbody_acc", "gap"))
        prof = guideway.profiles.random_walk_modules(
            jax.random.key(seed), length, DX, SIGMA, MODULE_LENGTH
        ).averaged(PAD_LENGTH)
        r, rdot = prof.sample(speed, dt, n_steps)
        x0 = jnp.stack([r[0], r[0], rdot[0], rdot[0]])  # start riding the local level
        y = lti.lsim(sys, jnp.stack([r, rdot], axis=1), dt, x0)
        acc, gap = y[i0:, 0], y[i0:, 1]
        return {
            "rms_acc": jnp.sqrt(jnp.mean(acc**2)),
            "wk_rms_acc": ride.iso2631.weighted_rms_series(acc, dt, "Wk"),
            "max_gap": jnp.max(jnp.abs(gap)),
            "rms_gap": jnp.sqrt(jnp.mean(gap**2)),
        }

    return case, n_steps, length


def frequency_domain(speeds, dt, record_s):
    """RMS, Wk RMS of car-body acceleration and the Rice max-gap estimate per speed."""
    f_hz = np.geomspace(0.01, 0.5 / dt, 6000)
    omega = jnp.asarray(2 * np.pi * f_hz)

    def one(v):
        params = heave2dof.Params.ga_urban_maglev("half", speed=v)
        H = heave2dof.freqresp_guideway(params, omega, outputs=("carbody_acc", "gap"))
        g = guideway.spectra.random_walk_modules(omega, v, SIGMA, MODULE_LENGTH)
        g = g * guideway.spectra.pad_averaging(omega, v, PAD_LENGTH)
        psd = ride.response_psd(H, g)  # (2, n): acc, gap
        rms_acc = ride.rms(omega, psd[0])
        wk = ride.iso2631.weighted_rms(f_hz, ride.psd_per_hz(psd[0]), "Wk")
        m0 = jnp.trapezoid(psd[1], omega)
        m2 = jnp.trapezoid(omega**2 * psd[1], omega)
        nu0 = jnp.sqrt(m2 / m0) / (2 * jnp.pi)  # zero up-crossing rate [1/s]
        # largest |x| of a Gaussian record: 2·nu0·T extremes of either sign
        rice = jnp.sqrt(m0) * jnp.sqrt(2 * jnp.log(2 * nu0 * record_s))
        return rms_acc, wk, rice, jnp.sqrt(m0)

    return [np.asarray(a) for a in jax.jit(jax.vmap(one))(jnp.asarray(speeds))]


def add_arguments(ap):
    ap.add_argument("--n-speeds", type=int, default=64)
    ap.add_argument("--n-seeds", type=int, default=32)
    ap.add_argument("--t-end", type=float, default=20.0, help="simulated time per case [s]")
    ap.add_argument("--dt", type=float, default=1e-3, help="output/time step [s]")
    ap.add_argument("--t-settle", type=float, default=5.0, help="discarded start [s]")
    ap.add_argument("--chunk-size", type=int, default=128)
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    """The sweep (``--smoke``: 8 speeds × 4 seeds × 8 s): its summary."""
    if args.smoke:
        args.n_speeds, args.n_seeds, args.t_end, args.t_settle = 8, 4, 8.0, 3.0
        args.chunk_size = 16

    speeds = np.linspace(5.0, 45.0, args.n_speeds)
    seeds = np.arange(args.n_seeds)
    case, n_steps, length = make_case(args.t_end, args.dt, args.t_settle, speeds.max())
    # the profile grid must resolve what the time step can: checked once at the top speed
    guideway.profiles.random_walk_modules(
        jax.random.key(0), length, DX, SIGMA, MODULE_LENGTH
    ).averaged(PAD_LENGTH).sample(float(speeds.max()), args.dt, n_steps)

    # one store per grid and settings, so that runs with other settings never clash with it; the
    # store format in the name, so that a results folder of an older format is not refused
    grid = f"{speeds.size}x{seeds.size}_T{args.t_end:g}s_dt{1e3 * args.dt:g}ms"
    fmt = STORE_FORMAT.rsplit("/", 1)[-1]
    store = args.out / "sweep" / f"{grid}_settle{args.t_settle:g}s_format{fmt}"
    t0 = time.perf_counter()
    ds = sweep(
        case,
        {"speed": speeds, "seed": seeds},
        chunk_size=args.chunk_size,
        store=store,
        progress=not args.no_progress,
        units={
            "speed": "m/s",
            "seed": "1",
            "rms_acc": "m/s^2",
            "wk_rms_acc": "m/s^2",
            "max_gap": "m",
            "rms_gap": "m",
        },
        fingerprint=f"t_end={args.t_end} dt={args.dt} t_settle={args.t_settle} dx={DX}",
        attrs={
            "model": "heave2dof GA half-full, linear",
            "sigma_m": SIGMA,
            "module_length_m": MODULE_LENGTH,
            "pad_length_m": PAD_LENGTH,
        },
    )
    wall = time.perf_counter() - t0
    record_s = args.t_end - args.t_settle
    fd_rms, fd_wk, fd_gap, fd_rms_gap = frequency_domain(speeds, args.dt, record_s)

    stats = {}
    for name in ("rms_acc", "wk_rms_acc", "max_gap", "rms_gap"):
        v = ds[name].values  # (speed, seed)
        stats[name] = {
            "median": np.median(v, axis=1),
            "p05": np.percentile(v, 5, axis=1),
            "p95": np.percentile(v, 95, axis=1),
            "mean": v.mean(axis=1),
            "sem": v.std(axis=1, ddof=1) / np.sqrt(v.shape[1]),
        }
    ms = ds["rms_acc"].values ** 2
    z_ms = (ms.mean(axis=1) - fd_rms**2) / (ms.std(axis=1, ddof=1) / np.sqrt(ms.shape[1]))
    summary = {
        "n_speeds": int(speeds.size),
        "n_seeds": int(seeds.size),
        "cases": int(speeds.size * seeds.size),
        "t_end_s": args.t_end,
        "dt_s": args.dt,
        "t_settle_s": args.t_settle,
        "wall_s": wall,
        "cases_per_s": float(ds.attrs.get("cases_per_s", np.nan)),
        "compile_s": float(ds.attrs.get("compile_time_s", np.nan)),
        "chunks_loaded": int(ds.attrs.get("chunks_loaded", 0)),
        "store": str(store),
        "speed_m_s": speeds.tolist(),
        "time_domain": {k: {s: v.tolist() for s, v in d.items()} for k, d in stats.items()},
        "frequency_domain": {
            "rms_acc": fd_rms.tolist(),
            "wk_rms_acc": fd_wk.tolist(),
            "max_gap_rice": fd_gap.tolist(),
            "rms_gap": fd_rms_gap.tolist(),
        },
        "mean_square_acc_z_scores": z_ms.tolist(),
        "max_abs_z_score": float(np.max(np.abs(z_ms))),
        "fraction_within_3_se": float(np.mean(np.abs(z_ms) < 3)),
    }
    plot(speeds, stats, (fd_rms, fd_wk, fd_gap), args, args.out / "speed_roughness_sweep.png")

    print(
        f"GA heave model, {summary['cases']} time-domain cases "
        f"({speeds.size} speeds × {seeds.size} seeds × {args.t_end:g} s at {1 / args.dt:g} Hz)"
    )
    print(
        f"  sweep wall time {wall:.1f} s ({summary['cases_per_s']:.1f} cases/s, "
        f"compile {summary['compile_s']:.1f} s, {summary['chunks_loaded']} chunks resumed)"
    )
    print(
        "  speed [m/s]   RMS acc td/fd [m/s²]    Wk a_w td/fd [m/s²]   max gap td/Rice [mm]"
        "   RMS gap td/fd [mm]"
    )
    for i in np.unique(np.linspace(0, speeds.size - 1, min(8, speeds.size)).astype(int)):
        print(
            f"  {speeds[i]:8.1f}     {stats['rms_acc']['mean'][i]:.4f} / {fd_rms[i]:.4f}"
            f"       {stats['wk_rms_acc']['mean'][i]:.4f} / {fd_wk[i]:.4f}"
            f"       {1e3 * stats['max_gap']['median'][i]:.3f} / {1e3 * fd_gap[i]:.3f}"
            f"       {1e3 * stats['rms_gap']['mean'][i]:.4f} / {1e3 * fd_rms_gap[i]:.4f}"
        )
    print(
        f"  mean-square acceleration within 3 standard errors of the frequency domain at "
        f"{100 * summary['fraction_within_3_se']:.0f} % of speeds "
        f"(max |z| = {summary['max_abs_z_score']:.2f})"
    )
    print(f"  wrote {args.out}/speed_roughness_sweep.png, summary.json, sweep/")
    return summary


def plot(speeds, stats, fd, args, path):
    plt = plotting.use_agg()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    labels = {
        "rms_acc": ("RMS car-body acceleration [m/s²]", 1.0),
        "wk_rms_acc": ("Wk-weighted RMS car-body acceleration [m/s²]", 1.0),
        "max_gap": ("largest gap deviation [mm]", 1e3),
    }
    fd_labels = (
        "frequency domain ∫|H|²G dω",
        "frequency domain, Wk-weighted",
        "Rice estimate σ√(2 ln ν₀T)",
    )
    for ax, (name, (ylabel, scale)), fdv, fdl in zip(
        axes, labels.items(), fd, fd_labels, strict=True
    ):
        s = stats[name]
        ax.fill_between(
            speeds,
            s["p05"] * scale,
            s["p95"] * scale,
            color="C0",
            alpha=0.25,
            label="time domain, 5–95 % of seeds",
        )
        ax.plot(speeds, s["median"] * scale, color="C0", label="time domain, median")
        ax.plot(speeds, fdv * scale, color="k", ls="--", label=fdl)
        ax.set_xlabel("speed [m/s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        f"GA heave model (half-full) on pad-averaged random-walk guideways: {speeds.size} speeds × "
        f"{args.n_seeds} seeds, {args.t_end:g} s at {1 / args.dt:g} Hz",
        fontsize=11,
    )
    return plotting.save(fig, path)


def headline(s: dict) -> list[study.Row]:
    """The report's rows (time domain against frequency domain; the sweep's size and speed)
    from the summary."""
    return [
        check(
            "time domain agrees with the frequency domain",
            f"{100 * s['fraction_within_3_se']:.0f} % of speeds within 3 SE",
            s["fraction_within_3_se"] >= 0.75,
            "≥ 75 % of speeds within 3 SE",
        ),
        ours_only("cases", s["cases"]),
        ours_only("cases per second", s["cases_per_s"], "1/s"),
    ]


def main(argv=None):
    return study.main(
        STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments, argv=argv
    )


if __name__ == "__main__":
    main()
