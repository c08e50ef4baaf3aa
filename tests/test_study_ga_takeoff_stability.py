"""studies/ga_takeoff_stability.py: its smoke run (GA §4: lift-off, motor damping, the surge-heave
stability map) and its headline rows."""

import pytest
from study_loader import load_study

from maglev_jax import study


@pytest.fixture(scope="module")
def mod():
    return load_study("ga_takeoff_stability")


def test_ga_takeoff_stability_smoke(mod, tmp_path):
    """docs/PAPERS.md §1c: lift-off near 2.9 s; oscillations persist without motor damping and decay
    with b = 20 000; the stability map's boundary agrees with simulations on both sides."""
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    for name in ("ga_takeoff.png", "ga_stability_map.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 1000
    assert 2.0 < s["liftoff_s"] < 3.5
    assert s["osc_amplitude_b0"] > 20 * s["osc_amplitude_b20000"] > 0
    assert 400.0 < s["critical_b_at_9mps"] < 20000.0
    assert s["checks_agree"] and s["solver_ok"]
    for e in s["energy_balance"].values():
        assert e["residual_rel"] < 1e-2
    rows = mod.headline(s)
    assert len(rows) == 6 and all(r.kind in study.KINDS for r in rows)
    kinds = [r.kind for r in rows]
    assert kinds.count(study.REPRODUCED) == 3 and kinds.count(study.OWN_CHECK) == 1
    assert next(r for r in rows if r.quantity.startswith("Hurwitz")).agrees
