"""Conversion between run records (:class:`~pico_replay.run.records.TickRecord`) and CDR messages.

One tick becomes a group of messages that share ``log_time = tick.t_ns`` and ``sequence =
tick.index`` (see :mod:`pico_replay.log.writer`). The standard ROS messages are the view other tools
read; whatever they cannot hold bit for bit (float32 scan limits, yaw as a quaternion) is also
kept as float64 in ``pico_msgs/msg/Tick``, so :func:`decode_group` rebuilds exactly the record
:func:`encode_record` was given. Variances in ``PoseWithCovariance`` are ``sigma**2``; IEEE-754
square root is correctly rounded, so ``sqrt(sigma * sigma) == sigma`` for every non-negative
double that neither overflows nor underflows when squared.

Yaw to quaternion and back uses the planar formulas of ``emc_system`` (``src/communication.cpp``:
``a = atan2(2(wz + xy), 1 - 2(y² + z²))``) for data coming from elsewhere.
"""

from __future__ import annotations

import functools
import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.run.records import EventKind, SimEvent, TickRecord
from pico_stack.frames import (
    Command,
    DebugGeometry,
    FsmStatus,
    LaserScan,
    LinkCosts,
    Odometry,
    PoseEstimate,
    Tick,
    Trace,
)
from pico_stack.geometry import Pose2

__all__ = [
    "EncodedMessage",
    "decode_group",
    "encode_record",
    "ns_from_stamp",
    "stamp_from_ns",
    "yaw_from_quaternion",
]

_NS_PER_S: Final = 1_000_000_000

#: (attribute, trailing shape) of each DebugGeometry array, in message order.
_DEBUG_FIELDS: Final = (
    ("segments_in_robot", (2, 2)),
    ("corners_in_robot", (2,)),
    ("corner_convex", ()),
    ("gaps_in_robot", (2, 2)),
    ("setpoint_in_robot", ()),
    ("particles_in_map", (3,)),
)


@dataclass(frozen=True, slots=True)
class EncodedMessage:
    """One serialized message of a tick group; ``publish_time`` is the message's own stamp."""

    topic: str
    data: bytes | memoryview
    publish_time: int


def stamp_from_ns(t_ns: int) -> Any:
    """A ``builtin_interfaces/msg/Time`` for ``t_ns`` (floor division, so negative times work)."""
    sec, nanosec = divmod(t_ns, _NS_PER_S)
    return _types().time(sec=sec, nanosec=nanosec)


def ns_from_stamp(stamp: Any) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/msg/Time`` (or ROS 1 time) message."""
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def yaw_from_quaternion(q: Any) -> float:
    """Yaw [rad] of a quaternion as ``emc_system`` computes it, in ``(-pi, pi]``."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass(frozen=True, slots=True)
class _Types:
    """The message classes used per tick, looked up once."""

    time: Any
    header: Any
    tick: Any
    laser: Any
    odometry: Any
    pose_wc: Any
    pose_wc_stamped: Any
    pose: Any
    pose_stamped: Any
    point: Any
    quaternion: Any
    twist: Any
    twist_wc: Any
    vector3: Any
    string: Any
    empty: Any
    fsm: Any
    links: Any
    debug: Any
    event: Any


@functools.cache
def _types() -> _Types:
    t = schema.typestore().types
    return _Types(
        time=t["builtin_interfaces/msg/Time"],
        header=t["std_msgs/msg/Header"],
        tick=t["pico_msgs/msg/Tick"],
        laser=t["sensor_msgs/msg/LaserScan"],
        odometry=t["nav_msgs/msg/Odometry"],
        pose_wc=t["geometry_msgs/msg/PoseWithCovariance"],
        pose_wc_stamped=t["geometry_msgs/msg/PoseWithCovarianceStamped"],
        pose=t["geometry_msgs/msg/Pose"],
        pose_stamped=t["geometry_msgs/msg/PoseStamped"],
        point=t["geometry_msgs/msg/Point"],
        quaternion=t["geometry_msgs/msg/Quaternion"],
        twist=t["geometry_msgs/msg/Twist"],
        twist_wc=t["geometry_msgs/msg/TwistWithCovariance"],
        vector3=t["geometry_msgs/msg/Vector3"],
        string=t["std_msgs/msg/String"],
        empty=t["std_msgs/msg/Empty"],
        fsm=t["pico_msgs/msg/FsmState"],
        links=t["pico_msgs/msg/LinkCosts"],
        debug=t["pico_msgs/msg/DebugGeometry"],
        event=t["pico_msgs/msg/SimEvent"],
    )


