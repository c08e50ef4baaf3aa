r"""Dual-Halbach EDS lift and drag, and the LSM guidance/lift fits, of the GA Urban Maglev
(GA Urban Maglev eqs. 9–12; docs/PAPERS.md §1b).

Geometry (GA Fig. 3)
--------------------
Each magnet set has an upper and a lower Halbach array; their magnet faces are 2h apart
(h = 35 mm) and the ladder track (half thickness d_tr = 10 mm) runs between them. y' is the
offset of the track mid-plane from the plane half-way between the arrays, positive towards the
upper array (the vehicle sinking). In this module

.. math:: \mathrm{gap} = h - d_{tr} - y'

is the **air clearance between the upper array's magnet face and the top surface of the track**
[m]; the lower clearance is 2(h − d_tr) − gap. The valid range is
0 ≤ gap ≤ 2(h − d_tr) = 50 mm (either array touching the track). At gap = h − d_tr = 25 mm
(:attr:`HalbachParams.centred_gap`) the track is centred and both clearances are 25 mm: the
paper's "balanced clearances when levitated to a gap of 25 mm". The paper prints y' = h − gap;
its exponents (below) measure distances to the track *mid-plane* (the field is integrated over
the track thickness about it, giving the (e^{2k d_tr} − 1)² factor), so its "gap" is
face-to-mid-plane, = our gap + d_tr. We name the air clearance ``gap`` because that is the
quantity whose nominal value is 25 mm; the force law in y' is the paper's, unchanged.

Force law (reading of GA eqs. 9–10, docs/PAPERS.md §1b)
---------------------------------------------------
With k = 2π/λ, τ = L/R and the transition speed v_t = λ/(2πτ) = R/(kL),

.. math::

    P &= \frac{a\,A_{fp}\,f\,e^{-2kh}}{L\,c\,(2k)^3\,d_{tr}^2}
        \qquad [\mathrm{m^3/H}; \times T^2 = N]\\
    F_\mathrm{lift} &= P\,(e^{2kd_{tr}} - 1)^2
        \big[B_{01}^2 e^{2k(y'-d_{tr})} - B_{02}^2 e^{-2k(y'+d_{tr})}\big]
        \,\frac{v^2}{v^2 + v_t^2}\\
    F_\mathrm{drag} &= P\,(e^{2kd_{tr}} - 1)^2
        \big[B_{01} e^{k(y'-d_{tr})} - B_{02} e^{-k(y'+d_{tr})}\big]^2
        \,\frac{v\,v_t}{v^2 + v_t^2}

The speed factors are the paper's 1/(1 + (v_t/v)²) and (v_t/v)/(1 + (v_t/v)²) multiplied out, so
that they are rational functions with denominators ≥ v_t² > 0: smooth and NaN-free at v = 0 in
values and in derivatives of every order (lift(v = 0) = 0 exactly, no lift at rest).

*Drag thickness factor.* The paper (and docs/PAPERS.md) prints (e^{−2k d_tr} − 1)² in the drag where
the lift has (e^{2k d_tr} − 1)². A single circuit model (L dI/dt + R I = −dΦ/dt with the flux
Φ = Φ0(y') cos kvt linked by a track loop) gives ⟨F_y⟩ = ½ Φ0 ∂Φ0/∂y' / L · 1/(1 + (v_t/v)²)
and F_drag = ⟨I²R⟩/v = ½ k Φ0²/L · (v_t/v)/(1 + (v_t/v)²): both with the *same*
thickness-averaged flux, hence the same prefactor; the printed minus sign makes the drag smaller
by e^{−4k d_tr} = 0.53, which no derivation produces. ``drag_reading="circuit"`` (default) uses
(e^{2k d_tr} − 1)² as above; ``drag_reading="printed"`` reproduces the printed formula.

*Inductrack checks.* Drag peaks at v = v_t for every gap (∂/∂v [v v_t/(v² + v_t²)] = 0 there).
The ratio is

.. math:: \frac{F_\mathrm{lift}}{F_\mathrm{drag}} = \frac{v}{v_t}\,
    \frac{B_{01}e^{ky'} + B_{02}e^{-ky'}}{B_{01}e^{ky'} - B_{02}e^{-ky'}}
    \;(\times e^{4kd_{tr}} \text{ for "printed"}),

i.e. exactly the Inductrack v/v_t for a single array (B02 = 0); for the dual array the lift
∝ Φ0 ∂Φ0/∂y' is a difference of squares while the drag ∝ Φ0² is a squared difference, so the
geometric factor (sum/difference of the two arrays' fields at the track) multiplies v/v_t and
grows without bound at the null-flux gap gap₀ = h − d_tr − ln(B02/B01)/(2k) = 29.88 mm, where
lift and drag both vanish. Beyond gap₀ the lift is negative (the lower array is the closer one).
Lift falls strictly monotonically with the gap for any v ≠ 0:
∂F_lift/∂gap = −2k P (e^{2kd_tr} − 1)² [B01² e^{2k(y'−d_tr)} + B02² e^{−2k(y'+d_tr)}] s(v) < 0.

*Sign of v.* v = dx/dt is the longitudinal speed, positive forward, and may be negative: lift is
even in v (v²) and ``drag`` is odd in v (v·v_t), so the drag always opposes the motion. The
longitudinal force of the magnets on the vehicle is −drag(gap, v) along +x (GA eq. 13 writes
F_x = F_drag − F_m with the drag counted positive rearward).

*A_fp.* The paper calls A_fp = 2.19 m² the "footprint area of the entire double Halbach array"
without saying per magnet set or per vehicle. We read eqs. 9–10 as the force on the **whole
vehicle** (all four magnet sets; the paper's six-dof model also applies "one eighth of the total
forces" at each of eight points). With the LSM attraction of :class:`LSMLift` (GA §2),
:func:`levitated_gap` puts the full vehicle at 21.15 mm at 9 m/s and 23.04 mm at 20 m/s, the
half-full one at 25.71 mm at 20 m/s, and the take-off lifts off at 3.11 s (GA: about 2.9 s).
Reading A_fp per set (``A_fp=4 * 2.19``) levitates near 29 mm and lifts off at 1.62 s. It is
however the only reading consistent with the paper's primary stiffness k1 = 2.728e7 N/m at
20 m/s (eq. 8, a series combination with the support and the track, so ≤ the magnetic
stiffness): the whole-vehicle reading's levitation stiffness (Halbach less the LSM's negative
stiffness) is 1.27e7 N/m at 20 m/s half full, the per-set reading's 5.63e7 N/m. We keep the
whole-vehicle reading (docs/design-notes.md "One GA vehicle").

*Transition speed.* We use τ = L/R = 0.24e-6 / 1.92e-5 = 0.0125 s (the value the paper prints
for τ, and the ratio of its printed L and R), so v_t = λ/(2πτ) = 5.093 m/s. The paper's printed
v_t = 5.305 m/s corresponds to τ = 0.012 s, consistent with neither; it is obtained with
``R=2.0e-5``.

LSM fits (GA eqs. 11–12)
------------------------
z is the lateral offset of the vehicle from the guideway centreline [m];
F_lateral = 1.53e6 z − 8.89e8 z³ + 1.412e11 z⁵ is the attraction between the LSM's Halbach
salient poles and the iron teeth, a *restoring* guidance force (the force on the vehicle along
+z is −F_lateral(z), stiffness 1.53e6 N/m at the centre); F_lift,LSM = −4.87e7 z² + 1.087e10 z⁴
is the change (loss) of the LSM's upward attraction with lateral offset, to be added to its
centred value (40 % of the weight at the nominal gap). The fits are used on
|z| ≤ :data:`LSM_Z_MAX` = √(4.87e7 / (2·1.087e10)) = 47.3 mm, where the lift fit has its extremum
(beyond it the lift *loss* would shrink and turn into a gain with growing misalignment, which is
unphysical). Inside that range the guidance fit rises to its peak of 25.8 kN at
:data:`LSM_Z_PEAK_LATERAL` = 26.6 mm and then falls (a saturating centring force; negative
guidance stiffness past the peak); its quintic turns up again only beyond 55.4 mm (unphysical).
The paper does not say whether the fits are per vehicle or per side; we take them as printed.

Validation (docs/errors.md): concrete out-of-range ``gap``, non-finite ``v`` or
``|z| > LSM_Z_MAX`` raise ``ValueError`` naming the argument. Traced values (inside
``jit``/``grad``/``vmap``, a solver) are not checked: these laws run at every solver step, a
solver may step through them near and beyond the valid ranges (they are smooth everywhere;
:mod:`maglev_jax.models.eds_rigid6dof` enforces the strict ranges itself), and neither a
run-time raise (it would fire on rejected trial steps) nor a NaN (it poisons reverse-mode
gradients through diffrax even when the step is rejected) is safe there (docs/errors.md).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import (
    as_float,
    check_choice,
    check_finite,
    check_positive,
    check_range,
    is_concrete,
    runtime_check,
)
from .._params import ParamModule
from ..constants import STANDARD_GRAVITY

__all__ = [
    "HalbachParams",
    "lift",
    "drag",
    "track_offset",
    "equilibrium_gap",
    "equilibrium_gap_unchecked",
    "LSMLift",
    "lsm_attraction",
    "lsm_rest_gap",
    "levitation_lift",
    "levitated_gap",
    "levitated_gap_unchecked",
    "levitation_stiffness",
    "lsm_lateral",
    "lsm_lift",
    "LSM_LATERAL_COEFFS",
    "LSM_LIFT_COEFFS",
    "LSM_Z_MAX",
    "LSM_Z_PEAK_LATERAL",
]

DRAG_READINGS = ("circuit", "printed")


class HalbachParams(ParamModule):
    r"""Constants of the dual-Halbach EDS force law (GA eqs. 9–10, docs/PAPERS.md §1b), SI units.

    Every field is a float array (differentiable) except ``drag_reading`` (static). Concrete
    values are validated (``ValueError`` naming the field): lengths, L, R, B01 > 0; B02 ≥ 0;
    0 < f ≤ 1; h > d_tr. Traced values are not.
    """

    a: jax.Array = eqx.field(converter=as_float)
    """Width of a Halbach array [m] (GA: 0.25 m)."""
    A_fp: jax.Array = eqx.field(converter=as_float)
    """Footprint area of the double Halbach arrays [m²] (GA: 2.19 m², read as the whole vehicle;
    module docstring)."""
    f: jax.Array = eqx.field(converter=as_float)
    """Filling factor of the track rungs [-] (GA: 0.5)."""
    c: jax.Array = eqx.field(converter=as_float)
    """Width of one rung in x [m] (GA: 0.02 m)."""
    d_tr: jax.Array = eqx.field(converter=as_float)
    """Track half thickness [m] (GA: 0.010 m)."""
    h: jax.Array = eqx.field(converter=as_float)
    """Half the distance between the two arrays' magnet faces [m] (GA: 0.035 m)."""
    wavelength: jax.Array = eqx.field(converter=as_float)
    """Halbach wavelength λ [m] (GA: 0.4 m)."""
    L: jax.Array = eqx.field(converter=as_float)
    """Inductance of a λ/2 piece of track [H] (GA: 0.24e-6 H)."""
    R: jax.Array = eqx.field(converter=as_float)
    """Track loop resistance [Ω] (GA: 1.92e-5 Ω)."""
    B01: jax.Array = eqx.field(converter=as_float)
    """Field at the upper array's magnet surface [T] (GA: 0.689 T)."""
    B02: jax.Array = eqx.field(converter=as_float)
    """Field at the lower array's magnet surface [T] (GA: 0.591 T; 0 = single array)."""
    drag_reading: str = eqx.field(static=True, default="circuit")
    """Drag thickness factor: ``"circuit"`` (e^{2k d_tr} − 1)², as the lift; ``"printed"``
    (e^{−2k d_tr} − 1)² as printed in GA eq. 10 (module docstring). Static structure (a
    string, no units)."""

    def __check_init__(self):
        for name in ("a", "A_fp", "f", "c", "d_tr", "h", "wavelength", "L", "R", "B01"):
            check_positive(name, getattr(self, name))
        check_positive("B02", self.B02, allow_zero=True, unit="T")
        check_range("f", self.f, 0.0, 1.0)
        check_choice("drag_reading", self.drag_reading, DRAG_READINGS)
        if is_concrete((self.h, self.d_tr)) and np.any(np.asarray(self.h) <= np.asarray(self.d_tr)):
            raise ValueError(
                f"h must exceed d_tr (the track must fit between the arrays); got "
                f"h = {np.asarray(self.h)!r} m, d_tr = {np.asarray(self.d_tr)!r} m"
            )

    @classmethod
    def ga_urban_maglev(cls, **overrides) -> HalbachParams:
        """The GA Urban Maglev constants (GA eqs. 9–10 "where" list; docs/PAPERS.md §1b); keyword
        overrides replace fields (e.g. ``R=2.0e-5`` for the printed v_t = 5.305 m/s,
        ``A_fp=4 * 2.19`` for the per-magnet-set reading, ``drag_reading="printed"``)."""
        values = dict(
            a=0.25, A_fp=2.19, f=0.5, c=0.02, d_tr=0.010, h=0.035, wavelength=0.4, L=0.24e-6,
            R=1.92e-5, B01=0.689, B02=0.591,
        )  # fmt: skip
        return cls(**{**values, **overrides})

    @property
    def k(self) -> jax.Array:
        """Wavenumber k = 2π/λ [rad/m] (GA: 15.708; the paper's "cycles/m" means rad/m)."""
        return 2 * jnp.pi / self.wavelength

    @property
    def tau(self) -> jax.Array:
        """Track time constant τ = L/R [s] (GA: 0.0125 s)."""
        return self.L / self.R

    @property
    def v_t(self) -> jax.Array:
        """Transition speed v_t = λ/(2πτ) = R/(kL) [m/s] (5.093 m/s for GA; module docstring)."""
        return self.wavelength / (2 * jnp.pi * self.tau)

    @property
    def centred_gap(self) -> jax.Array:
        """Gap with the track centred between the arrays (y' = 0): h − d_tr [m] (GA: 25 mm)."""
        return self.h - self.d_tr

    @property
    def gap_max(self) -> jax.Array:
        """Largest valid gap, the lower array touching the track: 2(h − d_tr) [m] (GA: 50 mm)."""
        return 2 * (self.h - self.d_tr)


