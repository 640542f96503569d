"""Read rosbag2 MCAP bags (a bag directory, split into several files or not, or one ``.mcap``).

Messages are read through the ``mcap`` library's reader, not rosbags' ``AnyReader``: the latter
yields none of the messages of MCAP files that repeat their schema and channel records (as the
MCAP Go library writes them, e.g. the real rosbag2's ``talker`` test bag). Every read checks
the number of messages per topic against ``metadata.yaml`` (or, without it, the MCAP summary
statistics) and raises :class:`~inertia_lab.errors.BagError` on a mismatch: a reader that
quietly returns fewer messages than the bag holds would bias every estimate computed from it,
and a warning in a log is easy to miss. ``check_counts=False`` reads what is there.

Times are integers in nanoseconds since the epoch of the recording clock (lab time when the
recorder ran with ``use_sim_time``). Decoding uses the rosbags typestore of ROS 2 Jazzy.
"""

from __future__ import annotations

import heapq
import operator
import re
import struct
from collections import Counter
from collections.abc import Iterable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, NamedTuple

import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Schema
from rosbags.interfaces import Qos
from rosbags.rosbag2 import ReaderError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.serde import SerdeError
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError
import yaml as pyyaml

from inertia_lab.bag.mcap_file import MAGIC
from inertia_lab.bag.writer import default_typestore
from inertia_lab.errors import BagError

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ['BagInfo', 'BagMessage', 'LogTimeSpan', 'TopicInfo', 'bag_files',
           'check_files_complete', 'decode',
           'log_time_span', 'natural_key', 'offered_qos', 'read_info', 'read_messages']

#: What reading a corrupt MCAP file raises (OverflowError, MemoryError: a length field far
#: beyond the file, which a read then tries to allocate).
_CORRUPT = (McapError, struct.error, EOFError, OSError, ValueError, KeyError, IndexError,
            zstandard.ZstdError, OverflowError, MemoryError)


class BagMessage(NamedTuple):
    """One message: topic, type ``pkg/msg/Type``, log time (int ns) and serialized CDR."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: name, type, message count, the publishers' offered QoS profiles."""

    name: str
    type: str
    count: int
    offered_qos: tuple[Qos, ...] = ()
    serialization_format: str = 'cdr'


@dataclass(frozen=True)
class BagInfo:
    """What a bag holds: files, topics, counts, start time and duration (int ns)."""

    path: Path
    files: tuple[Path, ...]
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    message_count: int = 0
    start_ns: int = 0
    duration_ns: int = 0
    from_metadata: bool = False
    compression_mode: str = ''

    @property
    def end_ns(self) -> int:
        """Log time of the last message (int ns)."""
        return self.start_ns + self.duration_ns

    @property
    def counts(self) -> dict[str, int]:
        """Topic → message count."""
        return {name: t.count for name, t in self.topics.items()}


# -- locating and describing ----------------------------------------------------------------
#: Parsed ``metadata.yaml`` files by (path, mtime, size): the summary and the report of one
#: campaign describe its bag several times (ruamel takes about 0.8 s for a campaign's file).
_METADATA_CACHE: dict[tuple[str, int, int], dict[str, Any]] = {}


def _parse_metadata(text: str) -> Any:
    """The YAML document of a metadata file: libyaml's safe loader when it is there and
    reads it (about 20x faster), else ruamel's (which also gives the error)."""
    loader = getattr(pyyaml, 'CSafeLoader', None)
    if loader is not None:
        try:
            return pyyaml.load(text, Loader=loader)  # noqa: S506 - a safe loader
        except (pyyaml.YAMLError, ValueError, RecursionError):
            pass
    return YAML(typ='safe').load(text)


def _load_metadata(path: Path) -> dict[str, Any] | None:
    meta = path / 'metadata.yaml'
    if not meta.is_file():
        return None
    try:
        stat = meta.stat()
        key = (str(meta.resolve()), stat.st_mtime_ns, stat.st_size)
        if key in _METADATA_CACHE:
            return _METADATA_CACHE[key]
        doc = _parse_metadata(meta.read_text('utf8'))
        info = doc['rosbag2_bagfile_information']
        if not isinstance(info, dict):
            raise TypeError('not a mapping')
    # ValueError: not UTF-8, or a scalar the YAML constructor cannot convert
    except (YAMLError, OSError, KeyError, TypeError, ValueError, RecursionError) as exc:
        raise BagError(f'{meta}: not a rosbag2 metadata file ({_reason(exc)})') from None
    _METADATA_CACHE[key] = info
    return info


