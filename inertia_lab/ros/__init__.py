"""Shared ROS plumbing: environment defaults, QoS profiles, parameters, topics."""

from inertia_lab.ros.env import apply_ros_defaults

__all__ = ['apply_ros_defaults']
