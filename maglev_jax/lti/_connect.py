r"""Interconnection of state-space blocks: :func:`feedback`, :func:`series`, :func:`parallel` and
:func:`connect` (python-control's ``feedback``, ``series``, ``parallel`` and ``interconnect``,
with their semantics and argument names where they fit).

Every block diagram here is one algebraic step. Stack the blocks' states
:math:`x = [x_1; \dots; x_N]`, inputs u and outputs y, so that :math:`\dot x = A x + B u`,
:math:`y = C x + D u` with block-diagonal A, B, C, D. The wiring is three constant matrices:
u = K y + E r (internal connections K, external inputs r through E) and z = F y (external
outputs). Then :math:`(I - DK)\,y = Cx + DEr`, and with :math:`M = (I - DK)^{-1}`

.. math::

    A_{cl} = A + BKMC,\quad B_{cl} = B(E + KMDE),\quad C_{cl} = FMC,\quad D_{cl} = FMDE.

:math:`I - DK` is singular exactly when the feedthrough loop has no unique solution (an
algebraic loop such as unity positive feedback around D = 1): a concrete singular matrix is a
``ValueError``; a traced one raises at run time (``equinox.error_if``; docs/errors.md).

Names: a block is named by its ``StateSpace.name`` (or ``"sys<i>"``, its position, when it has
none); the closed loop's states are ``"<block>.<state>"`` in block order.
"""

from __future__ import annotations

from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import is_concrete
from ._statespace import StateSpace

__all__ = ["feedback", "series", "parallel", "connect"]

#: ``I − D K`` counts as singular when its reciprocal condition number (smallest over largest
#: singular value) is below this: the loop solve's relative error, about eps/rcond, would then
#: exceed 1e-3 (fewer than three correct digits in the closed loop).
_RCOND_LIMIT = 1e3 * float(np.finfo(np.float64).eps)


def _check_blocks(systems, what: str) -> list[StateSpace]:
    systems = list(systems)
    if not systems:
        raise ValueError(f"{what}: needs at least one StateSpace")
    for i, s in enumerate(systems):
        if not isinstance(s, StateSpace):
            raise TypeError(f"{what}: system {i} must be a maglev_jax.lti.StateSpace; got {s!r}")
    return systems


def _labels(systems, what: str, *, unique: bool) -> list[str]:
    """Each block's name, ``"sys<i>"`` where it has none; duplicates are an error where the
    names address signals (``unique``), else made unique by their position (``"G[1]"``)."""
    labels = [s.name if s.name is not None else f"sys{i}" for i, s in enumerate(systems)]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup and unique:
        raise ValueError(
            f"{what}: block names must be unique (signals are addressed as 'block.signal'); "
            f"{dup!r} appear more than once: give the blocks distinct StateSpace(name=...)"
        )
    return [f"{x}[{i}]" if x in dup else x for i, x in enumerate(labels)]


def _block_diag(mats, batch, dtype):
    rows = sum(M.shape[-2] for M in mats)
    cols = sum(M.shape[-1] for M in mats)
    out = jnp.zeros(batch + (rows, cols), dtype)
    r = c = 0
    for M in mats:
        i, j = M.shape[-2:]
        if i and j:
            out = out.at[..., r : r + i, c : c + j].set(jnp.broadcast_to(M, batch + (i, j)))
        r, c = r + i, c + j
    return out


def _solve_loop(L, X, what: str, loop: str):
    """:math:`L^{-1} X` for the loop matrix ``L = I − D K``; a clear error where it is singular."""
    # only a test, not part of the result: no derivative through the SVD
    s = jnp.linalg.svd(jax.lax.stop_gradient(L), compute_uv=False)
    rcond = s[..., -1] / s[..., 0]
    msg = (
        f"{what}: algebraic loop: {loop} is singular (reciprocal condition number below "
        f"{_RCOND_LIMIT:.1e}): the feedthrough loop has no unique solution; change the sign, a "
        "D matrix, or break the loop with a state"
    )
    if is_concrete(rcond):
        if not np.all(np.asarray(rcond) > _RCOND_LIMIT):
            raise ValueError(msg)
    else:
        X = eqx.error_if(X, ~jnp.all(rcond > _RCOND_LIMIT), msg)
    return jnp.linalg.solve(L, X)


