"""Read pico logs: summary, metadata, attachments and the ticks, streaming; and know whether
what was read is the whole log.

An intact log is read through its MCAP summary and chunk index (``mcap.reader.SeekingReader``);
time ranges select chunks through the index. A tick is the group of messages sharing one
``sequence`` (see :mod:`pico_replay.log.writer`); the writer cuts chunks between ticks in time
order, so when the index shows chunks that do not overlap in time the file order *is* the
log-time order and messages are read in it (no merge heap); otherwise ``log_time_order=True``
merges them. Memory is bounded by one chunk, independent of log length.

Completeness (:attr:`LogReader.incomplete_reason`) is known in two steps. On open, from the file's
structure (:mod:`pico_replay.log.integrity`): a footer and closing magic, a summary that passes
its CRC (``summary_crc``) and whose statistics agree with its indexes; a log that fails any of
these (a killed recording's ``.part``, a file cut short, a damaged summary) is read by walking its
records front to back up to the first one that is cut or unreadable, which gives back every
complete chunk. A log written from an incomplete one says so in its metadata
(``source_incomplete``) and is incomplete too. While reading, from the data: tick indices
must be contiguous (a missing tick is a gap, not a shorter run), and a whole pass must see as many
messages as the statistics count. An incomplete log raises :class:`IncompleteLogError` (exit code
3) where it is found, unless the reader was opened with ``allow_incomplete=True``; then the reason
is kept for the outputs to report. Corrupt input of any kind (mcap errors, ``struct.error`` from
short reads, zstd/lz4 errors, undecodable messages) becomes one :class:`LogError` line naming the
file and the problem.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import IO, Any, Final

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Chunk, Metadata
from mcap.summary import Summary

from pico_replay.errors import IncompleteLogError, LogError
from pico_replay.log import schema
from pico_replay.log.codec import decode_event, decode_fsm, decode_group, undecodable_topic
from pico_replay.log.integrity import (
    MAGIC,
    MESSAGE_HEAD,
    OP_ATTACHMENT,
    OP_CHUNK,
    OP_MESSAGE,
    READ_ERRORS,
    RECORD_HEAD,
    Raw,
    Walk,
    decompress,
    describe,
    read_attachment,
    read_tail,
    record_name,
    statistics_problem,
    summary_problem,
)
from pico_replay.log.metadata import (
    OUTCOME_RECORD,
    RUN_RECORD,
    SOURCE_INCOMPLETE,
    RunMetadata,
    outcome_from_record,
)
from pico_replay.run.records import Outcome, SimEvent, TickRecord

__all__ = [
    "AttachmentInfo",
    "FsmRun",
    "IncompleteLogError",
    "LogReader",
    "LogSummary",
    "Timeline",
    "TopicInfo",
]

_NO_TICK: Final = -1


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
    ``incomplete`` is true for a log known on open to be incomplete (no usable summary, or made
    from an incomplete log); ``problem`` then says why. A gap found later, while reading ticks,
    is in :attr:`LogReader.incomplete_reason`.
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


def _chunks_in_time_order(summary: Summary) -> bool:
    """True if, in file order, every chunk ends before (or when) the next one starts."""
    indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    return all(a.message_end_time <= b.message_start_time for a, b in itertools.pairwise(indexes))


def _chunked_messages(
    stream: IO[bytes],
    summary: Summary,
    wanted: frozenset[str] | None,
    start_ns: int | None,
    end_ns: int | None,
) -> Iterator[Raw]:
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
        stream.seek(index.chunk_start_offset)
        opcode, _ = RECORD_HEAD.unpack(stream.read(RECORD_HEAD.size))
        if opcode != OP_CHUNK:
            raise McapError(f"the chunk index points to a {record_name(opcode)} record")
        data = decompress(Chunk.read(ReadDataStream(stream)))
        view = memoryview(data)
        offset, size = 0, len(data)
        while offset < size:
            opcode, length = RECORD_HEAD.unpack_from(data, offset)
            body = offset + RECORD_HEAD.size
            if opcode == OP_MESSAGE:
                _, _, channel_id, sequence, log_time, _ = MESSAGE_HEAD.unpack_from(data, offset)
                topic = topics[channel_id]
                if (
                    (wanted is None or topic in wanted)
                    and (start_ns is None or log_time >= start_ns)
                    and (end_ns is None or log_time < end_ns)
                ):
                    yield Raw(topic, log_time, sequence, view[body + 22 : body + length])
            offset = body + length
        if offset != size:
            raise McapError("the last record of a chunk runs past its end")


class LogReader:
    """Reads a pico log (or any ``ros2`` MCAP, for its summary). Use as a context manager or call
    :meth:`close`.

    Raises :class:`LogError` for a missing, empty, non-MCAP or unrecoverable file, and
    :class:`IncompleteLogError` for an incomplete one unless ``allow_incomplete`` (see the module
    docstring); :attr:`incomplete_reason` then says what is missing.
    """

    def __init__(self, path: Path, *, allow_incomplete: bool = False) -> None:
        self.path = Path(path)
        self.allow_incomplete = allow_incomplete
        if not self.path.is_file():
            what = "is a directory, not a log file" if self.path.is_dir() else "no such file"
            raise LogError(f"{self.path}: {what}")
        try:
            self._file: IO[bytes] = open(self.path, "rb")  # noqa: SIM115 (closed in close())
        except OSError as err:
            raise LogError(f"{self.path}: cannot open: {err.strerror}") from err
        self._reason: str | None = None
        try:
            self._open()
        except BaseException:
            self._file.close()
            raise

    def _error(self, what: str, err: BaseException | None = None) -> LogError:
        detail = f" ({describe(err)})" if err is not None else ""
        return LogError(f"{self.path}: {what}{detail}")

    def _incomplete(self, reason: str) -> None:
        """Note that the log is incomplete; raise unless incomplete logs are allowed."""
        if self._reason is None:
            self._reason = reason
        if not self.allow_incomplete:
            raise IncompleteLogError(f"{self.path}: incomplete: {reason}")

    def _open(self) -> None:
        head = self._file.read(len(MAGIC))
        if not head:
            raise self._error("empty file, not an MCAP log")
        if head != MAGIC:
            raise self._error("not an MCAP file (bad magic)")
        size = os.fstat(self._file.fileno()).st_size
        self._mcap: SeekingReader | None = None
        self._mcap_summary: Summary | None = None
        self._walk: Walk | None = None
        problem: str | None = None
        tail = read_tail(self._file, size)
        if tail is not None and tail.summary_start:
            problem = summary_problem(self._file, tail)
            if problem is None:
                try:
                    self._file.seek(0)
                    reader = SeekingReader(self._file)
                    summary = reader.get_summary()
                    self._file.seek(0)
                    self._header = reader.get_header()
                except READ_ERRORS as err:
                    problem = f"its summary section is unreadable ({describe(err)})"
                else:
                    assert summary is not None
                    problem = statistics_problem(summary, tail.summary_start)
                    if problem is None:
                        self._mcap, self._mcap_summary = reader, summary
        if self._mcap is None:
            walk = Walk.scan(self._file, size)
            if walk.header is None:
                why = problem or walk.problem or "has no header record"
                raise self._error(f"{why}; nothing recoverable")
            self._walk, self._header = walk, walk.header
            if walk.problem is not None:
                problem = f"{problem}; {walk.problem}" if problem else walk.problem
        self._summary = self._build_summary(problem)
        if problem is not None:
            self._incomplete(problem)
        meta = self._summary.metadata
        if meta is not None and SOURCE_INCOMPLETE in meta.extra:
            self._incomplete(f"made from an incomplete log ({meta.extra[SOURCE_INCOMPLETE]})")

    # -- reading records ------------------------------------------------------------------------

    def _raw_messages(
        self, topics: Iterable[str] | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[Raw]:
        """The messages with ``start_ns <= log_time < end_ns``, in log-time order."""
        wanted = None if topics is None else frozenset(topics)
        # A handle of its own, so that iterations and other calls do not move each other's place.
        with open(self.path, "rb") as stream:
            if self._walk is not None:
                yield from self._walk.messages(stream, wanted, start_ns, end_ns)
                return
            summary = self._mcap_summary
            assert summary is not None
            try:
                if _chunks_in_time_order(summary):
                    yield from _chunked_messages(stream, summary, wanted, start_ns, end_ns)
                else:
                    for _, channel, message in SeekingReader(
                        stream, validate_crcs=True
                    ).iter_messages(
                        topics=None if wanted is None else sorted(wanted),
                        log_time_order=True,
                        starting_at=start_ns,
                        ending_before=end_ns,
                    ):
                        yield Raw(channel.topic, message.log_time, message.sequence, message.data)
            except READ_ERRORS as err:
                raise self._error(f"corrupt data near byte {stream.tell()}", err) from err

    def _check_tick_count(self, seen: int) -> None:
        """After a whole pass: as many ticks as the summary counts (a per-tick, not per-message,
        check: what each tick holds is checked by decoding it, the per-channel message counts
        against the chunk indexes on open)."""
        expected = self._summary.tick_count
        if seen != expected:
            self._incomplete(f"holds {seen} ticks where its statistics count {expected}")

    # -- summary --------------------------------------------------------------------------------

    def _build_summary(self, problem: str | None) -> LogSummary:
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
            except READ_ERRORS as err:
                raise self._error("cannot read its metadata records", err) from err
        else:
            walk = self._walk
            assert walk is not None
            counts, schemas, channels = walk.counts, walk.schemas, walk.channels
            start, end = walk.start_ns, walk.end_ns
            chunk_count, compression = walk.chunk_count, ()
            attachments = tuple(
                AttachmentInfo(a.name, a.media_type, len(a.data)) for a in walk.attachments
            )
            metadata_records = walk.metadata
        for channel_id, channel in sorted(channels.items()):
            schema_record = schemas.get(channel.schema_id)
            msgtype = schema_record.name if schema_record is not None else ""
            previous = topics.get(channel.topic)
            count = counts.get(channel_id, 0) + (previous.count if previous else 0)
            topics[channel.topic] = TopicInfo(channel.topic, msgtype, count)
        run: RunMetadata | None = None
        outcome: Outcome | None = None
        interrupted = False
        try:
            for record in metadata_records:
                if record.name == RUN_RECORD:
                    run = RunMetadata.from_record(record.metadata)
                elif record.name == OUTCOME_RECORD:
                    outcome, interrupted = outcome_from_record(record.metadata)
        except LogError as err:
            raise self._error(str(err)) from err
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
            incomplete=problem is not None,
            problem=problem,
        )

    # -- public API -----------------------------------------------------------------------------

    @property
    def incomplete_reason(self) -> str | None:
        """Why the log is incomplete, as found so far (on open, or by reading a gap); ``None``
        while nothing is known to be missing. Only set when ``allow_incomplete`` (otherwise the
        reader raised :class:`IncompleteLogError` instead)."""
        return self._reason

    @property
    def incomplete(self) -> bool:
        """True if the log is known to be incomplete (see :attr:`incomplete_reason`)."""
        return self._reason is not None

    def summary(self) -> LogSummary:
        """What the log holds, as its summary (or walk) says; ``incomplete``/``problem`` there
        are what was known on open."""
        return self._summary

    def metadata(self) -> RunMetadata:
        """The ``pico_run`` record; raises :class:`LogError` if the log has none."""
        if self._summary.metadata is None:
            raise self._error(f"has no {RUN_RECORD!r} metadata record (not a pico log?)")
        return self._summary.metadata

    def attachments(self) -> dict[str, bytes]:
        """All attachments, name -> bytes (each checked against its CRC)."""
        if self._walk is not None:
            return {a.name: bytes(a.data) for a in self._walk.attachments}
        assert self._mcap_summary is not None
        found: dict[str, bytes] = {}
        try:
            for index in self._mcap_summary.attachment_indexes:
                self._file.seek(index.offset)
                opcode, length = RECORD_HEAD.unpack(self._file.read(RECORD_HEAD.size))
                if opcode != OP_ATTACHMENT:
                    raise McapError(f"its attachment index points to a {record_name(opcode)}")
                attachment = read_attachment(self._file.read(length))
                found[attachment.name] = bytes(attachment.data)
        except READ_ERRORS as err:
            raise self._error("cannot read its attachments", err) from err
        return found

    def attachment(self, name: str) -> bytes:
        """One attachment's bytes; raises :class:`LogError` naming it if it is missing."""
        found = self.attachments()
        if name not in found:
            have = ", ".join(sorted(found)) or "none"
            raise self._error(f"has no attachment {name!r} (attachments: {have})")
        return found[name]

    def require(self, topics: Iterable[str] = (), attachments: Iterable[str] = ()) -> None:
        """Raise :class:`LogError` naming the first required topic or attachment that is missing.

        A pico log (with ``pico_run`` metadata) without ticks is said to have none."""
        for topic in topics:
            if (
                topic == schema.TICK
                and self._summary.tick_count == 0
                and self._summary.metadata is not None
            ):
                why = "" if self.incomplete else " (the run ended before its first tick)"
                raise self._error(f"has no ticks{why}")
            if topic not in self._summary.topics:
                have = ", ".join(sorted(self._summary.topics)) or "none"
                raise self._error(f"has no topic {topic} (topics: {have})")
        names = {a.name for a in self._summary.attachments}
        for name in attachments:
            if name not in names:
                have = ", ".join(sorted(names)) or "none"
                raise self._error(f"has no attachment {name!r} (attachments: {have})")

    def _check_types(self) -> None:
        if not (self.incomplete and self._summary.tick_count == 0):
            # (an incomplete log cut before its first chunk has no ticks: it is incomplete, and
            # that has been said already)
            self.require(topics=[schema.TICK])
        for topic, info in self._summary.topics.items():
            expected = schema.TOPIC_TYPES.get(topic)
            if expected is not None and info.msgtype != expected:
                raise self._error(f"topic {topic} has type {info.msgtype!r}, expected {expected!r}")

    def _gap(self, last: int, index: int, t_ns: int) -> None:
        """Tick ``index`` follows tick ``last`` (not ``last + 1``): ticks are missing, or the log
        is out of order. Tick indices are the messages' ``sequence`` (the writer's contract)."""
        if index <= last:
            raise self._error(f"tick {index} at log time {t_ns} ns comes after tick {last}")
        missing = f"tick {last + 1}" if index == last + 2 else f"ticks {last + 1}-{index - 1}"
        self._incomplete(
            f"{missing} missing (tick {index} at log time {t_ns} ns follows tick {last})"
        )

    def ticks(self, start_ns: int | None = None, end_ns: int | None = None) -> Iterator[TickRecord]:
        """The ticks with ``start_ns <= t_ns < end_ns``, in order, one at a time.

        Raises :class:`IncompleteLogError` at a gap in the tick indices (unless allowed)."""
        self._check_types()
        group: list[tuple[str, bytes | memoryview]] = []
        key: tuple[int, int] = (0, 0)
        seen, last = 0, _NO_TICK
        for raw in self._raw_messages(None, start_ns, end_ns):
            message_key = (raw.log_time, raw.sequence)
            if message_key != key and group:
                if key[1] != last + 1 and seen:
                    self._gap(last, key[1], key[0])
                seen, last = seen + 1, key[1]
                yield self._decode(group, key)
                group = []
            key = message_key
            group.append((raw.topic, raw.data))
        if group:
            if key[1] != last + 1 and seen:
                self._gap(last, key[1], key[0])
            seen += 1
            yield self._decode(group, key)
        if start_ns is None and end_ns is None:
            self._check_tick_count(seen)

    def _decode(
        self, group: list[tuple[str, bytes | memoryview]], key: tuple[int, int]
    ) -> TickRecord:
        try:
            record = decode_group(group)
        except LogError as err:
            raise self._error(f"tick at log time {key[0]} ns: {err}") from err
        except Exception as err:  # data from a file: whatever a decoder raises on bad bytes
            topic = undecodable_topic(group) or "message group"
            raise self._error(f"undecodable {topic} message at log time {key[0]} ns", err) from err
        return record

    def timeline(self) -> Timeline:
        """FSM runs (``to_ns`` of the last one is the last tick) and simulator events, in one
        pass that also checks that the tick indices are contiguous (as :meth:`ticks` does)."""
        runs: list[FsmRun] = []
        events: list[SimEvent] = []
        current: tuple[str, str, int] | None = None
        wanted = [schema.TICK, schema.FSM, schema.EVENTS]
        decoders: dict[str, Callable[[bytes | memoryview], Any]] = {
            schema.FSM: decode_fsm,
            schema.EVENTS: decode_event,
        }
        seen, last = 0, _NO_TICK
        for raw in self._raw_messages([t for t in wanted if t in self._summary.topics], None, None):
            if raw.topic == schema.TICK:
                if raw.sequence != last + 1 and seen:
                    self._gap(last, raw.sequence, raw.log_time)
                seen, last = seen + 1, raw.sequence
                continue
            try:
                value = decoders[raw.topic](raw.data)
            except Exception as err:  # data from a file: whatever a decoder raises on bad bytes
                raise self._error(
                    f"undecodable {raw.topic} message at log time {raw.log_time} ns", err
                ) from err
            if raw.topic == schema.EVENTS:
                events.append(value)
                continue
            if current is None or (value.machine, value.state) != current[:2]:
                if current is not None:
                    runs.append(FsmRun(current[0], current[1], current[2], raw.log_time))
                current = (value.machine, value.state, raw.log_time)
        if current is not None:
            end = self._summary.end_ns if self._summary.end_ns is not None else current[2]
            runs.append(FsmRun(current[0], current[1], current[2], max(end, current[2])))
        self._check_tick_count(seen)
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