#: std_msgs/msg/Empty: the one placeholder byte ROS 2 gives an empty struct, padded.
_EMPTY_MSG: Final = b"\x00\x01\x00\x00\x00"


def _serialize(msg: Any, msgtype: str) -> memoryview:
    data: memoryview = schema.typestore().serialize_cdr(msg, msgtype)
    return data


def _check_shape(name: str, array: NDArray[np.float64], trailing: tuple[int, ...]) -> None:
    if array.ndim != 1 + len(trailing) or array.shape[1:] != trailing:
        want = "(n, " + ", ".join(map(str, trailing)) + ")" if trailing else "(n,)"
        raise ValueError(f"DebugGeometry.{name} has shape {array.shape}, expected {want}")


def encode_record(record: TickRecord) -> list[EncodedMessage]:
    """Serialize one tick into its message group, in the order of :data:`schema.TOPIC_TYPES`.

    The fixed-layout messages are packed directly (see "fixed-layout codecs" below); the others
    go through the rosbags typestore. Raises ``ValueError`` if debug arrays do not have their
    documented shapes (they would not come back as they went in).
    """
    tick, command, trace = record.tick, record.command, record.trace
    t_ns = tick.t_ns
    laser, odom, pose, gt = tick.laser, tick.odom, trace.pose, record.ground_truth
    out = [EncodedMessage(schema.TICK, _encode_tick(record), t_ns)]
    if laser is not None:
        out.append(EncodedMessage(schema.LASER, _encode_scan(laser), laser.t_ns))
    if odom is not None:
        out.append(EncodedMessage(schema.ODOM, _encode_odometry(odom), odom.t_ns))
    twist = _CDR_HEAD + _TWIST.pack(command.vx, command.vy, 0.0, 0.0, 0.0, command.va)
    out.append(EncodedMessage(schema.CMD_VEL, twist, t_ns))
    if command.speak is not None:
        out.append(EncodedMessage(schema.SPEAK, _encode_string(command.speak), t_ns))
    if command.open_door:
        out.append(EncodedMessage(schema.OPEN_DOOR, _EMPTY_MSG, t_ns))
    if pose is not None:
        out.append(EncodedMessage(schema.POSE, _encode_pose(pose, t_ns), t_ns))
    if trace.fsm is not None:
        out.append(EncodedMessage(schema.FSM, _encode_fsm(trace.fsm, t_ns), t_ns))
    if trace.links is not None:
        out.append(EncodedMessage(schema.LINKS, _encode_links(trace.links, t_ns), t_ns))
    if trace.debug is not None:
        out.append(EncodedMessage(schema.DEBUG, _encode_debug(trace.debug, t_ns), t_ns))
    if gt is not None:
        out.append(EncodedMessage(schema.GROUND_TRUTH, _encode_pose_stamped(gt, t_ns), t_ns))
    out.extend(
        EncodedMessage(schema.EVENTS, _encode_event(event), event.t_ns) for event in record.events
    )
    return out


def _readonly_copy(array: NDArray[Any], dtype: type) -> NDArray[Any]:
    out: NDArray[Any] = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def _deserialize(data: bytes | memoryview, msgtype: str) -> Any:
    return schema.typestore().deserialize_cdr(data, msgtype)


def decode_event(data: bytes | memoryview) -> SimEvent:
    """Decode one ``/sim/events`` message."""
    msg = _deserialize(data, "pico_msgs/msg/SimEvent")
    try:
        kind = EventKind(msg.kind)
    except ValueError as err:
        raise LogError(f"unknown simulator event kind {msg.kind!r}") from err
    return SimEvent(ns_from_stamp(msg.stamp), kind, msg.detail)


