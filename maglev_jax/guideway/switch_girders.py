r"""The Korean segmented switch's girders as finite-element beams (issue 20, item 2): segment
properties chosen so that each segment's beam reproduces the paper's Table 5 — the frequencies
*and* the participation factors of the modes its modal model keeps (docs/PAPERS.md §5, EMS
switch paper Tables 5–6).

What Table 5 says, and the reading
----------------------------------
Per segment and direction Table 5 lists the 1st and 2nd modes' natural frequency, "modal mass"
and "participation factor", the latter defined as "the ratio of the modal mass to the entire
mass". The modal masses divided by the participations give one entire mass per segment,
consistent between directions and modes: 6.50 / 6.56 t (short span #1, vertical / lateral),
6.25 / 6.56 t (#2), 29.73 / 29.63 t (long span). So the "modal mass" is the *effective* modal
mass Γ² of a mass-normalised shape (the quantity finite-element programs print beside the
participation factor Γ), and the participation is Γ²/m_total, the effective-mass fraction of
:func:`maglev_jax.guideway.beams.modes`. We take the entire mass as the mean of the two
directions' 1st-mode ratios (6 535, 6 405 and 29 678 kg).

A uniform simply supported beam cannot give these numbers: its 1st mode holds 81.1 % of the
mass and its 2nd none (antisymmetric), and f2/f1 = 4. The long span has f2/f1 = 5.63
(vertical) and 3.90 (lateral) and 7.5 / 7.7 % in its 2nd modes, so its structure is
asymmetric; short span #2 holds only 62 / 58 % in its 1st modes.

The layout (calibrated)
-----------------------
Each segment is one uniform Euler–Bernoulli beam (mass per length μ the same in both
directions) from its start x = 0 to its end x = ℓ, with

- at x = 0 a pinned support with a rotational spring k_θ0 (partial fixity: the segment's
  joint to the fixed guideway or to the previous segment) and a lumped mass m_0 (support,
  knee and locking hardware; it does not move, so it counts in the entire mass only);
- at x = ℓ a vertical (lateral) spring support k_end with a rotational spring k_θ1 and a
  lumped mass m_1 that moves with the end: the carriage on which a switch segment's free end
  runs.

The masses (μ, m_0, m_1) are shared by both directions; EI, k_θ0, k_θ1 and k_end are per
direction. :data:`LAYOUT` holds the values :func:`fit_segment` found (Levenberg–Marquardt on
the relative frequency errors, the participation errors and the entire mass, with a weak pull of
m_0, m_1 towards 3 % of the entire mass and, for the short spans, towards equal end fixities and
stiff end springs, since one mode per direction leaves them free). The long span: μ = 1 371 kg/m
(a 0.175 m² steel section), m_0 = 4.8 t at the knee end, m_1 = 0.88 t on the carriage,
EI = 6.45e10 (vertical) and 1.77e10 N·m² (lateral), carriage springs 4.0e7 and 2.9e7 N/m.

What the layout reproduces and what it does not
-----------------------------------------------
The eight modes of the paper's modal model (eq. 21: the short spans' 1st modes, the long span's
1st and 2nd, vertical and lateral): frequencies within 0.1 % and participations within 0.1 point
(:func:`table5_comparison`, ``tests/test_guideway_switch_girders.py``). The short spans' 2nd
modes (86.1 and 129.9 Hz vertical, 67.7 and 79.6 Hz lateral, ≤ 1.8 % participation) lie at
1.06–1.39 × their 1st modes; no bending mode of a 4.2 m beam lies that close (ours: 2.3–2.7 ×),
so they are torsional or local modes ("generated locally", the paper says). The paper drops them
from its model and so do we; :func:`table5_comparison` reports them.

A 2-D beam per direction: the lateral and vertical bending of the real box girder couple
through torsion, which these beams leave out.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_choice
from . import beams
from .girders import ModalGirders

__all__ = [
    "SEGMENTS",
    "SEGMENT_LENGTHS",
    "TABLE5",
    "LAYOUT",
    "ELEMENTS",
    "entire_mass",
    "segment_beam",
    "korea_switch_girders",
    "table5_comparison",
    "fit_segment",
]

#: The switch's segments in track order [-] (lengths :data:`SEGMENT_LENGTHS`).
SEGMENTS = ("short1", "short2", "long")
#: Segment lengths [m] (docs/PAPERS.md §5).
SEGMENT_LENGTHS = {"short1": 4.2, "short2": 4.2, "long": 17.5}
#: Table 5 per (segment, direction): the 1st and 2nd modes' (frequency [Hz], modal mass [kg],
#: participation [-]). The long span's 1st vertical frequency is the text's 12.95 Hz (the table
#: rounds it to 12.9).
TABLE5 = {
    ("short1", "vertical"): ((81.1, 5379.9, 0.827), (86.1, 43.8, 0.007)),
    ("short2", "vertical"): ((98.0, 3893.5, 0.623), (129.9, 12.4, 0.018)),
    ("long", "vertical"): ((12.95, 20066.6, 0.675), (72.9, 2157.6, 0.075)),
    ("short1", "lateral"): ((48.7, 4187.9, 0.638), (67.7, 65.4, 0.010)),
    ("short2", "lateral"): ((58.2, 3811.3, 0.581), (79.6, 61.2, 0.009)),
    ("long", "lateral"): ((10.1, 19613.8, 0.662), (39.4, 2184.8, 0.077)),
}
#: Modes the modal model keeps per segment (the paper's eq. 21) [-].
KEPT = {"short1": 1, "short2": 1, "long": 2}
#: Finite elements per segment beam [-] (frequencies converged to < 1e-6 at 30).
ELEMENTS = 30

#: The calibrated layout (module docstring), per segment: mass per length [kg/m], the lumped
#: masses at x = 0 and x = ℓ [kg], and per direction EI [N·m²], the rotational springs at
#: x = 0 and x = ℓ [N·m/rad] and the end spring at x = ℓ [N/m].
LAYOUT = {
    "short1": {
        "mass_per_length": 1414.6, "end_masses": (245.7, 347.9),
        "vertical": {"EI": 8.814e8, "rotational": (5.742e8, 6.104e8), "end_spring": 1.303e9},
        "lateral": {"EI": 8.346e7, "rotational": (2.419e12, 2.419e12), "end_spring": 7.311e9},
    },
    "short2": {
        "mass_per_length": 1260.9, "end_masses": (779.2, 329.8),
        "vertical": {"EI": 3.259e8, "rotational": (4.740e10, 4.739e10), "end_spring": 5.062e9},
        "lateral": {"EI": 1.063e8, "rotational": (1.082e12, 1.082e12), "end_spring": 8.777e9},
    },
    "long": {
        "mass_per_length": 1370.5, "end_masses": (4818.5, 875.7),
        "vertical": {"EI": 6.453e10, "rotational": (1.678e9, 4.357e10), "end_spring": 3.973e7},
        "lateral": {"EI": 1.773e10, "rotational": (2.223e9, 6.580e9), "end_spring": 2.913e7},
    },
}  # fmt: skip

_DIRECTIONS = ("vertical", "lateral")


def entire_mass(segment: str) -> float:
    """Table 5's entire mass of a segment [kg]: the mean over both directions of the 1st mode's
    modal mass over its participation (module docstring). Source: docs/PAPERS.md §5 (Table 5)."""
    check_choice("segment", segment, SEGMENTS)
    return float(np.mean([TABLE5[(segment, d)][0][1] / TABLE5[(segment, d)][0][2]
                          for d in _DIRECTIONS]))  # fmt: skip


def _pack(layout: dict) -> jax.Array:
    v, lat = layout["vertical"], layout["lateral"]
    return jnp.log(jnp.asarray([
        layout["mass_per_length"], *layout["end_masses"],
        v["EI"], *v["rotational"], v["end_spring"],
        lat["EI"], *lat["rotational"], lat["end_spring"],
    ], dtype=float))  # fmt: skip


def _beam_from(theta, length, direction: str, elements: int) -> beams.Beam:
    p = jnp.exp(theta)
    o = 3 if direction == "vertical" else 7
    return beams.Beam(
        [length], p[o], p[0], ("pin", "spring"),
        support_stiffness=jnp.stack([0.0 * p[0], p[o + 3]]),
        rotational_stiffness=p[o + 1 : o + 3], point_masses=p[1:3],
        elements_per_segment=elements,
    )  # fmt: skip


def segment_beam(segment: str, direction: str, *, layout: dict | None = None,
                 elements: int = ELEMENTS) -> beams.Beam:  # fmt: skip
    """The beam of one segment in one direction [SI units per field] (module docstring):
    :data:`LAYOUT`, or ``layout`` (a dict of that form). Source: the calibrated layout of the
    module docstring (docs/PAPERS.md §5, Table 5)."""
    check_choice("segment", segment, SEGMENTS)
    check_choice("direction", direction, _DIRECTIONS)
    theta = _pack(LAYOUT[segment] if layout is None else layout)
    return _beam_from(theta, SEGMENT_LENGTHS[segment], direction, elements)


def korea_switch_girders(*, damping_ratio=0.02, elements: int = ELEMENTS, end_ramp=0.5,
                         layout: dict | None = None) -> ModalGirders:  # fmt: skip
    """The switch's eight modes from the segment beams, in the paper's eq. 21 order (1st vertical
    of short spans #1 and #2, 1st and 2nd vertical of the long span, then the same lateral), as
    :class:`~maglev_jax.guideway.girders.ModalGirders` with tabulated unit-amplitude shapes;
    every mode with the ``damping_ratio`` [-] (default 0.02: Table 6's ĉ/(2√(k̂m̂)) of its
    modes). ``layout``: a dict of segment layouts replacing :data:`LAYOUT`. ``end_ramp`` [m]:
    :attr:`ModalGirders.end_ramp`. Source: module docstring (docs/PAPERS.md §5, Tables 5–6)."""
    entries = []
    for direction in _DIRECTIONS:
        for k, seg in enumerate(SEGMENTS):
            lay = None if layout is None else layout[seg]
            entries.append((k, direction, segment_beam(seg, direction, layout=lay,
                                                       elements=elements), KEPT[seg]))  # fmt: skip
    lengths = tuple(SEGMENT_LENGTHS[s] for s in SEGMENTS)
    return ModalGirders.from_beams(lengths, entries, damping_ratio=damping_ratio,
                                   end_ramp=end_ramp)  # fmt: skip


def _model(theta, length, elements):
    out = []
    for d in _DIRECTIONS:
        m = beams.modes(_beam_from(theta, length, d, elements), 2)
        out += [m.frequencies_hz[0], m.frequencies_hz[1], m.effective_mass_fraction[0],
                m.effective_mass_fraction[1]]  # fmt: skip
    return jnp.stack(out + [m.total_mass])


def table5_comparison(*, layout: dict | None = None, elements: int = ELEMENTS) -> list[dict]:
    """Every Table 5 entry beside the beam model's: per (segment, direction, mode 1/2) the
    frequencies [Hz], participations [-] and effective modal masses [kg] of both, and whether
    the modal model keeps the mode. Source: module docstring (docs/PAPERS.md §5, Table 5)."""
    rows = []
    for seg in SEGMENTS:
        theta = _pack(LAYOUT[seg] if layout is None else layout[seg])
        y = np.asarray(_model(theta, SEGMENT_LENGTHS[seg], elements))
        for i, d in enumerate(_DIRECTIONS):
            for k in range(2):
                f, mass, part = TABLE5[(seg, d)][k]
                ours_p = float(y[4 * i + 2 + k])
                rows.append({
                    "segment": seg, "direction": d, "mode": k + 1, "kept": k < KEPT[seg],
                    "paper_hz": f, "ours_hz": float(y[4 * i + k]),
                    "paper_participation": part, "ours_participation": ours_p,
                    "paper_modal_mass_kg": mass, "ours_effective_mass_kg": ours_p * float(y[8]),
                    "entire_mass_kg": float(y[8]),
                })  # fmt: skip
    return rows


def _residuals(theta, segment: str, elements: int, pull: float):
    y = _model(theta, SEGMENT_LENGTHS[segment], elements)
    total = entire_mass(segment)
    r = []
    for i, d in enumerate(_DIRECTIONS):
        for k in range(KEPT[segment]):
            f, _, part = TABLE5[(segment, d)][k]
            r += [(y[4 * i + k] / f - 1.0) / 1e-3, (y[4 * i + 2 + k] - part) / 1e-3]
    r.append((y[8] / total - 1.0) / 1e-3)
    target = math.log(0.03 * total)
    r += [pull * (theta[1] - target), pull * (theta[2] - target)]
    if KEPT[segment] == 1:  # one mode per direction: prefer equal fixities and a stiff end spring
        for o in (3, 7):
            stiff = theta[o] + math.log(1e3 / SEGMENT_LENGTHS[segment] ** 3)
            r += [pull * (theta[o + 1] - theta[o + 2]), 0.3 * pull * (theta[o + 3] - stiff)]
    return jnp.stack(r)


def fit_segment(segment: str, start: dict | None = None, *, elements: int = ELEMENTS,
                pull: float = 0.3, max_steps: int = 400) -> dict:  # fmt: skip
    """Fit one segment's layout (module docstring) to Table 5 from ``start`` (a layout dict;
    default :data:`LAYOUT`'s) by Levenberg–Marquardt (optimistix) on the log parameters; returns
    the fitted layout dict [SI units per entry] — how :data:`LAYOUT` was made (from several
    starts; the best is stored). Source: module docstring (docs/PAPERS.md §5, Table 5)."""
    import optimistix as optx

    check_choice("segment", segment, SEGMENTS)
    theta0 = _pack(LAYOUT[segment] if start is None else start)
    solver = optx.LevenbergMarquardt(rtol=1e-10, atol=1e-10)
    sol = optx.least_squares(lambda th, _: _residuals(th, segment, elements, pull), solver,
                             theta0, max_steps=max_steps, throw=False)  # fmt: skip
    p = np.exp(np.asarray(sol.value))
    return {
        "mass_per_length": float(p[0]), "end_masses": (float(p[1]), float(p[2])),
        "vertical": {"EI": float(p[3]), "rotational": (float(p[4]), float(p[5])),
                     "end_spring": float(p[6])},
        "lateral": {"EI": float(p[7]), "rotational": (float(p[8]), float(p[9])),
                    "end_spring": float(p[10])},
    }  # fmt: skip
