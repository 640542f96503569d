"""Test-wide setup: the lab's ROS defaults and a ROS_DOMAIN_ID of the suite's own.

Every process a test starts inherits this environment, so a test run cannot cross-talk with
another run, a leftover process, or a lab on the default domain 0. DDS stays on loopback.
"""

from __future__ import annotations

import os

import pytest

from inertia_lab.ros.env import ros_environment

# A domain of this run's own (100..199): parallel runs on one machine do not share one.
os.environ['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
ros_environment()

#: Tests that start the lab's processes (nodes, campaigns, recorders): under pytest-xdist
#: (``scripts/test.sh`` on two or more CPUs) they all run in one worker, one after the other,
#: beside the in-process tests the other worker takes, so that two lab graphs never compete.
LAB_PROCESS_TESTS = ('test/cli/', 'test/nodes/', 'test/tools/', 'test/view/', 'test/report/',
                     'test/bag/test_recorder.py', 'test/exposure/test_dds_loopback.py')


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    root = config.rootpath
    for item in items:
        where = item.path.relative_to(root).as_posix() if item.path.is_relative_to(root) \
            else ''
        if where.startswith(LAB_PROCESS_TESTS):
            item.add_marker(pytest.mark.xdist_group('lab_processes'))
