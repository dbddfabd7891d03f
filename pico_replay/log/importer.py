"""Import a ROS bag (ROS 1 ``.bag``, ROS 2 bag directory with sqlite3 or MCAP storage, or a bare
``.mcap``) as a pico log, through ``rosbags.highlevel.AnyReader``.

The kind of recording is told by what is on disk and the topics by their types
(:mod:`pico_replay.log.bag_source`). The tick schedule is rebuilt from arrival order (the bag's
record time), the way ``emc::IO`` hands messages to a control loop (emc_system 82144ae
``src/communication.cpp``: only the newest message since the previous read, older ones dropped):

* by default one tick per laser message, at its arrival time, with the newest odometry that
  arrived since the previous tick (``None`` if none did);
* with ``rate_hz``, ticks every ``1/rate`` s from the first laser or odometry message, each with
  the newest scan and the newest odometry since the previous tick: scans that a newer one
  replaced before a tick are not written, and the result counts them.

The command of a tick is the newest velocity command that arrived before the next tick: what the
robot executed during that tick's interval (the last command is held; zero before the first).
Odometry is ``nav_msgs/Odometry`` or, without it, the ``odom`` → ``base_link`` (or
``base_footprint``) transform on ``/tf``; yaw is taken from the quaternion as emc_system does,
``atan2(2(wz + xy), 1 - 2(y² + z²))``. Tick times are made strictly increasing by moving a tick
that would share its predecessor's nanosecond one nanosecond later.

What a scan keeps: its stamp, ``angle_min``, ``angle_increment``, ``range_min``, ``range_max``
and every range as recorded (float32; inf, NaN and 0 for no return stay as they are), whatever
the beam count. What changes: the log's ``angle_max`` is ``angle_min + (N - 1) ·
angle_increment`` (the beams' own last angle; a recorded value that differs is reported),
``intensities`` are not kept, and ``frame_id``, ``time_increment``, ``scan_time`` and the
recorded ``angle_max`` of the first scan go to the log's metadata (``laser_*`` keys, "varies"
when later scans differ), with the odometry's frames (``odom_frame_id``,
``odom_child_frame_id``).
"""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np

from pico_replay.errors import LogError, OutputExistsError
from pico_replay.log import schema
from pico_replay.log.bag_source import (
    BASE_FRAMES,
    ODOM_FRAME,
    TF_TYPES,
    BagKind,
    Topics,
    bag_kind,
    choose_topics,
    topic_table,
)
from pico_replay.log.codec import ns_from_stamp, yaw_from_quaternion
from pico_replay.log.metadata import RunMetadata, Source
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.records import TickRecord
from pico_stack.frames import Command, LaserScan, Odometry, Tick, Trace

__all__ = ["ImportResult", "import_bag"]

_TWIST_STAMPED: Final = "geometry_msgs/msg/TwistStamped"

if sys.platform == "win32":  # pragma: no cover - the tool runs on Linux
    from pathlib import WindowsPath as _ConcretePath
else:
    from pathlib import PosixPath as _ConcretePath


def _path_for(path: Path, kind: BagKind) -> Path:
    """``path`` with the suffix ``rosbags`` picks the reader of ``kind`` by (it reads nothing
    else of the name), so that a ROS 2 directory named ``x.bag`` opens as ROS 2."""

    class _Named(_ConcretePath):
        @property
        def suffix(self) -> str:
            return kind.value

    return _Named(path)


@dataclass(frozen=True, slots=True)
class ImportResult:
    """What an import wrote: the log, its ticks and the messages it wrote (``scans``,
    ``odometry``: ticks that carry one; ``commands``: command messages some tick executes), what
    it read (``read``: per role), the topics it used, warnings and notes."""

    path: Path
    ticks: int
    scans: int
    odometry: int
    commands: int
    read: dict[str, int]
    topics: dict[str, str | None]
    warnings: tuple[str, ...]
    notes: tuple[str, ...]


def _describe(err: BaseException) -> str:
    if isinstance(err, AssertionError):
        return "malformed bag index (AssertionError)"
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    name = type(err).__name__
    return f"{text} ({name})" if text else name


