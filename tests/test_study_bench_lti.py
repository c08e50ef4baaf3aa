"""studies/bench_lti.py: the smoke benchmark writes its numbers, agrees with numpy, scipy and
python-control to rounding, and counts FLOPs consistently; its headline rows are reported."""

import json

from study_loader import load_study

from maglev_jax import study


def test_bench_lti_smoke(tmp_path):
    mod = load_study("bench_lti")
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("speedup_vs_numpy_batched", "speedup_vs_scipy_lsim", "speedup_vs_control",
                "gflops", "machine_gflops", "fraction_of_roofline", "compile_s"):  # fmt: skip
        assert saved[key] == s[key] and saved[key] > 0
    for key in ("numpy_batched", "sample_by_sample", "scipy_lsim", "control"):
        assert s[f"max_rel_diff_vs_{key}"] < 1e-12
    # XLA's count covers at least the recurrence's FLOPs; the fraction is gflops / machine
    assert s["executed_gflop"] * 1e9 >= 60 * s["cases"] * s["steps"]
    assert abs(s["fraction_of_roofline"] - s["gflops"] / s["machine_gflops"]) < 1e-12
    assert s["block"] > 1
    rows = mod.headline(saved)
    assert len(rows) == 4 and all(r.kind == study.REPORTED for r in rows)


def test_best_time_is_the_shortest_run_and_refuses_bad_repeats():
    import time

    import pytest

    calls = []

    def slow_then_fast():
        time.sleep(0.05 if not calls else 0.0)
        calls.append(1)
        return 0

    assert study.best_time(slow_then_fast, repeats=3) < 0.04 and len(calls) == 3
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="repeats must be an integer >= 1"):
            study.best_time(slow_then_fast, repeats=bad)
