"""Conformance of our own MCAP writer: every record and index read back with mcap's reader.

The checks follow the MCAP spec (https://mcap.dev/spec): Statistics counts, each ChunkIndex
against the Chunk record and MessageIndex records it points to, the attachment and metadata
indexes against their records, the summary offsets and CRCs; then ``rerun mcap check``.
"""

from __future__ import annotations

import io
import os
import signal
import struct
import subprocess
import sys
import zlib
from collections import Counter
from pathlib import Path

import pytest
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Message,
    MessageIndex,
    Metadata,
    Schema,
    SummaryOffset,
)
from mcap.stream_reader import StreamReader, breakup_chunk

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.log.metadata import RunMetadata, Source
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.records import Outcome
from tests.pico_replay.log.log_support import synthetic_records, write_log

_RECORD_HEAD = struct.Struct("<BQ")
ATTACHMENTS = {"map.json": b'{"walls": []}', "scenario.json": b"{}", "graph.bin": bytes(range(256))}


def _record_at(data: bytes, offset: int) -> tuple[int, int, ReadDataStream]:
    """Opcode, length and a stream over the body of the record at ``offset``."""
    opcode, length = _RECORD_HEAD.unpack_from(data, offset)
    body = data[offset + _RECORD_HEAD.size : offset + _RECORD_HEAD.size + length]
    return opcode, length, ReadDataStream(io.BytesIO(body))


@pytest.fixture(scope="module", params=list(Compression))
def full_log(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Compression, bytes]:
    """A log with every topic (speak at tick 149, open_door at 199, events), three
    attachments, both metadata records, in each compression."""
    compression: Compression = request.param
    path = tmp_path_factory.mktemp("conformance") / f"{compression.value}.mcap"
    write_log(path, list(synthetic_records(250)), compression=compression, attachments=ATTACHMENTS)
    return compression, path.read_bytes()


def test_statistics_count_what_the_file_holds(full_log: tuple[Compression, bytes]) -> None:
    _, data = full_log
    counts: Counter[int] = Counter()
    times: list[int] = []
    kinds: Counter[str] = Counter()
    # Front to back, every CRC checked (chunks, attachments, data section when not 0).
    for record in StreamReader(io.BytesIO(data), validate_crcs=True).records:
        if isinstance(record, DataEnd):
            break  # (the summary repeats schemas and channels)
        kinds[type(record).__name__] += 1
        if isinstance(record, Message):
            counts[record.channel_id] += 1
            times.append(record.log_time)
    kinds["Chunk"] = sum(  # (chunks are not in the summary)
        isinstance(r, Chunk) for r in StreamReader(io.BytesIO(data), emit_chunks=True).records
    )
    summary = make_reader(io.BytesIO(data)).get_summary()
    assert summary is not None
    assert summary.statistics is not None
    stats = summary.statistics
    assert dict(stats.channel_message_counts) == dict(counts)
    assert stats.message_count == sum(counts.values())
    assert (stats.message_start_time, stats.message_end_time) == (min(times), max(times))
    assert stats.chunk_count == len(summary.chunk_indexes) == kinds["Chunk"]
    assert stats.schema_count == len(summary.schemas) == kinds["Schema"]
    assert stats.channel_count == len(summary.channels) == kinds["Channel"]
    assert stats.attachment_count == len(ATTACHMENTS) == kinds["Attachment"]
    assert stats.metadata_count == 2 == kinds["Metadata"]  # pico_run and pico_outcome
    assert {c.topic for c in summary.channels.values()} == set(schema.TOPIC_TYPES)
    assert kinds["MessageIndex"] == sum(len(c.message_index_offsets) for c in summary.chunk_indexes)


def test_chunk_indexes_point_at_their_chunks_and_message_indexes(
    full_log: tuple[Compression, bytes],
) -> None:
    compression, data = full_log
    summary = make_reader(io.BytesIO(data)).get_summary()
    assert summary is not None
    previous_end = -1
    for index in summary.chunk_indexes:
        opcode, length, body = _record_at(data, index.chunk_start_offset)
        assert opcode == 0x06
        assert index.chunk_length == _RECORD_HEAD.size + length
        chunk = Chunk.read(body)
        expected = "" if compression is Compression.none else compression.value
        assert chunk.compression == index.compression == expected
        assert index.compressed_size == len(chunk.data)
        assert index.uncompressed_size == chunk.uncompressed_size
        assert chunk.uncompressed_crc != 0
        records = breakup_chunk(chunk, validate_crc=True)
        messages = [r for r in records if isinstance(r, Message)]
        span = (min(m.log_time for m in messages), max(m.log_time for m in messages))
        assert (index.message_start_time, index.message_end_time) == span
        assert (chunk.message_start_time, chunk.message_end_time) == span
        assert index.message_start_time > previous_end  # whole ticks, in time order
        previous_end = index.message_end_time
        # The message indexes follow the chunk back to back and list every message by offset.
        assert min(index.message_index_offsets.values()) == (
            index.chunk_start_offset + index.chunk_length
        )
        total = 0
        per_channel = Counter(m.channel_id for m in messages)
        for channel_id, offset in index.message_index_offsets.items():
            opcode, length, body = _record_at(data, offset)
            assert opcode == 0x07
            total += _RECORD_HEAD.size + length
            message_index = MessageIndex.read(body)
            assert message_index.channel_id == channel_id
            assert len(message_index.records) == per_channel[channel_id]
            raw = _decompressed(chunk)
            for log_time, message_offset in message_index.records:
                op, _ = _RECORD_HEAD.unpack_from(raw, message_offset)
                assert op == 0x05
                channel, _, log = struct.unpack_from("<HIQ", raw, message_offset + 9)
                assert (channel, log) == (channel_id, log_time)
        assert index.message_index_length == total


