"""The recorder's raw subscriptions and their discovery, on a stand-in node (no ROS graph):
which topics are subscribed, with what QoS, when one is subscribed again, what is warned, the
offered QoS a bag stores, the launcher's services and the drain at shutdown."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import pytest
import rclpy
from rclpy.clock import ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability

from inertia_lab.ros.raw_subscriptions import (COUNTS_SERVICE, MATCHED_SERVICE,
                                               RawSubscriptions, recorder_subscribed)
from inertia_lab.ros.record_qos import DISCOVERED_DEPTH, RECORDING_PROFILES

STRING = 'std_msgs/msg/String'
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)


class _Logger:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, text: str) -> None:
        self.lines.append(('info', text))

    def warning(self, text: str) -> None:
        self.lines.append(('warning', text))


class _Node:
    """What RawSubscriptions asks of an rclpy node, with a graph set by the test."""

    def __init__(self) -> None:
        #: Topic → (its types, its publishers' offered QoS).
        self.graph: dict[str, tuple[list[str], list[QoSProfile]]] = {}
        self.subscriptions: list[SimpleNamespace] = []
        self.destroyed: list[SimpleNamespace] = []
        self.services: dict[str, Callable[[Any, Any], Any]] = {}
        self.timers: list[SimpleNamespace] = []
        self.logger = _Logger()
        self.graph_fails = False

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return [(name, types) for name, (types, _) in self.graph.items()]

    def get_publishers_info_by_topic(self, name: str) -> list[SimpleNamespace]:
        if self.graph_fails:
            raise RuntimeError('graph gone')
        return [SimpleNamespace(qos_profile=q) for q in self.graph.get(name, ([], []))[1]]

    def create_subscription(self, cls: type, name: str, callback: Callable[[bytes], None],
                            qos: QoSProfile, *, raw: bool) -> SimpleNamespace:
        sub = SimpleNamespace(cls=cls, topic=name, callback=callback, qos=qos, raw=raw,
                              get_publisher_count=lambda: 2)
        self.subscriptions.append(sub)
        return sub

    def destroy_subscription(self, sub: SimpleNamespace) -> None:
        self.destroyed.append(sub)

    def get_logger(self) -> _Logger:
        return self.logger

    def create_timer(self, period_s: float, callback: Callable[[], None],
                     clock: Any = None) -> SimpleNamespace:
        timer = SimpleNamespace(period_s=period_s, callback=callback, clock=clock,
                                cancelled=False)
        timer.cancel = lambda: setattr(timer, 'cancelled', True)
        self.timers.append(timer)
        return timer

    def create_service(self, srv: type, name: str, callback: Callable[[Any, Any], Any]) -> None:
        self.services[name] = callback


class _Lab:
    """RawSubscriptions on a stand-in node, with what it asked and warned."""

    def __init__(self, *, wanted: Callable[[str], bool] = lambda name: name != '/unwanted',
                 storable: Callable[[str], bool] = lambda msgtype: True) -> None:
        self.node = _Node()
        self.sinks: list[tuple[str, str]] = []
        self.received: list[tuple[str, bytes]] = []
        self.warned: dict[str, str] = {}
        self.subscriptions = RawSubscriptions(
            self.node, wants=wanted, can_record=lambda name, msgtype: storable(msgtype),
            sink=self._sink, warn_once=self.warned.setdefault)

    def _sink(self, name: str, msgtype: str) -> Callable[[bytes], None]:
        self.sinks.append((name, msgtype))
        return lambda data: self.received.append((name, data))


def test_a_topic_is_subscribed_raw_with_the_qos_given() -> None:
    lab = _Lab()
    assert lab.subscriptions.subscribe('/transmission/gear', STRING,
                                       RECORDING_PROFILES['latched'])
    (sub,) = lab.node.subscriptions
    assert sub.raw and sub.topic == '/transmission/gear'
    assert sub.cls.__module__.startswith('std_msgs.msg') and sub.cls.__name__ == 'String'
    assert sub.qos is RECORDING_PROFILES['latched']
    sub.callback(b'raw')
    assert lab.received == [('/transmission/gear', b'raw')]
    assert lab.sinks == [('/transmission/gear', STRING)]


def test_a_topic_that_cannot_be_recorded_is_not_subscribed() -> None:
    lab = _Lab(storable=lambda msgtype: msgtype != 'odd_msgs/msg/Odd')
    assert not lab.subscriptions.subscribe('/odd', 'odd_msgs/msg/Odd', RELIABLE)
    assert not lab.subscriptions.subscribe('/missing', 'no_pkg/msg/Nope', RELIABLE)
    assert not lab.subscriptions.subscribe('/bad', 'not/a_type', RELIABLE)
    assert lab.node.subscriptions == [] and lab.sinks == []
    assert lab.warned['/missing'].startswith('not recording /missing: cannot import '
                                             'no_pkg/msg/Nope: ')
    assert lab.warned['/bad'] == "not recording /bad: not a message type: 'not/a_type'"
    assert '/odd' not in lab.warned           # can_record warns for itself


def test_discovery_subscribes_new_topics_with_the_qos_their_publishers_offer() -> None:
    lab = _Lab()
    lab.node.graph = {'/latched': ([STRING], [LATCHED, LATCHED]),
                      '/mixed': ([STRING], [LATCHED, BEST_EFFORT]),
                      '/unwanted': ([STRING], [RELIABLE]),
                      '/silent': ([STRING], []),
                      '/two_types': ([STRING, 'std_msgs/msg/Bool'], [RELIABLE])}
    lab.subscriptions.discover()
    subs = {s.topic: s.qos for s in lab.node.subscriptions}
    assert set(subs) == {'/latched', '/mixed'}
    assert (subs['/latched'].reliability, subs['/latched'].durability,
            subs['/latched'].depth) == (ReliabilityPolicy.RELIABLE,
                                        DurabilityPolicy.TRANSIENT_LOCAL, DISCOVERED_DEPTH)
    assert (subs['/mixed'].reliability, subs['/mixed'].durability) == \
        (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert ('info', f'recording /latched ({STRING}, reliable, transient-local, depth '
                    f'{DISCOVERED_DEPTH})') in lab.node.logger.lines
    assert list(lab.warned) == ['/two_types'] and 'several types' in lab.warned['/two_types']
    lab.subscriptions.discover()                       # nothing new: nothing changes
    assert len(lab.node.subscriptions) == 2 and lab.node.destroyed == []
    lab.node.graph['/silent'] = ([STRING], [RELIABLE])  # a publisher appears
    lab.subscriptions.discover()
    assert lab.node.subscriptions[-1].topic == '/silent'


def test_a_weaker_publisher_gets_the_topic_subscribed_again_at_the_same_depth() -> None:
    lab = _Lab()
    lab.subscriptions.subscribe('/gear', STRING, RECORDING_PROFILES['latched'])
    lab.node.graph = {'/gear': ([STRING], [LATCHED])}
    lab.subscriptions.discover()
    assert len(lab.node.subscriptions) == 1            # compatible: kept
    lab.node.graph['/gear'][1].append(BEST_EFFORT)
    lab.subscriptions.discover()
    old, new = lab.node.subscriptions
    assert lab.node.destroyed == [old]
    assert (new.qos.reliability, new.qos.durability, new.qos.depth) == \
        (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, DISCOVERED_DEPTH)
    assert lab.sinks == [('/gear', STRING)] * 2
    assert lab.node.logger.lines == [
        ('warning', '/gear: publishers offer weaker QoS than reliable, transient-local, depth '
                    f'{DISCOVERED_DEPTH}; re-subscribing best-effort, volatile, depth '
                    f'{DISCOVERED_DEPTH}')]


def test_discovery_runs_on_a_wall_clock_timer_until_stopped() -> None:
    lab = _Lab()
    lab.subscriptions.start_discovery(0.25)
    (timer,) = lab.node.timers
    assert timer.period_s == 0.25 and timer.callback == lab.subscriptions.discover
    assert timer.clock.clock_type == ClockType.STEADY_TIME
    lab.subscriptions.stop_discovery()
    assert timer.cancelled
    lab.node.graph = {'/late': ([STRING], [RELIABLE])}
    lab.subscriptions.discover()                       # a turn already queued does nothing
    assert lab.node.subscriptions == []


def test_the_offered_qos_stored_in_the_bag() -> None:
    lab = _Lab()
    lab.subscriptions.subscribe('/gear', STRING, RECORDING_PROFILES['latched'])
    lab.node.graph = {'/gear': ([STRING], [LATCHED, RELIABLE])}
    offered = lab.subscriptions.offered_qos('/gear')
    assert [(q.depth, q.durability) for q in offered] == \
        [(1, QosDurability.TRANSIENT_LOCAL), (10, QosDurability.VOLATILE)]
    lab.node.graph['/gear'] = ([STRING], [])            # no publisher: the subscription's own
    (own,) = lab.subscriptions.offered_qos('/gear')
    assert (own.depth, own.reliability) == (DISCOVERED_DEPTH, QosReliability.RELIABLE)
    lab.node.graph_fails = True                         # the graph cannot tell: the same
    assert lab.subscriptions.offered_qos('/gear') == [own]
    assert lab.warned == {'qos:/gear': '/gear: offered QoS unknown (graph gone)'}


def test_the_launchers_services_answer_json_maps() -> None:
    lab = _Lab()
    lab.subscriptions.subscribe('/a', STRING, RELIABLE)
    lab.subscriptions.subscribe('/b', STRING, RELIABLE)
    counts = {'/a': 3}
    lab.subscriptions.add_services(lambda: counts)
    assert set(lab.node.services) == {MATCHED_SERVICE, COUNTS_SERVICE}
    answer = lab.node.services[MATCHED_SERVICE](None, SimpleNamespace())
    assert answer.success and json.loads(answer.message) == {'/a': 2, '/b': 2}
    counts['/b'] = 5                                    # read at each call
    answer = lab.node.services[COUNTS_SERVICE](None, SimpleNamespace())
    assert answer.success and json.loads(answer.message) == {'/a': 3, '/b': 5}


@pytest.fixture()
def ros_context() -> Any:
    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


class _Executor:
    """Each turn: one more message for ``busy`` turns, then none."""

    def __init__(self, busy: int) -> None:
        self.busy, self.turns, self.messages = busy, 0, 0

    def spin_once(self, timeout_sec: float) -> None:
        self.turns += 1
        if self.turns <= self.busy:
            self.messages += 1
        else:
            time.sleep(timeout_sec / 10)


def test_the_drain_stops_at_the_first_quiet_turn(ros_context: Any) -> None:
    executor = _Executor(busy=3)
    _Lab().subscriptions.drain(executor, lambda: executor.messages, max_s=5.0)
    assert (executor.turns, executor.messages) == (4, 3)


def test_the_drain_stops_at_its_longest_time(ros_context: Any) -> None:
    executor = _Executor(busy=10**9)
    start = time.monotonic()
    _Lab().subscriptions.drain(executor, lambda: executor.messages, max_s=0.2)
    assert 0.2 <= time.monotonic() - start < 2.0 and executor.turns > 1


def test_recorder_subscribed_needs_the_recorder_on_every_topic() -> None:
    infos = {'/a': ['recorder', 'other'], '/b': ['other']}
    node = SimpleNamespace(get_subscriptions_info_by_topic=lambda name: [
        SimpleNamespace(node_name=n) for n in infos.get(name, [])])
    assert recorder_subscribed(node, ['/a'])
    assert not recorder_subscribed(node, ['/a', '/b'])
    assert recorder_subscribed(node, ['/b'], recorder_name='other')
    assert not recorder_subscribed(node)  # every lab topic
