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
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.run.records import EventKind, SimEvent, TickRecord
from pico_replay.run.timing import StepTiming
from pico_stack.frames import (
    DEBUG_SHAPES,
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
    "decode_timing",
    "encode_messages",
    "encode_record",
    "ns_from_stamp",
    "stamp_from_ns",
    "undecodable_topic",
    "yaw_from_quaternion",
]

_NS_PER_S: Final = 1_000_000_000

#: (attribute, trailing shape) of each DebugGeometry array, in message order.
_DEBUG_FIELDS: Final = tuple(DEBUG_SHAPES.items())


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


def _serialize(msg: Any, msgtype: str) -> memoryview:
    data: memoryview = schema.typestore().serialize_cdr(msg, msgtype)
    return data


def encode_record(record: TickRecord) -> list[EncodedMessage]:
    """Serialize one tick into its message group, in the order of :data:`schema.TOPIC_TYPES`.

    Every message is packed directly (see "packing" below), byte for byte what the
    rosbags serializer writes.
    """
    return [EncodedMessage(*message) for message in encode_messages(record)]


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
    if _is_le(data):
        return _fsm_from_body(bytes(data[4 + 8 :]))  # after the encapsulation header and stamp
    msg = _deserialize(data, "pico_msgs/msg/FsmState")
    return FsmStatus(msg.machine, msg.state, msg.event if msg.has_event else None)


@functools.lru_cache(maxsize=256)
def _fsm_from_body(body: bytes) -> FsmStatus:
    """A pico_msgs/FsmState from what follows its stamp (states repeat tick after tick: cached;
    the inverse of :func:`_fsm_body`). Offsets are relative to the CDR body, which the stamp
    starts, so the machine name begins at 8."""
    machine, offset = _read_string(body, 0, 8)
    state, offset = _read_string(body, offset, 8 + offset)
    if offset >= len(body) or body[offset] > 1:
        raise ValueError("bad has_event flag in a FsmState")
    has_event = body[offset] == 1
    event, end = _read_string(body, offset + 1, 8 + offset + 1)
    if end != len(body):
        raise ValueError("trailing bytes after a FsmState")
    return FsmStatus(machine, state, event if has_event else None)


def _read_string(data: bytes, at: int, relative: int) -> tuple[str, int]:
    """The CDR string at ``at`` in ``data`` (at ``relative`` from the CDR body's start, for its
    alignment), and the position after it."""
    at += -relative % 4
    (length,) = _U32.unpack_from(data, at)
    start = at + 4
    if length == 0 or start + length > len(data) or data[start + length - 1] != 0:
        raise ValueError("bad string in a CDR message")
    return data[start : start + length - 1].decode("utf-8"), start + length


def _decode_debug(data: bytes | memoryview) -> DebugGeometry:
    """Decode one ``/stack/debug/geometry`` message.

    Its arrays are read-only views into one copy of the message (a few hundred bytes), which
    DebugGeometry keeps as they are; empty ones are shared.
    """
    if not _is_le(data):
        dm = _deserialize(data, "pico_msgs/msg/DebugGeometry")
        return DebugGeometry(
            **{name: getattr(dm, name).reshape((-1, *shape)) for name, shape in _DEBUG_FIELDS}
        )
    body = bytes(data)
    arrays = {}
    offset = 4 + 8  # after the encapsulation header and the stamp
    for name, shape in _DEBUG_FIELDS:
        offset += -offset % 4  # (offsets from 4 keep CDR's alignment: it counts from byte 4)
        (n,) = _U32.unpack_from(body, offset)
        offset += 4
        if n:
            offset += -(offset - 4) % 8
            arrays[name] = np.frombuffer(body, "<f8", n, offset).reshape((-1, *shape))
            offset += 8 * n
        else:
            arrays[name] = _EMPTY_DEBUG[name]
    if offset != len(body):
        raise ValueError("trailing bytes after a DebugGeometry")
    return DebugGeometry(**arrays)


