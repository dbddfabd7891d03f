"""Importing ROS bags written here (ROS 1, ROS 2 sqlite3 and MCAP directories, bare MCAP) with
every beam count, angle convention and no-return value a real laser gives, and the ways real
files go wrong. The real robot logs are read by ``test_log_real_logs.py`` when they are there."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from pico_replay.errors import BagTopicError, LogError, OutputExistsError
from pico_replay.log.importer import import_bag
from pico_replay.log.metadata import Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import part_path
from pico_replay.run.records import TickRecord
from tests.pico_replay.log.bag_support import (
    BUMP,
    LASER,
    MS,
    ODOM,
    STRING,
    TF,
    TWIST,
    TWIST_STAMPED,
    Kind,
    Messages,
    Msg,
    break_ros1_index,
    drive,
    legacy_v12,
    truncate,
    without_definitions,
    write,
)

ALL_KINDS = list(Kind)


def _path(tmp_path: Path, kind: Kind) -> Path:
    return tmp_path / {"ros1": "run.bag", "mcap": "run.mcap"}.get(kind.value, "run")


def _records(path: Path) -> list[TickRecord]:
    with LogReader(path) as reader:
        return list(reader.ticks())


def _write_drive(tmp_path: Path, kind: Kind, *, cmd: str = TWIST) -> Path:
    m = Messages(ros1=kind is Kind.ros1)
    return write(_path(tmp_path, kind), kind, m, drive(m, cmd=cmd))


def _check_schedule(path: Path) -> None:
    result = import_bag(path, path.parent / "out.mcap")
    assert result.topics == {"laser": "/scan", "odom": "/odom", "cmd": "/cmd_vel"}
    records = _records(result.path)
    assert [r.tick.t_ns for r in records] == [100 * MS, 200 * MS, 300 * MS]
    assert [r.tick.laser.t_ns for r in records] == [99 * MS, 199 * MS, 299 * MS]  # type: ignore[union-attr]
    # the newest odometry since the previous tick, or None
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
    # what was written, not what was read: 2 of 3 odometry, 2 of 3 commands (0.4 was replaced)
    assert (result.ticks, result.scans, result.odometry, result.commands) == (3, 3, 2, 2)
    assert result.read == {"laser": 3, "odom": 3, "cmd": 3}
    with LogReader(result.path) as reader:
        meta = reader.summary().metadata
    assert meta is not None
    assert meta.source is Source.bag
    assert meta.extra["laser_topic"] == "/scan"
    assert meta.extra["laser_frame_id"] == "laser"
    assert (meta.extra["odom_frame_id"], meta.extra["odom_child_frame_id"]) == ("odom", "base_link")


@pytest.mark.parametrize("cmd", [TWIST, TWIST_STAMPED])
@pytest.mark.parametrize("kind", ALL_KINDS)
def test_topics_are_found_by_type_in_every_kind_of_bag(
    tmp_path: Path, kind: Kind, cmd: str
) -> None:
    _check_schedule(_write_drive(tmp_path, kind, cmd=cmd))


def test_the_mcap_file_inside_a_bag_directory_imports_too(tmp_path: Path) -> None:
    bag = _write_drive(tmp_path, Kind.mcap_dir)
    _check_schedule(bag / "run.mcap")


@pytest.mark.parametrize("kind", [Kind.sqlite3, Kind.mcap_dir])
def test_a_ros2_bag_directory_named_like_a_ros1_bag(tmp_path: Path, kind: Kind) -> None:
    bag = _write_drive(tmp_path, kind)
    renamed = bag.rename(tmp_path / "x.bag")
    _check_schedule(renamed)


def test_a_ros1_bag_or_mcap_file_without_its_suffix(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    _write_drive(tmp_path / "a", Kind.ros1).rename(tmp_path / "a" / "recording")
    _check_schedule(tmp_path / "a" / "recording")
    _write_drive(tmp_path / "b", Kind.mcap).rename(tmp_path / "b" / "recording.bag")
    _check_schedule(tmp_path / "b" / "recording.bag")


# -- lasers as real robots record them ------------------------------------------------------------

#: (beams, angle_min, angle_increment): an LDS-01 over 0…2π, a Neato's 361 beams over −π…π
#: (first and last overlap), an RPLIDAR's 720, a 1000-beam scanner, a Hokuyo's 255° off centre.
LASERS = [
    (360, 0.0, 2 * math.pi / 360),
    (361, -math.pi, 2 * math.pi / 360),
    (720, -math.pi, 2 * math.pi / 720),
    (1000, -math.pi, 2 * math.pi / 1000),
    (726, -2.35619, 0.0061359),
]


@pytest.mark.parametrize("no_return", [math.nan, math.inf, 0.0])
@pytest.mark.parametrize(("beams", "angle_min", "increment"), LASERS)
@pytest.mark.parametrize("kind", [Kind.ros1, Kind.sqlite3])
def test_scans_keep_their_beams_angles_and_no_return_values(
    tmp_path: Path, kind: Kind, beams: int, angle_min: float, increment: float, no_return: float
) -> None:
    m = Messages(ros1=kind is Kind.ros1)
    rng = np.random.default_rng(beams)
    scans = []
    for _k in range(3):
        ranges = rng.uniform(0.2, 3.5, beams).astype(np.float32)
        ranges[rng.random(beams) < 0.3] = no_return
        scans.append(ranges)
    plan = [
        Msg(
            (k + 1) * 100 * MS,
            "/scan",
            LASER,
            m.scan(
                (k + 1) * 100 * MS,
                r,
                angle_min=angle_min,
                angle_increment=increment,
                intensities=True,
                frame="base_scan",
                scan_time=0.2,
                time_increment=0.0005,
            ),
        )
        for k, r in enumerate(scans)
    ]
    result = import_bag(write(_path(tmp_path, kind), kind, m, plan), tmp_path / "out.mcap")
    records = _records(result.path)
    assert len(records) == result.ticks == result.scans == 3
    for record, ranges in zip(records, scans, strict=True):
        laser = record.tick.laser
        assert laser is not None
        assert laser.ranges.size == beams
        assert laser.ranges.tobytes() == ranges.tobytes()  # NaN, inf and 0 as recorded
        assert laser.angle_min == float(np.float32(angle_min))
        assert laser.angle_increment == float(np.float32(increment))
        assert laser.range_max == float(np.float32(4.0))
        assert record.tick.odom is None
        assert record.command.vx == record.command.va == 0.0
    assert "no odometry" in " ".join(result.warnings)
    assert "commands are zero" in " ".join(result.warnings)
    assert "intensities of 3 scans are not kept" in result.notes[0]
    with LogReader(result.path) as reader:
        extra = reader.summary().metadata.extra  # type: ignore[union-attr]
    assert extra["laser_frame_id"] == "base_scan"
    assert extra["laser_beams"] == str(beams)
    assert float(extra["laser_scan_time_s"]) == pytest.approx(0.2)
    assert float(extra["laser_time_increment_s"]) == pytest.approx(0.0005)
    assert extra["laser_intensities"] == f"{beams} per scan, not kept"


def test_an_angle_max_the_beams_do_not_reach_is_reported_and_kept(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    # 37 beams 10° apart from −π reach −π + 6.28 = π; these claim 2π/360 apart, reaching −2.513.
    plan = [
        Msg(
            100 * MS,
            "/scan",
            LASER,
            m.scan(
                100 * MS,
                np.ones(37),
                angle_min=-math.pi,
                angle_increment=2 * math.pi / 360,
                angle_max=math.pi,
            ),
        )
    ]
    result = import_bag(write(tmp_path / "a.bag", Kind.ros1, m, plan), tmp_path / "out.mcap")
    (warning,) = [w for w in result.warnings if "angle_max" in w]
    assert "3.1416 rad recorded, -2.5133 rad for 37 beams" in warning
    with LogReader(result.path) as reader:
        extra = reader.summary().metadata.extra  # type: ignore[union-attr]
    assert float(extra["laser_angle_max_recorded"]) == pytest.approx(math.pi)


def test_scan_fields_that_change_are_marked_as_varying(tmp_path: Path) -> None:
    m = Messages(ros1=False)
    plan = [
        Msg(100 * MS, "/scan", LASER, m.scan(100 * MS, np.ones(5), scan_time=0.2)),
        Msg(200 * MS, "/scan", LASER, m.scan(200 * MS, np.ones(0), scan_time=0.0)),  # empty
    ]
    result = import_bag(write(tmp_path / "b", Kind.sqlite3, m, plan), tmp_path / "out.mcap")
    records = _records(result.path)
    assert [r.tick.laser.ranges.size for r in records] == [5, 0]  # type: ignore[union-attr]
    with LogReader(result.path) as reader:
        extra = reader.summary().metadata.extra  # type: ignore[union-attr]
    assert extra["laser_scan_time_s"].startswith("0.2")
    assert "later ones differ" in extra["laser_scan_time_s"]
    assert "later ones differ" in extra["laser_beams"]
    assert "later ones differ" not in extra["laser_frame_id"]


# -- topics --------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", [Kind.ros1, Kind.mcap])
def test_without_odometry_the_odom_to_base_transform_on_tf_is_used(
    tmp_path: Path, kind: Kind
) -> None:
    m = Messages(ros1=kind is Kind.ros1)
    plan = [
        Msg(
            50 * MS,
            "/tf",
            TF,
            m.tf(
                50 * MS,
                ("odom", "base_footprint", 1.0, 2.0, 0.5),
                ("base_footprint", "base_link", 0.0, 0.0, 0.0),
            ),
        ),
        Msg(60 * MS, "/tf", TF, m.tf(60 * MS, ("base_link", "laser", 0.1, 0.0, 0.0))),
        Msg(100 * MS, "/scan", LASER, m.scan(100 * MS, np.ones(5))),
        Msg(150 * MS, "/tf", TF, m.tf(150 * MS, ("/odom", "/base_footprint", 1.5, 2.0, -0.5))),
        Msg(200 * MS, "/scan", LASER, m.scan(200 * MS, np.ones(5))),
        Msg(300 * MS, "/scan", LASER, m.scan(300 * MS, np.ones(5))),
    ]
    result = import_bag(write(_path(tmp_path, kind), kind, m, plan), tmp_path / "out.mcap")
    assert result.topics["odom"] == "/tf"
    assert any("transform on /tf" in w for w in result.warnings)
    odoms = [r.tick.odom for r in _records(result.path)]
    assert odoms[0] is not None
    assert (odoms[0].t_ns, odoms[0].x, odoms[0].y) == (50 * MS, 1.0, 2.0)
    assert odoms[0].a == pytest.approx(0.5)
    assert odoms[1] is not None
    assert odoms[1].x == 1.5
    assert odoms[1].a == pytest.approx(-0.5)
    assert odoms[2] is None
    assert result.odometry == 2


def test_tf_without_the_odom_transform_gives_no_odometry_and_says_so(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    plan = [
        Msg(50 * MS, "/tf", TF, m.tf(50 * MS, ("map", "odom", 1.0, 2.0, 0.5))),
        Msg(100 * MS, "/scan", LASER, m.scan(100 * MS, np.ones(5))),
    ]
    result = import_bag(write(tmp_path / "a.bag", Kind.ros1, m, plan), tmp_path / "out.mcap")
    assert result.odometry == 0
    assert any(
        "/tf has no odom → base_link or base_footprint transform" in w for w in result.warnings
    )


def test_several_topics_of_a_type_take_the_conventional_name_with_a_warning(
    tmp_path: Path,
) -> None:
    m = Messages(ros1=True)
    plan = [*drive(m), Msg(150 * MS, "/stable_scan", LASER, m.scan(150 * MS, np.ones(5)))]
    result = import_bag(write(tmp_path / "a.bag", Kind.ros1, m, plan), tmp_path / "out.mcap")
    assert result.topics["laser"] == "/scan"
    assert result.ticks == 3
    assert any("/scan chosen by its name; also /stable_scan" in w for w in result.warnings)


def test_ambiguous_and_missing_roles_are_reported_at_once(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    plan = [
        Msg(100 * MS, "/front_scan", LASER, m.scan(100 * MS, np.ones(5))),
        Msg(110 * MS, "/rear_scan", LASER, m.scan(110 * MS, np.ones(5))),
        Msg(120 * MS, "/a/odom", ODOM, m.odom(120 * MS, 0.0, 0.0, 0.0)),
        Msg(130 * MS, "/b/odom", ODOM, m.odom(130 * MS, 0.0, 0.0, 0.0)),
    ]
    bag = write(tmp_path / "a.bag", Kind.ros1, m, plan)
    with pytest.raises(BagTopicError) as info:
        import_bag(bag, tmp_path / "out.mcap")
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(f"{bag}: ")
    assert "2 laser topics: /front_scan" in text
    assert "/rear_scan (sensor_msgs/msg/LaserScan, 1 msgs); choose one with --laser-topic" in text
    assert "2 odometry topics: /a/odom" in text
    assert "choose one with --odom-topic" in text
    assert info.value.exit_code == 2
    result = import_bag(bag, tmp_path / "out.mcap", laser_topic="/rear_scan", odom_topic="/b/odom")
    assert result.ticks == 1


def test_a_bag_without_laser_names_what_it_has(tmp_path: Path) -> None:
    m = Messages(ros1=False)
    plan = [
        Msg(10 * MS, "/topic", STRING, m.string("hello")),
        Msg(20 * MS, "/odom", ODOM, m.odom(20 * MS, 0.0, 0.0, 0.0)),
    ]
    bag = write(tmp_path / "talker.mcap", Kind.mcap, m, plan)
    with pytest.raises(LogError) as info:
        import_bag(bag, tmp_path / "out.mcap")
    text = str(info.value)
    assert text == (
        f"{bag}: no laser topic (sensor_msgs/msg/LaserScan); topics: "
        "/odom (nav_msgs/msg/Odometry, 1 msgs), /topic (std_msgs/msg/String, 1 msgs)"
    )
    assert info.value.exit_code == 3
    assert not (tmp_path / "out.mcap").exists()
    assert not part_path(tmp_path / "out.mcap").exists()


@pytest.mark.parametrize(
    ("options", "what"),
    [
        (
            {"laser_topic": "/pico/laser"},
            "no topic /pico/laser (--laser-topic); laser topics: /scan",
        ),
        ({"odom_topic": "/scan"}, "--odom-topic /scan has type sensor_msgs/msg/LaserScan"),
        ({"cmd_topic": "/nope"}, "no topic /nope (--cmd-topic); command topics: /cmd_vel"),
    ],
)
def test_a_named_topic_that_does_not_fit_is_a_usage_error(
    tmp_path: Path, options: dict[str, str], what: str
) -> None:
    bag = _write_drive(tmp_path, Kind.ros1)
    with pytest.raises(BagTopicError, match=r"^" + str(bag).replace(".", r"\.")) as info:
        import_bag(bag, tmp_path / "out.mcap", **options)  # type: ignore[arg-type]
    assert what in str(info.value)


def test_a_present_cmd_vel_of_another_type_is_named_in_the_warning(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    plan = [
        Msg(100 * MS, "/scan", LASER, m.scan(100 * MS, np.ones(5))),
        Msg(110 * MS, "/cmd_vel", STRING, m.string("forward")),
    ]
    result = import_bag(write(tmp_path / "a.bag", Kind.ros1, m, plan), tmp_path / "out.mcap")
    assert result.topics["cmd"] is None
    assert any(
        "/cmd_vel has type std_msgs/msg/String, not a Twist: the ticks' commands are zero" in w
        for w in result.warnings
    )


def test_a_bag_without_type_definitions_skips_the_unknown_types(tmp_path: Path) -> None:
    m = Messages(ros1=False)
    plan = [*drive(m), Msg(150 * MS, "/bump", BUMP, m.bump())]
    bag = without_definitions(write(tmp_path / "old", Kind.sqlite3, m, plan))
    assert "version: 5" in (bag / "metadata.yaml").read_text()
    _check_schedule(bag)


# -- the schedule --------------------------------------------------------------------------------


def test_fixed_rate_schedule_takes_the_newest_and_counts_what_it_drops(tmp_path: Path) -> None:
    bag = _write_drive(tmp_path, Kind.ros1)
    result = import_bag(bag, tmp_path / "out.mcap", rate_hz=10.0)
    records = _records(result.path)
    assert [r.tick.t_ns for r in records] == [50 * MS, 150 * MS, 250 * MS, 350 * MS]
    assert [r.tick.laser is not None for r in records] == [False, True, True, True]
    assert [r.tick.odom.x if r.tick.odom else None for r in records] == [0.1, 0.2, 0.3, None]
    assert [r.command.vx for r in records] == [0.3, 0.3, 0.5, 0.5]
    assert (result.scans, result.odometry, result.commands) == (3, 3, 2)
    assert not any("replaced" in w for w in result.warnings)
    slow = import_bag(bag, tmp_path / "slow.mcap", rate_hz=4.0)
    # ticks at 50 and 300 ms: the scans of 100 and 200 ms are replaced by the one of 300 ms
    # before a tick sees them
    laser_ticks = [r.tick.laser.t_ns for r in _records(slow.path) if r.tick.laser]
    assert laser_ticks == [299 * MS]
    assert slow.scans == 1
    (warning,) = [w for w in slow.warnings if "replaced" in w]
    assert warning == (
        "--rate 4: 2 of 3 scans were replaced by a newer one before a tick and are not in the log"
    )


# -- broken and degenerate files -----------------------------------------------------------------


def _fails(bag: Path, out: Path, what: str) -> None:
    with pytest.raises(LogError) as info:
        import_bag(bag, out)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(str(bag))
    assert what in text
    assert not out.exists()
    assert not part_path(out).exists()


def test_missing_empty_and_foreign_files(tmp_path: Path) -> None:
    out = tmp_path / "out.mcap"
    _fails(tmp_path / "does" / "not" / "exist.bag", out, "no such file or directory")
    (tmp_path / "empty.bag").write_bytes(b"")
    _fails(tmp_path / "empty.bag", out, "empty file (0 bytes), not a bag")
    (tmp_path / "notes.txt").write_text("not a bag\n")
    _fails(tmp_path / "notes.txt", out, "not a ROS 1 bag, ROS 2 bag directory or MCAP file")
    (tmp_path / "folder").mkdir()
    _fails(tmp_path / "folder", out, "a folder that is not a ROS 2 bag directory")
    _fails(legacy_v12(tmp_path / "old.bag"), out, "ROS bag format V1.2 is not supported")


@pytest.mark.parametrize("kind", ALL_KINDS)
def test_truncated_bags_give_one_line(tmp_path: Path, kind: Kind) -> None:
    bag = _write_drive(tmp_path, kind)
    target = bag if kind in (Kind.ros1, Kind.mcap) else next(bag.glob("run*.*[!l]"))
    truncate(target, 0.6)
    _fails(bag, tmp_path / "out.mcap", str(bag))


def test_the_input_is_never_the_output(tmp_path: Path) -> None:
    bag = _write_drive(tmp_path, Kind.mcap)
    before = bag.read_bytes()
    with pytest.raises(OutputExistsError, match="is the input bag") as info:
        import_bag(bag, bag, force=True)
    assert info.value.exit_code == 2
    assert bag.read_bytes() == before


def test_a_bad_ros1_index_gives_one_line(tmp_path: Path) -> None:
    bag = break_ros1_index(_write_drive(tmp_path, Kind.ros1))
    _fails(bag, tmp_path / "out.mcap", "cannot read bag: malformed bag index")


def test_a_bag_directory_without_metadata(tmp_path: Path) -> None:
    bag = _write_drive(tmp_path, Kind.mcap_dir)
    (bag / "metadata.yaml").unlink()
    _fails(bag, tmp_path / "out.mcap", "bag directory has no metadata.yaml (it holds run.mcap;")


@pytest.mark.parametrize("kind", ALL_KINDS)
def test_zero_messages(tmp_path: Path, kind: Kind) -> None:
    m = Messages(ros1=kind is Kind.ros1)
    declared = write(
        _path(tmp_path, kind), kind, m, [], declare=[("/scan", LASER), ("/odom", ODOM)]
    )
    _fails(declared, tmp_path / "out.mcap", "laser topic /scan has no messages")
    nothing = write(tmp_path / f"none{_path(tmp_path, kind).suffix}", kind, m, [])
    _fails(
        nothing, tmp_path / "out.mcap", "no laser topic (sensor_msgs/msg/LaserScan); topics: none"
    )


def test_compressed_ros1_bags_read_alike(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    for compression in ("bz2", "lz4"):
        bag = write(
            tmp_path / f"{compression}.bag", Kind.ros1, m, drive(m), compression=compression
        )
        shutil.copy(bag, tmp_path / "run.bag")
        (tmp_path / "out.mcap").unlink(missing_ok=True)
        _check_schedule(tmp_path / "run.bag")
