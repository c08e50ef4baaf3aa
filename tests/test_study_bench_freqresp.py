"""studies/bench_freqresp.py: the smoke benchmark writes its numbers and agrees with
python-control; its headline row is a reported speed-up."""

import json

from study_loader import load_study

from maglev_jax import study


def test_bench_freqresp_smoke(tmp_path):
    mod = load_study("bench_freqresp")
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("speedup_vs_control", "designs_x_freqs_per_s", "compile_s"):
        assert saved[key] == s[key] and saved[key] >= 0
    assert s["max_rel_diff_vs_control"] < 1e-9
    (row,) = mod.headline(saved)
    assert row.kind == study.REPORTED and row.ours.endswith("×")
