"""Gear-select logic of the hydraulic unit: which clutch is filled, which gear is engaged.

Gear ``N`` needs no clutch; gears ``I``–``IV`` each need their clutch filled above the
engagement threshold. A shift vents the engaged clutch (the gear counts as released, i.e. ``N``,
once its pressure is below the release threshold) and then fills the commanded one. Commands
naming an unknown gear, or given while the sprocket turns, are refused with a reason.
"""

from __future__ import annotations

from dataclasses import dataclass

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.hydraulics import ClutchFill, PressureCurve
from inertia_lab.gears import GEARS

__all__ = ['CommandResult', 'GearSelector', 'GearSelectorConfig', 'GearSelectorState']


@dataclass(frozen=True)
class GearSelectorConfig:
    """Thresholds of the gear-select unit (gauge pressures, Pa).

    Attributes:
        curve: Pressure build-up and decay.
        engage_threshold_pa: Clutch pressure above which the gear counts as engaged.
        release_threshold_pa: Clutch pressure below which a vented gear counts as released.
        initial_gear: Gear at start (its clutch full unless ``N``).
    """

    curve: PressureCurve
    engage_threshold_pa: float = 0.9e6
    release_threshold_pa: float = 0.05e6
    initial_gear: str = 'N'

    def __post_init__(self) -> None:
        if not 0 < self.engage_threshold_pa < self.curve.supply_pa:
            raise ConfigError(
                f'`engage_threshold_pa` must be in (0, supply_pa={self.curve.supply_pa:g}), '
                f'got {self.engage_threshold_pa!r}')
        if not 0 < self.release_threshold_pa < self.engage_threshold_pa:
            raise ConfigError(
                f'`release_threshold_pa` must be in (0, engage_threshold_pa='
                f'{self.engage_threshold_pa:g}), got {self.release_threshold_pa!r}')
        if self.initial_gear not in GEARS:
            raise ConfigError(f'`initial_gear` must be one of {", ".join(GEARS)}, got '
                              f'{self.initial_gear!r}')


@dataclass(frozen=True)
class CommandResult:
    """Answer to a gear command: accepted or refused, and why."""

    accepted: bool
    message: str


@dataclass(frozen=True)
class GearSelectorState:
    """What the unit shows at an instant.

    Attributes:
        engaged: Engaged gear label.
        commanded: Last accepted command.
        pressure_pa: Gauge pressure in the active clutch (Pa).
        shifting: True until the commanded gear is engaged.
    """

    engaged: str
    commanded: str
    pressure_pa: float
    shifting: bool


class GearSelector:
    """The unit's state machine, advanced by :meth:`update` in lab time (s)."""

    def __init__(self, config: GearSelectorConfig, t0_s: float = 0.0) -> None:
        self.config = config
        gear = config.initial_gear
        full = config.curve.supply_pa if gear != 'N' else 0.0
        self._engaged = gear
        self._commanded = gear
        self._clutch = ClutchFill(config.curve, full, filling=gear != 'N', t0_s=t0_s)
        self._venting = False

    def command(self, gear: str, t_s: float, sprocket_turning: bool) -> CommandResult:
        """Command ``gear`` at lab time ``t_s``; refused if unknown or the sprocket turns."""
        if gear not in GEARS:
            return CommandResult(False, f"unknown gear {gear!r}; allowed: {', '.join(GEARS)}")
        if sprocket_turning:
            return CommandResult(False, f'cannot shift to {gear} while the drive sprocket turns')
        state = self.update(t_s)
        if gear == self._commanded:
            what = 'commanded' if state.shifting else 'engaged'
            return CommandResult(True, f'{gear} already {what}')
        self._commanded = gear
        if state.engaged != 'N' or (not self._venting and self._clutch.filling):
            # Vent the clutch that holds pressure; the new one fills once it is released.
            self._clutch = ClutchFill(self.config.curve, state.pressure_pa, False, t_s)
            self._venting = True
        else:
            self._start_fill(t_s)
        return CommandResult(True, f'shifting to {gear}')

    def _start_fill(self, t_s: float) -> None:
        self._venting = False
        filling = self._commanded != 'N'
        self._clutch = ClutchFill(self.config.curve, 0.0, filling, t_s)
        if not filling:
            self._engaged = 'N'

    def update(self, t_s: float) -> GearSelectorState:
        """Advance to lab time ``t_s`` and return the state."""
        if self._venting:
            released_at = self._clutch.crossing_time_s(self.config.release_threshold_pa)
            if released_at <= t_s:
                self._engaged = 'N'
                self._start_fill(released_at)
        if not self._venting and self._clutch.filling and self._engaged != self._commanded:
            if self._clutch.crossing_time_s(self.config.engage_threshold_pa) <= t_s:
                self._engaged = self._commanded
        p = self._clutch.pressure_pa(t_s)
        shifting = self._engaged != self._commanded
        return GearSelectorState(self._engaged, self._commanded, p, shifting)
