r"""Analysis and interop: poles, stability, the characteristic polynomial and the Hurwitz test,
:func:`to_control` (python-control) and :func:`linearize` (Jacobian linearisation of a vector
field)."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import is_concrete
from .._paths import get_path, set_paths
from ._statespace import StateSpace


def poles(sys: StateSpace) -> jax.Array:
    """Eigenvalues of A [1/s], complex, shaped ``(..., n)`` (``jnp.linalg.eigvals``, JAX's numpy
    API; python-control's ``poles``)."""
    return jnp.linalg.eigvals(sys.A)


def is_stable(sys: StateSpace, margin=0.0) -> jax.Array:
    """True where every pole has real part < −margin [1/s] (asymptotic stability: A is Hurwitz),
    shaped like the batch axes."""
    return jnp.all(jnp.real(poles(sys)) < -margin, axis=-1)


def to_control(sys: StateSpace):
    """The same system as a ``control.StateSpace`` (python-control), names included. It adds
    no physical units of its own: the matrices keep the system's units."""
    try:
        import control
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "to_control needs python-control: pip install control "
            "(or install maglev_jax's test extra: pip install 'maglev_jax[test]')"
        ) from e
    if sys.A.ndim != 2:
        raise ValueError("to_control takes an unbatched StateSpace")
    return control.ss(
        np.asarray(sys.A),
        np.asarray(sys.B),
        np.asarray(sys.C),
        np.asarray(sys.D),
        inputs=list(sys.inputs),
        outputs=list(sys.outputs),
        states=list(sys.states),
    )


def linearize(
    vector_field,
    y0,
    args,
    *,
    t=0.0,
    inputs: Sequence[str] = (),
    outputs=None,
    states: Sequence[str] | None = None,
) -> StateSpace:
    r"""The Jacobian linearisation of ``ẏ = f(t, y, args)`` about ``y0`` (forward-mode,
    ``jax.jacfwd``): :math:`A = ∂f/∂y`, the columns of B are ∂f/∂u_j for each scalar u_j named in
    ``inputs``, and C, D are ∂outputs/∂y, ∂outputs/∂u when ``outputs(t, y, args) -> dict`` of
    scalars is given (C = I, the states, otherwise).

    Each name in ``inputs`` is a dotted path into ``args`` (:mod:`maglev_jax._paths`): into the
    model contract's ``drives.Args(params, drive, excitation)`` e.g. ``"params.thrust"``,
    ``"drive.speed"`` or ``"excitation.amplitude"``; for an ``args`` that is itself an
    ``equinox.Module`` of parameters, a bare field name (``"force"``) as before. The path must end
    at a scalar leaf; it becomes the input's name in the StateSpace. A path that does not exist,
    or ends at a non-scalar, is a ``ValueError`` naming it.

    ``y0`` need not be an equilibrium (f(y0) is not subtracted: the result describes deviations
    from the trajectory through y0 to first order only where f(y0) = 0 on the states kept).
    Units follow the model's: A (i, j) in [y_i/(s·y_j)], B in [y_i/(s·u_j)], C in [out_i/y_j],
    D in [out_i/u_j], ``t`` in [s].
    """
    if not callable(vector_field):
        raise TypeError(f"vector_field must be callable f(t, y, args); got {vector_field!r}")
    y0 = jnp.asarray(y0, dtype=jnp.result_type(float))
    if y0.ndim != 1:
        raise ValueError(f"y0 must be a 1-D state vector; got shape {y0.shape}")
    inputs = tuple(inputs)
    u0 = jnp.asarray([_scalar_input(args, p) for p in inputs], dtype=y0.dtype).reshape(len(inputs))

    def with_inputs(u):
        return set_paths(args, {p: u[i] for i, p in enumerate(inputs)})

    f = lambda y, u: jnp.asarray(vector_field(t, y, with_inputs(u)))  # noqa: E731
    A, B = jax.jacfwd(f, argnums=(0, 1))(y0, u0)
    if outputs is None:
        C, D = jnp.eye(y0.shape[0], dtype=A.dtype), jnp.zeros((y0.shape[0], len(inputs)), A.dtype)
        out_names = states
    else:
        out0 = outputs(t, y0, args)
        out_names = tuple(out0)

        def g(y, u):
            o = outputs(t, y, with_inputs(u))
            return jnp.stack([jnp.asarray(o[k]) for k in out_names])

        C, D = jax.jacfwd(g, argnums=(0, 1))(y0, u0)
    return StateSpace(A, B, C, D, inputs=inputs or None, outputs=out_names, states=states)


