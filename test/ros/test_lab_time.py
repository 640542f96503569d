"""LabTimeWatch names each jump of the node's clock by its JumpKind, the kinds
GravitationalContinuity.clock_jumped takes."""

from __future__ import annotations

import sys
from pathlib import Path

import rclpy
from rclpy.parameter import Parameter

from inertia_lab.estimation.continuity import JumpKind
from inertia_lab.ros.lab_time import LabTimeWatch

sys.path.insert(0, str(Path(__file__).parent))
from clock_messages import clock_msg  # noqa: E402

NS = 1_000_000_000


def test_a_jump_back_and_a_change_of_time_source_are_named_by_their_jump_kind() -> None:
    rclpy.init()
    try:
        from rclpy.node import Node
        node = Node('lab_time_watch_test',
                    parameter_overrides=[Parameter('use_sim_time', value=True)])
        got: list[tuple[JumpKind, int]] = []
        watch = LabTimeWatch(node, 1.0, 5.0, lambda kind, delta: got.append((kind, delta)),
                             lambda stalled: None)
        node._time_source.clock_callback(clock_msg(100 * NS))  # noqa: SLF001 - as /clock
        node._time_source.clock_callback(clock_msg(10 * NS))   # noqa: SLF001 - back 90 s
        node.set_parameters([Parameter('use_sim_time', value=False)])   # ROS time off
        assert [kind for kind, _ in watch.pending] == [JumpKind.BACK, JumpKind.SOURCE]
        watch.dispatch()
        assert [type(kind) for kind, _ in got] == [JumpKind, JumpKind]
        assert [kind for kind, _ in got] == [JumpKind.BACK, JumpKind.SOURCE]
        assert got[0][1] == -90 * NS
        assert (watch.jumps_back, watch.source_changes) == (1, 1) and not watch.pending
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
