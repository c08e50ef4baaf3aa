"""studies/kimm_yaw_damper_curving.py (docs/PAPERS.md §4) in smoke mode: the damper's tuning on the
held-gap model with its gradient against central finite differences, the levitated runs on the
smooth and one seeded irregular track per curve, the summary's shape and the figures; and its
headline rows on a hand-made summary."""

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study

KEYS = ("peak_yaw_acc", "rms_lateral_vibration_acc", "max_lateral_gap_mm", "gap_swing_mm",
        "current_swing_a")  # fmt: skip


def load():
    return load_study("kimm_yaw_damper_curving")


@pytest.mark.slow  # about 2.5 min: two levitated batches (6 runs of 308 states each) and a tuning
def test_kimm_yaw_damper_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    for png in ("kimm_yaw_acceleration.png", "kimm_lateral_gap.png", "kimm_levitation.png"):
        assert (tmp_path / png).stat().st_size > 30_000
    assert (tmp_path / "summary.json").exists()
    # the summary's keys, each shaped {"R60": {"with_damper", "without_damper"}, "R180": ...}
    for key in KEYS:
        assert set(s[key]) == {"R60", "R180"}
        for curve in ("R60", "R180"):
            assert set(s[key][curve]) == {"with_damper", "without_damper"}
    d = s["details"]
    assert d["solver_ok"] and d["seeds"] == 1
    for curve in ("R60", "R180"):
        smooth = d["smooth_track"][curve]
        # the irregular track works the gap loops harder than the smooth one (its lateral
        # metrics may even be lower on R60: the response to the irregularity adds to the ringing
        # after the curvature steps with either sign)
        for key in ("gap_swing_mm", "current_swing_a"):
            assert s[key][curve]["without_damper"] > smooth["without_damper"][key]
        # the quasi-static part dominates the raw RMS on the smooth track; Wd removes it
        assert (
            smooth["without_damper"]["rms_lateral_vibration_acc"]
            < 0.5 * (smooth["without_damper"]["rms_lateral_acc"])
        )
        gap = s["max_lateral_gap_mm"][curve]
        assert 1.0 < gap["without_damper"] < 13.5 and 1.0 < gap["with_damper"] < 13.5
        # the loops hold the gap through the curve on the smooth track (8 mm ± the band)
        assert smooth["with_damper"]["min_vertical_gap_mm"] > 6.0
        assert 0.0 < smooth["with_damper"]["gap_swing_mm"] < 2.0
        assert smooth["with_damper"]["current_swing_a"] > 0.1
        # the peak in the curve is the whole run's on the smooth track, not on an irregular one
        sw = smooth["without_damper"]
        assert sw["peak_yaw_acc"] == sw["peak_yaw_acc_whole_run"]
        seeded = d["seeded"][curve]["without_damper"]["peak_yaw_acc"]["mean"]
        assert seeded == s["peak_yaw_acc"][curve]["without_damper"]
        # the end-bogie chord's kinematic yaw acceleration is below the simulated peak
        assert 0 < d["kinematic_peak_yaw_acc"][curve] < smooth["without_damper"]["peak_yaw_acc"]
    # the curving gaps: the 60 m curve needs more than the 180 m one
    sm = d["smooth_track"]
    assert (
        sm["R60"]["without_damper"]["max_lateral_gap_mm"]
        > 2 * (sm["R180"]["without_damper"]["max_lateral_gap_mm"])
    )
    assert d["levitated_vs_held"]["max_relative_deviation"] < 0.02
    td = s["tuned_damper"]
    g = td["gradient_check"]
    for name in ("loss", "smooth_max_gap"):
        np.testing.assert_allclose(g["autodiff"][name], g["central_fd"][name], rtol=1e-3)
    assert g["autodiff"]["loss"][0] < 0  # a stiffer damper lowers the yaw acceleration here
    assert g["autodiff"]["smooth_max_gap"][0] > 0  # ... and costs lateral gap
    rs = td["resimulated"]
    np.testing.assert_allclose(rs["loss"], td["loss_end"], rtol=1e-4)
    assert rs["within_gap_limit"] and td["gap_limit_mm"] <= 13.5
    for name, (lo, hi) in td["bounds"].items():
        assert lo <= td[name] <= hi
    rows = mod.headline(s)
    assert len(rows) == 14 and all(r.kind in study.KINDS for r in rows)


