"""Chunks closed by time as well as by size (``max_chunk_interval_ns``), and ``bag recover``
keeping what a killed writer left: every complete chunk and the complete messages of an
incomplete last one."""

from __future__ import annotations

from pathlib import Path

import pytest

from inertia_lab.bag.mcap_file import McapFile
from inertia_lab.bag.reader import read_messages
from inertia_lab.bag.recover import recover_bag, salvage_file
from inertia_lab.bag.writer import BagWriter
from inertia_lab.errors import BagError

S = 1_000_000_000


class _Sink:
    def __init__(self) -> None:
        self.data = bytearray()

    def write(self, data: bytes | bytearray) -> int:
        self.data += data
        return len(data)

    def tell(self) -> int:
        return len(self.data)


class _Clock:
    def __init__(self) -> None:
        self.ns = 0

    def __call__(self) -> int:
        return self.ns


def _mcap(interval_ns: int) -> tuple[McapFile, _Sink, _Clock, int]:
    sink, clock = _Sink(), _Clock()
    mcap = McapFile(sink, chunk_size=1 << 20, chunk_interval_ns=interval_ns, clock=clock)
    schema = mcap.add_schema('std_msgs/msg/String', 'ros2msg', b'string data')
    return mcap, sink, clock, mcap.add_channel('/t', 'cdr', schema, {})


def test_a_chunk_goes_out_once_its_first_message_is_an_interval_old() -> None:
    mcap, sink, clock, channel = _mcap(S)
    header = len(sink.data)
    mcap.add_message(channel, 1, b'a')
    clock.ns = S - 1
    mcap.add_message(channel, 2, b'b')
    assert len(sink.data) == header and mcap.pending_bytes > 0       # still open
    clock.ns = S
    mcap.add_message(channel, 3, b'c')                               # due at a message
    assert len(sink.data) > header and mcap.pending_bytes == 0
    written = len(sink.data)
    mcap.add_message(channel, 4, b'd')
    clock.ns = 2 * S - 1
    assert not mcap.flush_due()
    clock.ns = 2 * S
    assert mcap.flush_due() and len(sink.data) > written             # due with nothing coming
    assert not mcap.flush_due()                                      # nothing open any more


def test_size_only_chunks_stay_open_however_old() -> None:
    mcap, sink, clock, channel = _mcap(0)
    header = len(sink.data)
    mcap.add_message(channel, 1, b'a')
    clock.ns = 3600 * S
    mcap.add_message(channel, 2, b'b')
    assert not mcap.flush_due()
    assert len(sink.data) == header


def test_a_negative_interval_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match='chunk_interval_ns must be >= 0'):
        McapFile(_Sink(), chunk_size=1024, chunk_interval_ns=-1)
    with pytest.raises(BagError, match='max_chunk_interval must be >= 0'):
        BagWriter(tmp_path / 'b', max_chunk_interval_ns=-1)


def _string(text: str) -> bytes:
    raw = text.encode() + b'\0'
    return b'\0\1\0\0' + len(raw).to_bytes(4, 'little') + raw


def _killed_bag(tmp_path: Path, compression: str) -> tuple[Path, int, int]:
    """A bag of two full chunks (by size) and a last one, 'killed' (never closed); the offset
    of the last chunk record and its length."""
    bag = BagWriter(tmp_path / 'k', compression=compression).open()
    for i in range(2500):
        bag.write('/t', 'std_msgs/msg/String', 10 * S + i, _string(f'{i:05d}' + 'y' * 1000))
    file = bag.files[-1]
    start = file.stat().st_size
    bag._file.mcap.flush_chunk()                 # noqa: SLF001 - the last chunk reached the OS
    head = file.read_bytes()[start:start + 9]
    assert head[0] == 0x06                       # a Chunk record
    return file, start, 9 + int.from_bytes(head[1:], 'little')


@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_recover_keeps_the_complete_messages_of_a_cut_last_chunk(tmp_path: Path,
                                                                 compression: str) -> None:
    file, start, length = _killed_bag(tmp_path, compression)
    whole = salvage_file(file)
    assert len(whole.messages) == 2500 and whole.unread_bytes == 0
    data = file.read_bytes()
    file.write_bytes(data[:start + length // 2])  # a write cut short inside the last chunk
    got = salvage_file(file)
    assert got.end.startswith('stopped at an incomplete record')
    assert got.unread_bytes > 0
    kept = [int(m[4][8:13]) for m in got.messages]
    assert kept == list(range(len(kept)))        # a prefix, in order, none corrupt
    assert got.from_partial_chunk > 0            # messages of the cut chunk were kept
    assert len(kept) - got.from_partial_chunk >= 2000   # the two complete chunks
    line = recover_bag(file.parent)
    assert f'recovered {len(kept)} messages' in line and 'could not be read' in line
    assert 'log time 10.000000000 to' in line
    assert [int(bytes(m.data)[8:13]) for m in read_messages(file.parent)] == kept
