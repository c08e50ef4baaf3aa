"""lti's interconnection blocks (feedback, series, parallel, connect) against python-control, and
linearize on the model contract's args (drives.Args) against hand-derived matrices."""

import control
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from maglev_jax import drives, lti
from maglev_jax._checks import as_float
from maglev_jax._params import ParamModule

SEEDS = (0, 3)  # n = 2 and 5 states where a test sizes by seed (the smallest and largest)


def _random_pair(seed, n1, n2):
    """Two random stable MIMO systems (2 in / 2 out, D full: the algebraic loop is exercised),
    as maglev_jax and python-control systems."""
    rng = np.random.default_rng(seed)
    out = []
    for k, n in enumerate((n1, n2)):
        M = rng.normal(size=(n, n))
        A = M - (np.max(np.linalg.eigvals(M).real) + 0.5 + rng.uniform()) * np.eye(n)
        B, C, D = rng.normal(size=(n, 2)), rng.normal(size=(2, n)), 0.5 * rng.normal(size=(2, 2))
        ours = lti.StateSpace(A, B, C, D, name=f"G{k + 1}")
        out.append((ours, control.ss(A, B, C, D)))
    return out


def _omega(seed):
    return np.sort(10.0 ** np.random.default_rng(100 + seed).uniform(-2, 2, size=7))


def _assert_same_response(ours, ref, omega, rtol=1e-12):
    H = np.asarray(lti.freqresp(ours, omega))
    R = np.asarray(ref.frequency_response(omega).complex).reshape(H.shape)
    # relative to each entry's magnitude, floored at the response's scale (an entry that is
    # zero by structure would otherwise ask for an exact zero)
    scale = np.maximum(np.abs(R), 1e-3 * np.max(np.abs(R)))
    assert np.max(np.abs(H - R) / scale) < rtol


def _assert_same_matrices(ours, ref, rtol=1e-12):
    for name in "ABCD":
        got, want = np.asarray(getattr(ours, name)), np.asarray(getattr(ref, name))
        np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * np.max(np.abs(want)))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("sign", (-1, 1))
def test_feedback_dynamic_matches_python_control(seed, sign):
    n1, n2 = 2 + seed % 4, 5 - seed % 4
    (G1, c1), (G2, c2) = _random_pair(seed, n1, n2)
    ours, ref = lti.feedback(G1, G2, sign=sign), control.feedback(c1, c2, sign=sign)
    _assert_same_response(ours, ref, _omega(seed))
    _assert_same_matrices(ours, ref)  # python-control orders the states sys1 then sys2, as here
    assert ours.inputs == G1.inputs and ours.outputs == G1.outputs
    assert ours.states == tuple(f"G1.{s}" for s in G1.states) + tuple(f"G2.{s}" for s in G2.states)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("sign", (-1, 1))
def test_feedback_static_gain_and_unity_match_python_control(seed, sign):
    (G1, c1), _ = _random_pair(seed, 2 + seed, 2)
    K = np.random.default_rng(50 + seed).normal(size=(2, 2))
    _assert_same_response(lti.feedback(G1, K, sign=sign), control.feedback(c1, K, sign=sign),
                          _omega(seed))  # fmt: skip
    _assert_same_matrices(lti.feedback(G1, K, sign=sign), control.feedback(c1, K, sign=sign))
    eye = np.eye(2)
    _assert_same_response(lti.feedback(G1, sign=sign), control.feedback(c1, eye, sign=sign),
                          _omega(seed))  # fmt: skip
    _assert_same_response(lti.feedback(G1, 0.7, sign=sign),
                          control.feedback(c1, 0.7 * eye, sign=sign), _omega(seed))  # fmt: skip
    assert lti.feedback(G1, K).states == tuple(f"G1.{s}" for s in G1.states)


