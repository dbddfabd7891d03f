"""``pico import`` on real robot logs (opt-in group ``shared_data``): every file of
``../shared/real_logs`` (its README lists them) imported through the CLI, with what a user looks
at: ticks, beam counts, angle conventions, no-return values, and one error line for the files
that cannot be imported. Skips when the data is not beside the clone."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.log.reader import LogReader
from tests.shared_data import shared

pytestmark = pytest.mark.shared_data
runner = CliRunner()


@pytest.fixture(scope="module")
def real_logs() -> Path:
    return shared("real_logs", "real-log")


@dataclass(frozen=True)
class Real:
    """What importing one real log gives (figures of ../shared/real_logs/README.md)."""

    path: str
    ticks: int
    beams: int
    angle_min: float  # rad: -pi for the Neatos' -pi..pi, 0 for the TurtleBot3's 0..2pi
    topics: tuple[str | None, str | None, str | None]  # laser, odometry, command
    frame: str
    no_return: str  # "zero", "inf" or "" when not checked
    options: tuple[str, ...] = ()


IMPORTABLE = [
    Real(
        "ros1/comprobo18_yycho__test_drive.bag",
        60,
        361,
        -math.pi,
        ("/scan", "/odom", "/cmd_vel"),
        "base_laser_link",
        "zero",
    ),
    Real(
        "ros1/comprobo18_cleanestmink__wall_following_2018-09-19-12-24-04.bag",
        178,
        361,
        -math.pi,
        ("/scan", "/odom", "/cmd_vel"),
        "base_laser_link",
        "zero",
    ),
    Real(
        "ros1/comprobo18_ksoltan__square_dance_demo_2018-09-18-20-20-05.bag",
        99,
        361,
        -math.pi,
        ("/scan", "/odom", "/cmd_vel"),
        "base_laser_link",
        "zero",
    ),
    Real(
        "ros1/fuse__turtlebot3.bag", 457, 360, 0.0, ("/scan", "/odom", "/cmd_vel"), "base_scan", ""
    ),
    Real(
        "ros1/kimdoodle_lidar_slam__test.bag",
        252,
        1947,
        -math.pi,
        ("/scan", None, None),
        "laser",
        "inf",
    ),
    Real(
        "ros1/sick_scan_xd__rms_1xxx_lms_1xx_movement_off.bag",
        89,
        541,
        -2.35619,
        ("/sick_lms_1xx/scan", "/tf", None),
        "cloud",
        "",
    ),
    Real(
        "ros1/obstacle_detector__scans_demo.bag",
        331,
        726,
        -2.35619,
        ("/front_scan", None, None),
        "front_scanner",
        "",
        ("--laser-topic", "/front_scan"),
    ),
    Real(
        "ros2/comprobo22__macfirst_floor_take_2",
        357,
        720,
        -3.1241393,  # an RPLIDAR: 720 beams over 359°
        ("/scan", "/odom", "/cmd_vel"),
        "rplidar_link",
        "inf",
    ),
    Real(
        "ros2/comprobo23_matsoukas__wall_follower",
        128,
        361,
        -math.pi,
        ("/scan", "/odom", "/cmd_vel"),
        "base_laser_link",
        "zero",
    ),
]


@pytest.mark.parametrize("real", IMPORTABLE, ids=lambda r: r.path.split("/")[-1][:40])
def test_real_logs_import(real_logs: Path, tmp_path: Path, real: Real) -> None:
    out = tmp_path / "run.mcap"
    result = runner.invoke(
        app, ["import", str(real_logs / real.path), "-o", str(out), *real.options]
    )
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    assert result.stdout.startswith(f"{out}: {real.ticks} ticks written with {real.ticks} scans")
    laser, odom, cmd = real.topics
    assert f"laser {laser}, odom {odom or 'none'}, cmd {cmd or 'none'})" in result.stdout
    if odom is None or odom == "/tf":
        assert "the ticks have no odometry" in result.stderr
    if cmd is None:
        assert "the ticks' commands are zero" in result.stderr
    with LogReader(out) as reader:
        meta = reader.summary().metadata
        records = list(reader.ticks())
    assert len(records) == real.ticks
    assert meta is not None
    if real.frame:
        assert meta.extra["laser_frame_id"] == real.frame
    scans = [r.tick.laser for r in records]
    assert all(s is not None and s.ranges.size == real.beams for s in scans)
    first = scans[0]
    assert first is not None
    assert first.angle_min == pytest.approx(real.angle_min, abs=1e-5)
    assert first.angles[-1] == pytest.approx(
        first.angle_min + (real.beams - 1) * first.angle_increment
    )
    times = [r.tick.t_ns for r in records]
    assert times == sorted(set(times))
    ranges = np.concatenate([s.ranges for s in scans if s is not None])
    if real.no_return == "zero":  # the Neatos report no return as 0.0, and it stays 0.0
        assert np.mean(ranges == 0.0) > 0.3
        assert not np.isinf(ranges).any()
    elif real.no_return == "inf":
        assert np.isinf(ranges).any()
    if odom == "/odom":
        assert sum(r.tick.odom is not None for r in records) > 0.5 * real.ticks
    if cmd is not None:
        assert any(r.command.vx != 0.0 or r.command.va != 0.0 for r in records)


def test_the_turtlebot3_scans_run_from_0_to_2pi_and_replay(real_logs: Path, tmp_path: Path) -> None:
    out = tmp_path / "tb3.mcap"
    assert (
        runner.invoke(
            app, ["import", str(real_logs / "ros1/fuse__turtlebot3.bag"), "-o", str(out)]
        ).exit_code
        == 0
    )
    with LogReader(out) as reader:
        laser = next(reader.ticks()).tick.laser
    assert laser is not None
    assert laser.angle_min == 0.0
    assert laser.angles[-1] == pytest.approx(2 * math.pi, abs=0.02)
    replayed = tmp_path / "replayed.mcap"
    result = runner.invoke(app, ["replay", str(out), "--stack", "escape", "-o", str(replayed)])
    assert result.exit_code == 0, result.output
    data = json.loads(runner.invoke(app, ["info", str(replayed), "--json"]).stdout)
    assert data["topics"]["/pico/tick"]["count"] == 457


NOT_IMPORTABLE = [
    ("ros1/obstacle_detector__scans_demo.bag", 2, "2 laser topics: /front_scan"),
    (
        "ros1/robot_localization__test1.bag",
        3,
        "no laser topic (sensor_msgs/msg/LaserScan); topics: /fix",
    ),
    ("ros1/raspimouse_urg__20171224_130640.bag", 3, "no laser topic"),
    ("ros1/rosbagjs__example-lz4.bag", 3, "no laser topic"),
    ("ros1/rosbagjs__example-bz2.bag", 3, "no laser topic"),
    ("ros1/rosbagjs__example-unsorted-chunks.bag", 3, "topics: foo (std_msgs/msg/String, 3 msgs)"),
    (
        "ros1/rosbagjs__no-messages.bag",
        3,
        "no laser topic (sensor_msgs/msg/LaserScan); topics: none",
    ),
    ("ros2/ir2121__rosbag2_2023_09_27-17_00_59", 3, "laser topic /scan has no messages"),
    ("ros2/rosbag2__talker_mcap", 3, "/topic (std_msgs/msg/String, 10 msgs)"),
    ("ros2/rosbag2__talker_sqlite3", 3, "/topic (std_msgs/msg/String, 10 msgs)"),
    ("ros2/rosbag2__cdr_test_mcap", 3, "/test_topic (test_msgs/msg/BasicTypes, 3 msgs)"),
    ("ros2/rosbag2__empty_bag", 3, "/rosout (rcl_interfaces/msg/Log, 0 msgs)"),
    ("mcap/rosbag2__talker.mcap", 3, "/topic (std_msgs/msg/String, 10 msgs)"),
    (
        "mcap/rosbag2__only_topics.mcap",
        3,
        "/parameter_events (rcl_interfaces/msg/ParameterEvent, 7 msgs)",
    ),
    ("malformed/ccny_scan_tools__demo.bag", 3, "cannot read bag: malformed bag index"),
    ("malformed/ccny_scan_tools_sparsifier__demo.bag", 3, "ROS bag format V1.2 is not supported"),
    ("malformed/rosbagjs__empty-file.bag", 3, "empty file (0 bytes), not a bag"),
    ("malformed/rosbag2__reindex_multiple_files_mcap", 3, "bag directory has no metadata.yaml"),
]


@pytest.mark.parametrize(
    ("path", "code", "what"), NOT_IMPORTABLE, ids=lambda x: str(x).split("/")[-1][:40]
)
def test_real_logs_that_cannot_be_imported_give_one_line(
    real_logs: Path, tmp_path: Path, path: str, code: int, what: str
) -> None:
    bag = real_logs / path
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["import", str(bag), "-o", str(out)])
    assert result.exit_code == code, result.output
    assert result.stdout == ""
    assert result.stderr.splitlines() == [result.stderr.strip()], "one line"
    assert result.stderr.startswith(f"error: {bag}: ")
    assert what in result.stderr
    assert not out.exists()


def test_every_real_log_is_covered(real_logs: Path) -> None:
    tested = {r.path for r in IMPORTABLE} | {p for p, _, _ in NOT_IMPORTABLE}
    present = {
        str(p.relative_to(real_logs))
        for group in ("ros1", "ros2", "mcap", "malformed")
        for p in (real_logs / group).iterdir()
    }
    assert present <= tested


@pytest.mark.parametrize(
    ("path", "what"),
    [
        ("ros1/fuse__turtlebot3.bag", "a ROS 1 bag"),
        ("ros2/comprobo23_matsoukas__wall_follower", "a ROS 2 bag directory"),
    ],
)
def test_info_on_a_real_bag_suggests_import(real_logs: Path, path: str, what: str) -> None:
    bag = real_logs / path
    result = runner.invoke(app, ["info", str(bag)])
    assert result.exit_code == 3
    assert result.stderr.splitlines() == [
        f"error: {bag}: {what}, not a pico log: convert it with `pico import {bag} -o run.mcap`"
    ]
