"""``pico record``, ``pico info`` and ``pico import`` through the CLI: outputs and exit codes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.log.writer import part_path
from tests.pico_replay.log.bag_support import (
    Kind,
    Messages,
    break_ros1_index,
    drive,
    legacy_v12,
    truncate,
    write,
)
from tests.pico_replay.log.log_support import synthetic_records, write_log

ROOT = Path(__file__).parents[3]
SCENARIO = ROOT / "maps" / "escape_basic.scenario.json"
FAILURE_SCENARIO = ROOT / "maps" / "escape_failure2020" / "min_line_length_50.scenario.json"
runner = CliRunner()

INFO_KEYS = {"duration_s", "source", "seed", "stack", "topics", "outcome", "fsm"}
OUTCOME_KEYS = {"escaped", "mission_complete", "cabinets_visited", "collisions", "time_s"}


def _check_info_json(data: dict) -> None:  # type: ignore[type-arg]
    assert set(data) >= INFO_KEYS
    assert set(data["outcome"]) == OUTCOME_KEYS
    for topic in data["topics"].values():
        assert set(topic) == {"type", "count", "rate_hz"}
    for run in data["fsm"]:
        assert set(run) == {"machine", "state", "from_s", "to_s"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rec") / "run.mcap"
    result = runner.invoke(
        app, ["record", str(SCENARIO), "-o", str(out), "--seed", "3", "--duration", "4"]
    )
    assert result.exit_code == 0, result.output
    assert "80 ticks" in result.stdout
    return out


def test_record_then_info_json_follows_the_design(recorded: Path) -> None:
    result = runner.invoke(app, ["info", str(recorded), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    _check_info_json(data)
    assert data["source"] == "sim"
    assert data["seed"] == 3
    assert data["stack"] == {"stack": "escape", "components": {}, "params": {}, "seed": 3}
    assert data["duration_s"] == pytest.approx(3.95)
    assert data["topics"]["/pico/tick"] == {
        "type": "pico_msgs/msg/Tick",
        "count": 80,
        "rate_hz": pytest.approx(20.0),
    }
    assert data["topics"]["/pico/laser"]["type"] == "sensor_msgs/msg/LaserScan"
    assert data["outcome"]["escaped"] is False  # 4 s is too short to escape
    assert data["outcome"]["mission_complete"] is None
    assert data["outcome"]["cabinets_visited"] is None
    assert data["outcome"]["collisions"] == 0
    assert data["fsm"][0]["from_s"] == 0.0
    assert data["fsm"][-1]["to_s"] == pytest.approx(3.95)
    assert data["incomplete"] is False
    assert sorted(data["attachments"]) == ["map.json", "scenario.json"]


def test_info_text_shows_topics_outcome_and_timeline(recorded: Path) -> None:
    result = runner.invoke(app, ["info", str(recorded)])
    assert result.exit_code == 0, result.output
    for text in ("/pico/laser", "sensor_msgs/msg/LaserScan", "escape_basic", "outcome", "FindWall"):
        assert text in result.stdout


def test_record_refuses_existing_output(recorded: Path) -> None:
    result = runner.invoke(app, ["record", str(SCENARIO), "-o", str(recorded), "--duration", "1"])
    assert result.exit_code == 2
    assert "exists already" in result.stderr


def test_record_bad_overrides_are_usage_errors(tmp_path: Path) -> None:
    out = str(tmp_path / "x.mcap")
    result = runner.invoke(app, ["record", str(SCENARIO), "-o", out, "--set", "nonsense"])
    assert result.exit_code == 2
    assert "KEY=VALUE" in result.stderr
    result = runner.invoke(app, ["record", str(SCENARIO), "-o", out, "--start", "1,2"])
    assert result.exit_code == 2
    result = runner.invoke(app, ["record", str(SCENARIO), "-o", out, "--set", "no.such.key=1"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    ("content", "what"),
    [(b"", "empty file"), (b"not a log", "not an MCAP"), (b"\x89MCAP0\r\n", "nothing recoverable")],
)
def test_info_on_unreadable_files_is_one_line_and_exit_3(
    tmp_path: Path, content: bytes, what: str
) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    result = runner.invoke(app, ["info", str(path)])
    assert result.exit_code == 3
    assert result.stderr.count("\n") == 1
    assert what in result.stderr
    assert str(path) in result.stderr.replace("\n", "")
    assert result.stdout == ""


def test_info_on_a_truncated_log_recovers_warns_and_exits_3(tmp_path: Path) -> None:
    records = list(synthetic_records(200))
    data = write_log(tmp_path / "run.mcap", records).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    result = runner.invoke(app, ["info", str(cut), "--json"])
    assert result.exit_code == 3
    assert result.stderr.startswith(f"{cut}: incomplete: truncated after byte ")
    assert f" of {cut.stat().st_size}, in a chunk record; recovered " in result.stderr
    assert result.stderr.count("\n") == 1
    info = json.loads(result.stdout)
    _check_info_json(info)
    assert info["incomplete"] is True
    assert info["incomplete_reason"] == info["problem"]
    assert info["problem"].startswith("truncated after byte ")
    # Asked to go on: the same output, exit 0, and a warning that it comes from an incomplete log.
    allowed = runner.invoke(app, ["info", str(cut), "--json", "--allow-incomplete"])
    assert allowed.exit_code == 0
    assert allowed.stdout == result.stdout
    assert "warning:" in allowed.stderr
    assert f"{cut}: incomplete: truncated after byte " in allowed.stderr
    assert 100 < info["ticks"] < 140
    assert info["outcome_derived"] is True
    assert info["outcome"]["collisions"] == 1


def test_sigkilled_record_is_recovered_by_info(tmp_path: Path) -> None:
    out = tmp_path / "killed.mcap"
    part = part_path(out)
    cmd = [
        sys.executable,
        "-c",
        "from pico_replay.cli import app; app()",
        "record",
        str(SCENARIO),
        "-o",
        str(out),
        "--seed",
        "3",
    ]
    with subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    ) as proc:
        deadline = time.monotonic() + 60
        while (not part.exists() or part.stat().st_size < 250_000) and time.monotonic() < deadline:
            assert proc.poll() is None, "the recording ended before it could be killed"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert not out.exists()
    result = runner.invoke(app, ["info", str(part), "--json"])
    assert result.exit_code == 3
    assert result.stderr.startswith(f"{part}: incomplete: ")
    info = json.loads(result.stdout)
    assert info["incomplete"] is True
    assert info["source"] == "sim"
    assert info["seed"] == 3
    assert info["ticks"] >= 20  # at least the complete chunks (about one second each)
    assert info["outcome"]["escaped"] is False


def _bag(tmp_path: Path, kind: Kind = Kind.ros1) -> Path:
    m = Messages(ros1=kind is Kind.ros1)
    name = {"ros1": "run.bag", "mcap": "run.mcap"}.get(kind.value, "run")
    return write(tmp_path / name, kind, m, drive(m))


def test_import_picks_topics_by_type_then_info_and_replay(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    bag = _bag(tmp_path)
    result = runner.invoke(app, ["import", str(bag), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines() == [
        f"{out}: 3 ticks written with 3 scans, 2 odometry and 2 commands (read 3 scans, 3 "
        "odometry and 3 command messages; laser /scan, odom /odom, cmd /cmd_vel)"
    ]
    assert "warning" not in result.stderr
    result = runner.invoke(app, ["info", str(out), "--json"])
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    _check_info_json(data)
    assert data["source"] == "bag"
    assert data["seed"] is None
    assert data["stack"] is None
    assert data["outcome"]["escaped"] is None
    assert data["outcome"]["collisions"] is None
    assert data["outcome"]["time_s"] == pytest.approx(data["duration_s"])
    assert data["fsm"] == []
    assert data["topics"]["/pico/tick"]["count"] == 3
    text = runner.invoke(app, ["info", str(out)]).stdout
    assert "laser_frame_id laser" in text
    replayed = tmp_path / "replayed.mcap"
    result = runner.invoke(app, ["replay", str(out), "--stack", "escape", "-o", str(replayed)])
    assert result.exit_code == 0, result.output
    assert replayed.exists()


def test_import_ros2_directory_named_bag_at_a_fixed_rate_with_a_map(tmp_path: Path) -> None:
    out = tmp_path / "wall.mcap"
    bag = _bag(tmp_path, Kind.sqlite3).rename(tmp_path / "wall.bag")
    map_json = ROOT / "maps" / "escape_basic.json"
    args = ["import", str(bag), "-o", str(out), "--rate", "4", "--map", str(map_json)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "--rate 4: 2 of 3 scans were replaced by a newer one" in result.stderr
    assert "2 ticks written with 1 scans" in result.stdout
    data = json.loads(runner.invoke(app, ["info", str(out), "--json"]).stdout)
    assert data["topics"]["/pico/tick"]["rate_hz"] == pytest.approx(4.0)
    assert data["attachments"] == ["map.json"]


def test_import_without_odometry_or_commands_warns(tmp_path: Path) -> None:
    m = Messages(ros1=True)
    plan = [x for x in drive(m) if x.topic == "/scan"]
    bag = write(tmp_path / "scans.bag", Kind.ros1, m, plan)
    result = runner.invoke(app, ["import", str(bag), "-o", str(tmp_path / "o.mcap")])
    assert result.exit_code == 0, result.output
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 2
    assert "the ticks have no odometry" in warnings[0]
    assert "the ticks' commands are zero" in warnings[1]


def test_import_bad_inputs_are_one_line_and_exit_2_or_3(tmp_path: Path) -> None:
    out = str(tmp_path / "x.mcap")
    bag = _bag(tmp_path)
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    folder = tmp_path / "folder"
    folder.mkdir()
    for sub in ("cut", "broken"):
        (tmp_path / sub).mkdir()
    truncated = truncate(_bag(tmp_path / "cut", Kind.mcap), 0.5)
    cases = [
        ([str(tmp_path / "missing.bag")], 3, "no such file or folder"),
        ([str(folder)], 3, "not a ROS 2 bag directory"),
        ([str(empty)], 3, "empty file"),
        ([str(legacy_v12(tmp_path / "v12.bag"))], 3, "V1.2 is not supported"),
        ([str(break_ros1_index(_bag(tmp_path / "broken")))], 3, "malformed bag index"),
        ([str(truncated)], 3, str(truncated)),
        ([str(bag), "--laser-topic", "/nope"], 2, "no topic /nope (--laser-topic)"),
        ([str(bag), "--cmd-topic", "/scan"], 2, "--cmd-topic /scan has type"),
        ([str(bag), "--rate", "0"], 2, "--rate"),
    ]
    for args, code, what in cases:
        result = runner.invoke(app, ["import", *args, "-o", out])
        assert result.exit_code == code, (args, result.output)
        assert "Traceback" not in result.output
        lines = result.stderr.strip().splitlines()
        if code == 3:
            assert len(lines) == 1, lines
        assert what in result.stderr, (args, result.stderr)
        assert not Path(out).exists()


@pytest.mark.parametrize(
    ("kind", "what"), [(Kind.ros1, "a ROS 1 bag"), (Kind.sqlite3, "a ROS 2 bag directory")]
)
def test_info_on_a_bag_suggests_import(tmp_path: Path, kind: Kind, what: str) -> None:
    bag = _bag(tmp_path, kind)
    result = runner.invoke(app, ["info", str(bag)])
    assert result.exit_code == 3
    assert result.stderr.splitlines() == [
        f"error: {bag}: {what}, not a pico log: convert it with `pico import {bag} -o run.mcap`"
    ]
    assert result.stdout == ""


def test_info_on_a_foreign_mcap_lists_it_and_suggests_import(tmp_path: Path) -> None:
    bag = _bag(tmp_path, Kind.mcap)
    result = runner.invoke(app, ["info", str(bag)])
    assert result.exit_code == 0
    assert "/scan" in result.stdout
    assert f"convert it with `pico import {bag} -o run.mcap`" in result.stderr


def test_ctrl_c_ends_record_with_a_finished_log(tmp_path: Path) -> None:
    # A long run (the stuck 2020 scenario with a 1-hour limit) interrupted by SIGINT.
    scenario = json.loads(FAILURE_SCENARIO.read_text())
    scenario["map"] = str((FAILURE_SCENARIO.parent / scenario["map"]).resolve())
    scenario["time_limit_s"] = 3600
    long_run = tmp_path / "long.scenario.json"
    long_run.write_text(json.dumps(scenario))
    out = tmp_path / "interrupted.mcap"
    cmd = [sys.executable, "-m", "pico_replay", "record", str(long_run), "-o", str(out)]
    with subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True) as proc:
        part = part_path(out)
        deadline = time.monotonic() + 60
        while (not part.exists() or part.stat().st_size < 100_000) and time.monotonic() < deadline:
            assert proc.poll() is None, "the recording ended before it could be interrupted"
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "interrupted" in err
    assert "Traceback" not in err
    assert out.exists()
    assert not part_path(out).exists()
    result = runner.invoke(app, ["info", str(out), "--json"])
    assert result.exit_code == 0
    info = json.loads(result.stdout)
    assert info["incomplete"] is False
    assert info["interrupted"] is True
    assert info["ticks"] > 0


def test_import_help_says_what_changes_in_a_scan() -> None:
    result = runner.invoke(app, ["import", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    assert "angle_max becomes angle_min + (N - 1) x angle_increment" in text
    assert "intensities are not kept" in text
    assert (
        "frame_id, time_increment, scan_time and recorded angle_max go to the log's metadata"
        in text
    )
    assert "(default: the bag's one LaserScan topic, or /scan)" in text
