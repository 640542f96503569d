"""Fixtures of the bag/topic tool tests."""

from tools_support import ros_node  # noqa: F401 - the fixture