def _fmt(x) -> str:
    v = np.asarray(x, dtype=float)
    return repr(v.item()) if v.size == 1 else np.array2string(v, threshold=6)


def _check_gap(params: HalbachParams, gap) -> None:
    if not (is_concrete(gap) and is_concrete((params.h, params.d_tr))):
        return
    g = np.asarray(gap, dtype=float)
    upper = np.asarray(params.gap_max, dtype=float)
    if not np.all(np.isfinite(g)) or np.any(g < 0) or np.any(g > upper):
        raise ValueError(
            f"gap (air clearance upper array face to track top) must lie in "
            f"[0, 2(h - d_tr)] = [0, {_fmt(upper)}] m; got {_fmt(g)}"
        )


def track_offset(params: HalbachParams, gap) -> jax.Array:
    """Offset y' = h − d_tr − gap of the track mid-plane from the centre between the arrays,
    positive towards the upper array [m] (the paper's y'; module docstring)."""
    return params.h - params.d_tr - as_float(gap)


def _prefactor(p: HalbachParams) -> jax.Array:
    # P (e^{2k d_tr} - 1)^2 [m^3/H]: the thickness-averaged flux linkage squared over L
    k = p.k
    P = p.a * p.A_fp * p.f * jnp.exp(-2 * k * p.h) / (p.L * p.c * (2 * k) ** 3 * p.d_tr**2)
    return P * jnp.expm1(2 * k * p.d_tr) ** 2


