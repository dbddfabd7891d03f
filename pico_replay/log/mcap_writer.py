"""A lean MCAP writer: chunks packed into a ``bytearray`` here, compressed and written by a child.

Why not ``mcap.writer.Writer``: measured on pico logs (eight messages, about 6.5 kB per 20 Hz
tick), its ``add_message`` costs about 5 µs per message (a ``Message`` dataclass and a
``RecordBuilder`` writing field by field, per message), about 40 µs per tick, and it compresses
each chunk on the caller's thread. With the encoding that was about 0.4 of an escape-stack step,
against a budget of 0.1 (``bench/log.py``). Here the caller appends whole Message records to the
open chunk (:attr:`McapWriter.chunk`; :class:`~pico_replay.log.codec.TickPacker` packs each
message of a tick, record head included, with one ``struct`` call) and the message index entries
to a list per channel (:meth:`McapWriter.entries`); a finished chunk goes down a pipe to a child
process (:mod:`._mcap_sink`) that compresses it and writes it with its message indexes, on the
other core.

Why a process and not a thread: python-zstandard releases the GIL while it compresses, but the
thread has to take the GIL back around every call, and each time it does while the recording
loop runs Python and numpy the loop waits for a thread switch. Measured on a 2-core VM with the
escape stack, a thread that did nothing but sleep 0.3 ms per chunk slowed the loop by 21 µs per
tick, more than compressing inline with zstd (15 µs); writing the chunk into a pipe costs about 4
µs per tick (a 130 kB write every second of run; handing it over through shared memory instead
was measured no faster: copying the chunk costs what the pipe does). The child starts in about 40
ms, while the first ticks are written.

Format (MCAP, https://mcap.dev/spec; little endian; a string is a u32 byte length and UTF-8, a
map a u32 byte length and its entries): leading magic and Header; then, in call order, the data
section: Chunks (holding the Message records and, ahead of the first message on each, the Schema
and Channel records registered since the previous chunk), each followed by one MessageIndex record
per channel in it (by channel id), and Metadata and
Attachment records between chunks; :meth:`McapWriter.finish` adds DataEnd, the summary section
(Schema, Channel, Statistics, ChunkIndex, AttachmentIndex and MetadataIndex groups), one
SummaryOffset per group, the Footer (with the summary CRC) and the trailing magic. Chunk CRCs are
of the uncompressed records, attachment CRCs of the record body before the CRC, as the spec
defines them; the data section CRC in DataEnd is 0 ("not available", allowed by the spec and what
``mcap.writer.Writer`` writes by default): nobody holds all the bytes of the data section.

Determinism: the bytes depend only on the calls made, never on timing: the child executes the
commands in pipe order and is the only writer of the file until it has exited; nothing writes
wall-clock times.

Crash semantics: the child writes each command (a chunk with its message indexes, a metadata
record, an attachment) to the OS as soon as it has read it whole, with one unbuffered write, and
keeps going if the parent dies, up to the end of what was sent: a killed recording leaves a valid
MCAP prefix holding every chunk handed over. If the child fails (a full disk), its error is
raised here as a :class:`~pico_replay.errors.LogError` at the next :meth:`~McapWriter.end_chunk`,
metadata, attachment or :meth:`~McapWriter.finish` call.
"""

from __future__ import annotations

import array
import contextlib
import fcntl
import os
import struct
import subprocess
import sys
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Final

from pico_replay.errors import LogError
from pico_replay.log import _mcap_sink as sink

__all__ = ["COMPRESSIONS", "McapWriter"]

_MAGIC: Final = b"\x89MCAP0\r\n"

#: Chunk compressions, by their MCAP names ("" is none).
COMPRESSIONS: Final = ("", "lz4", "zstd")

_OP_HEADER: Final = 0x01
_OP_FOOTER: Final = 0x02
_OP_SCHEMA: Final = 0x03
_OP_CHANNEL: Final = 0x04
_OP_MESSAGE_INDEX: Final = 0x07
_OP_CHUNK_INDEX: Final = 0x08
_OP_ATTACHMENT: Final = 0x09
_OP_ATTACHMENT_INDEX: Final = 0x0A
_OP_STATISTICS: Final = 0x0B
_OP_METADATA: Final = 0x0C
_OP_METADATA_INDEX: Final = 0x0D
_OP_SUMMARY_OFFSET: Final = 0x0E
_OP_DATA_END: Final = 0x0F

