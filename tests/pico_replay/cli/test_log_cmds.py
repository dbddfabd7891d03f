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
from tests.pico_replay.log.log_support import synthetic_records, write_log

ROOT = Path(__file__).parents[3]
SCENARIO = ROOT / "maps" / "escape_basic.scenario.json"
FAILURE_SCENARIO = ROOT / "maps" / "escape_failure2020" / "min_line_length_50.scenario.json"
LOGS = ROOT / "tests" / "data" / "logs"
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


def test_import_real_log_then_info(tmp_path: Path) -> None:
    out = tmp_path / "neato.mcap"
    bag = LOGS / "ros1" / "comprobo18_yycho__test_drive.bag"
    args = [
        "import",
        str(bag),
        "-o",
        str(out),
        "--laser-topic",
        "/scan",
        "--odom-topic",
        "/odom",
        "--cmd-topic",
        "/cmd_vel",
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "60 ticks" in result.stdout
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


def test_import_ros2_sqlite_at_a_fixed_rate_with_a_map(tmp_path: Path) -> None:
    out = tmp_path / "wall.mcap"
    bag = LOGS / "ros2" / "comprobo23_matsoukas__wall_follower"
    args = [
        "import",
        str(bag),
        "-o",
        str(out),
        "--laser-topic",
        "/scan",
        "--odom-topic",
        "/odom",
        "--cmd-topic",
        "/cmd_vel",
        "--rate",
        "10",
        "--map",
        str(ROOT / "maps" / "escape_basic.json"),
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(runner.invoke(app, ["info", str(out), "--json"]).stdout)
    assert data["topics"]["/pico/tick"]["rate_hz"] == pytest.approx(10.0)
    assert data["attachments"] == ["map.json"]


def test_import_missing_topic_and_malformed_bags_exit_3(tmp_path: Path) -> None:
    out = str(tmp_path / "x.mcap")
    result = runner.invoke(app, ["import", str(LOGS / "ros1" / "fuse__turtlebot3.bag"), "-o", out])
    assert result.exit_code == 3
    assert "no laser topic /pico/laser" in result.stderr
    assert "/scan" in result.stderr
    for bag in (
        "rosbagjs__empty-file.bag",
        "ccny_scan_tools_sparsifier__demo.bag",
        "ccny_scan_tools__demo.bag",
        "rosbag2__reindex_multiple_files_mcap",
    ):
        result = runner.invoke(
            app, ["import", str(LOGS / "malformed" / bag), "-o", out, "--laser-topic", "/scan"]
        )
        assert result.exit_code == 3, bag
        assert "Traceback" not in result.output
        assert bag in result.stderr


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