def _speed_factors(p: HalbachParams, v) -> tuple[jax.Array, jax.Array]:
    # 1/(1+(vt/v)^2) and (vt/v)/(1+(vt/v)^2) multiplied out: no division by v
    vt = p.v_t
    den = v**2 + vt**2
    return v**2 / den, v * vt / den


def lift(params: HalbachParams, gap, v) -> jax.Array:
    r"""Halbach EDS lift on the vehicle [N], upward (GA eq. 9; module docstring):

    .. math:: F_\mathrm{lift} = P (e^{2kd_{tr}} - 1)^2
        \big[B_{01}^2 e^{2k(y'-d_{tr})} - B_{02}^2 e^{-2k(y'+d_{tr})}\big]\frac{v^2}{v^2+v_t^2}

    Arguments (broadcast against each other):
        params: :class:`HalbachParams`.
        gap: air clearance upper array face to track top [m], 0 ≤ gap ≤ 2(h − d_tr).
        v: longitudinal speed [m/s], any sign (lift is even in v; 0 at v = 0).
    """
    gap_given, gap, v = gap, as_float(gap), as_float(v)
    _check_gap(params, gap_given)
    check_finite("v", v)
    p = params
    k, d, y = p.k, p.d_tr, track_offset(p, gap)
    bracket = p.B01**2 * jnp.exp(2 * k * (y - d)) - p.B02**2 * jnp.exp(-2 * k * (y + d))
    s_lift, _ = _speed_factors(p, v)
    return _prefactor(p) * bracket * s_lift


