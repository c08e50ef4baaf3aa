"""maglev_jax.lti against scipy.signal and python-control (independent references)."""

import control
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from maglev_jax import lti


def random_stable(seed, n=4, m=2, p=3):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    A = M - (np.max(np.real(np.linalg.eigvals(M))) + 0.5) * np.eye(n)
    return lti.StateSpace(
        A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m))
    )


OMEGA = np.geomspace(1e-2, 1e2, 57)


def test_shapes_validated_with_names():
    A, B, C = np.zeros((3, 3)), np.zeros((3, 1)), np.zeros((2, 3))
    with pytest.raises(ValueError, match="A must be square"):
        lti.StateSpace(np.zeros((3, 2)), B, C)
    with pytest.raises(ValueError, match="B has 2 rows"):
        lti.StateSpace(A, np.zeros((2, 1)), C)
    with pytest.raises(ValueError, match="C has 4 columns"):
        lti.StateSpace(A, B, np.zeros((2, 4)))
    with pytest.raises(ValueError, match="D must end in shape"):
        lti.StateSpace(A, B, C, np.zeros((1, 1)))
    with pytest.raises(ValueError, match="inputs has 2 names"):
        lti.StateSpace(A, B, C, inputs=("a", "b"))
    with pytest.raises(ValueError, match="unique"):
        lti.StateSpace(A, B, C, outputs=("y", "y"))


def test_select_by_name():
    sys = random_stable(0)
    sys = lti.StateSpace(sys.A, sys.B, sys.C, sys.D, inputs=("u", "w"), outputs=("a", "b", "c"))
    sub = sys["c", "w"]
    assert sub.outputs == ("c",) and sub.inputs == ("w",)
    H = lti.freqresp(sys, OMEGA)
    np.testing.assert_allclose(lti.freqresp(sub, OMEGA)[0, 0], H[2, 1], rtol=1e-12)
    sub2 = sys.select(outputs=("b", "a"))
    np.testing.assert_allclose(lti.freqresp(sub2, OMEGA)[:, :, 3], H[[1, 0], :, 3], rtol=1e-12)
    with pytest.raises(ValueError, match="unknown output 'zz'"):
        sys["zz"]


@pytest.mark.parametrize("method", ["solve", "modal", "auto"])
def test_freqresp_matches_python_control(method):
    sys = random_stable(1)
    ref = control.frequency_response(lti.to_control(sys), OMEGA)
    H = lti.freqresp(sys, OMEGA, method=method)
    assert H.shape == (3, 2, OMEGA.size)
    np.testing.assert_allclose(H, ref.complex, rtol=1e-10, atol=1e-12)


def test_freqresp_matches_scipy():
    sys = random_stable(2, m=1, p=1)
    _, h = scipy.signal.freqresp(
        scipy.signal.StateSpace(*(np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))), OMEGA
    )
    np.testing.assert_allclose(lti.freqresp(sys, OMEGA)[0, 0], h, rtol=1e-10)


def test_defective_matrix_exact_on_auto_and_refused_by_modal():
    # a Jordan block: the eigenvector matrix is singular, the modal path is meaningless; the
    # Hessenberg path (auto) needs no eigenvectors
    A = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]])
    sys = lti.StateSpace(A, np.ones((3, 1)), np.array([[1.0, 2.0, 3.0]]))
    ref = lti.freqresp(sys, OMEGA, method="solve")
    np.testing.assert_allclose(lti.freqresp(sys, OMEGA, method="auto"), ref, rtol=1e-10)
    # closed form: C (sI-A)^-1 B with s+1 = q: [1 2 3] [1/q+1/q^2+1/q^3, 1/q+1/q^2, 1/q]
    q = 1j * OMEGA + 1
    closed = (1 / q + 1 / q**2 + 1 / q**3) + 2 * (1 / q + 1 / q**2) + 3 / q
    np.testing.assert_allclose(ref[0, 0], closed, rtol=1e-12)

    @jax.jit
    def loss(a):
        s = lti.StateSpace(jnp.asarray(A).at[0, 1].set(a), sys.B, sys.C)
        return jnp.sum(jnp.abs(lti.freqresp(s, OMEGA)) ** 2)

    g = jax.grad(loss)(1.0)
    fd = (loss(1.0 + 1e-6) - loss(1.0 - 1e-6)) / 2e-6
    assert np.isfinite(g)
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    # an explicit modal request never returns the meaningless residue sum as a number
    with pytest.raises(Exception, match="too ill-conditioned"):
        jax.block_until_ready(lti.freqresp(sys, OMEGA, method="modal"))


