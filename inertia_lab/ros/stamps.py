"""Conversions between ROS time messages and integer nanoseconds."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from builtin_interfaces.msg import Time

__all__ = ['clock_reader', 'ns_to_stamp', 'stamp_to_ns']


def ns_to_stamp(ns: int) -> Time:
    """builtin_interfaces/Time from ns."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_to_ns(stamp: Time) -> int:
    """ns from builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def clock_reader(clock: Any) -> Callable[[], int]:
    """A function returning ``clock``'s time now in int ns (ROS or lab time, as the clock is).

    The same value as ``clock.now().nanoseconds`` at about a third of its cost (no
    :class:`rclpy.time.Time` object per call: rclpy 7's Clock keeps its rcl clock as a private
    attribute, read here under the clock's lock as :meth:`rclpy.clock.Clock.now` does); falls
    back to ``now()`` where that attribute is absent. For a per-message hot path (the recorder).
    """
    raw = getattr(clock, '_Clock__clock', None)
    if raw is None or not hasattr(raw, 'get_now'):
        return lambda: clock.now().nanoseconds
    handle = clock.handle

    def now_ns() -> int:
        with handle:
            return raw.get_now().nanoseconds
    return now_ns
