"""studies/speed_roughness_sweep.py: the smoke sweep, its resume from the store, and its headline
rows (time domain against frequency domain)."""

import json

import numpy as np
from study_loader import load_study

from maglev_jax import study


def test_speed_roughness_sweep_smoke_and_resume(tmp_path):
    from maglev_jax.sweep import open_store

    mod = load_study("speed_roughness_sweep")
    argv = ["--smoke", "--out", str(tmp_path), "--no-progress"]
    s = mod.main(argv)
    assert (tmp_path / "speed_roughness_sweep.png").stat().st_size > 30_000
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["cases"] == 32 and saved["chunks_loaded"] == 0
    td = np.asarray(saved["time_domain"]["rms_acc"]["median"])
    fd = np.asarray(saved["frequency_domain"]["rms_acc"])
    assert td.shape == fd.shape == (8,) and np.all(td > 0) and np.all(fd > 0)
    # the car body shakes more the faster it goes, in both domains
    assert fd[-1] > 10 * fd[0] and td[-1] > 10 * td[0]
    ds = open_store(saved["store"])
    assert ds["rms_acc"].shape == (8, 4)
    np.testing.assert_allclose(ds["rms_acc"].median("seed"), td, rtol=1e-12)
    again = mod.main(argv)  # everything comes back from the store
    assert again["chunks_loaded"] == 2
    assert again["time_domain"] == s["time_domain"]
    rows = mod.headline(saved)
    assert [r.kind for r in rows] == [study.OWN_CHECK, study.REPORTED, study.REPORTED]
    assert rows[0].agrees is (saved["fraction_within_3_se"] >= 0.75)