def _summary():
    def pair(without, with_):
        return {"without_damper": without, "with_damper": with_}

    curve = {
        "peak_yaw_acc": pair(0.5, 0.3),
        "rms_lateral_vibration_acc": pair(0.1, 0.08),
        "max_lateral_gap_mm": pair(6.0, 6.3),
        "gap_swing_mm": pair(1.0, 1.1),
        "current_swing_a": pair(3.0, 3.2),
    }
    s = {k: {"R60": dict(v), "R180": dict(v)} for k, v in curve.items()}

    per_seed = {"peak_yaw_acc": ([0.5, 0.6], [0.3, 0.35]),
                "rms_lateral_vibration_acc": ([0.1, 0.12], [0.08, 0.1])}  # fmt: skip
    per_curve = {
        damper: {m: {"per_seed": v[k]} for m, v in per_seed.items()}
        for k, damper in enumerate(("without_damper", "with_damper"))
    }
    smooth = {"with_damper": {"gap_swing_mm": 0.1, "current_swing_a": 0.9}}
    sens = {"peak_yaw_acc": [0.06, 0.05], "max_lateral_gap_mm": [3.0, 3.5]}
    s["details"] = {
        "contact_limit_mm": 13.5,
        "seeds": 2,
        "seeded": {"R60": per_curve, "R180": per_curve},
        "smooth_track": {"R60": smooth, "R180": smooth},
        "kinematic_peak_yaw_acc": {"R60": 0.04, "R180": 0.023},
        "sensitivity_held": {
            "c_air_y_damped": {"R60": sens, "R180": sens},
            "cant_3deg": {"R60": sens, "R180": sens},
        },  # fmt: skip
        "levitated_vs_held": {"max_relative_deviation": 0.004},
    }
    s["tuned_damper"] = {
        "damper_c": 4.2e5,
        "damper_c_blowoff": 2e4,
        "damper_knee_velocity": 0.05,
        "gap_limit_mm": 7.0,
        "gradient_check": {"max_relative_error": 3e-6},
        "resimulated": {"max_lateral_gap_any_bogie_mm": 6.9, "within_gap_limit": True},
    }
    return s


@pytest.mark.slow  # about 70 s: one levitated R60 run at LEVITATED_TOL and one at TOL_CHECK
def test_levitated_tolerance_against_a_tight_reference():
    """The levitated runs' tolerance: on the study's R60 seeded track where the metrics differ
    most (the third seed, no damper), every headline metric equals that of a rtol 1e-9 run to
    1e-4 relative (measured: 2.2e-5; docs/performance.md)."""
    import jax

    mod = load()
    p = mod.ic.Params.kimm_urban()
    als, _, speeds = mod.curves()
    tracks = mod.irregularities(als[0], jax.random.split(jax.random.key(19), 5))
    track = jax.tree.map(lambda a: a[3:4], tracks)
    dampers = jax.tree.map(lambda a: a[None], mod.damper(mod.ic.Params.kimm_urban(damper=False)))
    window = mod.curve_window(als[0], float(speeds[0]))
    runs = [
        jax.tree.map(np.asarray, mod.make_levitated(p, 2401, tol)(dampers, track, speeds[0]))
        for tol in (mod.LEVITATED_TOL, mod.TOL_CHECK)
    ]
    ours, ref = (mod.run_metrics(o, 0, 0, window) for o in runs)
    assert ours["solver_ok"] and ref["solver_ok"]
    for k in (*KEYS, "rms_lateral_acc"):
        assert abs(ours[k] / ref[k] - 1) < 1e-4, k


def test_kimm_rows():
    """Three reproduced rows per curve (the paper's statements on the damper's effect), the
    reported swings and sensitivities, then levitated-vs-held, the gradient check and the
    re-simulated tuning as own checks."""
    mod = load()
    s = _summary()
    rows = mod.headline(s)
    kinds = [r.kind for r in rows]
    assert kinds.count(study.REPRODUCED) == 6 and kinds.count(study.OWN_CHECK) == 3
    assert kinds.count(study.REPORTED) == 5
    assert all(r.agrees for r in rows if r.kind != study.REPORTED)
    assert rows[0].ours.startswith("0.5 → 0.3 rad/s² (-40.0%; cut per seed 40.0%…41.7%)")
    s["peak_yaw_acc"]["R180"]["with_damper"] = 0.48  # only 4 % lower: not "clearly"
    s["max_lateral_gap_mm"]["R60"]["with_damper"] = 14.0  # beyond the contact limit
    s["details"]["levitated_vs_held"]["max_relative_deviation"] = 0.05
    by = {r.quantity: r for r in mod.headline(s)}
    assert not by["R180: the damper lowers the peak yaw acceleration"].agrees
    assert not by["R60: lateral gap of the bogie next to the damper, with and without it"].agrees
    assert not by["levitated model against its held-gap reduction (smooth track)"].agrees
    assert study.tally(rows)["reproduced"] == 6
