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
from typing import Any, Final, NamedTuple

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
    "check_debug_shapes",
    "decode_group",
    "encode_messages",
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


class EncodedMessage(NamedTuple):
    """One serialized message of a tick group; ``publish_time`` is the message's own stamp.

    A named tuple rather than a frozen dataclass: eight or more are built per tick, and a frozen
    dataclass costs about a microsecond each to construct.
    """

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


def check_debug_shapes(debug: DebugGeometry) -> None:
    """Raise ``ValueError`` if an array of ``debug`` does not have its documented shape."""
    for name, trailing in _DEBUG_FIELDS:
        array: NDArray[np.float64] = getattr(debug, name)
        if array.shape[1:] != trailing or not array.ndim:
            _check_shape(name, array, trailing)


def encode_record(record: TickRecord) -> list[EncodedMessage]:
    """Serialize one tick into its message group, in the order of :data:`schema.TOPIC_TYPES`.

    Every message is packed directly (see "fixed-layout encoders" below), byte for byte what the
    rosbags serializer writes. Raises ``ValueError`` if debug arrays do not have their documented
    shapes (they would not come back as they went in).
    """
    if record.trace.debug is not None:
        check_debug_shapes(record.trace.debug)
    return [EncodedMessage(*message) for message in encode_messages(record)]


def encode_messages(record: TickRecord) -> list[tuple[str, bytes, int]]:
    """:func:`encode_record` as plain ``(topic, data, publish_time)`` tuples, for the writer's
    per-tick path (building the named tuples costs as much as packing the small messages).

    The debug arrays must have been checked with :func:`check_debug_shapes` (the writer does so
    when the tick is written, before it is encoded in a batch).
    """
    tick, command, trace = record.tick, record.command, record.trace
    t_ns = tick.t_ns
    sec, nanosec = divmod(t_ns, _NS_PER_S)
    laser, odom, pose, gt = tick.laser, tick.odom, trace.pose, record.ground_truth
    out = [(schema.TICK, _encode_tick(record, sec, nanosec), t_ns)]
    if laser is not None:
        out.append((schema.LASER, _encode_scan(laser), laser.t_ns))
    if odom is not None:
        out.append((schema.ODOM, _encode_odometry(odom), odom.t_ns))
    twist = _CDR_HEAD + _TWIST.pack(command.vx, command.vy, 0.0, 0.0, 0.0, command.va)
    out.append((schema.CMD_VEL, twist, t_ns))
    if command.speak is not None:
        out.append((schema.SPEAK, _encode_string(command.speak), t_ns))
    if command.open_door:
        out.append((schema.OPEN_DOOR, _EMPTY_MSG, t_ns))
    if pose is not None:
        out.append((schema.POSE, _encode_pose(pose, sec, nanosec), t_ns))
    fsm, links, debug = trace.fsm, trace.links, trace.debug
    if fsm is not None or links is not None or debug is not None:
        stamp = _HEAD_TIME.pack(_CDR_HEAD, sec, nanosec)  # how these three messages begin
        if fsm is not None:
            out.append((schema.FSM, stamp + _fsm_body(fsm.machine, fsm.state, fsm.event), t_ns))
        if links is not None:
            out.append((schema.LINKS, _encode_links(links, stamp), t_ns))
        if debug is not None:
            out.append((schema.DEBUG, _encode_debug(debug, stamp), t_ns))
    if gt is not None:
        out.append((schema.GROUND_TRUTH, _encode_pose_stamped(gt, sec, nanosec), t_ns))
    if record.events:
        out.extend((schema.EVENTS, _encode_event(e), e.t_ns) for e in record.events)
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


# -- fixed-layout encoders ------------------------------------------------------------------------
#
# Every message of a tick is packed here, not by the rosbags serializer: the writer's budget is a
# tenth of a stack step (bench/log.py), and generic serialization is several microseconds per
# message. The layout rules are those of the decoders above. Where a message has a constant part
# (frame ids, the encapsulation header, zero covariances and padding) it is folded into one
# precompiled ``struct.Struct`` per message type, so a message is one ``pack`` call (plus one
# ``bytes.join`` for its arrays). tests/pico_replay/log checks every byte against rosbags.

_CDR_HEAD: Final = b"\x00\x01\x00\x00"
_HEAD_TIME: Final = struct.Struct("<4siI")
_U32_PAD4: Final = struct.Struct("<I4x")  # a sequence count followed by padding to 8
_ZERO_U32: Final = bytes(4)
_F4: Final = np.dtype("<f4")
_F8: Final = np.dtype("<f8")
_I4: Final = np.dtype("<i4")


