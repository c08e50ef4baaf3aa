r"""Guideway models: irregularity spectra and profiles, horizontal alignments and the segmented
switch (geometry), flexible girders (modal), girder modes from finite-element beam models
(beams), and vehicle–guideway contact laws."""

from . import beams, contact, geometry, girders, profiles, spectra

__all__ = ["beams", "contact", "geometry", "girders", "profiles", "spectra"]
