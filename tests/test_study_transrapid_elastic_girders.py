"""studies/transrapid_elastic_girders.py (Hägele & Dignath 2008 §5.1, §5.3, §5.4; docs/PAPERS.md
§3): the smoke run (figures, the summary keys of issue 20 item 3, the validation and parameter
rows) and its headline rows on a hand-made summary (the calibrated bending frequency, the
stiffness-trend rows for both girder models, the §5.1 and §5.4 rows)."""

import copy

import numpy as np
import pytest
from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("transrapid_elastic_girders")


@pytest.mark.slow  # about 100 s on two shared cores: two batched compiles of five passes
def test_elastic_girders_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    for name in ("modes", "validation", "spectra", "parameters"):
        assert (tmp_path / f"transrapid_elastic_{name}.png").stat().st_size > 30_000
    assert s["solver_ok"]
    for key in ("bending_hz", "stiffness_trend", "magnet_amplitudes_rigid",
                "magnet_amplitudes_elastic"):  # fmt: skip
        assert key in s
    assert 20.0 < s["bending_hz"] < 30.0
    np.testing.assert_allclose(s["modes"]["stiff_limit_hz"], s["modes"]["rigid_hz"], rtol=2e-3)
    ra, ea = s["magnet_amplitudes_rigid"], s["magnet_amplitudes_elastic"]
    assert ra["force_pole_N"] > 0 and ea["force_pole_N"] > 0 and ra != ea
    # the rigid pole-band force is the existing study's (785 N at 100 km/h)
    assert 700 < ra["force_pole_N"] < 870
    # §5.4 stiffness trend: the softer bearing lowers the rigid model's pole-band force a lot
    soft = s["stiffness_trend"]["rigid"]["k×0.5"]
    assert soft["change"]["force_pole_N"] < -0.5
    assert soft["modes_hz"][1] < soft["modes_nominal_hz"][1]
    for model in ("rigid", "elastic"):
        v = s["validation"][model]
        assert 37.5 < max(v["compression_peak_um"]) < 62.5
        assert v["pretension_band_change"] < 1e-9
        assert max(abs(x) for x in v["frozen_vehicle_change"].values()) < 0.1
        assert v["incoming_max_N"] > v["incoming_min_N"] > 0
    rows = mod.headline(s)
    assert all(r.kind in study.KINDS for r in rows)
    assert sum(r.kind == study.CALIBRATED for r in rows) == 1


def fake_summary():
    """A summary with the structure ``run`` writes (the smoke run's numbers, rounded)."""
    amps = {"force_magnet_N": 47.0, "torque_magnet_Nm": 955.0, "force_pole_N": 785.0,
            "torque_pole_Nm": 1850.0, "force_magnet_harmonic_N": 91.0,
            "torque_magnet_harmonic_Nm": 54.0}  # fmt: skip
    amps_e = {"force_magnet_N": 561.0, "torque_magnet_Nm": 987.0, "force_pole_N": 508.0,
              "torque_pole_Nm": 248.0, "force_magnet_harmonic_N": 397.0,
              "torque_magnet_harmonic_Nm": 209.0}  # fmt: skip

    def trend(nom, new, heave, around0, around1):
        keys = ("force_pole_N", "torque_pole_Nm", "heave_pole_m", "pitch_pole_rad",
                "force_magnet_N", "torque_magnet_Nm")  # fmt: skip
        nominal = {k: 1.0 for k in keys} | {"force_pole_N": nom}
        changed = {k: 1.0 for k in keys} | {"force_pole_N": new, "heave_pole_m": heave}
        return {"speed_kmh": 100.0, "stiffness_factor": 0.5, "pole_hz": 107.7,
                "around_pole_nominal_hz": around0, "around_pole_hz": around1,
                "nominal": nominal, "changed": changed,
                "change": {k: changed[k] / nominal[k] - 1.0 for k in keys}}  # fmt: skip

    def val():
        return {"compression_peak_um": [42.7, 42.3], "pretension_band_change": 1e-15,
                "frozen_vehicle_change": {"incoming_magnet": 0.001, "outgoing_pole": -0.003},
                "incoming_magnet_rms_N": 1190.0, "incoming_pole_rms_N": 2350.0,
                "outgoing_magnet_rms_N": 1190.0, "outgoing_pole_rms_N": 2350.0}  # fmt: skip

    def param(what, factor, change):
        el = {k: float(np.log1p(v) / np.log(factor)) for k, v in change.items()}
        return {"parameter": what, "factor": factor, "change": change, "elasticity": el}

    return {
        "bending_hz": 25.6,
        "modes": {"stiff_limit_hz": [63.13, 100.0], "rigid_hz": [63.18, 100.02]},
        "magnet_amplitudes_rigid": amps,
        "magnet_amplitudes_elastic": amps_e,
        "stiffness_trend": {
            "rigid": {"k×0.5": trend(785.0, 112.0, 0.8, (100.0, None), (70.7, None))},
            "elastic": {"k×0.5": trend(508.0, 380.0, 1.56, (81.1, 123.5), (94.8, 157.2))},
        },
        "validation": {"rigid": val(), "elastic": val()},
        "parameter_study": {
            "rigid": {
                "girder mass ×1.2": param(
                    "girder_mass", 1.2, {"force_pole_N": -0.49, "torque_pole_Nm": -0.45}
                )
            },
            "elastic": {
                "section 66 t": param(
                    "section_load", 1.1, {"force_pole_N": 0.018, "torque_pole_Nm": 0.022}
                )
            },
        },
    }


