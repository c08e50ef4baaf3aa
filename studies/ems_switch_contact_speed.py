r"""EMS vehicle crossing the curved segmented switch: contact speed, its gradient, and a tuning
that raises it (EMS switch paper case 2, Figs. 17–20; docs/PAPERS.md §5).

1. Crossings at constant speeds (5–25 km/h) of ``models.ems_switch.run``, one speed after another
   through one compiled function (compiled once for both parameter sets: a ``vmap`` over the
   speeds steps every lane as long as the slowest, the 5 km/h crossing with 3.8× the steps of
   the 25 km/h one, and measured 1.6× slower on two cores): the maximum lateral gap change of
   any bogie against speed, and the speed at which it reaches the 13.5 mm contact limit (linear
   interpolation between speeds; ``null`` in ``summary.json`` where no speed reaches it, with
   ``contact_free_up_to_kmh``).
   The pole width w_m of eqs. 10–11 (not in the paper) and the air springs' lateral stiffness
   (Table 3 missing) are calibrated against the paper's measured maxima (6.4, 9.8, 18.6 mm at
   5, 15, 25 km/h), ``ems_switch.CALIBRATED_POLE_WIDTH``: those maxima, the contact speed read
   off the same curve and its trend with speed are fits, not predictions.
2. The gradient of a smooth maximum of the lateral gap (log-sum-exp over bogies and time,
   temperature 0.5 mm) at 20 km/h with respect to the air springs' lateral stiffness and damping
   and the gap controller's K_z and K_g, by forward-mode autodiff through the diffrax solve (one
   pass with four tangents, ``diffrax.ForwardMode``: half the time and compile of reverse mode
   for four parameters, docs/performance.md), checked against central finite differences.
3. ``maglev_jax.tune`` on the air springs' lateral stiffness and damping (bounds 5e3–3e5 N/m,
   2e2–3e4 N·s/m per spring) minimising that smooth maximum at 20 km/h, its gradients in forward
   mode (two free fields); then the speeds are crossed again with the tuned springs and the new
   contact speed is read off.

Writes ``ems_contact_speed.png`` and ``summary.json`` to ``--out`` (default
``results/ems_switch_contact_speed/``) and prints the headline table.
"""

from __future__ import annotations

import math
import time

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from maglev_jax import plotting, study, tune
from maglev_jax.models import ems_switch as es

CONTACT_MM = 13.5
TUNE_SPEED_KMH = 20.0
PAPER_MEASURED = {5.0: 6.4, 15.0: 9.8, 25.0: 18.6}  # mm (Fig. 20)
PAPER_SIMULATED = {20.0: 14.0, 25.0: 19.0}  # mm (Fig. 17, read off)
TAU = 5e-4  # m, smooth-maximum temperature
K_BOUNDS = (5e3, 3e5)
C_BOUNDS = (2e2, 3e4)

STUDY = study.Study("ems_switch_contact_speed", paper="ems_switch", kind="reproduction", order=2,
                    args=("--no-progress",))  # fmt: skip


def smooth_max_lateral(tr):
    a = jnp.sqrt(tr.outputs["lateral_gap_change"] ** 2 + 1e-12)
    return TAU * jax.nn.logsumexp(a.ravel() / TAU)


@eqx.filter_jit
def crossing_extremes(p, v_kmh, n_save):
    """One crossing at ``v_kmh`` [km/h]: max |lateral gap change| [m], solver ok, min vertical
    gap [m], and the switch's largest vertical and lateral deflection at each segment centre [m]
    (Fig. 18, (3,) each). Compiled once per ``n_save``; ``p`` and the speed are traced."""
    tr = es.run(p, es.crossing(v_kmh / 3.6), n_save=n_save, throw=False)
    o = tr.outputs
    return (jnp.max(jnp.abs(o["lateral_gap_change"])), tr.ok, jnp.min(o["vertical_gap"]),
            jnp.max(jnp.abs(o["deflection_vertical"]), axis=0),
            jnp.max(jnp.abs(o["deflection_lateral"]), axis=0))  # fmt: skip


