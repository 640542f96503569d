"""Reduction of part inertias to the sprocket and to the engine side (Alexa et al. 2020,
Eq. 26 and Eq. 27), generalised to lists of parts."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from inertia_lab.errors import ConfigError

__all__ = ['ChainPart', 'GearStage', 'WheelGroup', 'reduce_engine_side', 'reduce_running_gear',
           'reduce_wheel_groups']


def _check(name: str, value: float, ok: bool, allowed: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
        raise ConfigError(f'{name} = {value!r} is invalid; allowed: {allowed}')


@dataclass(frozen=True)
class WheelGroup:
    """``count`` identical wheels of inertia (kg m^2) and rolling radius (m)."""

    inertia_kg_m2: float
    radius_m: float
    count: int = 1

    def __post_init__(self) -> None:
        _check('inertia_kg_m2', self.inertia_kg_m2, self.inertia_kg_m2 >= 0, '>= 0')
        _check('radius_m', self.radius_m, self.radius_m > 0, '> 0')
        if not (isinstance(self.count, int) and self.count >= 0):
            raise ConfigError(f'count = {self.count!r} is invalid; allowed: integer >= 0')


@dataclass(frozen=True)
class GearStage:
    """A ratio i_k (> 0) and efficiency eta_k in (0, 1]."""

    ratio: float
    efficiency: float = 1.0

    def __post_init__(self) -> None:
        _check('ratio', self.ratio, self.ratio > 0, '> 0')
        _check('efficiency', self.efficiency, 0 < self.efficiency <= 1, '(0, 1]')

    @property
    def factor(self) -> float:
        """i^2 eta."""
        return self.ratio ** 2 * self.efficiency


@dataclass(frozen=True)
class ChainPart:
    """An engine-side part: its inertia (kg m^2) and the stages between it and the engine
    (empty for the engine itself, I_e in Eq. 27)."""

    inertia_kg_m2: float
    chain: tuple[GearStage, ...] = ()
    name: str = ''

    def __post_init__(self) -> None:
        _check('inertia_kg_m2', self.inertia_kg_m2, self.inertia_kg_m2 >= 0, '>= 0')
        if not all(isinstance(s, GearStage) for s in self.chain):
            raise ConfigError('chain must be a tuple of GearStage')


def reduce_wheel_groups(sprocket_radius_m: float, groups: Sequence[WheelGroup]) -> float:
    """sum over groups of count * I * (r_rm / r)^2 (kg m^2): one term of Eq. 26."""
    _check('sprocket_radius_m', sprocket_radius_m, sprocket_radius_m > 0, '> 0')
    return sum(g.count * g.inertia_kg_m2 * (sprocket_radius_m / g.radius_m) ** 2
               for g in groups)


def reduce_running_gear(sprocket_radius_m: float, tensioning_wheels: Sequence[WheelGroup],
                        road_wheels: Sequence[WheelGroup],
                        support_rollers: Sequence[WheelGroup]) -> float:
    """Alexa et al. 2020, Eq. 26: I_pr = sum I_ri (r_rm/r_ri)^2 + sum I_g (r_rm/r_g)^2
    + sum I_rs (r_rm/r_rs)^2, reduced to the sprocket of radius r_rm (kg m^2).

    The paper's vehicle has 2 tensioning wheels, 12 road wheels and 6 support rollers; pass
    them as :class:`WheelGroup` with those counts.
    """
    return (reduce_wheel_groups(sprocket_radius_m, tensioning_wheels)
            + reduce_wheel_groups(sprocket_radius_m, road_wheels)
            + reduce_wheel_groups(sprocket_radius_m, support_rollers))


def reduce_engine_side(parts: Sequence[ChainPart], reducer: GearStage) -> float:
    """Alexa et al. 2020, Eq. 27: I_EP = sum_j I_j i_R^2 eta_R / prod_k(i_k^2 eta_k) (kg m^2).

    ``reducer`` is the (i_R, eta_R) stage common to every term; each part's ``chain`` lists its
    own stages i_k, eta_k (the engine, I_e, has none).
    """
    if not isinstance(reducer, GearStage):
        raise ConfigError('reducer must be a GearStage (ratio i_R, efficiency eta_R)')
    if len(parts) == 0:
        raise ConfigError('parts is empty; allowed: at least one ChainPart')
    total = 0.0
    for p in parts:
        den = math.prod(s.factor for s in p.chain)
        total += p.inertia_kg_m2 * reducer.factor / den
    return total
