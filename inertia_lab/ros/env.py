"""Environment defaults every lab process applies before it imports rclpy.

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` unless the user chose a range (or the legacy
  ``ROS_LOCALHOST_ONLY``): DDS discovery and traffic stay on the loopback interface. Widen it
  for a multi-host lab with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (see README).
- ``AMENT_PREFIX_PATH`` defaults to the interpreter's prefix so that ament_index_python finds
  the packages installed from PyPI wheels.
- ``OPENBLAS_NUM_THREADS=1`` unless set: numpy/scipy's OpenBLAS runs one thread per process.
  A lab runs ten processes on a few cores; OpenBLAS's spinning worker threads made the live
  joint fit of ``gravitational_estimator`` several times slower at 60x lab time (the
  gravitational session took 57 s instead of 36 s on 2 cores). It takes effect in a process
  that applies it before numpy is imported, and in every node the campaign starts.
"""

from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping

__all__ = ['apply_ros_defaults', 'ros_environment']


def ros_environment(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Set the lab's defaults in ``env`` (default: ``os.environ``) and return it."""
    env = os.environ if env is None else env
    if not env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') and not env.get('ROS_LOCALHOST_ONLY'):
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if not env.get('AMENT_PREFIX_PATH'):
        env['AMENT_PREFIX_PATH'] = sys.prefix
    if not env.get('OPENBLAS_NUM_THREADS'):
        env['OPENBLAS_NUM_THREADS'] = '1'
    return env


def apply_ros_defaults() -> None:
    """Apply :func:`ros_environment` to this process."""
    ros_environment()