def sweep_speeds(p, speeds_kmh, n_save, switch=False):
    """Max |lateral gap change| [m] per speed, one speed after another through
    :func:`crossing_extremes` (module docstring: why not a ``vmap``); with ``switch`` also the
    switch's largest vertical and lateral deflection at each segment centre [m] (Fig. 18),
    (n_speeds, 3) each."""
    t0 = time.perf_counter()
    per_speed = [jax.block_until_ready(crossing_extremes(p, jnp.asarray(v), n_save))
                 for v in np.asarray(speeds_kmh, dtype=float)]  # fmt: skip
    elapsed = time.perf_counter() - t0
    res = tuple(np.stack([np.asarray(r[i]) for r in per_speed]) for i in range(5))
    if switch:
        return res[0], res[1], res[2], elapsed, {"vertical": res[3], "lateral": res[4]}
    return res[0], res[1], res[2], elapsed


def contact_speed(speeds, max_mm, limit=CONTACT_MM) -> float | None:
    """First speed [km/h] where the max lateral gap reaches ``limit`` (linear interpolation);
    None if it never does in the range (no contact up to the top speed: written as null in
    ``summary.json``, with ``contact_free_up_to_kmh``)."""
    above = np.nonzero(max_mm >= limit)[0]
    if above.size == 0:
        return None
    j = int(above[0])
    if j == 0:
        return float(speeds[0])
    s0, s1, m0, m1 = speeds[j - 1], speeds[j], max_mm[j - 1], max_mm[j]
    return float(s0 + (limit - m0) * (s1 - s0) / (m1 - m0))


def contact_note(v, speeds) -> str:
    """The contact speed as text: "from 18.3 km/h", or "none up to 25 km/h" (no contact)."""
    return f"none up to {speeds[-1]:g} km/h" if v is None else f"from {v:.1f} km/h"


def gradients(p, n_save, fd_names=("k_air_y", "c_air_y", "K_z", "K_g")):
    """d(smooth max)/d(k_air_y, c_air_y, K_z, K_g) at 20 km/h, autodiff and central FD."""

    def f(theta, adjoint=None):
        kw = {} if adjoint is None else {"adjoint": adjoint}
        q = p.replace(
            k_air_y=theta[0],
            c_air_y=theta[1],
            controller=p.controller.replace(K_z=theta[2], K_g=theta[3]),
        )
        tr = es.run(q, es.crossing(TUNE_SPEED_KMH / 3.6), n_save=n_save, throw=False, **kw)
        return smooth_max_lateral(tr)

    theta0 = jnp.stack([p.k_air_y, p.c_air_y, p.controller.K_z, p.controller.K_g])

    def with_value(t):  # forward mode: one pass with four tangents, the value beside them
        v = f(t, diffrax.ForwardMode())
        return v, v

    t0 = time.perf_counter()
    g, val = jax.block_until_ready(jax.jit(jax.jacfwd(with_value, has_aux=True))(theta0))
    t_grad = time.perf_counter() - t0  # compile and one gradient evaluation
    fj = jax.jit(f)
    names = ["k_air_y", "c_air_y", "K_z", "K_g"]
    fd = {}
    for i, name in enumerate(names):
        if name not in fd_names:
            continue
        # relative step 1e-2: 1e-3 is below the adaptive solver's noise at rtol 1e-5
        fd[name] = float(study.central_difference(lambda x, i=i: fj(theta0.at[i].set(x)),
                                                  float(theta0[i]), 1e-2))  # fmt: skip
    return {
        "smooth_max_m": float(val),
        "grad": dict(zip(names, np.asarray(g).tolist(), strict=True)),
        "grad_fd": fd,
        "grad_time_s": t_grad,
    }


