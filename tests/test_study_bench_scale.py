"""studies/bench_scale.py: the smoke benchmark runs the speed–roughness sweep on 1 and 2 launched
processes with equal results, streams a design sweep into a store in a child process below the
memory limit, and estimates a 100-million-case study; own checks pass, the rest is reported."""

import json

from study_loader import load_study

from maglev_jax import study
from maglev_jax.sweep import STORE_FORMAT


def test_bench_scale_smoke(tmp_path):
    mod = load_study("bench_scale")
    s = mod.main(["--smoke", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "processes",
        "max_rel_diff_vs_single",
        "cases_per_s_1proc",
        "cases_per_s_2proc",
        "million_cases_peak_rss_mb",
        "million_cases_s",
        "store_format",
        "estimate_100M",
    ):
        assert key in saved
    assert saved["processes"] == 2 and saved["store_format"] == STORE_FORMAT
    assert saved["max_rel_diff_vs_single"] <= 1e-12
    assert 0 < saved["million_cases_peak_rss_mb"] < 1500
    assert saved["cases_per_s_1proc"] > 0 and saved["cases_per_s_2proc"] > 0
    assert saved["million_cases_s"] > 0
    m = s["million"]
    assert m["cases"] == 100 * 100 and m["spot_max_rel_err_vs_numpy"] <= 1e-10
    assert not m["store_kept"] and (tmp_path / "bench_scale.png").stat().st_size > 10_000
    est = saved["estimate_100M"]
    assert est["measured"]["xla_flops_per_case"] > 0 and est["measured"]["xla_while_loops"] == 0
    assert set(est["by_gpus"]) == {"1", "8", "64"} and "text" in est["assumptions"]
    assert all(r["estimate_s"] > 0 for r in est["by_gpus"].values())

    rows = mod.headline(saved)
    checks = [r for r in rows if r.kind == study.OWN_CHECK]
    assert len(checks) == 4 and all(r.agrees for r in checks)
    assert all(r.kind in (study.OWN_CHECK, study.REPORTED) for r in rows)
    assert sum(r.kind == study.REPORTED for r in rows) == len(rows) - 4
