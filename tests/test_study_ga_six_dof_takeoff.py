"""studies/ga_six_dof_takeoff.py: its smoke run (GA Fig. 6 on the six-dof vehicle: lift-off,
the b = 0 oscillation that does not grow, the damped take-off), its measuring pieces on
synthetic signals, and its headline rows."""

import json
import math

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


@pytest.fixture(scope="module")
def mod():
    return load_study("ga_six_dof_takeoff")


@pytest.fixture(scope="module")
def smoke(mod, tmp_path_factory):
    out = tmp_path_factory.mktemp("six_dof_takeoff")
    s = mod.main(["--smoke", "--out", str(out)])
    return out, s


def test_envelope_growth_of_a_known_oscillation(mod):
    t = np.linspace(0.0, 30.0, 6001)
    for rate in (-0.05, 0.0, 0.03):
        s = 0.2 + 0.1 * np.exp(rate * t) * np.sin(2 * np.pi * 0.85 * t + 0.3)
        assert abs(mod.envelope_growth(t, s, 10.0) - rate) < 2e-3
    assert math.isnan(mod.envelope_growth(t, np.sin(0.1 * t), 10.0))  # too few half cycles


def test_liftoff_is_the_first_time_every_clearance_is_clear(mod):
    t = np.linspace(0.0, 5.0, 501)
    clear = np.stack([t - 3.0, t - 3.2], axis=1) * 1e-3  # the second column clears last
    np.testing.assert_allclose(mod.liftoff(t, clear, 1e-4), 3.3, atol=1e-9)
    assert math.isnan(mod.liftoff(t, -np.ones((501, 2)), 1e-4))


def test_smoke_run_writes_its_outputs_and_reproduces_fig6(smoke, mod):
    out, s = smoke
    assert (out / "ga_six_dof_takeoff.png").stat().st_size > 30_000
    saved = json.loads((out / "summary.json").read_text())
    for key in ("liftoff_s_six_dof", "takeoff_b0_growth", "x_amplitude_b0_m",
                "z_amplitude_b0_mm", "hurwitz_max_re_9mps_b0"):  # fmt: skip
        assert math.isfinite(saved[key]), key
    assert s["solver_ok"]
    # on the wheels the LSM attraction carries about GA §2's 20 % of the weight
    assert abs(s["lsm_share_at_rest"] - 0.2) < 0.02
    assert 2.5 < s["liftoff_s_six_dof"] < 3.8
    # b = 0: a surge oscillation that spreads to z and does not grow; b = 20 000 damps it
    assert s["x_amplitude_b0_m"] > 5 * s["x_amplitude_b20000_m"] > 0
    assert s["z_amplitude_b0_mm"] > 3 * s["z_amplitude_b20000_mm"] > 0
    assert s["takeoff_b0_growth"] < 0.02 and s["takeoff_b20000_growth"] < -0.1
    # the six-dof's surge mode at 9 m/s: damped by the car-body pitch, growing without it
    sm = s["six_dof_surge_mode_9mps"]
    assert sm["b0"]["real"] < 0 < sm["b0_carbody_height_0.01m"]["real"]
    assert s["hurwitz_max_re_9mps_b0"] > 0  # the surge-heave model: unstable without damping
    rows = mod.headline(saved)
    assert len(rows) == 7 and all(r.kind in study.KINDS for r in rows)
    kinds = [r.kind for r in rows]
    assert kinds.count(study.REPRODUCED) == 4 and kinds.count(study.OWN_CHECK) == 2
    assert all(r.agrees for r in rows[1:4])  # the paper's three statements on Fig. 6


def test_headline_rows_follow_the_numbers(mod):
    amp = {"x_amplitude_m": 0.1, "z_amplitude_mm": 0.6, "kick_ax_m_s2": 1.0,
           "ax_amplitude_m_s2": 3.0}  # fmt: skip
    damped = {"x_amplitude_m": 0.005, "z_amplitude_mm": 0.03, "kick_ax_m_s2": 1.0,
              "ax_amplitude_m_s2": 0.1}  # fmt: skip
    s = {
        "paper_liftoff_s": 2.9,
        "liftoff_s_six_dof": 2.95,
        "liftoff_s_surge_heave": 2.8,
        "amplitudes_six_dof": {"b0": amp, "b20000": damped},
        "amplitudes_surge_heave": {"b0": amp, "b20000": damped},
        "takeoff_b0_growth": 0.05,  # growing: the "no growth" row must say no
        "surge_heave_b0_growth": 0.04,
        "bounded_growth_limit_1_s": 0.01,
        "hurwitz_max_re_9mps_b0": 0.07,
        "six_dof_surge_mode_9mps": {
            "b0": {"real": 0.05},
            "b0_carbody_height_0.01m": {"real": 0.06},
        },
    }
    rows = mod.headline(s)
    by = {r.quantity: r for r in rows}
    assert by["six-dof lift-off time"].agrees
    assert not by["no growth instabilities at b = 0"].agrees
    assert by["b = 0 envelope growth is the six-dof's linearised surge mode"].agrees
    s["liftoff_s_six_dof"] = 3.3
    assert not mod.headline(s)[0].agrees
