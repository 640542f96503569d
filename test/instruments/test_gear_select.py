"""Hydraulic pressure build-up and the gear-select engagement logic."""

from __future__ import annotations

import math

import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.gear_select import GearSelector, GearSelectorConfig
from inertia_lab.instruments.hydraulics import ClutchFill, PressureCurve, PressureModel

CURVE = PressureCurve(supply_pa=1.2e6, rise_time_constant_s=0.25, decay_time_constant_s=0.15)


def test_first_order_fill_and_vent_follow_their_time_constants() -> None:
    fill = ClutchFill(CURVE, 0.0, filling=True, t0_s=10.0)
    assert fill.pressure_pa(10.25) == pytest.approx(1.2e6 * (1 - math.exp(-1)))
    vent = ClutchFill(CURVE, 1.2e6, filling=False, t0_s=0.0)
    assert vent.pressure_pa(0.15) == pytest.approx(1.2e6 * math.exp(-1))


def test_crossing_time_of_a_first_order_fill_is_analytic() -> None:
    fill = ClutchFill(CURVE, 0.0, filling=True, t0_s=0.0)
    expected = -0.25 * math.log(1 - 0.9e6 / 1.2e6)
    assert fill.crossing_time_s(0.9e6) == pytest.approx(expected, abs=2e-6)


def test_tabulated_curve_interpolates_the_table() -> None:
    curve = PressureCurve(model=PressureModel.TABULATED, rise_table_s=(0.0, 1.0),
                          rise_table_fraction=(0.0, 1.0))
    fill = ClutchFill(curve, 0.0, filling=True, t0_s=0.0)
    assert fill.pressure_pa(0.25) == pytest.approx(0.25 * curve.supply_pa)


def test_gear_counts_as_engaged_only_above_the_threshold() -> None:
    unit = GearSelector(GearSelectorConfig(CURVE, engage_threshold_pa=0.9e6))
    assert unit.command('II', 0.0, sprocket_turning=False).accepted
    t_engage = -0.25 * math.log(1 - 0.9e6 / 1.2e6)
    before = unit.update(t_engage - 1e-3)
    assert (before.engaged, before.shifting) == ('N', True)
    after = unit.update(t_engage + 1e-3)
    assert (after.engaged, after.shifting) == ('II', False)
    assert after.pressure_pa >= 0.9e6


def test_a_shift_vents_the_old_clutch_before_filling_the_new_one() -> None:
    unit = GearSelector(GearSelectorConfig(CURVE, initial_gear='I'))
    assert unit.command('III', 5.0, sprocket_turning=False).accepted
    assert unit.update(5.01).engaged == 'I'
    released = 5.0 + 0.15 * math.log(1.2e6 / 0.05e6)
    assert unit.update(released + 1e-3).engaged == 'N'
    assert unit.update(released + 2.0).engaged == 'III'


def test_result_does_not_depend_on_how_often_the_unit_is_updated() -> None:
    coarse = GearSelector(GearSelectorConfig(CURVE, initial_gear='I'))
    fine = GearSelector(GearSelectorConfig(CURVE, initial_gear='I'))
    coarse.command('IV', 0.0, False)
    fine.command('IV', 0.0, False)
    for k in range(1, 1001):
        fine.update(k * 1e-3)
    assert coarse.update(1.0) == fine.update(1.0)


def test_unknown_gear_is_refused_with_the_allowed_labels() -> None:
    unit = GearSelector(GearSelectorConfig(CURVE))
    result = unit.command('V', 0.0, sprocket_turning=False)
    assert not result.accepted
    assert 'unknown gear' in result.message and 'N, I, II, III, IV' in result.message


def test_shift_while_the_sprocket_turns_is_refused() -> None:
    unit = GearSelector(GearSelectorConfig(CURVE, initial_gear='II'))
    result = unit.command('N', 0.0, sprocket_turning=True)
    assert not result.accepted and 'turns' in result.message
    assert unit.update(1.0).engaged == 'II'


def test_thresholds_outside_the_supply_range_are_rejected() -> None:
    with pytest.raises(ConfigError, match='engage_threshold_pa'):
        GearSelectorConfig(CURVE, engage_threshold_pa=2e6)
    with pytest.raises(ConfigError, match='release_threshold_pa'):
        GearSelectorConfig(CURVE, release_threshold_pa=1e6)


def test_a_non_monotonic_pressure_table_is_rejected() -> None:
    with pytest.raises(ConfigError, match='rise_table_fraction'):
        PressureCurve(model=PressureModel.TABULATED, rise_table_s=(0.0, 1.0, 2.0),
                      rise_table_fraction=(0.0, 0.8, 0.5))
