"""vehicles.ga_urban_maglev and the LSM/levitation laws of magnets.halbach: the one GA vehicle
(GA §2, §3.3, §5.3; docs/design-notes.md "One GA vehicle")."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from maglev_jax.constants import STANDARD_GRAVITY as G
from maglev_jax.magnets import halbach as hb
from maglev_jax.models import heave2dof
from maglev_jax.vehicles import ga_urban_maglev as ga

HB = hb.HalbachParams.ga_urban_maglev()
LSM = hb.LSMLift.ga_urban_maglev()


def total_lift(gap, v):
    return float(hb.lift(HB, gap, v)) + float(hb.lsm_attraction(LSM, gap))


@pytest.mark.parametrize("load", ga.LOADS)
@pytest.mark.parametrize("speed", [10.0, 20.0, 30.0, 45.0])
def test_ride_k1_is_the_force_laws_stiffness_at_the_levitated_gap(load, speed):
    """Acceptance (issue 17): the ride model's k1 is −d(Halbach + LSM lift)/d gap at the gap
    where that lift carries the vehicle, found here by bracketing and finite differences."""
    weight = ga.TOTAL_MASS[load] * G
    gap = brentq(lambda g: total_lift(g, speed) - weight, 1e-4, 0.049, xtol=1e-15)
    h = 1e-6
    k_fd = -(total_lift(gap + h, speed) - total_lift(gap - h, speed)) / (2 * h)
    p = heave2dof.Params.ga_urban_maglev(load, speed=speed)
    np.testing.assert_allclose(float(p.k1), k_fd, rtol=1e-6)
    np.testing.assert_allclose(float(ga.levitated_gap(speed, load)), gap, atol=1e-12)
    # the LSM's negative stiffness is in it: softer than the Halbach arrays alone
    k_halbach = -float(jax.grad(lambda g: hb.lift(HB, g, speed))(gap))
    assert float(p.k1) < k_halbach


def test_k1_grows_with_speed_and_differs_from_eq8():
    k = [float(ga.primary_stiffness(v, "half")) for v in (5.0, 10.0, 20.0, 45.0)]
    assert np.all(np.diff(k) > 0)
    assert k[2] < 0.6 * ga.EQ8_K1  # GA eq. 8's 2.728e7 N/m cannot come from this law
    assert float(heave2dof.Params.ga_urban_maglev(k1="eq8").k1) == ga.EQ8_K1


def test_masses_add_up_to_the_papers_totals():
    for load in ga.LOADS:
        p = heave2dof.Params.ga_urban_maglev(load)
        assert float(p.m1 + p.m2) == pytest.approx(ga.TOTAL_MASS[load])
    assert ga.PRIMARY_MASS + ga.CARBODY_MASS + ga.CARBODY_BASE_MASS == ga.TOTAL_MASS["full"]
    assert ga.TOTAL_MASS["full"] - ga.TOTAL_MASS["empty"] == 100 * 70.0  # 100 passengers
    # the half-full secondary: GA's "~1 Hz" and "about 30 %" (GA §3.3-3.4)
    p = heave2dof.Params.ga_urban_maglev("half")
    f2 = np.sqrt(float(p.k2 / p.m2)) / (2 * np.pi)
    zeta = float(p.c2 / (2 * jnp.sqrt(p.k2 * p.m2)))
    assert 0.95 < f2 < 1.1 and 0.25 < zeta < 0.32
    # levelled air springs: the same secondary frequency at every load
    for load in ga.LOADS:
        q = heave2dof.Params.ga_urban_maglev(load)
        assert np.sqrt(float(q.k2 / q.m2)) / (2 * np.pi) == pytest.approx(f2, rel=1e-12)


def test_lsm_shares_at_rest_and_levitated():
    """GA §2: 20 % of the weight at rest, 40 % at the nominal 25 mm."""
    w = ga.TOTAL_MASS["full"] * G
    rest = float(hb.lsm_rest_gap(LSM))
    assert float(hb.lsm_attraction(LSM, rest)) / w == pytest.approx(0.2, rel=1e-12)
    assert float(hb.lsm_attraction(LSM, 0.025)) / w == pytest.approx(0.4, rel=1e-12)
    assert rest == pytest.approx(0.025 - np.log(2) / (2 * float(HB.k)), rel=1e-12)
    const = hb.LSMLift.ga_urban_maglev("constant")
    assert float(hb.lsm_attraction(const, 0.003)) == float(hb.lsm_attraction(const, 0.03))
    with pytest.raises(ValueError, match="decay"):
        hb.lsm_rest_gap(const)
    # a constant attraction reduces to the Halbach closed form for the rest of the weight
    np.testing.assert_allclose(
        float(hb.levitated_gap(HB, const, 20.0, w)),
        float(hb.equilibrium_gap(HB, 20.0, 0.6 * w)),
        rtol=1e-12,
    )


def test_levitated_gap_gradients_match_finite_differences():
    w = ga.TOTAL_MASS["half"] * G
    f = lambda v, wt: hb.levitated_gap(HB, LSM, v, wt)  # noqa: E731
    dv, dw = jax.grad(f, argnums=(0, 1))(20.0, w)
    h = 1e-4
    np.testing.assert_allclose(dv, (f(20.0 + h, w) - f(20.0 - h, w)) / (2 * h), rtol=1e-6)
    hw = 1.0
    np.testing.assert_allclose(dw, (f(20.0, w + hw) - f(20.0, w - hw)) / (2 * hw), rtol=1e-6)
    # traced speeds (vmap) give the concrete results
    vs = jnp.asarray([10.0, 20.0, 45.0])
    np.testing.assert_allclose(jax.vmap(lambda v: f(v, w))(vs), [f(float(v), w) for v in vs],
                               rtol=1e-13)  # fmt: skip


def test_cubic_primary_is_the_force_laws_taylor_polynomial():
    p = heave2dof.Params.ga_urban_maglev("half", "cubic")
    gap = float(ga.levitated_gap(20.0, "half"))
    w = ga.TOTAL_MASS["half"] * G
    for d in (-2e-3, 1.5e-3, 3e-3):
        exact = total_lift(gap + d, 20.0) - w
        cubic = -float(p.k1 * d + p.k1_2 * d**2 + p.k1_3 * d**3)
        linear = -float(p.k1) * d
        assert abs(cubic - exact) < 0.05 * abs(linear - exact) + 1e-6 * abs(exact)


def test_bad_input_names_the_argument():
    w = ga.TOTAL_MASS["half"] * G
    with pytest.raises(ValueError, match="v must be nonzero"):
        hb.levitated_gap(HB, LSM, 0.0, w)
    with pytest.raises(ValueError, match="weight"):
        hb.levitated_gap(HB, LSM, 2.0, 10 * w)
    with pytest.raises(ValueError, match="load"):
        ga.sprung_mass("overloaded")
    with pytest.raises(ValueError, match="k1"):
        heave2dof.Params.ga_urban_maglev(k1="measured")
    with pytest.raises(ValueError, match="decay"):
        hb.LSMLift(force_nominal=1.0, gap_nominal=0.025, decay=-1.0)


def test_traced_speed_too_slow_to_levitate_raises_at_run_time():
    """A vmap over speeds that includes one the vehicle cannot levitate at (1 m/s: lift-off is
    near 3 m/s) never returns a plausible k1 (docs/errors.md: raise, or NaN under
    EQX_ON_ERROR=nan)."""
    f = jax.jit(jax.vmap(lambda v: heave2dof.Params.ga_urban_maglev("half", speed=v).k1))
    assert np.all(np.isfinite(f(jnp.asarray([10.0, 20.0]))))
    with pytest.raises(Exception, match="levitated_gap"):
        jax.block_until_ready(f(jnp.asarray([1.0, 20.0])))
