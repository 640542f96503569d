"""Helpers of the bag/topic tool tests: run ``inertia-lab`` as a process, a ROS test node."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from inertia_lab.ros.runner import spin_in_thread

#: The real rosbag2's bags, in shared/ beside the repository (as CI lays it out).
PEER_BAGS = Path(__file__).resolve().parents[2].parent / 'shared' / 'peer-bags'
CLI = [sys.executable, '-m', 'inertia_lab.cli.main']


def start(*args: str) -> subprocess.Popen[str]:
    """``inertia-lab ARGS`` as a child process (own process group), text output."""
    return subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def finish(proc: subprocess.Popen[str], timeout: float = 30.0) -> tuple[int, str, str]:
    """Wait for ``proc``; return (exit code, stdout, stderr); kill its group on timeout."""
    import os
    import signal
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise AssertionError(f'{proc.args} did not end: {out} {err}') from None
    return proc.returncode, out, err


@pytest.fixture(scope='package')
def ros_node() -> Iterator[object]:
    """An rclpy node of the test, spinning in a background thread (its own context)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    context = Context()
    rclpy.init(context=context)
    node = Node('tools_test', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        with spin_in_thread(executor, period_s=0.02):
            yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