def _close(systems, labels, K, E, F, *, inputs, outputs, name, what, loop="I − D·K"):
    r"""The closed loop of the stacked ``systems`` wired by constant ``K`` (block inputs ←
    block outputs), ``E`` (block inputs ← external inputs) and ``F`` (external outputs ← block
    outputs); the module docstring has the equations."""
    dtype = jnp.result_type(*(M for s in systems for M in (s.A, s.B, s.C, s.D)))
    batch = jnp.broadcast_shapes(*(M.shape[:-2] for s in systems for M in (s.A, s.B, s.C, s.D)))
    A = _block_diag([s.A for s in systems], batch, dtype)
    B = _block_diag([s.B for s in systems], batch, dtype)
    C = _block_diag([s.C for s in systems], batch, dtype)
    D = _block_diag([s.D for s in systems], batch, dtype)
    K, E, F = (jnp.asarray(X, dtype) for X in (K, E, F))
    L = jnp.eye(D.shape[-2], dtype=dtype) - D @ K
    MC_MDE = _solve_loop(L, jnp.concatenate([C, D @ E], -1), what, loop)
    n = A.shape[-1]
    MC, MDE = MC_MDE[..., :n], MC_MDE[..., n:]
    states = tuple(f"{lab}.{x}" for lab, s in zip(labels, systems, strict=True) for x in s.states)
    return StateSpace(
        A + B @ K @ MC,
        B @ (E + K @ MDE),
        F @ MC,
        F @ MDE,
        inputs=inputs,
        outputs=outputs,
        states=states,
        name=name,
    )


def _offsets(sizes):
    return np.concatenate([[0], np.cumsum(sizes)]).astype(int)


def feedback(sys1: StateSpace, sys2=None, sign: int = -1, *, name: str | None = None) -> StateSpace:
    r"""The feedback loop of ``sys1`` (forward path) with ``sys2`` (return path), python-control's
    ``feedback(sys1, sys2, sign)``:

    .. math:: u_1 = r + \mathrm{sign}\cdot y_2,\quad u_2 = y_1,\quad \text{output } y_1 .

    Arguments:
        sys1: the forward path (m1 inputs, p1 outputs).
        sys2: the return path: a StateSpace with p1 inputs and m1 outputs, or a static gain
            matrix shaped ``(m1, p1)`` (a scalar means that times the identity), or ``None`` for
            unity feedback (the identity; needs m1 = p1). Units: [u1 unit / y1 unit].
        sign: −1 (negative feedback, the default) or +1.
        name: the closed loop's block name (``None``: none).

    Returns the closed loop from r (``sys1``'s input names) to y1 (``sys1``'s output names); its
    states are ``sys1``'s then ``sys2``'s, named ``"<block>.<state>"``. The algebraic loop is
    solved with :math:`(I - \mathrm{sign}\,D_2 D_1)^{-1}`; a singular one is a ``ValueError``
    (concrete) or a run-time error (traced).
    """
    (sys1,) = _check_blocks([sys1], "feedback")
    if sign not in (-1, 1):
        raise ValueError(f"feedback: sign must be -1 (negative) or +1 (positive); got {sign!r}")
    m1, p1 = sys1.n_inputs, sys1.n_outputs
    if isinstance(sys2, StateSpace):
        if (sys2.n_inputs, sys2.n_outputs) != (p1, m1):
            raise ValueError(
                f"feedback: sys2 must have {p1} inputs (the outputs of sys1) and {m1} outputs (the "
                f"inputs of sys1); got {sys2.n_inputs} inputs and {sys2.n_outputs} outputs"
            )
        systems = [sys1, sys2]
        labels = _labels(systems, "feedback", unique=False)
        # u = K y over [u1; u2] <- [y1; y2]
        K = np.zeros((m1 + p1, p1 + m1))
        K[:m1, p1:] = sign * np.eye(m1)
        K[m1:, :p1] = np.eye(p1)
        E = np.zeros((m1 + p1, m1))
        E[:m1] = np.eye(m1)
        F = np.zeros((p1, p1 + m1))
        F[:, :p1] = np.eye(p1)
        return _close(systems, labels, K, E, F, inputs=sys1.inputs, outputs=sys1.outputs,
                      name=name, what="feedback", loop="I − sign·D2·D1")  # fmt: skip
    if sys2 is None:
        if m1 != p1:
            raise ValueError(
                f"feedback: unity feedback (sys2=None) needs as many inputs as outputs; sys1 has "
                f"{m1} inputs and {p1} outputs: pass a gain matrix shaped ({m1}, {p1})"
            )
        gain = np.eye(m1)
    else:
        gain = jnp.asarray(sys2)
        if gain.ndim == 0:
            if m1 != p1:
                raise ValueError(
                    f"feedback: a scalar gain needs as many inputs as outputs; sys1 has {m1} "
                    f"inputs and {p1} outputs: pass a gain matrix shaped ({m1}, {p1})"
                )
            gain = gain * jnp.eye(m1, dtype=jnp.result_type(gain, float))
        elif gain.shape[-2:] != (m1, p1) or gain.ndim != 2:
            raise ValueError(
                f"feedback: a static gain sys2 must be shaped ({m1}, {p1}) = (inputs of sys1, "
                f"outputs of sys1); got {gain.shape}"
            )
    (label,) = _labels([sys1], "feedback", unique=False)
    # the gain enters K itself (it may be traced: differentiable in the gain)
    return _close([sys1], [label], sign * jnp.asarray(gain), np.eye(m1), np.eye(p1),
                  inputs=sys1.inputs, outputs=sys1.outputs, name=name, what="feedback",
                  loop="I − sign·K·D1")  # fmt: skip