def run_tuning(p, n_save, steps, progress):
    def loss(q):  # forward mode: two free fields (module docstring)
        tr = es.run(q, es.crossing(TUNE_SPEED_KMH / 3.6), n_save=n_save, throw=False,
                    adjoint=diffrax.ForwardMode())  # fmt: skip
        return smooth_max_lateral(tr)

    t0 = time.perf_counter()
    res = tune.minimize(  # the air springs' lateral stiffness [N/m] and damping [N·s/m]
        loss,
        p,
        free={"k_air_y": K_BOUNDS, "c_air_y": C_BOUNDS},
        steps=steps,
        tol=1e-6,
        mode="forward",
        progress=progress,
    )
    return res, time.perf_counter() - t0


def add_arguments(ap):
    """``--no-progress`` (``--smoke``: fewer speeds, a short tuning, for tests)."""
    ap.add_argument("--no-progress", action="store_true")


def run(args) -> dict:
    speeds = np.array([15.0, 25.0]) if args.smoke else np.arange(5.0, 25.1, 2.5)
    n_save = 101 if args.smoke else 801
    steps = 2 if args.smoke else 12
    fd_names = ("c_air_y",) if args.smoke else ("k_air_y", "c_air_y", "K_z", "K_g")
    p = es.Params.korea_urban()
    t_start = time.perf_counter()
    m, ok, gmin, t_batch, defl = sweep_speeds(p, speeds, n_save, switch=True)
    max_mm = 1e3 * m
    v_contact = contact_speed(speeds, max_mm)
    grads = gradients(p, n_save, fd_names)
    res, t_tune = run_tuning(p, n_save, steps, progress=not args.no_progress)
    tuned = res.params
    m_t, ok_t, gmin_t, t_batch_t = sweep_speeds(tuned, speeds, n_save)
    max_mm_t = 1e3 * m_t
    v_contact_t = contact_speed(speeds, max_mm_t)
    s = {
        "speeds_kmh": speeds.tolist(),
        "max_lateral_gap_mm": max_mm.tolist(),
        "contact_limit_mm": CONTACT_MM,
        "contact_speed_kmh": v_contact,
        "contact_speed_note": contact_note(v_contact, speeds),
        "contact_free_up_to_kmh": float(speeds[-1]) if v_contact is None else None,
        "min_vertical_gap_mm": (1e3 * gmin).tolist(),
        "switch_deflection_mm": {k: (1e3 * v).tolist() for k, v in defl.items()},
        "paper_simulated_mm": {str(k): v for k, v in PAPER_SIMULATED.items()},
        "solver_ok": bool(np.all(ok) and np.all(ok_t)),
        "batch_time_s": t_batch,
        "calibrated": {
            "pole_width_m": float(es.CALIBRATED_POLE_WIDTH),
            "k_air_y_N_per_m": float(p.k_air_y),
            "against": "paper's measured max lateral gaps 6.4, 9.8, 18.6 mm at 5, 15, 25 km/h "
            "(least squares over w_m and k_air_y: models.ems_switch.CALIBRATED_POLE_WIDTH)",
        },
        "paper_measured_mm": {str(k): v for k, v in PAPER_MEASURED.items()},
        "gradient_at_20kmh": grads,
        "tuned_parameters": {
            "k_air_y": float(res.params.k_air_y),
            "c_air_y": float(res.params.c_air_y),
            "start": {"k_air_y": float(p.k_air_y), "c_air_y": float(p.c_air_y)},
        },
        "tuning": {
            "loss_start_mm": 1e3 * float(res.loss_history[0]),
            "loss_end_mm": 1e3 * float(res.loss),
            "reason": res.reason,
            "n_loss_evals": int(res.n_loss_evals),
            "time_s": t_tune,
        },  # fmt: skip
        "max_lateral_gap_tuned_mm": max_mm_t.tolist(),
        "contact_speed_tuned_kmh": v_contact_t,
        "contact_speed_tuned_note": contact_note(v_contact_t, speeds),
        "contact_free_up_to_kmh_tuned": float(speeds[-1]) if v_contact_t is None else None,
        "smoke": bool(args.smoke),
    }
    s["total_time_s"] = time.perf_counter() - t_start

    plt = plotting.use_agg()
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(speeds, max_mm, "o-", label="model, calibrated")
    ax.plot(speeds, max_mm_t, "s-", label="model, tuned air springs")
    ax.plot(list(PAPER_MEASURED), list(PAPER_MEASURED.values()), "k^", ms=9,
            label="paper, measured (Fig. 20)")  # fmt: skip
    ax.plot(list(PAPER_SIMULATED), list(PAPER_SIMULATED.values()), "kv", mfc="none", ms=9,
            label="paper, simulated (Fig. 17)")  # fmt: skip
    ax.axhline(CONTACT_MM, color="r", ls="--", label="contact limit 13.5 mm")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("max lateral gap change [mm]")
    ax.set_title("EMS vehicle over the curved segmented switch")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    path = plotting.save(fig, args.out / "ems_contact_speed.png")

    print("EMS vehicle over the curved segmented switch (case 2)")
    print(f"  {len(speeds)} speeds in one batched call: {t_batch:.1f} s")
    print("    speed [km/h]   max lateral gap [mm]   tuned [mm]   min vertical gap [mm]")
    for i, v in enumerate(speeds):
        print(f"    {v:8.1f}        {max_mm[i]:8.2f}            {max_mm_t[i]:8.2f}       "
              f"{1e3 * gmin[i]:8.2f}")  # fmt: skip
    print(f"  contact (13.5 mm): {s['contact_speed_note']} (paper: about 18 km/h)")
    g = grads
    print(f"  d(smooth max)/dθ at 20 km/h ({g['grad_time_s']:.1f} s with compile):")
    for k in g["grad"]:
        fd = f"{g['grad_fd'][k]:+.4e}" if k in g["grad_fd"] else "-"
        print(f"    {k:8s}  autodiff {g['grad'][k]:+.4e}   central FD {fd}")
    tp = s["tuned_parameters"]
    print(f"  tuned air springs: k_y = {tp['k_air_y']:.3g} N/m, c_y = {tp['c_air_y']:.3g} N·s/m "
          f"(from {tp['start']['k_air_y']:.3g}, {tp['start']['c_air_y']:.3g}); smooth max at "
          f"20 km/h {s['tuning']['loss_start_mm']:.2f} -> {s['tuning']['loss_end_mm']:.2f} mm "
          f"({s['tuning']['n_loss_evals']} evaluations, {t_tune:.0f} s)")  # fmt: skip
    print(f"  re-simulated: contact {s['contact_speed_tuned_note']}")
    print(f"  wrote {path} and {args.out / 'summary.json'}")
    return s


