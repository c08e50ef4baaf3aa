r"""The state-space pytree :class:`StateSpace` (python-control's conventions) and its name
helpers; the rest of :mod:`maglev_jax.lti` builds on it."""

from __future__ import annotations

from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


def _names(kind: str, names: Sequence[str] | None, n: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{kind[0]}{i}" for i in range(n))
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    if not all(isinstance(s, str) for s in names):
        raise TypeError(f"{kind} names must be strings; got {names!r}")
    if len(names) != n:
        raise ValueError(f"{kind} has {len(names)} names {names!r} but the matrices have {n}")
    if len(set(names)) != n:
        raise ValueError(f"{kind} names must be unique; got {names!r}")
    return names


def _block_name(name) -> str | None:
    if name is None:
        return None
    if not isinstance(name, str) or not name or "." in name:
        raise ValueError(
            f"StateSpace: name must be a non-empty str without '.' (signals are addressed as "
            f"'name.signal'); got {name!r}"
        )
    return name


class StateSpace(eqx.Module):
    r"""A continuous-time state-space system :math:`\dot x = Ax + Bu,\ y = Cx + Du`, in
    python-control's conventions (``control.ss``; fields below). ``D=None`` means zeros; names
    default to ``u0, y0, x0, ...``.

    Shapes are checked at construction: a mismatch raises ``ValueError`` naming the matrix and the
    dimension. ``name`` (optional, static) names the block in :func:`~maglev_jax.lti.connect`.
    Select by name with ``sys["carbody_acc", "guideway"]`` (outputs, inputs; each a name,
    a sequence of names, or ``:``) or :meth:`select`.
    """

    A: jax.Array
    """State matrix ``(..., n, n)``: entry (i, j) in [x_i/(s·x_j)] ([1/s] for like units)."""
    B: jax.Array
    """Input matrix ``(..., n, m)``: entry (i, j) in [x_i/(s·u_j)]."""
    C: jax.Array
    """Output matrix ``(..., p, n)``: entry (i, j) in [y_i/x_j]."""
    D: jax.Array
    """Feedthrough ``(..., p, m)``: entry (i, j) in [y_i/u_j]."""
    inputs: tuple[str, ...] = eqx.field(static=True)
    """Input names (static structure)."""
    outputs: tuple[str, ...] = eqx.field(static=True)
    """Output names (static structure)."""
    states: tuple[str, ...] = eqx.field(static=True)
    """State names (static structure)."""
    name: str | None = eqx.field(static=True, default=None)
    """The block's name in an interconnection (static structure): :func:`maglev_jax.lti.connect`
    addresses its signals as ``"name.signal"`` and prefixes its states ``"name.state"``. ``None``
    (the default) gives it a positional name there (``"sys0"``, ``"sys1"``, ...)."""

    def __init__(self, A, B, C, D=None, *, inputs=None, outputs=None, states=None, name=None):
        A, B, C = (jnp.asarray(M) for M in (A, B, C))
        for label, M in (("A", A), ("B", B), ("C", C)):
            if M.ndim < 2:
                raise ValueError(f"StateSpace: {label} must be at least 2-D; got shape {M.shape}")
        n = A.shape[-1]
        if A.shape[-2] != n:
            raise ValueError(f"StateSpace: A must be square; got shape {A.shape}")
        if n == 0:
            raise ValueError(
                "StateSpace: A has no states (shape (0, 0)); a static gain needs no state-space "
                "model here — use D directly"
            )
        if B.shape[-2] != n:
            raise ValueError(
                f"StateSpace: B has {B.shape[-2]} rows (dimension -2) but A has {n} states"
            )
        if C.shape[-1] != n:
            raise ValueError(
                f"StateSpace: C has {C.shape[-1]} columns (dimension -1) but A has {n} states"
            )
        m, p = B.shape[-1], C.shape[-2]
        if D is None:
            D = jnp.zeros(jnp.broadcast_shapes(B.shape[:-2], C.shape[:-2]) + (p, m), A.dtype)
        D = jnp.asarray(D)
        if D.ndim < 2 or D.shape[-2:] != (p, m):
            raise ValueError(
                f"StateSpace: D must end in shape ({p}, {m}) = (outputs of C, inputs of B); "
                f"got {D.shape}"
            )
        dtype = jnp.result_type(A, B, C, D, float)
        self.A, self.B, self.C, self.D = (M.astype(dtype) for M in (A, B, C, D))
        self.inputs = _names("inputs", inputs, m)
        self.outputs = _names("outputs", outputs, p)
        self.states = _names("states", states, n)
        self.name = _block_name(name)

    @property
    def n_states(self) -> int:
        return self.A.shape[-1]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[-1]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[-2]

    def _index(self, kind: str, which) -> tuple[list[int], tuple[str, ...]]:
        names = self.outputs if kind == "outputs" else self.inputs
        if which is None or (isinstance(which, slice) and which == slice(None)):
            return list(range(len(names))), names
        if isinstance(which, str):
            which = (which,)
        idx = []
        for w in which:
            if w not in names:
                raise ValueError(f"unknown {kind[:-1]} {w!r}; this system has {names!r}")
            idx.append(names.index(w))
        return idx, tuple(names[i] for i in idx)

    def select(self, outputs=None, inputs=None) -> StateSpace:
        """The subsystem from the named ``inputs`` to the named ``outputs`` (``None``: all)."""
        oi, on = self._index("outputs", outputs)
        ii, inn = self._index("inputs", inputs)
        oi, ii = np.asarray(oi), np.asarray(ii)
        return StateSpace(
            self.A,
            self.B[..., :, ii],
            self.C[..., oi, :],
            self.D[..., oi[:, None], ii[None, :]],
            inputs=inn,
            outputs=on,
            states=self.states,
            name=self.name,
        )

    def __getitem__(self, key) -> StateSpace:
        if isinstance(key, tuple) and len(key) == 2:
            return self.select(outputs=key[0], inputs=key[1])
        return self.select(outputs=key)
