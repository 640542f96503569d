"""clock_reader reads the same time as Clock.now(), on the system clock and on lab time."""

from __future__ import annotations

import sys
from pathlib import Path

import rclpy
from rclpy.clock import Clock, ClockType

from inertia_lab.ros.stamps import clock_reader

sys.path.insert(0, str(Path(__file__).parent))
from clock_messages import clock_msg  # noqa: E402


def test_system_clock_reads_as_now() -> None:
    clock = Clock(clock_type=ClockType.SYSTEM_TIME)
    now_ns = clock_reader(clock)
    a = clock.now().nanoseconds
    b = now_ns()
    c = clock.now().nanoseconds
    assert a <= b <= c


def test_a_ros_clock_on_lab_time_reads_the_lab_time() -> None:
    rclpy.init()
    try:
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        node = Node('clock_reader_test',
                    parameter_overrides=[Parameter('use_sim_time', value=True)])
        clock = node.get_clock()
        now_ns = clock_reader(clock)
        assert now_ns() == 0                       # no /clock yet
        node._time_source.clock_callback(  # noqa: SLF001 - as a /clock message does
            clock_msg(1234567890123))
        assert now_ns() == clock.now().nanoseconds == 1234567890123
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
