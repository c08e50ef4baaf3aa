r"""KIMM urban maglev: two coupled EMS cars through the 60 m and 180 m test curves with and
without the inter-car yaw damper, then a gradient-based sizing of the damper (KIMM paper;
docs/PAPERS.md §4; model ``maglev_jax.models.intercar_curving``).

1. Both KIMM curves — R = 60 m entered through 200 m-radius arcs at 20 km/h with 2° cant,
   R = 180 m with 30 m clothoids at 40 km/h with 2.5° cant
   (``CompoundAlignment.kimm_curve``, ``KIMM_TEST_SPEED``) — run in one ``vmap``-batched call
   per damper setting: without the damper and with the preset damper (c = 3e5 N·s/m per
   damper, saturating at 20 kN). Reported per curve: the peak and RMS yaw acceleration of the
   cars (max / RMS over both cars and the run), the RMS lateral acceleration a car-fixed
   accelerometer over the end bogies reads over the run, the maximum lateral gap of the bogies
   next to the damper (bogies 4 and 5), and where the yaw-acceleration peaks sit relative to the
   curvature changes.
2. The tuning loss — the mean over both curves and both cars of (RMS yaw acceleration / RMS
   without damper)² — and the smooth maximum of the lateral gap (log-sum-exp over every
   bogie, saved time and curve, temperature 0.05 mm) are differentiated with respect to the
   damper coefficient and saturation force by autodiff through the diffrax solve (forward
   mode, diffrax ``ForwardMode``: two parameters, one pass) and checked against central finite
   differences.
3. ``maglev_jax.tune`` minimises the loss over c ∈ [1e4, 3e6] N·s/m and F_max ∈ [1e3, 3e4] N,
   starting from a milder damper (1e5 N·s/m, 10 kN), subject to the smooth maximum lateral
   gap ≤ the limit (default 1.10 × the train's maximum lateral gap without the damper: the
   damper must not cost curving safety — KIMM's "both cases show similar amplitude"; always
   below the 13.5 mm contact margin); the tuned damper is re-simulated at a tighter tolerance
   (rtol 1e-9, atol 1e-11 instead of 1e-7, 1e-8) to confirm the loss and the true maximum gap.

Writes ``kimm_yaw_acceleration.png``, ``kimm_lateral_gap.png`` and ``summary.json`` to
``--out`` (default ``results/kimm_yaw_damper_curving/``) and prints the headline table.
"""

from __future__ import annotations

import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import drives, plotting, study, tune
from maglev_jax.guideway import geometry as ge
from maglev_jax.models import intercar_curving as ic

CURVES = ("R60", "R180")
RADII = {"R60": 60.0, "R180": 180.0}
TAU = 5e-5  # m, smooth-maximum temperature of the lateral gap
GAP_GROWTH = 1.10  # default gap limit: this factor times the undamped train's maximum gap
C_BOUNDS = (1e4, 3e6)  # N·s/m
F_BOUNDS = (1e3, 3e4)  # N
TOL, TOL_CHECK = (1e-7, 1e-8), (1e-9, 1e-11)  # (rtol, atol) of the runs and of the re-simulation
TUNE_START = (1e5, 1e4)  # a milder damper [N·s/m, N] than the preset: where the tuning starts
TUNE_STEPS, TUNE_ROUNDS, TUNE_TOL = 15, 4, 1e-5  # per outer round; augmented-Lagrangian rounds

STUDY = study.Study("kimm_yaw_damper_curving", paper="kimm", kind="reproduction", order=1,
                    args=("--no-progress",))  # fmt: skip


DAMPER = ("damper_c", "damper_force_max")  # the tuned fields of ic.Params [N·s/m], [N]


def damper(q) -> dict:
    """The damper fields of ``q`` (the part of the design that make_evaluate takes traced)."""
    return {k: jnp.asarray(getattr(q, k), jnp.float64) for k in DAMPER}


