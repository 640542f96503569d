"""External pressure source of the hydraulic gear-select unit (paper Section 5.1.1, Fig. 16).

With the engine stopped there is no control pressure, so an external source fills the clutch
of the commanded gear. Pressure builds and decays either first-order (time constants) or along
a tabulated curve (gauge pressure against time since the command). A gear counts as engaged only
once its clutch pressure exceeds the engagement threshold; a clutch being vented counts as
released once its pressure falls below the release threshold. Pressures here are gauge (Pa);
the node adds atmospheric pressure where a message wants absolute pressure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from inertia_lab.errors import ConfigError

__all__ = ['ClutchFill', 'PressureCurve', 'PressureModel']


class PressureModel(StrEnum):
    """How pressure follows a command."""

    FIRST_ORDER = 'first_order'
    TABULATED = 'tabulated'


@dataclass(frozen=True)
class PressureCurve:
    """Pressure build-up and decay of the external source.

    Attributes:
        supply_pa: Supply (full) gauge pressure (Pa), > 0.
        model: First-order or tabulated.
        rise_time_constant_s: First-order fill time constant (s), > 0.
        decay_time_constant_s: First-order vent time constant (s), > 0.
        rise_table_s: Tabulated fill: times since command (s), increasing, starting at 0.
        rise_table_fraction: Tabulated fill: pressure / supply at those times, non-decreasing in
            [0, 1]; the decay mirrors it (1 − fraction of the initial pressure).
    """

    supply_pa: float = 1.2e6
    model: PressureModel = PressureModel.FIRST_ORDER
    rise_time_constant_s: float = 0.25
    decay_time_constant_s: float = 0.15
    rise_table_s: tuple[float, ...] = (0.0, 0.1, 0.3, 0.6, 1.0)
    rise_table_fraction: tuple[float, ...] = (0.0, 0.2, 0.7, 0.95, 1.0)

    def __post_init__(self) -> None:
        if not self.supply_pa > 0:
            raise ConfigError(f'`supply_pa` must be > 0, got {self.supply_pa!r}')
        if not self.rise_time_constant_s > 0:
            raise ConfigError(f'`rise_time_constant_s` must be > 0, got '
                              f'{self.rise_time_constant_s!r}')
        if not self.decay_time_constant_s > 0:
            raise ConfigError(f'`decay_time_constant_s` must be > 0, got '
                              f'{self.decay_time_constant_s!r}')
        t, f = self.rise_table_s, self.rise_table_fraction
        if len(t) != len(f) or len(t) < 2:
            raise ConfigError('`rise_table_s` and `rise_table_fraction` need the same length, '
                              '>= 2')
        if t[0] != 0 or any(b <= a for a, b in zip(t, t[1:])):
            raise ConfigError('`rise_table_s` must start at 0 and increase strictly')
        if any(not 0 <= x <= 1 for x in f) or any(b < a for a, b in zip(f, f[1:])):
            raise ConfigError('`rise_table_fraction` must be non-decreasing values in [0, 1]')

    def fill_fraction(self, dt_s: float) -> float:
        """Fraction of the way from the start pressure to the target after ``dt_s`` (s)."""
        if self.model is PressureModel.TABULATED:
            return float(np.interp(dt_s, self.rise_table_s, self.rise_table_fraction))
        return -math.expm1(-dt_s / self.rise_time_constant_s)

    def vent_fraction(self, dt_s: float) -> float:
        """Fraction of the start pressure left after venting for ``dt_s`` (s)."""
        if self.model is PressureModel.TABULATED:
            return 1.0 - self.fill_fraction(dt_s)
        return math.exp(-dt_s / self.decay_time_constant_s)


class ClutchFill:
    """Gauge pressure in one clutch after a fill (``filling=True``) or vent command.

    Args:
        curve: The source's behaviour.
        start_pa: Gauge pressure when the command was given (Pa).
        filling: True to fill towards supply, False to vent towards 0.
        t0_s: Lab time of the command (s).
    """

    def __init__(self, curve: PressureCurve, start_pa: float, filling: bool, t0_s: float) -> None:
        self.curve = curve
        self.start_pa = start_pa
        self.filling = filling
        self.t0_s = t0_s

    def pressure_pa(self, t_s: float) -> float:
        """Gauge pressure (Pa) at lab time ``t_s``."""
        dt = max(0.0, t_s - self.t0_s)
        if self.filling:
            return self.start_pa + (self.curve.supply_pa - self.start_pa) \
                * self.curve.fill_fraction(dt)
        return self.start_pa * self.curve.vent_fraction(dt)

    def crossing_time_s(self, threshold_pa: float) -> float:
        """Lab time (s) at which the pressure crosses ``threshold_pa`` (inf if it never does).

        Found by bisection on the monotonic curve to 1 µs, so that the gear-select logic does
        not depend on how often it is updated.
        """
        def crossed(t: float) -> bool:
            p = self.pressure_pa(t)
            return p >= threshold_pa if self.filling else p < threshold_pa

        if crossed(self.t0_s):
            return self.t0_s
        hi = self.t0_s + 1.0
        while not crossed(hi):
            if hi - self.t0_s > 1e4:
                return math.inf
            hi = self.t0_s + 2 * (hi - self.t0_s)
        lo = self.t0_s
        while hi - lo > 1e-6:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if crossed(mid) else (mid, hi)
        return hi