def drag(params: HalbachParams, gap, v) -> jax.Array:
    r"""Halbach EDS drag [N] (GA eq. 10; module docstring), odd in v: it opposes the motion and
    the force on the vehicle along +x is −drag:

    .. math:: F_\mathrm{drag} = P (e^{\pm 2kd_{tr}} - 1)^2
        \big[B_{01} e^{k(y'-d_{tr})} - B_{02} e^{-k(y'+d_{tr})}\big]^2\frac{v\,v_t}{v^2+v_t^2}

    (+ for ``drag_reading="circuit"``, − for ``"printed"``). Peaks at |v| = v_t.

    Arguments (broadcast against each other):
        params: :class:`HalbachParams`.
        gap: air clearance upper array face to track top [m], 0 ≤ gap ≤ 2(h − d_tr).
        v: longitudinal speed [m/s], positive forward.
    """
    gap_given, gap, v = gap, as_float(gap), as_float(v)
    _check_gap(params, gap_given)
    check_finite("v", v)
    p = params
    k, d, y = p.k, p.d_tr, track_offset(p, gap)
    bracket = p.B01 * jnp.exp(k * (y - d)) - p.B02 * jnp.exp(-k * (y + d))
    pref = _prefactor(p)
    if p.drag_reading == "printed":
        pref = pref * jnp.exp(-4 * k * d)  # (e^{-2kd}-1)^2 = e^{-4kd} (e^{2kd}-1)^2
    _, s_drag = _speed_factors(p, v)
    return pref * bracket**2 * s_drag