def curves():
    """The two KIMM alignments stacked for vmap, and their speeds [m/s]."""
    als = [ge.CompoundAlignment.kimm_curve(RADII[k]) for k in CURVES]
    stacked = jax.tree.map(lambda *a: jnp.stack(a), *als)
    speeds = jnp.array([ge.KIMM_TEST_SPEED[RADII[k]] for k in CURVES])
    return als, stacked, speeds


def make_evaluate(p, stacked, speeds, n_save, adjoint=None):
    """outputs of both curves for one damper, one vmapped diffrax call: (damper {damper_c,
    damper_force_max}, alignments, speeds, (rtol, atol)) -> {name: (2, n_save, ...)} (compiled
    once; tolerances are traced)."""

    def one(d, al, v, tol):
        tr = ic.run(p.replace(**d), drives.ConstantSpeed(v), al, n_save=n_save, rtol=tol[0],
                    atol=tol[1], throw=False, adjoint=adjoint)  # fmt: skip
        out = dict(tr.outputs)
        out["ok"] = tr.ok
        return out

    return jax.jit(jax.vmap(one, in_axes=(None, 0, 0, None)))


def rms_yaw(out):
    """RMS yaw acceleration per curve and car [rad/s²], shape (2, 2)."""
    return jnp.sqrt(jnp.mean(out["yaw_acc"] ** 2, axis=1))


def smooth_max_gap(out):
    a = jnp.sqrt(out["lateral_gap"] ** 2 + 1e-14)
    return TAU * jax.nn.logsumexp(a.ravel() / TAU)


def metrics(out) -> dict:
    """Headline numbers per curve (numpy)."""
    o = jax.tree.map(np.asarray, out)
    res = {}
    for k, name in enumerate(CURVES):
        ya = o["yaw_acc"][k]
        res[name] = {
            "peak_yaw_acc": float(np.abs(ya).max()),
            "peak_yaw_acc_per_car": np.abs(ya).max(axis=0).tolist(),
            "rms_yaw_acc": float(np.sqrt(np.mean(ya**2))),
            "rms_yaw_acc_per_car": np.sqrt(np.mean(ya**2, axis=0)).tolist(),
            "rms_lateral_acc": float(np.sqrt(np.mean(o["lateral_acc_floor"][k] ** 2))),
            "max_lateral_gap_mm": 1e3
            * float(np.abs(o["lateral_gap"][k][:, list(ic.DAMPER_BOGIES)]).max()),
            "max_lateral_gap_any_bogie_mm": 1e3 * float(np.abs(o["lateral_gap"][k]).max()),
            "max_damper_force_N": float(np.abs(o["damper_force"][k]).max()),
            "solver_ok": bool(o["ok"][k]),
        }
    return res


def change_points(al):
    """Element boundaries where κ or dκ/ds changes [m] (numpy)."""
    kp = np.asarray(al.key_points())
    e = 1e-6
    dk = np.abs(np.asarray(al.curvature(kp + e)) - np.asarray(al.curvature(kp - e)))
    dr = np.abs(np.asarray(al.curvature_rate(kp + e)) - np.asarray(al.curvature_rate(kp - e)))
    return kp[(dk > 1e-9) | (dr > 1e-12)]


def peak_positions(out, als) -> dict:
    """Car-centre positions [m] of each car's positive and negative yaw-acceleration peaks and
    their offsets from the nearest curvature change."""
    o = jax.tree.map(np.asarray, out)
    res = {}
    for k, name in enumerate(CURVES):
        cp = change_points(als[k])
        cars = []
        for car in range(2):
            s, a = o["car_position"][k][:, car], o["yaw_acc"][k][:, car]
            pos = [float(s[np.argmax(a)]), float(s[np.argmin(a)])]
            off = [float((x - cp)[np.argmin(np.abs(x - cp))]) for x in pos]
            cars.append({"at_m": pos, "after_nearest_change_m": off})
        res[name] = {"curvature_changes_m": cp.tolist(), "cars": cars}
    return res


