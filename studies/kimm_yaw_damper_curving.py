r"""KIMM urban maglev: two coupled, levitated EMS cars through the 60 m and 180 m test curves with
and without the inter-car yaw damper, on a smooth track and on seeded irregular ones, then a
gradient-based sizing of the damper's Fig. 4 curve (KIMM paper; docs/PAPERS.md §4; model
``maglev_jax.models.intercar_curving``).

1. The damper is sized first (so that the tuned damper joins the levitated runs of step 2): the
   tuning loss — the mean over both curves and both cars of (RMS yaw acceleration / RMS without
   damper)² — and the smooth maximum of the lateral gap (log-sum-exp over every bogie, saved
   time and curve, temperature 0.05 mm) on the smooth track, differentiated with respect to the
   damper curve's three coefficients (slope c1 below the knee, c2 above it, knee velocity v_k)
   by forward-mode autodiff through the diffrax solve (``ForwardMode``: three tangents, one
   pass) and checked against central finite differences; ``maglev_jax.tune`` minimises the
   loss over c1 ∈ [3e4, 3e6] N·s/m, c2 ∈ [0, 3e4] N·s/m, v_k ∈ [0.01, 0.3] m/s, starting from
   a milder damper (1e5, 1e4, 0.1), subject to the smooth maximum lateral gap ≤ 1.10 × the
   undamped train's maximum (the damper must not cost curving safety; always below the 13.5 mm
   contact margin).
   The tuning runs on the model's held-gap reduction (``levitation=False``: 3 000 instead of
   48 000 solver steps per R60 run; the levitated model's lateral response differs from it by
   under 1 %, an own-check row below).
2. The levitated model (32 magnet points, each an EMS block with its current, observer and voltage
   law) on both KIMM curves — R = 60 m entered through 200 m-radius arcs at 20 km/h with 2° cant,
   R = 180 m with 30 m clothoids at 40 km/h with 2.5° cant (Table 1; the text's 3° is the test
   track's: a sensitivity row) — without damper, with the preset damper and with the tuned one, on
   the smooth track and on ``--seeds`` irregular ones (German low-disturbance spectra, ORE B176,
   docs/RIDE.md: vertical profile and alignment with independent phases, wavelengths 3–30 m; one
   vmapped call per curve, at rtol 1e-6, atol 1e-7: ``LEVITATED_TOL``, two thirds of the steps of
   rtol 1e-7, the metrics within 2.2e-5 of a rtol 1e-9 run). Metrics as the paper measured them
   (§3.3), per run: the peak yaw acceleration of the cars (max over both cars while their centres
   are within the curve: from the first curvature change less 4.5 m to the last plus 4.5 m and a
   quarter yaw period of travel — the peaks the curvature changes cause, not those the
   irregularities raise on the tangents; the whole run's peak is in ``details``), the lateral
   acceleration a car-fixed accelerometer over the end bogies reads — RMS with its quasi-static part
   and ISO 2631 Wd-weighted (the weighting's 0.4 Hz high-pass removes the curving part: the
   *vibration*) over the whole run, the maximum lateral gap of the bogies next to the damper (4 and
   5), the largest peak-to-peak swing of any magnet point's vertical gap and coil current. The
   summary gives seed means (``summary.json`` keys), spreads and the smooth-track values
   (``details``).
3. Where the effects stay small, why: the kinematic share of the peak yaw acceleration (a car
   whose end bogies follow the track yaws at V²(κ(s + a) − κ(s − a))/(2a), a = 4.5 m, whatever
   the damper does), and, on the held-gap model, what damped lateral air springs (1.7e3 N·s/m,
   the EMS switch model's assumption; KIMM gives stiffness only) and the text's 3° cant for R180
   change.

Writes ``kimm_yaw_acceleration.png``, ``kimm_lateral_gap.png``, ``kimm_levitation.png`` and
``summary.json`` to ``--out`` (default ``results/kimm_yaw_damper_curving/``) and prints the
headline table.
"""

from __future__ import annotations

import functools
import math
import time

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import drives, plotting, study, tune
from maglev_jax.guideway import geometry as ge
from maglev_jax.guideway import spectra
from maglev_jax.guideway.profiles import synthesize
from maglev_jax.models import intercar_curving as ic
from maglev_jax.ride import iso2631

CURVES = ("R60", "R180")
RADII = {"R60": 60.0, "R180": 180.0}
DAMPERS = ("without_damper", "with_damper", "tuned")
TAU = 5e-5  # m, smooth-maximum temperature of the lateral gap
GAP_GROWTH = 1.10  # default gap limit: this factor times the undamped train's maximum gap
DAMPER = ("damper_c", "damper_c_blowoff", "damper_knee_velocity")  # tuned fields [SI]
# c2 ≤ c1 everywhere in the box (the class refuses a relief slope above c1)
BOUNDS = {"damper_c": (3e4, 3e6), "damper_c_blowoff": (0.0, 3e4),
          "damper_knee_velocity": (0.01, 0.3)}  # fmt: skip
