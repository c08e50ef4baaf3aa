"""The EMS switch studies in smoke mode: case 1 levitation through the long span's resonances,
case 2 contact speed, its gradient against finite differences, and the tuning."""

from pathlib import Path

import numpy as np
import pytest
from study_loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load(name):
    return load_study(name)


def test_resonance_smoke(tmp_path):
    s = load("ems_switch_resonance").main(["--smoke", "--out", str(tmp_path)])
    assert (tmp_path / "ems_resonance.png").stat().st_size > 30_000
    assert s["levitation_holds"]
    assert -2.5 < s["static_long_span_mid_mm"] < -1.2  # paper: -1.7 mm
    assert s["modes"]["seg2_vertical_1"]["dynamic_amplitude_mm"] > 0.05
    assert s["modes"]["seg2_lateral_1"]["dynamic_amplitude_mm"] > 0.1
    assert 7.0 < s["vertical_gap_mm"]["min"] < 8.0 < s["vertical_gap_mm"]["max"] < 9.0


@pytest.mark.slow  # about 85 s (three compiled 128-state crossings: batch, gradient, tuning)
def test_contact_speed_smoke(tmp_path):
    s = load("ems_switch_contact_speed").main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "ems_contact_speed.png").stat().st_size > 20_000
    m = np.asarray(s["max_lateral_gap_mm"])
    assert s["solver_ok"] and m[1] > m[0] > 3.0  # grows with speed
    assert 14.0 <= s["contact_speed_kmh"] <= 22.0
    g = s["gradient_at_20kmh"]
    np.testing.assert_allclose(g["grad"]["c_air_y"], g["grad_fd"]["c_air_y"], rtol=0.05)
    assert s["tuning"]["loss_end_mm"] < s["tuning"]["loss_start_mm"]


def test_resonance_dwell_matches_coupled_linearisation():
    """Time domain against the eigen-analysis: the standing vehicle's levitation loops load the
    long span's first vertical mode (lower frequency, more damping than Table 6's 2 %); a 1e4 N
    dwell at the coupled frequency builds the modal amplitude F/(2ζk) that the coupled damping
    ratio predicts, not the bare girder's."""
    import jax

    from maglev_jax import drives
    from maglev_jax.guideway import girders
    from maglev_jax.models import ems_switch as es
    from maglev_jax.simulate import simulate

    mod = load("ems_switch_resonance")
    p = es.Params.korea_urban()
    still = drives.Standing(mod.FRONT)
    settle = simulate(es.vector_field, es.initial_state(p, still), 3.0, args=(p, still, None),
                      n_save=2, rtol=1e-6, atol=1e-9, throw=False)  # fmt: skip
    y0 = jax.tree.map(lambda a: a[-1], settle.ys)
    j = p.girders.names.index("seg2_vertical_1")
    m = mod.coupled_modes(p, still, y0)[j]
    zeta_bare = float(girders.damping_ratios(p.girders)[j])
    assert 11.0 < m["coupled_hz"] < 12.8 and m["coupled_damping_ratio"] > 2 * zeta_bare
    dwell = es.Shaker(amplitude=mod.AMPLITUDE, f0_hz=m["coupled_hz"], rate_hz_s=0.0)
    tr = simulate(es.vector_field, y0, 4.0, args=(p, still, dwell), n_save=4001, rtol=1e-6,
                  atol=1e-9, throw=False)  # fmt: skip
    q = np.asarray(tr.ys["q"][:, j])
    tail = q[-1000:]  # the last second, after five time constants 1/(ζω)
    amp = 0.5 * (tail.max() - tail.min())
    k = float(p.girders.modal_stiffness[j])
    predicted = mod.AMPLITUDE / (2 * m["coupled_damping_ratio"] * k)
    assert tr.ok
    np.testing.assert_allclose(amp, predicted, rtol=0.15)
    assert amp < 0.5 * mod.AMPLITUDE / (2 * zeta_bare * k)  # well below the bare resonance
