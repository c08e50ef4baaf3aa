r"""Guideway irregularity models (spectra of guideway elevation / alignment errors)."""

from . import spectra

__all__ = ["spectra"]
