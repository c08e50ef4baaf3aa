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
    """From undeflected girders the standing vehicle settles to K⁻¹Ψᵀ F (girders module,
    independent of the coupled dynamics), about the paper's −1.7 mm at mid long span."""
    d = drives.Standing(25.5)
    y0 = es.initial_state(P, d, settled=False)
    tr = simulate(es.vector_field, y0, 3.0, args=(P, d, None), n_save=2, rtol=1e-6, atol=1e-9)
    s_pt, f = es.static_loads(P, d)
    mid = jnp.asarray([8.4 + 17.5 / 2])
    want = girders.static_deflection(P.girders, s_pt, f, mid, "vertical")[0]
    got = girders.deflection(P.girders, tr.ys["q"][-1], mid, "vertical")[0]
    np.testing.assert_allclose(got, want, rtol=0.03)
    assert 1.2e-3 < float(want) < 2.5e-3


def test_contact_is_reported_as_event():
    fast = es.run(P, es.crossing(35 / 3.6), n_save=51, event=es.contact_margin, throw=False)
    assert np.isfinite(float(fast.event_time)) and bool(fast.ok)
    slow = es.run(P, es.crossing(10 / 3.6), n_save=51, event=es.contact_margin, throw=False)
    assert np.isnan(float(slow.event_time))
    lat = np.abs(np.asarray(slow.outputs["lateral_gap_change"])).max()
    assert 1e-3 < lat < 13.5e-3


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
    with pytest.raises(ValueError, match="m_cabin"):
        es.Params.korea_urban(m_cabin=-1.0)
    with pytest.raises(ValueError, match="modal_mass"):
        girders.ModalGirders.korea_switch(modal_mass=-np.ones(8))
