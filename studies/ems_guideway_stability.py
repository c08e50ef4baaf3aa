r"""EMS levitation on flexible girders: where the gap controller pumps energy into a girder mode,
the stability boundary, its Hopf type, and a controller tuned by gradient to be stable on every
girder of a box.

The model (``models.ems_guideway``): one magnet of the Korean urban vehicle (1598 kg carried,
Table 4's magnet and our reading of its observer and state-feedback law, ``control.ems``) with
a delayed gap sensor (first-order Padé, τ_d = 1 ms: assumed, a digital loop's sampling plus
filtering), standing on one girder mode of frequency f and modal mass M per magnet (the
share of a span's generalised mass that one magnet sees). The box of girders: f = 10–80 Hz,
M = 200–3000 kg. The controller's five gains are the design variables; the preset is Table 4's
(K_zpp 4, K_zp 40, K_z 7, K_gp 40, K_g 7, with the gain scaling of ``control.ems``).

1. The reduced case: one magnet with a PD law on the delayed gap and a linearised coil over one
   mode: the stability boundary in girder frequency from the eigenvalues against the
   Routh–Hurwitz boundary of the closed-form polynomial (``models.ems_guideway``), and the
   linear time domain against the eigenvalues on both sides.
2. Maps: the largest real part and the smallest damping ratio of the linearised coupled system
   over the box, and over the sensor delay (0.1–4 ms) for the lightest girders (one compiled
   ``jax.lax.map`` of eigen-analyses: ``designs_per_s``); the boundary per mass by root
   finding on the critical eigenvalue's real part, with its derivative d f* / d M by the
   implicit-function theorem (autodiff of the eigenvalue) against finite differences of the
   root.
3. Why: the work per cycle of the magnet force on the girder in the critical mode against the
   girder's own damping (energy flows *into* the girder where it is unstable).
4. Nonlinear confirmation (``simulate``, Tsit5): from a small perturbation on the worst girder of
   the box, the preset grows and the tuned controller decays. Just outside the boundary (σ = +1
   and +2 1/s) the growth from 20 µm into a limit cycle or to touchdown (the gap below 1 mm),
   and 1 mm and 3 mm perturbations just inside it: subcritical where one of these grows (a
   stable rest state and a growing large oscillation coexist), supercritical where the outside
   runs settle on small limit cycles that grow with σ and the inside ones decay, undetermined
   otherwise (e.g. runs too short to settle).
5. Robust tuning: the five gains maximise a smooth minimum of the damping ratios over a 3 × 3
   family of girders of the box (its corners and centre lines; L-BFGS, forward-mode gradients
   through the eigenvalues, ``tune.minimize``), subject to the switch paper's excitation (case
   1: its 10 kN harmonic shaker force on the girder, shared by the 8 magnets over a span, i.e.
   1.25 kN on the mode per magnet, swept 1–100 Hz) leaving the gap swing under 3 mm and the
   current swing under 10 A on every girder of the family, and a static stiffness of at least
   4e6 N/m (about the magnet's own negative stiffness). Compared with the preset and with a
   grid search over the same gains (4 levels each, 1024 designs), counting evaluations; the
   tuned map is recomputed over the whole box.

6. Moving at low speed: the magnet crossing two light spans (first mode 40 Hz, 200 kg per
   magnet, 10 m; ``models.ems_guideway.Spans``) at 10 and 30 km/h, preset and tuned, in the
   time domain (the maps are for a standing vehicle; a moving one is a time-varying system).

Writes ``summary.json`` and ``ems_guideway_stability.png`` to ``--out``.
"""

from __future__ import annotations

import itertools
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq

from maglev_jax import drives, lti, plotting, study, tune
from maglev_jax.control import ems
from maglev_jax.models import ems_guideway as eg
from maglev_jax.simulate import simulate
from maglev_jax.study import check, holds, ours_only

STUDY = study.Study("ems_guideway_stability", paper="ems_switch", kind="tuning", order=3)

TAU = 1e-3  # s, gap-sensor delay (assumed)
BOX_HZ = (10.0, 80.0)
BOX_KG = (200.0, 3000.0)
GAINS = ("K_zpp", "K_zp", "K_z", "K_gp", "K_g")
GAIN_BOUNDS = (1.0, 100.0)
SHAKER_N = 1e4 / 8  # N: the switch paper's 10 kN case-1 shaker shared by 8 magnets on a span
GAP_LIMIT = 3e-3  # m
CURRENT_LIMIT = 10.0  # A
STIFFNESS_MIN = 4e6  # N/m
SMOOTH_T = 0.01  # temperature of the smooth minimum of damping ratios [-]