def series(*systems: StateSpace, name: str | None = None) -> StateSpace:
    r"""Blocks in cascade, python-control's ``series``: ``series(G1, G2)`` is :math:`G_2 G_1`
    (u → G1 → G2 → y); each block's outputs feed the next block's inputs in order.

    Returns a system with the first block's input names and the last block's output names; its
    states are the blocks' in the order given, named ``"<block>.<state>"``. Units: those of the
    blocks (no physical units of its own).
    """
    systems = _check_blocks(systems, "series")
    for i in range(len(systems) - 1):
        a, b = systems[i], systems[i + 1]
        if a.n_outputs != b.n_inputs:
            raise ValueError(
                f"series: system {i} has {a.n_outputs} outputs but system {i + 1} has "
                f"{b.n_inputs} inputs"
            )
    labels = _labels(systems, "series", unique=False)
    mo = _offsets([s.n_inputs for s in systems])
    po = _offsets([s.n_outputs for s in systems])
    K = np.zeros((mo[-1], po[-1]))
    for i in range(len(systems) - 1):
        K[mo[i + 1] : mo[i + 2], po[i] : po[i + 1]] = np.eye(systems[i].n_outputs)
    E = np.zeros((mo[-1], systems[0].n_inputs))
    E[: mo[1]] = np.eye(systems[0].n_inputs)
    F = np.zeros((systems[-1].n_outputs, po[-1]))
    F[:, po[-2] :] = np.eye(systems[-1].n_outputs)
    return _close(systems, labels, K, E, F, inputs=systems[0].inputs,
                  outputs=systems[-1].outputs, name=name, what="series")  # fmt: skip


