"""Tests for maglev_jax.guideway.spectra (guideway PSD families, conventions, conversions)."""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate, signal

from maglev_jax.guideway import spectra as sp

# GA Urban Maglev case (docs/PAPERS.md §1a)
SIGMA = 3e-3  # m
L_MOD = 15.0  # m
SPEED = 20.0  # m/s
L_PAD = 3.6  # m
A_GA = 2 * SIGMA**2 / L_MOD  # m·rad, GA's φ convention


# Independent (numpy / plain Python) reference formulas ----------------------------------------


def rw_one_sided_np(w, V, s, L):
    """2σ²V³(1 − cos(ωL/V)) / (π L³ ω⁴), written directly (no sinc form)."""
    return 2 * s**2 * V**3 * (1 - np.cos(w * L / V)) / (np.pi * L**3 * w**4)


def pad_np(w, V, Lp):
    x = w * Lp / V
    return 2 * (1 - np.cos(x)) / x**2


def quad(f, a, b):
    val, _ = integrate.quad(f, a, b, limit=500, epsabs=0.0, epsrel=1e-11)
    return val


# Power law and random walk ---------------------------------------------------------------------


def test_random_walk_tends_to_power_law():
    w = 1e-3 * SPEED / L_MOD  # ωL/V = 1e-3
    phi = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD, convention="ga_phi")
    pl_phi = A_GA * SPEED / w**2
    assert abs(float(phi) / pl_phi - 1) < 1e-6
    # same through the package's own power law + temporal
    pl_pkg = sp.temporal(partial(sp.power_law, A=A_GA), w, SPEED)
    np.testing.assert_allclose(float(pl_pkg), pl_phi, rtol=1e-14)
    # one-sided version tends to the one-sided power law
    g = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD)
    assert abs(float(g) / float(sp.ga_phi_to_one_sided(pl_phi)) - 1) < 1e-6
    # ... and is not the φ-convention value
    assert abs(float(g) / pl_phi - 1 / (2 * np.pi)) < 1e-6


def test_random_walk_not_power_law_at_pi():
    w = np.pi * SPEED / L_MOD  # ωL/V = π
    phi = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD, convention="ga_phi")
    ratio = float(phi) / (A_GA * SPEED / w**2)
    expected = 2 * (1 - np.cos(np.pi)) / np.pi**2  # 4/π² ≈ 0.405
    assert abs(expected - 0.40528) < 1e-4
    np.testing.assert_allclose(ratio, expected, rtol=1e-12)


def test_random_walk_matches_ga_eq2_and_spatial():
    w = np.array([0.3, 1.0, 2.7, 10.0, 55.0])
    phi = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD, convention="ga_phi")
    ga_eq2 = 4 * SIGMA**2 * SPEED**3 * (1 - np.cos(w * L_MOD / SPEED)) / (L_MOD**3 * w**4)
    np.testing.assert_allclose(np.asarray(phi), ga_eq2, rtol=1e-12)
    g = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD)
    np.testing.assert_allclose(np.asarray(g), ga_eq2 / (2 * np.pi), rtol=1e-12)
    # temporal(spatial) is the same function
    spatial = partial(sp.random_walk_modules_spatial, sigma=SIGMA, module_length=L_MOD)
    np.testing.assert_allclose(
        np.asarray(sp.temporal(spatial, w, SPEED)), np.asarray(g), rtol=1e-15
    )
    # spatial formula 2σ²(1 − cos ΩL)/(π L³ Ω⁴)
    om = w / SPEED
    ref = 2 * SIGMA**2 * (1 - np.cos(om * L_MOD)) / (np.pi * L_MOD**3 * om**4)
    np.testing.assert_allclose(np.asarray(spatial(om)), ref, rtol=1e-12)


