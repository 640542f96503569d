"""The recorder's QoS mapping: the QoS it subscribes with, and the offered QoS it stores.

- :data:`RECORDING_PROFILES`: the subscription QoS of a lab topic by its registry profile name
  (:data:`inertia_lab.topics.TOPICS`): the lab's profiles, latched and status topics queued as
  deep as the sensor streams.
- :func:`compatible`: whether publishers offering some QoS all connect to a subscription; a
  discovered topic is subscribed with
  :func:`~inertia_lab.ros.introspect.adapted_subscription_qos` at :data:`DISCOVERED_DEPTH`.
- :func:`qos_to_bag`: an rclpy profile → the rosbags ``Qos`` record that rosbag2 stores in a
  topic's ``offered_qos_profiles``.
- :func:`describe_subscription`: the profile as the recorder logs it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rclpy.duration import Duration, Infinite
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from inertia_lab.ros import qos as lab_qos

__all__ = ['DISCOVERED_DEPTH', 'RECORDING_PROFILES', 'compatible', 'describe_subscription',
           'qos_to_bag']

#: Depth of the subscriptions to discovered (non-lab) topics (messages).
DISCOVERED_DEPTH = 50000  # as deep as the lab's sensor streams: a burst is not dropped


def _recording(profile: QoSProfile) -> QoSProfile:
    """``profile``'s reliability and durability with a history as deep as the sensor
    streams': a busy recorder queues a burst of latched state changes (two gear messages
    while 6000 encoder samples/s arrive) instead of keeping only the newest of them, which
    lost a gear change at 60x lab time."""
    return QoSProfile(history=profile.history, depth=max(profile.depth, DISCOVERED_DEPTH),
                      reliability=profile.reliability, durability=profile.durability)


#: The recorder's subscription QoS per profile name of :data:`inertia_lab.topics.TOPICS`.
RECORDING_PROFILES: dict[str, QoSProfile] = {
    'sensor': lab_qos.SENSOR_STREAM, 'latched': _recording(lab_qos.LATCHED),
    'status': _recording(lab_qos.STATUS), 'clock': lab_qos.CLOCK,
}


def compatible(requested: QoSProfile, offered: Sequence[QoSProfile]) -> bool:
    """True if every publisher offering one of ``offered`` connects to a subscription
    requesting ``requested`` (reliability and durability)."""
    for pub in offered:
        if requested.reliability == ReliabilityPolicy.RELIABLE \
                and pub.reliability != ReliabilityPolicy.RELIABLE:
            return False
        if requested.durability == DurabilityPolicy.TRANSIENT_LOCAL \
                and pub.durability != DurabilityPolicy.TRANSIENT_LOCAL:
            return False
    return True


def _enum(cls: Any, value: Any, unknown: Any) -> Any:
    try:
        return cls(int(value))
    except (ValueError, TypeError):
        return unknown


def _qos_time(duration: Duration) -> QosTime:
    nanoseconds = duration.nanoseconds
    if nanoseconds <= 0 or nanoseconds >= Infinite.nanoseconds:
        # rosbag2's encoding of 'infinite' (RMW_DURATION_INFINITE / unspecified).
        return QosTime(0, 0) if nanoseconds <= 0 else QosTime(2147483647, 4294967295)
    return QosTime(nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000)


def qos_to_bag(profile: QoSProfile) -> Qos:
    """Convert an rclpy QoS profile into the rosbags record stored in ``offered_qos_profiles``
    (durations in s + ns; unset 0 s 0 ns, infinite 2147483647 s 4294967295 ns)."""
    return Qos(_enum(QosHistory, profile.history, QosHistory.UNKNOWN), int(profile.depth),
               _enum(QosReliability, profile.reliability, QosReliability.UNKNOWN),
               _enum(QosDurability, profile.durability, QosDurability.UNKNOWN),
               _qos_time(profile.deadline), _qos_time(profile.lifespan),
               _enum(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
               _qos_time(profile.liveliness_lease_duration),
               bool(profile.avoid_ros_namespace_conventions))


def describe_subscription(qos: QoSProfile) -> str:
    """'reliable, transient-local, depth 50000' (depth in messages)."""
    rel = 'reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best-effort'
    dur = 'transient-local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL \
        else 'volatile'
    return f'{rel}, {dur}, depth {qos.depth}'