@pytest.mark.slow  # about 90 s: the nominal elastic pass at ELASTIC_TOL and at rtol 1e-8
def test_elastic_tolerance_against_a_tight_reference():
    """The elastic passes' tolerance: the nominal 100 km/h pass's band amplitudes and bearing
    compressions equal those of a rtol 1e-8 pass to 1e-5 relative (measured 2.3e-7)."""
    from maglev_jax.models import transrapid_vertical as tv

    mod = load()
    q = mod.models(tv.Params.transrapid())["elastic"]
    nominal = [c for c in mod.CASES if c[0] == "nominal"]
    ours = mod.batch(q, nominal, mod.ELASTIC_TOL)
    ref = mod.batch(q, nominal, (1e-8, 1e-13))
    assert ours[3].all() and ref[3].all() and ours[4][0] < 0.7 * ref[4][0]  # ok, fewer steps
    for k in ref[1]:
        assert abs(ours[1][k][0] / ref[1][k][0] - 1) < 1e-5, k
    comp, comp_ref = ours[2]["compression"][0], ref[2]["compression"][0]
    np.testing.assert_allclose(comp, comp_ref, rtol=1e-5)


def test_headline_rows_on_a_hand_made_summary():
    mod = load()
    s = fake_summary()
    rows = {r.quantity: r for r in mod.headline(s)}
    bend = rows["elastic girder: first bending mode on its bearings"]
    assert bend.kind == study.CALIBRATED and bend.agrees and not bend.counted
    assert rows["elastic girder, EI → 1e13 N·m²: rigid heave and pitch"].agrees
    amp = rows["foundation force, pole period, 100 km/h (band RMS): rigid / elastic"]
    assert amp.kind == study.REPORTED and "785 / 508 N" in amp.ours
    soft = {m: rows[f"{m} girders, softer bearing (k×0.5, same deflection): pole-period "
                    "amplitudes"] for m in ("rigid", "elastic")}  # fmt: skip
    assert soft["rigid"].kind == study.REPRODUCED and soft["rigid"].agrees is False
    assert "785 → 112 N" in soft["rigid"].ours and "pretension" in soft["rigid"].ours
    assert "1.08× the mode at 100 Hz" in soft["rigid"].note
    assert soft["elastic"].agrees is False and "heave +56%" in soft["elastic"].ours
    # slightly larger force and torque: the row agrees
    s2 = copy.deepcopy(s)
    t = s2["stiffness_trend"]["elastic"]["k×0.5"]
    t["change"].update(force_pole_N=0.08, torque_pole_Nm=0.05)
    row = next(r for r in mod.headline(s2) if r.quantity.startswith("elastic girders, softer"))
    assert row.agrees
    comp = rows["rigid girders: peak bearing compression in a pass, 100 km/h"]
    assert comp.agrees and "42.7 µm" in comp.ours
    assert rows["elastic girders: joint forces with the vehicle's motion frozen"].agrees
    mass = rows["rigid girders, girder mass and inertia ×1.2: foundation-load amplitudes"]
    assert mass.agrees and mass.kind == study.REPRODUCED
    load_row = rows["elastic girders, middle-section load ×1.1: foundation-load amplitudes"]
    assert load_row.agrees is False  # +2 % for +10 % load: elasticity 0.2 < 0.5
    tally = study.tally(list(rows.values()))
    assert tally["reproduced"] == 8 and tally["agree"] == 5