#: The empty array of each DebugGeometry field, shared by the decoded messages (read-only).
_EMPTY_DEBUG: Final = MappingProxyType(
    {name: _readonly_copy(np.empty((0, *shape)), np.float64) for name, shape in _DEBUG_FIELDS}
)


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
        debug = _decode_debug(by_topic[schema.DEBUG])
    ground_truth: Pose2 | None = None
    if schema.GROUND_TRUTH in by_topic:
        x, y = _decode_pose_stamped_xy(by_topic[schema.GROUND_TRUTH])
        ground_truth = Pose2(x, y, t.ground_truth_yaw)
    timing = decode_timing(by_topic[schema.TIMING]) if schema.TIMING in by_topic else None
    return TickRecord(
        tick=Tick(index, t_ns, laser, odom),
        command=command,
        trace=Trace(pose=pose, fsm=fsm, links=links, debug=debug),
        ground_truth=ground_truth,
        events=tuple(events),
        timing=timing,
    )


def undecodable_topic(messages: Sequence[tuple[str, bytes | memoryview]]) -> str | None:
    """The topic of the first message of a tick group that does not decode on its own (for the
    error of a group that :func:`decode_group` could not decode); ``None`` if each one does."""
    decoders: dict[str, Callable[[bytes | memoryview], object]] = {
        schema.TICK: _decode_tick,
        schema.LASER: _decode_ranges,
        schema.CMD_VEL: _decode_twist,
        schema.SPEAK: lambda data: _deserialize(data, "std_msgs/msg/String"),
        schema.POSE: _decode_pose_with_covariance,
        schema.FSM: decode_fsm,
        schema.LINKS: lambda data: _deserialize(data, "pico_msgs/msg/LinkCosts"),
        schema.DEBUG: _decode_debug,
        schema.GROUND_TRUTH: _decode_pose_stamped_xy,
        schema.EVENTS: decode_event,
        schema.TIMING: decode_timing,
    }
    for topic, data in messages:
        decode = decoders.get(topic)
        if decode is None:
            continue
        try:
            decode(data)
        except Exception:  # any failure names the topic; the caller has the error itself
            return topic
    return None


def decode_timing(data: bytes | memoryview) -> StepTiming:
    """Decode one ``/stack/timing`` message (the inverse of :func:`_timing_body`)."""
    if not _is_le(data):
        m = _deserialize(data, "pico_msgs/msg/StackTiming")
        if len(m.components) != len(m.component_ns):
            raise ValueError("a StackTiming has as many components as times")
        return StepTiming(
            int(m.total_ns),
            tuple(str(n) for n in m.components),
            tuple(int(v) for v in m.component_ns),
            int(m.cost_ns),
        )
    body = bytes(data[4:])  # offsets below are relative to the CDR body
    (total,) = _I64.unpack_from(body, 8)
    (count,) = _U32.unpack_from(body, 16)
    offset = 20
    names = []
    for _ in range(count):
        name, offset = _read_string(body, offset, offset)
        names.append(name)
    offset += -offset % 4
    (n,) = _U32.unpack_from(body, offset)
    offset += 4
    if n != count:
        raise ValueError("a StackTiming has as many components as times")
    if n:
        offset += -offset % 8
    values = struct.unpack_from(f"<{n}q", body, offset)
    offset += 8 * n
    offset += -offset % 8
    (cost,) = _I64.unpack_from(body, offset)
    if offset + 8 != len(body):
        raise ValueError("trailing bytes after a StackTiming")
    return StepTiming(total, tuple(names), values, cost)


# -- fixed-layout decoders ------------------------------------------------------------------------
#
# The hot messages of every tick are decoded with struct instead of the generic rosbags
# deserializer (about 5x faster). Layout is OMG CDR (XCDR1) little endian as ROS 2 writes it: a
# 4-byte encapsulation header (00 01), then fields aligned to their size relative to the end of
# that header; a string is a u32 length (NUL included) followed by its bytes. Anything else (big
# endian) goes through rosbags. tests/pico_replay/log checks them against rosbags.