@dataclass(slots=True)
class _Kept:
    """The first value of a scan or odometry field that the log does not carry per message,
    and whether a later message differed."""

    values: dict[str, str] = field(default_factory=dict)
    varies: set[str] = field(default_factory=set)

    def see(self, key: str, value: str) -> None:
        first = self.values.setdefault(key, value)
        if first != value:
            self.varies.add(key)

    def metadata(self) -> dict[str, str]:
        return {
            k: f"{v} (first message; later ones differ)" if k in self.varies else v
            for k, v in sorted(self.values.items())
        }


@dataclass(slots=True)
class _Stats:
    read: dict[str, int] = field(default_factory=lambda: {"laser": 0, "odom": 0, "cmd": 0})
    kept: _Kept = field(default_factory=_Kept)
    angle_max_mismatch: int = 0
    first_mismatch: tuple[float, float, int] | None = None
    intensities: int = 0
    tf_child: str | None = None


def _scan(msg: Any, t_ns: int, stats: _Stats) -> LaserScan:
    ranges = np.asarray(msg.ranges, dtype=np.float32)
    angle_min, increment = float(msg.angle_min), float(msg.angle_increment)
    angle_max = float(msg.angle_max)
    n = ranges.size
    beams_max = angle_min + max(n - 1, 0) * increment
    if n > 1 and not abs(angle_max - beams_max) <= abs(increment) / 2:
        stats.angle_max_mismatch += 1
        if stats.first_mismatch is None:
            stats.first_mismatch = (angle_max, beams_max, n)
    kept = stats.kept
    kept.see("laser_frame_id", str(msg.header.frame_id))
    kept.see("laser_time_increment_s", repr(float(msg.time_increment)))
    kept.see("laser_scan_time_s", repr(float(msg.scan_time)))
    kept.see("laser_angle_max_recorded", repr(angle_max))
    kept.see("laser_beams", str(n))
    n_int = len(msg.intensities)
    kept.see("laser_intensities", f"{n_int} per scan, not kept" if n_int else "none")
    stats.intensities += n_int > 0
    return LaserScan(
        t_ns=t_ns,
        angle_min=angle_min,
        angle_increment=increment,
        range_min=float(msg.range_min),
        range_max=float(msg.range_max),
        ranges=ranges,
    )


def _odometry(msg: Any, stats: _Stats) -> Odometry:
    stats.kept.see("odom_frame_id", str(msg.header.frame_id))
    stats.kept.see("odom_child_frame_id", str(msg.child_frame_id))
    pose = msg.pose.pose
    return Odometry(
        t_ns=ns_from_stamp(msg.header.stamp),
        x=float(pose.position.x),
        y=float(pose.position.y),
        a=yaw_from_quaternion(pose.orientation),
    )


def _tf_odometry(msg: Any, stats: _Stats) -> Odometry | None:
    """The newest ``odom`` → base transform in a TFMessage, as odometry (``None``: none)."""
    found: Odometry | None = None
    for transform in msg.transforms:
        parent = str(transform.header.frame_id).lstrip("/")
        child = str(transform.child_frame_id).lstrip("/")
        if parent != ODOM_FRAME or child not in BASE_FRAMES:
            continue
        if stats.tf_child is None:
            stats.tf_child = child
            stats.kept.see("odom_frame_id", parent)
            stats.kept.see("odom_child_frame_id", child)
        if child != stats.tf_child:
            continue  # one base frame for the whole run: the first one seen
        t, q = transform.transform.translation, transform.transform.rotation
        found = Odometry(
            t_ns=ns_from_stamp(transform.header.stamp),
            x=float(t.x),
            y=float(t.y),
            a=yaw_from_quaternion(q),
        )
    return found


def _command(msg: Any, msgtype: str) -> Command:
    twist = msg.twist if msgtype == _TWIST_STAMPED else msg
    return Command(float(twist.linear.x), float(twist.linear.y), float(twist.angular.z))