def test_random_walk_tiny_omega_finite():
    w = jnp.array([1e-14, 1e-10, 1e-6])
    g = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD)
    assert np.all(np.isfinite(np.asarray(g)))
    # ~ one-sided power law σ²V/(π L ω²) at small ω
    np.testing.assert_allclose(np.asarray(g), SIGMA**2 * SPEED / (np.pi * L_MOD * w**2), rtol=1e-12)
    dg = jax.vmap(jax.grad(lambda x: sp.random_walk_modules(x, SPEED, SIGMA, L_MOD)))(w)
    assert np.all(np.isfinite(np.asarray(dg)))


def test_random_walk_welch_interpretation():
    """A simulated linearly interpolated random walk has the PSD random_walk_modules_spatial."""
    rng = np.random.default_rng(1234)
    m, nmod = 16, 20000  # samples per module, modules
    dx = L_MOD / m
    joints = np.concatenate([[0.0], np.cumsum(rng.normal(0.0, SIGMA, nmod))])
    x = np.arange(nmod * m + 1) * dx
    h = np.interp(x, np.arange(nmod + 1) * L_MOD, joints)
    n, g_n = signal.welch(h, fs=1 / dx, nperseg=64 * m, detrend="linear")  # per cycle/m
    om = 2 * np.pi * n
    band = (om * L_MOD >= 0.5) & (om * L_MOD <= 5.0)
    est = np.asarray(sp.spatial_per_rad(g_n[band]))
    theory = np.asarray(sp.random_walk_modules_spatial(om[band], SIGMA, L_MOD))
    ratio = est / theory
    assert band.sum() > 30
    assert np.all(np.abs(ratio - 1) < 0.15), ratio
    assert abs(ratio.mean() - 1) < 0.03
    # the plain power law (no sinc² factor) would not match in this band
    pl = np.asarray(sp.ga_phi_to_one_sided(sp.power_law(om[band], A_GA)))
    assert np.max(np.abs(est / pl - 1)) > 0.5


# FRA and German: hand evaluation ----------------------------------------------------------------


def test_fra_hand_values():
    # class 4: k = 0.25, A_v = 0.5376 cm²·rad/m = 0.5376e-4 m²·rad/m, Ω_c = 0.8245
    assert float(sp.fra(0.1, 4)) == pytest.approx(
        0.25 * 0.5376e-4 * 0.8245**2 / (0.1**2 * (0.1**2 + 0.8245**2)), rel=1e-13
    )
    # class 1 at Ω = 1.0
    assert float(sp.fra(1.0, 1)) == pytest.approx(
        0.25 * 1.2107e-4 * 0.8245**2 / (1.0 * (1.0 + 0.8245**2)), rel=1e-13
    )
    # class 6 at Ω = 2.5
    assert float(sp.fra(2.5, 6)) == pytest.approx(
        0.25 * 0.0339e-4 * 0.8245**2 / (2.5**2 * (2.5**2 + 0.8245**2)), rel=1e-13
    )
    # class 2, 3, 5 at Ω = 0.05
    for c, a_v in ((2, 1.0181), (3, 0.6816), (5, 0.2095)):
        assert float(sp.fra(0.05, c)) == pytest.approx(
            0.25 * a_v * 1e-4 * 0.8245**2 / (0.05**2 * (0.05**2 + 0.8245**2)), rel=1e-13
        )
    # not clipped outside the validity band (2π/304.8 .. 2π/1.524 rad/m)
    assert float(sp.fra(100.0, 4)) == pytest.approx(
        0.25 * 0.5376e-4 * 0.8245**2 / (100.0**2 * (100.0**2 + 0.8245**2)), rel=1e-13
    )
    # classes are ordered: higher class is smoother
    vals = [float(sp.fra(0.3, c)) for c in range(1, 7)]
    assert all(a > b for a, b in zip(vals, vals[1:], strict=False))


