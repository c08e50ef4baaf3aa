r"""Guideway irregularity models (spectra of guideway elevation / alignment errors)."""

from . import profiles, spectra

__all__ = ["profiles", "spectra"]
