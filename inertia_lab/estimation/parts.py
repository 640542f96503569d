"""Load and validate the parts catalog (``config/parts_catalog.yaml``): the parts to put on the
three-wire pendulum and to reduce with Alexa et al. 2020, Eq. 26 and Eq. 27."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import yaml

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.reduction import (ChainPart, GearStage, WheelGroup,
                                              reduce_engine_side, reduce_running_gear)

__all__ = ['DEFAULT_CATALOG', 'Part', 'PartKind', 'PartsCatalog', 'load_parts_catalog']

DEFAULT_CATALOG = Path(__file__).resolve().parents[2] / 'config' / 'parts_catalog.yaml'


class PartKind(StrEnum):
    """What a catalog part is: the ``kind:`` of a part in the catalog file."""

    TENSIONING_WHEEL = 'tensioning_wheel'  # running gear, Eq. 26
    ROAD_WHEEL = 'road_wheel'              # running gear, Eq. 26
    SUPPORT_ROLLER = 'support_roller'      # running gear, Eq. 26
    ENGINE_SIDE = 'engine_side'            # geared to the engine, Eq. 27
    SPROCKET = 'sprocket'


def _kinds() -> str:
    return ', '.join(m.value for m in PartKind)


@dataclass(frozen=True)
class Part:
    """A catalog part: mass (kg), inertia about its axis (kg m^2), radius (m), count on the
    vehicle, and for engine-side parts the [ratio, efficiency] stages to the engine."""

    name: str
    kind: PartKind
    mass_kg: float
    inertia_kg_m2: float
    radius_m: float
    count: int = 1
    chain: tuple[GearStage, ...] = ()


@dataclass(frozen=True)
class PartsCatalog:
    """Parts by name, the sprocket radius r_rm (m) and the reducer stage (i_R, eta_R)."""

    parts: tuple[Part, ...]
    sprocket_radius_m: float
    reducer: GearStage

    @property
    def names(self) -> tuple[str, ...]:
        """Part names in file order."""
        return tuple(p.name for p in self.parts)

    def get(self, name: str) -> Part:
        """The part called ``name``; ConfigError listing the known names otherwise."""
        for p in self.parts:
            if p.name == name:
                return p
        raise ConfigError(f'unknown part {name!r}; allowed: {", ".join(self.names)}')

    def of_kind(self, kind: PartKind | str) -> tuple[Part, ...]:
        """Every part of one kind (a plain string names its member)."""
        try:
            member = PartKind(kind)
        except ValueError:
            raise ConfigError(f'unknown part kind {kind!r}; allowed: {_kinds()}') from None
        return tuple(p for p in self.parts if p.kind is member)

    def running_gear_inertia(self) -> float:
        """Eq. 26 over the catalog's wheels (kg m^2)."""
        def groups(kind: PartKind) -> list[WheelGroup]:
            return [WheelGroup(p.inertia_kg_m2, p.radius_m, p.count) for p in self.of_kind(kind)]
        return reduce_running_gear(self.sprocket_radius_m, groups(PartKind.TENSIONING_WHEEL),
                                   groups(PartKind.ROAD_WHEEL), groups(PartKind.SUPPORT_ROLLER))

    def engine_side_inertia(self) -> float:
        """Eq. 27 over the catalog's engine-side parts (kg m^2)."""
        return reduce_engine_side([ChainPart(p.inertia_kg_m2 * p.count, p.chain, p.name)
                                   for p in self.of_kind(PartKind.ENGINE_SIDE)], self.reducer)


def _number(where: str, value: Any, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or (value <= 0 if positive else value < 0):
        raise ConfigError(f'{where} = {value!r} is invalid; allowed: '
                          f'{"> 0" if positive else ">= 0"}')
    return float(value)


def _stage(where: str, raw: Any) -> GearStage:
    if isinstance(raw, dict):
        raw = [raw.get('ratio'), raw.get('efficiency', 1.0)]
    if not (isinstance(raw, (list, tuple)) and len(raw) == 2):
        raise ConfigError(f'{where} = {raw!r} is invalid; allowed: [ratio, efficiency]')
    return GearStage(_number(f'{where}.ratio', raw[0]), _number(f'{where}.efficiency', raw[1]))


def _part(name: str, raw: Any, src: str) -> Part:
    where = f'{src}: parts.{name}'
    if not isinstance(raw, dict):
        raise ConfigError(f'{where} must be a mapping')
    unknown = set(raw) - {'kind', 'mass_kg', 'inertia_kg_m2', 'radius_m', 'count', 'chain'}
    if unknown:
        raise ConfigError(f'{where}: unknown keys {sorted(unknown)}')
    try:
        kind = PartKind(raw['kind'])
    except (KeyError, ValueError):
        raise ConfigError(f'{where}.kind = {raw.get("kind")!r} is invalid; allowed: '
                          f'{_kinds()}') from None
    count = raw.get('count', 1)
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ConfigError(f'{where}.count = {count!r} is invalid; allowed: integer >= 0')
    chain_raw = raw.get('chain', []) or []
    if not isinstance(chain_raw, list):
        raise ConfigError(f'{where}.chain must be a list of [ratio, efficiency]')
    chain = tuple(_stage(f'{where}.chain[{i}]', s) for i, s in enumerate(chain_raw))
    return Part(name, kind, _number(f'{where}.mass_kg', raw.get('mass_kg')),
                _number(f'{where}.inertia_kg_m2', raw.get('inertia_kg_m2'), positive=False),
                _number(f'{where}.radius_m', raw.get('radius_m')), count, chain)


def load_parts_catalog(path: str | Path = DEFAULT_CATALOG) -> PartsCatalog:
    """Read and validate a parts catalog; ConfigError names the offending entry."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as err:
        raise ConfigError(f'cannot read parts catalog {path}: {err.strerror}') from err
    except yaml.YAMLError as err:
        raise ConfigError(f'parts catalog {path} is not valid YAML: {err}') from err
    if not isinstance(doc, dict) or not isinstance(doc.get('parts'), dict) or not doc['parts']:
        raise ConfigError(f'parts catalog {path}: needs a non-empty "parts" mapping')
    parts = tuple(_part(str(n), raw, str(path)) for n, raw in doc['parts'].items())
    return PartsCatalog(parts, _number(f'{path}: sprocket_radius_m', doc.get('sprocket_radius_m')),
                        _stage(f'{path}: reducer', doc.get('reducer', [1.0, 1.0])))