def _decompressed(chunk: Chunk) -> bytes:
    """The decompressed records of ``chunk``."""
    if chunk.compression == "zstd":
        import zstandard

        return zstandard.decompress(chunk.data, chunk.uncompressed_size)
    if chunk.compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped]

        return bytes(lz4.frame.decompress(chunk.data))
    return bytes(chunk.data)


def test_attachment_and_metadata_indexes(full_log: tuple[Compression, bytes]) -> None:
    _, data = full_log
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    assert summary is not None
    assert [a.name for a in summary.attachment_indexes] == sorted(ATTACHMENTS)
    for index in summary.attachment_indexes:
        opcode, length, body = _record_at(data, index.offset)
        assert opcode == 0x09
        assert index.length == _RECORD_HEAD.size + length
        attachment = Attachment.read(body)
        assert (attachment.name, attachment.media_type) == (index.name, index.media_type)
        assert index.data_size == len(attachment.data)
        assert bytes(attachment.data) == ATTACHMENTS[index.name]
        (crc,) = struct.unpack_from("<I", data, index.offset + index.length - 4)
        assert crc == zlib.crc32(
            data[index.offset + _RECORD_HEAD.size : index.offset + index.length - 4]
        )
    assert {a.name: bytes(a.data) for a in reader.iter_attachments()} == ATTACHMENTS
    assert [m.name for m in summary.metadata_indexes] == ["pico_run", "pico_outcome"]
    for metadata_index in summary.metadata_indexes:
        opcode, length, body = _record_at(data, metadata_index.offset)
        assert opcode == 0x0C
        assert metadata_index.length == _RECORD_HEAD.size + length
        assert Metadata.read(body).name == metadata_index.name
    assert {m.name for m in reader.iter_metadata()} == {"pico_run", "pico_outcome"}


def test_summary_offsets_footer_and_crc(full_log: tuple[Compression, bytes]) -> None:
    _, data = full_log
    assert data.endswith(b"\x89MCAP0\r\n")
    footer_at = len(data) - 8 - (_RECORD_HEAD.size + 20)
    opcode, _, body = _record_at(data, footer_at)
    assert opcode == 0x02
    footer = Footer.read(body)
    end_of_summary = footer_at + _RECORD_HEAD.size + 8 + 8
    assert footer.summary_crc == zlib.crc32(data[footer.summary_start : end_of_summary])
    opcode, _, _ = _record_at(data, footer.summary_start - (_RECORD_HEAD.size + 4))
    assert opcode == 0x0F  # DataEnd just before the summary
    offset = footer.summary_offset_start
    groups = {}
    while offset < footer_at:
        opcode, length, body = _record_at(data, offset)
        assert opcode == 0x0E
        group = SummaryOffset.read(body)
        groups[group.group_opcode] = group
        offset += _RECORD_HEAD.size + length
    assert set(groups) == {0x03, 0x04, 0x0B, 0x08, 0x0A, 0x0D}
    for group in groups.values():
        position = group.group_start
        while position < group.group_start + group.group_length:
            opcode, length, _ = _record_at(data, position)
            assert opcode == group.group_opcode
            position += _RECORD_HEAD.size + length
        assert position == group.group_start + group.group_length
    # And the schemas and channels repeated there are those of the data section.
    summary = make_reader(io.BytesIO(data)).get_summary()
    assert summary is not None
    in_data = [r for r in StreamReader(io.BytesIO(data)).records if isinstance(r, Schema | Channel)]
    assert {s.id: s for s in in_data if isinstance(s, Schema)} == summary.schemas
    assert {c.id: c for c in in_data if isinstance(c, Channel)} == summary.channels


def test_rerun_mcap_check_accepts_our_log(
    full_log: tuple[Compression, bytes], tmp_path: Path
) -> None:
    rerun = Path(sys.executable).parent / "rerun"
    if not rerun.exists():
        pytest.skip("the rerun CLI is not installed next to this interpreter")
    compression, data = full_log
    path = tmp_path / f"{compression.value}.mcap"
    path.write_bytes(data)
    result = subprocess.run(
        [str(rerun), "mcap", "check", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "CI": "true"},
        check=False,
    )
    assert result.returncode == 0, result.stderr
    rows = [line.split() for line in result.stdout.splitlines()]
    rows = [row for row in rows if len(row) >= 4 and row[3].startswith("/")]  # the topic table
    assert {row[3] for row in rows} == set(schema.TOPIC_TYPES)
    assert all(row[0] == "ok" and row[4:] == ["—"] for row in rows), result.stdout


@pytest.mark.parametrize("compression", list(Compression))
def test_the_same_ticks_give_the_same_bytes(tmp_path: Path, compression: Compression) -> None:
    records = list(synthetic_records(120))
    a = write_log(tmp_path / "a.mcap", records, compression=compression).read_bytes()
    b = write_log(tmp_path / "b.mcap", records, compression=compression).read_bytes()
    assert a == b


def test_a_failed_writer_process_is_one_log_error(tmp_path: Path) -> None:
    records = list(synthetic_records(60))
    path = tmp_path / "run.mcap"
    writer = LogWriter(path, metadata=RunMetadata(Source.sim))
    os.kill(writer._writer._child.pid, signal.SIGKILL)
    with pytest.raises(LogError, match="writer process failed"), writer:  # noqa: PT012
        for record in records:
            writer.write_tick(record)
        writer.close(Outcome(None, None, None, 0, 1.0))
    assert not path.exists()
