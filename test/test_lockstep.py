"""Closed-loop lab time: the limit the lab's progress reports set on /clock (pure)."""

from __future__ import annotations

import pytest

from inertia_lab.lockstep import Lockstep, Report, Role, parse_report, report_values

S = 1_000_000_000
ENC = '/drive_wheel/joint_states'


def _producer(progress_s: float, last_s: float | None, node: str = 'rs38_encoder',
              instance: str = '1') -> Report:
    return Report(node, Role.PRODUCER, instance, round(progress_s * S),
                  {ENC: None if last_s is None else round(last_s * S)})


def _consumer(last_s: float | None, node: str = 'recorder', instance: str = '2') -> Report:
    return Report(node, Role.CONSUMER, instance, 0,
                  {ENC: None if last_s is None else round(last_s * S)})


def test_a_report_survives_its_wire_form() -> None:
    report = Report('campaign_operator', Role.HOLD, 'x', 5, {ENC: None, '/b': 7}, hold_ns=9)
    again = parse_report(report.node, report.role.value, report_values(report))
    assert again == report


def test_an_unknown_role_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="role 'boss'"):
        parse_report('n', 'boss', [])


def test_nobody_reporting_leaves_the_clock_open_loop() -> None:
    limit = Lockstep().limit()
    assert limit.acked_ns is None and limit.cap_ns(S) is None


def test_lab_time_waits_for_the_slowest_producer() -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, 9.99), 0, 0.0)
    lock.update(_producer(7.5, 7.5, node='gx1_imu', instance='3'), 0, 0.0)
    limit = lock.limit()
    assert limit.acked_ns == round(7.5 * S)
    assert limit.holder is not None and limit.holder.node == 'gx1_imu'
    assert limit.cap_ns(S // 2) == 8 * S


def test_lab_time_waits_for_a_consumer_behind_on_a_stream() -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, 9.99), 0, 0.0)
    lock.update(_consumer(4.0), 0, 0.0)
    limit = lock.limit()
    assert limit.acked_ns == 4 * S and limit.holder is not None
    assert (limit.holder.node, limit.holder.what) == ('recorder', ENC)
    lock.update(_consumer(9.99), 0, 0.1)          # caught up: the producer limits again
    assert lock.limit().acked_ns == 10 * S


def test_a_producer_that_has_seen_no_lab_time_has_acknowledged_nothing_for_an_operator(
        ) -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, 9.99), 10 * S, 0.0)
    lock.update(_producer(0.0, None, node='gx1_imu', instance='3'), 10 * S, 0.0)
    assert lock.limit(S // 2).cap_ns(S // 2) == 10 * S + S // 2   # the clock: one lead
    assert lock.limit(started_only=True).acked_ns == 10 * S - 1    # an operator: not yet
    lock.update(_producer(10.0, 10.0, node='gx1_imu', instance='3'), 10 * S, 0.1)
    assert lock.limit(started_only=True).acked_ns == 10 * S


def test_a_consumer_that_has_received_nothing_holds_where_it_joined() -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, 9.99), 10 * S, 0.0)
    lock.update(_consumer(None), 10 * S, 0.0)
    assert lock.limit().acked_ns == 10 * S


def test_a_consumer_that_has_received_nothing_yet_lets_lab_time_move_as_it_reports() -> None:
    lock = Lockstep()
    lock.update(_producer(12.0, 11.99), 0, 0.0)
    lock.update(Report('recorder', Role.CONSUMER, '2', 11 * S, {ENC: None}), 0, 0.0)
    assert lock.limit().acked_ns == 11 * S


def test_a_stream_nobody_publishes_holds_nothing() -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, None), 0, 0.0)
    lock.update(_consumer(None), 0, 0.0)
    assert lock.limit().acked_ns == 10 * S


def test_a_hold_caps_lab_time_exactly() -> None:
    lock = Lockstep()
    lock.update(_producer(10.0, 9.99), 0, 0.0)
    lock.update(Report('campaign_operator', Role.HOLD, 'o', 0, {}, hold_ns=10 * S), 0, 0.0)
    limit = lock.limit(S)
    assert limit.cap_ns(S) == 10 * S
    assert limit.holder is not None and limit.holder.what == 'hold'


def test_leaving_and_forgetting_drop_a_participant_but_not_a_newer_instance() -> None:
    lock = Lockstep()
    lock.update(_producer(3.0, 3.0), 0, 0.0)
    assert lock.update(_producer(5.0, 5.0, instance='9'), 0, 1.0)    # restarted: new
    lock.update(Report('rs38_encoder', Role.PRODUCER, '1', leaving=True), 0, 2.0)
    assert lock.limit().acked_ns == 5 * S                           # the old one left
    lock.update(Report('rs38_encoder', Role.PRODUCER, '9', leaving=True), 0, 3.0)
    assert lock.limit().acked_ns is None
    lock.update(_consumer(1.0), 0, 4.0)
    lock.forget('recorder')
    assert lock.nodes() == {}


def test_silence_is_measured_from_the_last_report() -> None:
    lock = Lockstep()
    lock.update(_producer(1.0, 1.0), 0, 10.0)
    lock.update(_producer(2.0, 2.0), 0, 12.0)
    assert lock.silent_s(15.0) == {'rs38_encoder': pytest.approx(3.0)}


def test_a_consumer_that_has_heard_only_a_gone_simulator_does_not_hold_its_successor(
        ) -> None:
    # the successor's first samples went out before the consumer matched it: they cannot
    # come, so the consumer's last stamp (of the killed instance) must not hold lab time
    lock = Lockstep()
    lock.update(_producer(18.75, 18.75), 0, 0.0)
    lock.update(Report('estimator', Role.CONSUMER, '2', 18 * S, {ENC: round(18.75 * S)}), 0, 0.0)
    lock.update(_producer(20.75, 20.75, instance='restarted'), round(20.59 * S), 1.0)
    lock.update(Report('estimator', Role.CONSUMER, '2', 20 * S, {ENC: round(18.75 * S)}), 0, 1.0)
    assert lock.limit().acked_ns == 20 * S                       # where it last reported
    lock.update(Report('estimator', Role.CONSUMER, '2', 21 * S, {ENC: round(20.7 * S)}), 0, 2.0)
    assert lock.limit().acked_ns == round(20.7 * S)              # heard it: behind it again


def test_a_simulator_restarted_after_it_was_forgotten_is_a_successor_too() -> None:
    lock = Lockstep()
    lock.update(_producer(18.75, 18.75), 0, 0.0)
    lock.update(Report('estimator', Role.CONSUMER, '2', 18 * S, {ENC: round(18.75 * S)}), 0, 0.0)
    lock.forget('rs38_encoder')                                  # gone from the graph
    lock.update(_producer(20.75, 20.75, instance='restarted'), round(20.59 * S), 1.0)
    assert lock.limit().acked_ns == 18 * S                       # where the consumer reported


def test_a_first_simulator_is_not_a_successor() -> None:
    # a consumer behind on a simulator that has only ever run once holds lab time at its stamp,
    # even where that stamp is older than the simulator's joining instant
    lock = Lockstep()
    lock.update(_producer(12.0, 11.99), 11 * S, 0.0)
    lock.update(Report('recorder', Role.CONSUMER, '2', 12 * S, {ENC: round(10.5 * S)}), 0, 0.0)
    assert lock.limit().acked_ns == round(10.5 * S)