TUNE_START = (1e5, 1e4, 0.1)  # a milder damper than the preset, inside the box: the start
TUNE_STEPS, TUNE_ROUNDS, TUNE_TOL = 15, 4, 1e-5  # per outer round; augmented-Lagrangian rounds
TOL, TOL_CHECK = (1e-7, 1e-8), (1e-9, 1e-11)  # (rtol, atol) of the runs and of the re-check
#: (rtol, atol) of the levitated runs: their headline metrics (peak yaw acceleration, Wd RMS,
#: gaps, current swing) agree with a TOL_CHECK run to 2.2e-5 relative (TOL: 1.5e-6; rtol 1e-5:
#: 1.7e-4), on the R60 seeded track where they differ most, with 69 103 steps against TOL's
#: 101 802 (R180: 2.3e-7; tests/test_study_kimm_yaw_damper_curving.py, docs/performance.md)
LEVITATED_TOL = (1e-6, 1e-7)
C_AIR_Y_DAMPED = 1.7e3  # N·s/m, the sensitivity row's lateral air-spring damping
CANT_TEXT_R180 = math.radians(3.0)  # KIMM §2.1's "38" (OCR for 3°): the test track's cant
IRREGULARITY = dict(level="low", wavelengths=(3.0, 30.0), dx=0.25, margin=40.0)
FLOOR_X = 4.5  # m, the accelerometers over the end bogies (ic.outputs' lateral_acc_floor)
YAW_QUARTER_PERIOD = 0.3  # s, a quarter of the ≈ 1.2 s car-yaw period (the peak window)

STUDY = study.Study("kimm_yaw_damper_curving", paper="kimm", kind="reproduction", order=1,
                    args=("--no-progress",))  # fmt: skip


def damper(q) -> dict:
    """The damper fields of ``q`` (the part of the design the evaluations take traced)."""
    return {k: jnp.asarray(getattr(q, k), jnp.float64) for k in DAMPER}


def curves(cant_r180=None):
    """The two KIMM alignments (a list, and stacked for vmap) and their speeds [m/s]."""
    als = [ge.CompoundAlignment.kimm_curve(RADII[k]) for k in CURVES]
    if cant_r180 is not None:
        als[1] = ge.CompoundAlignment.kimm_curve(180.0, cant=cant_r180)
    stacked = jax.tree.map(lambda *a: jnp.stack(a), *als)
    speeds = jnp.array([ge.KIMM_TEST_SPEED[RADII[k]] for k in CURVES])
    return als, stacked, speeds


# Held-gap runs (tuning, sensitivities) --------------------------------------------------------


def make_evaluate(p, n_save, adjoint=None):
    """Outputs of both curves for one damper on the held-gap model, one vmapped diffrax call:
    (fields {name: value}, alignments, speeds, (rtol, atol)) -> {name: (2, n_save, ...)}
    (compiled once; the fields, alignments and tolerances are traced)."""

    def one(fields, al, v, tol):
        tr = ic.run(p.replace(**fields), drives.ConstantSpeed(v), al, n_save=n_save, rtol=tol[0],
                    atol=tol[1], throw=False, adjoint=adjoint)  # fmt: skip
        out = {k: tr.outputs[k] for k in ("yaw_acc", "lateral_gap", "lateral_acc_floor")}
        out["ok"] = tr.ok
        return out

    return jax.jit(jax.vmap(one, in_axes=(None, 0, 0, None)))


def rms_yaw(out):
    """RMS yaw acceleration per curve and car [rad/s²], shape (2, 2)."""
    return jnp.sqrt(jnp.mean(out["yaw_acc"] ** 2, axis=1))


def smooth_max_gap(out):
    a = jnp.sqrt(out["lateral_gap"] ** 2 + 1e-14)
    return TAU * jax.nn.logsumexp(a.ravel() / TAU)


# Levitated runs on smooth and irregular tracks ------------------------------------------------


def irregularities(al, keys):
    """Seeded irregular tracks along ``al`` (module docstring), one per key, stacked; the first
    key's profile is scaled to zero (the smooth track)."""
    c = IRREGULARITY
    longest, shortest = c["wavelengths"][1], c["wavelengths"][0]
    band = dict(omega_min=2 * np.pi / longest, omega_max=2 * np.pi / shortest)
    length = float(al.length) + 2 * c["margin"] + 40.0
    vertical = functools.partial(spectra.german, level=c["level"], direction="vertical")
    lateral = functools.partial(spectra.german, level=c["level"], direction="alignment")

    def one(key):
        return synthesize(key, vertical, length, c["dx"], alignment=lateral, x0=-c["margin"],
                          **band)  # fmt: skip

    prof = jax.vmap(one)(keys)
    scale = jnp.ones(len(keys)).at[0].set(0.0)[:, None]
    prof = eqx.tree_at(lambda q: (q.elevation, q.alignment), prof,
                       (prof.elevation * scale, prof.alignment * scale))  # fmt: skip
    return ic.Track(jax.tree.map(lambda a: jnp.broadcast_to(a, (len(keys),) + a.shape), al), prof)


