"""The offline sensor-fault scenarios (inertia_lab.scenarios.sensor_faults): the lab's own
simulated instruments, one fault each, through the estimator cores; the table the fault report
prints. Each row is checked against the same run without the fault."""

from __future__ import annotations

import pytest

from inertia_lab.scenarios.sensor_faults import (SCENARIOS, FaultOutcome, run_fault_scenario,
                                                 run_fault_scenarios, simulate_drop,
                                                 simulate_swing)

#: What each scenario must give: (marking).
EXPECTED = {
    'encoder_dropout': 'invalid', 'encoder_stuck_counts': 'invalid',
    'encoder_count_jump': 'invalid', 'encoder_stamp_jitter': 'widened',
    'encoder_out_of_order': 'unaffected', 'encoder_duplicates': 'unaffected',
    'imu_dropout': 'invalid', 'imu_saturation': 'invalid', 'imu_bias_step': 'invalid',
    'imu_nan': 'invalid',
}


@pytest.fixture(scope='module')
def outcomes() -> dict[str, FaultOutcome]:
    return {o.scenario: o for o in run_fault_scenarios()}


def test_every_sensor_fault_has_a_scenario(outcomes) -> None:
    assert list(outcomes) == list(SCENARIOS) == list(EXPECTED)


@pytest.mark.parametrize('name', list(EXPECTED))
def test_each_fault_is_detected_and_its_estimate_marked(outcomes, name) -> None:
    o = outcomes[name]
    print(f'{name}: {o.estimate_marking}, {o.reason}; I = {o.estimate} (u {o.uncertainty}), '
          f'without the fault {o.baseline_estimate} (u {o.baseline_uncertainty})')
    assert o.detected
    assert o.estimate_marking == EXPECTED[name]
    assert o.messages_lost == 0
    assert o.baseline_estimate == pytest.approx(o.truth, rel=0.005)   # the clean run is right
    if o.estimate_marking == 'invalid' and o.instrument == 'rs38':
        assert o.estimate is None and o.uncertainty is None
    if o.estimate is not None:                          # never a silently wrong number
        tol = 3 * o.uncertainty if o.uncertainty else 1e-4 * o.truth
        assert abs(o.estimate - o.baseline_estimate) < tol


def test_the_dropout_scenarios_withhold_their_samples(outcomes) -> None:
    assert outcomes['encoder_dropout'].samples_withheld == 50
    assert outcomes['imu_dropout'].samples_withheld == 50
    assert all(o.samples_withheld == 0 for n, o in outcomes.items() if 'dropout' not in n)


def test_the_widened_uncertainty_is_wider(outcomes) -> None:
    o = outcomes['encoder_stamp_jitter']
    assert o.uncertainty > 1.05 * o.baseline_uncertainty


def test_without_faults_nothing_is_detected() -> None:
    drop = simulate_drop()
    assert [r.valid for r in drop.results] == [True] and sum(drop.faults.values()) == 0
    swing = simulate_swing()
    assert [e.ok for e in swing.samples] == [True, True]
    assert swing.faults['faults_total'] == '0'


def test_an_unknown_scenario_names_the_known_ones() -> None:
    with pytest.raises(KeyError, match='encoder_dropout'):
        run_fault_scenario('encoder_gremlins')
