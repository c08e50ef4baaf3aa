r"""Parameters of the six-dof GA vehicle (:class:`Params`, its preset), the state layout and the
names of its points and inputs (the package docstring, :mod:`maglev_jax.models.eds_rigid6dof`,
gives the model; GA §5.3–5.4, docs/PAPERS.md §1b–1d)."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._checks import (
    as_float,
    check_choice,
    check_finite,
    check_positive,
    check_range,
    is_concrete,
)
from ..._params import ParamModule
from ...constants import STANDARD_GRAVITY
from ...magnets import halbach
from ...vehicles import ga_urban_maglev as ga

__all__ = ["Params", "box_inertia", "KIND", "STATES", "PADS", "POINTS", "INPUTS"]

#: The model contract (docs/contract.md).
KIND = "time_domain"
_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
STATES = (
    tuple(f"frame_{d}" for d in _DOFS)
    + tuple(f"carbody_{d}" for d in _DOFS)
    + tuple(f"frame_{d}_rate" for d in _DOFS)
    + tuple(f"carbody_{d}_rate" for d in _DOFS)
)
#: Pads in order (x sign, y sign): front-left, front-right, rear-left, rear-right.
PADS = ("front_left", "front_right", "rear_left", "rear_right")
_PAD_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
#: Force points: two per pad, ``<pad>_1`` at 1/3 of the pad from its front end, ``<pad>_2`` at 2/3.
POINTS = tuple(f"{pad}_{k}" for pad in PADS for k in (1, 2))
_LEFT = np.array([0, 1, 4, 5])  # the points on the left rail
_RIGHT = np.array([2, 3, 6, 7])
#: Inputs of :func:`linearize`: the elevation under each force point [m], then the alignment at
#: the front and rear LSM points [m].
INPUTS = tuple(f"elevation_{p}" for p in POINTS) + ("alignment_front", "alignment_rear")
_CORNERS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
#: Front and rear force points (the LSM at each end sees the mean of their gaps).
_FRONT = np.array([0, 1, 2, 3])
_REAR = np.array([4, 5, 6, 7])
#: GA §5.3's secondary of the whole (two half-vehicle) model: eight corner springs and dampers,
#: 57 600 N/m and 5 500 N·s/m each; our rigid body has four corners, two on each.
_GA_CORNER_SPRINGS = 8
_GA_SPRING_RATE = 57600.0
_GA_DAMPING = 5500.0


def box_inertia(mass, length, width, height):
    r"""Principal inertias (I_xx, I_yy, I_zz) [kg·m²] of a uniform box of ``mass`` [kg] and
    edges ``length`` (x), ``width`` (y), ``height`` (z) [m]: I_xx = m(w² + h²)/12, etc. Source:
    assumed — GA gives no inertias (docs/PAPERS.md §1d); the uniform cuboid is our choice."""
    m, a, b, c = mass, length, width, height
    return np.array([m * (b**2 + c**2), m * (a**2 + c**2), m * (a**2 + b**2)]) / 12.0


class Params(ParamModule):
    r"""Parameters of the six-dof vehicle (GA §5.3–5.4, docs/PAPERS.md §1d; assumed values in the
    module docstring and docs/design-notes.md "Six-dof bodies"), SI units. Float fields are arrays
    (differentiable); ``point_fractions`` is static structure. Concrete values are validated
    (``ValueError`` naming the field), including the pad layout against the vehicle's size."""

    m_carbody: jax.Array = eqx.field(converter=as_float)
    """Sprung mass: car body, car-body base and payload [kg] (GA §5.3: 6 800 + 4 840 = 11 640
    full; ``vehicles.ga_urban_maglev.sprung_mass``)."""
    m_frame: jax.Array = eqx.field(converter=as_float)
    """Magnetic frame: the levitation primary [kg] (GA §5.3: 4 860)."""
    I_carbody: jax.Array = eqx.field(converter=as_float)
    """Car-body principal inertias (I_xx, I_yy, I_zz) [kg·m²] (assumed: uniform box)."""
    I_frame: jax.Array = eqx.field(converter=as_float)
    """Frame principal inertias (I_xx, I_yy, I_zz) [kg·m²] (assumed: uniform box)."""
    k_secondary: jax.Array = eqx.field(converter=as_float)
    """Per-corner secondary stiffness (k_x, k_y, k_z) [N/m] (GA §5.3: two of the paper's eight
    57 600 N/m springs per corner, k_z = 115 200 full; k_x, k_y assumed)."""
    c_secondary: jax.Array = eqx.field(converter=as_float)
    """Per-corner secondary damping (c_x, c_y, c_z) [N·s/m] (GA §5.3: two 5 500 N·s/m dampers
    per corner, c_z = 11 000; c_x, c_y assumed)."""
    secondary_x: jax.Array = eqx.field(converter=as_float)
    """Half the longitudinal spacing of the secondary corners [m] (assumed 5.0)."""
    secondary_y: jax.Array = eqx.field(converter=as_float)
    """Half the lateral spacing of the secondary corners [m] (assumed 1.1)."""
    carbody_height: jax.Array = eqx.field(converter=as_float)
    """Height of the car body's CG above the secondary plane [m] (assumed 1.2)."""
    frame_to_secondary: jax.Array = eqx.field(converter=as_float)
    """Height of the secondary plane above the frame's CG [m] (assumed 0.3)."""
    magnet_depth: jax.Array = eqx.field(converter=as_float)
    """Depth of the magnet/LSM/wheel force plane below the frame's CG [m] (assumed 0.3)."""
    pad_x: jax.Array = eqx.field(converter=as_float)
    """Distance of the front and rear pad centres from the vehicle centre [m] (assumed 3.0:
    under the two 6 m half-bodies)."""
    pad_length: jax.Array = eqx.field(converter=as_float)
    """Pad length L_p [m] (GA: nine 0.4 m wavelengths, 3.6)."""
    rail_y: jax.Array = eqx.field(converter=as_float)
    """Lateral distance of the pads (levitation rails) from the centreline [m] (assumed 1.0)."""
    length: jax.Array = eqx.field(converter=as_float)
    """Vehicle length [m] (GA: 12)."""
    width: jax.Array = eqx.field(converter=as_float)
    """Vehicle width [m] (GA: 2.6)."""
    thrust_a: jax.Array = eqx.field(converter=as_float)
    """LSM position gain a of GA eq. 21 [N/m] (0.5e6)."""
    thrust_b: jax.Array = eqx.field(converter=as_float)
    """LSM motor damping b of GA eq. 21 [N·s/m] (GA: 0 or 20 000; preset 20 000)."""
    wheel_gap: jax.Array = eqx.field(converter=as_float)
    """Upper air clearance at which the landing wheels touch [m] (2.94 mm: the gap at which the
    LSM attraction is GA §2's 20 % at rest, ``halbach.lsm_rest_gap``)."""
    k_wheel: jax.Array = eqx.field(converter=as_float)
    """Contact stiffness per wheel [N/m] (four wheels; 1e8/4 as ``eds_takeoff``)."""
    c_wheel: jax.Array = eqx.field(converter=as_float)
    """Contact damping per wheel [N·s/m] (1.3e6/4 as ``eds_takeoff``)."""
    wheel_width: jax.Array = eqx.field(converter=as_float)
    """Smoothing length of the wheel contact [m] (1e-4)."""
    cabin_point: jax.Array = eqx.field(converter=as_float)
    """Cabin centre in car-body axes from its CG [m] (default: the CG)."""
    gravity: jax.Array = eqx.field(converter=as_float)
    """g [m/s²]."""
    halbach: halbach.HalbachParams
    """Nested structure: the Halbach force law, whole-vehicle footprint (docs/PAPERS.md §1b; units
    on its fields); each point takes 1/8."""
    lsm: halbach.LSMLift
    """Nested structure: the LSM attraction against the gap (GA §2, :class:`halbach.LSMLift`;
    units on its fields); each LSM point takes half, at the mean gap of its end's four points."""
    point_fractions: tuple[float, float] = eqx.field(static=True, default=(1 / 3, 2 / 3))
    """Positions of the two force points along each pad, from its front end, as fractions of the
    pad length [-] (GA: 1/3, 2/3). Static structure."""

    def __check_init__(self):
        for name in ("m_carbody", "m_frame", "gravity", "k_wheel", "wheel_width", "thrust_a"):
            check_positive(name, getattr(self, name))
        for name, unit in (("I_carbody", "kg m^2"), ("I_frame", "kg m^2"),
                           ("k_secondary", "N/m")):  # fmt: skip
            _check_vector3(name, getattr(self, name))
            check_positive(name, getattr(self, name), unit=unit)
        _check_vector3("c_secondary", self.c_secondary)
        _check_vector3("cabin_point", self.cabin_point)
        check_positive("c_secondary", self.c_secondary, allow_zero=True, unit="N s/m")
        check_finite("cabin_point", self.cabin_point)
        for name in ("c_wheel", "thrust_b"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("secondary_x", "secondary_y", "carbody_height", "pad_x", "pad_length",
                     "rail_y", "length", "width"):  # fmt: skip
            check_positive(name, getattr(self, name), unit="m")
        for name in ("frame_to_secondary", "magnet_depth"):
            check_finite(name, getattr(self, name))
        fr = self.point_fractions
        if len(fr) != 2 or not all(0.0 < float(f) < 1.0 for f in fr) or not fr[0] < fr[1]:
            raise ValueError(
                f"point_fractions must be two increasing fractions of the pad length in (0, 1); "
                f"got {fr!r}"
            )
        if is_concrete(self.wheel_gap):
            check_range("wheel_gap", self.wheel_gap, 1e-4, float(self.halbach.gap_max), unit="m")
        _check_layout(self)

    @classmethod
    def ga_urban_maglev(cls, load: str = "full", **overrides) -> Params:
        r"""The GA Urban Maglev six-dof vehicle (module docstring; GA §2, §5.3), ``load``
        ``"full"`` (default: the paper's 16 500 kg six-dof vehicle), ``"half"`` or ``"empty"``.

        Masses from :mod:`maglev_jax.vehicles.ga_urban_maglev`: the frame is the 4 860 kg
        levitation primary, the car body the sprung mass (car body + base + payload: 11 640,
        8 140, 4 640 kg). Secondary: GA §5.3's eight corner springs and dampers (two half
        vehicles × four corners, 57 600 N/m and 5 500 N·s/m each) on our four corners, two per
        corner: k_z = 115 200 N/m, c_z = 11 000 N·s/m — on 11 640 kg 1.00 Hz and ζ = 0.30, the
        paper's "nominal natural frequency of 1 Hz and 30 % damping". For a lighter load k_z is
        levelled ∝ the sprung mass (air springs re-pressurised to the ride height, GA §3.3, as
        ``vehicles.ga_urban_maglev.secondary``), the dampers kept; k_y = k_z (assumed), k_x,
        c_x for the traction links (assumed). LSM attraction against the gap (GA §2,
        ``halbach.LSMLift.ga_urban_maglev()``), wheels touching at its 20 %-at-rest gap
        (2.94 mm). Keyword overrides replace fields (e.g. ``thrust_b=0.0``)."""
        check_choice("load", load, ga.LOADS)
        m_c, m_f = ga.sprung_mass(load), ga.PRIMARY_MASS
        pairs = _GA_CORNER_SPRINGS / 4  # the paper's springs per corner of our rigid body
        k_z = pairs * _GA_SPRING_RATE * m_c / ga.sprung_mass("full")
        c_z = pairs * _GA_DAMPING
        lsm = halbach.LSMLift.ga_urban_maglev()
        values = dict(
            m_carbody=m_c, m_frame=m_f,
            I_carbody=box_inertia(m_c, 12.0, 2.6, 2.4), I_frame=box_inertia(m_f, 12.0, 2.6, 0.6),
            k_secondary=(2.5e6, k_z, k_z), c_secondary=(5500.0, c_z, c_z),
            secondary_x=5.0, secondary_y=1.1, carbody_height=1.2, frame_to_secondary=0.3,
            magnet_depth=0.3, pad_x=3.0, pad_length=3.6, rail_y=1.0, length=12.0, width=2.6,
            thrust_a=0.5e6, thrust_b=20000.0,
            wheel_gap=halbach.lsm_rest_gap(lsm), k_wheel=1e8 / 4, c_wheel=1.3e6 / 4,
            wheel_width=1e-4, cabin_point=(0.0, 0.0, 0.0), gravity=STANDARD_GRAVITY,
            halbach=halbach.HalbachParams.ga_urban_maglev(), lsm=lsm,
        )  # fmt: skip
        return cls(**{**values, **overrides})

    @property
    def mass(self) -> jax.Array:
        """Total mass m_c + m_f [kg]."""
        return self.m_carbody + self.m_frame


def _check_layout(self: Params):
    """ValueError unless the pads and secondary corners fit the vehicle (concrete values)."""
    names = ("pad_x", "pad_length", "rail_y", "length", "width", "secondary_x",
             "secondary_y")  # fmt: skip
    if not is_concrete(tuple(getattr(self, n) for n in names)):
        return
    v = {n: float(np.asarray(getattr(self, n))) for n in names}
    half_l, half_w = v["length"] / 2, v["width"] / 2
    if v["pad_x"] + v["pad_length"] / 2 > half_l * (1 + 1e-12):
        raise ValueError(
            f"pad_x + pad_length/2 = {v['pad_x'] + v['pad_length'] / 2!r} m must not exceed "
            f"length/2 = {half_l!r} m: the pads (centres at ±pad_x = ±{v['pad_x']!r} m, "
            f"{v['pad_length']!r} m long) do not fit the vehicle length"
        )
    if v["pad_x"] < v["pad_length"] / 2 * (1 - 1e-12):
        raise ValueError(
            f"pad_x = {v['pad_x']!r} m must be >= pad_length/2 = {v['pad_length'] / 2!r} m: "
            "the front and rear pads would overlap"
        )
    for name, limit, what in (
        ("rail_y", half_w, "width/2"),
        ("secondary_x", half_l, "length/2"),
        ("secondary_y", half_w, "width/2"),
    ):
        if v[name] > limit * (1 + 1e-12):
            raise ValueError(
                f"{name} = {v[name]!r} m must not exceed {what} = {limit!r} m (it must lie "
                "within the vehicle)"
            )


def _check_vector3(name, x):
    if jnp.shape(x) != (3,):
        raise ValueError(
            f"{name} must be a 3-vector (x, y, z components); got shape {jnp.shape(x)}"
        )
