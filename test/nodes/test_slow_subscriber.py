"""A slow subscriber does not stall the simulators: the encoder and the IMU publish every
sample due on lab time while a subscriber that takes 20 ms per message falls behind (it loses
on its own side: reliable, depth 10)."""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import FluidPressure, Imu, JointState

from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.cli.operator import operator_session
from inertia_lab.cli.summary import published_counts
from inertia_lab.ros.runner import spin_in_thread

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ROOT / 'config' / 'lab.yaml'
LAB_S = 3.0


@pytest.mark.parametrize(('simulator', 'topic', 'cls', 'rate'), [
    ('rs38_encoder', '/drive_wheel/joint_states', JointState, 500.0),
    ('gx1_imu', '/pendulum/imu/data', Imu, 200.0),
])
def test_a_slow_subscriber_does_not_slow_the_simulator(tmp_path: Path, simulator: str,
                                                       topic: str, cls: type,
                                                       rate: float) -> None:
    group = ProcessGroup(tmp_path, os.environ)
    got = [0]
    lock = threading.Lock()

    def slow(_data: bytes) -> None:
        time.sleep(0.02)
        with lock:
            got[0] += 1

    try:
        group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                    ['--ros-args', '--params-file', str(PARAMS), '-p', 'speed_factor:=1.0',
                     '-p', 'start_paused:=true'])
        group.start(simulator, f'inertia_lab.nodes.{simulator}',
                    ['--ros-args', '--params-file', str(PARAMS), '-p', 'use_sim_time:=true',
                     '-p', f'sample_rate_hz:={rate!r}'])
        with operator_session(use_sim_time=True, wall_timeout_s=30.0) as op, \
                _slow_node(cls, topic, slow):
            op.wait_for('the simulator to publish', lambda: bool(
                op.get_publishers_info_by_topic(topic)))
            time.sleep(1.0)
            assert op.call_trigger('/lab_clock/start')[0]
            # counted from the simulator's first samples on: its /clock reader (or ours) may
            # match later than the sample topic did
            op.wait_for('the simulator to follow lab time',
                        lambda: _published(op, simulator, topic) > 0)
            p0, t0 = _published(op, simulator, topic), op.now_s()
            while op.now_s() - t0 < LAB_S:
                time.sleep(0.05)
            op.call_trigger('/lab_clock/pause')
            lab_s = op.now_s() - t0
            time.sleep(0.5)
            group.stop(simulator)
            assert not group.failed()
    finally:
        group.stop_all([simulator, 'lab_clock'])
    published = published_counts(tmp_path).get(topic, 0) - p0
    expected = rate * lab_s
    assert published == pytest.approx(expected, rel=0.03, abs=3)   # every sample due
    with lock:
        assert got[0] < 0.5 * published          # the subscriber really was too slow


@contextmanager
def _slow_node(cls: type, topic: str, callback: Any) -> Iterator[None]:
    """A node of its own (own context, own executor thread) subscribing ``topic`` with
    ``callback``: its slowness holds up nobody's callbacks but its own."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    context = Context()
    rclpy.init(context=context)
    node = Node('slow_subscriber', context=context)
    node.create_subscription(cls, topic, callback, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        with spin_in_thread(executor):
            yield
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _published(op: Any, simulator: str, topic: str) -> int:
    """Messages ``simulator`` has published on ``topic`` so far (its ~/published_counts)."""
    ok, text = op.call_trigger(f'/{simulator}/published_counts')
    return int(json.loads(text)[topic]) if ok else 0


@pytest.mark.parametrize(('simulator', 'topic', 'cls', 'others'), [
    ('gx1_imu', '/pendulum/imu/data', Imu, ['/sim/pendulum/state']),
    ('gear_select', '/transmission/control_pressure', FluidPressure, []),
])
def test_a_simulator_reports_its_writers_matched_subscriptions(
        tmp_path: Path, simulator: str, topic: str, cls: type, others: list[str]) -> None:
    # what the campaign waits for before it starts lab time (ros/stream_services)
    group = ProcessGroup(tmp_path, os.environ)
    try:
        group.start(simulator, f'inertia_lab.nodes.{simulator}',
                    ['--ros-args', '--params-file', str(PARAMS), '-p', 'use_sim_time:=true'])
        with operator_session(use_sim_time=True, wall_timeout_s=30.0) as op:
            op.wait_for(simulator, lambda: bool(op.get_publishers_info_by_topic(topic)))

            def matched() -> dict[str, int]:
                ok, text = op.call_trigger(f'/{simulator}/matched_subscriptions')
                assert ok
                return json.loads(text)

            before = matched()
            assert set(before) == {topic, *others}
            op.create_subscription(cls, topic, lambda _m: None, QoSProfile(depth=10), raw=True)
            op.wait_for('the writer to match the new reader', lambda: matched()[
                topic] == before[topic] + 1)
            assert all(matched()[t] == before[t] for t in others)
            ok, text = op.call_trigger(f'/{simulator}/published_counts')
            assert ok and json.loads(text) == dict.fromkeys([topic, *others], 0)
    finally:
        group.stop_all()
