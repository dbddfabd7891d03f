"""Read pico logs: summary, metadata, attachments and the ticks, streaming.

An intact log is read through its MCAP summary and chunk index (``mcap.reader.SeekingReader``);
time ranges select chunks through the index (``starting_at`` / ``ending_before``). A tick is the
group of messages sharing one ``sequence`` (see :mod:`pico_replay.log.writer`); the writer cuts
chunks between ticks in time order, so when the index shows chunks that do not overlap in time the
file order *is* the log-time order and messages are read in it (no merge heap); otherwise
``log_time_order=True`` merges them. Memory is bounded by one chunk, independent of log length.

A log without a usable summary (a recording that was killed, a file cut short) is read front to
back (``mcap.stream_reader.StreamReader``, the record walk that ``NonSeekingReader`` with
``log_time_order=False`` does), which gives back every complete chunk; such a reader is flagged
``incomplete`` and says why. Corrupt input of any kind (mcap errors, ``struct.error`` from short
reads, zstd/lz4 errors) becomes one :class:`LogError` line naming the file and the problem.
"""

from __future__ import annotations

import contextlib
import itertools
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import IO, Any, Final, NamedTuple

import lz4.frame  # type: ignore[import-untyped]
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.log.codec import decode_event, decode_fsm, decode_group
from pico_replay.log.metadata import (
    OUTCOME_RECORD,
    RUN_RECORD,
    RunMetadata,
    outcome_from_record,
)
from pico_replay.run.records import Outcome, SimEvent, TickRecord

__all__ = [
    "AttachmentInfo",
    "FsmRun",
    "LogReader",
    "LogSummary",
    "Timeline",
    "TopicInfo",
]

_MAGIC: Final = b"\x89MCAP0\r\n"

#: Everything reading a damaged file can raise, from mcap itself and from what it calls.
_READ_ERRORS: Final = (
    McapError,
    struct.error,
    zstandard.ZstdError,
    EOFError,
    ValueError,
    KeyError,
    IndexError,
    RuntimeError,  # lz4.frame raises RuntimeError on corrupt frames
    UnicodeDecodeError,
    MemoryError,
    OSError,  # seeking before the start of a file shorter than a footer
)


def _describe(err: BaseException) -> str:
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """A topic of the log: its message type and how many messages it has."""

    topic: str
    msgtype: str
    count: int


@dataclass(frozen=True, slots=True)
class AttachmentInfo:
    name: str
    media_type: str
    size: int


