"""EMS vehicle on the segmented switch: equilibrium, stability, the standing vehicle's girder
deflection against the static modal solution, the contact event, bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

from maglev_jax import drives
from maglev_jax.constants import STANDARD_GRAVITY
from maglev_jax.guideway import girders
from maglev_jax.models import ems_switch as es
from maglev_jax.simulate import simulate

P = es.Params.korea_urban()


def test_levitated_equilibrium_before_the_switch_is_stable():
    d = drives.Standing(-3.0)
    y0 = es.initial_state(P, d)
    f = es.vector_field(0.0, y0, (P, d, None))
    for k, v in f.items():
        np.testing.assert_allclose(v, 0.0, atol=1e-9, err_msg=k)
    # the magnets carry the whole vehicle: 8 bogies + 2 cabins
    np.testing.assert_allclose(8 * float(P.bogie_load), (8 * 2400 + 2 * 1.8e4) * STANDARD_GRAVITY)
    flat, unravel = ravel_pytree(y0)
    A = jax.jacfwd(lambda x: ravel_pytree(es.vector_field(0.0, unravel(x), (P, d, None)))[0])(flat)
    assert np.max(np.linalg.eigvals(np.asarray(A)).real) < 0


def test_standing_vehicle_deflects_long_span_to_static_solution():
    """The Newton equilibrium of the standing vehicle deflects the long span as K⁻¹Ψᵀ F (girders
    module, independent of the coupled dynamics; about the paper's −1.7 mm at mid long span),
    and from undeflected girders the vehicle settles towards it."""
    d = drives.Standing(25.5)
    s_pt, f = es.static_loads(P, d)
    mid = jnp.asarray([8.4 + 17.5 / 2])
    want = girders.static_deflection(P.girders, s_pt, f, mid, "vertical")[0]
    assert 1.2e-3 < float(want) < 2.5e-3
    eq = es.equilibrium(P, d)
    residual = ravel_pytree(es.vector_field(0.0, eq, (P, d, None)))[0]
    assert float(jnp.max(jnp.abs(residual))) < 1e-9
    w_eq = girders.deflection(P.girders, eq["q"], mid, "vertical")[0]
    np.testing.assert_allclose(w_eq, want, rtol=0.01)
    y0 = es.initial_state(P, d, settled=False)
    tr = simulate(es.vector_field, y0, 3.0, args=(P, d, None), n_save=2, rtol=1e-6, atol=1e-9)
    got = girders.deflection(P.girders, tr.ys["q"][-1], mid, "vertical")[0]
    # the loops' slowest mode (about 0.06 1/s) leaves a few per cent after 3 s
    assert 0.9 * float(w_eq) < float(got) < 1.02 * float(w_eq)


def test_contact_is_reported_as_event():
    fast = es.run(P, es.crossing(35 / 3.6), n_save=51, event=es.contact_margin, throw=False)
    assert np.isfinite(float(fast.event_time)) and bool(fast.ok)
    slow = es.run(P, es.crossing(10 / 3.6), n_save=51, event=es.contact_margin, throw=False)
    assert np.isnan(float(slow.event_time))
    lat = np.abs(np.asarray(slow.outputs["lateral_gap_change"])).max()
    assert 1e-3 < lat < 13.5e-3


def test_table4_operating_point_and_the_fringe_reading():
    """Table 4's 24 A carries the bogie (the fringe factor taken relative to its nominal value);
    applying eq. 10's fringing on top of Table 4's force law lowers it to 19.6 A."""
    assert float(P.nominal_current) == pytest.approx(24.05, abs=0.01)
    d = drives.Standing(-3.0)
    y = es.equilibrium(P, d)
    np.testing.assert_allclose(y["current"], float(P.nominal_current), rtol=1e-9)
    fringe = P.replace(operating_point="fringe")
    assert float(fringe.nominal_current) == pytest.approx(19.6, abs=0.05)
    for q in (P, fringe):  # both carry the vehicle at the target gap
        f = es.vector_field(0.0, es.initial_state(q, d), (q, d, None))
        np.testing.assert_allclose(f["bogie"], 0.0, atol=1e-9)
    with pytest.raises(ValueError, match="operating_point"):
        P.replace(operating_point="nominal")


def test_one_loop_per_magnet():
    pm = P.replace(loops="magnet")
    d = drives.Standing(FRONT_OVER_LONG_SPAN)
    names = es.state_names(pm)
    assert names["current"] == (16,) and names["ctrl"][0] == 16
    y = es.equilibrium(pm, d)
    r = ravel_pytree(es.vector_field(0.0, y, (pm, d, None)))[0]
    assert float(jnp.max(jnp.abs(r))) < 1e-9
    lin = es.linearize(pm, d, y)
    assert np.max(np.linalg.eigvals(np.asarray(lin["A"])).real) < 0
    # on the undeflected track before the switch both layouts hold the same gaps and currents
    before = drives.Standing(-3.0)
    yb, ym = es.equilibrium(P, before), es.equilibrium(pm, before)
    np.testing.assert_allclose(np.repeat(np.asarray(yb["current"]), 2), ym["current"], rtol=1e-10)
    with pytest.raises(ValueError, match="loops"):
        P.replace(loops="side")


FRONT_OVER_LONG_SPAN = 25.5


def test_steady_response_gradient_matches_central_difference():
    """The case-1 calibration differentiates the steady resonance (equilibrium by Newton,
    Jacobians, one LU per frequency) in the controller gains: forward mode against central
    differences."""
    d = drives.Standing(FRONT_OVER_LONG_SPAN)
    f = jnp.linspace(10.8, 11.8, 41)

    def peak(k_z):
        p = P.replace(controller=P.controller.replace(K_z=k_z))
        lin = es.linearize(p, d, es.equilibrium(p, d))
        return jnp.max(es.shaker_response(lin, f)["deflection_vertical"][:, 2])

    k0 = float(P.controller.K_z)
    g = float(jax.jit(jax.jacfwd(peak))(k0))
    fj = jax.jit(peak)
    h = 1e-3 * k0
    fd = (float(fj(k0 + h)) - float(fj(k0 - h))) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-4)
    assert abs(g) > 0


def test_bad_input():
    with pytest.raises(ValueError, match="speed"):
        drives.ConstantSpeed(-1.0)
    with pytest.raises(ValueError, match="speed"):
        es.crossing(-2.0)
    with pytest.raises(ValueError, match="amplitude"):
        es.Shaker(amplitude=-1.0)
    with pytest.raises(TypeError, match="args.drive"):
        es.vector_field(0.0, es.initial_state(P, drives.Standing(0.0)), (P, drives.TakeOff(), None))
    with pytest.raises(ValueError, match="t1"):
        es.run(P, drives.Standing(0.0))
    with pytest.raises(ValueError, match="standing"):
        es.equilibrium(P, es.crossing(5.0))
    with pytest.raises(ValueError, match="m_cabin"):
        es.Params.korea_urban(m_cabin=-1.0)
    with pytest.raises(ValueError, match="modal_mass"):
        girders.ModalGirders.korea_switch(modal_mass=-np.ones(8))