def parallel(*systems: StateSpace, name: str | None = None) -> StateSpace:
    r"""Blocks side by side on the same inputs, outputs summed, python-control's ``parallel``:
    :math:`G_1 + G_2 + \dots`. All blocks need the same numbers of inputs and outputs; the result
    has the first block's names, and its states are the blocks' in order, named
    ``"<block>.<state>"``. Units: those of the blocks (no physical units of its own).
    """
    systems = _check_blocks(systems, "parallel")
    m, p = systems[0].n_inputs, systems[0].n_outputs
    for i, s in enumerate(systems):
        if (s.n_inputs, s.n_outputs) != (m, p):
            raise ValueError(
                f"parallel: every system needs {m} inputs and {p} outputs (as system 0); system "
                f"{i} has {s.n_inputs} inputs and {s.n_outputs} outputs"
            )
    labels = _labels(systems, "parallel", unique=False)
    N = len(systems)
    K = np.zeros((N * m, N * p))
    E = np.tile(np.eye(m), (N, 1))
    F = np.tile(np.eye(p), (1, N))
    return _close(systems, labels, K, E, F, inputs=systems[0].inputs, outputs=systems[0].outputs,
                  name=name, what="parallel")  # fmt: skip


class _Signals:
    """The blocks' input or output signals, addressed ``"block.signal"`` or ``"signal"``."""

    def __init__(self, systems, labels, kind):
        self.kind = kind
        self.names = [
            (lab, sig)
            for lab, s in zip(labels, systems, strict=True)
            for sig in getattr(s, kind + "s")
        ]
        self.labels = set(labels)

    def resolve(self, spec: str, what: str, *, single: bool) -> list[int]:
        """Indices of the signals ``spec`` names: a qualified ``"block.signal"`` names one; a bare
        ``"signal"`` names every block's signal of that name (exactly one where ``single``)."""
        if not isinstance(spec, str) or not spec:
            raise TypeError(f"{what}: a signal must be a str 'block.signal' or 'signal'; got "
                            f"{spec!r}")  # fmt: skip
        head, _, tail = spec.partition(".")
        if tail and head in self.labels:
            hits = [i for i, (lab, sig) in enumerate(self.names) if (lab, sig) == (head, tail)]
        else:
            hits = [i for i, (_, sig) in enumerate(self.names) if sig == spec]
        if not hits:
            have = ", ".join(f"{lab}.{sig}" for lab, sig in self.names)
            raise ValueError(f"{what}: no block {self.kind} named {spec!r}; the blocks have: "
                             f"{have}")  # fmt: skip
        if single and len(hits) > 1:
            both = ", ".join(f"{self.names[i][0]}.{self.names[i][1]}" for i in hits)
            raise ValueError(
                f"{what}: the {self.kind} {spec!r} is ambiguous ({both}); qualify it as "
                "'block.signal'"
            )
        return hits

    def display(self, i: int, unique_bare: bool) -> str:
        lab, sig = self.names[i]
        return sig if unique_bare and sum(s == sig for _, s in self.names) == 1 else f"{lab}.{sig}"


def _signed(spec):
    if isinstance(spec, str) and spec.startswith("-"):
        return spec[1:], -1.0
    return spec, 1.0


def _as_list(entry):
    return [entry] if isinstance(entry, str) else list(entry)


