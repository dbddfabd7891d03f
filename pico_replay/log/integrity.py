"""Whether a log file is whole: its footer, the CRC and statistics of its summary, and a record
walk of a file whose summary cannot be used.

An MCAP file (https://mcap.dev/spec) ends in a Footer record and the magic; the Footer holds the
start of the summary section and ``summary_crc``, the CRC-32 of every byte from that start up to
the CRC field itself (0: "not available"). The summary's Statistics record counts the messages
per channel, the chunks, attachments and metadata records. A file whose footer is missing (cut
short, a killed recording), whose summary fails its CRC, or whose statistics disagree with its
indexes cannot be trusted to list all of its data: it is read instead by walking its records front
to back (:class:`Walk`), up to the first record that is cut or unreadable, and it is *incomplete*.
A file with a footer and no summary at all (allowed by the spec) is whole if the walk reaches the
footer.

Records are framed as opcode (u8), length (u64), body; a walk reads each frame, checks that it
fits in the file before reading it (so a cut record is reported as what was found — "truncated
after byte N of M, in a chunk record" — not as the garbage length it claims), and stops there.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import IO, Final, NamedTuple

import lz4.frame  # type: ignore[import-untyped]
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, Header, Metadata, Schema
from mcap.summary import Summary

__all__ = [
    "MAGIC",
    "READ_ERRORS",
    "Raw",
    "Tail",
    "Walk",
    "chunk_records",
    "decompress",
    "describe",
    "read_attachment",
    "read_tail",
    "statistics_problem",
    "summary_problem",
]

MAGIC: Final = b"\x89MCAP0\r\n"

#: Everything reading a damaged file can raise, from mcap itself and from what it calls.
READ_ERRORS: Final = (
    McapError,
    struct.error,
    zstandard.ZstdError,
    EOFError,
    ValueError,
    KeyError,
    IndexError,
    RuntimeError,  # lz4.frame raises RuntimeError on corrupt frames
    OverflowError,  # a damaged length too large to read or seek to
    UnicodeDecodeError,
    MemoryError,
    OSError,  # seeking before the start of a file shorter than a footer
)

OP_HEADER: Final = 0x01
OP_FOOTER: Final = 0x02
OP_SCHEMA: Final = 0x03
OP_CHANNEL: Final = 0x04
OP_MESSAGE: Final = 0x05
OP_CHUNK: Final = 0x06
OP_ATTACHMENT: Final = 0x09
OP_METADATA: Final = 0x0C

_NAMES: Final = {
    0x01: "header",
    0x02: "footer",
    0x03: "schema",
    0x04: "channel",
    0x05: "message",
    0x06: "chunk",
    0x07: "message index",
    0x08: "chunk index",
    0x09: "attachment",
    0x0A: "attachment index",
    0x0B: "statistics",
    0x0C: "metadata",
    0x0D: "metadata index",
    0x0E: "summary offset",
    0x0F: "data end",
}

RECORD_HEAD: Final = struct.Struct("<BQ")  # opcode, body length
MESSAGE_HEAD: Final = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish
_FOOTER: Final = struct.Struct("<BQQQI")  # opcode, length, summary start, offsets start, CRC
_TAIL_SIZE: Final = _FOOTER.size + len(MAGIC)


def describe(err: BaseException) -> str:
    """``Type: first line of the message`` of an exception, for one-line errors."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def record_name(opcode: int) -> str:
    return _NAMES.get(opcode, f"unknown (opcode 0x{opcode:02x})")


class Raw(NamedTuple):
    """One message as stored: topic, log time, sequence and CDR bytes."""

    topic: str
    log_time: int
    sequence: int
    data: bytes | memoryview


# -- the footer and the summary -----------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Tail:
    """The Footer record at the end of a file (before the closing magic)."""

    summary_start: int
    summary_offset_start: int
    summary_crc: int
    footer_start: int


def read_tail(stream: IO[bytes], size: int) -> Tail | None:
    """The footer of a file that ends in a Footer record and the magic; ``None`` otherwise."""
    if size < 2 * len(MAGIC) + _FOOTER.size:
        return None
    stream.seek(size - _TAIL_SIZE)
    data = stream.read(_TAIL_SIZE)
    if len(data) != _TAIL_SIZE or data[-len(MAGIC) :] != MAGIC:
        return None
    opcode, length, start, offsets, crc = _FOOTER.unpack_from(data)
    if opcode != OP_FOOTER or length != _FOOTER.size - RECORD_HEAD.size:
        return None
    return Tail(start, offsets, crc, size - _TAIL_SIZE)