def add_arguments(ap):
    """The tuning's gap limit and ``--no-progress`` (``--smoke``: coarse saves, a short tuning,
    for tests)."""
    ap.add_argument("--gap-limit-mm", type=float, default=None,
                    help="tuning limit on the lateral gap (default: 1.10 x undamped)")  # fmt: skip
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    n_save = 301 if args.smoke else 1201
    steps, rounds = (2, 1) if args.smoke else (TUNE_STEPS, TUNE_ROUNDS)
    t_start = time.perf_counter()

    p = ic.Params.kimm_urban()
    preset = p
    off = p.replace(damper_c=0.0)
    als, stacked, speeds = curves()
    evaluate = make_evaluate(p, stacked, speeds, n_save)
    tol = jnp.asarray(TOL)

    # 1. without / with the preset damper, both curves per call ------------------------------
    t0 = time.perf_counter()
    out_off = evaluate(damper(off), stacked, speeds, tol)
    jax.block_until_ready(out_off)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    out_on = evaluate(damper(preset), stacked, speeds, tol)
    jax.block_until_ready(out_on)
    t_second = time.perf_counter() - t0
    m_off, m_on = metrics(out_off), metrics(out_on)
    rms0 = rms_yaw(out_off)
    gap0 = max(m_off[k]["max_lateral_gap_any_bogie_mm"] for k in CURVES)
    gap_limit_mm = GAP_GROWTH * gap0 if args.gap_limit_mm is None else args.gap_limit_mm
    gap_limit_mm = min(gap_limit_mm, 1e3 * ic.GAP_LIMIT)

    # 2. the tuning loss, its constraint and their gradients ---------------------------------
    # two parameters: forward-mode sensitivities through the solve (diffrax ForwardMode, one
    # pass carrying two tangents) cost and compile about half of two reverse passes
    evaluate_fwd = make_evaluate(p, stacked, speeds, n_save, adjoint=diffrax.ForwardMode())

    def both(theta):
        out = evaluate_fwd(dict(zip(DAMPER, theta, strict=True)), stacked, speeds, tol)
        return jnp.stack([jnp.mean((rms_yaw(out) / rms0) ** 2), smooth_max_gap(out)])

    @jax.jit
    def values_and_grads(theta):
        """(loss [-], smooth max gap [m], ∇loss, ∇gap) by autodiff through the solve."""
        jac, values = jax.jacfwd(lambda th: (both(th), both(th)), has_aux=True)(theta)
        return values[0], values[1], jac[0], jac[1]

    theta0 = jnp.stack([preset.damper_c, preset.damper_force_max])
    t0 = time.perf_counter()
    first = jax.block_until_ready(values_and_grads(theta0))
    t_grad = time.perf_counter() - t0  # compile and one forward-mode value-and-gradient pass
    loss0, gapval0, dloss0, dgap0 = (np.asarray(v) for v in first)
    rel_step = 1e-3
    fd = np.zeros((2, 2))  # rows: loss, gap; columns: c, F_max

    def values(i, x):
        """(loss, smooth max gap) with theta[i] = x."""
        out = values_and_grads(theta0.at[i].set(x))
        return np.array([float(out[0]), float(out[1])])

    for i in range(2):
        fd[:, i] = study.central_difference(lambda x, i=i: values(i, x), float(theta0[i]),
                                            rel_step)  # fmt: skip
    jac0 = np.stack([dloss0, dgap0])
    grad_rel_err = float(np.max(np.abs(jac0 - fd) / np.maximum(np.abs(fd), 1e-300)))

    # 3. tuning subject to the gap limit, then re-simulation ----------------------------------
    # One solve per evaluation gives the loss and the gap (has_aux: the constraint reads the
    # gap from the loss's aux), and forward mode carries the two tangents through it (the
    # ForwardMode solve of step 2, which cannot be differentiated in reverse mode).
    def loss(q):
        out = evaluate_fwd(damper(q), stacked, speeds, tol)
        return jnp.mean((rms_yaw(out) / rms0) ** 2), smooth_max_gap(out)

    t0 = time.perf_counter()
    res = tune.minimize(
        loss,
        p.replace(**dict(zip(DAMPER, TUNE_START, strict=True))),
        free={"damper_c": C_BOUNDS, "damper_force_max": F_BOUNDS},
        constraints=lambda q, gap: gap - 1e-3 * gap_limit_mm,
        has_aux=True,
        mode="forward",
        steps=steps,
        outer_rounds=rounds,
        tol=TUNE_TOL,
        progress=not args.no_progress,
    )
    t_tune = time.perf_counter() - t0
    tuned = res.params
    out_tuned = evaluate(damper(tuned), stacked, speeds, jnp.asarray(TOL_CHECK))
    m_tuned = metrics(out_tuned)
    loss_check = float(jnp.mean((rms_yaw(out_tuned) / rms0) ** 2))
    gap_check = max(m_tuned[k]["max_lateral_gap_any_bogie_mm"] for k in CURVES)

    def shaped(key, on=m_on, off=m_off):
        return {k: {"with_damper": on[k][key], "without_damper": off[k][key]} for k in CURVES}

    s = {
        "peak_yaw_acc": shaped("peak_yaw_acc"),
        "rms_lateral_acc": shaped("rms_lateral_acc"),
        "max_lateral_gap_mm": shaped("max_lateral_gap_mm"),
        "rms_yaw_acc": shaped("rms_yaw_acc"),
        "tuned_damper": {
            "damper_c": float(tuned.damper_c),
            "damper_force_max": float(tuned.damper_force_max),
            "start": {"damper_c": TUNE_START[0], "damper_force_max": TUNE_START[1]},  # fmt: skip
            "bounds": {"damper_c": C_BOUNDS, "damper_force_max": F_BOUNDS},
            "gap_limit_mm": gap_limit_mm,
            "loss_start": float(res.loss_history[0]),
            "loss_end": float(res.loss),
            "reason": res.reason,
            "n_loss_evals": int(res.n_loss_evals),
            "n_solves": int(res.n_loss_evals),
            "time_s": t_tune,
            "resimulated": {
                "rtol_atol": TOL_CHECK,
                "loss": loss_check,
                "max_lateral_gap_any_bogie_mm": gap_check,
                "within_gap_limit": bool(gap_check <= gap_limit_mm * (1 + 1e-9)),
                "peak_yaw_acc": {k: m_tuned[k]["peak_yaw_acc"] for k in CURVES},
                "rms_yaw_acc": {k: m_tuned[k]["rms_yaw_acc"] for k in CURVES},
                "rms_lateral_acc": {k: m_tuned[k]["rms_lateral_acc"] for k in CURVES},
                "max_lateral_gap_mm": {k: m_tuned[k]["max_lateral_gap_mm"] for k in CURVES},
            },
            "gradient_check": {
                "at": {"damper_c": float(theta0[0]), "damper_force_max": float(theta0[1])},
                "loss": float(loss0),
                "smooth_max_gap_m": float(gapval0),
                "autodiff": {"loss": jac0[0].tolist(), "smooth_max_gap": jac0[1].tolist()},
                "central_fd": {"loss": fd[0].tolist(), "smooth_max_gap": fd[1].tolist()},
                "fd_relative_step": rel_step,
                "max_relative_error": grad_rel_err,
                "time_s": t_grad,
            },
        },
        "details": {
            "per_car": {"without_damper": m_off, "with_damper": m_on, "tuned": m_tuned},
            "peak_positions": {
                "without_damper": peak_positions(out_off, als),
                "with_damper": peak_positions(out_on, als),
            },  # fmt: skip
            "speeds_m_s": {k: float(speeds[i]) for i, k in enumerate(CURVES)},
            "contact_limit_mm": 1e3 * ic.GAP_LIMIT,
            "rms_lateral_acc_is": "car-fixed lateral accelerometer over the end bogies "
            "(F_y/m + x·yaw_acc + g·roll), quasi-static part included",
            "batch_time_s": {"first_call_with_compile": t_first, "second_call": t_second},
            "n_save": n_save,
            "smoke": bool(args.smoke),
        },
    }
    s["details"]["total_time_s"] = time.perf_counter() - t_start
    paths = plot(args.out, als, out_off, out_on, out_tuned, gap_limit_mm)

    print("KIMM two-car EMS train through the test curves, inter-car yaw damper")
    print(f"  preset damper c = {float(preset.damper_c):.3g} N·s/m, F_max = "
          f"{float(preset.damper_force_max):.3g} N; both curves per vmapped call: "
          f"{t_first:.1f} s with compile, {t_second:.2f} s after")  # fmt: skip
    print("                                 without      with   change     tuned")
    rows = (("peak yaw acc [rad/s²]", "peak_yaw_acc", 1.0, ".4f"),
            ("RMS yaw acc [rad/s²]", "rms_yaw_acc", 1.0, ".4f"),
            ("RMS lateral acc [m/s²]", "rms_lateral_acc", 1.0, ".4f"),
            ("max gap bogie 4/5 [mm]", "max_lateral_gap_mm", 1.0, ".2f"))  # fmt: skip
    for k in CURVES:
        v = float(speeds[CURVES.index(k)]) * 3.6
        print(f"  {k} at {v:.0f} km/h")
        for label, key, _, fmt in rows:
            a, b, c = m_off[k][key], m_on[k][key], m_tuned[k][key]
            print(f"    {label:27s} {a:9{fmt}} {b:9{fmt}} {100 * (b / a - 1):+7.1f} % {c:9{fmt}}")
        pp = s["details"]["peak_positions"]["without_damper"][k]
        offs = [o for car in pp["cars"] for o in car["after_nearest_change_m"]]
        print(f"    yaw-acc peaks (both cars, +/-) sit {min(offs):+.1f} … {max(offs):+.1f} m "
              f"from the curvature changes at {pp['curvature_changes_m']} m")  # fmt: skip
    g = s["tuned_damper"]["gradient_check"]
    print("  gradient at the preset (autodiff vs central FD):")
    for name in ("loss", "smooth_max_gap"):
        for i, field in enumerate(("c", "F_max")):
            print(f"    d{name}/d{field:5s} {g['autodiff'][name][i]:+.5e}   "
                  f"{g['central_fd'][name][i]:+.5e}")  # fmt: skip
    print(f"    max relative error {grad_rel_err:.1e} ({t_grad:.1f} s with compile)")
    td = s["tuned_damper"]
    print(
        f"  tuned: c = {td['damper_c']:.4g} N·s/m, F_max = {td['damper_force_max']:.4g} N; "
        f"from c = {TUNE_START[0]:.3g}, F_max = {TUNE_START[1]:.3g}: loss "
        f"{td['loss_start']:.4f} -> {td['loss_end']:.4f} (preset {float(loss0):.4f}; gap limit "
        f"{gap_limit_mm:.2f} mm; {td['n_solves']} solves, {t_tune:.0f} s; {td['reason']})"
    )
    rs = td["resimulated"]
    print(f"  re-simulated at rtol {TOL_CHECK[0]:g}: loss {rs['loss']:.4f}, max lateral gap "
          f"{rs['max_lateral_gap_any_bogie_mm']:.2f} mm (limit {gap_limit_mm:.2f}, contact "
          f"{1e3 * ic.GAP_LIMIT:.1f})")  # fmt: skip
    print(f"  wrote {', '.join(str(x) for x in paths)} and {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """Per curve, the damper's effect on yaw and lateral acceleration and on the gap; then the
    gradient check and the tuned damper."""
    rows = []
    for curve in ("R60", "R180"):
        pk, rm = s["peak_yaw_acc"][curve], s["rms_yaw_acc"][curve]
        la, gap = s["rms_lateral_acc"][curve], s["max_lateral_gap_mm"][curve]
        cut = 1 - pk["with_damper"] / pk["without_damper"]
        limit = s["details"]["contact_limit_mm"]
        rows += [
            study.holds(
                f"{curve}: the damper lowers the peak yaw acceleration",
                "clearly",
                f"{pk['without_damper']:.3g} → {pk['with_damper']:.3g} rad/s² (−{cut:.0%})",
                cut >= 0.1,
                "clearly: ≥ 10 % lower",
                note="the preset damper (3e5 N·s/m, 20 kN) is assumed: the paper gives its "
                "curve only as a figure",
            ),
            study.holds(
                f"{curve}: the damper lowers the RMS yaw acceleration",
                "lower",
                f"{rm['without_damper']:.3g} → {rm['with_damper']:.3g} rad/s²",
                rm["with_damper"] < rm["without_damper"],
                "lower",
            ),
            study.holds(
                f"{curve}: RMS lateral acceleration lower with the damper",
                "markedly lower",
                f"{la['without_damper']:.3g} → {la['with_damper']:.3g} m/s² "
                f"({la['with_damper'] / la['without_damper'] - 1:+.1%})",
                la["with_damper"] < 0.9 * la["without_damper"],
                "≥ 10 % lower",
            ),
            study.holds(
                f"{curve}: lateral gap of the bogie next to the damper, with and without it",
                "within the allowable range",
                f"{gap['without_damper']:.3g} / {gap['with_damper']:.3g} mm",
                0.0 <= max(gap["with_damper"], gap["without_damper"]) <= limit,
                f"both ≤ the {limit:g} mm contact limit",
            ),
        ]
    t = s["tuned_damper"]
    g = t["gradient_check"]
    rows += [
        study.check(
            "tuning loss gradient against finite differences",
            f"max rel. error {g['max_relative_error']:.1e}",
            g["max_relative_error"] < 1e-3,
            "< 1e-3",
        ),
        study.check(
            "tuned damper re-simulated within the gap limit",
            f"c {t['damper_c']:.3g} N·s/m, F_max {t['damper_force_max']:.3g} N; max gap "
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


def plot(out_dir, als, out_off, out_on, out_tuned, gap_limit_mm):
    plt = plotting.use_agg()
    runs = (("without damper", out_off, "-"), ("with damper", out_on, "--"),
            ("tuned damper", out_tuned, ":"))  # fmt: skip
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharey="row")
    for k, name in enumerate(CURVES):
        for car in range(2):
            ax = axes[k, car]
            for label, out, ls in runs:
                o = jax.tree.map(np.asarray, out)
                ax.plot(o["car_position"][k][:, car], o["yaw_acc"][k][:, car], ls, label=label)
            mark_changes(ax, als[k])
            ax.set_title(f"{name}: car {car + 1} (Mc{car + 1}); grey: curvature changes")
            ax.set_xlabel("car-centre position along the track [m]")
            ax.grid(alpha=0.3)
        axes[k, 0].set_ylabel("yaw acceleration [rad/s²]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    p1 = plotting.save(fig, out_dir / "kimm_yaw_acceleration.png")

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    b = ic.DAMPER_BOGIES[0]
    for k, name in enumerate(CURVES):
        ax = axes[k]
        for (label, out, _), color in zip(runs, ("C0", "C1", "C2"), strict=True):
            o = jax.tree.map(np.asarray, out)
            s = o["car_position"][k][:, 0]
            for j, (point, ls) in enumerate((("front", "-"), ("rear", "--"))):
                ax.plot(s, 1e3 * o["magnet_offsets"][k][:, b, j], ls, color=color, lw=1.0,
                        label=f"{label}, {point} magnets")  # fmt: skip
        mark_changes(ax, als[k])
        for y in (gap_limit_mm, -gap_limit_mm):
            ax.axhline(y, color="k", ls="-.", lw=0.8)
        for y in (1e3 * ic.GAP_LIMIT, -1e3 * ic.GAP_LIMIT):
            ax.axhline(y, color="r", ls="--", lw=0.8)
        ax.set_title(f"{name}: lateral gap of bogie {b + 1} (car 1's rear bogie, next to the "
                     "damper); dash-dot: tuning limit, red: contact")  # fmt: skip
        ax.set_xlabel("car 1 centre position along the track [m]")
        ax.set_ylabel("magnet–rail lateral offset Δy [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3, loc="lower center")
    fig.tight_layout()
    p2 = plotting.save(fig, out_dir / "kimm_lateral_gap.png")
    return p1, p2


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