def base_params() -> eg.Params:
    return eg.Params.korea_urban(sensor_delay=TAU)


def with_gains(p: eg.Params, gains) -> eg.Params:
    g = jnp.asarray(gains)
    return p.replace(ctrl=p.ctrl.replace(**{k: g[i] for i, k in enumerate(GAINS)}))


def gains_of(p: eg.Params) -> np.ndarray:
    return np.array([float(getattr(p.ctrl, k)) for k in GAINS])


def on_girder(p: eg.Params, f_hz, mass) -> eg.Params:
    return p.replace(girder=eg.Girder.single_mode(f_hz, mass))


def sigma_zeta(p: eg.Params, f_hz, mass):
    """(largest real part [1/s], smallest damping ratio [-]) on one girder."""
    lam = eg.poles(on_girder(p, f_hz, mass))
    return jnp.max(jnp.real(lam)), jnp.min(eg.damping_ratios(lam))


@jax.jit
def stability_map(gains, f_flat, m_flat, tau=TAU):
    """σ and ζ_min over (f, M) pairs at the sensor delay ``tau`` [s], one eigen-analysis each
    under ``lax.map`` (no vmapped LAPACK)."""
    p = with_gains(base_params(), gains).replace(sensor_delay=tau)
    return jax.lax.map(lambda fm: sigma_zeta(p, fm[0], fm[1]), jnp.stack([f_flat, m_flat], 1))


def delay_margin(gains, f_ax, mass, delays) -> float:
    """The largest of ``delays`` [s] (ascending) up to which every girder of ``f_ax`` [Hz] at
    ``mass`` [kg] is stable (0 if none)."""
    ok = 0.0
    for tau in delays:
        sig, _ = stability_map(
            jnp.asarray(gains), jnp.asarray(f_ax), jnp.full(len(f_ax), mass), tau
        )
        if float(jnp.max(sig)) >= 0:
            break
        ok = float(tau)
    return ok


@jax.jit
def sigma_of(gains, f_hz, mass):
    return sigma_zeta(with_gains(base_params(), gains), f_hz, mass)[0]


sigma_grad = jax.jit(jax.jacfwd(sigma_of, argnums=(1, 2)))


def boundary(gains, mass, f_grid, s=None) -> float | None:
    """The lowest girder frequency [Hz] of ``f_grid``'s range where σ changes sign (brentq),
    or None; ``s``: σ on ``f_grid`` where already known (a column of the map)."""
    if s is None:
        s = np.array([float(sigma_of(gains, f, mass)) for f in f_grid])
    idx = np.flatnonzero(np.sign(s[:-1]) != np.sign(s[1:]))
    if idx.size == 0:
        return None
    i = int(idx[0])
    return brentq(lambda f: float(sigma_of(gains, f, mass)), f_grid[i], f_grid[i + 1], xtol=1e-12)


def family(n_f=3, n_m=3):
    f = np.geomspace(*BOX_HZ, n_f)
    m = np.geomspace(*BOX_KG, n_m)
    return jnp.asarray([(a, b) for a in f for b in m])


def smooth_min(z, T=SMOOTH_T):
    return -T * jax.nn.logsumexp(-z / T)


def family_zetas(p: eg.Params, fam) -> jax.Array:
    return jax.lax.map(
        lambda fm: eg.damping_ratios(eg.poles(on_girder(p, fm[0], fm[1]))), fam
    ).reshape(-1)


def excitation_peaks(p: eg.Params, f_hz, mass, omega) -> jax.Array:
    """Largest gap [m] and current [A] swing under a SHAKER_N modal force over ``omega``."""
    q = on_girder(p, f_hz, mass)
    y0 = eg.equilibrium(q)
    A = eg.linearize(q)
    n = y0.shape[0]
    B = jnp.zeros((n, 1)).at[n - 1, 0].set(1.0 / q.girder.mass[0])

    def out(y):
        o = eg.outputs(0.0, y, q)
        return jnp.stack([o["gap"][0], o["current"][0]])

    C = jax.jacfwd(out)(y0)
    H = lti.freqresp(lti.StateSpace(A, B, C, jnp.zeros((2, 1))), omega)  # (2, 1, n_w)
    return SHAKER_N * jnp.max(jnp.abs(H[:, 0, :]), axis=-1)


