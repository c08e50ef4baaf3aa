r"""The GA Urban Maglev vehicle, defined once for the ride, take-off and six-dof models (GA
§2, §3.3, §5.3; docs/PAPERS.md §1; docs/design-notes.md "One GA vehicle").

Masses (GA §2, §3.4, §5.3)
--------------------------
The paper gives the vehicle 16 500 kg fully loaded, 9 500 kg empty (the 7 000 kg between them is
its 100 passengers at 70 kg) and, for the ride study, "a half-full vehicle (m2 = 13 000 kg)" —
which is (9 500 + 16 500)/2, the half-full vehicle's *total* mass. The six-dof model splits the
full vehicle into 6 800 kg car body, 4 840 kg car-body base and 4 860 kg levitation primary. One
vehicle therefore has the primary m1 = 4 860 kg under a sprung mass of total − 4 860 kg: 4 640,
8 140 and 11 640 kg empty, half full and full (:func:`sprung_mass`). (Using 13 000 kg as the car
body alone, as the eq. 8 reading did, makes the half-full vehicle 17 860 kg, heavier than the
full one.) On 8 140 kg, GA eq. 8's secondary (k2 = 3.317e5 N/m, c2 = 2.8e4 N·s/m) gives 1.02 Hz
and ζ = 0.27 — the paper's "about 30 %" and "~1 Hz" — where 13 000 kg gave 0.80 Hz and 0.21.

Secondary per load (GA §3.3: "corrections ... adjusted the spring constant for the pressure
variations that will be necessary to adjust the ride height for the range of passenger
loads"): the levelled air spring's stiffness scales with the load it carries, k2 ∝ m2 (constant
natural frequency), from eq. 8's value at half load; the hydraulic dampers keep c2. At full load
this gives 4.74e5 N/m, within 3 % of the six-dof model's eight corner springs (8 × 57 600 =
4.61e5 N/m), which the paper chose for "1 Hz ... the same as for the one dimensional model".

Primary (GA §3.3, eq. 8; §2)
----------------------------
The primary spring is the levitation's heave stiffness at its equilibrium for the speed and the
load: :func:`maglev_jax.magnets.halbach.levitation_stiffness` — the Halbach arrays (GA eqs.
9–10, whole-vehicle footprint) plus the LSM attraction that grows with the gap (GA §2: 20 % of
the weight at rest, 40 % at 25 mm; :class:`~maglev_jax.magnets.halbach.LSMLift`). It depends on
speed, as the paper says: 1.00e7 N/m at 9 m/s, 1.27e7 at 20 m/s, 1.34e7 at 45 m/s for the
half-full vehicle. The paper's eq. 8 prints k1(20 m/s) = 2.728e7 N/m, a series combination of
the magnetic spring with the array support and the track, so at most the magnetic stiffness;
our force law's magnetic stiffness is 1.27e7 N/m, so eq. 8 and the force law cannot both hold.
We keep the force law (its footprint reading also gives the paper's lift-off near 3 s and the
nominal gap near 25 mm) and report eq. 8's value beside it (:data:`EQ8_K1`).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from .._checks import check_choice, is_concrete
from ..constants import STANDARD_GRAVITY
from ..magnets import halbach

__all__ = [
    "LOADS",
    "TOTAL_MASS",
    "PRIMARY_MASS",
    "CARBODY_MASS",
    "CARBODY_BASE_MASS",
    "EQ8_K1",
    "EQ8_K2",
    "EQ8_C2",
    "total_mass",
    "sprung_mass",
    "secondary",
    "levitation",
    "levitated_gap",
    "primary_stiffness",
    "heave2dof_fields",
    "suspension_fields",
]

#: Load cases of the ride study (GA §3.4).
LOADS = ("empty", "half", "full")
#: Vehicle mass by load [kg] (GA §2: 16 500 full; §3.4: 9 500 empty, 13 000 half full).
TOTAL_MASS = {"empty": 9500.0, "half": 13000.0, "full": 16500.0}
#: Levitation primary (magnet frame) [kg] (GA §5.3).
PRIMARY_MASS = 4860.0
#: Car body of the full vehicle [kg] (GA §5.3).
CARBODY_MASS = 6800.0
#: Car-body base [kg] (GA §5.3), sprung with the car body.
CARBODY_BASE_MASS = 4840.0
#: GA eq. 8's printed primary stiffness at 20 m/s [N/m] (not used by the vehicle: module docstring).
EQ8_K1 = 2.728e7
#: GA eq. 8's secondary stiffness, half-full vehicle [N/m].
EQ8_K2 = 3.317e5
#: GA eq. 8's secondary damping [N·s/m].
EQ8_C2 = 2.8e4


def total_mass(load: str) -> float:
    """Vehicle mass [kg] for ``load`` in :data:`LOADS` (GA §2, §3.4)."""
    check_choice("load", load, LOADS)
    return TOTAL_MASS[load]


def sprung_mass(load: str) -> float:
    """Sprung mass (car body, base and payload) [kg]: total − 4 860 kg primary (GA §3.4, §5.3;
    module docstring): 4 640, 8 140, 11 640 kg."""
    return total_mass(load) - PRIMARY_MASS


def secondary(load: str) -> dict:
    """The secondary for ``load``: ``{"k2": [N/m], "c2": [N·s/m]}`` — GA eq. 8's k2 levelled to
    the load (k2 ∝ sprung mass, GA §3.3's pressure correction) and eq. 8's c2 (module
    docstring)."""
    return {"k2": EQ8_K2 * sprung_mass(load) / sprung_mass("half"), "c2": EQ8_C2}


def levitation(lsm: str = "gap", **halbach_overrides) -> tuple:
    """``(HalbachParams, LSMLift)`` of the vehicle (GA eqs. 9–10, §2): the Halbach preset (keyword
    overrides go to it) and the LSM attraction, ``lsm="gap"`` (grows with the gap, default) or
    ``"constant"`` (40 % at every gap). No physical units of its own (the parameters carry
    theirs)."""
    return (
        halbach.HalbachParams.ga_urban_maglev(**halbach_overrides),
        halbach.LSMLift.ga_urban_maglev(lsm),
    )


def levitated_gap(speed, load: str = "half", *, lsm: str = "gap", gravity=STANDARD_GRAVITY):
    """Upper air clearance [m] of the vehicle levitated at ``speed`` [m/s] with ``load`` (GA eqs.
    9–10 and §2, :func:`maglev_jax.magnets.halbach.levitated_gap`)."""
    hb, ls = levitation(lsm)
    return halbach.levitated_gap(hb, ls, speed, total_mass(load) * gravity)


def primary_stiffness(speed, load: str = "half", *, lsm: str = "gap", gravity=STANDARD_GRAVITY):
    """The primary (levitation) stiffness k1 [N/m] at ``speed`` [m/s] and ``load``: the heave
    stiffness of Halbach lift plus LSM attraction at the levitated gap (GA §3.3; module
    docstring)."""
    hb, ls = levitation(lsm)
    return halbach.levitation_stiffness(hb, ls, speed, total_mass(load) * gravity)


def _cubic(speed, load, lsm, gravity):
    hb, ls = levitation(lsm)
    weight = total_mass(load) * gravity
    v = jnp.asarray(speed, dtype=jnp.result_type(float))
    gap = jax.lax.stop_gradient(halbach.levitated_gap(hb, ls, v, weight))

    def force(g):
        return halbach.levitation_lift(hb, ls, g, v)

    d2 = jax.grad(jax.grad(force))(gap)
    d3 = jax.grad(jax.grad(jax.grad(force)))(gap)
    return -d2 / 2.0, -d3 / 6.0


def heave2dof_fields(load: str = "half", speed=20.0, *, primary: str = "linear",
                     lsm: str = "gap", gravity=STANDARD_GRAVITY) -> dict:  # fmt: skip
    r"""The fields of ``models.heave2dof.Params`` for this vehicle at ``speed`` [m/s] and ``load``
    (GA eq. 5/8 with the module docstring's masses, secondary and primary; no physical units of
    its own — each field in its unit): m1 = 4 860 kg, m2 = :func:`sprung_mass`, k1 =
    :func:`primary_stiffness`, c1 = 0 (GA: no magnetic damping), k2, c2 = :func:`secondary`.
    ``primary="cubic"`` adds the cubic Taylor polynomial of the levitation force about the
    equilibrium (GA §3.3's "third degree polynomial ... fit to the non-linear primary spring"):
    F1 = −(k1 δ + k12 δ² + k13 δ³) with k12 = −T''/2 [N/m²], k13 = −T'''/6 [N/m³], T the total
    lift against the gap (autodiff)."""
    check_choice("primary", primary, ("linear", "cubic"))
    check_choice("load", load, LOADS)
    check_choice("lsm", lsm, ("gap", "constant"))
    if is_concrete((speed, gravity)) and jnp.ndim(speed) == 0 and jnp.ndim(gravity) == 0:
        # a preset at a concrete speed: computed once (eagerly, even inside a trace) and cached
        return dict(_concrete_fields(load, float(speed), primary, lsm, float(gravity)))
    return _fields(load, speed, primary, lsm, gravity)


@functools.lru_cache(maxsize=256)
def _concrete_fields(load, speed, primary, lsm, gravity):
    with jax.ensure_compile_time_eval():
        return {k: float(v) for k, v in _fields(load, speed, primary, lsm, gravity).items()}


def suspension_fields(load: str = "half", k1=0.0) -> dict:
    """The ``models.heave2dof.Params`` fields of this vehicle for ``load`` with a given primary
    stiffness ``k1`` [N/m] (linear primary, c1 = 0; masses and secondary as the module docstring,
    GA eq. 8, §3.3–3.4; no physical units of its own — each field in its unit)."""
    return {"m1": PRIMARY_MASS, "m2": sprung_mass(load), "k1": k1, "c1": 0.0, **secondary(load),
            "k1_2": 0.0, "k1_3": 0.0}  # fmt: skip


def _fields(load, speed, primary, lsm, gravity):
    fields = suspension_fields(load, primary_stiffness(speed, load, lsm=lsm, gravity=gravity))
    if primary == "cubic":
        fields["k1_2"], fields["k1_3"] = _cubic(speed, load, lsm, gravity)
    return fields
