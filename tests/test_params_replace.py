"""Tests of ParamModule.replace (maglev_jax._params): validated field changes through the
constructor, for every parameter Module that validates its fields in ``__check_init__``."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives
from maglev_jax._params import ParamModule
from maglev_jax.control import ems as cems
from maglev_jax.guideway import geometry, girders
from maglev_jax.magnets import ems as mems
from maglev_jax.magnets import halbach
from maglev_jax.magnets import transrapid as mt
from maglev_jax.models import (
    active_heave,
    eds_rigid6dof,
    eds_takeoff,
    ems_switch,
    heave2dof,
    intercar_curving,
)
from maglev_jax.models import transrapid_vertical as tv

# (factory, a field and a value its class refuses, the message's start)
CASES = {
    "heave2dof.Params": (heave2dof.Params.ga_urban_maglev, "k2", -1.0, "k2 must be"),
    "active_heave.Params": (active_heave.Params.nagai_lab, "c2", -1.0, "c2 must be"),
    "eds_rigid6dof.Params": (eds_rigid6dof.Params.ga_urban_maglev, "wheel_gap", 0.06, "wheel_gap"),
    "drives.TakeOff": (drives.TakeOff, "accel", 0.0, "accel"),
    "eds_takeoff.Params": (eds_takeoff.Params.ga_urban_maglev, "mass", -1.0, "mass must be"),
    "ems_switch.Params": (ems_switch.Params.korea_urban, "k_air_z", 0.0, "k_air_z must be"),
    "ems_switch.Shaker": (lambda: ems_switch.Shaker(amplitude=1e4), "amplitude", -1.0, "amplitude"),
    "intercar_curving.Params": (intercar_curving.Params.kimm_urban, "car_end", 7.0, "car_end"),
    "drives.ConstantSpeed": (lambda: drives.ConstantSpeed(10.0), "speed", -1.0, "speed"),
    "transrapid_vertical.Params": (tv.Params.transrapid, "section_length", 1.0, "section_length"),
    "drives.ConstantSpeed.start": (lambda: drives.ConstantSpeed(10.0), "start", np.nan, "start"),
    "EMSMagnetParams": (mems.EMSMagnetParams.korea_urban, "N", -5.0, "N must be"),
    "HalbachParams": (halbach.HalbachParams.ga_urban_maglev, "f", 2.0, "f must"),
    "MagnetGeometry": (mt.MagnetGeometry.transrapid, "edge_width", 10.0, "main_pole_width"),
    "ControllerParams": (cems.ControllerParams.korea_urban, "T1", 0.0, "T1 must be"),
    "SingleMagnet": (
        lambda: cems.SingleMagnet(
            magnet=mems.EMSMagnetParams.korea_urban(),
            ctrl=cems.ControllerParams.korea_urban(),
            mass=1000.0,
        ),
        "mass",
        -1.0,
        "mass must be",
    ),
    "EMSBlock": (
        lambda: cems.EMSBlock(
            mems.EMSMagnetParams.korea_urban(), cems.ControllerParams.korea_urban(), 1000.0
        ),
        "mass",
        0.0,
        "mass must be",
    ),
    "ModalGirders": (girders.ModalGirders.korea_switch, "modal_damping", -1.0, "modal_damping"),
    "RigidGirders": (girders.RigidGirders.transrapid, "bearing_stiffness", -1.0, "bearing_stiff"),
    "CompoundAlignment": (geometry.CompoundAlignment.kimm_curve, "cant_end", 2.0, "cant_end"),
    "SegmentedSwitch": (geometry.SegmentedSwitch.korea_urban, "knee_angles", 2.0, "knee_angles"),
}


@pytest.fixture(scope="module")
def built():
    return {name: factory() for name, (factory, *_) in CASES.items()}


def _bad_value(obj, field, value):
    """``value`` in the field's shape (array fields are refused elementwise)."""
    return jnp.full(jnp.shape(getattr(obj, field)), value)