@pytest.mark.parametrize("seed", SEEDS)
def test_series_and_parallel_match_python_control(seed):
    (G1, c1), (G2, c2) = _random_pair(seed, 2 + seed % 4, 3)
    s = lti.series(G1, G2)
    _assert_same_response(s, control.series(c1, c2), _omega(seed))
    _assert_same_response(s, c2 * c1, _omega(seed))  # series(G1, G2) is G2·G1
    _assert_same_matrices(s, control.series(c1, c2))
    _assert_same_response(lti.parallel(G1, G2), control.parallel(c1, c2), _omega(seed))
    _assert_same_response(lti.series(G1, G2, G1), control.series(c1, c2, c1), _omega(seed))
    _assert_same_response(lti.parallel(G1, G2, G2), control.parallel(c1, c2, c2), _omega(seed))
    assert s.inputs == G1.inputs and s.outputs == G2.outputs
    # the same block twice: its states are told apart by position
    assert lti.series(G1, G1).states[0] == f"G1[0].{G1.states[0]}"


def _named_blocks(seed):
    """Controller C (e -> u), plant P (u -> y, strictly proper), sensor F (y -> m), 2 channels
    each, with python-control's signal names (``e[0]``, ...)."""
    rng = np.random.default_rng(200 + seed)
    blocks = []
    for k, (name, i, o) in enumerate((("C", "e", "u"), ("P", "u", "y"), ("F", "y", "m"))):
        n = 2 + (seed + k) % 4
        M = rng.normal(size=(n, n))
        A = M - (np.max(np.linalg.eigvals(M).real) + 0.5) * np.eye(n)
        B, Cm, D = rng.normal(size=(n, 2)), rng.normal(size=(2, n)), 0.5 * rng.normal(size=(2, 2))
        D = 0.0 * D if name == "P" else D  # python-control's interconnect refuses D-loops
        ins, outs = [f"{i}[{j}]" for j in range(2)], [f"{o}[{j}]" for j in range(2)]
        ours = lti.StateSpace(A, B, Cm, D, inputs=ins, outputs=outs, name=name)
        ref = control.ss(A, B, Cm, D, inputs=ins, outputs=outs, name=name)
        blocks.append((ours, ref))
    return blocks


@pytest.mark.parametrize("seed", SEEDS)
def test_connect_three_blocks_with_summing_junction(seed):
    (C, cC), (P, cP), (F, cF) = _named_blocks(seed)
    junction = control.summing_junction(inputs=["r", "-m"], output="e", dimension=2)
    ref = control.interconnect([cC, cP, cF, junction], inplist=["r[0]", "r[1]"],
                               outlist=["y[0]", "y[1]"])  # fmt: skip
    # the junction as connections: e = r − m (r the external input added to C.e)
    ours = lti.connect(
        [C, P, F],
        connections=[["C.e[0]", "-F.m[0]"], ["C.e[1]", "-F.m[1]"], ["P.u[0]", "C.u[0]"],
                     ["P.u[1]", "C.u[1]"], ["F.y[0]", "P.y[0]"], ["F.y[1]", "P.y[1]"]],
        inplist=["C.e[0]", "C.e[1]"],
        outlist=["P.y[0]", "P.y[1]"],
        inputs=["r[0]", "r[1]"],
        outputs=["y[0]", "y[1]"],
    )  # fmt: skip
    _assert_same_response(ours, ref, _omega(seed))
    assert ours.inputs == ("r[0]", "r[1]") and ours.outputs == ("y[0]", "y[1]")
    assert ours.states[0] == f"C.{C.states[0]}" and len(ours.states) == sum(
        b.n_states for b in (C, P, F)
    )
    # the implicit (same-name) connections: C.u -> P.u, P.y -> F.y; outputs picked and negated
    cascade = lti.connect([C, P, F], inplist=["e[0]", "e[1]"], outlist=["y[0]", "-m[1]"])
    open_ref = control.interconnect([cC, cP, cF], inplist=["e[0]", "e[1]"],
                                    outlist=["y[0]", "y[1]", "m[0]", "m[1]"])  # fmt: skip
    Ho = np.asarray(open_ref.frequency_response(_omega(seed)).complex)
    np.testing.assert_allclose(lti.freqresp(cascade, _omega(seed)),
                               Ho[[0, 3]] * np.array([1.0, -1.0])[:, None, None], rtol=1e-12)
    # a bare-named summing output list: y[0] + m[0]
    summed = lti.connect([C, P, F], inplist=[["e[0]", "e[1]"]], outlist=[["y[0]", "m[0]"]])
    Hs = np.asarray(lti.freqresp(summed, _omega(seed)))[0, 0]
    np.testing.assert_allclose(Hs, Ho[0, 0] + Ho[0, 1] + Ho[2, 0] + Ho[2, 1], rtol=1e-12)


