"""DDS stays on loopback unless the user widens it; ament finds the venv's packages."""

from __future__ import annotations

import subprocess
import sys

from inertia_lab.ros.env import ros_environment


def test_an_unset_range_becomes_localhost() -> None:
    env = ros_environment({})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['AMENT_PREFIX_PATH'] == sys.prefix


def test_a_range_the_user_chose_is_kept() -> None:
    env = ros_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'AMENT_PREFIX_PATH': '/x'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    assert env['AMENT_PREFIX_PATH'] == '/x'


def test_openblas_runs_one_thread_per_process_unless_the_user_chose() -> None:
    assert ros_environment({})['OPENBLAS_NUM_THREADS'] == '1'
    assert ros_environment({'OPENBLAS_NUM_THREADS': '4'})['OPENBLAS_NUM_THREADS'] == '4'


def test_the_legacy_localhost_only_setting_is_respected() -> None:
    env = ros_environment({'ROS_LOCALHOST_ONLY': '1'})
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE' not in env


def test_a_node_started_without_a_range_runs_on_localhost() -> None:
    code = ('import os, sys\n'
            'from inertia_lab.ros.runner import run_node\n'
            'def factory():\n'
            '    print(os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"], flush=True)\n'
            '    raise SystemExit(0)\n'
            'run_node(factory, ["x"], "probe")\n')
    env = {k: v for k, v in __import__('os').environ.items()
           if k not in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOCALHOST_ONLY')}
    proc = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.stdout.strip() == 'LOCALHOST', proc.stderr