LEVITATED_OUTPUTS = ("car_position", "yaw_acc", "lateral_acc", "lateral_acc_floor", "lateral_gap",
                     "magnet_offsets", "vertical_gap", "current", "damper_force")  # fmt: skip


def make_levitated(p, n_save, tol=LEVITATED_TOL):
    """(damper fields stacked (n_d,), tracks stacked (n_t,), speed) -> outputs (n_d, n_t, n_save,
    ...) of the levitated model, one compiled vmapped call at ``tol`` = (rtol, atol)."""

    def one(fields, track, v):
        tr = ic.run(p.replace(**fields), drives.ConstantSpeed(v), track, n_save=n_save,
                    rtol=tol[0], atol=tol[1], throw=False, max_steps=400_000)  # fmt: skip
        out = {k: tr.outputs[k] for k in LEVITATED_OUTPUTS}
        out["ok"] = tr.ok
        out["t"] = tr.ts
        return out

    per_track = jax.vmap(one, in_axes=(None, 0, None))
    return jax.jit(jax.vmap(per_track, in_axes=(0, None, None)))


def curve_window(al, speed) -> tuple[float, float]:
    """The car-centre positions [m] over which the yaw-acceleration peak is taken: from the
    first curvature change less the end bogie's offset to the last change plus that offset and
    a quarter of the car-yaw period of travel (the peaks the curvature changes cause; the
    irregular tangents before and after the curve excluded)."""
    cp = change_points(al)
    return float(cp.min() - FLOOR_X), float(cp.max() + FLOOR_X + speed * YAW_QUARTER_PERIOD)


def run_metrics(o, k_d, k_t, window) -> dict:
    """Headline numbers of one levitated run (numpy outputs ``o``; damper k_d, track k_t; the
    peak yaw acceleration over the car-centre ``window`` [m] of :func:`curve_window`)."""
    g = lambda name: o[name][k_d, k_t]  # noqa: E731
    dt = float(g("t")[1] - g("t")[0])
    s = g("car_position")
    in_curve = (s >= window[0]) & (s <= window[1])  # (T, 2 cars)
    yaw = np.abs(g("yaw_acc"))
    a = g("lateral_acc_floor")  # (T, 2 cars, 2 points)
    aw = np.asarray(iso2631.weighted_rms_series(a, dt, "Wd", axis=0))
    gap_b = np.abs(g("lateral_gap")[:, list(ic.DAMPER_BOGIES)])
    return {
        "peak_yaw_acc": float(np.where(in_curve, yaw, 0.0).max()),
        "peak_yaw_acc_per_car": np.where(in_curve, yaw, 0.0).max(axis=0).tolist(),
        "peak_yaw_acc_whole_run": float(yaw.max()),
        "rms_lateral_acc": float(np.sqrt(np.mean(a**2))),
        "rms_lateral_vibration_acc": float(np.sqrt(np.mean(aw**2))),
        "rms_lateral_vibration_acc_per_point": aw.tolist(),
        "max_lateral_gap_mm": 1e3 * float(gap_b.max()),
        "max_lateral_gap_any_bogie_mm": 1e3 * float(np.abs(g("lateral_gap")).max()),
        "gap_swing_mm": 1e3 * float(np.ptp(g("vertical_gap"), axis=0).max()),
        "current_swing_a": float(np.ptp(g("current"), axis=0).max()),
        "min_vertical_gap_mm": 1e3 * float(g("vertical_gap").min()),
        "max_damper_force_N": float(np.abs(g("damper_force")).max()),
        "solver_ok": bool(g("ok")),
    }


def spread(values) -> dict:
    v = np.asarray(values, float)
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
            "min": float(v.min()), "max": float(v.max()), "per_seed": v.tolist()}  # fmt: skip


def kinematic_yaw_acc(al, speed, a=FLOOR_X) -> float:
    """Peak yaw acceleration [rad/s²] of a rigid body whose points at ±a follow the centreline:
    V²·(κ(s + a) − κ(s − a))/(2a), maximised over s (numpy; module docstring, step 3)."""
    s = np.linspace(-20.0, float(al.length) + 20.0, 20001)
    k = lambda x: np.asarray(al.curvature(jnp.asarray(x)))  # noqa: E731
    return float(np.max(np.abs(speed**2 * (k(s + a) - k(s - a)) / (2 * a))))


def change_points(al):
    """Element boundaries where κ or dκ/ds changes [m] (numpy)."""
    kp = np.asarray(al.key_points())
    e = 1e-6
    dk = np.abs(np.asarray(al.curvature(kp + e)) - np.asarray(al.curvature(kp - e)))
    dr = np.abs(np.asarray(al.curvature_rate(kp + e)) - np.asarray(al.curvature_rate(kp - e)))
    return kp[(dk > 1e-9) | (dr > 1e-12)]


