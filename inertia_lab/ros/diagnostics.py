"""Building diagnostic_msgs messages (diagnostic_updater is not on PyPI)."""

from __future__ import annotations

from collections.abc import Mapping

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

__all__ = ['PUBLISHED_TAG', 'diagnostic_array', 'status']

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