def test_near_defective_auto_matches_solve_where_modal_degrades():
    # two eigenvalues d apart behind a random rotation: cond(V) ~ 2/d. The modal residue sum
    # loses accuracy like eps·cond(V) (and refuses past MODAL_COND_LIMIT); the Hessenberg path
    # does not depend on V at all.
    rng = np.random.default_rng(7)
    w = np.geomspace(100.0, 1000.0, 200)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    B, C = rng.normal(size=(4, 1)), rng.normal(size=(1, 4))
    for d in (1e-2, 1e-4, 1e-6, 1e-8):
        J = np.array([[-1.0, 1, 0, 0], [0, -1 - d, 1, 0], [0, 0, -3, 2], [0, 0, -2, -3]])
        sys = lti.StateSpace(Q @ J @ Q.T, B, C)
        ref = np.asarray(lti.freqresp(sys, w, method="solve"))
        H = np.asarray(lti.freqresp(sys, w))
        assert np.max(np.abs(H - ref) / np.abs(ref)) < 1e-10, d
        _, V = np.linalg.eig(np.asarray(sys.A))
        if np.linalg.cond(V) < lti.MODAL_COND_LIMIT:
            Hm = np.asarray(lti.freqresp(sys, w, method="modal"))
            assert np.max(np.abs(Hm - ref) / np.abs(ref)) < 1e-10, d
        else:
            with pytest.raises(Exception, match="too ill-conditioned"):
                jax.block_until_ready(lti.freqresp(sys, w, method="modal"))

        # and its gradient agrees with the solve path's (implicit differentiation of both)
        def loss(A, method):
            s = lti.StateSpace(A, B, C)
            return jnp.sum(jnp.abs(lti.freqresp(s, w[:20], method=method)) ** 2)

        ga, gs = (jax.grad(loss)(jnp.asarray(sys.A), m) for m in ("auto", "solve"))
        np.testing.assert_allclose(ga, gs, rtol=1e-8, atol=1e-12 * np.max(np.abs(gs)))


def test_batched_auto_exact_for_every_system():
    good = random_stable(3, m=1, p=1)
    A_bad = np.array([[-2.0, 1.0, 0, 0], [0, -2.0, 0, 0], [0, 0, -1.0, 0], [0, 0, 0, -3.0]])
    bad = lti.StateSpace(A_bad, good.B, good.C, good.D)
    batch = jax.tree.map(lambda a, b: jnp.stack([a, b]), good, bad)
    H = lti.freqresp(batch, OMEGA)
    np.testing.assert_allclose(H[0], lti.freqresp(good, OMEGA, method="solve"), rtol=1e-10)
    np.testing.assert_allclose(H[1], lti.freqresp(bad, OMEGA, method="solve"), rtol=1e-10)


@pytest.mark.parametrize("method", ["auto", "modal", "solve"])
def test_freqresp_gradient_matches_finite_differences(method):
    sys = random_stable(4)

    @jax.jit
    def loss(scale, w0):
        s = eqx.tree_at(lambda s: s.A, sys, sys.A * scale)
        H = lti.freqresp(s, jnp.array([0.3, 1.0, w0]), method=method)
        return jnp.sum(jnp.abs(H) ** 2) + jnp.sum(jnp.angle(H[0, 0]))

    g = jax.grad(loss, argnums=(0, 1))(1.1, 2.0)
    h = 1e-6
    fd0 = (loss(1.1 + h, 2.0) - loss(1.1 - h, 2.0)) / (2 * h)
    fd1 = (loss(1.1, 2.0 + h) - loss(1.1, 2.0 - h)) / (2 * h)
    np.testing.assert_allclose(g, (fd0, fd1), rtol=1e-6)

    @jax.jit
    def loss_bcd(B, C, D):
        return jnp.sum(
            jnp.real(lti.freqresp(lti.StateSpace(sys.A, B, C, D), OMEGA[:5], method=method)) ** 2
        )

    gB, gC, gD = jax.grad(loss_bcd, argnums=(0, 1, 2))(sys.B, sys.C, sys.D)
    e = jnp.zeros_like(sys.B).at[1, 0].set(h)
    np.testing.assert_allclose(
        gB[1, 0],
        (loss_bcd(sys.B + e, sys.C, sys.D) - loss_bcd(sys.B - e, sys.C, sys.D)) / (2 * h),
        rtol=1e-6,
    )
    e = jnp.zeros_like(sys.C).at[2, 3].set(h)
    np.testing.assert_allclose(
        gC[2, 3],
        (loss_bcd(sys.B, sys.C + e, sys.D) - loss_bcd(sys.B, sys.C - e, sys.D)) / (2 * h),
        rtol=1e-6,
    )
    assert np.all(np.isfinite(gD))