def import_bag(
    source: Path,
    out: Path,
    *,
    laser_topic: str | None = None,
    odom_topic: str | None = None,
    cmd_topic: str | None = None,
    rate_hz: float | None = None,
    map_json: bytes | None = None,
    force: bool = False,
    compression: Compression = Compression.zstd,
    progress: Callable[[int, int], None] | None = None,
) -> ImportResult:
    """Convert the bag at ``source`` into the pico log ``out``; see the module doc for the
    schedule and what a scan keeps.

    A topic left ``None`` is chosen by type (:func:`~pico_replay.log.bag_source.choose_topics`);
    a laser topic with messages is required, odometry and commands are optional (with a
    warning). ``progress(done, total)`` is called with message counts. Raises
    :class:`LogError` (exit 3) for unreadable bags and a missing laser, and
    :class:`~pico_replay.errors.BagTopicError` (exit 2) for topic options that do not fit.
    """
    from rosbags.highlevel import AnyReader  # heavy; only importing needs it

    source = Path(source)
    kind = bag_kind(source)
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be positive, got {rate_hz}")
    with contextlib.suppress(OSError):
        if Path(out).resolve() == source.resolve():
            raise OutputExistsError(f"{out}: is the input bag; choose another output")
    try:
        reader = AnyReader([_path_for(source, kind)], default_typestore=schema.typestore())
        reader.open()
    except Exception as err:  # any failure to open a foreign file is a bad input
        raise LogError(f"{source}: cannot read bag: {_describe(err)}") from err
    try:
        topics = choose_topics(
            topic_table(reader), source, laser=laser_topic, odom=odom_topic, cmd=cmd_topic
        )
        return _convert(
            reader,
            source,
            out,
            topics,
            rate_hz=rate_hz,
            map_json=map_json,
            force=force,
            compression=compression,
            progress=progress,
        )
    finally:
        with contextlib.suppress(Exception):
            reader.close()


def _convert(
    reader: Any,
    source: Path,
    out: Path,
    topics: Topics,
    *,
    rate_hz: float | None,
    map_json: bytes | None,
    force: bool,
    compression: Compression,
    progress: Callable[[int, int], None] | None,
) -> ImportResult:
    roles: dict[int, str] = {}
    for role, choice in (("laser", topics.laser), ("odom", topics.odom), ("cmd", topics.cmd)):
        for c in reader.connections:
            if choice.topic is not None and c.topic == choice.topic:
                roles[c.id] = role
    connections = [c for c in reader.connections if c.id in roles]
    total = sum(c.msgcount for c in connections)
    stats = _Stats()
    schedule = "one tick per scan" if rate_hz is None else f"{rate_hz:g} Hz"

    def messages() -> Iterator[tuple[str, int, Any]]:
        done = 0
        try:
            for connection, t_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                done += 1
                if progress is not None and done % 256 == 0:
                    progress(done, total)
                role = roles[connection.id]
                stats.read[role] += 1
                if role == "laser":
                    yield role, t_ns, _scan(msg, ns_from_stamp(msg.header.stamp), stats)
                elif role == "cmd":
                    yield role, t_ns, _command(msg, connection.msgtype)
                elif connection.msgtype in TF_TYPES:
                    odom = _tf_odometry(msg, stats)
                    if odom is not None:
                        yield role, t_ns, odom
                else:
                    yield role, t_ns, _odometry(msg, stats)
        except LogError:
            raise
        except Exception as err:  # a damaged foreign file
            raise LogError(f"{source}: cannot read message {done + 1}: {_describe(err)}") from err
        if progress is not None:
            progress(done, total)

    written = {"laser": 0, "odom": 0}
    commands_used: set[int] = set()
    attachments = {"map.json": map_json} if map_json is not None else {}
    # The metadata is known only once every message was read; the writer takes it up front, so
    # the records are converted first (they are small next to the bag) and written after.
    records = list(_schedule(messages(), rate_hz, written, commands_used))
    warnings = list(topics.warnings)
    warnings += _read_warnings(topics, stats, written, rate_hz)
    if not records:
        raise LogError(f"{source}: no ticks: the laser topic {topics.laser.topic} has no messages")
    extra = {
        "imported_from": source.name,
        "laser_topic": topics.laser.topic or "none",
        "odom_topic": topics.odom.topic or "none",
        "cmd_topic": topics.cmd.topic or "none",
        "tick_schedule": schedule,
        **stats.kept.metadata(),
    }
    writer = LogWriter(
        out,
        metadata=RunMetadata(source=Source.bag, extra=extra),
        attachments=attachments,
        force=force,
        compression=compression,
    )
    try:
        for record in records:
            writer.write_tick(record)
        path = writer.close()
    except BaseException:
        writer.discard()
        raise
    not_kept = (
        f"; intensities of {stats.intensities} scans are not kept" if stats.intensities else ""
    )
    notes = [
        "the first scan's frame_id, time_increment, scan_time and recorded angle_max are in the "
        f"log's metadata; its angle_max is angle_min + (beams - 1) · angle_increment{not_kept}"
    ]
    return ImportResult(
        path=path,
        ticks=len(records),
        scans=written["laser"],
        odometry=written["odom"],
        commands=len(commands_used),
        read=dict(stats.read),
        topics={"laser": topics.laser.topic, "odom": topics.odom.topic, "cmd": topics.cmd.topic},
        warnings=tuple(warnings),
        notes=tuple(notes),
    )