def summary_problem(stream: IO[bytes], tail: Tail) -> str | None:
    """Why the summary section ``tail`` points to cannot be trusted (``None``: it can).

    The CRC covers the summary and summary offset sections and the footer up to the CRC field.
    """
    start, offsets, end = tail.summary_start, tail.summary_offset_start, tail.footer_start
    if not len(MAGIC) < start <= end:
        return f"its footer puts the summary at byte {start}, outside the file"
    if offsets and not start <= offsets <= end:
        return f"its footer puts the summary offsets at byte {offsets}, outside the summary"
    if tail.summary_crc:
        stream.seek(start)
        covered = stream.read(end + _FOOTER.size - 4 - start)
        crc = zlib.crc32(covered)
        if crc != tail.summary_crc:
            return (
                f"its summary section (bytes {start} to {end}) fails its CRC check "
                f"(footer says 0x{tail.summary_crc:08x}, the bytes give 0x{crc:08x})"
            )
    return None


def statistics_problem(summary: Summary, data_end: int) -> str | None:
    """Where the summary's statistics disagree with its own indexes (``None``: they agree).

    ``data_end`` is the start of the summary section: every chunk must lie before it.
    """
    stats = summary.statistics
    if stats is None:
        return "its summary has no statistics record, so its message counts cannot be checked"
    by_channel = sum(stats.channel_message_counts.values())
    if by_channel != stats.message_count:
        return (
            f"its statistics count {stats.message_count} messages in all but {by_channel} "
            "channel by channel"
        )
    unknown = sorted(set(stats.channel_message_counts) - set(summary.channels))
    if unknown:
        return f"its statistics count messages on channel {unknown[0]}, which it does not define"
    for what, counted, listed in (
        ("chunks", stats.chunk_count, len(summary.chunk_indexes)),
        ("attachments", stats.attachment_count, len(summary.attachment_indexes)),
        ("metadata records", stats.metadata_count, len(summary.metadata_indexes)),
    ):
        if counted != listed:
            return f"its statistics count {counted} {what}, its index lists {listed}"
    end = len(MAGIC)
    indexed: dict[int, int] = {}
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        start = index.chunk_start_offset
        if start < end or start + index.chunk_length + index.message_index_length > data_end:
            return f"its chunk index lists a chunk at byte {start} that overlaps another record"
        end = start + index.chunk_length + index.message_index_length
        problem = _count_index_entries(index.message_index_offsets, end, indexed)
        if problem is not None:
            return f"its chunk index of the chunk at byte {start} {problem}"
    if stats.message_count and not summary.chunk_indexes:
        return f"its statistics count {stats.message_count} messages but it indexes no chunk"
    if any(c.message_index_offsets for c in summary.chunk_indexes):
        by_stats = {cid: n for cid, n in stats.channel_message_counts.items() if n}
        for channel in sorted(set(indexed) | set(by_stats)):
            if indexed.get(channel, 0) != by_stats.get(channel, 0):
                return (
                    f"its statistics count {by_stats.get(channel, 0)} messages on channel "
                    f"{channel}, its chunk indexes {indexed.get(channel, 0)}"
                )
    return None


def _count_index_entries(offsets: dict[int, int], end: int, counts: dict[int, int]) -> str | None:
    """Add to ``counts`` the messages per channel that a chunk's MessageIndex records hold,
    from where they start (``offsets``) and where the last one ends (``end``): a MessageIndex is
    a record head, channel id (u16), entries' byte length (u32) and 16 bytes per message."""
    ordered = sorted(offsets.items(), key=lambda item: item[1])
    for (channel, at), (_, after) in zip(ordered, [*ordered[1:], (0, end)], strict=True):
        entries, odd = divmod(after - at - RECORD_HEAD.size - 6, 16)
        if odd or entries < 0:
            return f"puts the message index of channel {channel} at byte {at}, not a record"
        counts[channel] = counts.get(channel, 0) + entries
    return None


# -- chunks and attachments ---------------------------------------------------------------------