def connect(
    systems: Sequence[StateSpace],
    connections=None,
    inplist=None,
    outlist=None,
    *,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    name: str | None = None,
) -> StateSpace:
    r"""Interconnect blocks on named signals, after python-control's ``interconnect``.

    Naming: a block is its ``StateSpace.name`` (``"sys<i>"`` by position where it has none; the
    names must be unique). A signal spec is ``"block.signal"`` (that block's input or output) or a
    bare ``"signal"`` (every block's input of that name; for an output, the one block output of
    that name, an error where several blocks have one). An output spec may start with ``"-"``
    (negated).

    Arguments:
        systems: the blocks.
        connections: ``None`` (default): every block input is fed by the block output of the same
            name, where there is one (python-control's implicit interconnection; two outputs of
            that name are an error). Otherwise a list of ``[input_spec, output_spec, ...]``: the
            input(s) named by the first spec receive the sum of the (optionally negated) outputs
            after it, e.g. ``["C.e", "-P.y"]``; only these connections are made.
        inplist: the external inputs. ``None``: every block input that no connection feeds, named
            by its bare signal name where that is unique among them, else ``"block.signal"``.
            Otherwise a list whose entries are an input spec or a list of specs (one external
            input feeding all of them; external inputs add to internal connections, so
            ``inplist=["C.e"]`` with ``connections=[["C.e", "-P.y"]]`` is the summing junction
            e = r − y).
        outlist: the external outputs. ``None``: every block output (named like ``inplist``'s
            default). Otherwise a list whose entries are an output spec (optionally ``"-"``) or a
            list of them (summed).
        inputs, outputs: names of the external inputs and outputs (default: the entries of
            ``inplist``/``outlist``, the first spec of a list entry).
        name: the closed loop's block name.

    Returns the interconnected StateSpace; its states are the blocks' in order, named
    ``"<block>.<state>"``. Units: those of the blocks' signals (no physical units of its own). The
    algebraic loop (feedthrough around a loop) is solved as in the module docstring; singular is
    a ``ValueError`` (concrete) or a run-time error (traced).
    """
    what = "connect"
    systems = _check_blocks(systems, what)
    labels = _labels(systems, what, unique=True)
    ins, outs = _Signals(systems, labels, "input"), _Signals(systems, labels, "output")
    m, p = len(ins.names), len(outs.names)
    K = np.zeros((m, p))
    if connections is None:
        for i, (_, sig) in enumerate(ins.names):
            src = [j for j, (_, o) in enumerate(outs.names) if o == sig]
            if len(src) > 1:
                both = ", ".join(f"{outs.names[j][0]}.{outs.names[j][1]}" for j in src)
                raise ValueError(
                    f"{what}: the input {sig!r} could be fed by several outputs ({both}); rename "
                    "them or pass connections=[['block.input', 'block.output'], ...]"
                )
            if src:
                K[i, src[0]] = 1.0
    else:
        for c in connections:
            c = _as_list(c)
            if len(c) < 2:
                raise ValueError(
                    f"{what}: each connection is [input_spec, output_spec, ...] with at least one "
                    f"output; got {c!r}"
                )
            dest = ins.resolve(c[0], f"{what}: connection {c!r}", single=False)
            for spec in c[1:]:
                spec, g = _signed(spec)
                (j,) = outs.resolve(spec, f"{what}: connection {c!r}", single=True)
                K[dest, j] += g
    fed = np.any(K != 0, axis=1)
    if inplist is None:
        free = [i for i in range(m) if not fed[i]]
        in_groups = [[i] for i in free]
        bare_ok = len({ins.names[i][1] for i in free}) == len(free)
        in_names = [ins.display(i, bare_ok) for i in free]
    else:
        in_groups, in_names = [], []
        for entry in inplist:
            specs = _as_list(entry)
            if not specs:
                raise ValueError(f"{what}: an inplist entry names no input; got {entry!r}")
            in_groups.append(sorted({i for s in specs for i in ins.resolve(s, f"{what}: inplist",
                                                                            single=False)}))
            in_names.append(specs[0])
    E = np.zeros((m, len(in_groups)))
    for k, grp in enumerate(in_groups):
        E[grp, k] = 1.0
    if outlist is None:
        F = np.eye(p)
        bare_ok = len({sig for _, sig in outs.names}) == p
        out_names = [outs.display(j, bare_ok) for j in range(p)]
    else:
        F = np.zeros((len(outlist), p))
        out_names = []
        for k, entry in enumerate(outlist):
            specs = _as_list(entry)
            if not specs:
                raise ValueError(f"{what}: an outlist entry names no output; got {entry!r}")
            for spec in specs:
                spec, g = _signed(spec)
                (j,) = outs.resolve(spec, f"{what}: outlist", single=True)
                F[k, j] += g
            out_names.append(specs[0])
    if not in_groups or F.shape[0] == 0:
        raise ValueError(
            f"{what}: the interconnection has {len(in_groups)} external inputs and {F.shape[0]} "
            "outputs; it needs at least one of each (pass inplist/outlist)"
        )
    return _close(systems, labels, K, E, F, inputs=inputs if inputs is not None else in_names,
                  outputs=outputs if outputs is not None else out_names, name=name,
                  what=what)  # fmt: skip