def decode_fsm(data: bytes | memoryview) -> FsmStatus:
    """Decode one ``/stack/fsm`` message."""
    msg = _deserialize(data, "pico_msgs/msg/FsmState")
    return FsmStatus(msg.machine, msg.state, msg.event if msg.has_event else None)


def decode_group(messages: Sequence[tuple[str, bytes | memoryview]]) -> TickRecord:
    """Rebuild the :class:`TickRecord` of one tick from its ``(topic, data)`` messages.

    Raises :class:`LogError` (naming the tick and topic) if the group is inconsistent: no or two
    ``/pico/tick`` messages, a repeated topic, or a scan/odometry the tick does not announce.
    Topics this version does not know are ignored.
    """
    by_topic: dict[str, bytes | memoryview] = {}
    events: list[SimEvent] = []
    for topic, data in messages:
        if topic == schema.EVENTS:
            events.append(decode_event(data))
        elif topic in schema.TOPIC_TYPES:
            if topic in by_topic:
                raise LogError(f"two {topic} messages in one tick")
            by_topic[topic] = data
    if schema.TICK not in by_topic:
        raise LogError(f"a message group has no {schema.TICK} message")
    t = _decode_tick(by_topic[schema.TICK])
    index, t_ns = t.index, t.t_ns

    def missing(topic: str) -> LogError:
        return LogError(f"tick {index}: {topic} message missing")

    laser: LaserScan | None = None
    if t.has_laser:
        if schema.LASER not in by_topic:
            raise missing(schema.LASER)
        laser = LaserScan(
            t_ns=t.laser_ns,
            angle_min=t.laser_angle_min,
            angle_increment=t.laser_angle_increment,
            range_min=t.laser_range_min,
            range_max=t.laser_range_max,
            ranges=_decode_ranges(by_topic[schema.LASER]),
        )
    elif schema.LASER in by_topic:
        raise LogError(f"tick {index}: {schema.LASER} message the tick did not consume")
    odom: Odometry | None = None
    if t.has_odom:
        if schema.ODOM not in by_topic:
            raise missing(schema.ODOM)
        odom = Odometry(t.odom_ns, t.odom_x, t.odom_y, t.odom_yaw)
    elif schema.ODOM in by_topic:
        raise LogError(f"tick {index}: {schema.ODOM} message the tick did not consume")

    if schema.CMD_VEL not in by_topic:
        raise missing(schema.CMD_VEL)
    vx, vy, va = _decode_twist(by_topic[schema.CMD_VEL])
    speak: str | None = None
    if schema.SPEAK in by_topic:
        speak = _deserialize(by_topic[schema.SPEAK], "std_msgs/msg/String").data
    command = Command(vx, vy, va, speak, schema.OPEN_DOOR in by_topic)

    pose: PoseEstimate | None = None
    if schema.POSE in by_topic:
        frame, x, y, var_xy, var_a = _decode_pose_with_covariance(by_topic[schema.POSE])
        pose = PoseEstimate(x, y, t.pose_yaw, math.sqrt(var_xy), math.sqrt(var_a), frame)
    fsm = decode_fsm(by_topic[schema.FSM]) if schema.FSM in by_topic else None
    links: LinkCosts | None = None
    if schema.LINKS in by_topic:
        lm = _deserialize(by_topic[schema.LINKS], "pico_msgs/msg/LinkCosts")
        links = LinkCosts(
            edges=np.stack([lm.edge_from, lm.edge_to], axis=1),
            costs=lm.costs,
            path=tuple(int(i) for i in lm.path),
        )
    debug: DebugGeometry | None = None
    if schema.DEBUG in by_topic:
        dm = _deserialize(by_topic[schema.DEBUG], "pico_msgs/msg/DebugGeometry")
        debug = DebugGeometry(
            **{name: getattr(dm, name).reshape((-1, *trailing)) for name, trailing in _DEBUG_FIELDS}
        )
    ground_truth: Pose2 | None = None
    if schema.GROUND_TRUTH in by_topic:
        x, y = _decode_pose_stamped_xy(by_topic[schema.GROUND_TRUTH])
        ground_truth = Pose2(x, y, t.ground_truth_yaw)
    return TickRecord(
        tick=Tick(index, t_ns, laser, odom),
        command=command,
        trace=Trace(pose=pose, fsm=fsm, links=links, debug=debug),
        ground_truth=ground_truth,
        events=tuple(events),
    )


