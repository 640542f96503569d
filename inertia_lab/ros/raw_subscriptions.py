"""The recorder's raw subscriptions: one per recorded topic, and the discovery of more.

:class:`RawSubscriptions` subscribes raw (serialized CDR, no deserialization) to a topic with
a given QoS and, every discovery period, looks on the graph for further topics: a new one is
subscribed with the QoS its publishers offer (:mod:`inertia_lab.ros.record_qos`), a subscribed
one again when a publisher offers weaker QoS than it requested. It knows each topic's offered
QoS as a bag stores it, and at shutdown drains what has arrived. What is recorded and where
each message goes are the caller's (``wants``, ``can_record``, ``sink``).

For a launcher: the services :data:`MATCHED_SERVICE` and :data:`COUNTS_SERVICE`
(:meth:`RawSubscriptions.add_services`), and :func:`recorder_subscribed`.
"""

from __future__ import annotations

import importlib
import json
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosbags.interfaces import Qos
from std_srvs.srv import Trigger

from inertia_lab.ros.introspect import adapted_subscription_qos
from inertia_lab.ros.record_qos import (DISCOVERED_DEPTH, compatible, describe_subscription,
                                        qos_to_bag)
from inertia_lab.topics import TOPICS

__all__ = ['COUNTS_SERVICE', 'DISCOVERY_PERIOD_S', 'DRAIN_S', 'MATCHED_SERVICE',
           'RawSubscriptions', 'recorder_subscribed']

#: Period of the topic discovery (s of wall time).
DISCOVERY_PERIOD_S = 0.5
#: Longest drain of already-received messages at shutdown (s of wall time).
DRAIN_S = 1.0
#: Trigger service answering a JSON map topic → matched publisher count.
MATCHED_SERVICE = '~/matched_publishers'
#: Trigger service answering a JSON map topic → messages received so far.
COUNTS_SERVICE = '~/received_counts'