def _scalar_input(args, path: str):
    """The value at ``path`` in ``args``, checked to be a scalar array leaf (trace-time)."""
    if not isinstance(path, str):
        raise TypeError(f"inputs: each input must be a str path such as 'drive.speed'; got "
                        f"{path!r}")  # fmt: skip
    try:
        value = get_path(args, path)
    except ValueError as e:
        raise ValueError(f"inputs: {e}") from None
    if not isinstance(value, (jax.Array, np.ndarray, np.generic, float, int)) or isinstance(
        value, bool
    ):
        raise ValueError(
            f"inputs: {path!r} must end at a scalar array leaf; got {type(value).__name__}"
        )
    if jnp.ndim(value) != 0:
        raise ValueError(f"inputs: {path!r} must be a scalar; got shape {jnp.shape(value)}")
    return value


def characteristic_polynomial(A) -> jax.Array:
    r"""Coefficients ``[1, c_{n-1}, …, c_0]`` (highest power first, as ``numpy.roots``) of
    det(sI − A), by the Faddeev–LeVerrier recursion

    .. math:: M_0 = 0,\; c_n = 1,\quad M_k = A M_{k-1} + c_{n-k+1} I,\quad
              c_{n-k} = -\frac1k \operatorname{tr}(A M_k),

    which uses only products and traces (no eigenvalues): exact in exact arithmetic, well
    conditioned for the small (n ≲ 6) stability problems here, and differentiable."""
    A = jnp.asarray(A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {A.shape}")
    n = A.shape[0]
    eye = jnp.eye(n, dtype=A.dtype)
    coeffs = [jnp.ones((), A.dtype)]
    M = jnp.zeros_like(A)
    for k in range(1, n + 1):
        M = A @ M + coeffs[-1] * eye
        coeffs.append(-jnp.trace(A @ M) / k)
    return jnp.stack(coeffs)


def hurwitz(coeffs) -> tuple[jax.Array, jax.Array]:
    r"""Routh–Hurwitz test of the polynomial ``coeffs`` (highest power first, leading > 0).

    Returns ``(minors, stable)``: the n leading principal minors Δ1…Δn of the Hurwitz matrix
    :math:`H_{ij} = a_{2j-i}` (a_k the coefficient of s^{n-k}, zero outside 0…n), and whether all
    are positive (every root in the open left half-plane). For the cubic
    s³ + a1 s² + a2 s + a3: Δ1 = a1, Δ2 = a1 a2 − a3, Δ3 = a3 Δ2.

    Units: for a characteristic polynomial in s [1/s] the coefficient a_k is in [1/s^k] and the
    minors carry the matching products; ``stable`` is a bool (no physical units).
    """
    a = jnp.asarray(coeffs)
    if a.ndim != 1 or a.shape[0] < 2:
        raise ValueError(f"coeffs must be 1-D with degree >= 1; got shape {a.shape}")
    if is_concrete(a) and not float(a[0]) > 0:
        raise ValueError(f"coeffs[0] (leading coefficient) must be > 0; got {float(a[0])}")
    n = a.shape[0] - 1
    rows = []
    for i in range(1, n + 1):
        row = []
        for j in range(1, n + 1):
            k = 2 * j - i
            row.append(a[k] if 0 <= k <= n else jnp.zeros((), a.dtype))
        rows.append(jnp.stack(row))
    H = jnp.stack(rows)
    minors = jnp.stack([jnp.linalg.det(H[:k, :k]) for k in range(1, n + 1)])
    return minors, jnp.all(minors > 0)
