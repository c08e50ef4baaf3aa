"""Vehicle/guideway models, one module per model (docs/ARCHITECTURE.md), all on one contract
(docs/contract.md): ``Params`` with presets, ``KIND``, and either ``state_space(params)`` or
``vector_field``/``outputs`` on ``Args(params, drive, excitation)`` with ``initial_state`` and
``run``."""

from ..drives import Args
from . import (
    active_heave,
    eds_rigid6dof,
    eds_takeoff,
    ems_guideway,
    ems_switch,
    heave2dof,
    intercar_curving,
    transrapid_vertical,
)

__all__ = [
    "Args",
    "active_heave",
    "eds_rigid6dof",
    "eds_takeoff",
    "ems_guideway",
    "ems_switch",
    "heave2dof",
    "intercar_curving",
    "transrapid_vertical",
]