def peak_positions(o, k_d, al) -> dict:
    """Car-centre positions [m] of each car's positive and negative yaw-acceleration peaks on the
    smooth track and their offsets from the nearest curvature change."""
    cp = change_points(al)
    cars = []
    for car in range(2):
        s, a = o["car_position"][k_d, 0][:, car], o["yaw_acc"][k_d, 0][:, car]
        pos = [float(s[np.argmax(a)]), float(s[np.argmin(a)])]
        off = [float((x - cp)[np.argmin(np.abs(x - cp))]) for x in pos]
        cars.append({"at_m": pos, "after_nearest_change_m": off})
    return {"curvature_changes_m": cp.tolist(), "cars": cars}


def add_arguments(ap):
    """The tuning's gap limit, the number of seeds and ``--no-progress`` (``--smoke``: coarse
    saves, one seed, a short tuning, for tests)."""
    ap.add_argument("--gap-limit-mm", type=float, default=None,
                    help="tuning limit on the lateral gap (default: 1.10 x undamped)")  # fmt: skip
    ap.add_argument("--seeds", type=int, default=None,
                    help="irregular tracks per curve (default 4; --smoke: 1)")  # fmt: skip
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    n_save = 801 if args.smoke else 2401  # the held-gap runs too: peaks compared at one sampling
    n_seeds = args.seeds if args.seeds is not None else (1 if args.smoke else 4)
    if n_seeds < 1:
        raise ValueError(f"--seeds must be >= 1; got {n_seeds}")
    steps, rounds = (2, 1) if args.smoke else (TUNE_STEPS, TUNE_ROUNDS)
    t_start = time.perf_counter()

    p = ic.Params.kimm_urban()
    held = p.replace(levitation=False)
    preset, off = damper(p), damper(ic.Params.kimm_urban(damper=False))
    als, stacked, speeds = curves()
    tol = jnp.asarray(TOL)

    # 1. tuning on the held-gap reduction ---------------------------------------------------
    evaluate = make_evaluate(held, n_save)
    t0 = time.perf_counter()
    h_off = jax.block_until_ready(evaluate(off, stacked, speeds, tol))
    t_held_first = time.perf_counter() - t0
    h_on = evaluate(preset, stacked, speeds, tol)
    rms0 = rms_yaw(h_off)
    gap0 = 1e3 * float(np.abs(np.asarray(h_off["lateral_gap"])).max())
    gap_limit_mm = GAP_GROWTH * gap0 if args.gap_limit_mm is None else args.gap_limit_mm
    gap_limit_mm = min(gap_limit_mm, 1e3 * ic.GAP_LIMIT)
    evaluate_fwd = make_evaluate(held, n_save, adjoint=diffrax.ForwardMode())

    def both(theta):
        out = evaluate_fwd(dict(zip(DAMPER, theta, strict=True)), stacked, speeds, tol)
        return jnp.stack([jnp.mean((rms_yaw(out) / rms0) ** 2), smooth_max_gap(out)])

    @jax.jit
    def values_and_grads(theta):
        """(loss [-], smooth max gap [m]) and their Jacobian (2, 3) by autodiff."""
        jac, values = jax.jacfwd(lambda th: (both(th), both(th)), has_aux=True)(theta)
        return values, jac

    theta0 = jnp.stack([preset[k] for k in DAMPER])
    t0 = time.perf_counter()
    values0, jac0 = (np.asarray(v) for v in jax.block_until_ready(values_and_grads(theta0)))
    t_grad = time.perf_counter() - t0
    rel_step = 1e-3
    fd = np.zeros((2, 3))
    for i in range(3):  # in units of the preset value: a relative step for every coefficient
        x0 = float(theta0[i])
        fd[:, i] = study.central_difference(
            lambda u, i=i, x0=x0: np.asarray(values_and_grads(theta0.at[i].set(u * x0))[0]),
            1.0, rel_step) / x0  # fmt: skip
    grad_rel_err = float(np.max(np.abs(jac0 - fd) / np.maximum(np.abs(fd), 1e-300)))

    def loss(q):
        out = evaluate_fwd(damper(q), stacked, speeds, tol)
        return jnp.mean((rms_yaw(out) / rms0) ** 2), smooth_max_gap(out)

    t0 = time.perf_counter()
    res = tune.minimize(
        loss,
        held.replace(**dict(zip(DAMPER, TUNE_START, strict=True))),
        free=BOUNDS,
        constraints=lambda q, gap: gap - 1e-3 * gap_limit_mm,
        has_aux=True,
        mode="forward",
        steps=steps,
        outer_rounds=rounds,
        tol=TUNE_TOL,
        progress=not args.no_progress,
    )
    t_tune = time.perf_counter() - t0
    tuned = damper(res.params)
    h_tuned = evaluate(tuned, stacked, speeds, jnp.asarray(TOL_CHECK))
    loss_check = float(jnp.mean((rms_yaw(h_tuned) / rms0) ** 2))
    gap_check = 1e3 * float(np.abs(np.asarray(h_tuned["lateral_gap"])).max())

    # sensitivities on the held-gap model: damped lateral air springs, the text's cant
    sens = {}
    for name, extra, st in (("c_air_y_damped", {"c_air_y": C_AIR_Y_DAMPED}, stacked),
                            ("cant_3deg", {}, curves(CANT_TEXT_R180)[1])):  # fmt: skip
        pair = [evaluate({**d, **extra} if extra else d, st, speeds, tol) for d in (off, preset)]
        sens[name] = {
            c: {
                "peak_yaw_acc": [float(np.abs(np.asarray(o["yaw_acc"][k])).max()) for o in pair],
                "max_lateral_gap_mm": [
                    1e3 * float(np.abs(np.asarray(o["lateral_gap"][k])).max()) for o in pair
                ],
            }
            for k, c in enumerate(CURVES)
        }

    # 2. levitated runs: three dampers × (smooth + seeded tracks), one call per curve --------
    make = make_levitated(p, n_save)
    dampers = jax.tree.map(lambda *a: jnp.stack(a), off, preset, tuned)
    keys = jax.random.split(jax.random.key(19), n_seeds + 1)
    out, t_lev = {}, {}
    for k, c in enumerate(CURVES):
        t0 = time.perf_counter()
        tracks = irregularities(als[k], keys)
        o = make(dampers, tracks, speeds[k])
        out[c] = jax.tree.map(np.asarray, jax.block_until_ready(o))
        t_lev[c] = time.perf_counter() - t0
    windows = {c: curve_window(als[k], float(speeds[k])) for k, c in enumerate(CURVES)}
    per_run = {
        c: [[run_metrics(out[c], d, t, windows[c]) for t in range(n_seeds + 1)] for d in range(3)]
        for c in CURVES
    }
    keys_out = ("peak_yaw_acc", "rms_lateral_vibration_acc", "max_lateral_gap_mm",
                "gap_swing_mm", "current_swing_a", "rms_lateral_acc")  # fmt: skip
    seeded = {c: {DAMPERS[d]: {m: spread([r[m] for r in per_run[c][d][1:]]) for m in keys_out}
                  for d in range(3)} for c in CURVES}  # fmt: skip
    smooth = {c: {DAMPERS[d]: per_run[c][d][0] for d in range(3)} for c in CURVES}
    solver_ok = all(r["solver_ok"] for c in CURVES for d in per_run[c] for r in d)

    # levitated against held on the smooth track (damper off and preset)
    def held_metric(h, k):
        a = np.asarray(h["yaw_acc"][k])
        return float(np.abs(a).max()), 1e3 * float(
            np.abs(np.asarray(h["lateral_gap"][k])[:, list(ic.DAMPER_BOGIES)]).max()
        )

    lev_vs_held = {}
    for k, c in enumerate(CURVES):
        rows = {}
        for d, h in ((0, h_off), (1, h_on)):
            pk, gp = held_metric(h, k)
            m = smooth[c][DAMPERS[d]]
            rows[DAMPERS[d]] = {"peak_yaw_acc": [m["peak_yaw_acc_whole_run"], pk],
                                "max_lateral_gap_mm": [m["max_lateral_gap_mm"], gp]}  # fmt: skip
        lev_vs_held[c] = rows
    lev_held_dev = max(abs(v[0] / v[1] - 1) for c in CURVES for d in lev_vs_held[c].values()
                       for v in d.values())  # fmt: skip
    kinematic = {c: kinematic_yaw_acc(als[k], float(speeds[k])) for k, c in enumerate(CURVES)}

    def shaped(metric):
        return {c: {d: seeded[c][d][metric]["mean"] for d in DAMPERS[:2]} for c in CURVES}

    s = {key: shaped(key) for key in keys_out[:5]}
    s["rms_lateral_acc"] = shaped("rms_lateral_acc")
    s["tuned_damper"] = {
        **{k: float(tuned[k]) for k in DAMPER},
        "start": dict(zip(DAMPER, TUNE_START, strict=True)),
        "bounds": BOUNDS,
        "gap_limit_mm": gap_limit_mm,
        "loss_start": float(res.loss_history[0]),
        "loss_end": float(res.loss),
        "reason": res.reason,
        "n_solves": int(res.n_loss_evals),
        "time_s": t_tune,
        "model": "held-gap reduction, smooth track",
        "resimulated": {
            "rtol_atol": TOL_CHECK,
            "loss": loss_check,
            "max_lateral_gap_any_bogie_mm": gap_check,
            "within_gap_limit": bool(gap_check <= gap_limit_mm * (1 + 1e-9)),
            "levitated_seed_means": {
                c: {m: seeded[c]["tuned"][m]["mean"] for m in keys_out} for c in CURVES
            },  # fmt: skip
        },
        "gradient_check": {
            "at": {k: float(preset[k]) for k in DAMPER},
            "values": values0.tolist(),
            "autodiff": {"loss": jac0[0].tolist(), "smooth_max_gap": jac0[1].tolist()},
            "central_fd": {"loss": fd[0].tolist(), "smooth_max_gap": fd[1].tolist()},
            "fd_relative_step": rel_step,
            "max_relative_error": grad_rel_err,
            "time_s": t_grad,
        },
    }
    s["details"] = {
        "seeds": n_seeds,
        "seeded": seeded,
        "smooth_track": smooth,
        "levitated_vs_held": {"runs": lev_vs_held, "max_relative_deviation": lev_held_dev},
        "kinematic_peak_yaw_acc": kinematic,
        "sensitivity_held": sens,
        "peak_yaw_window_m": windows,
        "peak_positions_smooth": {
            c: {DAMPERS[d]: peak_positions(out[c], d, als[k]) for d in range(2)}
            for k, c in enumerate(CURVES)
        },
        "speeds_m_s": {c: float(speeds[k]) for k, c in enumerate(CURVES)},
        "contact_limit_mm": 1e3 * ic.GAP_LIMIT,
        "irregularity": {**IRREGULARITY, "spectrum": "German (ORE B176)", "seed_key": 19},
        "rms_lateral_vibration_acc_is": "ISO 2631 Wd-weighted RMS of the car-fixed lateral "
        "accelerometers over the end bogies (F_y/m + x·yaw_acc + g·roll), mean square over both "
        "cars and both points",
        "swings_are": "largest peak-to-peak over the run of any magnet point's vertical gap and "
        "coil current (all 32 points)",
        "solver_ok": solver_ok,
        "times_s": {
            "held_first_call_with_compile": t_held_first,
            "levitated_per_curve": t_lev,
            "n_levitated_runs_per_curve": 3 * (n_seeds + 1),
        },  # fmt: skip
        "n_save": n_save,
        "smoke": bool(args.smoke),
    }
    s["details"]["total_time_s"] = time.perf_counter() - t_start
    paths = plot(args.out, als, out, gap_limit_mm)
    report(s, speeds, gap_limit_mm, paths, args.out)
    return s


