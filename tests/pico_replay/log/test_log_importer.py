"""Importing ROS bags: real robot logs, bags written here with rosbags, and malformed inputs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import Stores, get_typestore

from pico_replay.errors import LogError
from pico_replay.log.importer import import_bag
from pico_replay.log.metadata import Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import part_path

LOGS = Path(__file__).parents[2] / "data" / "logs"
NEATO: dict[str, Any] = {"laser_topic": "/scan", "odom_topic": "/odom", "cmd_topic": "/cmd_vel"}
OURS: dict[str, Any] = {"laser_topic": "/scan", "odom_topic": "/odom", "cmd_topic": "/cmd"}


@pytest.mark.parametrize(
    ("bag", "ticks", "beams"),
    [
        ("ros1/comprobo18_yycho__test_drive.bag", 60, 361),
        ("ros1/fuse__turtlebot3.bag", 457, 360),
        ("ros2/comprobo23_matsoukas__wall_follower", 128, 361),
    ],
)
def test_real_logs_import(tmp_path: Path, bag: str, ticks: int, beams: int) -> None:
    result = import_bag(LOGS / bag, tmp_path / "out.mcap", **NEATO)
    assert result.ticks == result.scans == ticks
    with LogReader(result.path) as reader:
        summary = reader.summary()
        records = list(reader.ticks())
    assert summary.metadata is not None
    assert summary.metadata.source is Source.bag
    assert summary.metadata.extra["laser_topic"] == "/scan"
    assert summary.outcome is None
    assert len(records) == ticks
    assert all(r.tick.laser is not None and r.tick.laser.ranges.size == beams for r in records)
    times = [r.tick.t_ns for r in records]
    assert times == sorted(set(times))
    assert sum(r.tick.odom is not None for r in records) <= result.odometry
    assert any(r.command.vx != 0.0 or r.command.va != 0.0 for r in records)


def test_real_scans_and_odometry_are_kept_as_recorded(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    bag = LOGS / "ros1/fuse__turtlebot3.bag"
    result = import_bag(bag, tmp_path / "out.mcap", **NEATO)
    with AnyReader([bag]) as ar:
        conns = [c for c in ar.connections if c.topic == "/scan"]
        first: Any = next(
            ar.deserialize(raw, c.msgtype) for c, _, raw in ar.messages(connections=conns)
        )
    with LogReader(result.path) as reader:
        record = next(reader.ticks())
    laser = record.tick.laser
    assert laser is not None
    assert laser.ranges.tobytes() == np.asarray(first.ranges, np.float32).tobytes()
    assert laser.angle_min == float(first.angle_min) == 0.0
    assert laser.angle_increment == float(first.angle_increment)
    assert laser.range_max == float(first.range_max)


def _write_ros1(path: Path, *, twist_stamped: bool = False, beams: int = 5) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    _write(store, path, twist_stamped=twist_stamped, beams=beams, ros1=True)


def _write(  # type: ignore[no-untyped-def]
    store,
    path: Path,
    *,
    twist_stamped: bool,
    beams: int,
    ros1: bool,
    plugin: StoragePlugin = StoragePlugin.SQLITE3,
) -> None:
    t = store.types
    time_, header = t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"]

    def hdr(ns: int, frame: str):  # type: ignore[no-untyped-def]
        stamp = time_(sec=ns // 10**9, nanosec=ns % 10**9)
        return (
            header(seq=0, stamp=stamp, frame_id=frame)
            if ros1
            else header(stamp=stamp, frame_id=frame)
        )

    v3, q = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Quaternion"]
    twist = t["geometry_msgs/msg/Twist"]
    cmd_type = "geometry_msgs/msg/TwistStamped" if twist_stamped else "geometry_msgs/msg/Twist"
    ser = store.serialize_ros1 if ros1 else store.serialize_cdr

    def scan(ns: int, value: float):  # type: ignore[no-untyped-def]
        ranges = np.full(beams, value, np.float32)
        ranges[0] = np.inf
        ranges[1] = np.nan
        return t["sensor_msgs/msg/LaserScan"](
            header=hdr(ns - 1_000_000, "laser"),
            angle_min=-1.0,
            angle_max=1.0,
            angle_increment=0.5,
            time_increment=0.0,
            scan_time=0.0,
            range_min=0.1,
            range_max=4.0,
            ranges=ranges,
            intensities=np.zeros(0, np.float32),
        )

    def odom(ns: int, x: float, yaw: float):  # type: ignore[no-untyped-def]
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=0.5, z=0.0),
            orientation=q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
        )
        return t["nav_msgs/msg/Odometry"](
            header=hdr(ns, "odom"),
            child_frame_id="base",
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](
                twist=twist(linear=v3(x=0.0, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=0.0)),
                covariance=np.zeros(36),
            ),
        )

    def cmd(ns: int, vx: float):  # type: ignore[no-untyped-def]
        tw = twist(linear=v3(x=vx, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=0.25))
        return t[cmd_type](header=hdr(ns, ""), twist=tw) if twist_stamped else tw

    ms = 1_000_000
    # arrival (ns), topic, message: scans at 100/200/300 ms, odometry twice per scan, commands
    plan = [
        (50 * ms, "/odom", odom(50 * ms, 0.1, 0.1)),
        (90 * ms, "/odom", odom(90 * ms, 0.2, 0.2)),
        (100 * ms, "/scan", scan(100 * ms, 1.0)),
        (120 * ms, "/cmd", cmd(120 * ms, 0.3)),
        (200 * ms, "/scan", scan(200 * ms, 2.0)),
        (250 * ms, "/odom", odom(250 * ms, 0.3, -3.0)),
        (260 * ms, "/cmd", cmd(260 * ms, 0.4)),
        (270 * ms, "/cmd", cmd(270 * ms, 0.5)),
        (300 * ms, "/scan", scan(300 * ms, 3.0)),
    ]
    types = {
        "/odom": "nav_msgs/msg/Odometry",
        "/scan": "sensor_msgs/msg/LaserScan",
        "/cmd": cmd_type,
    }
    writer = Bag1Writer(path) if ros1 else Bag2Writer(path, version=9, storage_plugin=plugin)
    with writer:
        conns = {
            topic: writer.add_connection(topic, msgtype, typestore=store)
            for topic, msgtype in types.items()
        }
        for ns, topic, msg in plan:
            writer.write(conns[topic], ns, ser(msg, types[topic]))


def _check_schedule(path: Path) -> None:
    result = import_bag(
        path.parent / path.name,
        path.parent / "out.mcap",
        laser_topic="/scan",
        odom_topic="/odom",
        cmd_topic="/cmd",
    )
    with LogReader(result.path) as reader:
        records = list(reader.ticks())
    assert [r.tick.t_ns for r in records] == [100_000_000, 200_000_000, 300_000_000]
    assert [r.tick.laser.t_ns for r in records] == [99_000_000, 199_000_000, 299_000_000]  # type: ignore[union-attr]
    # newest odometry since the previous tick, or None
    odoms = [r.tick.odom for r in records]
    assert odoms[0] is not None
    assert odoms[0].x == 0.2
    assert odoms[0].a == pytest.approx(0.2)
    assert odoms[1] is None
    assert odoms[2] is not None
    assert odoms[2].a == pytest.approx(-3.0)
    # the newest command before the next tick, held
    assert [r.command.vx for r in records] == [0.3, 0.5, 0.5]
    assert all(r.command.va == 0.25 for r in records)
    ranges = records[0].tick.laser.ranges  # type: ignore[union-attr]
    assert np.isinf(ranges[0])
    assert np.isnan(ranges[1])
    assert ranges[2] == 1.0


@pytest.mark.parametrize("twist_stamped", [False, True])
def test_ros1_bag_written_here(tmp_path: Path, twist_stamped: bool) -> None:
    _write_ros1(tmp_path / "test.bag", twist_stamped=twist_stamped)
    _check_schedule(tmp_path / "test.bag")


@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
@pytest.mark.parametrize("twist_stamped", [False, True])
def test_rosbag2_written_here(tmp_path: Path, plugin: StoragePlugin, twist_stamped: bool) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    _write(store, tmp_path / "bag", twist_stamped=twist_stamped, beams=5, ros1=False, plugin=plugin)
    _check_schedule(tmp_path / "bag")
    if plugin is StoragePlugin.MCAP:  # the bare .mcap inside the directory imports too
        (tmp_path / "out.mcap").unlink()
        _check_schedule(tmp_path / "bag" / "bag.mcap")


def test_fixed_rate_schedule_takes_the_newest_since_the_last_tick(tmp_path: Path) -> None:
    _write_ros1(tmp_path / "test.bag")
    result = import_bag(
        tmp_path / "test.bag",
        tmp_path / "out.mcap",
        laser_topic="/scan",
        odom_topic="/odom",
        cmd_topic="/cmd",
        rate_hz=10.0,
    )
    with LogReader(result.path) as reader:
        records = list(reader.ticks())
    ms = 1_000_000
    assert [r.tick.t_ns for r in records] == [50 * ms, 150 * ms, 250 * ms, 350 * ms]
    assert [r.tick.laser is not None for r in records] == [False, True, True, True]
    assert [r.tick.odom.x if r.tick.odom else None for r in records] == [0.1, 0.2, 0.3, None]
    assert [r.command.vx for r in records] == [0.3, 0.3, 0.5, 0.5]


def test_missing_topic_lists_what_the_bag_has(tmp_path: Path) -> None:
    bag = LOGS / "ros1/comprobo18_yycho__test_drive.bag"
    with pytest.raises(LogError) as info:
        import_bag(bag, tmp_path / "out.mcap")  # default /pico/laser is not in a Neato bag
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(str(bag))
    assert "no laser topic /pico/laser" in text
    assert "/scan (sensor_msgs/msg/LaserScan)" in text
    assert not (tmp_path / "out.mcap").exists()
    assert not part_path(tmp_path / "out.mcap").exists()


def test_declared_but_empty_laser_topic(tmp_path: Path) -> None:
    bag = LOGS / "ros2/ir2121__rosbag2_2023_09_27-17_00_59"
    with pytest.raises(LogError, match="laser topic /scan has no messages"):
        import_bag(bag, tmp_path / "out.mcap", **NEATO)


def test_missing_command_topic_is_a_warning(tmp_path: Path) -> None:
    _write_ros1(tmp_path / "test.bag")
    result = import_bag(
        tmp_path / "test.bag",
        tmp_path / "out.mcap",
        laser_topic="/scan",
        odom_topic="/odom",
        cmd_topic="/nope",
    )
    assert result.commands == 0
    assert "no command topic /nope" in result.warnings[0]


@pytest.mark.parametrize(
    ("bag", "what"),
    [
        ("malformed/rosbagjs__empty-file.bag", "cannot read bag"),
        ("malformed/ccny_scan_tools_sparsifier__demo.bag", "V1.2 is not supported"),
        ("malformed/ccny_scan_tools__demo.bag", "malformed bag index"),
        ("malformed/rosbag2__reindex_multiple_files_mcap", "no metadata.yaml"),
        ("does/not/exist.bag", "no such file"),
    ],
)
def test_malformed_bags_give_one_line(tmp_path: Path, bag: str, what: str) -> None:
    with pytest.raises(LogError) as info:
        import_bag(LOGS / bag, tmp_path / "out.mcap", laser_topic="/scan")
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(str(LOGS / bag))
    assert what in text
