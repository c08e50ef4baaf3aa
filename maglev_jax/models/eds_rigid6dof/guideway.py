r"""The guideway under the six-dof vehicle: :class:`Guideway`, the left/right rail elevation and
alignment profiles looked up at each force point (GA eq. 7's pad averaging; docs/PAPERS.md
§1b–1d)."""

from __future__ import annotations

import equinox as eqx
import numpy as np

from ..._interp import hermite_lookup, hermite_tangents
from ...guideway.profiles import Profile
from .params import Params

__all__ = ["Guideway"]

class Guideway(eqx.Module):
    r"""Guideway irregularities under the vehicle: ``left`` and ``right`` rail elevation
    :class:`~maglev_jax.guideway.profiles.Profile`\ s [m] (independent rails; pass the same
    profile twice for symmetric excitation) and an optional ``alignment`` profile [m] (lateral
    offset of the guideway/LSM centreline, positive to the left: its ``alignment`` component if
    it has one, else its samples), looked up at absolute x [m].

    The lookup is the profiles' own C¹ cubic Hermite interpolant (``Profile.value``), with the
    node tangents computed once here instead of at every evaluation of the vector field (they
    are O(n) per call otherwise, which dominated the cost of a solve). Outside a profile's range
    the value is held (clipped), as ``Profile.value`` does under ``jit``.
    """

    left: Profile
    """Nested structure: the left rail's elevation :class:`Profile` [m]."""
    right: Profile
    """Nested structure: the right rail's elevation :class:`Profile` [m]."""
    alignment: Profile | None
    """Nested structure: the alignment :class:`Profile` [m] (positive to the left), or ``None``."""
    samples: tuple
    """Cached (left, right, lateral) sample arrays [m] (lateral ``None`` without alignment)."""
    tangents: tuple
    """Cached Hermite node tangents of ``samples`` [m] (:func:`hermite_tangents`)."""

    def __init__(self, left, right, alignment=None):
        for name, prof in (("left", left), ("right", right)):
            if not isinstance(prof, Profile):
                raise TypeError(f"{name} must be a guideway.profiles.Profile")
        if alignment is not None and not isinstance(alignment, Profile):
            raise TypeError("alignment must be None or a guideway.profiles.Profile")
        self.left, self.right, self.alignment = left, right, alignment
        lateral = None
        if alignment is not None:
            lateral = alignment.elevation if alignment.alignment is None else alignment.alignment
        self.samples = (left.elevation, right.elevation, lateral)
        self.tangents = tuple(None if y is None else hermite_tangents(y) for y in self.samples)

    @classmethod
    def seen_by_pads(cls, params: Params, left, right, alignment=None) -> Guideway:
        r"""The profiles as the force points see them: each rail's elevation moving-averaged over
        half a pad (``pad_length/2``: each of a pad's two points stands for half of it; the
        pad-averaging of GA eq. 7 at the points' resolution) and the alignment over a whole pad
        (each LSM point stands for a pad-length of the LSM array). ``Profile.averaged`` is exact
        for the interpolant; the valid range shrinks by half the window at each end."""
        lp = float(np.asarray(params.pad_length))
        return cls(
            left.averaged(lp / 2),
            right.averaged(lp / 2),
            None if alignment is None else alignment.averaged(lp),
        )

    def span(self):
        """The x range [m] on which every profile is defined."""
        profs = [self.left, self.right] + ([self.alignment] if self.alignment is not None else [])
        lo = max(float(np.asarray(p.x0)) for p in profs)
        hi = min(float(np.asarray(p.x0)) + float(np.asarray(p.length)) for p in profs)
        return lo, hi

    def lookup(self, which: str, x, speed):
        """``(value [m], rate [m/s])`` of profile ``which`` (``"left"``, ``"right"``,
        ``"alignment"``) at ``x`` [m] for a point moving at ``speed`` [m/s] along x."""
        i = ("left", "right", "alignment").index(which)
        prof = (self.left, self.right, self.alignment)[i]
        value, slope = hermite_lookup(self.samples[i], self.tangents[i], prof.x0, prof.dx, x)
        return value, speed * slope