def _header_format(frame: str, next_align: int) -> tuple[str, bytes]:
    """Struct format (no byte-order prefix) of the encapsulation header and a std_msgs/Header
    with the given ``frame_id``, padded so that the next field is aligned to ``next_align``;
    and the frame's bytes (NUL included), which ``pack`` takes after ``sec, nanosec, length``.

    Offsets count from the end of the 4-byte encapsulation header: stamp at 0, frame length at 8,
    frame text at 12.
    """
    text = frame.encode("utf-8") + b"\x00"
    pad = -(12 + len(text)) % next_align
    return f"4siII{len(text)}s{pad}x", text


def _stamped(frame: str, next_align: int, body: str) -> tuple[struct.Struct, bytes]:
    head, text = _header_format(frame, next_align)
    return struct.Struct("<" + head + body), text


# sensor_msgs/LaserScan in LASER_FRAME: 7 float32 (angles, times, range limits), ranges' count;
# the ranges follow, then an empty intensities sequence.
_SCAN, _SCAN_FRAME = _stamped(schema.LASER_FRAME, 4, "7fI")
# nav_msgs/Odometry in ODOM_FRAME, empty child_frame_id, pose (7 float64), then zero pose
# covariance, twist and twist covariance (36 + 6 + 36 float64).
_ODOMETRY, _ODOM_FRAME = _stamped(schema.ODOM_FRAME, 4, f"I1s3x7d{(36 + 6 + 36) * 8}x")
# geometry_msgs/PoseStamped in "map": pose (7 float64).
_POSE_STAMPED, _MAP_FRAME = _stamped("map", 8, "7d")
#: The body of a PoseWithCovarianceStamped: pose (7 float64) and the covariance with only its
#: entries 0 (xx), 7 (yy) and 35 (yaw-yaw) set.
_POSE_WC_BODY: Final = "7dd48xd216xd"


@functools.lru_cache(maxsize=64)
def _pose_wc(frame: str) -> tuple[struct.Struct, bytes]:
    """The packer of a PoseWithCovarianceStamped in ``frame`` (frames repeat: cached)."""
    return _stamped(frame, 8, _POSE_WC_BODY)


def _cdr_string(text: str, offset: int) -> tuple[bytes, int]:
    """A CDR string starting at ``offset`` (relative), padding included; and the offset after."""
    data = text.encode("utf-8")
    pad = -offset % 4
    out = bytes(pad) + _U32.pack(len(data) + 1) + data + b"\x00"
    return out, offset + len(out)