def decompress(chunk: Chunk) -> bytes:
    """The records of ``chunk``, uncompressed and checked against its CRC (if it has one)."""
    if chunk.compression == "zstd":
        data: bytes = zstandard.decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        data = bytes(lz4.frame.decompress(chunk.data))
    elif chunk.compression:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    else:
        data = bytes(chunk.data)
    if len(data) != chunk.uncompressed_size:
        raise McapError(f"chunk holds {len(data)} bytes, not {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise McapError("chunk fails its CRC check")
    return data


def chunk_records(data: bytes) -> Iterator[tuple[int, int, int]]:
    """``(opcode, body start, body end)`` of each record in uncompressed chunk ``data``."""
    offset, size = 0, len(data)
    while offset < size:
        opcode, length = RECORD_HEAD.unpack_from(data, offset)
        body = offset + RECORD_HEAD.size
        if body + length > size:
            raise McapError(f"a {record_name(opcode)} record runs past the end of its chunk")
        yield opcode, body, body + length
        offset = body + length


def read_attachment(body: bytes) -> Attachment:
    """An Attachment record from its body, checked against its CRC (if it has one)."""
    record: Attachment = Attachment.read(ReadDataStream(io.BytesIO(body)))
    (crc,) = struct.unpack_from("<I", body, len(body) - 4)
    if crc and zlib.crc32(memoryview(body)[:-4]) != crc:
        raise McapError(f"attachment {record.name!r} fails its CRC check")
    return record


def _read(cls: type[Schema | Channel | Header | Metadata], body: bytes | memoryview) -> object:
    return cls.read(ReadDataStream(io.BytesIO(body)))


# -- the record walk ----------------------------------------------------------------------------


@dataclass
class Walk:
    """What a front-to-back walk of a file found, up to the first record that is cut or bad.

    ``end`` is the byte after the last whole, readable record; ``problem`` why the walk stopped
    before the footer (``None`` if it reached the footer and the closing magic).
    """

    size: int
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    start_ns: int | None = None
    end_ns: int | None = None
    chunk_count: int = 0
    end: int = len(MAGIC)
    problem: str | None = None

    @property
    def reached_footer(self) -> bool:
        return self.problem is None

    @classmethod
    def scan(cls, stream: IO[bytes], size: int) -> Walk:
        """Walk ``stream`` (``size`` bytes, starting with the magic) and tally what it holds."""
        walk = cls(size)
        for opcode, body in walk._frames(stream):
            try:
                walk._take(opcode, body)
            except READ_ERRORS as err:
                walk.problem = (
                    f"has a damaged {record_name(opcode)} record at byte {walk.end} of {size} "
                    f"({describe(err)})"
                )
                return walk
            walk.end += RECORD_HEAD.size + len(body)
            if opcode == OP_FOOTER:
                if walk.end + len(MAGIC) != size:
                    walk.problem = f"has {size - walk.end} bytes after its footer, not the magic"
                return walk
        return walk

    def _frames(self, stream: IO[bytes]) -> Iterator[tuple[int, bytes]]:
        """Each whole record from ``self.end`` on; sets ``problem`` where the file is cut."""
        stream.seek(self.end)
        while True:
            left = self.size - self.end
            if left == 0:
                self.problem = (
                    f"ends after byte {self.end} without a summary or footer, after its last "
                    "complete record (a recording that was stopped before it was closed?)"
                )
                return
            head = stream.read(RECORD_HEAD.size)
            if len(head) < RECORD_HEAD.size:
                self.problem = f"truncated after byte {self.end} of {self.size}, in a record head"
                return
            opcode, length = RECORD_HEAD.unpack(head)
            if length > left - RECORD_HEAD.size:
                self.problem = (
                    f"truncated after byte {self.end} of {self.size}, in a "
                    f"{record_name(opcode)} record"
                )
                return
            yield opcode, stream.read(length)

    def _take(self, opcode: int, body: bytes) -> None:
        if opcode == OP_HEADER:
            header = _read(Header, body)
            assert isinstance(header, Header)
            self.header = header
        elif opcode == OP_CHUNK:
            data = decompress(Chunk.read(ReadDataStream(io.BytesIO(body))))
            for inner, start, end in chunk_records(data):
                self._take(inner, data[start:end])
            self.chunk_count += 1
        elif opcode == OP_SCHEMA:
            schema = _read(Schema, body)
            assert isinstance(schema, Schema)
            self.schemas[schema.id] = schema
        elif opcode == OP_CHANNEL:
            channel = _read(Channel, body)
            assert isinstance(channel, Channel)
            self.channels[channel.id] = channel
        elif opcode == OP_MESSAGE:
            channel_id, _, log_time = struct.unpack_from("<HIQ", body)
            if channel_id not in self.channels:
                raise McapError(f"a message on channel {channel_id}, which is not defined")
            self.counts[channel_id] = self.counts.get(channel_id, 0) + 1
            if self.start_ns is None:
                self.start_ns = log_time
            self.end_ns = log_time
        elif opcode == OP_METADATA:
            metadata = _read(Metadata, body)
            assert isinstance(metadata, Metadata)
            self.metadata.append(metadata)
        elif opcode == OP_ATTACHMENT:
            self.attachments.append(read_attachment(body))

    def messages(
        self,
        stream: IO[bytes],
        wanted: frozenset[str] | None,
        start_ns: int | None,
        end_ns: int | None,
    ) -> Iterator[Raw]:
        """The messages of the records this walk found whole, in file order."""
        topics = {cid: ch.topic for cid, ch in self.channels.items()}
        replay = Walk(self.end)  # the same frames again, up to where this walk stopped
        for opcode, body in replay._frames(stream):
            replay.end += RECORD_HEAD.size + len(body)
            records: Iterator[tuple[int, int, int]]
            data = body
            if opcode == OP_CHUNK:
                data = decompress(Chunk.read(ReadDataStream(io.BytesIO(body))))
                records = chunk_records(data)
            else:
                records = iter(((opcode, 0, len(body)),))
            for inner, start, end in records:
                if inner != OP_MESSAGE:
                    continue
                channel_id, sequence, log_time = struct.unpack_from("<HIQ", data, start)
                topic = topics[channel_id]
                if (
                    (wanted is None or topic in wanted)
                    and (start_ns is None or log_time >= start_ns)
                    and (end_ns is None or log_time < end_ns)
                ):
                    yield Raw(topic, log_time, sequence, memoryview(data)[start + 22 : end])
