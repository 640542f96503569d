"""A lean MCAP file writer: chunks of schema, channel and message records, indexed.

What :class:`~inertia_lab.bag.writer.BagWriter` needs and no more, written for the recorder's
hot path (one message costs two ``bytearray`` appends and an index entry, about a quarter of
the ``mcap`` library's :meth:`mcap.writer.Writer.add_message`). The layout follows the MCAP
specification (https://mcap.dev/spec): magic, Header, then per chunk a Chunk record (optionally
zstd-compressed) followed by its Message Index records, Metadata records, Data End, and a
summary section with the Schema, Channel, Statistics, Chunk Index and Metadata Index groups and
their Summary Offset records, the Footer and the closing magic. CRCs: each chunk's
uncompressed CRC is written; the data-section and summary CRCs are 0 ("not computed", as the
specification allows). A file that is never finished (a SIGKILL) holds every complete chunk
written before, readable in streaming mode (``bag recover``).
"""

from __future__ import annotations

import struct
import time
import zlib
from collections.abc import Callable
from typing import Protocol

import zstandard

__all__ = ['MAGIC', 'OP_CHANNEL', 'OP_CHUNK', 'OP_DATA_END', 'OP_MESSAGE', 'OP_SCHEMA',
           'RECORD_HEADER', 'McapFile']

MAGIC = b'\x89MCAP0\r\n'
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _MESSAGE_INDEX, _CHUNK_INDEX = range(1, 9)
_STATISTICS, _METADATA, _METADATA_INDEX, _SUMMARY_OFFSET, _DATA_END = range(0x0B, 0x10)
#: Record header of a Message: opcode, length, channel id, sequence, log time, publish time.
#: The opcodes a reader of this writer's records needs (``bag recover``).
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END = (_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK,
                                                            _DATA_END)
#: Every record's header: opcode (u8), body length (u64).
RECORD_HEADER = struct.Struct('<BQ')
_MESSAGE_HEAD = struct.Struct('<BQHIQQ')
_MESSAGE_FIXED = 2 + 4 + 8 + 8
_U32 = struct.Struct('<I')
_NO_TIME = (1 << 64) - 1


class _Sink(Protocol):
    def write(self, data: bytes | bytearray) -> int: ...

    def tell(self) -> int: ...


def _text(value: str) -> bytes:
    raw = value.encode()
    return _U32.pack(len(raw)) + raw


def _string_map(values: dict[str, str]) -> bytes:
    body = b''.join(_text(k) + _text(v) for k, v in values.items())
    return _U32.pack(len(body)) + body


def _record(opcode: int, body: bytes | bytearray) -> bytes:
    return struct.pack('<BQ', opcode, len(body)) + bytes(body)


