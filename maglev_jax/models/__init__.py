"""Vehicle/guideway models, one module per model (ARCHITECTURE.md)."""

from . import heave2dof

__all__ = ["heave2dof"]