def equilibrium_gap(params: HalbachParams, v, load) -> jax.Array:
    r"""Gap [m] at which the Halbach lift carries ``load`` [N] at speed ``v`` [m/s]:
    lift(gap, v) = load, in closed form (our reading of GA eqs. 9–10, docs/PAPERS.md §1b, solved
    for the gap).

    With u = e^{2ky'} and C = P (e^{2kd_tr} − 1)² e^{−2kd_tr} v²/(v² + v_t²), the lift is
    C (B01² u − B02²/u), so B01² u² − q u − B02² = 0 with q = load/C, whose positive root is

    .. math:: u = \frac{q + \sqrt{q^2 + 4B_{01}^2B_{02}^2}}{2B_{01}^2}
        = \frac{2B_{02}^2}{\sqrt{q^2 + 4B_{01}^2B_{02}^2} - q},

    (the first form for q ≥ 0, the second for q < 0, free of cancellation), and
    gap = h − d_tr − ln(u)/(2k). Being closed-form it is exact (lift(equilibrium_gap) = load to
    rounding) and differentiable in v, load and every parameter. For the GA preset with 60 % of
    16 500 kg·9.81 m/s² (97.1 kN): 21.75 mm at 9 m/s, 23.30 mm at 20 m/s.

    Feasibility: the lift is strictly decreasing in the gap, so a solution in the valid range
    exists iff lift(gap_max, v) ≤ load ≤ lift(0, v) and v ≠ 0 (no lift at rest). For concrete
    arguments an infeasible ``load`` (or v = 0) raises ``ValueError`` naming ``load`` (``v``)
    with the attainable range. For traced arguments nothing is raised: the returned gap is then
    outside [0, gap_max] (gap < 0: the load exceeds the lift at contact, the vehicle stays on
    its wheels/stops) and NaN at v = 0.

    Arguments (broadcast against each other):
        params: :class:`HalbachParams`.
        v: longitudinal speed [m/s] (any sign; the lift is even in v).
        load: vertical load the arrays must carry [N] (may be negative, beyond the null gap).
    """
    v, load = as_float(v), as_float(load)
    check_finite("v", v)
    check_finite("load", load)
    p = params
    if is_concrete((p, v, load)):
        vv, ll = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(load, dtype=float))
        if np.any(vv == 0):
            raise ValueError(
                f"v must be nonzero: the Halbach arrays give no lift at rest; got {_fmt(v)}"
            )
        hi = np.asarray(lift(p, 0.0, vv))
        lo = np.asarray(lift(p, p.gap_max, vv))
        if np.any(ll > hi) or np.any(ll < lo):
            raise ValueError(
                f"load must lie between the lift at gap = gap_max and at gap = 0 for this speed, "
                f"[{_fmt(lo)}, {_fmt(hi)}] N; got {_fmt(load)} N"
            )
    return equilibrium_gap_unchecked(p, v, load)


def equilibrium_gap_unchecked(params: HalbachParams, v, load) -> jax.Array:
    """:func:`equilibrium_gap` without its concrete-value checks [m] (for use inside solvers and
    iterations: out of range where infeasible, NaN at v = 0). Source: GA eqs. 9–10 solved for
    the gap (docs/PAPERS.md §1b)."""
    p, v, load = params, as_float(v), as_float(load)
    k, d = p.k, p.d_tr
    s_lift, _ = _speed_factors(p, v)
    at_rest = s_lift == 0
    C = _prefactor(p) * jnp.exp(-2 * k * d) * jnp.where(at_rest, 1.0, s_lift)
    q = load / C
    root = jnp.hypot(q, 2 * p.B01 * p.B02)
    positive = q >= 0
    u_pos = (q + root) / (2 * p.B01**2)
    den_neg = jnp.where(positive, 1.0, root - q)  # root - q > 0 where q < 0
    u_neg = 2 * p.B02**2 / den_neg
    u = jnp.where(positive, u_pos, u_neg)
    gap = p.h - d - jnp.log(u) / (2 * k)
    return jnp.where(at_rest, jnp.nan, gap)


# --------------------------------------------------------------------------------------------
# LSM attraction against the gap (GA §2: 20 % of the weight at rest, 40 % at 25 mm)
# --------------------------------------------------------------------------------------------


