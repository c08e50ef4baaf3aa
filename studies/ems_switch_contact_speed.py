r"""EMS vehicle crossing the curved segmented switch: contact speed, its gradient, and a tuning
that raises it (EMS switch paper case 2, Figs. 17–20; PAPERS.md §5).

1. Crossings at constant speeds (5–25 km/h) in one batched (``vmap``) call of
   ``models.ems_switch.cross``: the maximum lateral gap change of any bogie against speed, and the
   speed at which it reaches the 13.5 mm contact limit (linear interpolation between speeds;
   ``null`` in ``summary.json`` where no speed reaches it, with ``contact_free_up_to_kmh``).
   The pole width w_m of eqs. 10–11 (not in the paper) and the air springs' lateral stiffness
   (Table 3 missing) are calibrated against the paper's measured maxima (6.4, 9.8, 18.6 mm at
   5, 15, 25 km/h), ``ems_switch.CALIBRATED_POLE_WIDTH``: those maxima, the contact speed read
   off the same curve and its trend with speed are fits, not predictions.
2. The gradient of a smooth maximum of the lateral gap (log-sum-exp over bogies and time,
   temperature 0.5 mm) at 20 km/h with respect to the air springs' lateral stiffness and damping
   and the gap controller's K_z and K_g, by reverse-mode autodiff through the diffrax solve,
   checked against central finite differences.
3. ``maglev_jax.tune`` on the air springs' lateral stiffness and damping (bounds 5e3–3e5 N/m,
   2e2–3e4 N·s/m per spring) minimising that smooth maximum at 20 km/h; then the speeds are
   crossed again with the tuned springs (one batched call) and the new contact speed is read off.

Writes ``ems_contact_speed.png`` and ``summary.json`` to ``--out`` (default
``results/ems_switch_contact_speed/``) and prints the headline table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from maglev_jax import plotting, tune  # noqa: E402
from maglev_jax.models import ems_switch as es  # noqa: E402

CONTACT_MM = 13.5
TUNE_SPEED_KMH = 20.0
PAPER_MEASURED = {5.0: 6.4, 15.0: 9.8, 25.0: 18.6}  # mm (Fig. 20)
PAPER_SIMULATED = {20.0: 14.0, 25.0: 19.0}  # mm (Fig. 17, read off)
TAU = 5e-4  # m, smooth-maximum temperature
K_BOUNDS = (5e3, 3e5)
C_BOUNDS = (2e2, 3e4)


def smooth_max_lateral(tr):
    a = jnp.sqrt(tr.outputs["lateral_gap_change"] ** 2 + 1e-12)
    return TAU * jax.nn.logsumexp(a.ravel() / TAU)


def sweep_speeds(p, speeds_kmh, n_save):
    """Max |lateral gap change| [m] per speed, every speed in one vmapped call."""

    def one(v):
        tr = es.cross(p, v / 3.6, n_save=n_save, throw=False)
        return (
            jnp.max(jnp.abs(tr.outputs["lateral_gap_change"])),
            tr.ok,
            jnp.min(tr.outputs["vertical_gap"]),
        )

    t0 = time.perf_counter()
    m, ok, gmin = jax.block_until_ready(jax.jit(jax.vmap(one))(jnp.asarray(speeds_kmh)))
    elapsed = time.perf_counter() - t0
    m, ok, gmin = (np.asarray(x) for x in (m, ok, gmin))
    return m, ok, gmin, elapsed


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

    def f(theta):
        q = p.replace(
            k_air_y=theta[0],
            c_air_y=theta[1],
            controller=p.controller.replace(K_z=theta[2], K_g=theta[3]),
        )
        return smooth_max_lateral(es.cross(q, TUNE_SPEED_KMH / 3.6, n_save=n_save, throw=False))

    theta0 = jnp.stack([p.k_air_y, p.c_air_y, p.controller.K_z, p.controller.K_g])
    t0 = time.perf_counter()
    val, g = jax.block_until_ready(jax.jit(jax.value_and_grad(f))(theta0))
    t_grad = time.perf_counter() - t0  # compile and one value-and-gradient evaluation
    fj = jax.jit(f)
    names = ["k_air_y", "c_air_y", "K_z", "K_g"]
    fd = {}
    for i, name in enumerate(names):
        if name not in fd_names:
            continue
        h = 1e-2 * float(theta0[i])  # 1e-3 is below the adaptive solver's noise at rtol 1e-5
        e = jnp.zeros(4).at[i].set(h)
        fd[name] = (float(fj(theta0 + e)) - float(fj(theta0 - e))) / (2 * h)
    return {
        "smooth_max_m": float(val),
        "grad": dict(zip(names, np.asarray(g).tolist(), strict=True)),
        "grad_fd": fd,
        "grad_time_s": t_grad,
    }


def run_tuning(p, n_save, steps, progress):
    def loss(q):
        return smooth_max_lateral(es.cross(q, TUNE_SPEED_KMH / 3.6, n_save=n_save, throw=False))

    t0 = time.perf_counter()
    res = tune.minimize(  # the air springs' lateral stiffness [N/m] and damping [N·s/m]
        loss,
        p,
        free={"k_air_y": K_BOUNDS, "c_air_y": C_BOUNDS},
        steps=steps,
        tol=1e-6,
        progress=progress,
    )
    return res, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/ems_switch_contact_speed"))
    ap.add_argument("--smoke", action="store_true", help="fewer speeds, short tuning (tests)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    speeds = np.array([15.0, 25.0]) if args.smoke else np.arange(5.0, 25.1, 2.5)
    n_save = 101 if args.smoke else 801
    steps = 2 if args.smoke else 12
    fd_names = ("c_air_y",) if args.smoke else ("k_air_y", "c_air_y", "K_z", "K_g")
    p = es.Params.korea_urban()
    t_start = time.perf_counter()
    m, ok, gmin, t_batch = sweep_speeds(p, speeds, n_save)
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
    (args.out / "summary.json").write_text(json.dumps(s, indent=2))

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


if __name__ == "__main__":
    main()