_RECORD: Final = struct.Struct("<BQ")  # opcode, body length
#: MessageIndex record up to its entries: opcode, length, channel id, entries' byte length.
_MESSAGE_INDEX_HEAD: Final = struct.Struct("<BQHI")
#: Statistics up to its channel counts: messages, schemas, channels, attachments, metadata,
#: chunks, message start and end time.
_STATISTICS_HEAD: Final = struct.Struct("<QHIIIIQQ")
_FOOTER_HEAD: Final = struct.Struct("<BQQQ")  # opcode, length, summary start, offsets start
_SUMMARY_OFFSET: Final = struct.Struct("<BQQ")  # group opcode, start, length
_ID_COUNT: Final = struct.Struct("<HQ")  # a u16 -> u64 map entry
_U16: Final = struct.Struct("<H")
_U32: Final = struct.Struct("<I")
_U64: Final = struct.Struct("<Q")
_U64X2: Final = struct.Struct("<QQ")
_U64X4: Final = struct.Struct("<QQQQ")

_NO_TIME: Final = (1 << 64) - 1
_BIG_ENDIAN: Final = sys.byteorder == "big"
_SINK: Final = Path(sink.__file__)
#: Pipe capacity asked for (Linux caps unprivileged pipes at 1 MiB): several chunks, so that the
#: caller does not wait for the child while it compresses.
_PIPE_SIZE: Final = 1 << 20


def _string(text: str) -> bytes:
    data = text.encode("utf-8")
    return _U32.pack(len(data)) + data


def _string_map(mapping: Mapping[str, str]) -> bytes:
    for key, value in mapping.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(f"MCAP map entries must be str -> str, got {key!r}: {value!r}")
    body = b"".join(_string(key) + _string(value) for key, value in mapping.items())
    return _U32.pack(len(body)) + body


def _record(opcode: int, body: bytes) -> bytes:
    return _RECORD.pack(opcode, len(body)) + body


