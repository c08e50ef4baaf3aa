"""studies/ga_takeoff_stability.py: its smoke run (GA §4: lift-off and its sensitivity, the drag
against speed of GA Fig. 5, motor damping, the surge-heave stability map) and its headline
rows."""

import pytest
from study_loader import load_study

from maglev_jax import study


@pytest.fixture(scope="module")
def mod():
    return load_study("ga_takeoff_stability")


def test_ga_takeoff_stability_smoke(mod, tmp_path):
    """docs/PAPERS.md §1c: lift-off near 2.9 s; oscillations persist without motor damping and decay
    with b = 20 000; the stability map's boundary agrees with simulations on both sides; GA Fig. 5:
    the drag builds up on the wheels and declines once levitated."""
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    for name in ("ga_takeoff.png", "ga_drag_speed.png", "ga_stability_map.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 1000
    assert 2.0 < s["liftoff_s"] < 3.5
    assert s["osc_amplitude_b0"] > 20 * s["osc_amplitude_b20000"] > 0
    assert 400.0 < s["critical_b_at_9mps"] < 20000.0
    assert s["checks_agree"] and s["solver_ok"]
    for e in s["energy_balance"].values():
        assert e["residual_rel"] < 1e-2
    # lift-off sensitivity: a larger wheel clearance lifts off later (the Halbach lift falls
    # with the gap faster than the LSM attraction grows); the constant law differs
    by_gap = s["liftoff_s_vs_wheel_gap"]
    assert list(by_gap) == ["2mm", "2.94mm", "4mm", "5mm"]
    assert by_gap["2.94mm"] == pytest.approx(s["liftoff_s"], abs=1e-9)
    assert study.monotonic(list(by_gap.values()))
    by_law = s["liftoff_s_vs_lsm_law"]
    assert set(by_law) >= {"gap", "constant"} and abs(by_law["gap"] - by_law["constant"]) > 0.1
    # GA Fig. 5: the peak is at the quasi-static lift-off, below v_t, and the drag falls after
    assert s["v_t_m_s"] == pytest.approx(5.093, abs=1e-3)
    v_lo = s["liftoff_speed_quasi_static_m_s"]
    assert s["drag_peak_speed_m_s"] == pytest.approx(v_lo, rel=0.02)
    assert s["drag_peak_speed_m_s"] < s["v_t_m_s"]
    assert s["drag_rises_on_wheels"] and s["drag_declines_levitated"]
    ld = s["lift_to_drag"]
    assert 0 < ld["20"] < ld["45"]
    assert s["drag_peak_speed_simulated_b20000_m_s"] == pytest.approx(v_lo, rel=0.1)
    rows = mod.headline(s)
    assert all(r.kind in study.KINDS for r in rows)
    names = [r.quantity for r in rows]
    for q in ("lift-off time", "lift-off at the quasi-static lift-off speed",
              "drag builds up on the wheels and peaks at lift-off",
              "drag declines with speed once levitated", "Halbach lift/drag at 20 m/s",
              "Halbach lift/drag at 45 m/s", "lift/drag is the Inductrack v/v_t × geometric factor",
              "motor damping suppresses the longitudinal oscillation",
              "Hurwitz stability map confirmed by simulation"):  # fmt: skip
        assert q in names
    kinds = [r.kind for r in rows]
    assert kinds.count(study.REPRODUCED) == 5 and kinds.count(study.OWN_CHECK) == 4
    assert s["drag_peak_speed_fixed_gap_m_s"] == pytest.approx(s["v_t_m_s"], rel=0.01)
    by_name = {r.quantity: r for r in rows}
    for q in ("Hurwitz stability map confirmed by simulation",
              "drag builds up on the wheels and peaks at lift-off",
              "drag declines with speed once levitated",
              "lift-off at the quasi-static lift-off speed"):  # fmt: skip
        assert by_name[q].agrees, q
    assert "2.94mm" in by_name["lift-off time"].note and "constant" in by_name["lift-off time"].note
