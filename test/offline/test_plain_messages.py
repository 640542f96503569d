"""The offline tables say a missing input once, and show only the methods the bag holds."""

from __future__ import annotations

from inertia_lab.cli.analyze import _holds
from inertia_lab.offline.stages import DeltaStage
from inertia_lab.offline.tables import format_delta, format_gravitational
from inertia_lab.params import default_params_file

MISSING = ('I_pr not measured (no /estimates/pendulum/reduced in this bag or on the lab): '
           'record the pendulum phase, or set delta_estimator.fallback_i_pr_kg_m2 in the '
           'parameter file')


def test_a_reason_every_gear_shares_is_said_once_below_the_table() -> None:
    result = {'gears': {g: {'reason': MISSING} for g in ('I', 'II', 'IV')},
              'locked': {'reason': MISSING}}
    result['gears']['I']['reason'] = 'I_TR missing: no result for gear I; ' + MISSING
    text = format_delta(result)
    assert text.count('I_pr not measured') == 1
    assert '  every gear: ' + MISSING in text
    assert 'I_TR missing: no result for gear I' in text and text.count('no δ: see below') == 3


def test_a_reason_of_one_gear_stays_on_its_row() -> None:
    result = {'gears': {'I': {'reason': 'only here'}, 'II': {'delta': '2.7', 'reason': ''}},
              'locked': {'delta': '1.3', 'reason': ''}}
    text = format_delta(result)
    assert 'only here' in text and 'every gear' not in text


def test_a_bag_without_drops_prints_no_empty_gravitational_tables() -> None:
    text = format_gravitational({'messages': 0, 'accepted': 0, 'runs': []})
    assert 'Table 4' not in text and 'no drop in the bag' in text


def test_analyze_shows_a_method_only_when_the_bag_holds_its_input() -> None:
    pendulum_only = {'gravitational': {'messages': 0}, 'pendulum': {'counts': {'imu_messages': 9}}}
    assert not _holds('gravitational', pendulum_only) and _holds('pendulum', pendulum_only)
    assert _holds('delta', pendulum_only)
    assert not _holds('delta', {'gravitational': {'messages': 0},
                                'pendulum': {'counts': {'imu_messages': 0}}})


def test_without_the_pendulum_delta_says_once_what_is_missing_and_where_to_set_it() -> None:
    grav = {'gears': {g: {'mean_kg_m2': m, 'n': 3}
                      for g, m in {'I': 7841.0, 'II': 5829.0, 'III': 3645.0, 'IV': 840.0}.items()}}
    result = DeltaStage(default_params_file()).compute(grav, {})
    text = format_delta(result)
    assert text.count('not measured') == 1 and 'nothing on' not in text
    # no empty table: the title and the reason
    assert 'n_t rpm' not in text and len(text.splitlines()) == 2
    assert ('  no δ for any gear: I_pr and I_EP not measured (no '
            '/estimates/pendulum/reduced in this bag or on the lab): record the pendulum '
            'phase, or set '
            'delta_estimator.fallback_i_pr_kg_m2 and delta_estimator.fallback_i_ep_kg_m2 in '
            'the parameter file') in text