class LSMLift(ParamModule):
    r"""The LSM's upward attraction against the levitation gap (GA §2; docs/design-notes.md
    "One GA vehicle"), at zero lateral offset:

    .. math:: F_\mathrm{LSM}(\mathrm{gap}) = F_n\,e^{\kappa(\mathrm{gap} - g_n)}

    The LSM's iron teeth sit on the guideway *above* the vehicle's LSM Halbach arrays (the
    salient poles), so as the vehicle rises (the upper clearance ``gap`` grows) the poles close
    on the iron and the attraction grows: a negative heave stiffness κ·F_LSM. GA §2: the
    attraction "amounts to 20 % when the vehicle is at rest and 40 % when the vehicle is
    levitated to the nominal 25-mm air gap". Our law: an exponential with the decay of a
    Halbach array's force on iron, κ = 2k = 4π/λ (the field falls as e^{−k d}, the force as B²),
    with λ = 0.4 m the GA wavelength (the LSM poles are the same arrays): κ = 31.4 1/m. The 40 %
    at g_n = 25 mm fixes F_n; the 20 % at rest then fixes the rest gap,
    g_n − ln 2/κ = 2.94 mm (:func:`lsm_rest_gap`), the clearance on the landing wheels — not
    a further assumption. ``decay = 0`` is a gap-independent attraction (the earlier reading:
    40 % at every gap). The shares are of the full vehicle's weight (16 500 kg, GA §2), the
    attraction being a property of the geometry, not of the payload.

    Concrete values are validated (``ValueError`` naming the field): F_n > 0, g_n in
    [0, 50 mm], κ ≥ 0.
    """

    force_nominal: jax.Array = eqx.field(converter=as_float)
    """Attraction at the nominal gap [N] (GA: 40 % of 16 500 kg·g = 64.7 kN)."""
    gap_nominal: jax.Array = eqx.field(converter=as_float)
    """Nominal upper air clearance [m] (GA: 25 mm)."""
    decay: jax.Array = eqx.field(converter=as_float)
    """Growth rate κ of the attraction with the gap [1/m] (2k = 4π/λ = 31.4 for GA; 0: constant)."""

    def __check_init__(self):
        check_positive("force_nominal", self.force_nominal, unit="N")
        check_range("gap_nominal", self.gap_nominal, 0.0, 0.05, unit="m")
        check_positive("decay", self.decay, allow_zero=True, unit="1/m")

    @classmethod
    def ga_urban_maglev(cls, law: str = "gap", *, share: float = 0.4, mass: float = 16500.0,
                        gravity: float = STANDARD_GRAVITY, **overrides) -> LSMLift:  # fmt: skip
        """The GA LSM attraction (GA §2): ``share`` (40 %) of ``mass``·``gravity`` (the full
        16 500 kg vehicle) at 25 mm; ``law="gap"`` (default) grows as e^{2k·gap} (κ = 4π/0.4 m),
        ``law="constant"`` is the same force at every gap (κ = 0). Keyword overrides replace
        fields."""
        check_choice("law", law, ("gap", "constant"))
        decay = 4 * math.pi / 0.4 if law == "gap" else 0.0
        values = dict(force_nominal=share * mass * gravity, gap_nominal=0.025, decay=decay)
        return cls(**{**values, **overrides})


def lsm_attraction(lsm: LSMLift, gap) -> jax.Array:
    r"""The LSM's upward attraction at the upper air clearance ``gap`` [m], zero lateral offset
    [N]: F_n e^{κ(gap − g_n)} (:class:`LSMLift`; GA §2). Add :func:`lsm_lift` for a lateral
    offset. Not range-checked (it runs inside vector fields)."""
    return lsm.force_nominal * jnp.exp(lsm.decay * (as_float(gap) - lsm.gap_nominal))


def lsm_rest_gap(lsm: LSMLift, share: float = 0.2, weight=16500.0 * STANDARD_GRAVITY):
    r"""The gap [m] at which the LSM attraction is ``share`` of ``weight`` [N]: g_n +
    ln(share·W/F_n)/κ — for GA (20 % at rest, GA §2) 25 mm − ln 2/(4π/0.4 m) = 2.94 mm, the
    clearance of the vehicle at rest on its landing wheels. ``ValueError`` for a constant
    attraction (κ = 0), which has no such gap."""
    if is_concrete(lsm.decay) and float(np.asarray(lsm.decay)) == 0.0:
        raise ValueError("lsm_rest_gap: a constant LSM attraction (decay = 0) has no rest gap")
    return lsm.gap_nominal + jnp.log(share * as_float(weight) / lsm.force_nominal) / lsm.decay


def levitation_lift(params: HalbachParams, lsm: LSMLift, gap, v) -> jax.Array:
    """Total upward levitation force [N]: the Halbach lift (:func:`lift`, GA eq. 9) plus the LSM
    attraction (:func:`lsm_attraction`, GA §2) at the gap [m] and speed v [m/s]."""
    return lift(params, gap, v) + lsm_attraction(lsm, gap)


def _levitation_slope(params, lsm, gap, v):
    # elementwise d(lift)/d(gap): the gradient of the sum, the lift of each element depending
    # on its own gap only (so arrays of speeds or weights work as scalars do)
    return jax.grad(lambda g: jnp.sum(levitation_lift(params, lsm, g, v)))(gap)