@dataclass(frozen=True, slots=True)
class LogSummary:
    """What a log holds, without reading its messages.

    ``start_ns`` / ``end_ns`` are the first and last tick times (``None`` without ticks).
    ``incomplete`` is true for a log read without summary; ``problem`` then says why.
    """

    path: Path
    profile: str
    library: str
    topics: Mapping[str, TopicInfo]
    start_ns: int | None
    end_ns: int | None
    chunk_count: int
    compression: tuple[str, ...]
    metadata: RunMetadata | None
    outcome: Outcome | None
    interrupted: bool
    attachments: tuple[AttachmentInfo, ...]
    incomplete: bool
    problem: str | None

    @property
    def tick_count(self) -> int:
        info = self.topics.get(schema.TICK)
        return info.count if info is not None else 0

    @property
    def duration_s(self) -> float:
        """Seconds from the first to the last tick (0.0 with fewer than two)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    def rate_hz(self, topic: str) -> float | None:
        """Mean rate of ``topic``: ``(count - 1) / duration``; ``None`` if undefined."""
        info = self.topics.get(topic)
        if info is None or info.count < 2 or self.duration_s <= 0.0:
            return None
        return (info.count - 1) / self.duration_s


@dataclass(frozen=True, slots=True)
class FsmRun:
    """One stretch of ticks in which a state machine stayed in one state, ``[from_ns, to_ns]``."""

    machine: str
    state: str
    from_ns: int
    to_ns: int


@dataclass(frozen=True, slots=True)
class Timeline:
    """The FSM states as runs and the simulator events of a log, in tick order."""

    fsm: tuple[FsmRun, ...]
    events: tuple[SimEvent, ...]


class _Scan:
    """The result of walking a file without summary: everything up to the first bad record."""

    def __init__(self) -> None:
        self.header: Header | None = None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.metadata: list[Metadata] = []
        self.attachments: list[Attachment] = []
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.chunk_count = 0
        self.problem: str | None = None


class _Raw(NamedTuple):
    """One message as stored: topic, log time, sequence and CDR bytes."""

    topic: str
    log_time: int
    sequence: int
    data: bytes | memoryview


def _chunks_in_time_order(summary: Summary) -> bool:
    """True if, in file order, every chunk ends before (or when) the next one starts."""
    indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    return all(a.message_end_time <= b.message_start_time for a, b in itertools.pairwise(indexes))


_MESSAGE_HEAD: Final = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish
_RECORD_HEAD: Final = struct.Struct("<BQ")
_OP_MESSAGE: Final = 0x05


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "zstd":
        data: bytes = zstandard.decompress(chunk.data, chunk.uncompressed_size)
        return data
    if chunk.compression == "lz4":
        return bytes(lz4.frame.decompress(chunk.data))
    if chunk.compression:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    return bytes(chunk.data)


def _chunked_messages(
    stream: IO[bytes],
    summary: Summary,
    wanted: frozenset[str] | None,
    start_ns: int | None,
    end_ns: int | None,
) -> Iterator[_Raw]:
    """Walk the chunks in file order (= log-time order, checked by the caller) through the index.

    Records inside a chunk are framed as opcode (u8), length (u64), body (MCAP spec, "Records");
    a Message body is channel id (u16), sequence (u32), log time, publish time (u64), data.
    """
    topics = {cid: ch.topic for cid, ch in summary.channels.items()}
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        if start_ns is not None and index.message_end_time < start_ns:
            continue
        if end_ns is not None and index.message_start_time >= end_ns:
            break
        if wanted is not None and not any(
            topics.get(cid) in wanted for cid in index.message_index_offsets
        ):
            continue
        stream.seek(index.chunk_start_offset + 1 + 8)
        chunk = Chunk.read(ReadDataStream(stream))
        data = _decompress(chunk)
        if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            raise McapError(f"chunk at byte {index.chunk_start_offset} fails its CRC check")
        view = memoryview(data)
        offset, size = 0, len(data)
        while offset < size:
            opcode, length = _RECORD_HEAD.unpack_from(data, offset)
            body = offset + _RECORD_HEAD.size
            if opcode == _OP_MESSAGE:
                _, _, channel_id, sequence, log_time, _ = _MESSAGE_HEAD.unpack_from(data, offset)
                topic = topics[channel_id]
                if (
                    (wanted is None or topic in wanted)
                    and (start_ns is None or log_time >= start_ns)
                    and (end_ns is None or log_time < end_ns)
                ):
                    yield _Raw(topic, log_time, sequence, view[body + 22 : body + length])
            offset = body + length


def _walked_messages(
    stream: IO[bytes], wanted: frozenset[str] | None, start_ns: int | None, end_ns: int | None
) -> Iterator[_Raw]:
    """File order through every record, stopping quietly where :meth:`LogReader._walk` stopped."""
    channels: dict[int, Channel] = {}
    with contextlib.suppress(*_READ_ERRORS):
        for record in StreamReader(stream, emit_chunks=False).records:
            if isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                topic = channels[record.channel_id].topic
                if wanted is not None and topic not in wanted:
                    continue
                if start_ns is not None and record.log_time < start_ns:
                    continue
                if end_ns is not None and record.log_time >= end_ns:
                    continue
                yield _Raw(topic, record.log_time, record.sequence, record.data)
            elif isinstance(record, Footer):
                break


class LogReader:
    """Reads a pico log (or any ``ros2`` MCAP, for its summary). Use as a context manager or call
    :meth:`close`.

    Raises :class:`LogError` for a missing, empty, non-MCAP or unrecoverable file.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            what = "is a directory, not a log file" if self.path.is_dir() else "no such file"
            raise LogError(f"{self.path}: {what}")
        try:
            self._file: IO[bytes] = open(self.path, "rb")  # noqa: SIM115 (closed in close())
        except OSError as err:
            raise LogError(f"{self.path}: cannot open: {err.strerror}") from err
        try:
            self._open()
        except BaseException:
            self._file.close()
            raise

    def _error(self, what: str, err: BaseException | None = None) -> LogError:
        detail = f" ({_describe(err)})" if err is not None else ""
        return LogError(f"{self.path}: {what}{detail}")

    def _open(self) -> None:
        head = self._file.read(len(_MAGIC))
        if not head:
            raise self._error("empty file, not an MCAP log")
        if head != _MAGIC:
            raise self._error("not an MCAP file (bad magic)")
        self._mcap: SeekingReader | None = None
        self._mcap_summary: Summary | None = None
        self._scan: _Scan | None = None
        problem: str | None = None
        try:
            self._file.seek(0)
            reader = SeekingReader(self._file)
            summary = reader.get_summary()
            if summary is None:
                problem = "has no summary section"
            else:
                self._mcap, self._mcap_summary = reader, summary
                self._file.seek(0)
                self._header = reader.get_header()
        except _READ_ERRORS as err:
            problem = f"is truncated or its summary is damaged ({_describe(err)})"
        if self._mcap is None:
            self._scan = self._walk(problem or "has no summary section")
            if self._scan.header is None:
                raise self._error(f"{self._scan.problem}; nothing recoverable")
            self._header = self._scan.header
        self._summary = self._build_summary()

    # -- reading records ------------------------------------------------------------------------

    def _walk(self, problem: str) -> _Scan:
        """Walk the file front to back, recording everything up to the first bad record."""
        scan = _Scan()
        scan.problem = problem
        self._file.seek(0)
        try:
            for record in StreamReader(self._file, emit_chunks=False).records:
                if isinstance(record, Header):
                    scan.header = record
                elif isinstance(record, Schema):
                    scan.schemas[record.id] = record
                elif isinstance(record, Channel):
                    scan.channels[record.id] = record
                elif isinstance(record, Message):
                    scan.counts[record.channel_id] = scan.counts.get(record.channel_id, 0) + 1
                    if scan.start_ns is None:
                        scan.start_ns = record.log_time
                    scan.end_ns = record.log_time
                elif isinstance(record, Metadata):
                    scan.metadata.append(record)
                elif isinstance(record, Attachment):
                    scan.attachments.append(record)
                elif isinstance(record, Footer):
                    break
        except _READ_ERRORS as err:
            scan.problem = f"{problem}; stopped at byte {self._tell()} ({_describe(err)})"
        return scan

    def _tell(self) -> int:
        try:
            return self._file.tell()
        except (OSError, ValueError):
            return -1

    def _raw_messages(
        self, topics: Iterable[str] | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[_Raw]:
        """The messages with ``start_ns <= log_time < end_ns``, in log-time order."""
        wanted = None if topics is None else frozenset(topics)
        # A handle of its own, so that iterations and other calls do not move each other's place.
        with open(self.path, "rb") as stream:
            if self._mcap_summary is None:
                yield from _walked_messages(stream, wanted, start_ns, end_ns)
                return
            try:
                if _chunks_in_time_order(self._mcap_summary):
                    yield from _chunked_messages(
                        stream, self._mcap_summary, wanted, start_ns, end_ns
                    )
                else:
                    for _, channel, message in SeekingReader(stream).iter_messages(
                        topics=None if wanted is None else sorted(wanted),
                        log_time_order=True,
                        starting_at=start_ns,
                        ending_before=end_ns,
                    ):
                        yield _Raw(channel.topic, message.log_time, message.sequence, message.data)
            except _READ_ERRORS as err:
                raise self._error(f"corrupt data near byte {stream.tell()}", err) from err

    # -- summary --------------------------------------------------------------------------------

    def _build_summary(self) -> LogSummary:
        topics: dict[str, TopicInfo] = {}
        metadata_records: list[Metadata]
        if self._mcap is not None:
            summary = self._mcap_summary
            assert summary is not None
            counts = summary.statistics.channel_message_counts if summary.statistics else {}
            schemas, channels = summary.schemas, summary.channels
            stats = summary.statistics
            start = stats.message_start_time if stats and stats.message_count else None
            end = stats.message_end_time if stats and stats.message_count else None
            chunk_count = len(summary.chunk_indexes)
            compression = tuple(sorted({c.compression or "none" for c in summary.chunk_indexes}))
            attachments = tuple(
                AttachmentInfo(a.name, a.media_type, a.data_size)
                for a in summary.attachment_indexes
            )
            try:
                metadata_records = list(self._mcap.iter_metadata())
            except _READ_ERRORS as err:
                raise self._error("cannot read its metadata records", err) from err
            incomplete, problem = False, None
        else:
            scan = self._scan
            assert scan is not None
            counts, schemas, channels = scan.counts, scan.schemas, scan.channels
            start, end = scan.start_ns, scan.end_ns
            chunk_count, compression = 0, ()
            attachments = tuple(
                AttachmentInfo(a.name, a.media_type, len(a.data)) for a in scan.attachments
            )
            metadata_records = scan.metadata
            incomplete, problem = True, scan.problem
        for channel_id, channel in sorted(channels.items()):
            schema_record = schemas.get(channel.schema_id)
            msgtype = schema_record.name if schema_record is not None else ""
            previous = topics.get(channel.topic)
            count = counts.get(channel_id, 0) + (previous.count if previous else 0)
            topics[channel.topic] = TopicInfo(channel.topic, msgtype, count)
        run: RunMetadata | None = None
        outcome: Outcome | None = None
        interrupted = False
        for record in metadata_records:
            if record.name == RUN_RECORD:
                run = RunMetadata.from_record(record.metadata)
            elif record.name == OUTCOME_RECORD:
                outcome, interrupted = outcome_from_record(record.metadata)
        tick_topic = topics.get(schema.TICK)
        if tick_topic is None or tick_topic.count == 0:
            start = end = None
        return LogSummary(
            path=self.path,
            profile=self._header.profile,
            library=self._header.library,
            topics=MappingProxyType(topics),
            start_ns=start,
            end_ns=end,
            chunk_count=chunk_count,
            compression=compression,
            metadata=run,
            outcome=outcome,
            interrupted=interrupted,
            attachments=attachments,
            incomplete=incomplete,
            problem=problem,
        )

    # -- public API -----------------------------------------------------------------------------

    @property
    def incomplete(self) -> bool:
        """True if the log has no summary (cut short) and was read up to its last whole chunk."""
        return self._summary.incomplete

    def summary(self) -> LogSummary:
        return self._summary

    def metadata(self) -> RunMetadata:
        """The ``pico_run`` record; raises :class:`LogError` if the log has none."""
        if self._summary.metadata is None:
            raise self._error(f"has no {RUN_RECORD!r} metadata record (not a pico log?)")
        return self._summary.metadata

    def attachments(self) -> dict[str, bytes]:
        """All attachments, name -> bytes."""
        if self._scan is not None:
            return {a.name: bytes(a.data) for a in self._scan.attachments}
        assert self._mcap is not None
        try:
            return {a.name: bytes(a.data) for a in self._mcap.iter_attachments()}
        except _READ_ERRORS as err:
            raise self._error("cannot read its attachments", err) from err

    def attachment(self, name: str) -> bytes:
        """One attachment's bytes; raises :class:`LogError` naming it if it is missing."""
        found = self.attachments()
        if name not in found:
            have = ", ".join(sorted(found)) or "none"
            raise self._error(f"has no attachment {name!r} (attachments: {have})")
        return found[name]

    def require(self, topics: Iterable[str] = (), attachments: Iterable[str] = ()) -> None:
        """Raise :class:`LogError` naming the first required topic or attachment that is missing."""
        for topic in topics:
            if topic not in self._summary.topics:
                have = ", ".join(sorted(self._summary.topics)) or "none"
                raise self._error(f"has no topic {topic} (topics: {have})")
        names = {a.name for a in self._summary.attachments}
        for name in attachments:
            if name not in names:
                have = ", ".join(sorted(names)) or "none"
                raise self._error(f"has no attachment {name!r} (attachments: {have})")

    def _check_types(self) -> None:
        if not (self.incomplete and not self._summary.topics):
            # (a log cut before its first chunk has no ticks, which is not a type error)
            self.require(topics=[schema.TICK])
        for topic, info in self._summary.topics.items():
            expected = schema.TOPIC_TYPES.get(topic)
            if expected is not None and info.msgtype != expected:
                raise self._error(f"topic {topic} has type {info.msgtype!r}, expected {expected!r}")

    def ticks(self, start_ns: int | None = None, end_ns: int | None = None) -> Iterator[TickRecord]:
        """The ticks with ``start_ns <= t_ns < end_ns``, in order, one at a time."""
        self._check_types()
        group: list[tuple[str, bytes | memoryview]] = []
        key: tuple[int, int] | None = None
        for raw in self._raw_messages(None, start_ns, end_ns):
            message_key = (raw.log_time, raw.sequence)
            if message_key != key and group:
                yield self._decode(group, key)
                group = []
            key = message_key
            group.append((raw.topic, raw.data))
        if group:
            yield self._decode(group, key)

    def _decode(self, group: list[tuple[str, bytes | memoryview]], key: Any) -> TickRecord:
        try:
            return decode_group(group)
        except LogError as err:
            raise self._error(f"tick at {key[0]} ns: {err}") from err
        except _READ_ERRORS as err:
            raise self._error(f"undecodable message in tick at {key[0]} ns", err) from err

    def _decode_topic(
        self, topic: str, decode: Callable[[bytes | memoryview], Any]
    ) -> Iterator[tuple[int, Any]]:
        for raw in self._raw_messages([topic], None, None):
            try:
                yield raw.log_time, decode(raw.data)
            except _READ_ERRORS as err:
                raise self._error(f"undecodable {topic} message", err) from err

    def timeline(self) -> Timeline:
        """FSM runs (``to_ns`` of the last one is the last tick) and simulator events."""
        runs: list[FsmRun] = []
        events: list[SimEvent] = []
        if schema.FSM in self._summary.topics:
            current: tuple[str, str, int] | None = None
            for t_ns, fsm in self._decode_topic(schema.FSM, decode_fsm):
                if current is None or (fsm.machine, fsm.state) != current[:2]:
                    if current is not None:
                        runs.append(FsmRun(current[0], current[1], current[2], t_ns))
                    current = (fsm.machine, fsm.state, t_ns)
            if current is not None:
                end = self._summary.end_ns if self._summary.end_ns is not None else current[2]
                runs.append(FsmRun(current[0], current[1], current[2], max(end, current[2])))
        if schema.EVENTS in self._summary.topics:
            events = [event for _, event in self._decode_topic(schema.EVENTS, decode_event)]
        return Timeline(tuple(runs), tuple(events))

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
