"""The recorder's QoS mapping: its subscription profiles, compatibility with what publishers
offer, and the offered QoS records a bag stores (rclpy profiles, no ROS graph)."""

from __future__ import annotations

from types import SimpleNamespace

from rclpy.duration import Duration, Infinite
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from inertia_lab.ros import qos as lab_qos
from inertia_lab.ros.introspect import qos_from_bag
from inertia_lab.ros.record_qos import (DISCOVERED_DEPTH, RECORDING_PROFILES, compatible,
                                        describe_subscription, qos_to_bag)
from inertia_lab.topics import TOPICS

UNSET = QosTime(0, 0)

RELIABLE_LATCHED = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
RELIABLE = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT_LATCHED = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_every_registry_profile_has_a_recording_profile() -> None:
    assert {t.qos for t in TOPICS} <= set(RECORDING_PROFILES)


def test_latched_and_status_topics_are_queued_as_deep_as_the_sensor_streams() -> None:
    for name, lab in (('latched', lab_qos.LATCHED), ('status', lab_qos.STATUS)):
        profile = RECORDING_PROFILES[name]
        assert profile.depth == DISCOVERED_DEPTH == lab_qos.SENSOR_STREAM.depth
        assert (profile.history, profile.reliability, profile.durability) == \
            (lab.history, lab.reliability, lab.durability)
    assert RECORDING_PROFILES['latched'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert RECORDING_PROFILES['sensor'] == lab_qos.SENSOR_STREAM
    assert RECORDING_PROFILES['clock'] == lab_qos.CLOCK
    assert lab_qos.LATCHED.depth == 1                         # the lab's profile is untouched


def test_a_subscription_is_compatible_only_with_at_least_as_strong_publishers() -> None:
    assert compatible(RELIABLE_LATCHED, [RELIABLE_LATCHED, RELIABLE_LATCHED])
    assert not compatible(RELIABLE_LATCHED, [RELIABLE_LATCHED, RELIABLE])    # durability
    assert not compatible(RELIABLE_LATCHED, [BEST_EFFORT_LATCHED])            # reliability
    assert not compatible(RELIABLE, [BEST_EFFORT])
    assert compatible(RELIABLE, [RELIABLE_LATCHED, RELIABLE])
    assert compatible(BEST_EFFORT, [BEST_EFFORT, RELIABLE_LATCHED, BEST_EFFORT_LATCHED])
    assert compatible(RELIABLE_LATCHED, [])


def test_a_lab_profile_as_a_bag_stores_it() -> None:
    assert qos_to_bag(lab_qos.LATCHED) == Qos(
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
        UNSET, UNSET, QosLiveliness.SYSTEM_DEFAULT, UNSET, False)
    sensor = qos_to_bag(lab_qos.SENSOR_STREAM)
    assert (sensor.depth, sensor.reliability, sensor.durability) == \
        (50000, QosReliability.RELIABLE, QosDurability.VOLATILE)
    assert qos_to_bag(BEST_EFFORT).reliability == QosReliability.BEST_EFFORT


def test_durations_are_stored_in_s_and_ns_with_rosbag2s_infinite() -> None:
    profile = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=0,
                         deadline=Duration(seconds=1, nanoseconds=500_000_000),
                         lifespan=Infinite, liveliness=LivelinessPolicy.MANUAL_BY_TOPIC,
                         liveliness_lease_duration=Duration(nanoseconds=7),
                         avoid_ros_namespace_conventions=True)
    assert qos_to_bag(profile) == Qos(
        QosHistory.KEEP_ALL, 0, QosReliability.RELIABLE, QosDurability.VOLATILE,
        QosTime(1, 500_000_000), QosTime(2147483647, 4294967295),
        QosLiveliness.MANUAL_BY_TOPIC, QosTime(0, 7), True)


def test_a_policy_value_rosbags_does_not_know_is_stored_as_unknown() -> None:
    odd = SimpleNamespace(history=99, depth=3, reliability=None, durability='x',
                          deadline=Duration(), lifespan=Duration(), liveliness=99,
                          liveliness_lease_duration=Duration(),
                          avoid_ros_namespace_conventions=False)
    stored = qos_to_bag(odd)
    assert (stored.history, stored.reliability, stored.durability, stored.liveliness) == \
        (QosHistory.UNKNOWN, QosReliability.UNKNOWN, QosDurability.UNKNOWN,
         QosLiveliness.UNKNOWN)


def test_a_stored_profile_replays_with_the_same_reliability_and_durability() -> None:
    for profile in (lab_qos.LATCHED, lab_qos.SENSOR_STREAM, BEST_EFFORT, BEST_EFFORT_LATCHED):
        replayed = qos_from_bag(qos_to_bag(profile))
        assert (replayed.reliability, replayed.durability, replayed.depth) == \
            (profile.reliability, profile.durability, profile.depth)


def test_how_the_recorder_logs_a_subscription_profile() -> None:
    assert describe_subscription(RECORDING_PROFILES['latched']) == \
        'reliable, transient-local, depth 50000'
    assert describe_subscription(BEST_EFFORT) == 'best-effort, volatile, depth 5'
