"""Replay: open-loop lockstep, windows, self-check, diff verdicts and exit codes, determinism
across processes, closed loop, rerun output."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from pico_replay.replay import (
    ReplayError,
    Side,
    TimePoint,
    Window,
    first_difference,
    recorded_side,
    run_side,
    self_check,
)
from pico_stack.frames import Command
from tests.pico_replay.log.log_support import untimed_messages

runner = CliRunner()


def _cli(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_replay_with_own_spec_reproduces_the_recording(escape_log: Path) -> None:
    recorded = recorded_side(escape_log)
    replayed = run_side(escape_log, Side())
    assert len(replayed.records) == len(recorded.records) == 160
    assert self_check(recorded.records, replayed.records).passed
    # Inputs, ground truth and events are carried over unchanged.
    for old, new in zip(recorded.records, replayed.records, strict=True):
        assert old.tick == new.tick
        assert old.ground_truth == new.ground_truth


def test_check_command_passes_and_names_ticks(escape_log: Path) -> None:
    code, out, _ = _cli("replay", str(escape_log), "--check")
    assert code == 0
    assert "160 ticks reproduced exactly" in out


def _perturbed_copy(log: Path, dest: Path, tick: int) -> Path:
    with LogReader(log) as reader:
        records = list(reader.ticks())
        metadata = reader.metadata()
        attachments = reader.attachments()
    with LogWriter(dest, metadata=metadata, attachments=attachments) as writer:
        for record in records:
            changed = record
            if record.tick.index == tick:
                command = dataclasses.replace(record.command, vx=record.command.vx + 1e-9)
                changed = dataclasses.replace(record, command=command)
            writer.write_tick(changed)
    return dest


def test_check_fails_on_a_perturbed_log_naming_tick_and_field(
    escape_log: Path, tmp_path: Path
) -> None:
    bad = _perturbed_copy(escape_log, tmp_path / "bad.mcap", tick=37)
    code, out, _ = _cli("replay", str(bad), "--check")
    assert code == 1
    assert "tick 37" in out
    assert "command.vx" in out


def test_first_difference_paths() -> None:
    a = Command(0.1, 0.0, 0.0)
    assert first_difference(a, a) is None
    assert first_difference(a, Command(0.1, 0.0, 0.5), "command") == "command.va"
    assert first_difference(Command(0.0), Command(-0.0), "c") == "c.vx"  # bit-exact


def test_diff_with_same_stack_passes_and_json_follows_design(escape_log: Path) -> None:
    code, out, _ = _cli("replay", str(escape_log), "--diff", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["verdict"] == "pass"
    assert doc["ticks"] == 160
    assert doc["first_divergence"] is None
    assert doc["divergence_horizon_tick"] is None
    assert doc["closed_loop"] is None
    for key in ("max_m", "mean_m", "p95_m", "max_heading_rad", "first_over_tolerance_tick"):
        assert key in doc["pose"]
    assert set(doc["fsm"]) >= {"first_divergent_tick", "edits"}
    assert set(doc["links"]) >= {"max_delta", "blocked_flips", "path_changes"}


def test_diff_with_changed_parameter_is_a_regression(escape_log: Path, tmp_path: Path) -> None:
    junit = tmp_path / "r.xml"
    code, out, _ = _cli(
        "replay",
        str(escape_log),
        "--set",
        "perception.min_line_length=50",
        "--diff",
        "--json",
        "--junit",
        str(junit),
    )
    assert code == 1
    doc = json.loads(out)
    assert doc["verdict"] == "regression"
    first = doc["first_divergence"]
    assert first is not None
    assert first["channel"] in {"fsm", "command", "pose"}
    assert doc["divergence_horizon_tick"] is not None
    assert b"<failure" in junit.read_bytes()


def test_usage_and_input_errors_are_one_line(escape_log: Path, tmp_path: Path) -> None:
    code, _, err = _cli("replay", str(escape_log), "--set", "perception.nope=1", "--diff")
    assert code == 2
    assert "nope" in err
    assert len(err.strip().splitlines()) == 1
    code, _, err = _cli("replay", str(escape_log), "--from", "soon")
    assert code == 2
    assert "--from" in err
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a log")
    code, _, err = _cli("replay", str(junk), "--diff")
    assert code == 3
    assert str(junk) in err
    assert "Traceback" not in err
    code, _, err = _cli("replay", str(tmp_path / "missing.mcap"))
    assert code == 3
    out = tmp_path / "o.mcap"
    out.write_bytes(b"")
    code, _, err = _cli("replay", str(escape_log), "-o", str(out))
    assert code == 2
    assert "--force" in err


def test_window_and_warmup(escape_log: Path) -> None:
    full = run_side(escape_log, Side(), window=Window(TimePoint(seconds=2.0), TimePoint(tick=120)))
    assert [r.tick.index for r in full.records] == list(range(40, 120))
    recorded = recorded_side(escape_log, Window(TimePoint(seconds=2.0), TimePoint(tick=120)))
    # A full warm-up reproduces the recorded window exactly.
    assert self_check(recorded.records, full.records).passed
    cold = run_side(escape_log, Side(), window=Window(TimePoint(tick=40), None, "none"))
    assert cold.records[0].tick.index == 40
    with pytest.raises(ReplayError):
        Window(warmup="later")
    with pytest.raises(ReplayError):
        TimePoint.parse("2.5t", "--from")


def test_output_log_is_byte_identical_across_processes(escape_log: Path, tmp_path: Path) -> None:
    outs = [tmp_path / "a.mcap", tmp_path / "b.mcap"]
    for out in outs:
        subprocess.run(
            [sys.executable, "-m", "pico_replay", "replay", str(escape_log), "-o", str(out)],
            check=True,
            capture_output=True,
            env={**os.environ, "PYTHONHASHSEED": str(outs.index(out) + 7)},
        )
    # Byte-identical except /stack/timing, the measured wall time of each step.
    assert untimed_messages(outs[0]) == untimed_messages(outs[1])
    with LogReader(outs[0]) as reader, LogReader(outs[1]) as other:
        assert reader.metadata() == other.metadata()
        assert "/stack/timing" in reader.summary().topics
        assert reader.metadata().extra["replay_of"] == escape_log.name


def test_closed_loop_requires_a_sim_log_and_compares_outcomes(escape_log: Path) -> None:
    code, out, _ = _cli("replay", str(escape_log), "--closed-loop", "--diff", "--json")
    assert code == 0
    doc = json.loads(out)
    loop = doc["closed_loop"]
    assert loop["baseline"]["collisions"] == loop["candidate"]["collisions"]
    assert loop["baseline"]["time_s"] == loop["candidate"]["time_s"]


def test_rrd_of_a_diff_has_both_runs_and_verifies(escape_log: Path, tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    rrd = tmp_path / "d.rrd"
    code, _, _ = _cli(
        "replay", str(escape_log), "--set", "perception.min_line_length=50", "--diff",
        "--rrd", str(rrd),
    )  # fmt: skip
    assert code == 1
    entities = {c.entity_path for c in RrdReader(str(rrd)).stream().to_chunks()}
    assert {"/baseline/laser", "/candidate/laser", "/diff/first_divergence"} <= entities
    verify = Path(sys.executable).parent / "rerun"
    done = subprocess.run(
        [str(verify), "rrd", "verify", str(rrd)],
        capture_output=True,
        env={**os.environ, "CI": "true"},
        check=False,
    )
    assert done.returncode == 0, done.stderr


def test_view_writes_a_single_run_recording(escape_log: Path, tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    rrd = tmp_path / "v.rrd"
    code, _, _ = _cli("view", str(escape_log), "-o", str(rrd))
    assert code == 0
    entities = {c.entity_path for c in RrdReader(str(rrd)).stream().to_chunks()}
    assert "/run/laser" in entities
    assert "/map/walls" in entities
    # The measured step times as a timeline: the whole step and each timed component.
    assert {"/run/timing/step", "/run/timing/perception", "/run/timing/control"} <= entities


def test_an_imported_robot_log_replays_through_a_named_stack(tmp_path: Path) -> None:
    from pico_replay.log.importer import import_bag
    from tests.pico_replay.log.bag_support import Kind, Messages, robot_run, write

    m = Messages(ros1=True)
    bag = write(tmp_path / "robot.bag", Kind.ros1, m, robot_run(m, 60))
    log = tmp_path / "robot.mcap"
    import_bag(bag, log)
    code, _, err = _cli("replay", str(log), "--diff")
    assert code == 2
    assert "--stack" in err
    code, _, err = _cli("replay", str(log), "--stack", "escape", "--diff")
    assert code == 3
    assert "no stack outputs" in err
    out = tmp_path / "replayed.mcap"
    code, _, err = _cli("replay", str(log), "--stack", "escape", "-o", str(out))
    assert code == 0, err
    assert len(recorded_side(out).records) == 60


def test_an_imported_log_takes_a_stack_in_check_and_plot(tmp_path: Path) -> None:
    from pico_replay.log.importer import import_bag
    from tests.pico_replay.log.bag_support import Kind, Messages, robot_run, write

    m = Messages(ros1=True)
    bag = write(tmp_path / "robot.bag", Kind.ros1, m, robot_run(m, 20))
    log = tmp_path / "robot.mcap"
    import_bag(bag, log)
    # --check on a log without a spec: the advice to pass --stack is one --check accepts.
    code, _, err = _cli("replay", str(log), "--check")
    assert code == 2
    assert "--stack" in err
    code, out, err = _cli("replay", str(log), "--check", "--stack", "escape")
    assert code in (0, 1), err  # a verdict on the robot's commands, not a usage error
    assert "self-check" in out
    assert "trace" not in out  # an imported log recorded commands only
    # plot: the same advice, and the option it names.
    png = tmp_path / "local.png"
    code, _, err = _cli("plot", str(log), "--tick", "3", "-o", str(png))
    assert code == 2
    assert "--stack" in err
    code, _, err = _cli("plot", str(log), "--tick", "3", "-o", str(png), "--stack", "escape")
    assert code == 0, err
    assert png.read_bytes().startswith(b"\x89PNG")


def test_check_takes_no_stack_for_a_log_that_records_one(escape_log: Path) -> None:
    code, _, err = _cli("replay", str(escape_log), "--check", "--stack", "escape")
    assert code == 2
    assert "--stack is for a log that records none" in err


def test_a_bad_repo_is_named_as_such(escape_log: Path, tmp_path: Path) -> None:
    missing = tmp_path / "nonexist"
    code, _, err = _cli(
        "replay", str(escape_log), "--diff", "--rev", "HEAD", "--repo", str(missing)
    )
    assert code == 2
    assert f"--repo {missing}: no such folder" in err
    plain = tmp_path / "plain"
    plain.mkdir()
    code, _, err = _cli("replay", str(escape_log), "--diff", "--rev", "HEAD", "--repo", str(plain))
    assert code == 2
    assert "not a git repository" in err


FIXTURES = sorted((Path(__file__).resolve().parents[3] / "fixtures").glob("*.mcap"))


@pytest.mark.parametrize("log", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_self_check_passes_on_every_fixture(log: Path) -> None:
    code, out, err = _cli("replay", str(log), "--check")
    assert code == 0, out + err
    assert "reproduced exactly" in out


def test_there_are_fixtures() -> None:
    assert len(FIXTURES) >= 5
