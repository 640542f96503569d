"""A /clock message for tests that drive a node's time source by hand."""

from __future__ import annotations

from rosgraph_msgs.msg import Clock


def clock_msg(ns: int) -> Clock:
    """rosgraph_msgs/Clock at ``ns`` nanoseconds of lab time."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
    return msg
