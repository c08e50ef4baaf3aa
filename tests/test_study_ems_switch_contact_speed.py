"""studies/ems_switch_contact_speed.py (EMS switch paper case 2, docs/PAPERS.md §5): the contact
speed, its gradient against finite differences and the tuning in smoke mode, and its headline
rows on hand-made summaries (calibrated rows, a tuned design without contact in the range)."""

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("ems_switch_contact_speed")


@pytest.mark.slow  # about 85 s (three compiled 128-state crossings: batch, gradient, tuning)
def test_contact_speed_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "ems_contact_speed.png").stat().st_size > 20_000
    m = np.asarray(s["max_lateral_gap_mm"])
    assert s["solver_ok"] and m[1] > m[0] > 3.0  # grows with speed
    assert 14.0 <= s["contact_speed_kmh"] <= 22.0
    g = s["gradient_at_20kmh"]
    np.testing.assert_allclose(g["grad"]["c_air_y"], g["grad_fd"]["c_air_y"], rtol=0.05)
    assert s["tuning"]["loss_end_mm"] < s["tuning"]["loss_start_mm"]
    assert all(r.kind in study.KINDS for r in mod.headline(s))


def _contact_summary(nominal, tuned):
    return {
        "speeds_kmh": [5.0, 15.0, 25.0],
        "max_lateral_gap_mm": [6.5, 10.9, 21.1],
        "contact_speed_kmh": nominal,
        "contact_speed_tuned_kmh": tuned,
        "paper_measured_mm": {"5.0": 6.4, "15.0": 9.8, "25.0": 18.6},
        "gradient_at_20kmh": {
            "grad": {"k_air_y": 1.0, "c_air_y": 2.0},
            "grad_fd": {"c_air_y": 2.01},
        },
    }


def test_contact_speed_without_contact_in_the_range():
    """A tuned design with no contact up to the top speed raises the contact speed (the old
    report compared NaN > x, False); NaN (older summaries) and null both mean "none"."""
    mod = load()
    for none in (None, float("nan")):
        rows = {r.quantity: r for r in mod.headline(_contact_summary(18.3, none))}
        raised = rows["tuned air springs raise the contact-free speed"]
        assert raised.agrees and raised.kind == study.OWN_CHECK
        assert raised.ours == "18.3 km/h → > 25 km/h (no contact in the range)"
    lower = mod.headline(_contact_summary(18.3, 16.0))
    assert not next(r for r in lower if r.quantity.startswith("tuned air springs")).agrees
    higher = mod.headline(_contact_summary(18.3, 21.0))
    assert next(r for r in higher if r.quantity.startswith("tuned air springs")).agrees
    # no nominal contact either: nothing raised is shown
    assert not mod.contact_speed_raised(None, None)
    assert mod.contact_speed_raised(18.0, None) and not mod.contact_speed_raised(18.0, 17.0)
    assert mod.speed_text(None, 25.0).startswith("> 25 km/h")


def test_ems_contact_rows_are_calibrated():
    mod = load()
    rows = mod.headline(_contact_summary(18.3, None))
    kinds = {r.quantity: r.kind for r in rows}
    assert kinds["contact speed (13.5 mm lateral gap)"] == study.CALIBRATED
    for v in ("5.0", "15.0", "25.0"):
        assert kinds[f"max lateral gap at {v} km/h (measured)"] == study.CALIBRATED
    # only the finite-difference gradients computed are checked (smoke: c_air_y only)
    grads = [r for r in rows if r.quantity.startswith("gradient")]
    assert len(grads) == 1 and grads[0].agrees and grads[0].kind == study.OWN_CHECK
    assert study.tally(rows)["reproduced"] == 0
    assert all(r.kind in study.KINDS for r in rows)
    assert all(r.note for r in rows if r.kind == study.CALIBRATED)  # the calibrated say why


def test_fig18_and_fig17_rows():
    mod = load()
    s = _contact_summary(18.3, None)
    s["speeds_kmh"] = [5.0, 15.0, 20.0, 25.0]
    s["max_lateral_gap_mm"] = [6.5, 10.9, 14.4, 21.1]
    s["paper_simulated_mm"] = {"20.0": 14.0, "25.0": 19.0}
    s["switch_deflection_mm"] = {
        "vertical": [[0.1, 0.1, 2.3], [0.1, 0.1, 2.4], [0.1, 0.1, 2.4], [0.1, 0.1, 2.5]],
        "lateral": [[0.0, 0.0, 0.03], [0.0, 0.0, 0.05], [0.0, 0.0, 0.12], [0.0, 0.0, 0.19]],
    }
    rows = {r.quantity: r for r in mod.headline(s)}
    assert rows["max lateral gap at 20 km/h (the paper's simulation, Fig. 17)"].agrees
    assert rows["switch vertical vibration against speed (Fig. 18)"].agrees
    assert rows["switch lateral vibration grows with speed (Fig. 18)"].agrees
    six = rows["switch lateral deflection at 25 km/h (Fig. 18)"]
    assert six.kind == study.REPRODUCED and not six.agrees  # 0.19 mm against about 6 mm
    s["switch_deflection_mm"]["vertical"][3][2] = 4.0
    rows = {r.quantity: r for r in mod.headline(s)}
    assert not rows["switch vertical vibration against speed (Fig. 18)"].agrees