def _read_warnings(
    topics: Topics, stats: _Stats, written: dict[str, int], rate_hz: float | None
) -> list[str]:
    out = []
    if topics.odom.how == "tf" and stats.tf_child is None:
        out.append(
            f"{topics.odom.topic} has no {ODOM_FRAME} → {' or '.join(BASE_FRAMES)} transform: "
            "the ticks have no odometry"
        )
    dropped = stats.read["laser"] - written["laser"]
    if dropped:
        out.append(
            f"--rate {rate_hz:g}: {dropped} of {stats.read['laser']} scans were replaced by a "
            "newer one before a tick and are not in the log"
        )
    if stats.first_mismatch is not None:
        recorded, beams, n = stats.first_mismatch
        out.append(
            f"{stats.angle_max_mismatch} scans record an angle_max that their beams do not reach "
            f"(first: {recorded:.4f} rad recorded, {beams:.4f} rad for {n} beams at "
            "angle_min + i · angle_increment); the log keeps angle_min and angle_increment"
        )
    return out


@dataclass(slots=True)
class _Pending:
    """A tick whose command is not known until the next tick starts."""

    index: int
    t_ns: int
    laser: LaserScan | None
    odom: Odometry | None


def _schedule(
    messages: Iterator[tuple[str, int, Any]],
    rate_hz: float | None,
    written: dict[str, int],
    commands_used: set[int],
) -> Iterator[TickRecord]:
    """Turn arrival-ordered ``(role, arrival_ns, frame)`` into tick records, counting the scans
    and odometry the ticks carry (``written``) and the command messages they execute."""
    command = Command()
    command_id: int | None = None
    commands_seen = 0
    pending: _Pending | None = None
    laser: LaserScan | None = None
    odom: Odometry | None = None
    index = 0
    last_t: int | None = None
    period_ns = None if rate_hz is None else max(1, round(1e9 / rate_hz))
    next_tick_ns: int | None = None

    def finish(p: _Pending) -> TickRecord:
        if command_id is not None:
            commands_used.add(command_id)
        return TickRecord(
            tick=Tick(p.index, p.t_ns, p.laser, p.odom), command=command, trace=Trace()
        )

    def start_tick(t_ns: int) -> Iterator[TickRecord]:
        nonlocal pending, laser, odom, index, last_t
        if last_t is not None and t_ns <= last_t:
            t_ns = last_t + 1
        if pending is not None:
            yield finish(pending)
        pending = _Pending(index, t_ns, laser, odom)
        written["laser"] += laser is not None
        written["odom"] += odom is not None
        laser = odom = None
        index += 1
        last_t = t_ns

    for role, arrival_ns, frame in messages:
        if period_ns is not None:
            if next_tick_ns is None and role != "cmd":
                next_tick_ns = arrival_ns
            # Ticks due before this message arrived see only what came earlier.
            while next_tick_ns is not None and next_tick_ns < arrival_ns:
                yield from start_tick(next_tick_ns)
                next_tick_ns += period_ns
        if role == "laser":
            laser = frame
            if period_ns is None:
                yield from start_tick(arrival_ns)
        elif role == "odom":
            odom = frame
        else:
            command, command_id = frame, commands_seen
            commands_seen += 1
    if period_ns is not None and next_tick_ns is not None and (laser or odom):
        yield from start_tick(next_tick_ns)
    if pending is not None:
        yield finish(pending)
