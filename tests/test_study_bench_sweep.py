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
    nl = s["details"]["nonlinear"]
    assert nl["solver_steps"] >= s["batch"]["speeds"] * s["batch"]["seeds"]
    assert s["per_step_us_nonlinear"] > 0 and s["per_step_us_solve_ivp_nonlinear"] > 0
    ratio = s["per_step_us_solve_ivp_nonlinear"] / s["per_step_us_nonlinear"]
    assert abs(s["per_step_speedup_nonlinear"] / ratio - 1) < 1e-12
    rows = mod.headline(saved)
    assert len(rows) == 2 and all(r.kind == study.REPORTED for r in rows)


def test_rk45_steps_from_nfev_count_every_step():
    """RK45's steps from nfev equal the steps scipy's stepper takes, rejected ones included."""
    import numpy as np
    from scipy.integrate import RK45, solve_ivp

    mod = load_study("bench_sweep")

    def f(t, y):  # a stiff-ish oscillator with a forcing kick, so some steps are rejected
        return [y[1], -400.0 * y[0] - 0.5 * y[1] + 50.0 * np.tanh(20 * (t - 1.0))]

    sol = solve_ivp(f, (0.0, 3.0), [1.0, 0.0], rtol=1e-6, atol=1e-9)
    stepper, accepted, calls = RK45(f, 0.0, [1.0, 0.0], 3.0, rtol=1e-6, atol=1e-9), 0, 0
    while stepper.status == "running":
        before = stepper.nfev
        stepper.step()
        accepted += 1
        calls += (stepper.nfev - before) // 6  # each try (accepted or rejected) costs 6
    assert sol.nfev == stepper.nfev
    assert mod.rk45_steps(sol.nfev) == calls >= accepted
