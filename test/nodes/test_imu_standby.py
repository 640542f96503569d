"""A 3DM-GX1 standing by (``stream_at_start`` false): it starts up and is discovered, but
publishes no sample and takes no part in lab time until ~/start_stream; then it streams from
the current lab instant. The campaign starts it so while the last gear is tested."""

from __future__ import annotations

from pathlib import Path

from sensor_msgs.msg import Imu

from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.cli.operator import operator_session
from inertia_lab.ros.qos import SENSOR_STREAM
from inertia_lab.ros.stamps import stamp_to_ns

ROOT = Path(__file__).resolve().parents[2]
LAB = ['--params-file', str(ROOT / 'config' / 'lab.yaml'), '-p', 'use_sim_time:=true']


def test_a_standing_by_imu_publishes_nothing_and_holds_no_lab_time_until_started(
        group: ProcessGroup) -> None:
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=20.0'])
    group.start('gx1_imu', 'inertia_lab.nodes.gx1_imu',
                ['--ros-args', *LAB, '-p', 'stream_at_start:=false'])
    with operator_session(use_sim_time=True, wall_timeout_s=60.0) as op:
        stamps: list[int] = []
        op.create_subscription(Imu, '/pendulum/imu/data',
                               lambda m: (stamps.append(stamp_to_ns(m.header.stamp)),
                                          op._notify()), SENSOR_STREAM)
        op.wait_for('gx1_imu to say it stands by',
                    lambda: op.diagnostic('gx1_imu', 'streaming') == 'False')
        ok, message = op.call_trigger('/gx1_imu/swing')
        assert not ok and 'start_stream' in message
        # lab time runs on without it: a producer that reported would hold it
        start_s = op.now_s()
        op.wait_for('lab time to run 5 s past the standby', lambda: op.now_s() > start_s + 5)
        assert stamps == [] and 'gx1_imu' not in op.reporting()
        ok, message = op.call_trigger('/gx1_imu/start_stream')
        assert ok, message
        started_ns = round(op.now_s() * 1e9)
        op.wait_for('IMU samples', lambda: len(stamps) >= 50)
        assert 'gx1_imu' in op.reporting()
        op.wait_for('gx1_imu to say it streams',
                    lambda: op.diagnostic('gx1_imu', 'streaming') == 'True')
        # from about the instant it was started, not from the start of lab time
        assert stamps[0] >= started_ns - round(2e9)
        ok, message = op.call_trigger('/gx1_imu/start_stream')
        assert ok and 'already' in message


def test_a_subscriber_that_matches_late_gets_the_status_at_once(group: ProcessGroup) -> None:
    # no lab_clock: lab time never starts, so the node's periodic status never fires; only
    # the status it sends when a subscriber matches can reach the operator
    group.start('gx1_imu', 'inertia_lab.nodes.gx1_imu',
                ['--ros-args', *LAB, '-p', 'stream_at_start:=false'])
    with operator_session(use_sim_time=True, wall_timeout_s=30.0) as op:
        op.wait_for("gx1_imu's status", lambda: op.diagnostic('gx1_imu', 'item') == 'platform')
        assert op.now_s() == 0.0
