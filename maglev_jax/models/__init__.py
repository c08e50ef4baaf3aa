"""Vehicle/guideway models, one module per model (ARCHITECTURE.md)."""

from . import (
    active_heave,
    eds_rigid6dof,
    eds_takeoff,
    ems_switch,
    heave2dof,
    intercar_curving,
    transrapid_vertical,
)

__all__ = [
    "active_heave",
    "eds_rigid6dof",
    "eds_takeoff",
    "ems_switch",
    "heave2dof",
    "intercar_curving",
    "transrapid_vertical",
]
