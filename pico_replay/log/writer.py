"""Write a run, tick by tick, to one self-contained MCAP log.

Layout (MCAP spec, https://mcap.dev/spec): header with profile ``ros2``; the ``pico_run`` metadata
record and the attachments (map, waypoint graph, scenario: JSON given by the caller); then one
*group* of messages per tick, all with ``log_time = tick.t_ns`` and ``sequence = tick.index``; at
close the ``pico_outcome`` metadata record and the summary. Within a tick the messages follow
:data:`~pico_replay.log.schema.TOPIC_TYPES`, and channels are registered in first-use order, so
the total order ``(log_time, channel, sequence)`` of DESIGN.md is the file order. Sensor messages
keep their own stamp in the header and as ``publish_time`` (clamped at 0: MCAP times are
unsigned); ``log_time`` is when the stack consumed them, as a recorder's receive time would be.

Chunks, zstd by default, are cut only between ticks, after about one second of run
(``flush_interval_ns``) or ``chunk_size`` bytes, whichever comes first, and each is flushed to the
OS at once. At 20 Hz with a 1000-beam scan per tick a second is about 100 KiB (scan 4.1 kB, odometry
0.7 kB, the rest well under 1 kB); a 30 Hz scan stream would be about 150 KiB/s, so
``chunk_size`` = 256 KiB only matters when debug geometry (particles) is logged. A crash therefore
loses at most about one second of run, and no tick is ever split between two chunks.

Crash safety versus atomic writes. The log is written to ``<name>.part`` next to the target and
renamed onto it (``os.replace``, atomic within a directory) when it is closed, so a complete log
never replaces an existing file halfway and a finished ``<name>`` is always complete. A recording
that is killed (SIGKILL, power loss) leaves ``<name>.part``: a valid MCAP prefix without summary,
which :class:`~pico_replay.log.reader.LogReader` (and ``pico info``) reads up to its last complete
chunk and reports as incomplete. A recording whose driver raises is finished properly but also
left at ``<name>.part``, for inspection. An existing ``<name>`` or ``<name>.part`` is never
overwritten unless ``force`` is given.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from enum import StrEnum
from pathlib import Path
from types import TracebackType
from typing import IO, Final

from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, Writer

from pico_replay import __version__
from pico_replay.errors import OutputExistsError
from pico_replay.log import schema
from pico_replay.log.codec import encode_record
from pico_replay.log.metadata import (
    OUTCOME_RECORD,
    RUN_RECORD,
    RunMetadata,
    derive_outcome,
    outcome_to_record,
)
from pico_replay.run.records import Outcome, SimEvent, TickRecord

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_FLUSH_INTERVAL_NS",
    "Compression",
    "LogWriter",
    "part_path",
]

#: Upper bound of the uncompressed bytes of one chunk.
DEFAULT_CHUNK_SIZE: Final = 256 * 1024
#: Run time after which the open chunk is written out, bounding what a crash can lose.
DEFAULT_FLUSH_INTERVAL_NS: Final = 1_000_000_000

#: What the MCAP writer's own size trigger is set to: never, so chunks end only between ticks.
_NO_SIZE_TRIGGER: Final = 1 << 62
#: Per-message framing in a chunk: opcode, record length and the message record's fixed fields.
_MESSAGE_OVERHEAD: Final = 1 + 8 + 2 + 4 + 8 + 8


class Compression(StrEnum):
    """Chunk compression of a log."""

    none = "none"
    lz4 = "lz4"
    zstd = "zstd"


_MCAP_COMPRESSION: Final = {
    Compression.none: CompressionType.NONE,
    Compression.lz4: CompressionType.LZ4,
    Compression.zstd: CompressionType.ZSTD,
}


def part_path(path: Path) -> Path:
    """Where the log for ``path`` is written until it is closed: ``<name>.part`` beside it."""
    return path.with_name(path.name + ".part")


def _media_type(name: str) -> str:
    return "application/json" if name.endswith(".json") else "application/octet-stream"


class LogWriter:
    """Writes :class:`TickRecord` s to an MCAP log; use as a context manager.

    ``attachments`` maps a file name (e.g. ``"map.json"``) to its bytes. Ticks must come with
    strictly increasing index and time. Raises :class:`OutputExistsError` if ``path`` (or its
    ``.part``) exists and ``force`` is false.
    """

    def __init__(
        self,
        path: Path,
        *,
        metadata: RunMetadata,
        attachments: Mapping[str, bytes] | None = None,
        force: bool = False,
        compression: Compression = Compression.zstd,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval_ns: int = DEFAULT_FLUSH_INTERVAL_NS,
    ) -> None:
        self.path = Path(path)
        self.part = part_path(self.path)
        for existing in (self.path, self.part):
            if existing.exists() and not force:
                raise OutputExistsError(f"{existing}: exists already (use --force to overwrite)")
        self.metadata = metadata
        self._chunk_size = chunk_size
        self._flush_interval_ns = flush_interval_ns
        self._file: IO[bytes] = open(self.part, "wb")  # noqa: SIM115 (closed in close())
        self._writer = Writer(
            self._file,
            chunk_size=_NO_SIZE_TRIGGER,
            compression=_MCAP_COMPRESSION[compression],
        )
        self._writer.start(profile=Profile.ROS2, library=f"pico-replay {__version__}")
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._writer.add_metadata(RUN_RECORD, metadata.to_record())
        for name, data in sorted((attachments or {}).items()):
            self._writer.add_attachment(
                create_time=0, log_time=0, name=name, media_type=_media_type(name), data=data
            )
        self._writer.flush()  # type: ignore[no-untyped-call]
        self._last_index: int | None = None
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._flushed_ns: int | None = None
        self._pending_bytes = 0
        self._events: list[SimEvent] = []
        self.tick_count = 0
        #: The outcome stored at close (given or derived); ``None`` before close or without one.
        self.outcome: Outcome | None = None
        self._closed = False

    def _channel(self, topic: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            msgtype = schema.TOPIC_TYPES[topic]
            schema_id = self._schemas.get(msgtype)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=msgtype,
                    encoding=SchemaEncoding.ROS2,
                    data=schema.msgdef(msgtype).encode(),
                )
                self._schemas[msgtype] = schema_id
            channel = self._writer.register_channel(
                topic=topic,
                message_encoding=MessageEncoding.CDR,
                schema_id=schema_id,
                metadata={"offered_qos_profiles": ""},
            )
            self._channels[topic] = channel
        return channel

    def write_tick(self, record: TickRecord) -> None:
        """Append one tick (its inputs, command, trace, ground truth and events)."""
        if self._closed:
            raise ValueError(f"{self.path}: write_tick after close")
        tick = record.tick
        if self._last_index is not None and tick.index <= self._last_index:
            raise ValueError(f"tick index {tick.index} does not follow {self._last_index}")
        if tick.t_ns < 0:
            raise ValueError(f"tick {tick.index} at {tick.t_ns} ns: MCAP times are unsigned")
        if self._last_ns is not None and tick.t_ns <= self._last_ns:
            raise ValueError(f"tick {tick.index} at {tick.t_ns} ns is not after {self._last_ns} ns")
        messages = encode_record(record)
        for message in messages:
            self._writer.add_message(
                self._channel(message.topic),
                log_time=tick.t_ns,
                data=message.data,  # type: ignore[arg-type] # memoryview is accepted
                publish_time=max(message.publish_time, 0),  # unsigned; the header keeps it
                sequence=tick.index,
            )
            self._pending_bytes += len(message.data) + _MESSAGE_OVERHEAD
        self._events.extend(record.events)
        self._last_index, self._last_ns = tick.index, tick.t_ns
        if self._first_ns is None:
            self._first_ns = self._flushed_ns = tick.t_ns
        self.tick_count += 1
        assert self._flushed_ns is not None
        if (
            self._pending_bytes >= self._chunk_size
            or tick.t_ns - self._flushed_ns >= self._flush_interval_ns
        ):
            self._writer.flush()  # type: ignore[no-untyped-call]
            self._pending_bytes = 0
            self._flushed_ns = tick.t_ns

    def close(self, outcome: Outcome | None = None, *, interrupted: bool = False) -> Path:
        """Finish the log and move it onto its final name; returns that path.

        ``outcome`` defaults to one derived from the events written (simulated runs only).
        """
        self._finish(outcome, interrupted=interrupted)
        os.replace(self.part, self.path)
        return self.path

    def discard(self) -> None:
        """Close the log and delete it (for a conversion that failed half way)."""
        try:
            self._finish(None, interrupted=True)
        finally:
            self.part.unlink(missing_ok=True)

    def _finish(self, outcome: Outcome | None, *, interrupted: bool) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.flush()  # type: ignore[no-untyped-call]
            if outcome is None and self.metadata.source.value == "sim" and self.tick_count:
                assert self._first_ns is not None
                assert self._last_ns is not None
                outcome = derive_outcome(
                    self._events, self.metadata.mission, self._first_ns, self._last_ns
                )
            self.outcome = outcome
            if outcome is not None:
                self._writer.add_metadata(
                    OUTCOME_RECORD, outcome_to_record(outcome, interrupted=interrupted)
                )
            self._writer.finish()  # type: ignore[no-untyped-call]
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            if not self._closed:
                self.close()
        else:
            # Keep what was recorded, finished and readable, at the .part name (see module doc).
            self._finish(None, interrupted=True)