_CDR_LE: Final = b"\x00\x01"
_U32: Final = struct.Struct("<I")
_I64: Final = struct.Struct("<q")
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


# -- packing: ticks straight into MCAP Message records --------------------------------------------
#
# Every message of a tick is packed here, not by the rosbags serializer: the writer's budget is a
# tenth of a stack step (bench/log.py), and generic serialization is several microseconds per
# message. The layout rules are those of the decoders above. Each message type has one
# precompiled ``struct.Struct`` that holds the MCAP Message record head (opcode, record length,
# channel id, sequence, log time, publish time: https://mcap.dev/spec#message-op0x05) followed by
# the CDR body with its constant parts folded in (encapsulation header, frame ids, zero
# covariances, padding), so a message is one ``pack`` appended to the chunk (plus its arrays).
# CDR alignment counts from the end of the encapsulation header, so the unaligned MCAP head in
# front changes no byte of the body. tests/pico_replay/log checks every byte against rosbags.

_OP_MESSAGE: Final = 0x05
#: The Message record head: opcode, record length, channel id, sequence, log and publish time.
_HEAD: Final = "<BQHIQQ"
_HEAD_SIZE: Final = struct.calcsize(_HEAD)
#: What a Message record's length counts besides the data: channel id, sequence and two times.
_HEAD_FIXED: Final = _HEAD_SIZE - 9
_CDR_HEAD: Final = b"\x00\x01\x00\x00"
_U32_PAD4: Final = struct.Struct("<I4x")  # a sequence count followed by padding to 8
_ZERO_U32: Final = bytes(4)
_F4: Final = np.dtype("<f4")
_F8: Final = np.dtype("<f8")
_I4: Final = np.dtype("<i4")


def _frame_field(frame: str, next_align: int) -> bytes:
    """The ``frame_id`` of a std_msgs/Header (u32 length, UTF-8 and NUL), padded so that the next
    field is aligned to ``next_align``: the constant part of a header after its stamp, which
    ends at offset 8 of the CDR body."""
    text = frame.encode("utf-8") + b"\x00"
    return _U32.pack(len(text)) + text + bytes(-(12 + len(text)) % next_align)


#: The start of a Message record of constant length: opcode, record length, channel id. Packed
#: once per channel (``_PREFIX.size`` = 11 bytes, the ``11s`` of the packers below).
_PREFIX: Final = struct.Struct("<BQH")
#: What follows the channel id in a message stamped with the tick (packed once per tick):
#: sequence, log time, publish time (= log time), the CDR encapsulation header and the stamp of
#: a std_msgs/Header or of the message itself. Its first 24 bytes end with the CDR header.
_HEAD_STAMP: Final = struct.Struct("<IQQ4siI")
_HEAD_CDR: Final = 24
#: The CDR header and a stamp, how a pico_msgs/SimEvent begins.
_HEAD_TIME: Final = struct.Struct("<4siI")
#: A stamped message whose body is appended after this: opcode, length, channel, head and stamp.
_STAMPED: Final = struct.Struct("<BQH32s")
_STAMPED_LENGTH: Final = _STAMPED.size - 9
#: A message whose body is appended after this: opcode, length, channel, sequence, log and
#: publish time.
_BARE: Final = struct.Struct(_HEAD)

# In the packers, zero floats (z, the x and y of a planar quaternion, zero covariances, unused
# scan times) are padding: IEEE-754 +0.0 is all zero bytes.

