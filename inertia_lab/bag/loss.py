"""Loss counters of a recording: per topic received vs written, and gaps in header stamps.

Pure Python, no rclpy. A :class:`LossTracker` is fed every message the recorder receives
(raw CDR); for message types whose first field is a ``std_msgs/Header`` it keeps the header
stamps (read straight from the CDR: encapsulation header, then ``int32 sec, uint32 nanosec``).
At the end, :meth:`LossTracker.summary` counts, per topic, the intervals between consecutive
stamps longer than 1.5 x the median interval (a *gap*) and the messages those gaps likely
miss (``round(interval / median) - 1`` each). A topic without header stamps, or with fewer
than 3 stamps, gets no gap figures.

The summary is stored in the bag's ``metadata.yaml`` ``custom_data`` under
:data:`CUSTOM_DATA_KEY` as one JSON string (rosbag2 keeps ``custom_data`` as string → string).
"""

from __future__ import annotations

import json
import statistics
import struct
from array import array
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ['CUSTOM_DATA_KEY', 'LossTracker', 'count_gaps', 'format_loss', 'parse_loss']

#: Key of the loss counters in ``custom_data``.
CUSTOM_DATA_KEY = 'inertia_lab.loss'
_STAMP = struct.Struct('<iI')
#: An interval longer than this many median intervals is a gap.
GAP_FACTOR = 1.5


def count_gaps(stamps_ns: Any) -> tuple[int, int, int]:
    """``(gaps, likely missing messages, median interval ns)`` of a stamp sequence."""
    diffs = [b - a for a, b in zip(stamps_ns, stamps_ns[1:]) if b > a]
    if len(diffs) < 2:
        return 0, 0, 0
    median = statistics.median(diffs)
    if median <= 0:
        return 0, 0, 0
    gaps = missing = 0
    for d in diffs:
        if d > GAP_FACTOR * median:
            gaps += 1
            missing += max(1, round(d / median) - 1)
    return gaps, missing, int(median)


class LossTracker:
    """Per-topic received/written counts and header stamps of one recording."""

    def __init__(self, has_header: Callable[[str], bool]) -> None:
        """``has_header(msgtype)`` tells whether a type starts with a std_msgs/Header."""
        self._has_header = has_header
        self._header: dict[str, bool] = {}
        self.stamps: dict[str, array[int]] = {}
        self.received: dict[str, int] = {}
        self.written: dict[str, int] = {}

    def on_message(self, topic: str, msgtype: str, data: bytes, written: bool) -> None:
        """Count one received message (and whether it was written)."""
        self.received[topic] = self.received.get(topic, 0) + 1
        self.written[topic] = self.written.get(topic, 0) + (1 if written else 0)
        sink = self.stamp_sink(topic, msgtype)
        if sink is not None:
            sink(data)

    def stamp_sink(self, topic: str, msgtype: str) -> Callable[[bytes], None] | None:
        """A function keeping the header stamp of one raw message of ``topic``, or None if
        ``msgtype`` has no header (for a per-message hot path: look it up once per topic;
        the counts are then set with :meth:`set_counts`)."""
        header = self._header.get(msgtype)
        if header is None:
            header = self._header[msgtype] = bool(self._has_header(msgtype))
        if not header:
            return None
        append = self.stamps.setdefault(topic, array('q')).append
        unpack = _STAMP.unpack_from

        def keep(data: bytes) -> None:
            if len(data) >= 12:
                sec, nsec = unpack(data, 4)
                append(sec * 1_000_000_000 + nsec)
        return keep

    def set_counts(self, topic: str, received: int, written: int) -> None:
        """Set the received / written counts of ``topic`` (instead of :meth:`on_message`)."""
        self.received[topic] = int(received)
        self.written[topic] = int(written)

    def summary(self) -> dict[str, dict[str, int]]:
        """Topic → ``received``, ``written`` and (with header stamps) ``gaps``, ``missing``,
        ``median_interval_ns``."""
        out: dict[str, dict[str, int]] = {}
        for topic in sorted(self.received):
            item = {'received': self.received[topic], 'written': self.written[topic]}
            stamps = self.stamps.get(topic)
            if stamps is not None and len(stamps) >= 3:
                gaps, missing, median = count_gaps(stamps)
                item.update(gaps=gaps, missing=missing, median_interval_ns=median)
            out[topic] = item
        return out


def header_checker(typestore: Any) -> Callable[[str], bool]:
    """A ``has_header`` for :class:`LossTracker` from a rosbags typestore."""
    def has_header(msgtype: str) -> bool:
        fields = typestore.fielddefs.get(msgtype)
        if not fields or not fields[1]:
            return False
        first = fields[1][0][1]
        return bool(first[1] == 'std_msgs/msg/Header')
    return has_header


def parse_loss(custom_data: Mapping[str, Any] | None) -> dict[str, dict[str, int]] | None:
    """The loss counters stored in ``custom_data``, or None (absent or unreadable)."""
    if not custom_data or CUSTOM_DATA_KEY not in custom_data:
        return None
    try:
        value = json.loads(str(custom_data[CUSTOM_DATA_KEY]))
    except ValueError:
        return None
    return value if isinstance(value, dict) else None


def format_loss(loss: Mapping[str, Mapping[str, int]]) -> list[str]:
    """Lines of a loss table, one per topic."""
    width = max((len(t) for t in loss), default=5)
    lines = []
    for topic, item in loss.items():
        line = (f'{topic:<{width}}  received {item.get("received", 0):>8}  '
                f'written {item.get("written", 0):>8}')
        if 'gaps' in item:
            line += (f'  stamp gaps {item["gaps"]:>4} (~{item.get("missing", 0)} missing, '
                     f'median interval {item.get("median_interval_ns", 0) / 1e6:.3f} ms)')
        lines.append(line)
    return lines