# ---------------------------------------------------------------------------------------------
# headline rows


def _speed(x) -> float | None:
    """A contact speed from a summary: None where the study found no contact in its speed range
    (written as null; older summaries wrote NaN)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def speed_text(v: float | None, v_max: float) -> str:
    """A contact speed [km/h], or "> v_max" where there is no contact up to the top speed."""
    return f"> {v_max:g} km/h (no contact in the range)" if v is None else f"{v:.1f} km/h"


def contact_speed_raised(nominal: float | None, tuned: float | None) -> bool:
    """Whether the tuning raises the contact speed (None: no contact up to the top speed): a
    tuned design without contact in the range raises it from any nominal contact speed; with no
    nominal contact in the range either, nothing is shown."""
    if nominal is None:
        return False
    return tuned is None or tuned > nominal


_EMS_FIT_NOTE = (
    "the pole width w_m (and k_y of the air springs) were fitted in least squares "
    "to the measured 6.4, 9.8, 18.6 mm at 5, 15, 25 km/h (models.ems_switch."
    "CALIBRATED_POLE_WIDTH)"
)


def headline(s: dict) -> list[study.Row]:
    """The contact speed and the measured maxima (calibrated), the tuning and the gradients."""
    sp = s["speeds_kmh"]
    mx = s["max_lateral_gap_mm"]
    v_max = max(sp)
    vc = _speed(s.get("contact_speed_kmh"))
    vt = _speed(s.get("contact_speed_tuned_kmh"))
    rows = [
        study.within(
            "contact speed (13.5 mm lateral gap)",
            "about 18 km/h",
            vc,
            17.0,
            19.0,
            "km/h",
            basis="± 1 km/h, the precision of the paper's number",
            kind=study.CALIBRATED,
            note=_EMS_FIT_NOTE + "; the contact speed is read off that fitted curve",
        ),
        study.holds(
            "maximum lateral gap grows with speed",
            "roughly linearly",
            " → ".join(f"{x:.1f}" for x in mx) + f" mm (r = {study.pearson(sp, mx):.2f})",
            len(mx) > 2 and study.pearson(sp, mx) >= 0.9,
            "linear correlation r ≥ 0.9 over ≥ 3 speeds",
            kind=study.CALIBRATED,
            note=_EMS_FIT_NOTE + "; the curve's trend follows the three fitted points",
        ),
    ]
    rows[0].ours = speed_text(vc, v_max)
    for k, v in s.get("paper_measured_mm", {}).items():
        if float(k) in sp:
            rows.append(
                study.rel(
                    f"max lateral gap at {k} km/h (measured)",
                    v,
                    mx[sp.index(float(k))],
                    0.3,
                    "mm",
                    kind=study.CALIBRATED,
                    note=_EMS_FIT_NOTE,
                )
            )
    sim = s.get("paper_simulated_mm", {})
    if "20.0" in sim and 20.0 in sp:
        rows.append(study.near(
            "max lateral gap at 20 km/h (the paper's simulation, Fig. 17)", "about 14 mm", 14.0,
            1.0, mx[sp.index(20.0)], "mm",
            note="w_m was fitted to the measured maxima at 5, 15, 25 km/h; 20 km/h is not among "
            "them"))  # fmt: skip
    low = [x for v, x in zip(sp, mx, strict=True) if v <= 15.0]
    if len(low) >= 2:
        rows.append(study.holds(
            "simulated max lateral gap for 5–15 km/h (Fig. 17)", "under 10 mm",
            f"up to {max(low):.1f} mm", max(low) < 10.0, "every speed < 10 mm",
            kind=study.CALIBRATED,
            note="w_m was fitted to the measured 6.4 and 9.8 mm at 5 and 15 km/h"))  # fmt: skip
    d = s.get("switch_deflection_mm")
    if d and len(sp) >= 2:
        v = np.max(np.asarray(d["vertical"]), axis=1)  # per speed, the largest segment centre
        lat = np.max(np.asarray(d["lateral"]), axis=1)
        spread = float((v.max() - v.min()) / v.mean())
        rows.append(study.holds(
            "switch vertical vibration against speed (Fig. 18)", "constant regardless of speed",
            f"{v.min():.2f}–{v.max():.2f} mm ({spread:.0%} spread)", spread <= 0.2,
            "spread ≤ 20 % of the mean"))  # fmt: skip
        rows.append(study.holds(
            "switch lateral vibration grows with speed (Fig. 18)", "the greater the velocity, the "
            "greater", " → ".join(f"{x:.2f}" for x in lat) + " mm", study.monotonic(lat),
            "increasing over the speeds"))  # fmt: skip
        if sp[-1] == 25.0:
            rows.append(study.near("switch lateral deflection at 25 km/h (Fig. 18)", "about 6 mm",
                                   6.0, 1.0, float(lat[-1]), "mm"))  # fmt: skip
    rows.append(
        study.check(
            "tuned air springs raise the contact-free speed",
            f"{speed_text(vc, v_max)} → {speed_text(vt, v_max)}",
            contact_speed_raised(vc, vt),
            "re-simulated: higher, or no contact up to the top speed",
            paper="(our tuning)",
        )
    )
    g = s["gradient_at_20kmh"]
    for name, fd in g["grad_fd"].items():
        ad = g["grad"][name]
        rows.append(
            study.check(
                f"gradient d(max gap)/d{name}: autodiff against finite differences",
                f"{ad:.4g} / {fd:.4g}",
                fd != 0 and abs(ad / fd - 1) <= 0.05,
                "within 5 %",
            )
        )
    return rows


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