def test_german_hand_values():
    wc, wr = 0.8246, 0.0206
    # low vertical at Ω = 0.1
    assert float(sp.german(0.1)) == pytest.approx(
        4.032e-7 * wc**2 / ((0.1**2 + wr**2) * (0.1**2 + wc**2)), rel=1e-13
    )
    # low alignment at Ω = 1.0
    assert float(sp.german(1.0, level="low", direction="alignment")) == pytest.approx(
        2.119e-7 * wc**2 / ((1.0 + wr**2) * (1.0 + wc**2)), rel=1e-13
    )
    # high vertical at Ω = 0.01
    assert float(sp.german(0.01, level="high", direction="vertical")) == pytest.approx(
        1.080e-6 * wc**2 / ((0.01**2 + wr**2) * (0.01**2 + wc**2)), rel=1e-13
    )
    # high alignment at Ω = 3.0
    assert float(sp.german(3.0, level="high", direction="alignment")) == pytest.approx(
        6.125e-7 * wc**2 / ((3.0**2 + wr**2) * (3.0**2 + wc**2)), rel=1e-13
    )
    # finite at Ω = 0: A/Ω_r², zero slope
    assert float(sp.german(0.0)) == pytest.approx(4.032e-7 / wr**2, rel=1e-13)
    assert float(jax.grad(sp.german)(0.0)) == 0.0


# Variance over a band vs independent integrals -------------------------------------------------


def _geom(a, b, n=20001):
    return jnp.asarray(np.geomspace(a, b, n))


def test_variance_power_law():
    a, b, A = 0.05, 5.0, 1.5e-6
    v = float(sp.variance(partial(sp.power_law, A=A), _geom(a, b)))
    closed = A * (1 / a - 1 / b)
    np.testing.assert_allclose(v, closed, rtol=1e-6)
    np.testing.assert_allclose(closed, quad(lambda w: A / w**2, a, b), rtol=1e-10)
    # array-valued psd gives the same
    grid = _geom(a, b)
    assert float(sp.variance(sp.power_law(grid, A), grid)) == pytest.approx(v, rel=1e-15)


@pytest.mark.parametrize("track_class", [1, 2, 3, 4, 5, 6])
def test_variance_fra(track_class):
    a, b = 2 * np.pi / 304.8, 2 * np.pi / 1.524
    v = float(sp.variance(partial(sp.fra, track_class=track_class), _geom(a, b)))
    kA = 0.25 * sp.FRA_A_V_CM2[track_class] * 1e-4
    wc = 0.8245

    def anti(w):  # kA·Ω_c²/(Ω²(Ω²+Ω_c²)) = kA[1/Ω² − 1/(Ω²+Ω_c²)]
        return kA * (-1 / w - np.arctan(w / wc) / wc)

    closed = anti(b) - anti(a)
    np.testing.assert_allclose(v, closed, rtol=1e-6)
    q = quad(lambda w: kA * wc**2 / (w**2 * (w**2 + wc**2)), a, b)
    np.testing.assert_allclose(closed, q, rtol=1e-9)


@pytest.mark.parametrize("level", ["low", "high"])
@pytest.mark.parametrize("direction", ["vertical", "alignment"])
def test_variance_german(level, direction):
    a, b = 0.005, 10.0
    v = float(sp.variance(partial(sp.german, level=level, direction=direction), _geom(a, b)))
    A = {
        ("low", "vertical"): 4.032e-7,
        ("low", "alignment"): 2.119e-7,
        ("high", "vertical"): 1.080e-6,
        ("high", "alignment"): 6.125e-7,
    }[(level, direction)]
    wc, wr = 0.8246, 0.0206

    def anti(w):
        return A * wc**2 / (wc**2 - wr**2) * (np.arctan(w / wr) / wr - np.arctan(w / wc) / wc)

    closed = anti(b) - anti(a)
    np.testing.assert_allclose(v, closed, rtol=1e-6)
    q = quad(lambda w: A * wc**2 / ((w**2 + wr**2) * (w**2 + wc**2)), a, b)
    np.testing.assert_allclose(closed, q, rtol=1e-9)


