r"""EMS vehicle standing on the elastic segmented switch under a swept shaker force (EMS switch
paper case 1, Figs. 13–16; docs/PAPERS.md §5).

The vehicle levitates at rest with bogies 1–6 over the long span; a swept sine
F = 1e4 N · sin(2π(f0 t + ½ r t²)) acts vertically and laterally at the centre of each of the three
segments. The default sweeps 8–16 Hz at 0.25 Hz/s through the long span's first lateral
(10.1 Hz) and vertical (12.8 Hz) modes, the ones that move the bogies' gaps; the short spans'
modes (49–99 Hz) need e.g. ``--f0 40 --f1 105 --rate 2``. (The paper does not give its sweep
rate; 2 %-damped modes reach their steady resonance only if the sweep takes several
1/(ζω) ≈ 0.6 s to cross the half-power band 2ζf.) Reported: the static deflection of the
long span under the standing vehicle (paper: −1.7 mm), each mode's dynamic amplitude during the
sweep, and the vertical and lateral gap histories per bogie (paper: vertical gap within ±1.2 mm
of 8 mm, lateral up to ±4 mm). Magnet–rail contact would be reported through the contact event
of ``models.ems_switch.contact_margin``.

Writes ``ems_resonance.png`` and ``summary.json`` to ``--out`` (default
``results/ems_switch_resonance/``) and prints the headline table.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from maglev_jax import drives, plotting, study
from maglev_jax.guideway import girders
from maglev_jax.models import ems_switch as es
from maglev_jax.simulate import simulate

FRONT = 25.5  # m: bogies 1-6 over the long span (8.4-25.9 m)
AMPLITUDE = 1e4  # N
SETTLE_S = 3.0  # s of standing before the sweep
PAPER = {"static_long_span_mm": -1.7, "vertical_gap_swing_mm": 1.2, "lateral_gap_swing_mm": 4.0}

STUDY = study.Study("ems_switch_resonance", paper="ems_switch", kind="reproduction", order=1)


def coupled_modes(p: es.Params, drive: drives.ConstantSpeed, y) -> list[dict]:
    """Each girder mode's frequency [Hz] and damping ratio in the coupled vehicle–switch
    linearisation about the standing state ``y`` (``jax.jacfwd`` of the vector field, numpy
    eigenvalues): the eigenpair whose girder motion lies ≥ 90 % in that mode and that has the
    largest share of it. The levitation loops load the girder through the magnets, so these
    differ from the bare-girder ``girders.natural_frequencies_hz`` and Table 6 damping."""
    flat, unravel = ravel_pytree(y)
    a = np.asarray(jax.jacfwd(lambda v: ravel_pytree(
        es.vector_field(0.0, unravel(v), (p, drive, None)))[0])(flat))  # fmt: skip
    lam, vec = np.linalg.eig(a)
    n = len(p.girders.names)
    zero = jax.tree.map(jnp.zeros_like, y)
    pos = [int(np.argmax(np.abs(ravel_pytree(dict(zero, q=jnp.eye(n)[j]))[0]))) for j in range(n)]
    gq = np.abs(vec[pos, :])  # girder block of every eigenvector
    share = gq / np.maximum(np.linalg.norm(gq, axis=0), 1e-300)
    out = []
    for j in range(n):
        score = np.where((share[j] >= 0.9) & (lam.imag > 0), gq[j] / np.linalg.norm(vec, axis=0),
                         -1.0)  # fmt: skip
        k = int(np.argmax(score))
        out.append({"coupled_hz": float(abs(lam[k]) / (2 * np.pi)),
                    "coupled_damping_ratio": float(-lam[k].real / abs(lam[k]))})  # fmt: skip
    return out


def add_arguments(ap):
    """The sweep (``--smoke``: a fast 9-14 Hz sweep at 2 Hz/s, for tests)."""
    ap.add_argument("--f0", type=float, default=8.0, help="sweep start [Hz] (default 8)")
    ap.add_argument("--f1", type=float, default=16.0, help="sweep end [Hz] (default 16)")
    ap.add_argument("--rate", type=float, default=0.25,
                    help="sweep rate [Hz/s] (default 0.25: slow enough for the 2 %%-damped "
                         "modes to build up to near their steady resonance)")  # fmt: skip


def run(args) -> dict:
    if not 0 < args.f0 < args.f1 or not args.rate > 0:
        raise SystemExit("ems_switch_resonance: need 0 < --f0 < --f1 and --rate > 0")
    f0, f1, rate = (9.0, 14.0, 2.0) if args.smoke else (args.f0, args.f1, args.rate)
    t1 = (f1 - f0) / rate
    n_save = int(min(40001, max(2001, 400 * t1)))
    p = es.Params.korea_urban()
    drive, shaker = drives.Standing(FRONT), es.Shaker(amplitude=AMPLITUDE, f0_hz=f0, rate_hz_s=rate)
    still = drives.Standing(FRONT)
    t_start = time.perf_counter()
    # settle the standing vehicle first (the cabins span the knees: their air springs take a
    # static lateral set), then sweep from the settled state
    settle = simulate(es.vector_field, es.initial_state(p, still), SETTLE_S, args=(p, still, None),
                      n_save=2, outputs=es.outputs, rtol=1e-6, atol=1e-9, throw=False)  # fmt: skip
    y0 = jax.tree.map(lambda a: a[-1], settle.ys)
    ref = {k: np.asarray(v[-1]) for k, v in settle.outputs.items()}
    q_static = np.asarray(y0["q"])
    tr = simulate(es.vector_field, y0, t1, args=(p, drive, shaker), n_save=n_save,
                  outputs=es.outputs, rtol=1e-6, atol=1e-9, max_steps=2_000_000, throw=False,
                  event=es.contact_margin)  # fmt: skip
    jax.block_until_ready(tr.ys)
    t_sim = time.perf_counter() - t_start
    o = {k: np.asarray(v) for k, v in tr.outputs.items()}
    t = np.asarray(tr.ts)
    freq = f0 + rate * t
    names = p.girders.names
    dq = o["q"] - q_static[None, :]
    fn = np.asarray(girders.natural_frequencies_hz(p.girders))
    zeta = np.asarray(girders.damping_ratios(p.girders))
    coupled = coupled_modes(p, still, y0)
    # steady resonance of a modal coordinate under the unit-shape 1e4 N shaker at its segment
    # centre: F ψ(mid) / (2 ζ k), with ψ(mid) = sin(nπ/2) for the sine shapes
    psi_mid = np.abs(np.sin(np.asarray(p.girders.mode_number) * np.pi / 2))
    stiff = np.asarray(p.girders.modal_stiffness)
    modes = {
        names[j]: {
            "natural_hz": float(fn[j]),
            "static_mm": 1e3 * float(q_static[j]),
            "dynamic_amplitude_mm": 1e3 * float(np.abs(dq[:, j]).max()),
            "at_sweep_hz": float(freq[np.argmax(np.abs(dq[:, j]))]),
            "swept": bool(f0 <= fn[j] <= f1),
            "bare_damping_ratio": float(zeta[j]),
            **coupled[j],
            # the steady resonance amplitude the shaker alone would build: bare girder (Table 6
            # damping) and with the coupled damping ratio
            "steady_resonance_bare_mm": 1e3
            * float(AMPLITUDE * psi_mid[j] / (2 * zeta[j] * stiff[j])),
            "steady_resonance_coupled_mm": 1e3
            * float(AMPLITUDE * psi_mid[j] / (2 * coupled[j]["coupled_damping_ratio"] * stiff[j])),
        }
        for j in range(len(names))
    }
    long_mid = float(
        girders.deflection(p.girders, jnp.asarray(q_static), jnp.asarray([8.4 + 17.5 / 2]),
                           "vertical")[0]
    )  # fmt: skip
    vg = 1e3 * (o["vertical_gap"] - float(p.magnet.z0))
    # per point, then the larger of each bogie's front and rear swings (signed at the larger)
    dl = 1e3 * (o["lateral_offsets"] - ref["lateral_offsets"][None])
    pick = np.abs(dl).max(axis=0).argmax(axis=1)  # the bogie's point that swings most
    lg = dl[:, np.arange(dl.shape[1]), pick]
    base = 1e3 * (ref["vertical_gap"] - float(p.magnet.z0))  # the settled gaps
    s = {
        "sweep_hz": [f0, f1],
        "sweep_rate_hz_s": rate,
        "static_long_span_mid_mm": -1e3 * long_mid,  # downward deflection reported negative
        "settled_vertical_gap_mm": (1e3 * ref["vertical_gap"]).tolist(),
        "settled_lateral_offset_mm": (1e3 * ref["lateral_gap_change"]).tolist(),
        "paper": PAPER,
        "modes": modes,
        "vertical_gap_mm": {"min": float(vg.min() + 8.0), "max": float(vg.max() + 8.0)},
        "vertical_gap_swing_mm_per_bogie": np.abs(vg - base).max(axis=0).tolist(),
        "lateral_gap_swing_mm_per_bogie": np.abs(lg).max(axis=0).tolist(),
        "deflection_vertical_amplitude_mm": (1e3 * np.abs(o["deflection_vertical"]
                                             - o["deflection_vertical"][0]).max(0)).tolist(),
        "deflection_lateral_amplitude_mm": (1e3 * np.abs(o["deflection_lateral"]).max(0)).tolist(),
        "levitation_holds": bool(
            np.isnan(float(tr.event_time)) and bool(tr.ok) and bool(settle.ok)
        ),
        "contact_event_s": float(tr.event_time),
        "solver_steps": int(tr.stats["num_steps"]),
        "sim_time_s": t_sim,
        "smoke": bool(args.smoke),
    }  # fmt: skip

    plt = plotting.use_agg()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for j, n in enumerate(names):
        if modes[n]["swept"]:
            axes[0].plot(freq, 1e3 * dq[:, j], lw=0.6, label=f"{n} ({fn[j]:.1f} Hz)")
    axes[0].set_ylabel("modal deflection − static [mm]")
    axes[0].legend(fontsize=7, ncol=2)
    for b in range(vg.shape[1]):
        axes[1].plot(freq, vg[:, b] + 8.0, lw=0.6, label=f"bogie {b + 1}")
        axes[2].plot(freq, lg[:, b], lw=0.6, label=f"bogie {b + 1}")
    axes[1].set_ylabel("vertical gap [mm]")
    axes[2].set_ylabel("lateral gap change [mm]")
    axes[2].set_xlabel("shaker frequency [Hz] (swept in time)")
    axes[1].legend(fontsize=7, ncol=4)
    axes[0].set_title(f"vehicle standing on the switch, {AMPLITUDE:.0e} N swept at each segment "
                      "centre")  # fmt: skip
    for a in axes:
        a.grid(alpha=0.3)
    path = plotting.save(fig, args.out / "ems_resonance.png")

    print("EMS vehicle standing on the segmented switch, swept shaker (case 1)")
    print(f"  sweep {f0:g}-{f1:g} Hz at {rate:g} Hz/s: {t_sim:.1f} s, {s['solver_steps']} steps")
    print(f"  static long-span mid-span deflection {s['static_long_span_mid_mm']:.2f} mm "
          f"(paper {PAPER['static_long_span_mm']} mm)")  # fmt: skip
    print("    mode              bare f [Hz] ζ   coupled f [Hz] ζ   static [mm]  amplitude [mm]"
          "  steady bare/coupled [mm]")  # fmt: skip
    for n, m in modes.items():
        if m["swept"]:
            print(f"    {n:17s} {m['natural_hz']:6.2f} {m['bare_damping_ratio']:.3f}"
                  f"   {m['coupled_hz']:6.2f} {m['coupled_damping_ratio']:.3f}"
                  f"   {m['static_mm']:9.3f}   {m['dynamic_amplitude_mm']:9.3f}"
                  f"      {m['steady_resonance_bare_mm']:.2f} / "
                  f"{m['steady_resonance_coupled_mm']:.2f}")  # fmt: skip
    print(
        f"  vertical gap {s['vertical_gap_mm']['min']:.2f}..{s['vertical_gap_mm']['max']:.2f} mm;"
        f" swing per bogie " + " ".join(f"{x:.2f}" for x in s["vertical_gap_swing_mm_per_bogie"])
    )
    print(
        "  settled lateral offset per bogie [mm] "
        + " ".join(f"{x:.2f}" for x in s["settled_lateral_offset_mm"])
    )
    print("  lateral gap swing per bogie [mm] "
          + " ".join(f"{x:.2f}" for x in s["lateral_gap_swing_mm_per_bogie"]))  # fmt: skip
    print(f"  levitation holds (no contact event): {s['levitation_holds']}")
    print(f"  wrote {path} and {args.out / 'summary.json'}")
    return s


def headline(s: dict) -> list[study.Row]:
    """The paper's case-1 numbers against ours (static deflection, resonance swings, gaps)."""
    v1 = s["modes"]["seg2_vertical_1"]
    l1 = s["modes"]["seg2_lateral_1"]
    lat = max(s["lateral_gap_swing_mm_per_bogie"])
    vg = s["vertical_gap_mm"]
    v_swing = max(s["vertical_gap_swing_mm_per_bogie"])
    return [
        study.near(
            "long-span static deflection",
            "about −1.7 mm",
            -1.7,
            0.1,
            s["static_long_span_mid_mm"],
            "mm",
        ),
        study.near(
            "long span 1st vertical resonance swing",
            "±2.2 mm",
            2.2,
            0.1,
            v1["dynamic_amplitude_mm"],
            "mm",
        ),
        study.ours_only(
            "  … its coupled damping / F/(2ζk) prediction",
            f"ζ {v1['coupled_damping_ratio']:.3f} (bare {v1['bare_damping_ratio']:.3f}); "
            f"{v1['steady_resonance_coupled_mm']:.2f} mm",
        ),
        study.near(
            "long span 1st lateral resonance swing",
            "±3.5 mm",
            3.5,
            0.1,
            l1["dynamic_amplitude_mm"],
            "mm",
        ),
        study.near(
            "vertical gap swing about 8 mm (largest bogie)",
            "±1.2 mm",
            1.2,
            0.1,
            v_swing,
            "mm",
        ),
        study.ours_only(
            "vertical gap during the sweep (min–max)", f"{vg['min']:.2f}–{vg['max']:.2f} mm"
        ),
        study.near("largest lateral gap swing of a bogie", "±4 mm", 4.0, 1.0, lat, "mm"),
        study.holds(
            "levitation holds through resonance",
            "holds",
            study.fmt(s["levitation_holds"]),
            s["levitation_holds"],
            "no contact event",
        ),
    ]


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
