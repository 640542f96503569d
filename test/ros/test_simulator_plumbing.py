"""What the simulator nodes share, on stand-ins for rclpy's node (no ROS graph): the lab
instant of a command (ros.progress.LabInstant), the parameters taken between runs and the
sample counts logged at exit (ros.simulator)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import pytest
from sensor_msgs.msg import JointState

from inertia_lab.params.spec import ParamSpec
from inertia_lab.ros.diagnostics import PUBLISHED_TAG
from inertia_lab.ros.progress import LabInstant
from inertia_lab.ros.sensor_messages import joint_velocity
from inertia_lab.ros.simulator import Refusal, SampleStreams, runtime_changes


class _Clock:
    def __init__(self) -> None:
        self.ns = 0

    def now(self) -> Any:
        return type('Time', (), {'nanoseconds': self.ns})()


class _Node:
    """What the helpers use of an rclpy node."""

    def __init__(self) -> None:
        self.clock = _Clock()
        self.services: list[str] = []
        self.published: list[Any] = []

    def get_clock(self) -> _Clock:
        return self.clock

    def get_name(self) -> str:
        return 'sim'

    def create_service(self, _type: Any, name: str, _callback: Any) -> None:
        self.services.append(name)

    def create_publisher(self, _type: Any, _topic: str, _qos: Any) -> Any:
        node = self
        return type('Publisher', (), {'publish': lambda _self, msg: node.published.append(msg)})()

    def create_timer(self, *_args: Any, **_kwargs: Any) -> None:
        pass


@dataclass
class _Param:
    name: str
    value: Any


def test_a_command_takes_the_later_of_the_node_clock_and_the_latest_clock_message() -> None:
    node = _Node()
    lab = LabInstant(node)
    node.clock.ns = 5
    assert lab.flush_ns() == 5 and lab.now_ns() == 5          # a timer: nothing remembered
    assert lab.flush_ns(9) == 9 and lab.latest_clock_ns == 9
    assert lab.now_ns() == 9                                   # rclpy has not applied it yet
    assert lab.flush_ns() == 5                                 # a flush takes its own message
    node.clock.ns = 12
    assert lab.now_ns() == 12


SPECS = {'mass_kg': ParamSpec('mass_kg', 1.0, 'a mass', 'kg', low=0.5)}


def test_a_parameter_change_is_screened_in_order() -> None:
    def changes(params: list[_Param], busy: str | None = None) -> list[tuple[str, Any]]:
        return list(runtime_changes(params, SPECS, ('mass_kg',), lambda _name: busy))

    assert changes([_Param('use_sim_time', True), _Param('mass_kg', 2.0)]) == \
        [('mass_kg', 2.0)]
    with pytest.raises(Refusal, match="^'seed' can only be set at start$"):
        changes([_Param('seed', 3)])
    with pytest.raises(Refusal, match='^not now$'):
        changes([_Param('mass_kg', 2.0)], busy='not now')
    with pytest.raises(Refusal, match='mass_kg'):
        changes([_Param('mass_kg', 0.1)])
    taken = []
    with pytest.raises(Refusal):                  # the ones before a refused one were taken
        for change in runtime_changes([_Param('mass_kg', 2.0), _Param('seed', 3)], SPECS,
                                      ('mass_kg',), lambda _name: None):
            taken.append(change)
    assert taken == [('mass_kg', 2.0)]


def test_the_counts_are_served_and_logged_at_exit(capsys: pytest.CaptureFixture[str]) -> None:
    node = _Node()
    streams = SampleStreams(node, {'/b': object(), '/a': object()})
    assert node.services == ['~/published_counts', '~/matched_subscriptions']
    streams.sent('/a', 7)
    streams.sent('/b', 0, count=0)
    streams.sent('/b', 9, count=3)
    assert streams.published == {'/b': 3, '/a': 1}
    streams.close()
    assert capsys.readouterr().out == PUBLISHED_TAG + json.dumps({'/b': 3, '/a': 1}) + '\n'
    assert node.published[-1].message == 'leaving'


@pytest.mark.parametrize('names, velocities, expected', [
    (['drive_sprocket'], [1.5], 1.5),
    (['other', 'drive_sprocket'], [0.0, -2.0], -2.0),
    (['other'], [1.0], None),                    # the joint missing
    (['drive_sprocket'], [], None),              # no velocity for it
    (['drive_sprocket'], [math.nan], None),      # NaN: a bad sample
], ids=['one', 'second', 'missing', 'no-velocity', 'nan'])
def test_joint_velocity_takes_only_a_finite_velocity_of_the_joint(
        names: list[str], velocities: list[float], expected: float | None) -> None:
    msg = JointState(name=names, velocity=velocities)
    assert joint_velocity(msg, 'drive_sprocket') == expected