class McapWriter:
    """Writes one MCAP file to ``stream`` (binary, unbuffered, at its start; not closed here).

    Schemas and channels are registered at any time and go into the open chunk; the caller
    appends Message records to :attr:`chunk` (and their :meth:`entries`) until
    :meth:`end_chunk` hands it to the child process.
    ``compression`` is ``"zstd"``, ``"lz4"`` or ``""``. Call :meth:`finish` once at the end (or
    :meth:`abandon` to stop without a summary). POSIX only: the child inherits the file
    descriptor (``pass_fds``) and writes with ``os.writev``.
    """

    def __init__(
        self, stream: IO[bytes], *, profile: str, library: str, compression: str = "zstd"
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"unknown MCAP chunk compression {compression!r} ({COMPRESSIONS})")
        stream.flush()
        if stream.tell() != 0:
            raise ValueError("an MCAP file must start at the beginning of its stream")
        self._fd = stream.fileno()
        self._compression = compression
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        #: channel id -> flat (log time, offset) pairs of its messages in the open chunk
        self._entries: dict[int, list[int]] = {}
        self._topic_ids: dict[str, int] = {}
        self._counts: dict[int, int] = {}
        self._message_count = 0
        self._start_ns = _NO_TIME
        self._end_ns = 0
        self._attachment_count = 0
        self._metadata_count = 0
        #: What each command sent will need from the child's report: ``None`` for a RAW that is
        #: not indexed, ``(opcode, index tail)`` for a metadata record or an attachment, and
        #: ``(start, end, uncompressed size, index length, channel -> offset pairs)`` for a chunk.
        self._sent: list[tuple[object, ...] | None] = []
        self._finished = False
        self._report: bytes | None = None  # what the child reported, once it has been stopped
        self._errors = b""  # and what it wrote to stderr
        self._error: LogError | None = None  # its failure, once noticed
        self._new_chunk()
        self._child = subprocess.Popen(
            [sys.executable, "-P", str(_SINK), str(self._fd), compression],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            pass_fds=(self._fd,),
            bufsize=0,
        )
        assert self._child.stdin is not None
        self._pipe = self._child.stdin.fileno()
        with contextlib.suppress(OSError, AttributeError):
            fcntl.fcntl(self._pipe, fcntl.F_SETPIPE_SZ, _PIPE_SIZE)
        self._send(sink.RAW, [_MAGIC + _record(_OP_HEADER, _string(profile) + _string(library))])
        self._sent.append(None)

    def _new_chunk(self) -> None:
        #: The records of the open chunk, in order.
        self._chunk = bytearray()

    @property
    def chunk(self) -> bytearray:
        """The records of the open chunk, for a caller that packs Message records itself (as
        :class:`~pico_replay.log.codec.TickPacker` does): append whole records only, each with
        its log time and offset appended to :meth:`entries` of its channel. A new one is opened
        when the chunk ends."""
        return self._chunk

    def entries(self, channel_id: int) -> list[int]:
        """The message index of a channel in the open chunk: flat ``log time, offset`` pairs.

        The same list for the whole file (emptied when a chunk ends), so a caller may keep it.
        """
        return self._entries[channel_id]

    @property
    def chunk_size(self) -> int:
        """Uncompressed bytes of the open chunk."""
        return len(self._chunk)

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; returns its id (from 1; 0 means "no schema" in a channel)."""
        schema_id = len(self._schemas) + 1
        body = _U16.pack(schema_id) + _string(name) + _string(encoding)
        record = _record(_OP_SCHEMA, body + _U32.pack(len(data)) + data)
        self._schemas.append(record)
        self._chunk += record
        return schema_id

    def add_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: Mapping[str, str]
    ) -> int:
        """Register a channel; returns its id (from 1). One channel per topic."""
        if not 0 <= schema_id <= len(self._schemas):
            raise ValueError(f"channel {topic}: no schema {schema_id}")
        if topic in self._topic_ids:
            raise ValueError(f"topic {topic} has a channel already")
        channel_id = len(self._channels) + 1
        body = _U16.pack(channel_id) + _U16.pack(schema_id) + _string(topic)
        record = _record(_OP_CHANNEL, body + _string(message_encoding) + _string_map(metadata))
        self._channels.append(record)
        self._entries[channel_id] = []
        self._topic_ids[topic] = channel_id
        self._chunk += record
        return channel_id

    def end_chunk(self) -> None:
        """Hand the open chunk (if it holds anything) to the child and open a new one.

        A child that has failed is noticed here by the write into its pipe (broken once it has
        exited), without a system call of its own per chunk.
        """
        if self._error is not None:
            raise self._error
        if self._report is not None:
            raise LogError("the log's writer process has been stopped")
        chunk = self._chunk
        if not chunk:
            return
        # One MessageIndex per channel with messages in the chunk, by channel id; the chunk's
        # message time span from the same entries.
        indexes = bytearray()
        offsets: list[int] = []
        count, start, end = 0, _NO_TIME, 0
        for channel_id, entries in self._entries.items():
            if not entries:
                continue
            n = len(entries) >> 1
            count += n
            times = entries[0::2]
            start, end = min(start, *times), max(end, *times)
            self._counts[channel_id] = self._counts.get(channel_id, 0) + n
            offsets += (channel_id, len(indexes))
            indexes += _MESSAGE_INDEX_HEAD.pack(
                _OP_MESSAGE_INDEX, 2 + 4 + 16 * n, channel_id, 16 * n
            )
            pairs = array.array("Q", entries)
            if _BIG_ENDIAN:
                pairs.byteswap()
            indexes += pairs
            entries.clear()
        if not count:  # schema and channel records only: they need no chunk
            self._send(sink.RAW, [chunk])
            self._sent.append(None)
            self._new_chunk()
            return
        self._message_count += count
        self._start_ns = min(self._start_ns, start)
        self._end_ns = max(self._end_ns, end)
        size = len(chunk)
        self._send(sink.CHUNK, [sink.CHUNK_HEAD.pack(start, end, size), chunk, indexes])
        self._sent.append((start, end, size, len(indexes), offsets))
        self._new_chunk()

    def add_metadata(self, name: str, metadata: Mapping[str, str]) -> None:
        """Write a Metadata record (after ending the open chunk)."""
        record = _record(_OP_METADATA, _string(name) + _string_map(metadata))
        self.end_chunk()
        self._metadata_count += 1
        self._send(sink.RAW, [record])
        self._sent.append((_OP_METADATA_INDEX, _U64.pack(len(record)) + _string(name)))

    def add_attachment(
        self, name: str, media_type: str, data: bytes, *, log_time: int = 0, create_time: int = 0
    ) -> None:
        """Write an Attachment record (after ending the open chunk)."""
        body = _U64X2.pack(log_time, create_time) + _string(name) + _string(media_type)
        body += _U64.pack(len(data)) + data
        record = _RECORD.pack(_OP_ATTACHMENT, len(body) + 4) + body + _U32.pack(zlib.crc32(body))
        tail = _U64X4.pack(len(record), log_time, create_time, len(data))
        tail += _string(name) + _string(media_type)
        self.end_chunk()
        self._attachment_count += 1
        self._send(sink.RAW, [record])
        self._sent.append((_OP_ATTACHMENT_INDEX, tail))

    def check(self) -> None:
        """Raise :class:`LogError` if the child process has stopped before its time (failed)."""
        if self._report is None and self._child.poll() is not None:
            raise self._failure()

    def _failure(self) -> LogError:
        """The child's failure as one error line (the same object every time it is asked)."""
        if self._error is None:
            self._finished = True
            self._stop()
            lines = self._errors.decode(errors="replace").strip().splitlines()
            why = lines[-1] if lines else f"exit status {self._child.returncode}"
            self._error = LogError(f"the log's writer process failed: {why}")
        return self._error

    def _send(self, kind: int, parts: list[bytes | bytearray]) -> None:
        length = 0
        for part in parts:
            length += len(part)
        try:
            sink.write_all(self._pipe, [sink.COMMAND.pack(kind, length), *parts])
        except BrokenPipeError as err:
            raise self._failure() from err

    def finish(self) -> None:
        """End the open chunk, wait for the child and write the summary and footer.

        Raises :class:`LogError` if the child failed (the file then has no summary).
        """
        if self._error is not None:
            raise self._error
        if self._finished:
            return
        try:
            self.end_chunk()
        finally:
            self._finished = True
            report = self._stop()
        if self._child.returncode != 0:
            raise self._failure()
        self._write_summary(report)

    def abandon(self) -> None:
        """Let the child write what it was sent and stop it, without a summary (for cleanup)."""
        self._finished = True
        self._stop()

    def _stop(self) -> bytes:
        """Close the child's input and wait for its report (idempotent)."""
        if self._report is None:
            assert self._child.stdin is not None
            assert self._child.stdout is not None
            assert self._child.stderr is not None
            with contextlib.suppress(BrokenPipeError):
                self._child.stdin.close()
            self._report = self._child.stdout.read()
            self._errors = self._child.stderr.read()
            self._child.stdout.close()
            self._child.stderr.close()
            self._child.wait()
        return self._report

    def _write_summary(self, report: bytes) -> None:
        values = iter(struct.unpack(f"<{len(report) // 8}Q", report))
        chunk_indexes: list[bytes] = []
        attachment_indexes: list[bytes] = []
        metadata_indexes: list[bytes] = []
        compression = _string(self._compression)
        for sent in self._sent:
            offset = next(values)
            if sent is None:
                continue
            if sent[0] == _OP_METADATA_INDEX or sent[0] == _OP_ATTACHMENT_INDEX:
                opcode, tail = sent
                assert isinstance(opcode, int)
                assert isinstance(tail, bytes)
                target = metadata_indexes if opcode == _OP_METADATA_INDEX else attachment_indexes
                target.append(_record(opcode, _U64.pack(offset) + tail))
                continue
            start, end, size, index_length, channel_offsets = sent
            assert isinstance(channel_offsets, list)
            length, compressed = next(values), next(values)
            index_offsets = b"".join(
                _ID_COUNT.pack(channel_id, offset + length + after)
                for channel_id, after in zip(
                    channel_offsets[0::2], channel_offsets[1::2], strict=True
                )
            )
            body = (
                _U64X4.pack(start, end, offset, length)
                + _U32.pack(len(index_offsets))
                + index_offsets
                + _U64.pack(index_length)
                + compression
                + _U64X2.pack(compressed, size)
            )
            chunk_indexes.append(_record(_OP_CHUNK_INDEX, body))
        counts = b"".join(_ID_COUNT.pack(cid, n) for cid, n in sorted(self._counts.items()))
        statistics = _record(
            _OP_STATISTICS,
            _STATISTICS_HEAD.pack(
                self._message_count,
                len(self._schemas),
                len(self._channels),
                self._attachment_count,
                self._metadata_count,
                len(chunk_indexes),
                self._start_ns if self._message_count else 0,
                self._end_ns,
            )
            + _U32.pack(len(counts))
            + counts,
        )
        data_end = _record(_OP_DATA_END, _U32.pack(0))
        summary_start = os.lseek(self._fd, 0, os.SEEK_END) + len(data_end)
        summary = bytearray()
        offsets = bytearray()
        for opcode, records in (
            (_OP_SCHEMA, self._schemas),
            (_OP_CHANNEL, self._channels),
            (_OP_STATISTICS, [statistics]),
            (_OP_CHUNK_INDEX, chunk_indexes),
            (_OP_ATTACHMENT_INDEX, attachment_indexes),
            (_OP_METADATA_INDEX, metadata_indexes),
        ):
            if records:
                group = b"".join(records)
                body = _SUMMARY_OFFSET.pack(opcode, summary_start + len(summary), len(group))
                offsets += _record(_OP_SUMMARY_OFFSET, body)
                summary += group
        offsets_start = summary_start + len(summary)
        summary += offsets
        footer = _FOOTER_HEAD.pack(_OP_FOOTER, 8 + 8 + 4, summary_start, offsets_start)
        crc = zlib.crc32(footer, zlib.crc32(summary))
        sink.write_all(self._fd, (data_end, summary, footer + _U32.pack(crc) + _MAGIC))