#: pico_msgs/Tick after the prefix and the head up to the CDR header (the layout of ``_TICK``).
_M_TICK: Final = struct.Struct("<11s24s" + _TICK.format[1:])
_TICK_LENGTH: Final = _M_TICK.size - 9
#: geometry_msgs/Twist: linear x, y, (z, angular x, y), angular z.
_M_TWIST: Final = struct.Struct("<11s24s2d24xd")
_TWIST_LENGTH: Final = _M_TWIST.size - 9
#: sensor_msgs/LaserScan in LASER_FRAME, with its own stamp as publish time: angle min, max and
#: increment, (time increment, scan time), range min and max, the ranges' count; the ranges
#: follow, then an empty intensities sequence.
_SCAN_FRAME: Final = _frame_field(schema.LASER_FRAME, 4)
_M_SCAN: Final = struct.Struct(f"{_HEAD}4siI{len(_SCAN_FRAME)}s3f8x2fI")
_SCAN_LENGTH: Final = _M_SCAN.size - 9
#: nav_msgs/Odometry in ODOM_FRAME with its own stamp as publish time, an empty child_frame_id
#: (as in 2020), the planar pose (x, y, quaternion z, w), then zero covariance, twist and twist
#: covariance (36 + 6 + 36 float64).
_ODOM_FRAME: Final = _frame_field(schema.ODOM_FRAME, 4) + _U32.pack(1) + bytes(4)
_M_ODOMETRY: Final = struct.Struct(f"<11sIQQ4siI{len(_ODOM_FRAME)}s2d24x2d{(36 + 6 + 36) * 8}x")
_ODOMETRY_LENGTH: Final = _M_ODOMETRY.size - 9
#: geometry_msgs/PoseStamped in "map": the planar pose.
_MAP_FRAME: Final = _frame_field("map", 8)
_M_POSE_STAMPED: Final = struct.Struct(f"<11s32s{len(_MAP_FRAME)}s2d24x2d")
_POSE_STAMPED_LENGTH: Final = _M_POSE_STAMPED.size - 9
#: std_msgs/msg/Empty: the one placeholder byte ROS 2 gives an empty struct, padded.
_EMPTY_MSG: Final = b"\x00\x01\x00\x00\x00"


@functools.lru_cache(maxsize=64)
def _pose_wc(frame: str) -> tuple[struct.Struct, bytes]:
    """The packer of a PoseWithCovarianceStamped in ``frame`` and the frame's field: the planar
    pose, then the covariance with only its entries 0 (xx), 7 (yy) and 35 (yaw-yaw) set."""
    field = _frame_field(frame, 8)
    return struct.Struct(f"<11s32s{len(field)}s2d24x2dd48xd216xd"), field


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


def _sequence(buf: bytearray, offset: int, array: NDArray[Any], dtype: np.dtype[Any]) -> int:
    """Append a CDR sequence at ``offset`` (relative to the CDR body, a multiple of 4) to
    ``buf``: u32 element count, then the elements aligned to their size (no padding when there
    are none, as rosbags and Fast-CDR write it). Returns the offset after it."""
    if not array.size:
        buf += _ZERO_U32
        return offset + 4
    data = (array if array.dtype == dtype else array.astype(dtype)).tobytes()  # C order
    if dtype.itemsize == 8 and offset % 8 == 0:  # the count leaves the elements 4 bytes short
        buf += _U32_PAD4.pack(array.size)
        offset += 8
    else:
        buf += _U32.pack(array.size)
        offset += 4
    buf += data
    return offset + len(data)


def _links_body(links: LinkCosts) -> bytes:
    """A pico_msgs/LinkCosts after its stamp."""
    buf = bytearray()
    offset = _sequence(buf, 8, links.edges[:, 0], _I4)
    offset = _sequence(buf, offset, links.edges[:, 1], _I4)
    offset = _sequence(buf, offset, links.costs, _F8)
    _sequence(buf, offset, np.asarray(links.path, dtype=_I4), _I4)
    return bytes(buf)


