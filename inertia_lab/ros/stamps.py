"""Conversions between ROS time messages and integer nanoseconds."""

from __future__ import annotations

from builtin_interfaces.msg import Time

__all__ = ['ns_to_stamp', 'stamp_to_ns']


def ns_to_stamp(ns: int) -> Time:
    """builtin_interfaces/Time from ns."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_to_ns(stamp: Time) -> int:
    """ns from builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