def test_connect_default_lists_and_feedback_equivalence():
    (C, _), (P, _), (F, _) = _named_blocks(0)
    # F's output renamed to C's input: auto-connection closes a positive loop around C, P, F
    Fe = lti.StateSpace(F.A, F.B, F.C, F.D, inputs=F.inputs, outputs=("e[0]", "e[1]"), name="F")
    closed = lti.connect([C, P, Fe], inplist=["C.e[0]", "C.e[1]"], outlist=["y[0]", "y[1]"])
    want = lti.feedback(lti.series(C, P), Fe, sign=+1)
    w = _omega(1)
    np.testing.assert_allclose(lti.freqresp(closed, w), lti.freqresp(want, w), rtol=1e-12)
    # defaults: the unfed inputs in, every output out, bare names where unique
    open_ = lti.connect([C, P, F])
    assert open_.inputs == ("e[0]", "e[1]")
    assert open_.outputs == ("u[0]", "u[1]", "y[0]", "y[1]", "m[0]", "m[1]")


def test_blocks_jit_vmap_and_batched_systems():
    (G1, _), (G2, _) = _random_pair(7, 3, 2)
    w = _omega(0)
    gains = jnp.linspace(0.1, 1.0, 4)

    def closed(g):
        return lti.freqresp(lti.feedback(G1, g * G2.D, sign=-1), w)

    batched = jax.jit(jax.vmap(closed))(gains)
    looped = jnp.stack([closed(g) for g in gains])
    np.testing.assert_allclose(batched, looped, rtol=1e-12, atol=1e-14)
    # a StateSpace with a leading batch axis goes through as one batch
    Gb = lti.StateSpace(jnp.stack([G1.A, 2 * G1.A]), G1.B, G1.C, G1.D)
    fb = lti.feedback(Gb, G2)
    for k, s in enumerate((1.0, 2.0)):
        one = lti.feedback(lti.StateSpace(s * G1.A, G1.B, G1.C, G1.D), G2)
        np.testing.assert_allclose(fb.A[k], one.A, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(fb.D[k], one.D, rtol=1e-14, atol=1e-14)


def test_gradient_through_feedback_matches_finite_differences():
    (G1, _), (G2, _) = _random_pair(3, 4, 3)
    w = jnp.asarray(_omega(3))

    def loss(theta):
        # theta scales the forward path's feedthrough and one entry of A (the loop solve and the
        # closed-loop A both depend on it) and sets a static output-feedback gain
        a, d, k = theta
        G = lti.StateSpace(G1.A.at[0, 0].add(a), G1.B, G1.C, d * G1.D)
        inner = lti.feedback(G, k * jnp.eye(2))
        H = lti.freqresp(lti.feedback(inner, G2), w)
        return jnp.sum(jnp.abs(H) ** 2)

    theta = jnp.asarray([0.1, 0.8, 0.3])
    g = jax.grad(loss)(theta)
    h = 1e-6
    fd = np.array([(loss(theta + h * e) - loss(theta - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(g, fd, rtol=1e-6)


def test_algebraic_loop_singular_is_an_error():
    A, B, C = -np.eye(2), np.eye(2), np.eye(2)
    G = lti.StateSpace(A, B, C, np.eye(2), name="G")
    with pytest.raises(ValueError, match="algebraic loop.*I − sign·K·D1"):
        lti.feedback(G, sign=+1)  # I − D = 0
    with pytest.raises(ValueError, match="algebraic loop.*I − sign·D2·D1"):
        lti.feedback(G, lti.StateSpace(A, B, C, np.eye(2)), sign=+1)
    with pytest.raises(ValueError, match="algebraic loop"):
        lti.connect([lti.StateSpace(A, B, C, np.eye(2), inputs=("a", "b"), outputs=("a", "c"))],
                    inplist=["b"])  # fmt: skip
    # traced: a run-time error, never a number
    with pytest.raises(Exception, match="algebraic loop"):
        jax.block_until_ready(jax.jit(lambda K: lti.feedback(G, K, sign=+1).A)(jnp.eye(2)))
    # negative unity feedback around the same D is fine: (I + D) = 2I
    np.testing.assert_allclose(lti.feedback(G).D, 0.5 * np.eye(2))


def test_bad_inputs_are_named():
    (G1, _), (G2, _) = _random_pair(0, 2, 3)
    G13 = lti.StateSpace(G1.A, G1.B, np.ones((3, 2)))
    with pytest.raises(ValueError, match="sign must be"):
        lti.feedback(G1, G2, sign=2)
    with pytest.raises(ValueError, match="sys2 must have 3 inputs"):
        lti.feedback(G13, G2)
    with pytest.raises(ValueError, match="unity feedback"):
        lti.feedback(G13)
    with pytest.raises(ValueError, match=r"static gain sys2 must be shaped \(2, 3\)"):
        lti.feedback(G13, np.ones((3, 2)))
    with pytest.raises(TypeError, match="must be a maglev_jax.lti.StateSpace"):
        lti.series(G1, np.eye(2))
    with pytest.raises(ValueError, match="system 0 has 3 outputs but system 1 has 2 inputs"):
        lti.series(G13, G2)
    with pytest.raises(ValueError, match="system 1 has 2 inputs and 3 outputs"):
        lti.parallel(G1, G13)
    with pytest.raises(ValueError, match="at least one StateSpace"):
        lti.parallel()
    (C, _), (P, _), (F, _) = _named_blocks(0)
    with pytest.raises(ValueError, match="no block input named 'P.q'"):
        lti.connect([C, P, F], connections=[["P.q", "C.u[0]"]])
    with pytest.raises(ValueError, match="no block output named 'x'"):
        lti.connect([C, P, F], outlist=["x"])
    with pytest.raises(ValueError, match="block names must be unique"):
        lti.connect([C, C])
    with pytest.raises(ValueError, match="at least one output"):
        lti.connect([C, P], connections=[["P.u[0]"]])
    # P2 has an output u[0] as C has: the input u[0] could be fed by either
    P2 = lti.StateSpace(P.A, P.B, P.C, P.D, inputs=P.inputs, outputs=("y[0]", "u[0]"), name="P2")
    with pytest.raises(ValueError, match=r"'u\[0\]' could be fed by several outputs"):
        lti.connect([C, P2, F], inplist=["e[0]"])
    with pytest.raises(ValueError, match=r"'u\[0\]' is ambiguous \(C.u\[0\], P2.u\[0\]\)"):
        lti.connect([C, P2, F], connections=[["P2.u[1]", "C.u[1]"]], outlist=["u[0]"])
    with pytest.raises(ValueError, match="name must be a non-empty str without '.'"):
        lti.StateSpace(G1.A, G1.B, G1.C, name="a.b")


def test_statespace_docs_state_units():
    # the class is defined in lti._statespace (a private module tests/test_api.py skips): check
    # its docstring and fields with the same rules here
    from test_api import SOURCE, UNITS, module_field_docs, own_doc

    assert SOURCE.search(own_doc(lti.StateSpace))
    docs = module_field_docs(lti.StateSpace)
    assert set(docs) == {"A", "B", "C", "D", "inputs", "outputs", "states", "name"}
    assert all(UNITS.search(d) or "static" in d for d in docs.values()), docs


# --------------------------------------------------------------------------------------------
# linearize on drives.Args
# --------------------------------------------------------------------------------------------


class _MSDParams(ParamModule):
    mass: jax.Array = eqx.field(converter=as_float)
    stiffness: jax.Array = eqx.field(converter=as_float)
    damping: jax.Array = eqx.field(converter=as_float)
    thrust: jax.Array = eqx.field(converter=as_float)
    gains: jax.Array = eqx.field(converter=as_float, default=(1.0, 2.0))


class _Shaker(eqx.Module):
    amplitude: jax.Array
    omega: jax.Array


def _msd_field(t, y, args):
    """m ẍ = −k (x − x_b) − c (ẋ − ẋ_b) + F + a sin(Ω t), the base at the drive's x_b(t)."""
    p, drive, shaker = args
    x, v = y
    xb, vb = drive(t)
    f = p.thrust + shaker.amplitude * jnp.sin(shaker.omega * t)
    return jnp.stack([v, (-p.stiffness * (x - xb) - p.damping * (v - vb) + f) / p.mass])


def _msd_outputs(t, y, args):
    xb = args.drive.position(t)
    return {"spring_force": args.params.stiffness * (y[0] - xb), "acc": _msd_field(t, y, args)[1]}


def test_linearize_on_contract_args_matches_hand_derivation():
    m, k, c, F, a, Om, v, x0, t = 2.0, 50.0, 3.0, 4.0, 0.6, 7.0, 12.0, 0.3, 0.4
    args = drives.Args(_MSDParams(m, k, c, F), drives.ConstantSpeed(speed=v, start=x0),
                       _Shaker(jnp.asarray(a), jnp.asarray(Om)))  # fmt: skip
    inputs = ("drive.speed", "params.thrust", "excitation.amplitude", "drive.start")
    y0 = np.array([0.1, -0.2])
    sys = lti.linearize(_msd_field, y0, args, t=t, inputs=inputs, outputs=_msd_outputs,
                        states=("x", "v"))  # fmt: skip
    # x_b = start + speed·t, ẋ_b = speed: ∂/∂speed = (k t + c)/m, ∂/∂start = k/m
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    B = np.array([[0.0, 0.0, 0.0, 0.0], [(k * t + c) / m, 1 / m, np.sin(Om * t) / m, k / m]])
    C = np.array([[k, 0.0], A[1]])
    D = np.array([[-k * t, 0.0, 0.0, -k], B[1]])
    for got, want in ((sys.A, A), (sys.B, B), (sys.C, C), (sys.D, D)):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    assert sys.inputs == inputs and sys.outputs == ("spring_force", "acc")
    assert sys.states == ("x", "v")
    # differentiable in the operating point's parameters (jit, and grad through the paths)
    g = jax.grad(lambda s: lti.linearize(_msd_field, y0, args._replace(
        drive=drives.ConstantSpeed(speed=s, start=x0)), t=t, inputs=inputs).B[1, 0])(v)
    np.testing.assert_allclose(g, 0.0, atol=1e-14)  # B does not depend on the speed itself
    gk = jax.grad(lambda kk: lti.linearize(_msd_field, y0, args._replace(
        params=args.params.replace(stiffness=kk)), t=t, inputs=inputs).B[1, 0])(k)
    np.testing.assert_allclose(gk, t / m, rtol=1e-14)


def test_linearize_bad_paths_are_named():
    args = drives.Args(_MSDParams(2.0, 50.0, 3.0, 4.0), drives.ConstantSpeed(speed=1.0), None)
    y0 = np.zeros(2)
    with pytest.raises(ValueError, match="'drive.sped'.*no field 'sped'"):
        lti.linearize(_msd_field, y0, args, inputs=("drive.sped",))
    with pytest.raises(ValueError, match="'params.gains' must be a scalar"):
        lti.linearize(_msd_field, y0, args, inputs=("params.gains",))
    with pytest.raises(ValueError, match="'params' must end at a scalar array leaf"):
        lti.linearize(_msd_field, y0, args, inputs=("params",))
    with pytest.raises(ValueError, match="'excitation.amplitude'"):
        lti.linearize(_msd_field, y0, args, inputs=("excitation.amplitude",))
    with pytest.raises(ValueError, match="malformed"):
        lti.linearize(_msd_field, y0, args, inputs=("drive..speed",))
    with pytest.raises(TypeError, match="str path"):
        lti.linearize(_msd_field, y0, args, inputs=(3,))