def report(s, speeds, gap_limit_mm, paths, out_dir):
    d = s["details"]
    print("KIMM two-car levitated EMS train through the test curves, inter-car yaw damper")
    print(f"  {d['seeds']} irregular tracks per curve (German low, 3–30 m) + the smooth one; "
          f"levitated runs per curve {d['times_s']['levitated_per_curve']}")  # fmt: skip
    print("                                     without      with   change     tuned")
    rows = (("peak yaw acc [rad/s²]", "peak_yaw_acc", ".4f"),
            ("RMS lateral acc (raw) [m/s²]", "rms_lateral_acc", ".4f"),
            ("Wd lateral vibration [m/s²]", "rms_lateral_vibration_acc", ".4f"),
            ("max gap bogie 4/5 [mm]", "max_lateral_gap_mm", ".2f"),
            ("vertical gap swing [mm]", "gap_swing_mm", ".3f"),
            ("current swing [A]", "current_swing_a", ".2f"))  # fmt: skip
    for k, c in enumerate(CURVES):
        print(f"  {c} at {float(speeds[k]) * 3.6:.0f} km/h (seed means; smooth track in brackets)")
        for label, key, f in rows:
            a, b, t = (d["seeded"][c][x][key]["mean"] for x in DAMPERS)
            sa, sb = (d["smooth_track"][c][x][key] for x in DAMPERS[:2])
            print(f"    {label:31s} {a:9{f}} {b:9{f}} {100 * (b / a - 1):+7.1f} % {t:9{f}}"
                  f"   [{sa:{f}} → {sb:{f}}]")  # fmt: skip
        print(f"    kinematic yaw acc of the end-bogie chord {d['kinematic_peak_yaw_acc'][c]:.4f}")
    g = s["tuned_damper"]["gradient_check"]
    print(f"  gradient at the preset (autodiff vs central FD): max relative error "
          f"{g['max_relative_error']:.1e} ({g['time_s']:.1f} s with compile)")  # fmt: skip
    td = s["tuned_damper"]
    print(f"  tuned (held-gap model): c1 {td['damper_c']:.4g}, c2 {td['damper_c_blowoff']:.4g} "
          f"N·s/m, knee {td['damper_knee_velocity']:.3g} m/s; loss {td['loss_start']:.4f} -> "
          f"{td['loss_end']:.4f}, re-simulated {td['resimulated']['loss']:.4f}, max gap "
          f"{td['resimulated']['max_lateral_gap_any_bogie_mm']:.2f} mm (limit "
          f"{gap_limit_mm:.2f}; {td['n_solves']} solves, {td['time_s']:.0f} s; "
          f"{td['reason']})")  # fmt: skip
    print(f"  levitated vs held-gap model (smooth track): max deviation "
          f"{d['levitated_vs_held']['max_relative_deviation']:.2%}")  # fmt: skip
    print(f"  wrote {', '.join(str(x) for x in paths)} and {out_dir / 'summary.json'}")