def _levitated_gap_raw(params, lsm, v, weight):
    # fixed point g <- equilibrium_gap(W - F_LSM(g)) (a contraction: kappa F_LSM << k_Halbach),
    # then Newton on the total lift; no checks (traced-safe)
    def halbach_only(load):
        return equilibrium_gap_unchecked(params, v, load)

    g = halbach_only(weight - lsm_attraction(lsm, lsm.gap_nominal))
    for _ in range(6):
        g = halbach_only(weight - lsm_attraction(lsm, g))
    for _ in range(3):
        g = g - (levitation_lift(params, lsm, g, v) - weight) / _levitation_slope(params, lsm, g, v)
    return g


def _levitated_gap_and_slope(params, lsm, v, weight):
    g_star = jax.lax.stop_gradient(_levitated_gap_raw(params, lsm, v, weight))
    slope = jax.lax.stop_gradient(_levitation_slope(params, lsm, g_star, v))
    return g_star - (levitation_lift(params, lsm, g_star, v) - weight) / slope, slope


@jax.jit
def _levitation_kernel(params, lsm, v, weight):
    # one compiled kernel for the concrete path (eagerly, its few dozen small ops would each
    # compile on first use): the gap, the slope there, the attainable range, the stiffness
    gap, slope = _levitated_gap_and_slope(params, lsm, v, weight)
    hi = levitation_lift(params, lsm, 0.0, v)
    lo = levitation_lift(params, lsm, params.gap_max, v)
    return gap, slope, hi, lo


def levitated_gap_unchecked(params: HalbachParams, lsm: LSMLift, v, weight) -> jax.Array:
    """:func:`levitated_gap` without its checks [m] (for kernels that check the result
    themselves: out of range or NaN where the vehicle cannot levitate). Source: GA eqs. 9–10
    and GA §2 (docs/design-notes.md "One GA vehicle")."""
    return _levitated_gap_and_slope(params, lsm, as_float(v), as_float(weight))[0]


def levitated_gap(params: HalbachParams, lsm: LSMLift, v, weight) -> jax.Array:
    r"""The upper air clearance [m] at which Halbach lift plus LSM attraction carry ``weight``
    [N] at speed ``v`` [m/s]: :func:`levitation_lift` = W (GA eqs. 9–10 and GA §2's LSM
    share; docs/design-notes.md "One GA vehicle").

    Solved by a fixed-point iteration on :func:`equilibrium_gap` (the Halbach lift's closed form
    for the load less the LSM's share: a contraction, the LSM's negative stiffness being a small
    fraction of the Halbach stiffness) polished by Newton steps, to rounding. Differentiable in
    every argument: the result is one Newton step from the (gradient-stopped) root, so its first
    derivatives are the implicit-function ones, dg/dθ = −(∂T/∂θ − ∂W/∂θ)/(∂T/∂gap).

    Concrete arguments are checked: ``ValueError`` naming ``v`` at v = 0 (no Halbach lift at
    rest), naming ``weight`` where no gap in [0, 2(h − d_tr)] carries it, and naming ``lsm``
    where the equilibrium is statically unstable (the LSM's negative stiffness exceeds the
    Halbach stiffness). Traced arguments (a ``vmap`` over speeds) get the same conditions as a
    run-time check (``equinox.error_if``, docs/errors.md): a speed at which the vehicle cannot
    levitate raises at run time, or gives NaN under ``EQX_ON_ERROR=nan`` — never a gap (or a
    stiffness from it) outside the force law's range.
    """
    v, weight = as_float(v), as_float(weight)
    check_finite("v", v)
    check_finite("weight", weight)
    if not is_concrete((params, lsm, v, weight)):
        gap, slope = _levitated_gap_and_slope(params, lsm, v, weight)
        bad = ~jnp.isfinite(gap) | (gap < 0) | (gap > params.gap_max) | (slope >= 0)
        return runtime_check(
            gap, bad, "levitated_gap: no stable levitated equilibrium in [0, 2(h - d_tr)] for "
            "this speed v [m/s] and weight [N] (too slow to levitate, or v = 0)"
        )  # fmt: skip
    return jnp.asarray(_concrete_levitation(params, lsm, v, weight)[0])


