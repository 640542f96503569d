"""Write rosbag2 bags (metadata.yaml + one MCAP file) from serialized CDR messages.

The core is free of rclpy: bytes in, bytes out. It writes through ``rosbags`` a rosbag2 v9 bag
directory with MCAP storage (profile ``ros2``, ``ros2msg`` schemas, ``cdr`` encoding), so that
``ros2 bag``, rosbags, the ``mcap`` library and Foxglove can all read it.

Times are integers in nanoseconds (log time = receive time on the recording node's clock).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_typestore

from inertia_lab.errors import BagError

if TYPE_CHECKING:
    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

__all__ = ['BagWriter', 'default_typestore', 'make_qos']

_TYPESTORE: Typestore | None = None


def default_typestore() -> Typestore:
    """Return the shared rosbags typestore of ROS 2 Jazzy (created once)."""
    global _TYPESTORE  # noqa: PLW0603 - a process-wide cache
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def make_qos(*, reliable: bool = True, transient_local: bool = False, depth: int = 0,
             keep_all: bool = False) -> Qos:
    """Build a rosbags :class:`Qos` record (the form stored in ``offered_qos_profiles``).

    ``depth`` is the history depth in messages; deadline, lifespan and lease are 'infinite'
    (0 s, 0 ns, as rosbag2 stores them), liveliness automatic.
    """
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_ALL if keep_all else QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """A rosbag2 v9 bag being written: one directory, ``metadata.yaml`` and one ``.mcap``.

    Use as a context manager (or call :meth:`open` / :meth:`close`). Topics are added lazily:
    the first :meth:`write` of a topic adds its connection (with the offered QoS given then or
    registered before with :meth:`add_topic`). One message type per topic.

    ``counts`` holds the messages written per topic. An existing ``path`` is a
    :class:`~inertia_lab.errors.BagError` (a bag is never overwritten); missing parent
    directories are created.
    """

    def __init__(self, path: str | Path, *, typestore: Typestore | None = None) -> None:
        """Prepare a bag at ``path`` (a directory that must not exist yet)."""
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'bag output {self.path} exists already; not overwriting it')
        self._typestore = typestore if typestore is not None else default_typestore()
        self._writer: Writer | None = None
        self._closed = False
        self._connections: dict[str, Connection] = {}
        self._types: dict[str, str] = {}
        self.counts: dict[str, int] = {}

    # -- life cycle -------------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the bag directory and its MCAP file; return self."""
        if self._writer is not None or self._closed:
            raise BagError(f'bag {self.path} was opened already')
        if self.path.exists():
            raise BagError(f'bag output {self.path} exists already; not overwriting it')
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot create bag {self.path}: {exc}') from None
        self._writer = writer
        return self

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._writer is not None

    def close(self) -> None:
        """Finish the MCAP file (summary, index) and write ``metadata.yaml``. Idempotent."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        self._closed = True
        try:
            writer.close()
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot close bag {self.path}: {exc}') from None

    def __enter__(self) -> BagWriter:
        """Open the bag."""
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        """Close the bag, also after an exception (what was written is kept)."""
        self.close()

    # -- topics and messages ----------------------------------------------------------------
    @property
    def topics(self) -> dict[str, str]:
        """Topic name → message type (``pkg/msg/Type``) of every topic added so far."""
        return dict(self._types)

    def has_topic(self, topic: str) -> bool:
        """True if ``topic`` has a connection in the bag (it was written or added)."""
        return topic in self._connections

    def knows_type(self, msgtype: str) -> bool:
        """True if the typestore has ``msgtype`` (its definition can be stored in the bag)."""
        return msgtype in self._typestore.fielddefs

    def add_topic(self, topic: str, msgtype: str,
                  offered_qos: Iterable[Qos] = ()) -> None:
        """Add the connection of ``topic`` now (also without messages: count 0).

        ``offered_qos`` are the publishers' offered QoS profiles, stored in the bag for replay.
        Adding a topic a second time with the same type is a no-op; another type is an error.
        """
        self._connection(topic, msgtype, list(offered_qos))

    def write(self, topic: str, msgtype: str, log_time_ns: int, data: bytes | memoryview,
              offered_qos: Sequence[Qos] = ()) -> None:
        """Write one serialized (CDR) message logged at ``log_time_ns`` (int ns).

        The first message of a topic adds its connection, with ``offered_qos``.
        """
        conn = self._connections.get(topic)
        if conn is None or self._types[topic] != msgtype:
            conn = self._connection(topic, msgtype, list(offered_qos))
        writer = self._writer
        if writer is None:
            raise BagError(f'bag {self.path} is not open')
        try:
            writer.write(conn, int(log_time_ns), data)
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot write {topic} to bag {self.path}: {exc}') from None
        self.counts[topic] += 1

    def set_custom_data(self, key: str, value: str) -> None:
        """Store ``key: value`` (strings) in ``metadata.yaml`` ``custom_data`` at close."""
        writer = self._writer
        if writer is None:
            raise BagError(f'bag {self.path} is not open')
        writer.set_custom_data(str(key), str(value))

    @property
    def message_count(self) -> int:
        """Messages written in total."""
        return sum(self.counts.values())

    def _connection(self, topic: str, msgtype: str, offered_qos: list[Qos]) -> Connection:
        known = self._types.get(topic)
        if known is not None:
            if known != msgtype:
                raise BagError(f'topic {topic} is {known} in bag {self.path}, not {msgtype}')
            return self._connections[topic]
        writer = self._writer
        if writer is None:
            raise BagError(f'bag {self.path} is not open')
        if not self.knows_type(msgtype):
            raise BagError(f'message type {msgtype} of {topic} is unknown to the typestore')
        try:
            conn = writer.add_connection(topic, msgtype, typestore=self._typestore,
                                         offered_qos_profiles=offered_qos)
        except (WriterError, OSError, KeyError) as exc:
            raise BagError(f'cannot add {topic} ({msgtype}) to bag {self.path}: {exc}') \
                from None
        self._connections[topic] = conn
        self._types[topic] = msgtype
        self.counts[topic] = 0
        return conn