def seed_cuts(seeded, metric) -> str:
    """The damper's cut of ``metric`` per seed, as 'cut per seed a…b'."""
    cut = 1 - np.divide(seeded["with_damper"][metric]["per_seed"],
                        seeded["without_damper"][metric]["per_seed"])  # fmt: skip
    return f"cut per seed {cut.min():.1%}…{cut.max():.1%}"


def _cut(pair):
    return 1 - pair["with_damper"] / pair["without_damper"]


def headline(s: dict) -> list[study.Row]:
    """Per curve, the damper's effect on peak yaw acceleration, lateral vibration and the gap
    (reproduced); the levitation's swings and the kinematic share (reported); the sensitivity
    rows; the gradient check, the tuned damper and levitated-vs-held (own checks)."""
    d = s["details"]
    rows = []
    n = d["seeds"]
    cond = f"mean of {n} irregular tracks, levitated model"
    for c in CURVES:
        pk, vib = s["peak_yaw_acc"][c], s["rms_lateral_vibration_acc"][c]
        gap = s["max_lateral_gap_mm"][c]
        limit = d["contact_limit_mm"]
        sp = functools.partial(seed_cuts, d["seeded"][c])
        rows += [
            study.holds(
                f"{c}: the damper lowers the peak yaw acceleration",
                "clearly",
                f"{pk['without_damper']:.3g} → {pk['with_damper']:.3g} rad/s² "
                f"({-_cut(pk):+.1%}; {sp('peak_yaw_acc')})",
                _cut(pk) >= 0.1,
                "clearly: ≥ 10 % lower",
                note=f"{cond}; the preset damper is assumed (Fig. 4's shape, its numbers not "
                f"in the text); the track forces {d['kinematic_peak_yaw_acc'][c]:.3g} rad/s² "
                "kinematically",
            ),
            study.holds(
                f"{c}: the damper lowers the RMS lateral vibration",
                "markedly lower",
                f"{vib['without_damper']:.3g} → {vib['with_damper']:.3g} m/s² Wd "
                f"({-_cut(vib):+.1%}; {sp('rms_lateral_vibration_acc')})",
                _cut(vib) >= 0.1,
                "≥ 10 % lower",
                note=f"{cond}; ISO 2631 Wd removes the quasi-static curving part",
            ),
            study.holds(
                f"{c}: lateral gap of the bogie next to the damper, with and without it",
                "within the allowable range",
                f"{gap['without_damper']:.3g} / {gap['with_damper']:.3g} mm",
                0.0 <= max(gap["with_damper"], gap["without_damper"]) <= limit,
                f"both ≤ the {limit:g} mm contact limit",
                note=cond,
            ),
            study.ours_only(
                f"{c}: vertical gap / coil current swing of the levitation loops",
                f"{s['gap_swing_mm'][c]['with_damper']:.3g} mm / "
                f"{s['current_swing_a'][c]['with_damper']:.3g} A",
                note=f"{cond}, with the damper; smooth track: "
                f"{d['smooth_track'][c]['with_damper']['gap_swing_mm']:.3g} mm / "
                f"{d['smooth_track'][c]['with_damper']['current_swing_a']:.3g} A",
            ),
        ]
        sa = d["sensitivity_held"]["c_air_y_damped"][c]["peak_yaw_acc"]
        rows.append(study.ours_only(
            f"{c}: peak yaw acceleration with damped lateral air springs (1.7e3 N·s/m)",
            f"{sa[0]:.3g} → {sa[1]:.3g} rad/s² (−{1 - sa[1] / sa[0]:.1%})",
            note="held-gap model, smooth track; KIMM gives the springs' stiffness only",
        ))  # fmt: skip
    sc = d["sensitivity_held"]["cant_3deg"]["R180"]
    rows.append(study.ours_only(
        "R180 with the text's 3° cant: peak yaw acc, max lateral gap (without → with damper)",
        f"{sc['peak_yaw_acc'][0]:.3g} → {sc['peak_yaw_acc'][1]:.3g} rad/s², "
        f"{sc['max_lateral_gap_mm'][0]:.3g} → {sc['max_lateral_gap_mm'][1]:.3g} mm",
        paper="3° (text) / 2.5° (Table 1)",
        note="held-gap model, smooth track; the reproduction uses Table 1's 2.5°",
    ))  # fmt: skip
    t = s["tuned_damper"]
    g = t["gradient_check"]
    dev = d["levitated_vs_held"]["max_relative_deviation"]
    rows += [
        study.check(
            "levitated model against its held-gap reduction (smooth track)",
            f"peak yaw acc and gap bogie 4/5 within {dev:.2%}",
            dev < 0.02,
            "< 2 %",
        ),
        study.check(
            "tuning loss gradient against finite differences",
            f"max rel. error {g['max_relative_error']:.1e}",
            g["max_relative_error"] < 1e-3,
            "< 1e-3",
        ),
        study.check(
            "tuned damper re-simulated within the gap limit",
            f"c1 {t['damper_c']:.3g}, c2 {t['damper_c_blowoff']:.3g} N·s/m, knee "
            f"{t['damper_knee_velocity']:.3g} m/s; max gap "
            f"{t['resimulated']['max_lateral_gap_any_bogie_mm']:.2f} mm ≤ {t['gap_limit_mm']:.2f}",
            t["resimulated"]["within_gap_limit"],
            "re-simulated",
            paper="(our tuning)",
        ),
    ]
    return rows


