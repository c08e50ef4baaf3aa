r"""Matplotlib helpers shared by the studies (compute → object → plot: these only draw).

Imported lazily by studies; the package itself never imports matplotlib at import time.
"""

from __future__ import annotations

import numpy as np

__all__ = ["use_agg", "band_chart", "save"]


def use_agg():
    """Select matplotlib's non-interactive Agg backend (scripts and tests write PNGs, no
    screen) and return ``matplotlib.pyplot``; no physical units."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def band_chart(ax, center_hz, band_rms, *, label=None, **kwargs):
    """Draw 1/3-octave band RMS values [m/s²] against band centre [Hz] on matplotlib log–log
    axes ``ax`` (the layout of GA Fig. 2 / docs/RIDE.md's one-third-octave bands); returns
    ``ax``."""
    ax.loglog(
        np.asarray(center_hz), np.asarray(band_rms), marker="o", ms=3.5, label=label, **kwargs
    )
    ax.set_xlabel("1/3-octave band centre frequency [Hz]")
    ax.set_ylabel("band RMS acceleration [m/s²]")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def save(fig, path, dpi=130):
    """Save the matplotlib ``fig`` to ``path`` (PNG at ``dpi`` [dots per inch]) and close it;
    returns the path; no physical units."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