def _import_type(msgtype: str) -> type:
    """``pkg/msg/Type`` → the rclpy message class; raise ValueError if it cannot be imported."""
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise ValueError(f'not a message type: {msgtype!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'cannot import {msgtype}: {exc}') from None


class RawSubscriptions:
    """Raw subscriptions of one node, by topic, kept matched with every publisher."""

    def __init__(self, node: Node, *, wants: Callable[[str], bool],
                 can_record: Callable[[str, str], bool],
                 sink: Callable[[str, str], Callable[[bytes], None]],
                 warn_once: Callable[[str, str], None]) -> None:
        """``wants(topic)``: the topic is recorded; ``can_record(topic, type)``: messages of
        that type can be stored (it warns if not); ``sink(topic, type)``: the function each
        message's bytes go to; ``warn_once(key, text)``: a warning, once per key."""
        self.node = node
        self._wants, self._can_record, self._sink = wants, can_record, sink
        self._warn_once = warn_once
        #: Topic → (its subscription, the QoS it requested, the message type).
        self._subscribed: dict[str, tuple[Any, QoSProfile, str]] = {}
        self._timer: Any = None
        self._closing = False

    def subscribe(self, name: str, msgtype: str, qos: QoSProfile) -> bool:
        """Subscribe to ``name`` with ``qos`` (replacing its subscription); False if its
        messages cannot be recorded."""
        if not self._can_record(name, msgtype):
            return False
        try:
            cls = _import_type(msgtype)
        except ValueError as exc:
            self._warn_once(name, f'not recording {name}: {exc}')
            return False
        sink = self._sink(name, msgtype)
        old = self._subscribed.get(name)
        subscription = self.node.create_subscription(cls, name, sink, qos, raw=True)
        self._subscribed[name] = (subscription, qos, msgtype)
        if old is not None:
            self.node.destroy_subscription(old[0])
        return True

    def start_discovery(self, period_s: float = DISCOVERY_PERIOD_S) -> None:
        """Call :meth:`discover` every ``period_s`` (s of wall time) from now on."""
        # wall time: at 100x lab time a lab-time timer would poll the graph 200 times a second
        self._timer = self.node.create_timer(period_s, self.discover,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))

    def stop_discovery(self) -> None:
        """Stop looking for new topics (at shutdown)."""
        self._closing = True
        if self._timer is not None:
            self._timer.cancel()

    def discover(self) -> None:
        """Subscribe to new wanted topics; re-subscribe where publishers' QoS is weaker."""
        if self._closing:
            return
        log = self.node.get_logger()
        for name, types in self.node.get_topic_names_and_types():
            if not self._wants(name):
                continue
            current = self._subscribed.get(name)
            if current is None and len(types) != 1:
                self._warn_once(name, f'not recording {name}: several types {types}')
                continue
            offered = [info.qos_profile for info in self.node.get_publishers_info_by_topic(name)]
            if not offered:
                continue
            if current is None:
                qos = adapted_subscription_qos(offered, DISCOVERED_DEPTH)
                if self.subscribe(name, types[0], qos):
                    log.info(f'recording {name} ({types[0]}, {describe_subscription(qos)})')
            elif not compatible(current[1], offered):
                qos = adapted_subscription_qos(offered, current[1].depth)
                log.warning(f'{name}: publishers offer weaker QoS than '
                            f'{describe_subscription(current[1])}; '
                            f're-subscribing {describe_subscription(qos)}')
                self.subscribe(name, current[2], qos)

    def offered_qos(self, name: str) -> list[Qos]:
        """The QoS the publishers of ``name`` offer, as a bag stores them (the subscription's
        own if there is no publisher or the graph cannot tell)."""
        own = self._subscribed[name][1]
        try:
            infos = self.node.get_publishers_info_by_topic(name)
            return [qos_to_bag(info.qos_profile) for info in infos] or [qos_to_bag(own)]
        except Exception as exc:  # noqa: BLE001 - never lose the message for metadata
            self._warn_once(f'qos:{name}', f'{name}: offered QoS unknown ({exc})')
            return [qos_to_bag(own)]

    def matched_publishers(self) -> dict[str, int]:
        """Topic → publishers its subscription has matched at the DDS level."""
        return {name: sub.get_publisher_count() for name, (sub, _, _) in self._subscribed.items()}

    def add_services(self, received_counts: Callable[[], Mapping[str, int]]) -> None:
        """Create :data:`MATCHED_SERVICE` and :data:`COUNTS_SERVICE` (``received_counts()``:
        topic → messages received so far) on the node."""
        # A launcher starts lab time only once every publisher it started is matched here (the
        # graph can show both endpoints before DDS has matched them), and before it stops a
        # publisher it holds lab time until these counts stop growing, so that nothing still
        # in flight is lost with it.
        def answer(counts: Mapping[str, int], response: Any) -> Any:
            response.success = True
            response.message = json.dumps(dict(counts))
            return response
        self.node.create_service(Trigger, MATCHED_SERVICE, lambda _request, response: answer(
            self.matched_publishers(), response))
        self.node.create_service(Trigger, COUNTS_SERVICE, lambda _request, response: answer(
            received_counts(), response))

    def drain(self, executor: Any, received: Callable[[], int], max_s: float = DRAIN_S) -> None:
        """Handle the messages already received (``received()``: how many so far) until none
        comes for 50 ms, at most ``max_s`` (s of wall time)."""
        deadline = time.monotonic() + max_s
        while rclpy.ok() and time.monotonic() < deadline:
            before = received()
            executor.spin_once(timeout_sec=0.05)
            if received() == before:
                break


def recorder_subscribed(node: Node, topics: Sequence[str] | None = None,
                        recorder_name: str = 'recorder') -> bool:
    """True if ``node`` sees a subscription of the recorder on every topic of ``topics``.

    Default: every lab topic. For a launcher that must not publish before the recorder listens.
    """
    names = [t.name for t in TOPICS] if topics is None else list(topics)
    for name in names:
        infos = node.get_subscriptions_info_by_topic(name)
        if not any(info.node_name == recorder_name for info in infos):
            return False
    return True
