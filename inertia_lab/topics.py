"""Every topic and service of the lab in one table (pure data, no rclpy).

The README's tables, the recorder's default topic list and the QoS each node uses come from
here. ``qos`` names a profile of :mod:`inertia_lab.ros.qos`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ['SERVICES', 'TOPICS', 'Service', 'Topic', 'topic']


@dataclass(frozen=True)
class Topic:
    """A topic: name, ROS type (``pkg/msg/Type``), QoS profile name, publisher, meaning."""

    name: str
    type: str
    qos: str
    publisher: str
    description: str
    ground_truth: bool = False


@dataclass(frozen=True)
class Service:
    """A service: name, ROS type (``pkg/srv/Type``), server node, meaning."""

    name: str
    type: str
    server: str
    description: str


TOPICS: tuple[Topic, ...] = (
    Topic('/clock', 'rosgraph_msgs/msg/Clock', 'clock', 'lab_clock',
          'Lab time, advancing at speed_factor x wall time; every node runs on use_sim_time.'),
    Topic('/transmission/gear', 'std_msgs/msg/String', 'latched', 'gear_select',
          "Engaged gear label: 'N', 'I', 'II', 'III' or 'IV'."),
    Topic('/transmission/shift_in_progress', 'std_msgs/msg/Bool', 'latched', 'gear_select',
          'True from a shift command until the commanded gear is engaged.'),
    Topic('/transmission/control_pressure', 'sensor_msgs/msg/FluidPressure', 'sensor',
          'gear_select',
          'Absolute control pressure (Pa) in the clutch of the commanded gear; variance = 0.'),
    Topic('/transmission/gear_command', 'std_msgs/msg/String', 'status', '(user)',
          "Gear command: a label 'N', 'I', 'II', 'III' or 'IV' (subscribed by gear_select)."),
    Topic('/transmission/gear_command_result', 'std_msgs/msg/String', 'status', 'gear_select',
          "Answer to each command: 'accepted: II' or 'refused: <reason>'."),
    Topic('/drive_wheel/joint_states', 'sensor_msgs/msg/JointState', 'sensor', 'rs38_encoder',
          "RS-38 on the drive sprocket: name ['drive_sprocket'], position (rad, from counts), "
          'velocity (rad/s, counts over the sample interval), effort [NaN] (not measured); '
          'header.stamp = sampling instant.'),
    Topic('/sim/rig/joint_states', 'sensor_msgs/msg/JointState', 'sensor', 'rs38_encoder',
          'Ground truth: true sprocket angle (rad) and speed (rad/s) at each sampling instant.',
          ground_truth=True),
    Topic('/sim/rig/phase', 'std_msgs/msg/String', 'latched', 'rs38_encoder',
          "Ground truth: rig phase 'idle', 'falling', 'running_down' or 'stopped'.",
          ground_truth=True),
    Topic('/sim/rig/run', 'diagnostic_msgs/msg/DiagnosticStatus', 'latched', 'rs38_encoder',
          'Ground truth of the latest run: gear, mass, true inertia and friction, release, '
          'landing and stop instants, published counts (key/value pairs, SI units).',
          ground_truth=True),
    Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'status', '(every node)',
          'Node state and sample counters, once per lab second.'),
)

SERVICES: tuple[Service, ...] = (
    *(Service(f'/gear_select/engage_{gear}', 'std_srvs/srv/Trigger', 'gear_select',
              f'Command gear {gear}; refused with a reason while the sprocket turns.')
      for gear in ('N', 'I', 'II', 'III', 'IV')),
    Service('/rs38_encoder/release', 'std_srvs/srv/Trigger', 'rs38_encoder',
            'Release the weight; refused while no gear is engaged, a shift is in progress or '
            'a run is under way.'),
    Service('/lab_clock/start', 'std_srvs/srv/Trigger', 'lab_clock',
            'Start (or resume) advancing /clock.'),
    Service('/lab_clock/pause', 'std_srvs/srv/Trigger', 'lab_clock', 'Hold /clock.'),
)


def topic(name: str) -> Topic:
    """Return the registered topic ``name``; raise KeyError if it is not a lab topic."""
    for item in TOPICS:
        if item.name == name:
            return item
    raise KeyError(name)