@pytest.mark.parametrize("name", CASES)
def test_replace_runs_the_constructor_checks(built, name):
    _, field, value, match = CASES[name]
    obj = built[name]
    assert isinstance(obj, ParamModule)
    # the bypass that replace closes: tree_at accepts the bad value silently
    sneaky = eqx.tree_at(lambda q: getattr(q, field), obj, _bad_value(obj, field, value))
    bad = np.asarray(_bad_value(obj, field, value))
    assert np.array_equal(np.asarray(getattr(sneaky, field)), bad, equal_nan=True)
    with pytest.raises(ValueError, match=match):
        obj.replace(**{field: _bad_value(obj, field, value)})
    # no change: an equal object of the same class, every field (static ones too) passed through
    same = obj.replace()
    assert type(same) is type(obj) and eqx.tree_equal(same, obj)


@pytest.mark.parametrize("name", CASES)
def test_unknown_field_is_a_type_error_listing_the_fields(built, name):
    obj = built[name]
    fields = [f.name for f in dataclasses.fields(obj)]
    with pytest.raises(TypeError, match=r"unknown field 'no_such_field'; valid fields: ") as err:
        obj.replace(no_such_field=1.0)
    assert ", ".join(fields) in str(err.value)


def test_replace_changes_converts_and_keeps_the_rest():
    p = heave2dof.Params.ga_urban_maglev()
    q = p.replace(k2=4e5, c2=2)  # an int goes through the float converter
    assert float(q.k2) == 4e5 and float(q.c2) == 2.0
    assert jnp.issubdtype(q.c2.dtype, jnp.floating)
    for name in ("m1", "m2", "k1", "c1", "k1_2", "k1_3"):
        assert getattr(q, name) is getattr(p, name) or float(getattr(q, name)) == float(
            getattr(p, name)
        )
    assert float(p.k2) == 3.317e5  # the original is untouched
    with pytest.raises(TypeError, match="unknown fields 'k3', 'c3'"):
        p.replace(k3=1.0, c3=1.0)


def test_static_fields_pass_through_and_are_validated_when_changed():
    g = girders.RigidGirders.transrapid()
    assert g.replace(mass=2 * float(g.mass)).n_girders == g.n_girders
    with pytest.raises(ValueError, match="n_girders"):
        g.replace(n_girders=0)
    m = mems.EMSMagnetParams.korea_urban()
    assert m.replace(i0=1.1 * float(m.i0)).split_reading == m.split_reading
    with pytest.raises(ValueError, match="split_reading"):
        m.replace(split_reading="nonsense")
    mg = girders.ModalGirders.korea_switch()
    assert mg.replace().segment == mg.segment  # converter=tuple on a tuple: unchanged


def test_nested_modules_pass_through():
    p = intercar_curving.Params.kimm_urban()
    q = p.replace(damper_c=1e5)
    assert q.magnet is p.magnet


def test_traced_values_skip_the_checks_and_differentiate():
    p = heave2dof.Params.ga_urban_maglev()
    # inside jit the value is a tracer: no check (as construction), the value goes through
    assert float(jax.jit(lambda k: p.replace(k2=k).k2)(-1.0)) == -1.0
    assert float(jax.grad(lambda k: 3.0 * p.replace(k2=k).k2)(2.0)) == 3.0
    ks = jnp.array([1e5, 2e5, 3e5])
    np.testing.assert_array_equal(jax.vmap(lambda k: p.replace(k2=k).k2)(ks), ks)
    # a module passed through jit (all leaves traced) is rebuilt too
    out = jax.jit(lambda q, k: q.replace(k2=k))(p, 5e5)
    assert isinstance(out, heave2dof.Params) and float(out.k2) == 5e5
    # back outside, concrete again: checked
    with pytest.raises(ValueError, match="k2 must be"):
        p.replace(k2=jnp.asarray(-1.0))


def test_relational_checks_run_on_replace():
    h = halbach.HalbachParams.ga_urban_maglev()
    with pytest.raises(ValueError, match="h must exceed d_tr"):
        h.replace(h=0.5 * float(h.d_tr))
    rg = girders.RigidGirders.transrapid()
    with pytest.raises(ValueError, match="bearing_offset"):
        rg.replace(bearing_offset=float(rg.length))
