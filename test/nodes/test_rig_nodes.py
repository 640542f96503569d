"""The rig and gear-select nodes refuse what a real rig would refuse, with a reason."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.cli.operator import LabOperator, operator_session
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM

ROOT = Path(__file__).resolve().parents[2]
ROS = ['--ros-args', '--params-file', str(ROOT / 'config' / 'lab.yaml'),
       '-p', 'use_sim_time:=true']


Lab = tuple[ProcessGroup, LabOperator]


@pytest.fixture()
def lab(tmp_path: Path) -> Iterator[Lab]:
    group = ProcessGroup(tmp_path / 'logs', dict(os.environ))
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=20.0'])
    group.start('rs38_encoder', 'inertia_lab.nodes.rs38_encoder', ROS)
    try:
        with operator_session(use_sim_time=True, wall_timeout_s=60.0) as operator:
            # the operator holds lab time: a run stands still while the test talks to the rig,
            # however long an answer takes on a slow machine
            operator.hold_lab_time()
            operator.begin_lab_time()
            yield group, operator
    finally:
        group.stop_all()


def publish_gear(operator: LabOperator, gear: str) -> None:
    gear_pub = operator.create_publisher(String, '/transmission/gear', LATCHED)
    shift_pub = operator.create_publisher(Bool, '/transmission/shift_in_progress', LATCHED)
    gear_pub.publish(String(data=gear))
    shift_pub.publish(Bool(data=False))
    operator.wait_for('the rig to see the gear',
                      lambda: operator.diagnostic('rs38_encoder', 'gear') == gear)


def test_release_is_refused_while_no_gear_is_engaged(lab: Lab) -> None:
    _, operator = lab
    ok, message = operator.call_trigger('/rs38_encoder/release')
    assert not ok and 'no gear engaged' in message


def test_release_and_weight_change_are_refused_during_a_run(lab: Lab) -> None:
    _, operator = lab
    publish_gear(operator, 'I')
    # at rest the same change is accepted
    changed, reason = operator.set_double('rs38_encoder', 'drop_mass_kg', 600.0)
    assert changed, reason
    run_id = operator.start_run()
    operator.wait_for(f'run {run_id} to start', lambda: run_id in operator.runs)
    again, why = operator.call_trigger('/rs38_encoder/release')
    assert not again and 'in progress' in why
    changed, reason = operator.set_double('rs38_encoder', 'drop_mass_kg', 500.0)
    assert not changed and 'during a run' in reason


def test_a_weight_too_light_for_the_friction_is_refused(lab: Lab) -> None:
    _, operator = lab
    publish_gear(operator, 'I')
    changed, reason = operator.set_double('rs38_encoder', 'drop_mass_kg', 100.0)
    assert changed, reason
    ok, message = operator.call_trigger('/rs38_encoder/release')
    assert not ok and 'cannot move the sprocket' in message


def test_an_invalid_weight_is_refused_naming_the_parameter(lab: Lab) -> None:
    _, operator = lab
    changed, reason = operator.set_double('rs38_encoder', 'drop_mass_kg', -5.0)
    assert not changed and "'drop_mass_kg'" in reason


def test_gear_select_refuses_a_shift_while_the_sprocket_turns(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path / 'logs', dict(os.environ))
    group.start('gear_select', 'inertia_lab.nodes.gear_select',
                ['--ros-args', '-p', 'use_sim_time:=false'])
    try:
        with operator_session(use_sim_time=False, wall_timeout_s=30.0) as operator:
            operator.wait_for('gear N', lambda: operator.gear == 'N')
            joint = operator.create_publisher(JointState, '/drive_wheel/joint_states',
                                              SENSOR_STREAM)
            msg = JointState(name=['drive_sprocket'], position=[0.0], velocity=[1.5],
                             effort=[float('nan')])
            operator.wait_for('gear_select to listen', lambda: joint.get_subscription_count())
            for _ in range(5):
                joint.publish(msg)
                time.sleep(0.05)
            ok, message = operator.call_trigger('/gear_select/engage_II')
            assert not ok and 'turns' in message
            msg.velocity = [0.0]
            for _ in range(5):
                joint.publish(msg)
                time.sleep(0.05)
            ok, message = operator.call_trigger('/gear_select/engage_II')
            assert ok, message
            operator.wait_for('gear II', lambda: operator.gear == 'II')
    finally:
        group.stop_all()


def test_gear_select_reads_the_sprocket_only_when_a_gear_is_commanded() -> None:
    """The interlock takes the newest encoder sample on a command instead of a callback per
    sample: none of the subscriptions an executor spins is on the encoder stream. No sample
    yet means at rest; a NaN or foreign sample leaves the speed last read."""
    from rclpy.executors import SingleThreadedExecutor

    from inertia_lab.nodes.gear_select import JOINT_TOPIC, GearSelectNode
    from inertia_lab.ros.runner import spin_in_thread

    with operator_session(use_sim_time=False, wall_timeout_s=30.0) as operator:
        node = GearSelectNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spun = [sub.topic_name for n in executor.get_nodes() for sub in n.subscriptions]
        assert '/transmission/gear_command' in spun and JOINT_TOPIC not in spun
        joint = operator.create_publisher(JointState, JOINT_TOPIC, SENSOR_STREAM)

        def publish(name: str, velocity: float) -> None:
            msg = JointState(name=[name], position=[0.0], velocity=[velocity],
                             effort=[float('nan')])
            for _ in range(5):
                joint.publish(msg)
                time.sleep(0.05)

        try:
            with spin_in_thread(executor):
                ok, message = operator.call_trigger('/gear_select/engage_I')
                assert ok, message
                operator.wait_for('gear_select to listen',
                                  lambda: joint.get_subscription_count())
                publish('drive_sprocket', 1.5)
                ok, message = operator.call_trigger('/gear_select/engage_II')
                assert not ok and 'turns' in message
                publish('drive_sprocket', float('nan'))
                ok, message = operator.call_trigger('/gear_select/engage_II')
                assert not ok and 'turns' in message
                publish('idler', 0.0)
                ok, message = operator.call_trigger('/gear_select/engage_II')
                assert not ok and 'turns' in message
                publish('drive_sprocket', 0.0)
                ok, message = operator.call_trigger('/gear_select/engage_II')
                assert ok, message
        finally:
            node.destroy_node()
        operator.wait_for('the interlock to leave the graph',
                          lambda: operator.count_subscribers(JOINT_TOPIC) == 0)
