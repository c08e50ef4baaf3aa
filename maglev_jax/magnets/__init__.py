r"""Magnet force laws, one module per magnet technology (docs/ARCHITECTURE.md).

- :mod:`~maglev_jax.magnets.halbach`: GA Urban Maglev dual-Halbach EDS lift and drag, LSM guidance
  and lift curve fits.
- :mod:`~maglev_jax.magnets.ems`: the EMS electromagnet (force, inductance, voltage equation,
  linearisation, vertical/lateral split) of the Korean urban maglev.
- :mod:`~maglev_jax.magnets.transrapid`: the Transrapid magnet's pole/slot force variation and
  girder run-on/run-off factors (Hägele & Dignath 2008).
"""

from . import ems, halbach, transrapid

__all__ = ["ems", "halbach", "transrapid"]
