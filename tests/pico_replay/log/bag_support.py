"""Robot recordings written here, for the importer tests: ROS 1 bags (``rosbags.rosbag1``), ROS 2
bag directories with sqlite3 or MCAP storage (``rosbags.rosbag2``), bare MCAP files (``mcap``'s
writer), messages serialised by ``rosbags`` typestores, and the ways real files go wrong
(truncated, empty, without type definitions, old format versions, a bad index)."""

from __future__ import annotations

import io
import math
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

LASER = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TF = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"
#: A vendor type that readers of a bag without type definitions do not know (the Neato's).
BUMP = "neato2_interfaces/msg/Bump"


class Kind(StrEnum):
    """The recordings the importer reads."""

    ros1 = "ros1"
    sqlite3 = "sqlite3"  # ROS 2 bag directory
    mcap_dir = "mcap_dir"  # ROS 2 bag directory with MCAP storage
    mcap = "mcap"  # a bare MCAP file


@dataclass(frozen=True, slots=True)
class Msg:
    """One message of a recording: arrival (record) time, topic, type and the message."""

    t_ns: int
    topic: str
    msgtype: str
    msg: Any


class Messages:
    """Builds messages of the ROS 1 (Noetic) or ROS 2 (Humble) types."""

    def __init__(self, *, ros1: bool) -> None:
        self.ros1 = ros1
        self.store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        self.custom = get_typestore(Stores.EMPTY)  # vendor types, kept out of the shared stores
        self.custom.register(get_types_from_msg("bool left_front\nbool right_front", BUMP))
        if TF not in self.store.types:  # Noetic's store has tf2_msgs' dependencies, not it
            self.store.register(
                get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF)
            )
        self.t = self.store.types

    def header(self, ns: int, frame: str) -> Any:
        stamp = self.t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        header = self.t["std_msgs/msg/Header"]
        if self.ros1:
            return header(seq=0, stamp=stamp, frame_id=frame)
        return header(stamp=stamp, frame_id=frame)

    def scan(
        self,
        ns: int,
        ranges: Sequence[float] | np.ndarray,
        *,
        angle_min: float = -1.0,
        angle_increment: float = 0.5,
        angle_max: float | None = None,
        frame: str = "laser",
        intensities: bool = False,
        time_increment: float = 0.0,
        scan_time: float = 0.0,
    ) -> Any:
        values = np.asarray(ranges, dtype=np.float32)
        n = values.size
        return self.t[LASER](
            header=self.header(ns, frame),
            angle_min=angle_min,
            angle_max=angle_min + (n - 1) * angle_increment if angle_max is None else angle_max,
            angle_increment=angle_increment,
            time_increment=time_increment,
            scan_time=scan_time,
            range_min=0.1,
            range_max=4.0,
            ranges=values,
            intensities=np.full(n if intensities else 0, 100.0, np.float32),
        )

    def _pose(self, x: float, y: float, yaw: float) -> Any:
        q = self.t["geometry_msgs/msg/Quaternion"]
        return self.t["geometry_msgs/msg/Pose"](
            position=self.t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
        )

    def odom(self, ns: int, x: float, y: float, yaw: float, *, child: str = "base_link") -> Any:
        v3 = self.t["geometry_msgs/msg/Vector3"]
        zero = self.t[TWIST](linear=v3(x=0.0, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=0.0))
        return self.t[ODOM](
            header=self.header(ns, "odom"),
            child_frame_id=child,
            pose=self.t["geometry_msgs/msg/PoseWithCovariance"](
                pose=self._pose(x, y, yaw), covariance=np.zeros(36)
            ),
            twist=self.t["geometry_msgs/msg/TwistWithCovariance"](
                twist=zero, covariance=np.zeros(36)
            ),
        )

    def twist(self, vx: float, va: float, vy: float = 0.0) -> Any:
        v3 = self.t["geometry_msgs/msg/Vector3"]
        return self.t[TWIST](linear=v3(x=vx, y=vy, z=0.0), angular=v3(x=0.0, y=0.0, z=va))

    def twist_stamped(self, ns: int, vx: float, va: float) -> Any:
        return self.t[TWIST_STAMPED](header=self.header(ns, "base_link"), twist=self.twist(vx, va))

    def tf(self, ns: int, *transforms: tuple[str, str, float, float, float]) -> Any:
        """A TFMessage of ``(parent, child, x, y, yaw)`` transforms stamped ``ns``."""
        v3 = self.t["geometry_msgs/msg/Vector3"]
        items = []
        for parent, child, x, y, yaw in transforms:
            pose = self._pose(x, y, yaw)
            items.append(
                self.t["geometry_msgs/msg/TransformStamped"](
                    header=self.header(ns, parent),
                    child_frame_id=child,
                    transform=self.t["geometry_msgs/msg/Transform"](
                        translation=v3(x=x, y=y, z=0.0), rotation=pose.orientation
                    ),
                )
            )
        return self.t[TF](transforms=items)

    def string(self, text: str) -> Any:
        return self.t[STRING](data=text)

    def bump(self) -> Any:
        return self.custom.types[BUMP](left_front=True, right_front=False)

    def serialize(self, msgtype: str, msg: Any) -> bytes:
        store = self.custom if msgtype == BUMP else self.store
        data = (
            store.serialize_ros1(msg, msgtype) if self.ros1 else store.serialize_cdr(msg, msgtype)
        )
        return bytes(data)

    def store_of(self, msgtype: str) -> Any:
        return self.custom if msgtype == BUMP else self.store


