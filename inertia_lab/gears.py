"""The gear labels of the tested vehicle's planetary gearbox, shared by every room (a module
without imports, so that a node that only needs the labels starts fast)."""

from __future__ import annotations

__all__ = ['DRIVING_GEARS', 'GEARS', 'LOCKED_GEAR']

#: Gear states of the planetary gearbox (CVP), in the paper's order of testing labels.
GEARS: tuple[str, ...] = ('N', 'I', 'II', 'III', 'IV')
#: Gears in which the vehicle drives (δ is defined); N is not one of them.
DRIVING_GEARS: tuple[str, ...] = ('I', 'II', 'III', 'IV')
#: The gear of mechanical operation with the converter locked (δ_IVm).
LOCKED_GEAR = 'IV'
