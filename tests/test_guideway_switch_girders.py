"""The switch's girders from beams (guideway.switch_girders) and tabulated modal girders
(girders.ModalGirders.from_beams): Table 5 reproduced by the calibrated layout, the fit that made
it, the modal reduction against the beam's own static solution and against the sine modes."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax.guideway import beams, girders
from maglev_jax.guideway import switch_girders as sg


def test_layout_reproduces_table5_kept_modes():
    """Acceptance: the modes the modal model keeps within 1 % in frequency and one point in
    participation (measured: 0.1 % and 0.01 point)."""
    rows = sg.table5_comparison()
    kept = [r for r in rows if r["kept"]]
    assert len(kept) == 8
    for r in kept:
        assert r["ours_hz"] == pytest.approx(r["paper_hz"], rel=1e-3), r
        assert abs(r["ours_participation"] - r["paper_participation"]) < 1e-3, r
        # the third target: Table 5's entire mass (modal mass over participation)
        assert r["entire_mass_kg"] == pytest.approx(sg.entire_mass(r["segment"]), rel=1e-3)
    # the dropped short-span 2nd modes: Table 5's lie at 1.06-1.39 x the 1st (local modes), a
    # bending beam's at more than 2.2 x
    first = {(r["segment"], r["direction"]): r for r in rows if r["mode"] == 1}
    for r in rows:
        if not r["kept"]:
            one = first[(r["segment"], r["direction"])]
            assert r["paper_hz"] / one["paper_hz"] < 1.4
            assert r["ours_hz"] / one["ours_hz"] > 2.2, r


def test_fit_recovers_the_layout_from_a_perturbed_start():
    start = {**sg.LAYOUT["long"], "mass_per_length": 1600.0, "end_masses": (3500.0, 1300.0)}
    start["vertical"] = {**start["vertical"], "EI": 5e10, "end_spring": 6e7}
    lay = sg.fit_segment("long", start)
    for r in sg.table5_comparison(layout={**sg.LAYOUT, "long": lay}):
        if r["segment"] == "long":
            assert r["ours_hz"] == pytest.approx(r["paper_hz"], rel=1e-4)
            assert abs(r["ours_participation"] - r["paper_participation"]) < 1e-4
    assert lay["mass_per_length"] == pytest.approx(sg.LAYOUT["long"]["mass_per_length"], rel=1e-3)


def test_from_beams_of_a_simply_supported_beam_is_the_sine_model():
    ell, EI, mu = 6.0, 2e8, 900.0
    beam = beams.Beam([ell], EI, mu, ("pin", "pin"), elements_per_segment=60)
    g = girders.ModalGirders.from_beams([ell], [(0, "vertical", beam, 3)], damping_ratio=0.03)
    x = jnp.linspace(0.1, 5.9, 23)
    psi = np.asarray(girders.mode_shapes(g, x, "vertical"))
    sines = np.sin(np.outer(np.asarray(x), np.arange(1, 4)) * np.pi / ell)
    np.testing.assert_allclose(psi, sines, atol=2e-6)
    np.testing.assert_allclose(g.modal_mass, mu * ell / 2, rtol=1e-5)  # FE shapes at 60 el.
    omega = (np.arange(1, 4) * np.pi / ell) ** 2 * np.sqrt(EI / mu)
    np.testing.assert_allclose(g.modal_stiffness, mu * ell / 2 * omega**2, rtol=1e-5)
    np.testing.assert_allclose(girders.damping_ratios(g), 0.03, rtol=1e-12)
    assert np.all(np.asarray(girders.mode_shapes(g, x, "lateral")) == 0.0)


def test_modal_sum_of_every_mode_is_the_beams_static_solution():
    """The modal model with all modes kept deflects under a point load exactly as the beam's
    own stiffness matrix says (the normalisation of shapes, masses and stiffnesses)."""
    beam = sg.segment_beam("long", "vertical", elements=12)
    n_free = 2 * 13 - 1  # pinned deflection at node 0 removed
    g = girders.ModalGirders.from_beams([17.5], [(0, "vertical", beam, n_free)])
    x_load = 17.5 * 7 / 12  # a node
    K = np.asarray(beams.stiffness_matrix(beam))[1:, 1:]
    f = np.zeros(K.shape[0])
    f[2 * 7 - 1] = 1e4  # deflection dof of node 7 (dof 2·7 in the full numbering)
    w_nodes = np.linalg.solve(K, f)
    ours = girders.static_deflection(
        g,
        jnp.asarray([x_load]),
        jnp.asarray([1e4]),
        jnp.asarray([17.5 * 3 / 12, x_load, 17.5]),
        "vertical",
    )
    expect = [w_nodes[2 * 3 - 1], w_nodes[2 * 7 - 1], w_nodes[2 * 12 - 1]]
    np.testing.assert_allclose(ours, expect, rtol=1e-8)


def test_spring_end_ramps_to_zero_continuously():
    g = sg.korea_switch_girders()
    end = 25.9
    x = jnp.asarray([end - 1e-9, end + 1e-9, end + 0.25, end + 0.5, end + 0.6])
    psi = np.asarray(girders.mode_shapes(g, x, "vertical"))[:, 2:4]  # the long span's modes
    assert abs(psi[0, 0]) > 0.5  # the carriage end moves in the 1st mode
    np.testing.assert_allclose(psi[1], psi[0], atol=1e-6)
    np.testing.assert_allclose(psi[2], psi[0] / 2, atol=1e-6)
    assert np.all(psi[3:] == 0.0)
    slope = jax.vmap(jax.grad(lambda s: girders.mode_shapes(g, s, "vertical")[2]))(x)
    assert np.all(np.isfinite(np.asarray(slope)))
    # the shaker at mid-span reaches both long-span modes (sines: a node of the 2nd)
    mid = np.asarray(girders.mode_shapes(g, jnp.asarray([8.4 + 8.75]), "vertical"))[0, 2:4]
    assert np.all(np.abs(mid) > 0.3)


def test_bad_tables_and_beams():
    beam = beams.Beam([4.0], 1e8, 500.0, ("pin", "pin"), elements_per_segment=4)
    with pytest.raises(ValueError, match="spans 4 m but segment 0"):
        girders.ModalGirders.from_beams([5.0], [(0, "vertical", beam, 1)])
    with pytest.raises(ValueError, match="direction"):
        girders.ModalGirders.from_beams([4.0], [(0, "up", beam, 1)])
    g = girders.ModalGirders.from_beams([4.0], [(0, "vertical", beam, 1)])
    with pytest.raises(ValueError, match="given together"):
        g.replace(shape_slopes=None)
    with pytest.raises(ValueError, match="end at the mode's segment length"):
        g.replace(shape_nodes=g.shape_nodes * 0.9)
    with pytest.raises(ValueError, match="end_ramp"):
        g.replace(end_ramp=0.0)