def _debug_counts(sizes: tuple[int, ...]) -> tuple[bytes, ...]:
    """The count (and the padding after it) of each float64 sequence of a DebugGeometry with
    the given element counts: the bytes between its arrays."""
    heads = []
    aligned_8 = True  # the next count starts at a multiple of 8 (relative); else at 4 mod 8
    for n in sizes:
        if n:
            heads.append(_U32_PAD4.pack(n) if aligned_8 else _U32.pack(n))
            aligned_8 = True
        else:
            heads.append(_ZERO_U32)
            aligned_8 = not aligned_8
    return tuple(heads)


#: :func:`_debug_counts` by element counts (they repeat from tick to tick); emptied when full.
_DEBUG_COUNTS: dict[tuple[int, ...], tuple[bytes, ...]] = {}


def _debug_body(debug: DebugGeometry) -> bytes:
    """A pico_msgs/DebugGeometry after its stamp (DebugGeometry checks the shapes)."""
    # The order of _DEBUG_FIELDS, spelled out: this runs every tick.
    arrays = (
        debug.segments_in_robot,
        debug.corners_in_robot,
        debug.corner_convex,
        debug.gaps_in_robot,
        debug.setpoint_in_robot,
        debug.particles_in_map,
    )
    seg, cor, cvx, gap, sp, par = arrays
    sizes = (seg.size, cor.size, cvx.size, gap.size, sp.size, par.size)
    heads = _DEBUG_COUNTS.get(sizes)
    if heads is None:
        if len(_DEBUG_COUNTS) >= 4096:
            _DEBUG_COUNTS.clear()
        heads = _DEBUG_COUNTS[sizes] = _debug_counts(sizes)
    h0, h1, h2, h3, h4, h5 = heads
    if seg.dtype is cor.dtype is cvx.dtype is gap.dtype is sp.dtype is par.dtype is _F8 or all(
        array.dtype == _F8 for array in arrays
    ):
        try:  # the arrays joined through the buffer protocol, as they are
            return b"".join((h0, seg, h1, cor, h2, cvx, h3, gap, h4, sp, h5, par))  # type: ignore[arg-type]
        except TypeError:  # an array that is not C-contiguous
            pass
    return b"".join(part for pair in zip(heads, map(_f8, arrays), strict=True) for part in pair)


def _f8(array: NDArray[Any]) -> bytes:
    """The elements of ``array`` as little-endian float64, in C order."""
    return np.ascontiguousarray(array, dtype=_F8).tobytes()


@functools.lru_cache(maxsize=64)
def _timing_names(names: tuple[str, ...]) -> tuple[bytes, int]:
    """The ``components`` sequence of a pico_msgs/StackTiming (it starts at relative offset 16,
    after the stamp and total_ns) and the relative offset after it (names repeat every tick)."""
    out, offset = _U32.pack(len(names)), 20
    for name in names:
        part, offset = _cdr_string(name, offset)
        out += part
    return out, offset


def _timing_body(timing: StepTiming) -> bytes:
    """A pico_msgs/StackTiming after its stamp."""
    names, offset = _timing_names(timing.names)
    values = timing.component_ns
    n = len(values)
    if n != len(timing.names):
        raise ValueError("a StepTiming has as many components as times")
    pad = -offset % 4
    parts = [_I64.pack(timing.total_ns), names, bytes(pad), _U32.pack(n)]
    offset += pad + 4
    if n:
        pad = -offset % 8
        parts += [bytes(pad), struct.pack(f"<{n}q", *values)]
        offset += pad + 8 * n
    parts += [bytes(-offset % 8), _I64.pack(timing.cost_ns)]
    return b"".join(parts)


def _event_body(event: SimEvent) -> bytes:
    kind, offset = _cdr_string(event.kind.value, 8)
    detail, _ = _cdr_string(event.detail, offset)
    return kind + detail


