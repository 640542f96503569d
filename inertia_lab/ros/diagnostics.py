"""Building diagnostic_msgs messages (diagnostic_updater is not on PyPI)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.event_handler import PublisherEventCallbacks

from inertia_lab.ros.qos import STATUS

__all__ = ['PUBLISHED_TAG', 'NodeDiagnostics', 'diagnostic_array', 'resend_on_match', 'status']

#: Line prefix with which a simulator node logs its per-topic publication counts at exit.
PUBLISHED_TAG = 'PUBLISHED '

LEVELS = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
          'error': DiagnosticStatus.ERROR, 'stale': DiagnosticStatus.STALE}


def status(name: str, hardware_id: str, level: str, message: str,
           values: Mapping[str, object]) -> DiagnosticStatus:
    """One DiagnosticStatus; ``level`` is 'ok', 'warn', 'error' or 'stale'."""
    return DiagnosticStatus(level=LEVELS[level], name=name, hardware_id=hardware_id,
                            message=message,
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


def diagnostic_array(stamp: Time, *statuses: DiagnosticStatus) -> DiagnosticArray:
    """A DiagnosticArray at ``stamp`` (builtin_interfaces/Time)."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = list(statuses)
    return msg


def resend_on_match(resend: Callable[[], None]) -> PublisherEventCallbacks:
    """Event callbacks of a volatile status publisher that call ``resend`` whenever a new
    subscriber matches: what it published before that never reached the subscriber."""
    seen = [0]

    def matched(info: Any) -> None:
        # by the count, not current_count_change: the EventsExecutor delivers the change
        # already reset to 0
        if info.current_count > seen[0]:
            resend()
        seen[0] = info.current_count
    return PublisherEventCallbacks(matched=matched)


class NodeDiagnostics:
    """A node's own ``/diagnostics`` status: one DiagnosticStatus ``name`` / ``hardware_id``
    per message, stamped with the node's clock (lab time with ``use_sim_time``).

    ``/diagnostics`` is volatile: a status published before a new subscriber has matched
    (an operator waiting for what a node has just seen, a node just started) never reaches it.
    ``resend`` (the node's own status callback) is called whenever a subscriber matches, so
    that it has the current status at once, not at the next period.

    Args:
        node: The rclpy node (rclpy nodes carry no type hints).
        name: The status name (the node's, by the lab's convention).
        hardware_id: What the status is about (e.g. 'rs38_drive_sprocket').
        resend: Publishes the node's current status (called on each new match).
    """

    def __init__(self, node: Any, name: str, hardware_id: str,
                 resend: Callable[[], None] | None = None) -> None:
        self._node, self._name, self._hardware_id = node, name, hardware_id
        self._pub = node.create_publisher(
            DiagnosticArray, '/diagnostics', STATUS,
            event_callbacks=resend_on_match(resend) if resend is not None else None)

    def publish(self, level: str, message: str, values: Mapping[str, object]) -> None:
        """Publish the status now; ``level`` as :func:`status` takes it."""
        self._pub.publish(diagnostic_array(self._node.get_clock().now().to_msg(), status(
            self._name, self._hardware_id, level, message, values)))