def bag_files(path: str | Path) -> list[Path]:
    """The storage files of a bag, in recording order.

    ``path`` is a bag directory (its ``metadata.yaml`` lists the files; without it, every
    ``.mcap`` in the directory, in natural order) or a single ``.mcap`` file.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    if path.is_file():
        return [path]
    info = _load_metadata(path)
    if info is not None:
        if str(info.get('storage_identifier', 'mcap')) != 'mcap':
            raise BagError(f'bag {path}: storage {info.get("storage_identifier")!r} is not '
                           'supported (only mcap)')
        files = [path / str(name) for name in info.get('relative_file_paths') or []]
        missing = [f.name for f in files if not f.is_file()]
        if missing:
            raise BagError(f'bag {path}: file(s) listed in metadata.yaml missing: '
                           + ', '.join(missing))
        if not files:
            raise BagError(f'bag {path}: metadata.yaml lists no storage file')
        return files
    files = sorted((*path.glob('*.mcap'), *path.glob('*.mcap.zstd')), key=natural_key)
    if not files:
        raise BagError(f'{path} is not a bag (no metadata.yaml, no .mcap file)')
    return files


def natural_key(path: Path) -> tuple[Any, ...]:
    """Sort key of file names with numbers in numeric order (``bag_2`` before ``bag_10``)."""
    return tuple(int(part) if part.isdigit() else part
                 for part in re.split(r'(\d+)', path.name))


def _open(stack: ExitStack, path: Path) -> IO[bytes]:
    stream: IO[bytes] = stack.enter_context(path.open('rb'))
    if path.suffix == '.zstd':
        stream = stack.enter_context(zstandard.ZstdDecompressor().stream_reader(stream))
    return stream


def _summary_info(path: Path, files: list[Path]) -> BagInfo:
    """Describe a bag without metadata.yaml from its MCAP summaries."""
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}
    qos: dict[str, tuple[Qos, ...]] = {}
    start, end = None, None
    for file in files:
        with ExitStack() as stack:
            try:
                reader = make_reader(_open(stack, file))
                summary = reader.get_summary()
            except _CORRUPT as exc:
                raise BagError(f'{file}: not a readable MCAP file ({_reason(exc)})') from None
            if summary is None or summary.statistics is None:
                raise BagError(f'{file}: MCAP file without summary (truncated: recording '
                               'not closed?)')
            stats = summary.statistics
            for cid, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                types.setdefault(channel.topic, schema.name if schema else '')
                counts[channel.topic] += stats.channel_message_counts.get(cid, 0)
                if channel.topic not in qos:
                    qos[channel.topic] = _channel_qos(channel)
            if stats.message_count:
                start = stats.message_start_time if start is None \
                    else min(start, stats.message_start_time)
                end = stats.message_end_time if end is None \
                    else max(end, stats.message_end_time)
    topics = {name: TopicInfo(name, types[name], counts[name], qos[name]) for name in types}
    start = start or 0
    return BagInfo(path, tuple(files), topics, sum(counts.values()), start,
                   (end or start) - start)


def _channel_qos(channel: Channel) -> tuple[Qos, ...]:
    return offered_qos(channel.metadata.get('offered_qos_profiles', ''))


def offered_qos(value: Any) -> tuple[Qos, ...]:
    """The offered QoS profiles of a topic, from the YAML text of a channel's
    ``offered_qos_profiles`` or the list of ``metadata.yaml``; ``()`` if they are
    unreadable or not well typed (numbers where numbers belong)."""
    try:
        profiles = tuple(parse_qos(value))
    except (ReaderError, KeyError, TypeError, AttributeError, ValueError, RecursionError):
        return ()
    for qos in profiles:
        times = (qos.deadline, qos.lifespan, qos.liveliness_lease_duration)
        if not (_is_int(qos.depth) and all(_is_int(t.sec) and _is_int(t.nsec) for t in times)
                and isinstance(qos.avoid_ros_namespace_conventions, bool)):
            return ()
    return profiles


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def read_info(path: str | Path) -> BagInfo:
    """Describe the bag at ``path``: topics, types, counts, offered QoS, start and duration.

    From ``metadata.yaml`` when the bag has one, else from the MCAP summary sections.
    """
    path = Path(path)
    files = bag_files(path)
    info = _load_metadata(path) if path.is_dir() else None
    if info is None:
        return _summary_info(path, files)
    try:
        topics: dict[str, TopicInfo] = {}
        for item in info.get('topics_with_message_count') or []:
            meta = item['topic_metadata']
            name, msgtype = meta['name'], meta['type']
            form = meta.get('serialization_format', 'cdr')
            if not all(isinstance(v, str) for v in (name, msgtype, form)):
                raise TypeError('topic name, type and serialization_format must be text')
            topics[name] = TopicInfo(name, msgtype, int(item['message_count']),
                                     offered_qos(meta.get('offered_qos_profiles') or []), form)
        return BagInfo(path, tuple(files), topics, int(info['message_count']),
                       int(info['starting_time']['nanoseconds_since_epoch']),
                       int(info['duration']['nanoseconds']), True,
                       str(info.get('compression_mode') or ''))
    except KeyError as exc:
        raise BagError(f'{path / "metadata.yaml"}: incomplete rosbag2 metadata '
                       f'(missing {exc})') from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise BagError(f'{path / "metadata.yaml"}: malformed rosbag2 metadata '
                       f'({_reason(exc)})') from None


# -- reading ----------------------------------------------------------------------------------
def _reason(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ''
    return f'{type(exc).__name__}: {text}' if text else type(exc).__name__


def _iter_file(file: Path, topics: set[str] | None, stack: ExitStack,
               types: dict[str, str], decompress: bool,
               seen: Counter[str]) -> Iterator[BagMessage]:
    """The messages of one file in log-time order; each is counted in ``seen`` (per topic)
    no later than it is yielded."""
    try:
        stream = _open(stack, file)
        reader = make_reader(stream)
        plan = _chunk_plan(reader, stream, topics, types)
    except _CORRUPT as exc:
        raise BagError(f'{file}: not a readable MCAP file ({_reason(exc)})') from None
    unzstd = zstandard.ZstdDecompressor() if decompress else None
    try:
        if plan is not None:
            yield from _iter_chunks(stream, *plan, unzstd, seen)
            return
        schema: Schema | None
        for schema, channel, message in reader.iter_messages(
                topics=sorted(topics) if topics is not None else None, log_time_order=True):
            msgtype = schema.name if schema is not None and schema.name \
                else types.get(channel.topic, '')
            data = message.data if unzstd is None else unzstd.decompress(message.data)
            seen[channel.topic] += 1
            yield BagMessage(channel.topic, msgtype, message.log_time, data)
    except _CORRUPT as exc:
        raise BagError(f'{file}: truncated or corrupt MCAP file ({_reason(exc)})') from None


# -- fast path: the chunks of an indexed MCAP file, parsed here ------------------------------
# The mcap library's log-time-ordered read pushes every message through a Python-level heap
# (≈140 k msg/s). Its order is that of a stable sort by (log time, chunk offset, position in
# the chunk). When the indexed chunks, in file order, have non-overlapping log-time ranges (as
# every recorder writing in receive order produces), that order is the file order with each
# chunk stably sorted by log time -- which is what :func:`_iter_chunks` yields, parsing the
# chunk records with :mod:`struct` (several times faster). Anything else (no summary or chunk
# index, overlapping chunks, a compression other than zstd, a non-seekable stream) goes
# through the library, unchanged.
_topic_of = operator.itemgetter(0)
_OP_MESSAGE = 0x05
_RECORD = struct.Struct('<BQ')                 # opcode, length
_MESSAGE = struct.Struct('<BQHIQ')             # + channel id, sequence, log time (publish time)
_MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8          # record header + fixed message fields
_CHUNK_HEAD = struct.Struct('<QQQIi')          # start, end, uncompressed size, crc, len(compr.)


def _chunk_plan(reader: Any, stream: IO[bytes], topics: set[str] | None,
                types: dict[str, str]
                ) -> tuple[list[Any], dict[int, tuple[str, str]], set[int]] | None:
    """``(chunk indexes in file order, {channel id: (topic, msgtype)} of wanted channels,
    every channel id)`` if this file can take the fast path, else ``None``."""
    if not stream.seekable() or not hasattr(reader, 'get_summary'):
        return None
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        return None
    channels: dict[int, tuple[str, str]] = {}
    for cid, channel in summary.channels.items():
        if topics is not None and channel.topic not in topics:
            continue
        schema = summary.schemas.get(channel.schema_id) if channel.schema_id else None
        msgtype = schema.name if schema is not None and schema.name \
            else types.get(channel.topic, '')
        channels[cid] = (channel.topic, msgtype)
    chunks = []
    for index in summary.chunk_indexes:
        if index.compression not in ('', 'zstd'):
            return None
        if topics is not None and index.message_index_offsets and not any(
                summary.channels[c].topic in topics for c in index.message_index_offsets):
            continue                          # as the library: no wanted channel indexed here
        chunks.append(index)
    chunks.sort(key=lambda c: c.chunk_start_offset)
    for a, b in zip(chunks, chunks[1:]):
        if a.message_end_time > b.message_start_time:
            return None                       # overlapping chunks: the library merges them
    return chunks, channels, set(summary.channels)


def _iter_chunks(stream: IO[bytes], chunks: list[Any], channels: dict[int, tuple[str, str]],
                 known: set[int], unzstd: zstandard.ZstdDecompressor | None,
                 seen: Counter[str]) -> Iterator[BagMessage]:
    record, message, head = _RECORD.unpack_from, _MESSAGE.unpack_from, _MESSAGE_HEAD
    new = tuple.__new__
    for index in chunks:
        stream.seek(index.chunk_start_offset + 1 + 8)
        start, end, size, _crc, n = _CHUNK_HEAD.unpack(_read_exact(stream, _CHUNK_HEAD.size))
        compression = _read_exact(stream, n).decode() if n else ''
        (length,) = struct.unpack('<Q', _read_exact(stream, 8))
        data = _read_exact(stream, length)
        if compression == 'zstd':
            data = zstandard.decompress(data, size)
        elif compression:
            raise McapError(f'unsupported chunk compression {compression!r}')
        out: list[BagMessage] = []
        ordered = True
        last = -1
        o, total = 0, len(data)
        while o < total:
            if o + head <= total:
                op, rlen, cid, _seq, log_time = message(data, o)
            else:
                op, rlen = record(data, o)
            stop = o + 9 + rlen
            if stop > total:
                raise McapError('chunk record extends past the end of its chunk')
            if op == _OP_MESSAGE:
                if rlen < head - 9:
                    raise McapError('message record too short')
                meta = channels.get(cid)
                if meta is not None:
                    if log_time < last:
                        ordered = False
                    last = log_time
                    raw = data[o + head:stop]
                    if unzstd is not None:
                        raw = unzstd.decompress(raw)
                    out.append(new(BagMessage, (*meta, log_time, raw)))
                elif cid not in known:
                    raise KeyError(f'message on channel {cid}, which the summary lacks')
            o = stop
        if not ordered:
            out.sort(key=lambda m: m.log_time_ns)   # stable: ties keep their chunk order
        seen.update(map(_topic_of, out))      # the chunk's messages, counted at once
        yield from out


def _read_exact(stream: IO[bytes], n: int) -> bytes:
    b = stream.read(n)
    if len(b) != n:
        raise EOFError('unexpected end of MCAP file')
    return b


def read_messages(path: str | Path, *, topics: Iterable[str] | None = None,
                  check_counts: bool = True) -> Iterator[BagMessage]:
    """Yield every message of the bag at ``path`` (all its files) in log-time order.

    ``topics`` restricts the read to those topics. With ``check_counts`` (default) the messages
    read per topic are compared with ``metadata.yaml`` (or the MCAP statistics) and a mismatch
    raises :class:`BagError` at the end of the iteration. The bag is located and described
    eagerly: a missing path or a non-bag raises at the call, not at the first ``next()``.
    """
    path = Path(path)
    info = read_info(path)
    wanted = set(topics) if topics is not None else None
    return _read(info, wanted, check_counts)


def _read(info: BagInfo, wanted: set[str] | None, check: bool) -> Iterator[BagMessage]:
    types = {name: t.type for name, t in info.topics.items()}
    seen: Counter[str] = Counter()
    with ExitStack() as stack:
        iters = [_iter_file(f, wanted, stack, types, info.compression_mode == 'message', seen)
                 for f in info.files]
        # counted by the file readers: the check below runs only after every message was
        # yielded (an abandoned iteration checks nothing)
        yield from iters[0] if len(iters) == 1 else heapq.merge(
            *iters, key=lambda m: m.log_time_ns)
    if not check:
        return
    expected = {name: t.count for name, t in info.topics.items()
                if wanted is None or name in wanted}
    bad = sorted(f'{name} {seen.get(name, 0)}/{count}' for name, count in expected.items()
                 if seen.get(name, 0) != count)
    bad += sorted(f'{name} {count}/0' for name, count in seen.items() if name not in expected)
    if bad:
        source = 'metadata.yaml' if info.from_metadata else 'MCAP statistics'
        raise BagError(f'bag {info.path}: messages read/expected by {source} differ: '
                       + ', '.join(bad))


def decode(msgtype: str, raw: bytes | memoryview, typestore: Typestore | None = None) -> Any:
    """Deserialize CDR bytes of ``msgtype`` (``pkg/msg/Type``) into a rosbags message object.

    Uses the ROS 2 Jazzy typestore unless ``typestore`` is given.
    """
    store = typestore if typestore is not None else default_typestore()
    try:
        return store.deserialize_cdr(raw, msgtype)
    except KeyError:
        raise BagError(f'message type {msgtype} is unknown to the typestore') from None
    except (AssertionError, ValueError, IndexError, struct.error, SerdeError) as exc:
        raise BagError(f'cannot decode a {msgtype} message ({_reason(exc)})') from None


# -- the span of log times ---------------------------------------------------------------------
@dataclass(frozen=True)
class LogTimeSpan:
    """The log times of a bag's messages: the first and last that are > 0 (ns; None if
    none), and how many are logged at 0 or before (recorded before lab time began)."""

    first_ns: int | None = None
    last_ns: int | None = None
    unstamped: int = 0

    def merged(self, log_times: Iterable[int]) -> LogTimeSpan:
        """This span extended by more log times (ns)."""
        first, last, unstamped = self.first_ns, self.last_ns, self.unstamped
        for t in log_times:
            if t <= 0:
                unstamped += 1
            else:
                first = t if first is None else min(first, t)
                last = t if last is None else max(last, t)
        return LogTimeSpan(first, last, unstamped)


def log_time_span(path: str | Path) -> LogTimeSpan:
    """The :class:`LogTimeSpan` of every message of the bag at ``path``. From the chunk
    indexes where they tell it (a chunk that starts after 0 holds no unstamped message);
    only the chunks that start at 0, or a file without chunk indexes, are read.

    Raises:
        BagError: the bag cannot be read.
    """
    info = read_info(path)
    span = LogTimeSpan()
    for file in info.files:
        with ExitStack() as stack:
            try:
                stream = _open(stack, file)
                reader = make_reader(stream)
                plan = _chunk_plan(reader, stream, None, {})
            except _CORRUPT as exc:
                raise BagError(f'{file}: not a readable MCAP file ({_reason(exc)})') from None
            if plan is None:
                span = span.merged(m.log_time_ns for m in read_messages(file))
                continue
            chunks, channels, known = plan
            starting_at_zero = []
            for index in chunks:
                if index.message_start_time > 0:
                    span = span.merged((index.message_start_time, index.message_end_time))
                else:
                    starting_at_zero.append(index)
            try:
                span = span.merged(m.log_time_ns for m in _iter_chunks(
                    stream, starting_at_zero, channels, known, None, Counter()))
            except _CORRUPT as exc:
                raise BagError(f'{file}: truncated or corrupt MCAP file ({_reason(exc)})'
                               ) from None
    return span


def check_files_complete(files: Any) -> None:
    """BagError if an (uncompressed) MCAP file does not end with the MCAP magic (truncated:
    its recorder was killed before closing it)."""
    for file in files:
        file = Path(file)
        if file.suffix != '.mcap':
            continue
        try:
            with file.open('rb') as stream:
                head = stream.read(8)
                size = file.stat().st_size
                stream.seek(max(0, size - 8))
                tail = stream.read(8)
        except OSError as exc:
            raise BagError(f'{file}: cannot read ({exc.strerror})') from None
        if head != MAGIC:
            raise BagError(f'{file}: not an MCAP file')
        if size < 16 or tail != MAGIC:
            raise BagError(f'{file}: truncated MCAP file (recording not closed?); try '
                           f'`inertia-lab bag recover`')