# -- fixed-layout decoders ------------------------------------------------------------------------
#
# The hot messages of every tick are decoded with struct instead of the generic rosbags
# deserializer (about 5x faster). Layout is OMG CDR (XCDR1) little endian as ROS 2 writes it: a
# 4-byte encapsulation header (00 01), then fields aligned to their size relative to the end of
# that header; a string is a u32 length (NUL included) followed by its bytes. Anything else (big
# endian) goes through rosbags. tests/pico_replay/log checks them against rosbags.

_CDR_LE: Final = b"\x00\x01"
_U32: Final = struct.Struct("<I")
_F64X2: Final = struct.Struct("<2d")
_TWIST: Final = struct.Struct("<6d")
_TICK: Final = struct.Struct("<QiI?3xiI4x4d?3xiI4x5d")


@dataclass(frozen=True, slots=True)
class _TickFields:
    index: int
    t_ns: int
    has_laser: bool
    laser_ns: int
    laser_angle_min: float
    laser_angle_increment: float
    laser_range_min: float
    laser_range_max: float
    has_odom: bool
    odom_ns: int
    odom_x: float
    odom_y: float
    odom_yaw: float
    pose_yaw: float
    ground_truth_yaw: float


def _is_le(data: bytes | memoryview) -> bool:
    return bytes(data[:2]) == _CDR_LE


def _decode_tick(data: bytes | memoryview) -> _TickFields:
    if _is_le(data) and len(data) >= 4 + _TICK.size:
        f = _TICK.unpack_from(data, 4)
        return _TickFields(
            index=f[0],
            t_ns=f[1] * _NS_PER_S + f[2],
            has_laser=f[3],
            laser_ns=f[4] * _NS_PER_S + f[5],
            laser_angle_min=f[6],
            laser_angle_increment=f[7],
            laser_range_min=f[8],
            laser_range_max=f[9],
            has_odom=f[10],
            odom_ns=f[11] * _NS_PER_S + f[12],
            odom_x=f[13],
            odom_y=f[14],
            odom_yaw=f[15],
            pose_yaw=f[16],
            ground_truth_yaw=f[17],
        )
    m = _deserialize(data, "pico_msgs/msg/Tick")
    return _TickFields(
        int(m.index),
        ns_from_stamp(m.stamp),
        bool(m.has_laser),
        ns_from_stamp(m.laser_stamp),
        float(m.laser_angle_min),
        float(m.laser_angle_increment),
        float(m.laser_range_min),
        float(m.laser_range_max),
        bool(m.has_odom),
        ns_from_stamp(m.odom_stamp),
        float(m.odom_x),
        float(m.odom_y),
        float(m.odom_yaw),
        float(m.pose_yaw),
        float(m.ground_truth_yaw),
    )


def _header_end(data: bytes | memoryview) -> tuple[int, str]:
    """Offset (from the start of ``data``) just past a leading std_msgs/Header, and its frame_id."""
    (length,) = _U32.unpack_from(data, 4 + 8)
    start = 4 + 12
    if length == 0 or start + length > len(data):
        raise ValueError("bad frame_id length in header")
    return start + length, bytes(data[start : start + length - 1]).decode("utf-8")


def _align(offset: int, size: int) -> int:
    """Align an absolute offset in ``data`` (CDR alignment counts from byte 4)."""
    return 4 + ((offset - 4 + size - 1) & ~(size - 1))


def _decode_ranges(data: bytes | memoryview) -> NDArray[np.float32]:
    """The ``ranges`` of a sensor_msgs/LaserScan as a read-only float32 array (a copy)."""
    if _is_le(data):
        end, _ = _header_end(data)
        offset = _align(end, 4) + 7 * 4  # angle_min ... range_max
        (count,) = _U32.unpack_from(data, offset)
        ranges = np.frombuffer(data, dtype="<f4", count=count, offset=offset + 4)
    else:
        ranges = _deserialize(data, "sensor_msgs/msg/LaserScan").ranges
    return _readonly_copy(ranges, np.float32)


