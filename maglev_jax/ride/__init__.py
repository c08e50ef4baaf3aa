r"""Ride quality from frequency responses and PSDs: spectra, ISO 2631 and Sperling.

``ride`` knows nothing of vehicle models; it takes frequency responses, one-sided PSD arrays and
frequency grids (docs/RIDE.md). Submodules:

* :mod:`~maglev_jax.ride.spectra` — response PSDs, RMS, one-third-octave band RMS, PSD unit
  conversions (re-exported here);
* :mod:`~maglev_jax.ride.iso2631` — ISO 2631-1:1997 weightings (Wk, Wd, Wb), weighted RMS,
  comfort phrases, ISO 2631 (1978) band limits;
* :mod:`~maglev_jax.ride.sperling` — Sperling weighting and ride index Wz.
"""

from . import iso2631, spectra, sperling
from .spectra import (
    Bands,
    band_rms,
    ga_rms_at,
    psd_per_hz,
    psd_per_rad_s,
    response_psd,
    rms,
    third_octave_bands,
)

__all__ = [
    "iso2631",
    "sperling",
    "spectra",
    "Bands",
    "band_rms",
    "psd_per_hz",
    "psd_per_rad_s",
    "ga_rms_at",
    "response_psd",
    "rms",
    "third_octave_bands",
]
