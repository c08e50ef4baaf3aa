"""studies/bench_transrapid.py: one Transrapid pass against solve_ivp in smoke mode (summary
keys, pass time, the numpy baseline integrating the same model) and its headline rows."""

import json

from study_loader import load_study

from maglev_jax import study


def load():
    return load_study("bench_transrapid")


def test_bench_transrapid_smoke(tmp_path):
    mod = load()
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("pass_s", "compile_s", "speedup_vs_solve_ivp"):
        assert saved[key] == s[key] and s[key] > 0
    assert s["solver_ok"] and s["pass_s"] < 5.0
    assert s["numpy_rhs_max_rel_diff"] < 1e-12  # the baseline integrates the same model
    assert s["accuracy_baseline"] <= s["accuracy_ours"] < 1e-5
    # per-step costs: RK45's step count from nfev is whole, and the ratio is the two costs'
    assert s["baseline_steps_sub"] == int(s["baseline_steps_sub"]) > 0
    assert s["per_step_us"] > 0 and s["per_step_us_solve_ivp"] > 0
    ratio = s["per_step_us_solve_ivp"] / s["per_step_us"]
    assert abs(s["per_step_speedup_vs_solve_ivp"] / ratio - 1) < 1e-12
    rows = mod.headline(saved)
    assert [r.kind for r in rows] == [study.OWN_CHECK, study.REPORTED] and rows[0].agrees


def test_bench_transrapid_rows():
    mod = load()
    fast, slow = mod.headline({"pass_s": 0.8, "compile_s": 12.0, "speedup_vs_solve_ivp": 250.0})
    assert fast.agrees and fast.ours == "0.80 s (compile 12.0 s)" and slow.ours == "250 ×"
    too_slow = mod.headline({"pass_s": 6.0, "compile_s": 1.0, "speedup_vs_solve_ivp": 1.0})
    assert not too_slow[0].agrees
