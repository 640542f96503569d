"""The lean MCAP writer: what the ``mcap`` library's strict readers make of its files."""

from __future__ import annotations

import io

import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer, Header, MessageIndex, Metadata
from mcap.stream_reader import StreamReader

from inertia_lab.bag.mcap_file import MAGIC, McapFile


class _Sink(io.BytesIO):
    pass


def _file(compression: str, n: int = 500, chunk_size: int = 2000) -> bytes:
    sink = _Sink()
    f = McapFile(sink, chunk_size=chunk_size, compression=compression)
    s1 = f.add_schema('std_msgs/msg/String', 'ros2msg', b'string data')
    a = f.add_channel('/a', 'cdr', s1, {'offered_qos_profiles': '- depth: 1'})
    b = f.add_channel('/b', 'cdr', s1, {})
    for i in range(n):
        payload = b'\x00\x01\x00\x00' + bytes([i % 256]) * 40
        f.add_message(a if i % 3 else b, 1000 + 10 * i, payload)
    f.add_metadata('rosbag2', {'serialized_metadata': 'x: 1'})
    f.finish()
    return sink.getvalue()


@pytest.mark.parametrize('compression', ['', 'zstd'])
def test_every_record_validates_and_the_summary_indexes_every_message(compression: str) -> None:
    data = _file(compression)
    assert data.startswith(MAGIC) and data.endswith(MAGIC)
    records = list(StreamReader(io.BytesIO(data), validate_crcs=True,
                                emit_chunks=True).records)
    assert isinstance(records[0], Header) and records[0].profile == 'ros2'
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert len(chunks) > 5 and {c.compression for c in chunks} == {compression}
    assert any(isinstance(r, MessageIndex) for r in records)
    assert any(isinstance(r, Metadata) for r in records)
    assert any(isinstance(r, DataEnd) for r in records) and isinstance(records[-1], Footer)
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    assert summary.statistics.message_count == 500
    assert summary.statistics.channel_message_counts == {1: 333, 2: 167}
    assert (summary.statistics.message_start_time, summary.statistics.message_end_time) == \
        (1000, 1000 + 10 * 499)
    assert {c.topic for c in summary.channels.values()} == {'/a', '/b'}
    assert summary.channels[1].metadata == {'offered_qos_profiles': '- depth: 1'}
    got = [(ch.topic, m.log_time, m.data[4]) for _, ch, m in reader.iter_messages()]
    assert [t for _, t, _ in got] == [1000 + 10 * i for i in range(500)]
    assert [d for _, _, d in got] == [i % 256 for i in range(500)]
    # an indexed read of a time window uses the chunk and message indexes
    window = [m.log_time for _, _, m in reader.iter_messages(topics=['/b'], starting_at=2000,
                                                             ending_before=3000)]
    assert window == [t for t in range(2000, 3000, 10) if (t - 1000) // 10 % 3 == 0]
    assert list(reader.iter_metadata())[0].metadata == {'serialized_metadata': 'x: 1'}


def test_an_unfinished_file_holds_every_complete_chunk_in_streaming_mode() -> None:
    sink = _Sink()
    f = McapFile(sink, chunk_size=2000, compression='zstd')
    ch = f.add_channel('/a', 'cdr', f.add_schema('t', 'ros2msg', b''), {})
    for i in range(300):
        f.add_message(ch, i, bytes(40))
    pending = f.pending_bytes
    kept = 0
    try:
        for record in StreamReader(io.BytesIO(sink.getvalue()), emit_chunks=False).records:
            kept += type(record).__name__ == 'Message'
    except Exception:  # noqa: BLE001 - the file ends in the middle: expected
        pass
    assert kept == 300 - pending // (9 + 22 + 40)


def test_an_empty_file_finishes_into_a_valid_mcap() -> None:
    sink = _Sink()
    f = McapFile(sink, chunk_size=1000)
    f.add_channel('/a', 'cdr', f.add_schema('t', 'ros2msg', b''), {})
    f.finish()
    reader = make_reader(io.BytesIO(sink.getvalue()))
    assert reader.get_summary().statistics.message_count == 0
    assert list(reader.iter_messages()) == []


def test_an_unknown_compression_is_an_error() -> None:
    with pytest.raises(ValueError, match="compression must be '' or 'zstd'"):
        McapFile(_Sink(), chunk_size=1000, compression='lz4')