MS = 1_000_000


def drive(m: Messages, *, cmd: str = TWIST, cmd_topic: str = "/cmd_vel") -> list[Msg]:
    """A short run: odometry twice before the first scan, scans at 100/200/300 ms (5 beams:
    inf, NaN, then the scan's value), odometry at 250 ms, commands at 120, 260 and 270 ms."""

    def scan(ns: int, value: float) -> Any:
        return m.scan(ns - 1 * MS, [np.inf, np.nan, value, value, value])

    def command(ns: int, vx: float) -> Any:
        return m.twist_stamped(ns, vx, 0.25) if cmd == TWIST_STAMPED else m.twist(vx, 0.25)

    return [
        Msg(50 * MS, "/odom", ODOM, m.odom(50 * MS, 0.1, 0.5, 0.1)),
        Msg(90 * MS, "/odom", ODOM, m.odom(90 * MS, 0.2, 0.5, 0.2)),
        Msg(100 * MS, "/scan", LASER, scan(100 * MS, 1.0)),
        Msg(120 * MS, cmd_topic, cmd, command(120 * MS, 0.3)),
        Msg(200 * MS, "/scan", LASER, scan(200 * MS, 2.0)),
        Msg(250 * MS, "/odom", ODOM, m.odom(250 * MS, 0.3, 0.5, -3.0)),
        Msg(260 * MS, cmd_topic, cmd, command(260 * MS, 0.4)),
        Msg(270 * MS, cmd_topic, cmd, command(270 * MS, 0.5)),
        Msg(300 * MS, "/scan", LASER, scan(300 * MS, 3.0)),
    ]


def write(
    path: Path,
    kind: Kind,
    m: Messages,
    plan: Sequence[Msg],
    *,
    declare: Sequence[tuple[str, str]] = (),
    compression: str | None = None,
) -> Path:
    """Write ``plan`` as a recording of ``kind`` at ``path`` (a file, or a directory for the ROS 2
    bag kinds); ``declare`` adds topics ``(topic, type)`` without messages. Returns ``path``."""
    topics: dict[str, str] = {}
    for topic, msgtype in [*((x.topic, x.msgtype) for x in plan), *declare]:
        topics.setdefault(topic, msgtype)
    if kind is Kind.mcap:
        _write_mcap(path, m, plan, topics)
        return path
    writer: Any
    if kind is Kind.ros1:
        writer = Bag1Writer(path)
        if compression is not None:
            writer.set_compression(Bag1Writer.CompressionFormat[compression.upper()])
    else:
        plugin = StoragePlugin.SQLITE3 if kind is Kind.sqlite3 else StoragePlugin.MCAP
        writer = Bag2Writer(path, version=9, storage_plugin=plugin)
    with writer:
        conns = {
            topic: writer.add_connection(topic, msgtype, typestore=m.store_of(msgtype))
            for topic, msgtype in topics.items()
        }
        for x in plan:
            writer.write(conns[x.topic], x.t_ns, m.serialize(x.msgtype, x.msg))
    return path


def _write_mcap(path: Path, m: Messages, plan: Sequence[Msg], topics: dict[str, str]) -> None:
    with path.open("wb") as f:
        writer = McapWriter(f)
        writer.start(profile="ros2", library="pico-replay tests")
        channels = {}
        for topic, msgtype in topics.items():
            text, _ = m.store_of(msgtype).generate_msgdef(msgtype, ros_version=2)
            schema = writer.register_schema(name=msgtype, encoding="ros2msg", data=text.encode())
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schema
            )
        for seq, x in enumerate(plan):
            writer.add_message(
                channel_id=channels[x.topic],
                log_time=x.t_ns,
                publish_time=x.t_ns,
                sequence=seq,
                data=m.serialize(x.msgtype, x.msg),
            )
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's writer is untyped


# -- damage ------------------------------------------------------------------------------------


