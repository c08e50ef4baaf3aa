"""studies/ems_switch_resonance.py (EMS switch paper case 1, docs/PAPERS.md §5): levitation through
the long span's resonances in smoke mode, the coupled linearisation against a time-domain dwell,
and its headline rows on a hand-made summary."""

import numpy as np
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("ems_switch_resonance")


def test_resonance_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    assert (tmp_path / "ems_resonance.png").stat().st_size > 30_000
    assert s["levitation_holds"]
    assert -2.5 < s["static_long_span_mid_mm"] < -1.2  # paper: -1.7 mm
    assert s["modes"]["seg2_vertical_1"]["dynamic_amplitude_mm"] > 0.05
    assert s["modes"]["seg2_lateral_1"]["dynamic_amplitude_mm"] > 0.1
    assert 7.0 < s["vertical_gap_mm"]["min"] < 8.0 < s["vertical_gap_mm"]["max"] < 9.0
    rows = mod.headline(s)
    assert len(rows) == 8 and all(r.kind in study.KINDS for r in rows)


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

    mod = load()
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


def test_ems_resonance_gap_swing_band_follows_the_paper():
    mod = load()
    s = {
        "modes": {
            "seg2_vertical_1": {
                "dynamic_amplitude_mm": 0.64,
                "coupled_damping_ratio": 0.06,
                "bare_damping_ratio": 0.02,
                "steady_resonance_coupled_mm": 0.62,
            },
            "seg2_lateral_1": {"dynamic_amplitude_mm": 1.7},
        },
        "static_long_span_mid_mm": -1.91,
        "vertical_gap_mm": {"min": 7.6, "max": 8.4},
        "vertical_gap_swing_mm_per_bogie": [0.1, 0.39],
        "lateral_gap_swing_mm_per_bogie": [2.28],
        "levitation_holds": True,
    }
    rows = {r.quantity: r for r in mod.headline(s)}
    swing = rows["vertical gap swing about 8 mm (largest bogie)"]
    assert swing.agrees is False and "1.1–1.3 mm" in swing.how  # ±0.39 mm is not ±1.2 mm
    s["vertical_gap_swing_mm_per_bogie"] = [1.22]
    rows = {r.quantity: r for r in mod.headline(s)}
    assert rows["vertical gap swing about 8 mm (largest bogie)"].agrees