@functools.lru_cache(maxsize=256)
def _fsm_body(machine: str, state: str, event: str | None) -> bytes:
    """Everything of a pico_msgs/FsmState after its stamp (states repeat tick after tick)."""
    out, offset = _cdr_string(machine, 8)
    more, offset = _cdr_string(state, offset)
    out += more + (b"\x00" if event is None else b"\x01")
    more, offset = _cdr_string(event or "", offset + 1)
    return out + more


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def _encode_tick(record: TickRecord, sec: int, nanosec: int) -> bytes:
    tick, pose, gt = record.tick, record.trace.pose, record.ground_truth
    laser, odom = tick.laser, tick.odom
    lsec, lnsec = divmod(laser.t_ns, _NS_PER_S) if laser is not None else (0, 0)
    osec, onsec = divmod(odom.t_ns, _NS_PER_S) if odom is not None else (0, 0)
    return _CDR_HEAD + _TICK.pack(
        tick.index,
        sec,
        nanosec,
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
    ranges = np.ascontiguousarray(laser.ranges, dtype=_F4)
    n = ranges.size
    sec, nanosec = divmod(laser.t_ns, _NS_PER_S)
    angle_min, increment = laser.angle_min, laser.angle_increment
    angle_max = angle_min + max(n - 1, 0) * increment
    head = _SCAN.pack(
        _CDR_HEAD,
        sec,
        nanosec,
        len(_SCAN_FRAME),
        _SCAN_FRAME,
        angle_min,
        angle_max,
        increment,
        0.0,
        0.0,
        laser.range_min,
        laser.range_max,
        n,
    )
    return b"".join((head, ranges.data, _ZERO_U32))  # ranges, then no intensities


def _encode_odometry(odom: Odometry) -> bytes:
    sec, nanosec = divmod(odom.t_ns, _NS_PER_S)
    half = 0.5 * odom.a
    return _ODOMETRY.pack(
        _CDR_HEAD,
        sec,
        nanosec,
        len(_ODOM_FRAME),
        _ODOM_FRAME,
        1,  # child_frame_id: "", empty as in 2020
        b"\x00",
        odom.x,
        odom.y,
        0.0,
        0.0,
        0.0,
        math.sin(half),
        math.cos(half),
    )


def _encode_string(text: str) -> bytes:
    return _CDR_HEAD + _cdr_string(text, 0)[0]


def _encode_pose(pose: PoseEstimate, sec: int, nanosec: int) -> bytes:
    packer, frame = _pose_wc(pose.frame)
    sigma_xy, sigma_a = pose.sigma_xy_m, pose.sigma_a_rad
    variance_xy = sigma_xy * sigma_xy
    return packer.pack(
        _CDR_HEAD,
        sec,
        nanosec,
        len(frame),
        frame,
        pose.x,
        pose.y,
        0.0,
        *_quaternion(pose.a),
        variance_xy,
        variance_xy,
        sigma_a * sigma_a,
    )


def _encode_pose_stamped(pose: Pose2, sec: int, nanosec: int) -> bytes:
    return _POSE_STAMPED.pack(
        _CDR_HEAD,
        sec,
        nanosec,
        len(_MAP_FRAME),
        _MAP_FRAME,
        pose.x,
        pose.y,
        0.0,
        *_quaternion(pose.a),
    )


def _encode_event(event: SimEvent) -> bytes:
    kind, offset = _cdr_string(event.kind.value, 8)
    detail, _ = _cdr_string(event.detail, offset)
    return _HEAD_TIME.pack(_CDR_HEAD, *divmod(event.t_ns, _NS_PER_S)) + kind + detail


def _sequence(parts: list[bytes], offset: int, array: NDArray[Any], dtype: np.dtype[Any]) -> int:
    """Append a CDR sequence at ``offset`` (relative, a multiple of 4) to ``parts``: u32 element
    count, then the elements aligned to their size (no padding when there are none, as rosbags
    and Fast-CDR write it). Returns the offset after it."""
    if not array.size:
        parts.append(_ZERO_U32)
        return offset + 4
    data = (array if array.dtype == dtype else array.astype(dtype)).tobytes()  # C order
    if dtype.itemsize == 8 and offset % 8 == 0:  # the count leaves the elements 4 bytes short
        parts.append(_U32_PAD4.pack(array.size))
        offset += 8
    else:
        parts.append(_U32.pack(array.size))
        offset += 4
    parts.append(data)
    return offset + len(data)


def _encode_links(links: LinkCosts, stamp: bytes) -> bytes:
    """A pico_msgs/LinkCosts after ``stamp``, its encapsulation header and header stamp."""
    parts = [stamp]
    offset = _sequence(parts, 8, links.edges[:, 0], _I4)
    offset = _sequence(parts, offset, links.edges[:, 1], _I4)
    offset = _sequence(parts, offset, links.costs, _F8)
    _sequence(parts, offset, np.asarray(links.path, dtype=_I4), _I4)
    return b"".join(parts)


def _encode_debug(debug: DebugGeometry, stamp: bytes) -> bytes:
    """A pico_msgs/DebugGeometry after ``stamp`` (as :func:`_encode_links`); shapes checked."""
    # _sequence unrolled for float64 arrays: this message has six sequences, most short.
    parts = [stamp]
    aligned_8 = True  # the next count starts at a multiple of 8 (relative); else at 4 mod 8
    array: NDArray[np.float64]
    for array in (  # the order of _DEBUG_FIELDS
        debug.segments_in_robot,
        debug.corners_in_robot,
        debug.corner_convex,
        debug.gaps_in_robot,
        debug.setpoint_in_robot,
        debug.particles_in_map,
    ):
        n = array.size
        if not n:
            parts.append(_ZERO_U32)
            aligned_8 = not aligned_8
            continue
        parts.append(_U32_PAD4.pack(n) if aligned_8 else _U32.pack(n))
        if array.dtype is not _F8 and array.dtype != _F8:
            parts.append(array.astype(_F8).tobytes())
        else:
            parts.append(array.tobytes())
        aligned_8 = True
    return b"".join(parts)
