"""Test-wide setup: the lab's ROS defaults and a ROS_DOMAIN_ID of the suite's own.

Every process a test starts inherits this environment, so a test run cannot cross-talk with
another run, a leftover process, or a lab on the default domain 0. DDS stays on loopback.
"""

from __future__ import annotations

import os

from inertia_lab.ros.env import ros_environment

# A domain of this run's own (100..199): parallel runs on one machine do not share one.
os.environ['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
ros_environment()
