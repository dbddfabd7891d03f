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
OS as soon as it is written. At 20 Hz with a 1000-beam scan per tick a second is about 100 KiB
(scan 4.1 kB, odometry 0.7 kB, the rest well under 1 kB); a 30 Hz scan stream would be about
150 KiB/s, so ``chunk_size`` = 256 KiB only matters when debug geometry (particles) is logged. A
crash therefore loses at most about one second of run, and no tick is ever split between two
chunks.

The file is written by :class:`~pico_replay.log.mcap_writer.McapWriter` rather than
``mcap.writer.Writer``, whose per-message cost alone was about four times the writer's budget of
a tenth of a stack step (see there and ``bench/log.py``). A child process compresses and writes
each finished chunk while the next ticks come in; the bytes do not depend on its timing, and its
failure is raised here as a :class:`~pico_replay.errors.LogError` at the next chunk or at close.
Ticks are encoded in batches, at most ``_BATCH_TICKS`` and never past a one-second cut (see
:meth:`LogWriter._encode_pending`), so what a crash loses is still the open chunk.

Crash safety versus atomic writes. The log is written to ``<name>.part`` next to the target and
renamed onto it (``os.replace``, atomic within a directory) when it is closed, so a complete log
never replaces an existing file halfway and a finished ``<name>`` is always complete. A recording
that is killed (SIGKILL, power loss) leaves ``<name>.part``: a valid MCAP prefix without summary,
which :class:`~pico_replay.log.reader.LogReader` (and ``pico info``) reads up to its last complete
chunk and reports as incomplete. A recording whose driver raises is finished properly but also
left at ``<name>.part``, for inspection. A write that fails (a full disk, an I/O error) cannot be
finished: its ``.part`` is removed and the failure raised as an
:class:`~pico_replay.errors.LogWriteError` naming the log. An existing ``<name>`` or
``<name>.part`` is never overwritten unless ``force`` is given.

One writer per log. The ``.part`` is created exclusively (``O_EXCL``) and locked (``flock``)
until it has been renamed onto its final name, so a second writer of the same log, even with
``force``, fails with "another process is writing" instead of writing into the first one's file;
``force`` replaces only a ``.part`` nobody holds (one left by a killed recording).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from collections.abc import Mapping
from enum import StrEnum
from pathlib import Path
from types import TracebackType
from typing import IO, Final, NoReturn

from mcap.well_known import MessageEncoding, Profile, SchemaEncoding

from pico_replay import __version__
from pico_replay.errors import LogError, LogWriteError, OutputError, OutputExistsError
from pico_replay.log import schema
from pico_replay.log.codec import Channel, TickPacker
from pico_replay.log.mcap_writer import McapWriter
from pico_replay.log.metadata import (
    OUTCOME_RECORD,
    RUN_RECORD,
    RunMetadata,
    derive_outcome,
    outcome_to_record,
)
from pico_replay.run.records import Outcome, SimEvent, TickRecord
from pico_stack.frames import Tick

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
#: Most ticks kept for encoding in one batch (at 20 Hz the one-second cut comes first).
_BATCH_TICKS: Final = 32


class Compression(StrEnum):
    """Chunk compression of a log."""

    none = "none"
    lz4 = "lz4"
    zstd = "zstd"


#: The MCAP chunk compression names.
_MCAP_COMPRESSION: Final = {
    Compression.none: "",
    Compression.lz4: "lz4",
    Compression.zstd: "zstd",
}


def part_path(path: Path) -> Path:
    """Where the log for ``path`` is written until it is closed: ``<name>.part`` beside it."""
    return path.with_name(path.name + ".part")


