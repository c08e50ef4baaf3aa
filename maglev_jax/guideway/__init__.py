r"""Guideway models: irregularity spectra and profiles, horizontal alignments and the segmented
switch (geometry), flexible girders (modal), girder modes from finite-element beam models
(beams), the switch's calibrated segment beams (switch_girders), elastic Transrapid girders on
bearings (elastic), and vehicle–guideway contact laws."""

from . import beams, contact, elastic, geometry, girders, profiles, spectra, switch_girders

__all__ = ["beams", "contact", "elastic", "geometry", "girders", "profiles", "spectra",
           "switch_girders"]  # fmt: skip
