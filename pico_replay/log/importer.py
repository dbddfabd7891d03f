"""Import a ROS bag (ROS 1 ``.bag``, ROS 2 bag directory with sqlite3 or MCAP storage, or a bare
``.mcap``) as a pico log, through ``rosbags.highlevel.AnyReader``.

The tick schedule is rebuilt from arrival order (the bag's record time), the way ``emc::IO``
hands messages to a control loop (emc_system 82144ae ``src/communication.cpp``: only the newest
message since the previous read, older ones dropped):

* by default one tick per laser message, at its arrival time, with the newest odometry that
  arrived since the previous tick (``None`` if none did);
* with ``rate_hz``, ticks every ``1/rate`` s from the first laser or odometry message, each with
  the newest scan and the newest odometry since the previous tick.

The command of a tick is the newest velocity command that arrived before the next tick: what the
robot executed during that tick's interval (the last command is held; zero before the first).
Scans are kept as recorded, whatever their beam count, angle range or inf/nan ranges; yaw is
taken from the odometry quaternion as emc_system does, ``atan2(2(wz + xy), 1 - 2(y² + z²))``.
Tick times are made strictly increasing by moving a tick that would share its predecessor's
nanosecond one nanosecond later.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.log.codec import ns_from_stamp, yaw_from_quaternion
from pico_replay.log.metadata import RunMetadata, Source
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.records import TickRecord
from pico_stack.frames import Command, LaserScan, Odometry, Tick, Trace

__all__ = ["ImportResult", "import_bag"]

_LASER_TYPES: Final = ("sensor_msgs/msg/LaserScan",)
_ODOM_TYPES: Final = ("nav_msgs/msg/Odometry",)
_CMD_TYPES: Final = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")


@dataclass(frozen=True, slots=True)
class ImportResult:
    """What an import wrote: the log, its tick count, how many input messages it used."""

    path: Path
    ticks: int
    scans: int
    odometry: int
    commands: int
    warnings: tuple[str, ...]


@dataclass(slots=True)
class _Pending:
    """A tick whose command is not known until the next tick starts."""

    index: int
    t_ns: int
    laser: LaserScan | None
    odom: Odometry | None


def _describe(err: BaseException) -> str:
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    name = type(err).__name__
    if isinstance(err, AssertionError):
        return "malformed bag index (AssertionError)"
    return f"{text} ({name})" if text else name


def _open_error(source: Path, err: BaseException) -> LogError:
    if source.is_file():
        with source.open("rb") as f:
            head = f.read(15)
        if head.startswith(b"#ROSRECORD V1.2"):
            return LogError(f"{source}: ROS bag format V1.2 is not supported (only V2.0)")
    return LogError(f"{source}: cannot read bag: {_describe(err)}")


def _scan(msg: Any, t_ns: int) -> LaserScan:
    return LaserScan(
        t_ns=t_ns,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        range_min=float(msg.range_min),
        range_max=float(msg.range_max),
        ranges=np.asarray(msg.ranges, dtype=np.float32),
    )


def _odometry(msg: Any) -> Odometry:
    pose = msg.pose.pose
    return Odometry(
        t_ns=ns_from_stamp(msg.header.stamp),
        x=float(pose.position.x),
        y=float(pose.position.y),
        a=yaw_from_quaternion(pose.orientation),
    )


def _command(msg: Any, msgtype: str) -> Command:
    twist = msg.twist if msgtype == "geometry_msgs/msg/TwistStamped" else msg
    return Command(float(twist.linear.x), float(twist.linear.y), float(twist.angular.z))


def _topic_list(reader: Any) -> str:
    items = sorted((topic, info.msgtype) for topic, info in reader.topics.items())
    return ", ".join(f"{topic} ({msgtype})" for topic, msgtype in items) or "none"


def _connections(
    reader: Any, source: Path, topic: str, role: str, types: Sequence[str], *, required: bool
) -> list[Any]:
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections:
        if required:
            raise LogError(
                f"{source}: no {role} topic {topic} (topics: {_topic_list(reader)}); "
                f"choose one with --{role}-topic"
            )
        return []
    for connection in connections:
        if connection.msgtype not in types:
            raise LogError(
                f"{source}: {role} topic {topic} has type {connection.msgtype}, "
                f"expected {' or '.join(types)}"
            )
    if required and sum(c.msgcount for c in connections) == 0:
        raise LogError(f"{source}: {role} topic {topic} has no messages")
    return connections


def import_bag(
    source: Path,
    out: Path,
    *,
    laser_topic: str = schema.LASER,
    odom_topic: str = schema.ODOM,
    cmd_topic: str = schema.CMD_VEL,
    rate_hz: float | None = None,
    map_json: bytes | None = None,
    force: bool = False,
    compression: Compression = Compression.zstd,
    progress: Callable[[int, int], None] | None = None,
) -> ImportResult:
    """Convert the bag at ``source`` into the pico log ``out``; see the module doc for the schedule.

    Laser and odometry topics are required, the command topic is optional (commands are zero
    without it, with a warning). ``progress(done, total)`` is called with message counts.
    Raises :class:`LogError` (one line, naming the file) for unreadable bags and missing topics.
    """
    from rosbags.highlevel import AnyReader  # heavy; only importing needs it

    source = Path(source)
    if not source.exists():
        raise LogError(f"{source}: no such file or directory")
    if source.is_dir() and not (source / "metadata.yaml").exists():
        raise LogError(
            f"{source}: bag directory has no metadata.yaml (`ros2 bag reindex` can rebuild it)"
        )
    if rate_hz is not None and not rate_hz > 0:
        raise ValueError(f"rate_hz must be positive, got {rate_hz}")
    try:
        reader = AnyReader([source], default_typestore=schema.typestore())
        reader.open()
    except Exception as err:  # any failure to open a foreign file is a bad input
        raise _open_error(source, err) from err
    try:
        return _convert(
            reader,
            source,
            out,
            laser_topic=laser_topic,
            odom_topic=odom_topic,
            cmd_topic=cmd_topic,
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
    *,
    laser_topic: str,
    odom_topic: str,
    cmd_topic: str,
    rate_hz: float | None,
    map_json: bytes | None,
    force: bool,
    compression: Compression,
    progress: Callable[[int, int], None] | None,
) -> ImportResult:
    laser_conns = _connections(reader, source, laser_topic, "laser", _LASER_TYPES, required=True)
    odom_conns = _connections(reader, source, odom_topic, "odom", _ODOM_TYPES, required=True)
    cmd_conns = _connections(reader, source, cmd_topic, "cmd", _CMD_TYPES, required=False)
    warnings: list[str] = []
    if not cmd_conns:
        warnings.append(f"no command topic {cmd_topic}: the ticks' commands are zero")
    roles = {c.id: "laser" for c in laser_conns}
    roles.update({c.id: "odom" for c in odom_conns})
    roles.update({c.id: "cmd" for c in cmd_conns})
    connections = [*laser_conns, *odom_conns, *cmd_conns]
    total = sum(c.msgcount for c in connections)
    schedule = "one tick per scan" if rate_hz is None else f"{rate_hz:g} Hz"
    metadata = RunMetadata(
        source=Source.bag,
        extra={
            "imported_from": source.name,
            "laser_topic": laser_topic,
            "odom_topic": odom_topic,
            "cmd_topic": cmd_topic,
            "tick_schedule": schedule,
        },
    )
    attachments = {"map.json": map_json} if map_json is not None else {}

    def messages() -> Iterator[tuple[str, int, Any, str]]:
        done = 0
        try:
            for connection, t_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                done += 1
                if progress is not None and done % 256 == 0:
                    progress(done, total)
                yield roles[connection.id], t_ns, msg, connection.msgtype
        except LogError:
            raise
        except Exception as err:  # a damaged foreign file
            raise LogError(f"{source}: cannot read message {done + 1}: {_describe(err)}") from err
        if progress is not None:
            progress(done, total)

    counts = {"laser": 0, "odom": 0, "cmd": 0}
    writer = LogWriter(
        out, metadata=metadata, attachments=attachments, force=force, compression=compression
    )
    try:
        ticks = _schedule(messages(), rate_hz, counts)
        for record in ticks:
            writer.write_tick(record)
        if writer.tick_count == 0:
            raise LogError(f"{source}: no ticks: the laser topic {laser_topic} has no messages")
        path = writer.close()
    except BaseException:
        writer.discard()
        raise
    return ImportResult(
        path=path,
        ticks=writer.tick_count,
        scans=counts["laser"],
        odometry=counts["odom"],
        commands=counts["cmd"],
        warnings=tuple(warnings),
    )


def _schedule(
    messages: Iterator[tuple[str, int, Any, str]], rate_hz: float | None, counts: dict[str, int]
) -> Iterator[TickRecord]:
    """Turn arrival-ordered ``(role, arrival_ns, message, msgtype)`` into tick records."""
    command = Command()
    pending: _Pending | None = None
    laser: LaserScan | None = None
    odom: Odometry | None = None
    index = 0
    last_t: int | None = None
    period_ns = None if rate_hz is None else max(1, round(1e9 / rate_hz))
    next_tick_ns: int | None = None

    def start_tick(t_ns: int) -> Iterator[TickRecord]:
        nonlocal pending, laser, odom, index, last_t
        if last_t is not None and t_ns <= last_t:
            t_ns = last_t + 1
        if pending is not None:
            yield _record(pending, command)
        pending = _Pending(index, t_ns, laser, odom)
        laser = odom = None
        index += 1
        last_t = t_ns

    for role, arrival_ns, msg, msgtype in messages:
        if period_ns is not None:
            if next_tick_ns is None and role != "cmd":
                next_tick_ns = arrival_ns
            # Ticks due before this message arrived see only what came earlier.
            while next_tick_ns is not None and next_tick_ns < arrival_ns:
                yield from start_tick(next_tick_ns)
                next_tick_ns += period_ns
        if role == "laser":
            counts["laser"] += 1
            laser = _scan(msg, ns_from_stamp(msg.header.stamp))
            if period_ns is None:
                yield from start_tick(arrival_ns)
        elif role == "odom":
            counts["odom"] += 1
            odom = _odometry(msg)
        else:
            counts["cmd"] += 1
            command = _command(msg, msgtype)
    if period_ns is not None and next_tick_ns is not None and (laser or odom):
        yield from start_tick(next_tick_ns)
    if pending is not None:
        yield _record(pending, command)


def _record(pending: _Pending, command: Command) -> TickRecord:
    return TickRecord(
        tick=Tick(pending.index, pending.t_ns, pending.laser, pending.odom),
        command=command,
        trace=Trace(),
    )
