"""studies/bench_sweep.py: the smoke benchmark writes its numbers at the baseline's accuracy;
its headline rows are reported speed-ups."""

import json

from study_loader import load_study

from maglev_jax import study


def test_bench_sweep_smoke(tmp_path):
    mod = load_study("bench_sweep")
    s = mod.main(["--smoke", "--out", str(tmp_path), "--no-progress"])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "speedup_linear",
        "speedup_nonlinear",
        "trajectories_per_s_linear",
        "trajectories_per_s_nonlinear",
        "compile_s",
        "accuracy_measure",
        "device_count",
    ):
        assert key in saved
    for kind in ("linear", "nonlinear"):
        acc = s["accuracy"][kind]
        assert 0 < acc["ours"] < 1e-3 and 0 < acc["baseline"] < 1e-3
    rows = mod.headline(saved)
    assert len(rows) == 2 and all(r.kind == study.REPORTED for r in rows)
