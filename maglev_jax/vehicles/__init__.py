"""Vehicle definitions shared by several models (docs/ARCHITECTURE.md): one vehicle, one set of
masses and force laws, whichever model (ride, take-off, six-dof) simulates it."""

from . import ga_urban_maglev

__all__ = ["ga_urban_maglev"]
