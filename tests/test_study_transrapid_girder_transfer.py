"""studies/transrapid_girder_transfer.py (Hägele & Dignath 2008, docs/PAPERS.md §3): the spectral
peaks, damping trends and figures in smoke mode, and its headline rows on a hand-made summary
(calibrated eigenfrequencies, the softer bearing's row)."""

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("transrapid_girder_transfer")


@pytest.mark.slow  # about 25 s alone (85 s on two shared cores): two batched compiles
def test_transfer_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    for name in ("factors", "foundation_loads", "spectra", "bearing_study"):
        assert (tmp_path / f"transrapid_{name}.png").stat().st_size > 30_000
    assert s["solver_ok"] and s["peaks_within_2pct"]
    for v in ("80", "100", "120"):
        for period in ("magnet", "pole", "slot"):
            assert abs(s["peak_rel_error"][v][period]) < 0.02
    np.testing.assert_allclose(list(s["eigenfrequencies_hz"].values()), [63.0, 100.0], rtol=0.01)
    assert 1.5 < s["foundation_force_max_over_F0"] < 1.7
    t = s["damping_trend_falls"]
    assert t["force_pole_N"] and t["torque_pole_Nm"] and t["pitch_pole_rad"]
    assert t["pitch_magnet_rad"]
    assert all(r.kind in study.KINDS for r in mod.headline(s))


def test_transrapid_eigenfrequencies_are_calibrated_and_the_softer_bearing_row():
    mod = load()
    nominal = {"force_pole_N": 785.0, "torque_pole_Nm": 900.0}
    s = {
        "eigenfrequencies_hz": {"heave": 63.2, "pitch": 100.0},
        "peak_rel_error": {"100": {"magnet": 0.001, "pole": 0.002, "slot": 0.003}},
        "damping_change_first_to_last": {"force_pole_N": -0.5},
        "bearing_stiffness_study": [
            {
                "stiffness_factor": 0.5,
                "force_pole_N": 112.0,
                "torque_pole_Nm": 150.0,
                "nominal": nominal,
            },
        ],
        "foundation_force_max_over_F0": 1.6,
    }
    rows = {r.quantity: r for r in mod.headline(s)}
    for k in ("heave", "pitch"):
        r = rows[f"rigid girder {k} eigenfrequency"]
        assert r.kind == study.CALIBRATED and r.agrees and not r.counted
    soft = rows["softer bearing (k×0.5): pole-period amplitudes"]
    assert soft.kind == study.REPRODUCED and soft.agrees is False and "785 → 112 N" in soft.ours
    s["bearing_stiffness_study"][0].update(force_pole_N=850.0, torque_pole_Nm=950.0)
    assert next(r for r in mod.headline(s) if r.quantity.startswith("softer")).agrees