def constraints_fn(fam, omega):
    def g(p):
        peaks = jax.lax.map(lambda fm: excitation_peaks(p, fm[0], fm[1], omega), fam)
        k_s = ems.static_stiffness(p.magnet, p.ctrl, p.mass)
        return jnp.concatenate(
            [
                peaks[:, 0] / GAP_LIMIT - 1.0,
                peaks[:, 1] / CURRENT_LIMIT - 1.0,
                jnp.atleast_1d(1.0 - k_s / STIFFNESS_MIN),
            ]
        )

    return g


def energy_ratio(p: eg.Params, f_hz, mass) -> float:
    """Work of the magnet force on the girder per cycle of the critical mode over the work the
    girder's damping dissipates (> 1: the loop feeds the mode faster than it is damped)."""
    q = on_girder(p, f_hz, mass)
    y0 = eg.equilibrium(q)
    A = np.asarray(eg.linearize(q))
    lam, vec = np.linalg.eig(A)
    k = int(np.argmax(np.where(np.abs(lam.imag) > 1e-6, lam.real, -np.inf)))
    v = vec[:, k]
    dforce = np.asarray(jax.jacfwd(lambda y: eg.outputs(0.0, y, q)["force"][0])(y0))
    n = A.shape[0]
    qdot = v[n - 1]
    f_girder = -float(q.girder.shapes[0, 0]) * (dforce @ v)  # the force on the girder
    w = abs(lam[k].imag)
    work_in = np.pi / w * np.real(f_girder * np.conj(qdot))
    c_g = 2 * float(q.girder.damping[0]) * float(q.girder.mass[0]) * 2 * np.pi * f_hz
    work_damp = np.pi / w * c_g * abs(qdot) ** 2
    return float(work_in / work_damp)


def nonlinear_run(p: eg.Params, f_hz, mass, t1, dq, n_save=2001):
    """Girder deflection deviation [m] and gaps [m] after a modal perturbation ``dq`` [m]; stops
    at touchdown (gap below 1 mm)."""
    q = on_girder(p, f_hz, mass)
    y0 = eg.equilibrium(q)
    n_mag = q.girder.n_magnets * len(eg.MAGNET_STATES)
    y_start = y0.at[n_mag].add(dq)

    def touchdown(t, y, args):
        return eg.outputs(t, y, args)["gap"][0] - 1e-3

    tr = simulate(
        eg.vector_field,
        y_start,
        t1,
        args=drives.Args(q, drives.Standing(), None),
        n_save=n_save,
        outputs=eg.outputs,
        rtol=1e-8,
        atol=1e-12,
        max_steps=400_000,
        event=touchdown,
    )
    t = np.asarray(tr.ts)
    modal = np.asarray(tr.outputs["modal"])[:, 0] - float(y0[n_mag])
    gap = np.asarray(tr.outputs["gap"])[:, 0]
    ok = np.isfinite(modal)
    touched = tr.event_time is not None and bool(np.isfinite(np.asarray(tr.event_time)))
    return t[ok], modal[ok], gap[ok], touched


def growth_rate(t, x, t_from, window=0.05, linear_below=2e-4):
    """Slope of log|x| peaks per ``window`` [s] after ``t_from`` [s] while |x| stays below
    ``linear_below`` [m] (the linear regime) [1/s]."""
    x = np.abs(x)
    big = np.flatnonzero(x > linear_below)
    stop = t[big[0]] if big.size else t[-1]
    sel = (t >= t_from) & (t <= stop)
    t, x = t[sel], x[sel]
    if t.size < 2:
        return float("nan")
    edges = np.arange(t[0], t[-1], window)
    peaks, mids = [], []
    for a, b in itertools.pairwise(edges):
        w = (t >= a) & (t < b)
        if w.any() and x[w].max() > 0:
            peaks.append(x[w].max())
            mids.append(0.5 * (a + b))
    if len(peaks) < 3:
        return float("nan")
    return float(np.polyfit(mids, np.log(peaks), 1)[0])


MOVING_SPANS = dict(frequency_hz=40.0, modal_mass=200.0, span=10.0, n_spans=2)
MOVING_KMH = (10.0, 30.0)