#: Index of each topic in :data:`schema.TOPIC_TYPES` (a packer's channel slots).
_TOPICS: Final = tuple(schema.TOPIC_TYPES)
(
    _S_TICK,
    _S_LASER,
    _S_ODOM,
    _S_CMD_VEL,
    _S_SPEAK,
    _S_OPEN_DOOR,
    _S_POSE,
    _S_FSM,
    _S_LINKS,
    _S_DEBUG,
    _S_GROUND_TRUTH,
    _S_EVENTS,
    _S_TIMING,
) = (
    _TOPICS.index(topic)
    for topic in (
        schema.TICK,
        schema.LASER,
        schema.ODOM,
        schema.CMD_VEL,
        schema.SPEAK,
        schema.OPEN_DOOR,
        schema.POSE,
        schema.FSM,
        schema.LINKS,
        schema.DEBUG,
        schema.GROUND_TRUTH,
        schema.EVENTS,
        schema.TIMING,
    )
)
#: A channel as a packer uses it: its id and its message index in the open chunk (flat
#: ``log time, offset`` pairs), a list the packer keeps.
Channel = tuple[int, list[int]]
#: A channel slot of a packer: id, message index, and the prefix of its messages when their
#: length is constant (else empty).
_Slot = tuple[int, list[int], bytes]
#: Record length of each topic's messages when constant (the others have none).
_FIXED_LENGTH: Final = {
    _S_TICK: _TICK_LENGTH,
    _S_ODOM: _ODOMETRY_LENGTH,
    _S_CMD_VEL: _TWIST_LENGTH,
    _S_GROUND_TRUTH: _POSE_STAMPED_LENGTH,
}


