"""studies/tune_secondary_suspension.py: its smoke run meets the issue's acceptance (the
tuning's losses are checked against central differences in tests/test_tune_study.py), and its
headline rows."""

import pytest
from study_loader import load_study

from maglev_jax import study


def check_tuning_headlines(s):
    """Issue acceptance: within 1 % of the grid's best feasible loss (or better), at least 10x
    fewer evaluations than the grid and fewer than Nelder-Mead, constraints holding."""
    assert s["loss_tuned"] <= 1.01 * s["loss_grid_best"]
    assert s["loss_tuned"] < s["loss_paper"]
    assert 10 * s["evals_gradient"] <= s["evals_grid"]
    assert s["evals_gradient"] < s["evals_nelder_mead"]
    assert s["constraints_hold"]
    assert all(g <= 1e-6 for g in s["constraints_tuned_mm"].values())


def test_tune_secondary_suspension_smoke(tmp_path):
    mod = load_study("tune_secondary_suspension")
    s = mod.main(["--smoke", "--td-sets", "0", "--out", str(tmp_path), "--no-progress"])
    assert (tmp_path / "tune_secondary_suspension.png").stat().st_size > 50_000
    check_tuning_headlines(s)
    assert s["time_domain"] is None
    rows = mod.headline(s)
    assert [r.kind for r in rows] == [study.OWN_CHECK, study.OWN_CHECK, study.REPORTED]
    assert rows[0].agrees  # tuned below the paper design, constraints holding


@pytest.mark.slow
def test_tune_secondary_suspension_time_domain_smoke(tmp_path):
    s = load_study("tune_secondary_suspension").main(
        ["--smoke", "--out", str(tmp_path), "--no-progress"]
    )
    check_tuning_headlines(s)
    assert all(s["time_domain"]["fd_optimum_within_3se"].values())