class McapFile:
    """One MCAP file being written to ``sink`` (``write`` + ``tell``; not closed here).

    ``chunk_size``: a chunk is written once its uncompressed records reach this many bytes.
    ``chunk_interval_ns``: and at the latest once its first message has waited this long on
    ``clock`` (int ns, wall time by default; 0 = by size only): at a message, or at
    :meth:`flush_due`, which a writer calls when nothing comes. ``compression``: ``''`` or
    ``'zstd'``. Times are int nanoseconds.
    """

    def __init__(self, sink: _Sink, *, chunk_size: int, compression: str = '',
                 profile: str = 'ros2', library: str = 'inertia_lab',
                 chunk_interval_ns: int = 0,
                 clock: Callable[[], int] = time.monotonic_ns) -> None:
        """Write the magic and the Header record."""
        if compression not in ('', 'zstd'):
            raise ValueError(f"compression must be '' or 'zstd', not {compression!r}")
        if chunk_interval_ns < 0:
            raise ValueError(f'chunk_interval_ns must be >= 0, not {chunk_interval_ns}')
        self._sink = sink
        self._chunk_size = int(chunk_size)
        self._interval = int(chunk_interval_ns)
        self._clock = clock
        self._chunk_opened = 0
        self._compression = compression
        self._compress = zstandard.ZstdCompressor().compress if compression else None
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._channel_counts: dict[int, int] = {}
        self._message_count = 0
        self._start = _NO_TIME
        self._end = 0
        self._new_chunk()
        self._finished = False
        sink.write(MAGIC + _record(_HEADER, _text(profile) + _text(library)))

    def _new_chunk(self) -> None:
        self._chunk = bytearray()
        self._index: dict[int, list[int]] = {}
        self._chunk_start = _NO_TIME
        self._chunk_end = 0
        self._chunk_messages = 0

    # -- records ----------------------------------------------------------------------------
    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a Schema record (to the open chunk and the summary); return its id (1, 2, …)."""
        schema_id = len(self._schemas) + 1
        record = _record(_SCHEMA, struct.pack('<H', schema_id) + _text(name) + _text(encoding)
                         + _U32.pack(len(data)) + data)
        self._schemas.append(record)
        self._chunk += record
        return schema_id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict[str, str]) -> int:
        """Add a Channel record (to the open chunk and the summary); return its id."""
        channel_id = len(self._channels) + 1
        record = _record(_CHANNEL, struct.pack('<HH', channel_id, schema_id) + _text(topic)
                         + _text(message_encoding) + _string_map(metadata))
        self._channels.append(record)
        self._channel_counts[channel_id] = 0
        self._chunk += record
        return channel_id

    def add_message(self, channel_id: int, log_time_ns: int, data: bytes | memoryview) -> None:
        """Add a Message (publish time = log time, sequence 0) to the open chunk."""
        chunk = self._chunk
        offset = len(chunk)
        chunk += _MESSAGE_HEAD.pack(_MESSAGE, _MESSAGE_FIXED + len(data), channel_id, 0,
                                    log_time_ns, log_time_ns)
        chunk += data
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = []
        index.append(log_time_ns)
        index.append(offset)
        if log_time_ns < self._chunk_start:
            self._chunk_start = log_time_ns
        if log_time_ns > self._chunk_end:
            self._chunk_end = log_time_ns
        if not self._chunk_messages and self._interval:
            self._chunk_opened = self._clock()
        self._chunk_messages += 1
        if len(chunk) >= self._chunk_size or (
                self._interval and self._clock() - self._chunk_opened >= self._interval):
            self.flush_chunk()

    def flush_due(self) -> bool:
        """Write the open chunk if its first message has waited ``chunk_interval_ns``;
        True if it did."""
        if self._chunk_messages and self._interval and \
                self._clock() - self._chunk_opened >= self._interval:
            self.flush_chunk()
            return True
        return False

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        """Write a Metadata record into the data section (after the open chunk)."""
        self.flush_chunk()
        offset = self._sink.tell()
        record = _record(_METADATA, _text(name) + _string_map(values))
        self._sink.write(record)
        self._metadata_indexes.append(_record(
            _METADATA_INDEX, struct.pack('<QQ', offset, len(record)) + _text(name)))

    @property
    def pending_bytes(self) -> int:
        """Uncompressed bytes of the open chunk (not yet in the file)."""
        return len(self._chunk)

    def flush_chunk(self) -> None:
        """Write the open chunk (if it holds a message) and its message indexes."""
        if not self._chunk_messages:
            return
        raw = bytes(self._chunk)
        packed = self._compress(raw) if self._compress is not None else raw
        start, end = self._chunk_start, self._chunk_end
        sink = self._sink
        chunk_offset = sink.tell()
        chunk = _record(_CHUNK, struct.pack('<QQQI', start, end, len(raw), zlib.crc32(raw))
                        + _text(self._compression) + struct.pack('<Q', len(packed)) + packed)
        indexes = bytearray()
        offsets = bytearray()
        for channel_id, pairs in self._index.items():
            offsets += struct.pack('<HQ', channel_id, chunk_offset + len(chunk) + len(indexes))
            entries = struct.pack(f'<{len(pairs)}Q', *pairs)
            indexes += _record(_MESSAGE_INDEX, struct.pack('<HI', channel_id, len(entries))
                               + entries)
            self._channel_counts[channel_id] += len(pairs) // 2
        sink.write(chunk)
        sink.write(indexes)
        self._chunk_indexes.append(_record(
            _CHUNK_INDEX, struct.pack('<QQQQ', start, end, chunk_offset, len(chunk))
            + _U32.pack(len(offsets)) + offsets + struct.pack('<Q', len(indexes))
            + _text(self._compression) + struct.pack('<QQ', len(packed), len(raw))))
        self._message_count += self._chunk_messages
        self._start = min(self._start, start)
        self._end = max(self._end, end)
        self._new_chunk()

    def finish(self) -> None:
        """Write the last chunk, Data End, the summary, the Footer and the magic."""
        if self._finished:
            return
        self._finished = True
        self.flush_chunk()
        sink = self._sink
        sink.write(_record(_DATA_END, _U32.pack(0)))
        summary_start = sink.tell()
        counts = b''.join(struct.pack('<HQ', cid, n) for cid, n in self._channel_counts.items())
        statistics = _record(_STATISTICS, struct.pack(
            '<QHIIIIQQ', self._message_count, len(self._schemas), len(self._channels), 0,
            len(self._metadata_indexes), len(self._chunk_indexes),
            self._start if self._message_count else 0, self._end)
            + _U32.pack(len(counts)) + counts)
        offsets = []
        position = summary_start
        for opcode, records in ((_SCHEMA, self._schemas), (_CHANNEL, self._channels),
                                (_STATISTICS, [statistics]), (_CHUNK_INDEX, self._chunk_indexes),
                                (_METADATA_INDEX, self._metadata_indexes)):
            if not records:
                continue
            group = b''.join(records)
            sink.write(group)
            offsets.append(_record(_SUMMARY_OFFSET,
                                   struct.pack('<BQQ', opcode, position, len(group))))
            position += len(group)
        summary_offset_start = position
        sink.write(b''.join(offsets))
        sink.write(_record(_FOOTER, struct.pack('<QQI', summary_start, summary_offset_start, 0)))
        sink.write(MAGIC)