class TickPacker:
    """Packs ticks as MCAP Message records into a chunk: the log writer's per-tick path.

    ``channel(topic)`` gives the :data:`Channel` of a topic. It is called once per topic, on its
    first message, before that message is packed, and may append records (the channel's schema
    and channel records) to the chunk itself.
    """

    def __init__(self, channel: Callable[[str], Channel]) -> None:
        self._channel = channel
        self._slots: list[_Slot | None] = [None] * len(_TOPICS)
        #: pose frame -> packer, frame field and prefix of /stack/pose messages in it
        self._poses: dict[str, tuple[struct.Struct, bytes, bytes]] = {}

    def _new(self, slot: int) -> _Slot:
        channel_id, entries = self._channel(_TOPICS[slot])
        length = _FIXED_LENGTH.get(slot)
        prefix = b"" if length is None else _PREFIX.pack(_OP_MESSAGE, length, channel_id)
        new = self._slots[slot] = (channel_id, entries, prefix)
        return new

    def _pose(self, frame: str) -> tuple[struct.Struct, bytes, bytes]:
        channel_id = (self._slots[_S_POSE] or self._new(_S_POSE))[0]
        packer, field = _pose_wc(frame)
        pose = self._poses[frame] = (
            packer,
            field,
            _PREFIX.pack(_OP_MESSAGE, packer.size - 9, channel_id),
        )
        return pose

    def pack(self, record: TickRecord, log_time: int, chunk: bytearray) -> None:
        """Append the messages of ``record`` to ``chunk``, in the order of
        :data:`schema.TOPIC_TYPES`, and each one's ``log time, offset`` to its channel's index.

        Every message gets ``log_time`` and ``sequence = tick.index``; sensor messages and events
        keep their own stamp as publish time, clamped at 0 (MCAP times are unsigned).
        """
        slots = self._slots
        tick, command, trace = record.tick, record.command, record.trace
        sequence, t_ns = tick.index, tick.t_ns
        sec, nanosec = divmod(t_ns, _NS_PER_S)
        head_stamp = _HEAD_STAMP.pack(sequence, log_time, log_time, _CDR_HEAD, sec, nanosec)
        head_cdr = head_stamp[:_HEAD_CDR]
        laser, odom, pose, gt = tick.laser, tick.odom, trace.pose, record.ground_truth

        _, entries, prefix = slots[_S_TICK] or self._new(_S_TICK)
        entries += (log_time, len(chunk))
        if laser is None:
            lsec = lnsec = 0
            angle_min = increment = range_min = range_max = 0.0
        else:
            lsec, lnsec = divmod(laser.t_ns, _NS_PER_S)
            angle_min, increment = laser.angle_min, laser.angle_increment
            range_min, range_max = laser.range_min, laser.range_max
        if odom is None:
            osec = onsec = 0
            odom_x = odom_y = odom_a = 0.0
        else:
            osec, onsec = divmod(odom.t_ns, _NS_PER_S)
            odom_x, odom_y, odom_a = odom.x, odom.y, odom.a
        chunk += _M_TICK.pack(
            prefix,
            head_cdr,
            sequence,
            sec,
            nanosec,
            laser is not None,
            lsec,
            lnsec,
            angle_min,
            increment,
            range_min,
            range_max,
            odom is not None,
            osec,
            onsec,
            odom_x,
            odom_y,
            odom_a,
            pose.a if pose is not None else 0.0,
            gt.a if gt is not None else 0.0,
        )
        if laser is not None:
            channel, entries, _ = slots[_S_LASER] or self._new(_S_LASER)
            entries += (log_time, len(chunk))
            ranges = laser.ranges
            if ranges.dtype is not _F4 and ranges.dtype != _F4:
                ranges = ranges.astype(_F4)
            n = ranges.size
            chunk += _M_SCAN.pack(
                _OP_MESSAGE,
                _SCAN_LENGTH + 4 * n + 4,
                channel,
                sequence,
                log_time,
                laser.t_ns if laser.t_ns > 0 else 0,
                _CDR_HEAD,
                lsec,
                lnsec,
                _SCAN_FRAME,
                angle_min,
                angle_min + max(n - 1, 0) * increment,  # angle_max
                increment,
                range_min,
                range_max,
                n,
            )
            try:
                chunk.extend(ranges)  # through the buffer protocol
            except TypeError:  # not C-contiguous
                chunk.extend(np.ascontiguousarray(ranges))
            chunk += _ZERO_U32  # no intensities
        if odom is not None:
            _, entries, prefix = slots[_S_ODOM] or self._new(_S_ODOM)
            entries += (log_time, len(chunk))
            half = 0.5 * odom_a
            chunk += _M_ODOMETRY.pack(
                prefix,
                sequence,
                log_time,
                odom.t_ns if odom.t_ns > 0 else 0,
                _CDR_HEAD,
                osec,
                onsec,
                _ODOM_FRAME,
                odom_x,
                odom_y,
                math.sin(half),
                math.cos(half),
            )
        _, entries, prefix = slots[_S_CMD_VEL] or self._new(_S_CMD_VEL)
        entries += (log_time, len(chunk))
        chunk += _M_TWIST.pack(prefix, head_cdr, command.vx, command.vy, command.va)
        if command.speak is not None:
            body = _CDR_HEAD + _cdr_string(command.speak, 0)[0]
            self._bytes(_S_SPEAK, sequence, log_time, log_time, body, chunk)
        if command.open_door:
            self._bytes(_S_OPEN_DOOR, sequence, log_time, log_time, _EMPTY_MSG, chunk)
        if pose is not None:
            packer, field, prefix = self._poses.get(pose.frame) or self._pose(pose.frame)
            (slots[_S_POSE] or self._new(_S_POSE))[1].extend((log_time, len(chunk)))
            sigma_xy, sigma_a, half = pose.sigma_xy_m, pose.sigma_a_rad, 0.5 * pose.a
            variance_xy = sigma_xy * sigma_xy
            chunk += packer.pack(
                prefix,
                head_stamp,
                field,
                pose.x,
                pose.y,
                math.sin(half),
                math.cos(half),
                variance_xy,
                variance_xy,
                sigma_a * sigma_a,
            )
        fsm, links, debug = trace.fsm, trace.links, trace.debug
        if fsm is not None:
            channel, entries, _ = slots[_S_FSM] or self._new(_S_FSM)
            entries += (log_time, len(chunk))
            body = _fsm_body(fsm.machine, fsm.state, fsm.event)
            chunk += _STAMPED.pack(_OP_MESSAGE, _STAMPED_LENGTH + len(body), channel, head_stamp)
            chunk += body
        if links is not None:
            channel, entries, _ = slots[_S_LINKS] or self._new(_S_LINKS)
            entries += (log_time, len(chunk))
            body = _links_body(links)
            chunk += _STAMPED.pack(_OP_MESSAGE, _STAMPED_LENGTH + len(body), channel, head_stamp)
            chunk += body
        if debug is not None:
            channel, entries, _ = slots[_S_DEBUG] or self._new(_S_DEBUG)
            entries += (log_time, len(chunk))
            body = _debug_body(debug)
            chunk += _STAMPED.pack(_OP_MESSAGE, _STAMPED_LENGTH + len(body), channel, head_stamp)
            chunk += body
        if gt is not None:
            _, entries, prefix = slots[_S_GROUND_TRUTH] or self._new(_S_GROUND_TRUTH)
            entries += (log_time, len(chunk))
            half = 0.5 * gt.a
            chunk += _M_POSE_STAMPED.pack(
                prefix, head_stamp, _MAP_FRAME, gt.x, gt.y, math.sin(half), math.cos(half)
            )
        for event in record.events:
            stamp = event.t_ns
            body = _HEAD_TIME.pack(_CDR_HEAD, *divmod(stamp, _NS_PER_S)) + _event_body(event)
            self._bytes(_S_EVENTS, sequence, log_time, stamp if stamp > 0 else 0, body, chunk)
        timing = record.timing
        if timing is not None:
            channel, entries, _ = slots[_S_TIMING] or self._new(_S_TIMING)
            entries += (log_time, len(chunk))
            body = _timing_body(timing)
            chunk += _STAMPED.pack(_OP_MESSAGE, _STAMPED_LENGTH + len(body), channel, head_stamp)
            chunk += body

    def _bytes(
        self,
        slot: int,
        sequence: int,
        log_time: int,
        publish_time: int,
        body: bytes,
        chunk: bytearray,
    ) -> None:
        """Append a message whose CDR body is ``body``."""
        channel, entries, _ = self._slots[slot] or self._new(slot)
        entries += (log_time, len(chunk))
        chunk += _BARE.pack(
            _OP_MESSAGE, _HEAD_FIXED + len(body), channel, sequence, log_time, publish_time
        )
        chunk += body


def encode_messages(record: TickRecord) -> list[tuple[str, bytes, int]]:
    """:func:`encode_record` as plain ``(topic, data, publish_time)`` tuples.

    The messages :class:`TickPacker` writes, cut out of their records.
    """
    chunk = bytearray()
    offsets: list[tuple[int, str]] = []
    channels: dict[str, Channel] = {}

    def channel(topic: str) -> Channel:
        channels[topic] = (len(channels) + 1, [])
        return channels[topic]

    TickPacker(channel).pack(record, 0, chunk)
    for topic, (_, entries) in channels.items():
        offsets += ((offset, topic) for offset in entries[1::2])
    offsets.sort()
    tick = record.tick
    stamps = {schema.LASER: tick.laser, schema.ODOM: tick.odom}
    events = iter(record.events)
    out = []
    ends = [offset for offset, _ in offsets[1:]] + [len(chunk)]
    for (start, topic), end in zip(offsets, ends, strict=True):
        if topic == schema.EVENTS:
            publish_time = next(events).t_ns
        else:
            stamped = stamps.get(topic)
            publish_time = tick.t_ns if stamped is None else stamped.t_ns
        out.append((topic, bytes(chunk[start + _HEAD_SIZE : end]), publish_time))
    return out