@pytest.mark.parametrize("method", ["zoh", "foh"])
def test_discretize_matches_scipy(method):
    sys = random_stable(5)
    mats = tuple(np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete(mats, 0.05, method=method)
    d = lti.discretize(sys, 0.05, method)
    for ours, ref in ((d.Ad, Ad), (d.Bd, Bd), (d.Cd, Cd), (d.Dd, Dd)):
        np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-13)


def test_lsim_matches_scipy_lsim():
    sys = random_stable(6, m=2, p=2)
    t = np.arange(400) * 0.02
    u = np.stack([np.sin(1.3 * t) + 0.1 * t, np.sign(np.sin(0.4 * t))], axis=1)
    x0 = np.array([0.1, -0.2, 0.3, 0.0])
    mats = tuple(np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    _, y_ref, _ = scipy.signal.lsim(mats, u, t, X0=x0)
    y = lti.lsim(sys, u, 0.02, x0)
    np.testing.assert_allclose(y, y_ref, rtol=1e-8, atol=1e-10)
    yz = lti.lsim(sys, u, 0.02, x0, method="zoh")
    _, y_zoh, _ = scipy.signal.lsim(mats, u, t, X0=x0, interp=False)
    np.testing.assert_allclose(yz, y_zoh, rtol=1e-8, atol=1e-10)


def test_lsim_bad_shapes():
    sys = random_stable(7, m=2)
    with pytest.raises(ValueError, match="u must be shaped"):
        lti.lsim(sys, np.zeros((10, 3)), 0.1)
    with pytest.raises(ValueError, match="dt"):
        lti.lsim(sys, np.zeros((10, 2)), 0.0)
    with pytest.raises(ValueError, match="x0"):
        lti.lsim(sys, np.zeros((10, 2)), 0.1, np.zeros(2))


def test_poles_stability_and_control_roundtrip():
    sys = random_stable(8)
    np.testing.assert_allclose(
        np.sort_complex(np.asarray(lti.poles(sys))),
        np.sort_complex(control.poles(lti.to_control(sys))),
        rtol=1e-10,
    )
    assert bool(lti.is_stable(sys))
    unstable = lti.StateSpace(-sys.A, sys.B, sys.C, sys.D)
    assert not bool(lti.is_stable(unstable))
    c = lti.to_control(lti.StateSpace(sys.A, sys.B, sys.C, sys.D, inputs=("r", "s")))
    assert c.input_labels == ["r", "s"]


def test_freqresp_with_rate_is_derivative_input():
    # y = x, x' = -x + u + 0.5 u'  is equivalent to H(s) = (1 + 0.5 s)/(s + 1)
    sys = lti.StateSpace([[-1.0]], [[1.0, 0.5]], [[1.0]], inputs=("r", "rdot"))
    H = lti.freqresp_with_rate(sys, OMEGA, "r", "rdot")
    s = 1j * OMEGA
    assert H.shape == (1, 1, OMEGA.size)
    np.testing.assert_allclose(H[0, 0], (1 + 0.5 * s) / (s + 1), rtol=1e-12)


def test_freqresp_jit_and_vmap_over_designs_equals_loop():
    systems = [random_stable(10 + i) for i in range(4)]
    batch = jax.tree.map(lambda *xs: jnp.stack(xs), *systems)
    H = jax.jit(lti.freqresp)(batch, OMEGA)
    for i, s in enumerate(systems):
        np.testing.assert_allclose(H[i], lti.freqresp(s, OMEGA, method="solve"), rtol=1e-10)


def test_discretize_stiff_system_is_finite_and_matches_scipy():
    # |A dt| ~ 1e6: beyond JAX's default scaling-and-squaring bound, which would give NaN
    A = np.array([[-9e7, 1.0], [0.0, -1.0]])
    sys = lti.StateSpace(A, np.array([[1.0], [1.0]]), np.eye(2))
    mats = tuple(np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    for method in ("zoh", "foh"):
        Ad, Bd, *_ = scipy.signal.cont2discrete(mats, 0.01, method=method)
        d = lti.discretize(sys, 0.01, method)
        assert np.all(np.isfinite(d.Ad)) and np.all(np.isfinite(d.Bd))
        np.testing.assert_allclose(d.Ad, Ad, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(d.Bd, Bd, rtol=1e-9, atol=1e-15)


def test_discretize_badly_scaled_matches_scaled_reference():
    """Entries spanning 1e-6 to 1e10 (a pneumatic-actuator closed loop in Pa and m): the
    exponential is taken on the balanced matrix. Reference: scipy on the same system in rescaled
    state coordinates x = T x̃ (mapped back), where scipy's own expm is well conditioned."""
    rng = np.random.default_rng(3)
    T = np.diag([1.0, 1.0, 1e-9, 1e8])
    At = rng.normal(size=(4, 4)) - 3.0 * np.eye(4)
    Bt = rng.normal(size=(4, 1))
    A, B = T @ At @ np.linalg.inv(T), T @ Bt
    sys = lti.StateSpace(A, B, np.eye(4))
    Adt, Bdt, *_ = scipy.signal.cont2discrete((At, Bt, np.eye(4), np.zeros((4, 1))), 0.05)
    d = lti.discretize(sys, 0.05)
    Tinv = np.linalg.inv(T)
    np.testing.assert_allclose(Tinv @ np.asarray(d.Ad) @ T, Adt, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Tinv @ np.asarray(d.Bd), Bdt, rtol=1e-9, atol=1e-12)


def _step_like_responses():
    t = np.linspace(0.0, 12.0, 2401)
    out = []
    for zeta in (0.1, 0.5, 1.2):
        out.append(control.step_response(control.tf([4.0], [1.0, 4 * zeta, 4.0]), t).y[0, 0])
    # non-minimum phase (undershoot), a negative final value, an unsettled record
    out.append(control.step_response(control.tf([-1.0, 2.0], [1.0, 2.0, 2.0]), t).y[0, 0])
    out.append(-out[1])
    out.append(control.step_response(control.tf([1.0], [1.0, 0.02, 1.0]), t).y[0, 0])
    return t, np.stack(out), np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0])


def test_step_info_matches_python_control():
    t, Y, yf = _step_like_responses()
    got = jax.jit(lti.step_info)(t, Y, yf)
    keys = {
        "rise_time_s": "RiseTime",
        "settling_time_s": "SettlingTime",
        "overshoot_pct": "Overshoot",
        "undershoot_pct": "Undershoot",
        "peak": "Peak",
        "peak_time_s": "PeakTime",
    }
    for i in range(len(Y)):
        ref = control.step_info(Y[i], T=t, yfinal=yf[i])
        for ours, theirs in keys.items():
            np.testing.assert_allclose(got[ours][i], ref[theirs], rtol=1e-12, err_msg=ours)
    assert np.isnan(got["settling_time_s"][-1])  # the lightly damped record never settles
    assert got["undershoot_pct"][3] > 1.0 and got["overshoot_pct"][2] == 0.0


def test_step_info_bad_input():
    t, Y, yf = _step_like_responses()
    with pytest.raises(ValueError, match="yfinal"):
        lti.step_info(t, Y[0], 0.0)
    with pytest.raises(ValueError, match="settling_threshold"):
        lti.step_info(t, Y[0], 1.0, settling_threshold=1.5)
    with pytest.raises(ValueError, match="rise_limits"):
        lti.step_info(t, Y[0], 1.0, rise_limits=(0.9, 0.1))
    with pytest.raises(ValueError, match="y must"):
        lti.step_info(t, Y[0, :-1], 1.0)


def test_characteristic_polynomial_and_hurwitz():
    for seed in range(5):
        A = np.random.default_rng(seed).normal(size=(4, 4))
        c = np.asarray(lti.characteristic_polynomial(A))
        np.testing.assert_allclose(c, np.poly(A), rtol=1e-10, atol=1e-12)
        minors, stable = lti.hurwitz(c)
        assert bool(stable) == bool(np.all(np.linalg.eigvals(A).real < 0))
    # the cubic's textbook conditions, s^3 + 2 s^2 + 3 s + k: stable iff 0 < k < 6
    for k, want in ((1.0, True), (5.9, True), (6.1, False), (-1.0, False)):
        m, st = lti.hurwitz(np.array([1.0, 2.0, 3.0, k]))
        np.testing.assert_allclose(m[:2], [2.0, 6.0 - k])
        assert bool(st) is want
    with pytest.raises(ValueError, match="square"):
        lti.characteristic_polynomial(np.ones((2, 3)))
    with pytest.raises(ValueError, match="leading"):
        lti.hurwitz(np.array([-1.0, 2.0]))


class _Osc(eqx.Module):
    k: jax.Array
    c: jax.Array
    force: jax.Array


def _osc_field(t, y, p):
    x, v = y
    return jnp.stack([v, -p.k * x - p.c * v**3 + p.force - 0.5 * jnp.sin(x) ** 2])


def test_linearize_matches_finite_differences():
    p = _Osc(jnp.asarray(4.0), jnp.asarray(0.3), jnp.asarray(1.0))
    y0 = np.array([0.2, -0.4])
    sys = lti.linearize(_osc_field, y0, p, inputs=("force",), states=("x", "v"),
                        outputs=lambda t, y, a: {"acc": _osc_field(t, y, a)[1]})  # fmt: skip
    h = 1e-6
    f0 = lambda y, F=1.0: np.asarray(_osc_field(0.0, y, _Osc(p.k, p.c, jnp.asarray(F))))  # noqa: E731
    A_fd = np.stack([(f0(y0 + h * e) - f0(y0 - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
    B_fd = (f0(y0, 1.0 + h) - f0(y0, 1.0 - h)) / (2 * h)
    np.testing.assert_allclose(sys.A, A_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(sys.B[:, 0], B_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(sys.C[0], A_fd[1], rtol=1e-7, atol=1e-9)
    assert sys.inputs == ("force",) and sys.outputs == ("acc",) and sys.states == ("x", "v")
    with pytest.raises(ValueError, match="no field"):
        lti.linearize(_osc_field, y0, p, inputs=("mass",))


# --------------------------------------------------------------------------------------------
# the runtime tier (docs/errors.md): traced bad values raise, never run on as numbers
# --------------------------------------------------------------------------------------------


def test_lsim_traced_nonpositive_dt_raises_at_run_time():
    sys = random_stable(9, m=1, p=1)
    u = np.ones((20, 1))
    run = jax.jit(lambda dt: lti.lsim(sys, u, dt))
    assert np.all(np.isfinite(run(0.01)))
    for dt in (0.0, -0.01, np.nan):
        with pytest.raises(Exception, match=r"dt must be finite and > 0"):
            jax.block_until_ready(run(dt))
    # under vmap one bad case is enough to refuse the batch (a backwards run is never returned)
    with pytest.raises(Exception, match=r"dt must be finite and > 0"):
        jax.block_until_ready(jax.vmap(run)(jnp.array([0.01, -0.01])))


def test_step_info_nan_final_value_is_nan_not_settled():
    t = np.linspace(0.0, 1.0, 101)
    y = 1.0 - np.exp(-10 * t)
    info = lti.step_info(t, y, 1.0)
    assert float(info["settling_time_s"]) > 0.3
    bad = jax.jit(lambda yf: lti.step_info(t, y, yf))(jnp.nan)
    assert all(np.isnan(float(v)) for v in bad.values()), bad
    # a response that blew up (NaN samples) has no step characteristics either
    y_nan = y.copy()
    y_nan[50:] = np.nan
    assert np.isnan(float(lti.step_info(t, y_nan, 1.0)["settling_time_s"]))
    assert np.isnan(float(jax.jit(lambda yf: lti.step_info(t, y, yf))(0.0)["overshoot_pct"]))


def test_empty_systems_and_inputs_are_named_errors():
    with pytest.raises(ValueError, match="no states"):
        lti.StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)))
    # an input-less system is legitimate (its poles), but has no frequency response
    autonomous = lti.StateSpace(-np.eye(2), np.zeros((2, 0)), np.ones((1, 2)))
    np.testing.assert_allclose(np.sort(np.real(lti.poles(autonomous))), [-1.0, -1.0])
    with pytest.raises(ValueError, match="at least one input and one output"):
        lti.freqresp(autonomous, OMEGA)
    sys = random_stable(10, m=1, p=1)
    with pytest.raises(ValueError, match="n_steps >= 1"):
        lti.lsim(sys, np.zeros((0, 1)), 0.1)
    with pytest.raises(ValueError, match="non-empty 1-D"):
        lti.freqresp(sys, np.array([]))


@pytest.mark.parametrize(
    "n, m, p, n_steps, block, method",
    [
        (4, 2, 3, 400, 7, "foh"),  # padded: 400 = 57·7 + 1
        (4, 2, 3, 399, 57, "zoh"),  # a divisor: no padding
        (3, 1, 1, 50, 64, "foh"),  # one block longer than the record
        (12, 2, 2, 300, 16, "foh"),  # n > 8: the state part as a product
    ],
)
def test_lsim_blocks_match_scipy_and_the_sample_by_sample_recurrence(
    n, m, p, n_steps, block, method
):
    sys = random_stable(20 + n, n=n, m=m, p=p)
    dt = 0.03
    t = np.arange(n_steps) * dt
    rng = np.random.default_rng(n_steps)
    u = np.cumsum(rng.normal(size=(n_steps, m)), axis=0) * 0.1
    x0 = rng.normal(size=n)
    mats = tuple(np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    _, y_ref, _ = scipy.signal.lsim(mats, u, t, X0=x0, interp=(method == "foh"))
    y = np.asarray(lti.lsim(sys, u, dt, x0, method=method, block=block))
    y1 = np.asarray(lti.lsim(sys, u, dt, x0, method=method, block=1))
    np.testing.assert_allclose(y, y_ref.reshape(n_steps, p), rtol=1e-8, atol=1e-10)
    scale = np.max(np.abs(y1))
    assert np.max(np.abs(y - y1)) < 1e-12 * scale


def test_lsim_blocks_gradient_and_vmap_over_designs_match_the_recurrence():
    sys0 = random_stable(3, n=4, m=1, p=1)
    u = jnp.asarray(np.sin(0.7 * np.arange(500) * 0.05))[:, None]

    def energy(a_scale, block):
        sys = eqx.tree_at(lambda s: s.A, sys0, sys0.A * a_scale)
        return jnp.sum(lti.lsim(sys, u, 0.05, block=block) ** 2)

    g_blocked = jax.grad(energy)(1.1, 25)
    g_steps = jax.grad(energy)(1.1, 1)
    np.testing.assert_allclose(g_blocked, g_steps, rtol=1e-11)
    h = 1e-6
    fd = (energy(1.1 + h, 25) - energy(1.1 - h, 25)) / (2 * h)
    np.testing.assert_allclose(g_blocked, fd, rtol=1e-6)
    scales = jnp.linspace(0.8, 1.3, 5)
    systems = jax.vmap(lambda a: eqx.tree_at(lambda s: s.A, sys0, sys0.A * a))(scales)
    y = jax.vmap(lambda s: lti.lsim(s, u, 0.05, block=25))(systems)
    for i, a in enumerate(np.asarray(scales)):
        one = eqx.tree_at(lambda s: s.A, sys0, sys0.A * a)
        np.testing.assert_allclose(y[i], lti.lsim(one, u, 0.05, block=1), rtol=1e-11, atol=1e-13)


def test_lsim_block_choice_and_errors():
    assert lti.lsim_block(4, 2, 1, 20_001) == 59  # 20 001 = 3·59·113: a divisor, no padding
    assert lti.lsim_block(4, 2, 1, 20_011) == 60  # a prime: the target, padded
    assert lti.lsim_block(4, 2, 1, 100) == 1  # shorter than two blocks: sample by sample
    assert 16 <= lti.lsim_block(40, 1, 1, 10**6) <= 128
    sys = random_stable(1, n=2, m=1, p=1)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="block must be an integer"):
            lti.lsim(sys, np.zeros((10, 1)), 0.1, block=bad)