def moving_runs(p: eg.Params, speeds_kmh, smoke) -> list[dict]:
    """The magnet crossing a line of light spans (``MOVING_SPANS``: first mode inside the box)
    at each speed, from 1 m onto the first span to the end of the last (or touchdown)."""
    cfg = dict(MOVING_SPANS)
    spans = eg.Spans.from_first_mode(
        cfg.pop("frequency_hz"), cfg.pop("modal_mass"), cfg.pop("span"), n_spans=cfg["n_spans"]
    )
    q = p.replace(girder=spans)
    out = []
    for v_kmh in speeds_kmh:
        v = v_kmh / 3.6
        length = float(spans.span) * spans.n_spans - 1.0
        t1 = min(length / v, 1.5 if smoke else 30.0)
        drive = drives.ConstantSpeed(v, start=1.0)

        def touchdown(t, y, args):
            return eg.outputs(t, y, args)["gap"][0] - 1e-3

        tr = eg.run(
            q, drive, t1=t1, n_save=1501, rtol=1e-8, atol=1e-12, max_steps=600_000, event=touchdown
        )
        gap = np.asarray(tr.outputs["gap"])[:, 0]
        gap = gap[np.isfinite(gap)]
        et = None if tr.event_time is None else float(np.asarray(tr.event_time))
        touched = et is not None and np.isfinite(et)
        out.append(
            {
                "speed_kmh": v_kmh,
                "t1_s": t1,
                "touchdown": bool(touched),
                "touchdown_s": et if touched else None,
                "max_gap_change_m": float(np.max(np.abs(gap - float(q.magnet.z0)))),
            }
        )
    return out


def reduced_case() -> dict:
    rp = eg.ReducedParams.korea_urban()

    def sig(f):
        A = np.asarray(eg.reduced_state_matrix(rp.replace(girder_hz=f)))
        return float(np.max(np.linalg.eigvals(A).real))

    def minor(f):
        m, _ = lti.hurwitz(eg.reduced_polynomial(rp.replace(girder_hz=f)))
        return float(m[-2])

    f_eig = brentq(sig, 6.0, 14.0, xtol=1e-12, rtol=1e-14)
    f_rh = brentq(minor, 6.0, 14.0, xtol=1e-12, rtol=1e-14)
    return {"boundary_eig_hz": f_eig, "boundary_rh_hz": f_rh, "rel_diff": abs(f_eig / f_rh - 1)}


def tune_robust(fam, omega, steps):
    base = base_params()

    def loss(p):
        return -smooth_min(family_zetas(p, fam))

    free = {f"ctrl.{k}": GAIN_BOUNDS for k in GAINS}
    t0 = time.perf_counter()
    res = tune.minimize(
        loss,
        base,
        free=free,
        constraints=(constraints_fn(fam, omega),),
        mode="forward",
        steps=steps,
        outer_rounds=4,
        progress=False,
    )
    return res, time.perf_counter() - t0


def grid_search(fam, omega, levels):
    base = base_params()
    cons = constraints_fn(fam, omega)

    @jax.jit
    def evaluate(gains):
        p = with_gains(base, gains)
        return smooth_min(family_zetas(p, fam)), jnp.max(cons(p))

    grid = np.array(list(itertools.product(levels, repeat=len(GAINS))))
    t0 = time.perf_counter()
    zeta, viol = jax.lax.map(evaluate, jnp.asarray(grid))
    zeta, viol = np.asarray(zeta), np.asarray(viol)
    wall = time.perf_counter() - t0
    feasible = viol <= 0
    best = int(np.argmax(np.where(feasible, zeta, -np.inf)))
    return {
        "evals": int(grid.shape[0]),
        "wall_s": wall,
        "best_gains": grid[best].tolist(),
        "best_smooth_min_zeta": float(zeta[best]),
        "n_feasible": int(feasible.sum()),
    }


def add_arguments(ap):
    ap.add_argument("--n-f", type=int, default=36, help="map points in girder frequency")
    ap.add_argument("--n-m", type=int, default=24, help="map points in girder modal mass")
    ap.add_argument("--steps", type=int, default=40, help="tuning steps per outer round")