def test_variance_random_walk_and_pad():
    a, b = 0.5, 60.0  # rad/s
    grid = _geom(a, b)
    rw = partial(sp.random_walk_modules, speed=SPEED, sigma=SIGMA, module_length=L_MOD)
    v = float(sp.variance(rw, grid))
    q = quad(lambda w: rw_one_sided_np(w, SPEED, SIGMA, L_MOD), a, b)
    np.testing.assert_allclose(v, q, rtol=1e-6)

    vals = rw(grid) * sp.pad_averaging(grid, SPEED, L_PAD)
    v_pa = float(sp.variance(vals, grid))
    q_pa = quad(lambda w: rw_one_sided_np(w, SPEED, SIGMA, L_MOD) * pad_np(w, SPEED, L_PAD), a, b)
    np.testing.assert_allclose(v_pa, q_pa, rtol=1e-6)
    assert v_pa < v  # pad averaging only removes variance
    # ga_phi convention carries 2π times the one-sided integral
    phi = sp.random_walk_modules(grid, SPEED, SIGMA, L_MOD, convention="ga_phi")
    np.testing.assert_allclose(float(sp.variance(phi, grid)) / (2 * np.pi), v, rtol=1e-13)


def test_temporal_preserves_variance():
    a, b = 0.01, 4.0  # rad/m
    om = _geom(a, b)
    for V in (5.0, 20.0, 83.3):
        for spatial in (
            partial(sp.german, level="high"),
            partial(sp.random_walk_modules_spatial, sigma=SIGMA, module_length=L_MOD),
            partial(sp.fra, track_class=5),
        ):
            v_sp = float(sp.variance(spatial, om))
            v_t = float(sp.variance(lambda w, s=spatial, V=V: sp.temporal(s, w, V), V * om))
            np.testing.assert_allclose(v_t, v_sp, rtol=1e-12)
    # and against an independent quad of the temporal random-walk PSD
    V = 20.0
    q = quad(lambda w: rw_one_sided_np(w, V, SIGMA, L_MOD), V * a, V * b)
    v_sp = float(
        sp.variance(partial(sp.random_walk_modules_spatial, sigma=SIGMA, module_length=L_MOD), om)
    )
    np.testing.assert_allclose(v_sp, q, rtol=1e-6)


def test_temporal_array_returning_callable():
    def stacked(omega_s):
        return jnp.stack([sp.german(omega_s), sp.german(omega_s, level="high")])

    w = jnp.linspace(0.1, 30.0, 7)
    out = sp.temporal(stacked, w, 25.0)
    assert out.shape == (2, 7)
    np.testing.assert_allclose(
        np.asarray(out[1]), np.asarray(sp.german(w / 25.0, level="high")) / 25.0, rtol=1e-15
    )
    np.testing.assert_allclose(
        np.asarray(sp.variance(out, w)), [float(sp.variance(r, w)) for r in out], rtol=1e-15
    )


# Conversions -----------------------------------------------------------------------------------


def test_conversions_round_trip():
    g = np.random.default_rng(0).lognormal(-10, 4, 10001)
    pairs = (
        (sp.spatial_per_cycle, sp.spatial_per_rad),
        (sp.temporal_to_per_hz, sp.per_hz_to_temporal),
        (sp.one_sided_to_ga_phi, sp.ga_phi_to_one_sided),
    )
    for fwd, inv in pairs:
        # exact to floating-point rounding (≤ 1 ulp; a factor 2π is not a power of 2)
        np.testing.assert_array_max_ulp(np.asarray(inv(fwd(g))), g, maxulp=1)
        np.testing.assert_array_max_ulp(np.asarray(fwd(inv(g))), g, maxulp=1)
        np.testing.assert_allclose(np.asarray(fwd(g)), 2 * np.pi * g, rtol=1e-15)