def mark_changes(ax, al):
    """Grey lines at the curvature changes, labelled with the element that starts there."""
    for x in change_points(al):
        ax.axvline(x, color="0.6", lw=0.8, zorder=0)
        k, rate = float(al.curvature(x + 1e-6)), float(al.curvature_rate(x + 1e-6))
        text = "clothoid" if rate != 0 else ("tangent" if k == 0 else f"R {1 / abs(k):.0f} m")
        ax.annotate(f"→ {text}", (x, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                    ha="left", va="top", color="0.4", rotation=90)  # fmt: skip


def plot(out_dir, als, out, gap_limit_mm):
    plt = plotting.use_agg()
    styles = (("without damper", "-", "C0"), ("with damper", "--", "C1"), ("tuned", ":", "C2"))
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharey="row")
    for k, c in enumerate(CURVES):
        o = out[c]
        for car in range(2):
            ax = axes[k, car]
            for d, (label, ls, color) in enumerate(styles):
                s = o["car_position"][d, 0][:, car]
                ax.plot(s, o["yaw_acc"][d, 0][:, car], ls, color=color, label=f"{label}, smooth")
                if o["yaw_acc"].shape[1] > 1 and d < 2:
                    ax.plot(s, o["yaw_acc"][d, 1][:, car], ls, color=color, lw=0.6, alpha=0.5,
                            label=f"{label}, irregular track 1")  # fmt: skip
            mark_changes(ax, als[k])
            ax.set_title(f"{c}: car {car + 1} (Mc{car + 1}); grey: curvature changes")
            ax.set_xlabel("car-centre position along the track [m]")
            ax.grid(alpha=0.3)
        axes[k, 0].set_ylabel("yaw acceleration [rad/s²]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("KIMM: yaw acceleration of the car bodies (levitated model)")
    fig.tight_layout()
    p1 = plotting.save(fig, out_dir / "kimm_yaw_acceleration.png")

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    b = ic.DAMPER_BOGIES[0]
    for k, c in enumerate(CURVES):
        ax, o = axes[k], out[c]
        for d, (label, _, color) in enumerate(styles):
            s = o["car_position"][d, 0][:, 0]
            for j, (point, ls) in enumerate((("front", "-"), ("rear", "--"))):
                ax.plot(s, 1e3 * o["magnet_offsets"][d, 0][:, b, j], ls, color=color, lw=1.0,
                        label=f"{label}, {point} magnets")  # fmt: skip
        mark_changes(ax, als[k])
        for y in (gap_limit_mm, -gap_limit_mm):
            ax.axhline(y, color="k", ls="-.", lw=0.8)
        for y in (1e3 * ic.GAP_LIMIT, -1e3 * ic.GAP_LIMIT):
            ax.axhline(y, color="r", ls="--", lw=0.8)
        ax.set_title(f"{c}: lateral gap of bogie {b + 1} (car 1's rear bogie, next to the "
                     "damper), smooth track; dash-dot: tuning limit, red: contact")  # fmt: skip
        ax.set_xlabel("car 1 centre position along the track [m]")
        ax.set_ylabel("magnet–rail lateral offset Δy [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3, loc="lower center")
    fig.tight_layout()
    p2 = plotting.save(fig, out_dir / "kimm_lateral_gap.png")

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex="col")
    names = ("left front", "left rear", "right front", "right rear")
    for k, c in enumerate(CURVES):
        o = out[c]
        s = o["car_position"][1, 0][:, 0]
        for j, name in enumerate(names):
            axes[0, k].plot(s, 1e3 * o["vertical_gap"][1, 0][:, b, j], lw=1.0, label=name)
            axes[1, k].plot(s, o["current"][1, 0][:, b, j], lw=1.0, label=name)
        if o["vertical_gap"].shape[1] > 1:
            axes[0, k].plot(s, 1e3 * o["vertical_gap"][1, 1][:, b, 0], color="0.5", lw=0.6,
                            label="left front, irregular track 1")  # fmt: skip
        for ax in axes[:, k]:
            mark_changes(ax, als[k])
            ax.grid(alpha=0.3)
        axes[0, k].set_title(f"{c}: bogie {b + 1}'s magnet points, with the damper")
        axes[1, k].set_xlabel("car 1 centre position along the track [m]")
    axes[0, 0].set_ylabel("vertical gap [mm]")
    axes[1, 0].set_ylabel("coil current of one magnet [A]")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    p3 = plotting.save(fig, out_dir / "kimm_levitation.png")
    return p1, p2, p3


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