def truncate(path: Path, fraction: float) -> Path:
    """Cut the file at ``path`` to ``fraction`` of its length, as a killed copy leaves it."""
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return path


def without_definitions(bag: Path) -> Path:
    """Turn a sqlite3 ROS 2 bag directory written here into one as Foxy/Galactic/Humble wrote
    them: metadata version 5, no type definitions and no type hashes in the bag."""
    db = next(bag.glob("*.db3"))
    con = sqlite3.connect(db)
    try:
        con.execute("DROP TABLE message_definitions")
        con.execute("DROP TABLE schema")
        con.execute("ALTER TABLE topics DROP COLUMN type_description_hash")
        con.commit()
    finally:
        con.close()
    meta = bag / "metadata.yaml"
    yaml = YAML(typ="safe")
    doc = yaml.load(meta.read_text())
    info = doc["rosbag2_bagfile_information"]
    info["version"] = 5
    for topic in info["topics_with_message_count"]:
        topic["topic_metadata"].pop("type_description_hash", None)
    text = io.StringIO()
    yaml.dump(doc, text)
    meta.write_text(text.getvalue())
    return bag


def _ros1_records(data: bytes) -> list[tuple[int, dict[str, bytes], int]]:
    """Top-level records of a ROS 1 v2.0 bag: (offset of the header, header fields, offset just
    past the record), in the layout of the ROS bag format 2.0 (wiki.ros.org/Bags/Format/2.0):
    u32 header length, ``name=value`` fields each with a u32 length, u32 data length, data."""
    at = len(b"#ROSBAG V2.0\n")
    out = []
    while at + 4 <= len(data):
        hlen = int.from_bytes(data[at : at + 4], "little")
        fields: dict[str, bytes] = {}
        pos = at + 4
        while pos < at + 4 + hlen:
            flen = int.from_bytes(data[pos : pos + 4], "little")
            name, _, value = data[pos + 4 : pos + 4 + flen].partition(b"=")
            fields[name.decode()] = value
            pos += 4 + flen
        dlen = int.from_bytes(data[pos : pos + 4], "little")
        end = pos + 4 + dlen
        out.append((at, fields, end))
        at = end
    return out


def break_ros1_index(path: Path) -> Path:
    """Make the first IndexData record (op 0x04) of a ROS 1 bag claim one entry more than it
    holds: a bad index, as early rosbag versions wrote them."""
    data = bytearray(path.read_bytes())
    for at, fields, _ in _ros1_records(bytes(data)):
        if fields.get("op") == b"\x04":
            key = b"count="
            pos = data.index(key, at) + len(key)
            count = int.from_bytes(data[pos : pos + 4], "little")
            data[pos : pos + 4] = (count + 1).to_bytes(4, "little")
            path.write_bytes(bytes(data))
            return path
    raise AssertionError(f"{path}: no IndexData record")


def legacy_v12(path: Path) -> Path:
    """A file that starts like a pre-2010 ``#ROSRECORD V1.2`` bag."""
    path.write_bytes(b"#ROSRECORD V1.2\n" + b"\x00" * 64)
    return path


def robot_run(m: Messages, scans: int, *, beams: int = 361, hz: float = 5.0) -> list[Msg]:
    """``scans`` seconds/``hz`` of a Neato-like robot driving forward in a 4 × 4 m room:
    ``beams`` beams over −π…π (first and last overlap) with 0.0 for no return beyond 3.5 m,
    odometry at 1.5 × the scan rate and a velocity command every other scan."""
    period = round(1e9 / hz)
    angles = -math.pi + np.arange(beams) * (2 * math.pi / (beams - 1))
    plan = []
    for k in range(scans):
        t = (k + 1) * period
        x = -1.0 + 0.05 * k / hz
        # distance from (x, 0) to the walls |x| = 2, |y| = 2 along each beam
        c, s = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(c > 0, (2 - x) / c, np.where(c < 0, (-2 - x) / c, np.inf))
            ty = np.where(s != 0, 2 / np.abs(s), np.inf)
        ranges = np.minimum(tx, ty).astype(np.float32)
        ranges[ranges > 3.5] = 0.0
        plan.append(
            Msg(
                t,
                "/scan",
                LASER,
                m.scan(t, ranges, angle_min=-math.pi, angle_increment=2 * math.pi / (beams - 1)),
            )
        )
        plan.append(Msg(t + period // 3, "/odom", ODOM, m.odom(t + period // 3, x, 0.0, 0.0)))
        if k % 2 == 0:
            plan.append(Msg(t + period // 2, "/cmd_vel", TWIST, m.twist(0.25, 0.0)))
        plan.append(
            Msg(t + 2 * period // 3, "/odom", ODOM, m.odom(t + 2 * period // 3, x, 0.0, 0.0))
        )
    return plan