def test_conversions_preserve_variance():
    # per cycle/m: ∫ G_n dn over [a/2π, b/2π] = ∫ G_Ω dΩ over [a, b]
    om = _geom(0.02, 4.0)
    g_om = sp.german(om)
    v = float(sp.variance(g_om, om))
    n = om / (2 * np.pi)
    np.testing.assert_allclose(float(sp.variance(sp.spatial_per_cycle(g_om), n)), v, rtol=1e-12)
    # per Hz: ∫ G_f df = ∫ G_ω dω
    w = _geom(0.5, 60.0)
    g_w = sp.random_walk_modules(w, SPEED, SIGMA, L_MOD)
    v_w = float(sp.variance(g_w, w))
    f_hz = w / (2 * np.pi)
    np.testing.assert_allclose(
        float(sp.variance(sp.temporal_to_per_hz(g_w), f_hz)), v_w, rtol=1e-12
    )
    # GA φ: (1/2π) ∫ φ dω = ∫ G dω
    np.testing.assert_allclose(
        float(sp.variance(sp.one_sided_to_ga_phi(g_w), w)) / (2 * np.pi), v_w, rtol=1e-12
    )


# Pad averaging ---------------------------------------------------------------------------------


def test_pad_averaging():
    assert float(sp.pad_averaging(0.0, SPEED, L_PAD)) == 1.0
    d0 = float(jax.grad(sp.pad_averaging)(0.0, SPEED, L_PAD))
    assert np.isfinite(d0) and abs(d0) < 1e-12
    d2 = float(jax.grad(jax.grad(sp.pad_averaging))(0.0, SPEED, L_PAD))
    # P ≈ 1 − x²/12 ⇒ d²P/dω² = −(Lp/V)²/6
    np.testing.assert_allclose(d2, -((L_PAD / SPEED) ** 2) / 6, rtol=1e-10)
    # zeros at ωLp/V = 2πn
    nn = np.arange(1, 6)
    zeros = np.asarray(sp.pad_averaging(2 * np.pi * nn * SPEED / L_PAD, SPEED, L_PAD))
    assert np.all(np.abs(zeros) < 1e-25)
    # matches 2(1 − cos x)/x² away from 0
    w = np.array([0.01, 0.3, 1.7, 12.0, 40.0, 123.0])
    np.testing.assert_allclose(
        np.asarray(sp.pad_averaging(w, SPEED, L_PAD)), pad_np(w, SPEED, L_PAD), rtol=1e-9
    )
    # gradient w.r.t. pad_length vs finite difference
    wq = 9.0
    g = float(jax.grad(sp.pad_averaging, argnums=2)(wq, SPEED, L_PAD))
    h = 1e-6
    fd = (pad_np(wq, SPEED, L_PAD + h) - pad_np(wq, SPEED, L_PAD - h)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-6)


# jit / vmap / grad -----------------------------------------------------------------------------


