"""Eq. 26 and Eq. 27 reductions and the parts catalog (Alexa et al. 2020)."""

from __future__ import annotations

from pathlib import Path

import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.parts import PartKind, load_parts_catalog
from inertia_lab.estimation.reduction import (ChainPart, GearStage, WheelGroup,
                                              reduce_engine_side, reduce_running_gear)


def test_eq26_sums_each_group_scaled_by_the_radius_ratio_squared() -> None:
    got = reduce_running_gear(0.3, [WheelGroup(5.0, 0.3, 2)], [WheelGroup(3.6, 0.6, 12)],
                              [WheelGroup(0.1, 0.15, 6)])
    assert got == pytest.approx(2 * 5.0 + 12 * 3.6 / 4 + 6 * 0.1 * 4, rel=1e-12)


def test_eq27_divides_by_each_parts_chain_and_multiplies_by_the_reducer() -> None:
    parts = [ChainPart(1.0), ChainPart(2.0, (GearStage(2.0, 0.9),)),
             ChainPart(4.0, (GearStage(2.0, 0.9), GearStage(3.0, 0.8)))]
    got = reduce_engine_side(parts, GearStage(1.5, 0.95))
    k = 1.5 ** 2 * 0.95
    assert got == pytest.approx(k * (1.0 + 2.0 / 3.6 + 4.0 / (3.6 * 7.2)), rel=1e-12)


@pytest.mark.parametrize('call, name', [
    (lambda: WheelGroup(1.0, 0.0), 'radius_m'), (lambda: WheelGroup(-1.0, 0.3), 'inertia'),
    (lambda: WheelGroup(1.0, 0.3, -2), 'count'), (lambda: GearStage(0.0), 'ratio'),
    (lambda: GearStage(2.0, 1.2), 'efficiency'),
    (lambda: reduce_running_gear(0.0, [], [], []), 'sprocket_radius_m'),
    (lambda: reduce_engine_side([], GearStage(1.0)), 'parts'),
])
def test_bad_reduction_arguments_raise_config_error(call, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        call()


def test_catalog_holds_the_papers_tensioning_wheel() -> None:
    wheel = load_parts_catalog().get('tensioning_wheel')
    assert wheel.mass_kg == pytest.approx(120.0, rel=1e-12)
    assert wheel.inertia_kg_m2 == pytest.approx(5.2768, rel=1e-12)


def test_catalog_reductions_are_positive() -> None:
    cat = load_parts_catalog()
    assert cat.running_gear_inertia() > 0 and cat.engine_side_inertia() > 0


def test_unknown_part_name_raises_config_error_listing_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="unknown part 'turbo'.*tensioning_wheel"):
        load_parts_catalog().get('turbo')


@pytest.mark.parametrize('text, match', [
    ('parts: {}', 'non-empty'), ('sprocket_radius_m: 0.3\nparts: {a: {kind: wing}}', 'kind'),
    ('sprocket_radius_m: 0.3\nparts: {a: {kind: road_wheel, mass_kg: -1, inertia_kg_m2: 1, '
     'radius_m: 0.3}}', 'mass_kg'), ('[1, 2', 'not valid YAML'),
])
def test_bad_catalog_files_raise_config_error(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / 'cat.yaml'
    f.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_parts_catalog(f)


def test_missing_catalog_file_raises_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match='cannot read'):
        load_parts_catalog(tmp_path / 'none.yaml')


KINDS = 'tensioning_wheel, road_wheel, support_roller, engine_side, sprocket'


def test_part_kinds_are_held_as_members_and_a_bad_one_is_named_with_the_allowed(
        tmp_path: Path) -> None:
    assert ', '.join(m.value for m in PartKind) == KINDS
    cat = load_parts_catalog()
    assert {type(p.kind) for p in cat.parts} == {PartKind}
    wheels = cat.of_kind(PartKind.ROAD_WHEEL)
    assert wheels and cat.of_kind('road_wheel') == wheels
    assert all(p.kind is PartKind.ROAD_WHEEL for p in wheels)
    with pytest.raises(ConfigError) as err:
        cat.of_kind('wing')
    assert str(err.value) == f"unknown part kind 'wing'; allowed: {KINDS}"
    f = tmp_path / 'cat.yaml'
    f.write_text('sprocket_radius_m: 0.3\nparts: {a: {kind: wing}}')
    with pytest.raises(ConfigError) as err:
        load_parts_catalog(f)
    assert str(err.value) == f"{f}: parts.a.kind = 'wing' is invalid; allowed: {KINDS}"
