"""``inertia-lab bag recover BAG``: make a bag whose recorder was killed readable again.

A recorder killed with SIGKILL leaves an MCAP file without summary, footer and closing magic,
and no ``metadata.yaml``. The file is read here in streaming mode (record after record, the
schema and channel records included, as they sit in the chunks) up to the first incomplete
record; every message of every complete chunk is written, with its log time and the offered
QoS of its channel, into a fresh bag (one ``.mcap`` + ``metadata.yaml``; the files of a split
bag are merged into one, written by
:class:`~inertia_lab.bag.writer.BagWriter`). The original files are kept, renamed to
``<name>.orig``; an existing ``metadata.yaml`` to ``metadata.yaml.orig``.
"""

from __future__ import annotations

import json
import shutil
import struct
import tempfile
from pathlib import Path
from typing import Any

from inertia_lab.errors import BagError

__all__ = ['recover_bag', 'salvage']


def salvage(file: Path) -> tuple[list[tuple[str, str, str, int, bytes, Any]], str]:
    """The messages of the complete records of ``file``:
    ``[(topic, msgtype, schema text, log time, data, offered QoS), ...]`` and how the read
    ended ('complete' or the reason it stopped)."""
    import zstandard
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    from inertia_lab.bag.reader import offered_qos
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    out: list[tuple[str, str, str, int, bytes, Any]] = []
    pending: list[tuple[str, str, str, int, bytes, Any]] = []
    end = 'complete'
    qos_of: dict[int, Any] = {}
    with file.open('rb') as stream:
        try:
            for record in StreamReader(stream, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    qos_of[record.id] = offered_qos(
                        record.metadata.get('offered_qos_profiles', ''))
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        continue
                    schema = schemas.get(channel.schema_id)
                    name = schema.name if schema is not None else ''
                    text = schema.data.decode('utf8', 'replace') if schema is not None else ''
                    pending.append((channel.topic, name, text, record.log_time,
                                    bytes(record.data), qos_of.get(channel.id, ())))
                # a chunk's messages come out only once the chunk record was read whole
                out.extend(pending)
                pending.clear()
        # OverflowError, MemoryError: a record length far beyond the file
        except (McapError, EOFError, struct.error, ValueError, KeyError, OSError,
                zstandard.ZstdError, OverflowError, MemoryError) as exc:
            end = f'stopped at an incomplete record ({type(exc).__name__})'
    return out, end


def _known_type(writer: Any, msgtype: str, text: str) -> bool:
    if writer.knows_type(msgtype):
        return True
    from rosbags.typesys import get_types_from_msg
    try:
        writer._typestore.register(get_types_from_msg(text, msgtype))  # noqa: SLF001
    except Exception:  # noqa: BLE001 - an unparsable schema: the topic cannot be kept
        return False
    return writer.knows_type(msgtype)


def recover_bag(path: str | Path) -> str:
    """Recover the bag at ``path`` (directory or one ``.mcap``); return a report line."""
    from inertia_lab.bag.writer import BagWriter
    path = Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    if path.is_file():
        bag_dir, files = path.parent, [path]
    else:
        bag_dir = path
        from inertia_lab.bag.reader import natural_key
        files = sorted(path.glob('*.mcap'), key=natural_key)
        if not files:
            raise BagError(f'{path} is not a bag (no .mcap file to recover)')
    messages: list[tuple[str, str, str, int, bytes, Any]] = []
    ends = []
    for file in files:
        with file.open('rb') as stream:
            if stream.read(8) != b'\x89MCAP0\r\n':
                raise BagError(f'{file}: not an MCAP file')
        got, end = salvage(file)
        messages.extend(got)
        ends.append(end)
    is_bag = path.is_file() or (path / 'metadata.yaml').is_file()
    if all(e == 'complete' for e in ends) and is_bag:
        return f'{path}: complete, nothing to recover'
    messages.sort(key=lambda m: m[3])      # stable: ties keep file order
    tmp_root = Path(tempfile.mkdtemp(prefix='.recover_', dir=bag_dir))
    name = path.stem if path.is_file() else path.name
    skipped: set[str] = set()
    try:
        writer = BagWriter(tmp_root / name)
        with writer:
            for topic, msgtype, text, log_time, data, qos in messages:
                if topic in skipped:
                    continue
                if not writer.has_topic(topic) and not _known_type(writer, msgtype, text):
                    skipped.add(topic)
                    continue
                writer.write(topic, msgtype, log_time, data, qos)
            writer.set_custom_data('inertia_lab.recovered_from', json.dumps(
                {f.name: e for f, e in zip(files, ends)}))
        for file in files:
            file.rename(file.with_name(file.name + '.orig'))
        new_file, = writer.files
        target = path if path.is_file() else bag_dir / new_file.name
        shutil.move(str(new_file), str(target))
        if path.is_dir():
            meta = path / 'metadata.yaml'
            if meta.exists():
                meta.rename(path / 'metadata.yaml.orig')
            shutil.move(str(tmp_root / name / 'metadata.yaml'), str(meta))
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    line = (f'recovered {writer.message_count} messages on {len(writer.counts)} topic(s) '
            f'into {path} (originals kept as .orig)')
    if skipped:
        line += '; topics of unknown type dropped: ' + ', '.join(sorted(skipped))
    return line
