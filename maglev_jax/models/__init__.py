"""Vehicle/guideway models, one module per model (ARCHITECTURE.md)."""

from . import active_heave, heave2dof

__all__ = ["active_heave", "heave2dof"]