def _decode_twist(data: bytes | memoryview) -> tuple[float, float, float]:
    if _is_le(data):
        vx, vy, _, _, _, va = _TWIST.unpack_from(data, 4)
        return vx, vy, va
    m = _deserialize(data, "geometry_msgs/msg/Twist")
    return float(m.linear.x), float(m.linear.y), float(m.angular.z)


def _decode_pose_with_covariance(
    data: bytes | memoryview,
) -> tuple[str, float, float, float, float]:
    """frame, x, y, variance of x and of yaw of a PoseWithCovarianceStamped."""
    if _is_le(data):
        end, frame = _header_end(data)
        pose = _align(end, 8)
        x, y = _F64X2.unpack_from(data, pose)
        covariance = pose + 7 * 8
        (var_xy,) = struct.unpack_from("<d", data, covariance)
        (var_a,) = struct.unpack_from("<d", data, covariance + 35 * 8)
        return frame, x, y, var_xy, var_a
    m = _deserialize(data, "geometry_msgs/msg/PoseWithCovarianceStamped")
    p, cov = m.pose.pose.position, m.pose.covariance
    return m.header.frame_id, float(p.x), float(p.y), float(cov[0]), float(cov[35])


def _decode_pose_stamped_xy(data: bytes | memoryview) -> tuple[float, float]:
    if _is_le(data):
        end, _ = _header_end(data)
        x, y = _F64X2.unpack_from(data, _align(end, 8))
        return x, y
    m = _deserialize(data, "geometry_msgs/msg/PoseStamped")
    return float(m.pose.position.x), float(m.pose.position.y)


_CDR_HEAD: Final = b"\x00\x01\x00\x00"
_TIME: Final = struct.Struct("<iI")
_F32X7: Final = struct.Struct("<7f")
_F64X7: Final = struct.Struct("<7d")
_ZEROS_36: Final = bytes(36 * 8)
_ZEROS_6: Final = bytes(6 * 8)


