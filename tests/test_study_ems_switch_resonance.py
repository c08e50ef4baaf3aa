"""studies/ems_switch_resonance.py (EMS switch paper case 1, docs/PAPERS.md §5): the smoke run
(Table 5, the stored controller against its calibration targets, levitation through the
sweep), the steady resonance of the linearisation against a nonlinear time-domain dwell, and the
headline rows' verdicts on a changed summary."""

import copy

import jax
import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import drives, study
from maglev_jax.models import ems_switch as es
from maglev_jax.simulate import simulate


def load():
    return load_study("ems_switch_resonance")


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("ems_resonance")
    return load().main(["--smoke", "--out", str(out)]), out


def test_resonance_smoke(smoke):
    s, out = smoke
    for name in ("ems_resonance.png", "ems_resonance_frf.png", "ems_switch_modes.png"):
        assert (out / name).stat().st_size > 30_000
    for key in ("mode_participation", "shaker_2nd_mode_mm", "gap_swing_mm", "girder_swing_mm"):
        assert key in s
    assert s["levitation_holds"]
    assert s["nominal_current_a"] == pytest.approx(24.05, abs=0.01)  # Table 4's 24 A
    assert -2.5 < s["static_long_span_mid_mm"] < -1.2  # paper: -1.7 mm
    # the stored controller meets its calibration targets (±2.2 mm girder, ±1.2 mm gap)
    girder, gap = s["controller"]["metrics_stored_mm"]
    assert girder == pytest.approx(2.2, abs=0.02) and gap == pytest.approx(1.2, abs=0.02)
    # the asymmetric beam modes: the mid-span shaker reaches the long span's 2nd modes
    assert s["shaker_2nd_mode_mm"]["vertical"] > 0.01 and s["shaker_2nd_mode_mm"]["lateral"] > 0.05
    assert s["max_real_eig"] < 0
    rows = load().headline(s)
    assert all(r.kind in study.KINDS for r in rows)
    kinds = {r.quantity: r.kind for r in rows}
    assert kinds["long span 1st vertical resonance swing (steady)"] == study.CALIBRATED
    assert kinds["long-span static deflection"] == study.REPRODUCED


def test_steady_resonance_matches_a_nonlinear_dwell():
    """Frequency domain against time domain: a dwell at the long span's coupled 1st vertical
    resonance builds, in the nonlinear model, the amplitude the linearisation's steady response
    gives. At a fifth of the shaker's force (2e3 N: a 0.24 mm gap swing, where the magnet force
    is close to linear; at the full 1e4 N a dwell grows past the steady value and the vehicle
    touches down, see the study's dwell row)."""
    mod = load()
    p = es.Params.korea_urban()
    still = drives.Standing(mod.FRONT)
    band = {"seg2_vertical_1": mod.mode_bands(p)["seg2_vertical_1"]}
    r = mod.steady_response(p, band)["modes"]["seg2_vertical_1"]
    f_peak, scale = float(r["hz"]), 0.2
    y0 = es.equilibrium(p, still)
    dwell = es.Shaker(amplitude=scale * mod.AMPLITUDE, f0_hz=f_peak, rate_hz_s=0.0)
    tr = simulate(es.vector_field, y0, 10.0, args=(p, still, dwell), n_save=10001, rtol=1e-6,
                  atol=1e-9, outputs=es.outputs, max_steps=400_000, throw=False)  # fmt: skip
    assert tr.ok
    w = np.asarray(tr.outputs["deflection_vertical"][-1000:, 2])  # the last second
    np.testing.assert_allclose(0.5 * np.ptp(w), scale * float(r["girder"]), rtol=0.01)
    gap = np.asarray(tr.outputs["vertical_gap"][-1000:, :6])
    np.testing.assert_allclose(0.5 * np.ptp(gap, axis=0).max(),
                               scale * float(r["vertical_gap"][:6].max()), rtol=0.02)  # fmt: skip


def test_headline_verdicts_follow_the_numbers(smoke):
    mod = load()
    s = copy.deepcopy(smoke[0])
    rows = {r.quantity: r for r in mod.headline(s)}
    assert rows["long span 1st vertical resonance swing (steady)"].agrees
    s["controller"]["metrics_stored_mm"] = [1.0, 1.2]
    s["static_mid_mm"]["long"] = -1.7
    rows = {r.quantity: r for r in mod.headline(s)}
    assert rows["long span 1st vertical resonance swing (steady)"].agrees is False
    assert rows["long-span static deflection"].agrees
    jax.clear_caches()
