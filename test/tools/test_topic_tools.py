"""``inertia-lab topic echo|hz|bw|info|list`` against publishers of the test (processes run
side by side to keep the module short)."""

from __future__ import annotations

import re
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from inertia_lab.ros.qos import LATCHED
from tools_support import finish, start

RATE_HZ = 50.0


@pytest.fixture(scope='module')
def graph(ros_node):
    node = ros_node
    latched = node.create_publisher(JointState, '/tools_test/latched', LATCHED)
    msg = JointState()
    msg.header.frame_id = 'rig'
    msg.header.stamp.sec = 12
    msg.name = ['drive_sprocket', 'idler']
    msg.position = [1.5, -2.0]
    latched.publish(msg)
    stream = node.create_publisher(String, '/tools_test/stream', 100)
    payload = String(data='x' * 100)
    node.create_timer(1.0 / RATE_HZ, lambda: stream.publish(payload))
    # a best-effort volatile publisher and a reliable transient-local subscription: no match
    weak = node.create_publisher(String, '/tools_test/mismatch', QoSProfile(
        depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE))
    node.create_subscription(String, '/tools_test/mismatch', lambda _m: None, QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    time.sleep(0.2)
    yield node
    for pub in (latched, stream, weak):
        node.destroy_publisher(pub)


@pytest.fixture(scope='module')
def results(graph):
    """Every command at once; its (code, stdout, stderr)."""
    commands = {
        'echo': ('topic', 'echo', '/tools_test/latched', '--once', '--duration', '20'),
        'field': ('topic', 'echo', '/tools_test/latched', '--once', '--field', 'header.stamp',
                  '--csv', '--duration', '20'),
        'hz': ('topic', 'hz', '/tools_test/stream', '--count', '100', '--duration', '20'),
        'bw': ('topic', 'bw', '/tools_test/stream', '--count', '60', '--duration', '20'),
        'info': ('topic', 'info', '/tools_test/mismatch', '-v', '--spin-time', '8'),
        'list': ('topic', 'list', '-t', '--spin-time', '8'),
    }
    procs = {key: start(*args) for key, args in commands.items()}
    return {key: finish(proc, 40) for key, proc in procs.items()}


def test_echo_once_of_a_latched_topic_prints_its_yaml_at_once(results):
    code, out, err = results['echo']
    assert code == 0, err
    assert out.startswith('header:\n  stamp:\n    sec: 12\n    nanosec: 0\n  frame_id: rig\n')
    assert 'name:\n- drive_sprocket\n- idler\n' in out
    assert 'position:\n- 1.5\n- -2.0\n' in out and 'velocity: []' in out
    assert out.rstrip().endswith('---')


def test_echo_of_one_field_as_csv_prints_its_leaves(results):
    code, out, err = results['field']
    assert code == 0, err
    assert out.strip() == '12,0'


def test_hz_of_a_known_rate_publisher_is_within_tolerance(results):
    code, out, err = results['hz']
    assert code == 0, err
    rates = [float(x) for x in re.findall(r'average rate: ([\d.]+)', out)]
    assert rates and abs(rates[-1] - RATE_HZ) < 0.25 * RATE_HZ, out
    assert re.search(r'min: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: \d+', out)


def test_bw_reports_the_message_size_and_a_plausible_rate(results):
    code, out, err = results['bw']
    assert code == 0, err
    # String of 100 chars: 4 (encapsulation) + 4 (length) + 101 (with NUL), padded: 109..112
    size = float(re.findall(r'Message size mean: ([\d.]+) B', out)[-1])
    assert 108 <= size <= 112, out
    rate = float(re.findall(r'([\d.]+) KB/s', out)[-1]) * 1000
    # plausible, not timed: a wall-clock rate on a loaded 2-core machine scatters (a factor
    # of 2 off would still fail)
    assert abs(rate - RATE_HZ * size) < 0.6 * RATE_HZ * size, out


def test_info_names_the_policies_that_keep_a_pair_apart(results):
    code, out, err = results['info']
    assert code == 0, err
    assert 'Publisher count: 1' in out and 'Subscription count: 1' in out
    assert 'best effort, volatile' in out and 'reliable, transient local' in out
    line = next(x for x in out.splitlines() if x.startswith('Incompatible QoS'))
    assert 'reliability: publisher offers best_effort' in line
    assert 'durability: publisher offers volatile' in line


def test_list_shows_the_topics_with_their_types(results):
    code, out, err = results['list']
    assert code == 0, err
    assert '/tools_test/latched [sensor_msgs/msg/JointState]' in out
    assert '/tools_test/stream [std_msgs/msg/String]' in out
