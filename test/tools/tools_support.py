"""Helpers of the bag/topic tool tests: run ``inertia-lab`` as a process, a ROS test node."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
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


@contextmanager
def spinning_node(name: str, domain_id: int | None = None) -> Iterator[object]:
    """An rclpy node in a context of its own (in ``domain_id``, default the environment's),
    spinning in a background thread."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    context = Context()
    if domain_id is None:
        rclpy.init(context=context)
    else:
        rclpy.init(context=context, domain_id=domain_id)
    node = Node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        with spin_in_thread(executor, period_s=0.02):
            yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.fixture(scope='package')
def ros_node() -> Iterator[object]:
    """An rclpy node of the test, spinning in a background thread (its own context)."""
    with spinning_node('tools_test') as node:
        yield node
