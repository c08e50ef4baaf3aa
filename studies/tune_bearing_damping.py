r"""Tuning the Transrapid girders' elastomer bearings against foundation vibration: the gradient
of a foundation-vibration measure with respect to the bearing stiffness and damping, and a tuned
bearing within stated limits (Hägele & Dignath 2008 §5.4, Fig. 14; docs/PAPERS.md §3).

Measure: at 100 km/h, the RMS of the foundation force and of the foundation torque in the
pole-period band (ideal FFT band-pass ±10 % around v/τ_p = 107.5 Hz over the whole pass,
``transrapid_vertical.band_rms``; the foundation under joint 1), normalised by F0 and M0 and
added: J = RMS_pole(F)/F0 + RMS_pole(M)/M0 [-]. The pole period is where the bearings matter
(docs/PAPERS.md §3; the magnet period, 9 Hz, is quasi-static for 63/100 Hz girders).

1. dJ/dk and dJ/dd (per girder end) by reverse-mode autodiff through the diffrax solve, checked
   against central finite differences (relative step 1e-3).
2. ``maglev_jax.tune.minimize`` over the bearing stiffness k and damping d (L-BFGS, bounds
   k ∈ [1e9, 1e10] N/m, d ∈ [1e5, 1e7] N·s/m) with the limits (augmented Lagrangian):
   * static compression under the full vehicle load (the middle section's three magnet loads,
     220.7 kN) between 30 and 60 µm (assumed limits around the paper's 40 µm design value
     and its measured ~50 µm: softer plates would let the guideway sag, stiffer ones isolate
     less), i.e. k ∈ [1.84e9, 3.68e9] N/m;
   * heave damping ratio d/√(2km) ≤ 0.15 (an elastomer loss factor η = 2ζ ≤ 0.3, assumed:
     high-damping elastomers).
3. The tuned bearing is verified by re-simulation at 80, 100 and 120 km/h against the nominal
   one (one batched call).

Writes ``tune_bearing_damping.png`` and ``summary.json`` to ``--out`` (default
``results/tune_bearing_damping/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import plotting, study, tune
from maglev_jax.guideway import girders
from maglev_jax.models import transrapid_vertical as tv

SPEED_KMH = 100.0
VERIFY_KMH = (80.0, 100.0, 120.0)
N_SAVE = 4096
COMPRESSION_LIMITS_M = (30e-6, 60e-6)
ZETA_MAX = 0.15
K_BOUNDS = (1e9, 1e10)
D_BOUNDS = (1e5, 1e7)
FD_STEP = 1e-3

STUDY = study.Study(
    "tune_bearing_damping",
    paper="transrapid",
    kind="tuning",
    order=2,
    smoke_by_default="the full tuning takes about 8 min on 2 cores (two smoke steps check "
    "that it runs and that its gradient matches finite differences)",
)


def measure(p, speed):
    """J = RMS_pole(F)/F0 + RMS_pole(M)/M0 [-] of one pass at ``speed`` [m/s]."""
    F0, M0 = tv.reference_loads(p)
    tr = tv.run(p, tv.crossing(p, speed), n_save=N_SAVE, throw=False)
    a = tv.vibration_amplitudes(p, tr, speed)
    return a["force_pole"] / F0 + a["torque_pole"] / M0


def full_load(p):
    return 3 * p.nominal_magnet_force


def compression(p, g):
    """Static compression [m] of the bearings under the full vehicle load."""
    return full_load(p) / (2 * g.bearing_stiffness)


def damping_ratio(g):
    return g.bearing_damping / jnp.sqrt(2 * g.bearing_stiffness * g.mass)


def gradients(p, speed, fd_names):
    def f(theta):
        g = p.girders.replace(bearing_stiffness=theta[0], bearing_damping=theta[1])
        return measure(p.replace(girders=g), speed)

    theta0 = jnp.stack([p.girders.bearing_stiffness, p.girders.bearing_damping])
    t0 = time.perf_counter()
    val, grad = jax.block_until_ready(jax.jit(jax.value_and_grad(f))(theta0))
    t_grad = time.perf_counter() - t0
    fj = jax.jit(f)
    names = ("bearing_stiffness", "bearing_damping")
    fd = {}
    for i, name in enumerate(names):
        if name not in fd_names:
            continue
        fd[name] = float(study.central_difference(lambda x, i=i: fj(theta0.at[i].set(x)),
                                                  float(theta0[i]), FD_STEP))  # fmt: skip
    grad = dict(zip(names, np.asarray(grad).tolist(), strict=True))
    return {
        "measure": float(val),
        "grad": grad,
        "grad_fd": fd,
        "fd_rel_step": FD_STEP,
        "rel_diff": {k: abs(grad[k] - fd[k]) / abs(fd[k]) for k in fd},
        "elasticity": {k: grad[k] * float(theta0[i]) / float(val) for i, k in enumerate(names)},
        "grad_time_s": t_grad,
    }


def run_tuning(p, speed, steps, outer_rounds, progress):
    lo, hi = COMPRESSION_LIMITS_M

    def loss(q):
        return measure(q, speed)

    def limits(q):
        c = compression(q, q.girders)
        return jnp.stack([c / hi - 1.0, 1.0 - c / lo])  # ≤ 0: within [lo, hi]

    def zeta_limit(q):
        return damping_ratio(q.girders) / ZETA_MAX - 1.0

    t0 = time.perf_counter()
    res = tune.minimize(  # the girders' fields by dotted path, validated by their replace
        loss,
        p,
        free={"girders.bearing_stiffness": K_BOUNDS, "girders.bearing_damping": D_BOUNDS},
        constraints=(limits, zeta_limit),
        steps=steps,
        outer_rounds=outer_rounds,
        tol=1e-6,
        progress=progress,
    )
    return res, time.perf_counter() - t0


def verify(p, tuned_girders, speeds_kmh):
    """J at every speed for the nominal and the tuned bearing, one vmapped call."""
    designs = [p.girders, tuned_girders]
    k = jnp.asarray([float(g.bearing_stiffness) for g in designs])
    d = jnp.asarray([float(g.bearing_damping) for g in designs])
    kk, vv = jnp.meshgrid(k, jnp.asarray(speeds_kmh) / 3.6, indexing="ij")
    dd, _ = jnp.meshgrid(d, jnp.asarray(speeds_kmh), indexing="ij")

    def one(k, d, v):
        g = p.girders.replace(bearing_stiffness=k, bearing_damping=d)
        q = p.replace(girders=g)
        tr = tv.run(q, tv.crossing(q, v), n_save=N_SAVE, throw=False)
        F0, M0 = tv.reference_loads(q)
        a = tv.vibration_amplitudes(q, tr, v)
        return (a["force_pole"] / F0 + a["torque_pole"] / M0, a["force_pole"] / F0,
                a["torque_pole"] / M0, a["torque_magnet"] / M0, tr.ok)  # fmt: skip

    t0 = time.perf_counter()
    out = jax.block_until_ready(jax.jit(jax.vmap(one))(kk.ravel(), dd.ravel(), vv.ravel()))
    elapsed = time.perf_counter() - t0
    J, fp, mp, mm, ok = (np.asarray(x).reshape(2, len(speeds_kmh)) for x in out)
    return {"J": J, "force_pole": fp, "torque_pole": mp, "torque_magnet": mm, "ok": ok}, elapsed


def add_arguments(ap):
    """``--no-progress`` (``--smoke``: two tuning steps, for tests)."""
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    t_start = time.perf_counter()
    p = tv.Params.transrapid()
    speed = SPEED_KMH / 3.6
    g0 = p.girders
    fd_names = ("bearing_damping",) if args.smoke else ("bearing_stiffness", "bearing_damping")
    grads = gradients(p, speed, fd_names)
    steps, rounds = (2, 1) if args.smoke else (25, 6)
    res, t_tune = run_tuning(p, speed, steps, rounds, progress=not args.no_progress)
    gt = res.params.girders
    ver, t_ver = verify(p, gt, VERIFY_KMH)
    f_nom = np.asarray(girders.rigid_natural_frequencies_hz(g0))
    f_tun = np.asarray(girders.rigid_natural_frequencies_hz(gt))

    def design(g, f):
        return {
            "bearing_stiffness_N_per_m": float(g.bearing_stiffness),
            "bearing_damping_N_s_per_m": float(g.bearing_damping),
            "static_compression_um": 1e6 * float(compression(p, g)),
            "damping_ratio_heave": float(damping_ratio(g)),
            "eigenfrequencies_hz": {"heave": float(f[0]), "pitch": float(f[1])},
        }

    tol = 1e-6
    c_t = float(compression(p, gt))
    within = bool(
        COMPRESSION_LIMITS_M[0] * (1 - tol) <= c_t <= COMPRESSION_LIMITS_M[1] * (1 + tol)
        and float(damping_ratio(gt)) <= ZETA_MAX * (1 + tol)
    )
    s = {
        "speed_kmh": SPEED_KMH,
        "measure": "J = RMS_pole(foundation force)/F0 + RMS_pole(foundation torque)/M0 at "
        "100 km/h (ideal FFT band-pass ±10 % around v/τ_p over the pass)",
        "gradient": grads,
        "limits": {
            "static_compression_um": [1e6 * x for x in COMPRESSION_LIMITS_M],
            "damping_ratio_max": ZETA_MAX,
            "bounds": {"bearing_stiffness": K_BOUNDS, "bearing_damping": D_BOUNDS},
        },
        "nominal": design(g0, f_nom),
        "tuned": design(gt, f_tun),
        "tuned_within_limits": within,
        "tuning": {
            "measure_start": float(res.loss_history[0]),
            "measure_end": float(res.loss),
            "reason": res.reason,
            "n_loss_evals": int(res.n_loss_evals),
            "n_grad_evals": int(res.n_grad_evals),
            "outer_rounds": int(res.n_outer_rounds),
            "multipliers": np.asarray(res.multipliers).tolist(),
            "time_s": t_tune,
        },
        "verification": {
            "speeds_kmh": list(VERIFY_KMH),
            "J_nominal": ver["J"][0].tolist(),
            "J_tuned": ver["J"][1].tolist(),
            "force_pole_over_F0": {
                "nominal": ver["force_pole"][0].tolist(),
                "tuned": ver["force_pole"][1].tolist(),
            },  # fmt: skip
            "torque_pole_over_M0": {
                "nominal": ver["torque_pole"][0].tolist(),
                "tuned": ver["torque_pole"][1].tolist(),
            },  # fmt: skip
            "torque_magnet_over_M0": {
                "nominal": ver["torque_magnet"][0].tolist(),
                "tuned": ver["torque_magnet"][1].tolist(),
            },  # fmt: skip
            "solver_ok": bool(np.all(ver["ok"])),
            "time_s": t_ver,
        },
        "smoke": bool(args.smoke),
    }
    i100 = VERIFY_KMH.index(SPEED_KMH)
    s["verification"]["resimulated_matches_tuning"] = bool(
        abs(ver["J"][1][i100] - float(res.loss)) <= 1e-6 * abs(float(res.loss))
    )
    s["total_time_s"] = time.perf_counter() - t_start

    plt = plotting.use_agg()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
    hist = res.param_history
    axes[0].plot(1e6 * full_load(p) / (2 * np.asarray(hist["girders.bearing_stiffness"])),
                 np.asarray(hist["girders.bearing_damping"]) / 1e6, "o-", ms=3)  # fmt: skip
    axes[0].axvspan(1e6 * COMPRESSION_LIMITS_M[0], 1e6 * COMPRESSION_LIMITS_M[1], color="g",
                    alpha=0.08, label="compression limits")  # fmt: skip
    axes[0].plot(s["nominal"]["static_compression_um"], float(g0.bearing_damping) / 1e6, "ks",
                 label="nominal")  # fmt: skip
    axes[0].plot(s["tuned"]["static_compression_um"], float(gt.bearing_damping) / 1e6, "r*",
                 ms=12, label="tuned")  # fmt: skip
    axes[0].set_xlabel("static compression under the full load [µm]")
    axes[0].set_ylabel("bearing damping per end [MN·s/m]")
    axes[0].set_title("tuning path")
    axes[0].legend(fontsize=8)
    res.plot(ax=axes[1])
    x = np.arange(len(VERIFY_KMH))
    axes[2].bar(x - 0.2, ver["J"][0], 0.4, label="nominal")
    axes[2].bar(x + 0.2, ver["J"][1], 0.4, label="tuned")
    axes[2].set_xticks(x, [f"{v:g} km/h" for v in VERIFY_KMH])
    axes[2].set_ylabel("J = pole-band RMS F/F0 + M/M0 [-]")
    axes[2].set_title("re-simulated")
    axes[2].legend(fontsize=8)
    for ax in (axes[0], axes[2]):
        ax.grid(alpha=0.3)
    path = plotting.save(fig, args.out / "tune_bearing_damping.png")

    g = grads
    print("Tuning the girder bearings against pole-period foundation vibration (100 km/h)")
    print(f"  J at the nominal bearing: {g['measure']:.5f} ({g['grad_time_s']:.1f} s for value "
          "and gradient with compile)")  # fmt: skip
    for k in g["grad"]:
        fd = f"{g['grad_fd'][k]:+.5e} (rel. diff {g['rel_diff'][k]:.1e})" if k in g["grad_fd"] \
            else "-"  # fmt: skip
        print(f"    dJ/d{k:18s} autodiff {g['grad'][k]:+.5e}   central FD {fd}   "
              f"elasticity {g['elasticity'][k]:+.3f}")  # fmt: skip
    for name in ("nominal", "tuned"):
        d = s[name]
        print(f"  {name:8s} k = {d['bearing_stiffness_N_per_m']:.4g} N/m "
              f"({d['static_compression_um']:.1f} µm), d = {d['bearing_damping_N_s_per_m']:.4g} "
              f"N·s/m (ζ = {d['damping_ratio_heave']:.3f}), f = "
              f"{d['eigenfrequencies_hz']['heave']:.1f} / {d['eigenfrequencies_hz']['pitch']:.1f} "
              "Hz")  # fmt: skip
    t = s["tuning"]
    print(
        f"  J {t['measure_start']:.5f} -> {t['measure_end']:.5f} ({t['n_loss_evals']} "
        f"evaluations, {t['time_s']:.0f} s; {t['reason']}); within limits: {within}"
    )
    print("  re-simulated (one batched call):   speed   J nominal   J tuned")
    for i, v in enumerate(VERIFY_KMH):
        print(f"                                    {v:5.0f}   {ver['J'][0][i]:.5f}     "
              f"{ver['J'][1][i]:.5f}")  # fmt: skip
    print(f"  wrote {path} and {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """The gradient check, then the tuned bearing (smoke: the tuning only runs)."""
    g = s["gradient"]
    t = s["tuned"]
    v = s["verification"]
    rows = [
        study.check(
            "gradient of the pole-band foundation measure against finite differences",
            ", ".join(f"{k} {d:.1e}" for k, d in g["rel_diff"].items()),
            max(g["rel_diff"].values()) < 1e-3,
            "rel. diff < 1e-3",
        ),
    ]
    if s.get("smoke"):
        # two optimiser steps only: a check that the tuning runs, not a tuned design
        return rows + [
            study.ours_only(
                "tuning (smoke: 2 optimiser steps, not a converged design; the full run is "
                "`python studies/tune_bearing_damping.py`, about 8 min)",
                f"J {s['tuning']['measure_start']:.3g} → {s['tuning']['measure_end']:.3g}",
            )
        ]
    return rows + [
        study.check(
            "tuned bearing lowers the measure at 80/100/120 km/h (re-simulated)",
            " / ".join(
                f"{a:.3g}→{b:.3g}" for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True)
            ),
            all(b < a for a, b in zip(v["J_nominal"], v["J_tuned"], strict=True))
            and s["tuned_within_limits"],
            "all lower, within limits",
            paper="(our tuning)",
        ),
        study.ours_only(
            "tuned bearing",
            f"{t['bearing_stiffness_N_per_m']:.3g} N/m, {t['bearing_damping_N_s_per_m']:.3g} N·s/m "
            f"({t['static_compression_um']:.0f} µm, ζ {t['damping_ratio_heave']:.2f})",
        ),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