def run(args) -> dict:
    if args.smoke:
        args.n_f, args.n_m, args.steps = 10, 6, 6
    s: dict = {"sensor_delay_s": TAU, "box_hz": list(BOX_HZ), "box_kg": list(BOX_KG)}
    clock = {"t": time.perf_counter()}
    timings = s["timings_s"] = {}

    def lap(name):
        now = time.perf_counter()
        timings[name] = now - clock["t"]
        clock["t"] = now
        print(f"  [{name}: {timings[name]:.1f} s]", flush=True)

    s["reduced"] = reduced_case()
    lap("reduced")

    # ---- maps of the preset
    base = base_params()
    g0 = gains_of(base)
    f_ax = np.geomspace(*BOX_HZ, args.n_f)
    m_ax = np.geomspace(*BOX_KG, args.n_m)
    F, M = np.meshgrid(f_ax, m_ax, indexing="ij")
    ff, mm = jnp.asarray(F.ravel()), jnp.asarray(M.ravel())
    t0 = time.perf_counter()
    jax.block_until_ready(stability_map(g0, ff, mm))
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    sig0, zeta0 = jax.block_until_ready(stability_map(g0, ff, mm))
    map_s = time.perf_counter() - t0
    sig0, zeta0 = np.asarray(sig0).reshape(F.shape), np.asarray(zeta0).reshape(F.shape)
    s["designs_per_s"] = F.size / map_s
    s["map_compile_s"] = compile_s
    s["min_damping_preset"] = float(zeta0.min())
    iw = np.unravel_index(np.argmin(zeta0), F.shape)
    worst = (float(F[iw]), float(M[iw]))
    s["worst_girder_preset"] = {"hz": worst[0], "kg": worst[1]}
    s["preset_unstable_fraction"] = float(np.mean(sig0 > 0))
    lap("map")

    # ---- the boundary at the lightest mass, and its derivative in the mass
    m_light = BOX_KG[0]
    bounds_by_mass = [boundary(g0, m, f_ax, sig0[:, j]) for j, m in enumerate(m_ax)]
    f_star = bounds_by_mass[0]  # the lightest mass of the box
    s["critical_girder_hz_preset"] = f_star
    s["boundary_hz_by_mass"] = [b if b is not None else float("nan") for b in bounds_by_mass]
    if f_star is not None:
        ds_df, ds_dm = (float(v) for v in sigma_grad(g0, f_star, m_light))
        dfdm_ad = -ds_dm / ds_df
        h = 1e-3 * m_light
        near = np.array([f_star / 1.05, f_star * 1.05])  # the root moves by ~h·slope only
        fp, fm_ = boundary(g0, m_light + h, near), boundary(g0, m_light - h, near)
        dfdm_fd = (fp - fm_) / (2 * h)
        s["boundary_slope_hz_per_kg"] = {"autodiff": dfdm_ad, "finite_difference": dfdm_fd}
        s["energy_ratio_outside"] = energy_ratio(base, f_star * 1.1, m_light)
        s["energy_ratio_inside"] = energy_ratio(base, f_star / 1.1, m_light)
    lap("boundary")

    # ---- robust tuning, and the grid search over the same gains
    fam = family()
    omega = 2 * np.pi * jnp.geomspace(1.0, 100.0, 200 if not args.smoke else 80)
    res, tune_s = tune_robust(fam, omega, args.steps)
    g_t = gains_of(res.params)
    s["tuned_gains"] = dict(zip(GAINS, g_t.tolist(), strict=True))
    s["preset_gains"] = dict(zip(GAINS, g0.tolist(), strict=True))
    s["evals_gradient"] = int(res.n_loss_evals + res.n_grad_evals)
    s["tune_s"] = tune_s
    s["tune_reason"] = str(res.reason)
    lap("tune")
    cons = constraints_fn(fam, omega)
    s["tuned_constraint_max"] = float(jnp.max(cons(res.params)))
    s["preset_constraint_max"] = float(jnp.max(cons(base)))
    s["tuned_smooth_min_zeta"] = float(smooth_min(family_zetas(res.params, fam)))
    s["preset_smooth_min_zeta"] = float(smooth_min(family_zetas(base, fam)))
    levels = np.geomspace(*GAIN_BOUNDS, 4 if not args.smoke else 2)
    gs = grid_search(fam, omega, levels)
    s["grid"] = gs
    s["evals_grid"] = gs["evals"]
    lap("grid")

    sig1, zeta1 = stability_map(jnp.asarray(g_t), ff, mm)
    sig1, zeta1 = np.asarray(sig1).reshape(F.shape), np.asarray(zeta1).reshape(F.shape)
    s["min_damping_tuned"] = float(zeta1.min())
    delays = np.geomspace(1e-4, 4e-3, 12 if not args.smoke else 5)
    s["delay_margin_s"] = {
        "preset": delay_margin(g0, f_ax, BOX_KG[0], delays),
        "tuned": delay_margin(g_t, f_ax, BOX_KG[0], delays),
        "delays_tried_s": delays.tolist(),
        "mass_kg": BOX_KG[0],
    }
    s["tuned_unstable_fraction"] = float(np.mean(sig1 > 0))

    # ---- the gradient of the smallest damping against finite differences (preset, worst)
    def zmin_of_kzp(k):
        return sigma_zeta(with_gains(base, jnp.asarray(g0).at[1].set(k)), *worst)[1]

    gad = float(jax.jacfwd(zmin_of_kzp)(g0[1]))
    hh = 1e-4 * g0[1]
    gfd = float((zmin_of_kzp(g0[1] + hh) - zmin_of_kzp(g0[1] - hh)) / (2 * hh))
    s["dzeta_dKzp"] = {"autodiff": gad, "finite_difference": gfd}

    # ---- nonlinear confirmation on the worst girder, and the Hopf type
    t1 = 3.0 if not args.smoke else 1.0
    nl = {}
    for name, p in (("preset", base), ("tuned", res.params)):
        t, dq, gap, touched = nonlinear_run(p, *worst, t1, 1e-6)
        lam_sigma = float(sigma_zeta(p, *worst)[0])
        nl[name] = {
            "growth_rate": growth_rate(t, dq, 0.05),
            "sigma": lam_sigma,
            "touchdown": touched,
            "final_amplitude_m": float(np.abs(dq[-len(dq) // 10 :]).max()),
            "t": t,
            "dq": dq,
        }
    lap("gradient check, tuned map")
    s["nonlinear_worst"] = {
        k: {a: b for a, b in v.items() if a not in ("t", "dq")} for k, v in nl.items()
    }
    s["moving"] = {
        "spans": MOVING_SPANS,
        "preset": moving_runs(base, MOVING_KMH, args.smoke),
        "tuned": moving_runs(res.params, MOVING_KMH, args.smoke),
    }
    s["hopf"] = hopf_type(base, m_light, f_star, args.smoke) if f_star is not None else {}
    s["hopf_type"] = s["hopf"].get("type", "none")
    lap("nonlinear")

    plot(
        F,
        M,
        zeta0,
        zeta1,
        f_ax,
        bounds_by_mass,
        m_ax,
        nl,
        s,
        args.out / "ems_guideway_stability.png",
    )
    print_table(s)
    return s


def hopf_type(p, mass, f_star, smoke) -> dict:
    """Runs on either side of the boundary at ``mass``: the limit-cycle amplitude outside, and a
    large perturbation inside (module docstring)."""
    t1 = 8.0 if not smoke else 2.0
    out = {}
    # outside: where σ = +1 and +2 1/s (found along the frequency); inside: mirrored
    g = gains_of(p)
    side = 1.0 if float(sigma_of(g, f_star * 1.05, mass)) > 0 else -1.0

    def at_sigma(target):
        def fn(x):
            return float(sigma_of(g, f_star * np.exp(side * x), mass)) - target

        x = brentq(fn, 0.0 if target > 0 else -0.7, 0.7 if target > 0 else 0.0, xtol=1e-10)
        return f_star * float(np.exp(side * x))

    runs = {}
    for label, target, dq in (
        ("outside_1", 1.0, 2e-5),
        ("outside_2", 2.0, 2e-5),
        ("inside_1mm", None, 1e-3),
        ("inside_3mm", None, 3e-3),
    ):
        # inside: the mirror image of outside_1 in log frequency (the largest real part there is
        # the slow levitation pole's, so it cannot be targeted)
        f = at_sigma(target) if target is not None else f_star**2 / runs["outside_1"]["hz"]
        t, x, gap, touched = nonlinear_run(p, f, mass, t1, dq)
        n10 = len(x) // 10
        tail = np.abs(x[-n10:]).max() if n10 else float("nan")
        before = np.abs(x[-2 * n10 : -n10]).max() if n10 else float("nan")
        runs[label] = {
            "hz": f,
            "sigma": float(sigma_of(g, f, mass)),
            "start_m": dq,
            "amplitude_m": float(tail),
            "settled": bool(not touched and abs(tail / before - 1) < 0.05),
            "touchdown": touched,
            "min_gap_m": float(gap.min()),
        }
    out["runs"] = runs
    o1, o2 = runs["outside_1"], runs["outside_2"]
    inside = [runs["inside_1mm"], runs["inside_3mm"]]
    inside_grows = any(r["touchdown"] or r["amplitude_m"] > r["start_m"] for r in inside)
    small_cycles = o1["settled"] and o2["settled"] and o1["amplitude_m"] < o2["amplitude_m"]
    if inside_grows:  # a large oscillation grows where the rest state is stable: bistable
        out["type"] = "subcritical"
    elif small_cycles:
        out["type"] = "supercritical"
    else:  # e.g. runs too short to settle (smoke)
        out["type"] = "undetermined"
    out["amplitude_ratio_sigma2_vs_sigma1"] = o2["amplitude_m"] / o1["amplitude_m"]
    return out


def plot(F, M, zeta0, zeta1, f_ax, bounds, m_ax, nl, s, path):
    plt = plotting.use_agg()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, z, title in ((axes[0], zeta0, "preset (Table 4)"), (axes[1], zeta1, "tuned")):
        levels = np.linspace(-0.1, 0.3, 17)
        cs = ax.contourf(F, M, np.clip(z, -0.1, 0.3), levels=levels, cmap="RdYlGn")
        ax.contour(F, M, z, levels=[0.0], colors="k", linewidths=1.5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("girder frequency [Hz]")
        ax.set_ylabel("girder modal mass per magnet [kg]")
        ax.set_title(f"smallest damping ratio, {title}")
        fig.colorbar(cs, ax=ax)
    b = np.array([x if x is not None else np.nan for x in bounds])
    axes[0].plot(b, m_ax, "b--", label="boundary (root finding)")
    axes[0].legend(loc="lower left", fontsize=8)
    ax = axes[2]
    for name, style in (("preset", "r-"), ("tuned", "g-")):
        ax.plot(nl[name]["t"], 1e3 * nl[name]["dq"], style, lw=0.8, label=name)
    w = s["worst_girder_preset"]
    ax.set_title(f"nonlinear, worst girder ({w['hz']:.0f} Hz, {w['kg']:.0f} kg)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("girder deflection change [mm]")
    ax.legend()
    fig.tight_layout()
    plotting.save(fig, path)


def print_table(s):
    r = s["reduced"]
    print(
        f"reduced case boundary: eigenvalues {r['boundary_eig_hz']:.9f} Hz, "
        f"Routh-Hurwitz {r['boundary_rh_hz']:.9f} Hz"
    )
    print(
        f"map: {s['designs_per_s']:.0f} designs/s; preset min damping "
        f"{s['min_damping_preset']:.4f}, tuned {s['min_damping_tuned']:.4f}"
    )
    print(f"critical girder (preset, {BOX_KG[0]:.0f} kg): {s['critical_girder_hz_preset']}")
    print(f"tuning: {s['evals_gradient']} evaluations ({s['tune_reason']})")
    print(f"grid search: {s['evals_grid']} evaluations")
    print(f"Hopf: {s['hopf_type']}")


def _hopf_text(s: dict) -> str:
    runs = s.get("hopf", {}).get("runs", {})
    if not runs:
        return ""

    def end(r):
        return "touchdown" if r["touchdown"] else f"{1e6 * r['amplitude_m']:.0f} µm"

    o1, o2, i1, i3 = (runs[k] for k in ("outside_1", "outside_2", "inside_1mm", "inside_3mm"))
    return (
        f"outside (σ = +1 / +2 1/s) from 20 µm: {end(o1)} / {end(o2)}; inside (σ = "
        f"{i1['sigma']:.2f} 1/s) from 1 mm: {end(i1)}, from 3 mm: {end(i3)}"
    )


def headline(s: dict) -> list[study.Row]:
    r = s["reduced"]
    rows = [
        check(
            "Reduced case: eigenvalue boundary vs Routh-Hurwitz boundary",
            f"{r['boundary_eig_hz']:.6f} vs {r['boundary_rh_hz']:.6f} Hz "
            f"(rel. {r['rel_diff']:.1e})",
            r["rel_diff"] <= 1e-6,
            "≤ 1e-6",
        ),
        check(
            "Preset controller unstable on some girder of the box",
            f"min damping {s['min_damping_preset']:.3f}, "
            f"{100 * s['preset_unstable_fraction']:.0f} % of the box unstable",
            s["min_damping_preset"] < 0,
        ),
        check(
            "Tuned controller stable on every girder of the box",
            f"min damping {s['min_damping_tuned']:.3f}",
            s["min_damping_tuned"] > 0,
        ),
        check(
            "Tuned controller meets the gap/current/stiffness limits",
            f"largest constraint {s['tuned_constraint_max']:.3f} (≤ 0)",
            s["tuned_constraint_max"] <= 1e-3,
        ),
    ]
    nl = s["nonlinear_worst"]
    rows.append(
        check(
            "Nonlinear run on the worst girder: preset grows, tuned decays",
            f"growth {nl['preset']['growth_rate']:.2f} vs {nl['tuned']['growth_rate']:.2f} 1/s "
            f"(largest real parts {nl['preset']['sigma']:.2f}, {nl['tuned']['sigma']:.2f})",
            nl["preset"]["growth_rate"] > 0 > nl["tuned"]["growth_rate"],
        )
    )
    if "boundary_slope_hz_per_kg" in s:
        b = s["boundary_slope_hz_per_kg"]
        rel = abs(b["autodiff"] / b["finite_difference"] - 1)
        rows.append(
            check(
                "d boundary / d girder mass: autodiff vs finite differences",
                f"{b['autodiff']:.5g} vs {b['finite_difference']:.5g} Hz/kg",
                rel < 1e-3,
            )
        )
        rows.append(
            check(
                "Energy into the girder per cycle over its damping: > 1 outside, < 1 inside",
                f"{s['energy_ratio_outside']:.2f} outside, {s['energy_ratio_inside']:.2f} inside",
                s["energy_ratio_outside"] > 1 > s["energy_ratio_inside"],
            )
        )
    dm = s["delay_margin_s"]
    rows.append(
        ours_only(
            "Largest sensor delay with every 200 kg girder of the box stable, preset / tuned",
            1e3 * dm["tuned"],
            "ms",
            paper=f"preset {1e3 * dm['preset']:.2f} ms (grid of delays)",
        )
    )
    mv = s["moving"]
    held = all(not r["touchdown"] and r["max_gap_change_m"] < 1e-3 for r in mv["tuned"])
    rows.append(
        check(
            "Crossing light spans (40 Hz, 200 kg) at 10 and 30 km/h: the tuned loop holds",
            "tuned max gap change "
            + ", ".join(f"{1e3 * r['max_gap_change_m']:.2f}" for r in mv["tuned"])
            + " mm; preset "
            + ", ".join(
                f"touchdown after {r['touchdown_s']:.2f} s"
                if r["touchdown"]
                else f"{1e3 * r['max_gap_change_m']:.2f} mm"
                for r in mv["preset"]
            ),
            held,
            "no touchdown, gap change < 1 mm",
        )
    )
    d = s["dzeta_dKzp"]
    rows.append(
        check(
            "d (smallest damping) / d K_zp: autodiff vs finite differences",
            f"{d['autodiff']:.6g} vs {d['finite_difference']:.6g}",
            abs(d["autodiff"] / d["finite_difference"] - 1) < 1e-3,
        )
    )
    rows.append(
        holds(
            "Tuned by gradient beats the grid search over the same gains",
            "(our comparison)",
            f"smooth-min damping {s['tuned_smooth_min_zeta']:.4f} in {s['evals_gradient']} "
            f"evaluations vs {s['grid']['best_smooth_min_zeta']:.4f} in {s['evals_grid']}",
            s["tuned_smooth_min_zeta"] >= s["grid"]["best_smooth_min_zeta"],
            kind=study.OWN_CHECK,
        )
    )
    rows.append(
        ours_only(
            "Critical girder frequency, preset, 200 kg per magnet",
            s["critical_girder_hz_preset"] or float("nan"),
            "Hz",
        )
    )
    rows.append(
        study.Row(
            "Hopf type at the boundary (nonlinear runs, 200 kg per magnet)",
            "not given",
            s["hopf_type"],
            None,
            _hopf_text(s),
            study.REPORTED,
        )
    )
    rows.append(ours_only("Eigen-analyses per second (map)", s["designs_per_s"], "1/s"))
    return rows


def main(argv=None):
    return study.main(STUDY, run, headline=headline, doc=__doc__, add_arguments=add_arguments,
                      argv=argv)  # fmt: skip


if __name__ == "__main__":
    main()
