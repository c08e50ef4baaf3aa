"""studies/tune_bearing_damping.py (Hägele & Dignath 2008 §5.4, docs/PAPERS.md §3): the bearing
tuning's gradient against finite differences and two tuning steps in smoke mode, and its
headline rows (smoke: the tuning runs; full: the tuned bearing) on hand-made summaries."""

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("tune_bearing_damping")


@pytest.mark.slow  # about 75 s: reverse-mode gradient, finite differences, two tuning steps
def test_tune_bearing_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "tune_bearing_damping.png").stat().st_size > 30_000
    g = s["gradient"]
    np.testing.assert_allclose(g["grad"]["bearing_damping"], g["grad_fd"]["bearing_damping"],
                               rtol=1e-3)  # fmt: skip
    assert g["grad"]["bearing_damping"] < 0  # more damping, less pole-period vibration
    assert s["tuning"]["measure_end"] < s["tuning"]["measure_start"]
    assert s["verification"]["solver_ok"] and s["verification"]["resimulated_matches_tuning"]
    rows = mod.headline(s)
    assert [r.kind for r in rows] == [study.OWN_CHECK, study.REPORTED] and rows[0].agrees


def _summary(smoke):
    return {
        "smoke": smoke,
        "gradient": {"rel_diff": {"bearing_stiffness": 2e-5, "bearing_damping": 4e-4}},
        "tuned": {
            "bearing_stiffness_N_per_m": 2.2e9,
            "bearing_damping_N_s_per_m": 1.1e6,
            "static_compression_um": 50.2,
            "damping_ratio_heave": 0.15,
        },
        "tuned_within_limits": True,
        "tuning": {"measure_start": 0.031, "measure_end": 0.024},
        "verification": {"J_nominal": [0.02, 0.031, 0.04], "J_tuned": [0.015, 0.024, 0.03]},
    }


def test_tune_bearing_rows():
    """Smoke: a gradient check and the (unconverged) tuning reported; full: the re-simulated
    tuned bearing checked, all speeds lower and within limits."""
    mod = load()
    smoke = mod.headline(_summary(True))
    assert [r.kind for r in smoke] == [study.OWN_CHECK, study.REPORTED]
    assert smoke[0].agrees and "not a converged design" in smoke[1].quantity
    full = {r.quantity: r for r in mod.headline(_summary(False))}
    tuned = full["tuned bearing lowers the measure at 80/100/120 km/h (re-simulated)"]
    assert tuned.kind == study.OWN_CHECK and tuned.agrees
    assert full["tuned bearing"].ours.startswith("2.2e+09 N/m, 1.1e+06 N·s/m (50 µm")
    s = _summary(False)
    s["verification"]["J_tuned"][2] = 0.05  # worse at 120 km/h
    assert not mod.headline(s)[1].agrees
    s["gradient"]["rel_diff"]["bearing_damping"] = 2e-3
    assert not mod.headline(s)[0].agrees