def test_jit_vmap_grad():
    w = jnp.linspace(0.2, 80.0, 11)
    f = jax.jit(partial(sp.random_walk_modules, convention="ga_phi"))
    np.testing.assert_allclose(
        np.asarray(f(w, SPEED, SIGMA, L_MOD)),
        np.asarray(sp.random_walk_modules(w, SPEED, SIGMA, L_MOD, convention="ga_phi")),
        rtol=1e-12,
    )
    # traced speed/sigma pass the (skipped) checks
    speeds = jnp.array([5.0, 20.0, 44.4])
    out = jax.vmap(lambda V: sp.temporal(partial(sp.german, level="low"), w, V))(speeds)
    ref = np.stack(
        [np.asarray(sp.temporal(partial(sp.german, level="low"), w, float(V))) for V in speeds]
    )
    np.testing.assert_allclose(np.asarray(out), ref, rtol=1e-14)

    # grad w.r.t. sigma vs central finite difference (and the exact 2G/σ)
    wq = 3.3

    def g_of_sigma(s):
        return sp.random_walk_modules(wq, SPEED, s, L_MOD)

    d = float(jax.jit(jax.grad(g_of_sigma))(SIGMA))
    h = 1e-7
    fd = (
        rw_one_sided_np(wq, SPEED, SIGMA + h, L_MOD) - rw_one_sided_np(wq, SPEED, SIGMA - h, L_MOD)
    ) / (2 * h)
    np.testing.assert_allclose(d, fd, rtol=1e-6)
    np.testing.assert_allclose(d, 2 * float(g_of_sigma(SIGMA)) / SIGMA, rtol=1e-12)

    # grad of a band variance w.r.t. speed and module_length, under jit
    grid = _geom(0.5, 60.0, 2001)

    def band_var(V, L):
        psd = sp.random_walk_modules(grid, V, SIGMA, L) * sp.pad_averaging(grid, V, L_PAD)
        return sp.variance(psd, grid)

    gV, gL = jax.jit(jax.grad(band_var, argnums=(0, 1)))(SPEED, L_MOD)
    eps = 1e-5
    fdV = (band_var(SPEED + eps, L_MOD) - band_var(SPEED - eps, L_MOD)) / (2 * eps)
    fdL = (band_var(SPEED, L_MOD + eps) - band_var(SPEED, L_MOD - eps)) / (2 * eps)
    np.testing.assert_allclose(float(gV), float(fdV), rtol=1e-5)
    np.testing.assert_allclose(float(gL), float(fdL), rtol=1e-5)

    # fra/german/power_law are differentiable in Ω
    for fn in (partial(sp.fra, track_class=3), sp.german, partial(sp.power_law, A=A_GA)):
        gw = jax.vmap(jax.grad(fn))(w / SPEED)
        assert np.all(np.isfinite(np.asarray(gw))) and np.all(np.asarray(gw) < 0)


# Bad input -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: sp.temporal(sp.german, 1.0, 0.0), "speed"),
        (lambda: sp.temporal(sp.german, 1.0, -3.0), "speed"),
        (lambda: sp.random_walk_modules(1.0, 0.0, SIGMA, L_MOD), "speed"),
        (lambda: sp.pad_averaging(1.0, -1.0, L_PAD), "speed"),
        (lambda: sp.pad_averaging(1.0, SPEED, 0.0), "pad_length"),
        (lambda: sp.pad_averaging(1.0, SPEED, -3.6), "pad_length"),
        (lambda: sp.random_walk_modules(1.0, SPEED, 0.0, L_MOD), "sigma"),
        (lambda: sp.random_walk_modules(1.0, SPEED, -SIGMA, L_MOD), "sigma"),
        (lambda: sp.random_walk_modules_spatial(1.0, 0.0, L_MOD), "sigma"),
        (lambda: sp.random_walk_modules(1.0, SPEED, SIGMA, 0.0), "module_length"),
        (lambda: sp.random_walk_modules_spatial(1.0, SIGMA, -15.0), "module_length"),
        (lambda: sp.power_law(1.0, 0.0), "A"),
        (lambda: sp.power_law(1.0, -1e-6), "A"),
        (lambda: sp.fra(1.0, 0), "track_class"),
        (lambda: sp.fra(1.0, 7), "track_class"),
        (lambda: sp.fra(1.0, "3"), "track_class"),
        (lambda: sp.fra(1.0, True), "track_class"),
        (lambda: sp.german(1.0, level="medium"), "level"),
        (lambda: sp.german(1.0, direction="lateral"), "direction"),
        (
            lambda: sp.random_walk_modules(1.0, SPEED, SIGMA, L_MOD, convention="two_sided"),
            "convention",
        ),
        (lambda: sp.variance(jnp.ones(5), jnp.linspace(0.0, 1.0, 6)), "psd"),
        (lambda: sp.variance(jnp.ones(3), jnp.array([0.0, 2.0, 1.0])), "grid"),
        (lambda: sp.variance(jnp.ones(1), jnp.array([1.0])), "grid"),
    ],
)
def test_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_temporal_needs_callable():
    with pytest.raises(TypeError, match="spatial_psd"):
        sp.temporal(jnp.ones(3), jnp.ones(3), SPEED)