def _concrete_levitation(params, lsm, v, weight):
    """(gap, slope of the total lift there) for concrete arguments, checked (ValueError)."""
    vv = np.asarray(v, dtype=float)
    if np.any(vv == 0):
        raise ValueError(f"v must be nonzero: the Halbach arrays give no lift at rest; got "
                         f"{_fmt(v)}")  # fmt: skip
    gap, slope, hi, lo = (np.asarray(x) for x in _levitation_kernel(params, lsm, v, weight))
    ww = np.asarray(weight, dtype=float)
    if np.any(ww > hi) or np.any(ww < lo):
        raise ValueError(
            f"weight must lie between the levitation force at gap = gap_max and at gap = 0 "
            f"for this speed, [{_fmt(lo)}, {_fmt(hi)}] N; got {_fmt(weight)} N"
        )
    if np.any(~np.isfinite(gap)) or np.any(gap < 0) or np.any(gap > float(params.gap_max)):
        raise ValueError(f"weight: no levitated equilibrium in [0, gap_max] (got gap "
                         f"{_fmt(gap)} m)")  # fmt: skip
    if np.any(slope >= 0):
        raise ValueError(
            "lsm: the levitated equilibrium is statically unstable (the LSM attraction's "
            "negative stiffness exceeds the Halbach stiffness)"
        )
    return gap, slope


def levitation_stiffness(params: HalbachParams, lsm: LSMLift, v, weight) -> jax.Array:
    r"""Heave stiffness of the levitation at its equilibrium [N/m]: −∂(Halbach lift + LSM
    attraction)/∂gap at :func:`levitated_gap` — the Halbach stiffness less the LSM's negative
    stiffness κ·F_LSM. This is the GA primary spring k1 of the force law (GA §3.3: "derived from
    the magnetic lift and change in gap"), without the series support and track stiffnesses the
    paper adds but does not give (docs/design-notes.md "One GA vehicle"). By JAX autodiff;
    arguments as :func:`levitated_gap`."""
    v, weight = as_float(v), as_float(weight)
    if is_concrete((params, lsm, v, weight)):
        check_finite("v", v)
        check_finite("weight", weight)
        return -jnp.asarray(_concrete_levitation(params, lsm, v, weight)[1])
    gap = levitated_gap(params, lsm, v, weight)
    return -_levitation_slope(params, lsm, gap, v)


# --------------------------------------------------------------------------------------------
# LSM guidance and lift fits (GA eqs. 11-12)
# --------------------------------------------------------------------------------------------

#: Coefficients of F_lateral = c1 z + c3 z³ + c5 z⁵ [N/m, N/m³, N/m⁵] (GA eq. 11).
LSM_LATERAL_COEFFS = (1.53e6, -8.89e8, 1.412e11)
#: Coefficients of F_lift,LSM = c2 z² + c4 z⁴ [N/m², N/m⁴] (GA eq. 12).
LSM_LIFT_COEFFS = (-4.87e7, 1.087e10)
#: Largest |z| where the fits are used [m]: the extremum of the LSM lift fit, √(−c2/(2c4)) =
#: 0.0473 m (module docstring).
LSM_Z_MAX = math.sqrt(-LSM_LIFT_COEFFS[0] / (2 * LSM_LIFT_COEFFS[1]))


def _lateral_peak_offset() -> float:
    # smaller positive root of dF/dz = c1 + 3 c3 z^2 + 5 c5 z^4 (a quadratic in z^2)
    c1, c3, c5 = LSM_LATERAL_COEFFS
    z2 = (-3 * c3 - math.sqrt(9 * c3**2 - 20 * c1 * c5)) / (10 * c5)
    return math.sqrt(z2)


#: Offset of the guidance-force peak [m]: the smaller root of c1 + 3c3 z² + 5c5 z⁴ = 0, 0.0266 m.
LSM_Z_PEAK_LATERAL = _lateral_peak_offset()


def _check_z(z) -> None:
    check_range("z", z, -LSM_Z_MAX, LSM_Z_MAX, unit="m (LSM fit range, |z| <= LSM_Z_MAX)")


def lsm_lateral(z) -> jax.Array:
    r"""LSM guidance force fit [N] (GA eq. 11): F = 1.53e6 z − 8.89e8 z³ + 1.412e11 z⁵.

    ``z``: lateral offset of the vehicle from the guideway centreline [m], |z| ≤ LSM_Z_MAX.
    Odd in z and restoring: the force on the vehicle along +z is −lsm_lateral(z).
    """
    z_given, z = z, as_float(z)
    _check_z(z_given)
    c1, c3, c5 = LSM_LATERAL_COEFFS
    z2 = z * z
    return z * (c1 + z2 * (c3 + z2 * c5))


def lsm_lift(z) -> jax.Array:
    r"""Change of the LSM lift with lateral offset [N], upward (GA eq. 12):
    ΔF = −4.87e7 z² + 1.087e10 z⁴ (≤ 0: misalignment reduces the LSM attraction; add it to the
    LSM lift of the centred vehicle).

    ``z``: lateral offset of the vehicle from the guideway centreline [m], |z| ≤ LSM_Z_MAX.
    """
    z_given, z = z, as_float(z)
    _check_z(z_given)
    c2, c4 = LSM_LIFT_COEFFS
    z2 = z * z
    return z2 * (c2 + z2 * c4)