def _open_part(part: Path, force: bool) -> IO[bytes]:
    """Create ``part`` exclusively (or, with ``force``, take over one nobody holds) and lock it.

    Raises :class:`OutputExistsError` for an existing part without ``force`` and
    :class:`OutputError` when another process holds it or it cannot be created."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    try:
        try:
            fd = os.open(part, flags, 0o666)
        except FileExistsError:
            if not force:
                raise OutputExistsError(
                    f"{part}: exists already: another process is writing it, or a recording "
                    "was killed (use --force to overwrite)"
                ) from None
            fd = os.open(part, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError as err:
        raise OutputError(f"{part}: cannot create: {err.strerror or err}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        os.close(fd)
        if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise OutputError(f"another process is writing {part}") from None
        raise OutputError(f"{part}: cannot lock: {err.strerror or err}") from None
    os.ftruncate(fd, 0)  # (a stale part taken over with force)
    return os.fdopen(fd, "wb", buffering=0)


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
        if self.path.exists() and not force:
            raise OutputExistsError(f"{self.path}: exists already (use --force to overwrite)")
        self.metadata = metadata
        self._chunk_size = chunk_size
        self._flush_interval_ns = flush_interval_ns
        # Unbuffered: the MCAP writer writes whole records to the file descriptor.
        self._file: IO[bytes] = _open_part(self.part, force)
        try:
            self._writer = McapWriter(
                self._file,
                profile=Profile.ROS2,
                library=f"pico-replay {__version__}",
                compression=_MCAP_COMPRESSION[compression],
            )
        except BaseException:
            self._file.close()
            self.part.unlink(missing_ok=True)
            raise
        try:
            self._writer.add_metadata(RUN_RECORD, metadata.to_record())
            for name, data in sorted((attachments or {}).items()):
                self._writer.add_attachment(name, _media_type(name), data)
        except BaseException as err:
            self._writer.abandon()
            self._file.close()
            self.part.unlink(missing_ok=True)
            if isinstance(err, OSError | LogError):
                raise self._write_failed(err) from err
            raise
        self._schemas: dict[str, int] = {}
        self._packer = TickPacker(self._add_channel)
        self._last_index = -1  # of the last tick written (none yet: -1, and ticks start at 0)
        self._first_ns: int | None = None
        self._last_ns = -1
        self._flushed_ns: int | None = None
        self._pending: list[TickRecord] = []  # written, not yet encoded (see _encode_pending)
        self._events: list[SimEvent] = []
        self.tick_count = 0
        #: The outcome stored at close (given or derived); ``None`` before close or without one.
        self.outcome: Outcome | None = None
        self._closed = False

    def _add_channel(self, topic: str) -> Channel:
        """Register the channel of ``topic`` (and its schema) on first use."""
        msgtype = schema.TOPIC_TYPES[topic]
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = self._writer.add_schema(
                msgtype, SchemaEncoding.ROS2, schema.msgdef(msgtype).encode()
            )
            self._schemas[msgtype] = schema_id
        channel_id = self._writer.add_channel(
            topic, MessageEncoding.CDR, schema_id, {"offered_qos_profiles": ""}
        )
        return channel_id, self._writer.entries(channel_id)

    def write_tick(self, record: TickRecord) -> None:
        """Append one tick (its inputs, command, trace, ground truth and events).

        Raises ``ValueError`` for a tick out of order, before anything of it is written.
        """
        if self._closed:
            raise ValueError(f"{self.path}: write_tick after close")
        tick = record.tick
        index, t_ns = tick.index, tick.t_ns
        if t_ns <= self._last_ns or index <= self._last_index:
            self._out_of_order(tick)
        self._pending.append(record)
        if record.events:
            self._events.extend(record.events)
        self._last_index, self._last_ns = index, t_ns
        if self._flushed_ns is None:
            self._first_ns = self._flushed_ns = t_ns
        self.tick_count += 1
        # _flushed_ns is only moved on by _encode_pending, so it may lag behind a cut the size
        # rule made there: then this fires early, never late, and the time rule stays exact.
        if t_ns - self._flushed_ns >= self._flush_interval_ns or len(self._pending) >= _BATCH_TICKS:
            try:
                self._encode_pending()
            except (OSError, LogError) as err:
                self._abort()
                raise self._write_failed(err) from err

    def _write_failed(self, err: OSError | LogError) -> LogWriteError:
        """A failed write as one error naming the log (its ``.part`` is gone already)."""
        why = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        return LogWriteError(f"{self.path}: writing the log failed: {why}")

    def _abort(self) -> None:
        """Stop at once after a failed write: stop the child, close and remove the part."""
        self._closed = True
        with contextlib.suppress(Exception):
            self._writer.abandon()
        with contextlib.suppress(OSError):
            self._file.close()
        self.part.unlink(missing_ok=True)

    def _out_of_order(self, tick: Tick) -> NoReturn:
        if self.tick_count and tick.index <= self._last_index:
            raise ValueError(f"tick index {tick.index} does not follow {self._last_index}")
        if tick.t_ns < 0:
            raise ValueError(f"tick {tick.index} at {tick.t_ns} ns: MCAP times are unsigned")
        if self.tick_count:
            raise ValueError(f"tick {tick.index} at {tick.t_ns} ns is not after {self._last_ns} ns")
        raise ValueError(f"tick index {tick.index}: ticks are numbered from 0")

    def _encode_pending(self) -> None:
        """Encode and add the pending ticks, cutting chunks as if each had been added at once.

        Ticks are encoded in batches rather than one per :meth:`write_tick`: interleaved with a
        stack step, the writer's code and data are cold every tick and it ran at half the speed
        it has in a batch (bench/log.py). The chunks and bytes are the same; only a chunk cut by
        its size goes to the file up to a batch later.
        """
        pending, self._pending = self._pending, []
        writer, pack = self._writer, self._packer.pack
        chunk_size, interval = self._chunk_size, self._flush_interval_ns
        flushed_ns = self._flushed_ns
        assert flushed_ns is not None
        chunk = writer.chunk
        for record in pending:
            t_ns = record.tick.t_ns
            pack(record, t_ns, chunk)
            if len(chunk) >= chunk_size or t_ns - flushed_ns >= interval:
                writer.end_chunk()
                chunk, flushed_ns = writer.chunk, t_ns
        self._flushed_ns = flushed_ns

    def close(self, outcome: Outcome | None = None, *, interrupted: bool = False) -> Path:
        """Finish the log and move it onto its final name; returns that path.

        ``outcome`` defaults to one derived from the events written (simulated runs only).
        """
        try:
            self._finish(outcome, interrupted=interrupted, rename=True)
        except (OSError, LogError) as err:
            self.part.unlink(missing_ok=True)
            raise self._write_failed(err) from err
        return self.path

    def discard(self) -> None:
        """Close the log and delete it (for a conversion or replay that failed half way)."""
        try:
            if not self._closed:
                self._abort()
        finally:
            self.part.unlink(missing_ok=True)

    def _finish(self, outcome: Outcome | None, *, interrupted: bool, rename: bool = False) -> None:
        """Finish the file; with ``rename`` move it onto its final name while it is still
        locked, so no other writer can take the part over in between."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._pending:
                self._encode_pending()
            self._writer.end_chunk()
            if outcome is None and self.metadata.source.value == "sim" and self.tick_count:
                assert self._first_ns is not None
                outcome = derive_outcome(
                    self._events, self.metadata.mission, self._first_ns, self._last_ns
                )
            self.outcome = outcome
            if outcome is not None:
                self._writer.add_metadata(
                    OUTCOME_RECORD, outcome_to_record(outcome, interrupted=interrupted)
                )
            self._writer.finish()
            os.fsync(self._file.fileno())
            if rename:
                os.replace(self.part, self.path)
        finally:
            self._writer.abandon()  # (no-op after finish) never leave the child running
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
        elif isinstance(exc, OSError | LogError | OutputError):
            self.discard()  # a failed write cannot be finished (see module doc)
        else:
            # Keep what was recorded, finished and readable, at the .part name (see module doc).
            try:
                self._finish(None, interrupted=True)
            except (OSError, LogError):
                self.part.unlink(missing_ok=True)