class _CdrBuffer:
    """Appends little-endian CDR fields, aligning each to its size from the end of the header."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(_CDR_HEAD)

    def align(self, size: int) -> None:
        pad = -(len(self.buf) - 4) % size
        if pad:
            self.buf += bytes(pad)

    def time(self, t_ns: int) -> None:
        self.align(4)
        self.buf += _TIME.pack(*divmod(t_ns, _NS_PER_S))

    def string(self, text: str) -> None:
        data = text.encode("utf-8")
        self.align(4)
        self.buf += _U32.pack(len(data) + 1)
        self.buf += data
        self.buf += b"\x00"

    def header(self, t_ns: int, frame: str) -> None:
        self.time(t_ns)
        self.string(frame)

    def put(self, packer: struct.Struct, align: int, *values: float | int | bool) -> None:
        self.align(align)
        self.buf += packer.pack(*values)

    def raw(self, data: bytes, align: int) -> None:
        self.align(align)
        self.buf += data

    def finish(self) -> bytes:
        return bytes(self.buf)


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def _encode_tick(record: TickRecord) -> bytes:
    tick, pose, gt = record.tick, record.trace.pose, record.ground_truth
    laser, odom = tick.laser, tick.odom
    lsec, lnsec = divmod(laser.t_ns, _NS_PER_S) if laser is not None else (0, 0)
    osec, onsec = divmod(odom.t_ns, _NS_PER_S) if odom is not None else (0, 0)
    return _CDR_HEAD + _TICK.pack(
        tick.index,
        *divmod(tick.t_ns, _NS_PER_S),
        laser is not None,
        lsec,
        lnsec,
        laser.angle_min if laser is not None else 0.0,
        laser.angle_increment if laser is not None else 0.0,
        laser.range_min if laser is not None else 0.0,
        laser.range_max if laser is not None else 0.0,
        odom is not None,
        osec,
        onsec,
        odom.x if odom is not None else 0.0,
        odom.y if odom is not None else 0.0,
        odom.a if odom is not None else 0.0,
        pose.a if pose is not None else 0.0,
        gt.a if gt is not None else 0.0,
    )


def _encode_scan(laser: LaserScan) -> bytes:
    ranges = laser.ranges
    n = ranges.size
    cdr = _CdrBuffer()
    cdr.header(laser.t_ns, schema.LASER_FRAME)
    angle_max = laser.angle_min + max(n - 1, 0) * laser.angle_increment
    limits = (laser.angle_min, angle_max, laser.angle_increment, 0.0, 0.0)
    cdr.put(_F32X7, 4, *limits, laser.range_min, laser.range_max)
    cdr.buf += _U32.pack(n)
    cdr.buf += ranges.astype("<f4", copy=False).tobytes()
    cdr.buf += _U32.pack(0)  # no intensities
    return cdr.finish()


def _encode_odometry(odom: Odometry) -> bytes:
    cdr = _CdrBuffer()
    cdr.header(odom.t_ns, schema.ODOM_FRAME)
    cdr.string("")  # child_frame_id, empty as in 2020
    cdr.put(_F64X7, 8, odom.x, odom.y, 0.0, *_quaternion(odom.a))
    cdr.buf += _ZEROS_36  # pose covariance
    cdr.buf += _ZEROS_6  # twist
    cdr.buf += _ZEROS_36  # twist covariance
    return cdr.finish()


def _encode_string(text: str) -> bytes:
    cdr = _CdrBuffer()
    cdr.string(text)
    return cdr.finish()


def _encode_pose(pose: PoseEstimate, t_ns: int) -> bytes:
    cdr = _CdrBuffer()
    cdr.header(t_ns, pose.frame)
    cdr.put(_F64X7, 8, pose.x, pose.y, 0.0, *_quaternion(pose.a))
    covariance = np.zeros(36, "<f8")
    covariance[0] = covariance[7] = pose.sigma_xy_m * pose.sigma_xy_m
    covariance[35] = pose.sigma_a_rad * pose.sigma_a_rad
    cdr.buf += covariance.tobytes()
    return cdr.finish()


def _encode_pose_stamped(pose: Pose2, t_ns: int) -> bytes:
    cdr = _CdrBuffer()
    cdr.header(t_ns, "map")
    cdr.put(_F64X7, 8, pose.x, pose.y, 0.0, *_quaternion(pose.a))
    return cdr.finish()


def _encode_fsm(fsm: FsmStatus, t_ns: int) -> bytes:
    cdr = _CdrBuffer()
    cdr.time(t_ns)
    cdr.string(fsm.machine)
    cdr.string(fsm.state)
    cdr.buf += b"\x01" if fsm.event is not None else b"\x00"
    cdr.string(fsm.event or "")
    return cdr.finish()


def _encode_event(event: SimEvent) -> bytes:
    cdr = _CdrBuffer()
    cdr.time(event.t_ns)
    cdr.string(event.kind.value)
    cdr.string(event.detail)
    return cdr.finish()


def _sequence(cdr: _CdrBuffer, array: NDArray[Any], dtype: str) -> None:
    """A CDR sequence: u32 element count, then the elements aligned to their size (no padding
    when there are none, as rosbags and Fast-CDR write it)."""
    cdr.align(4)
    cdr.buf += _U32.pack(array.size)
    if array.size:
        cdr.align(np.dtype(dtype).itemsize)
        cdr.buf += np.ascontiguousarray(array, dtype=dtype).tobytes()


def _encode_links(links: LinkCosts, t_ns: int) -> bytes:
    cdr = _CdrBuffer()
    cdr.time(t_ns)
    _sequence(cdr, links.edges[:, 0], "<i4")
    _sequence(cdr, links.edges[:, 1], "<i4")
    _sequence(cdr, links.costs, "<f8")
    _sequence(cdr, np.asarray(links.path, dtype=np.int32), "<i4")
    return cdr.finish()


def _encode_debug(debug: DebugGeometry, t_ns: int) -> bytes:
    cdr = _CdrBuffer()
    cdr.time(t_ns)
    for name, trailing in _DEBUG_FIELDS:
        array: NDArray[np.float64] = getattr(debug, name)
        _check_shape(name, array, trailing)
        _sequence(cdr, array, "<f8")
    return cdr.finish()
