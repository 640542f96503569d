"""Logging helpers for nodes."""

from __future__ import annotations

from typing import Any

__all__ = ['log_at', 'log_outcome']


def log_outcome(node: Any, ok: bool, text: str) -> None:
    """Log ``text`` at INFO if ``ok`` else WARN.

    Two separate call sites on purpose: rclpy's logger raises "Logger severity cannot be
    changed between calls" when one call site logs at different severities.
    """
    if ok:
        node.get_logger().info(text)
    else:
        node.get_logger().warning(text)


def log_at(node: Any, level: str, text: str) -> None:
    """Log ``text`` at ``level``: 'error', 'warning' or anything else for INFO (one call site
    per severity, as in :func:`log_outcome`)."""
    if level == 'error':
        node.get_logger().error(text)
    elif level == 'warning':
        node.get_logger().warning(text)
    else:
        node.get_logger().info(text)
