"""``pico demo``, the README's main job, end to end: the files it writes and every claim the README
and its own summary make about them (tick 6, the command channel, the turn that flips, the escape
after the fix), and a closed-loop summary that reports differences it does not judge as such."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from pico_replay.cli import app

pytestmark = pytest.mark.slow
runner = CliRunner()
RERUN = Path(sys.executable).parent / "rerun"


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Result]:
    out = tmp_path_factory.mktemp("demo") / "pico-demo"
    result = runner.invoke(app, ["demo", str(out)])
    assert result.exit_code == 0, result.output
    return out, result


def test_it_writes_both_logs_the_diff_and_the_recording(demo: tuple[Path, Result]) -> None:
    out, result = demo
    for name in ("stuck.mcap", "fixed.mcap", "diff.json", "diff.rrd"):
        assert (out / name).stat().st_size > 0, name
    assert "Traceback" not in result.output
    verify = subprocess.run(
        [str(RERUN), "rrd", "verify", str(out / "diff.rrd")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert verify.returncode == 0, verify.stderr


def test_the_first_divergence_is_the_turn_at_tick_6(demo: tuple[Path, Result]) -> None:
    _, result = demo
    # The README: the recording turns counter-clockwise (va +1.2), the fix clockwise (va -1.2).
    assert (
        "first divergence at tick 6 (t = 0.30 s) in command: "
        "recorded vx +0, vy +0, va +1.2 -> replayed vx +0, vy +0, va -1.2" in result.stderr
    )


def test_the_recorded_run_loops_and_the_fixed_one_escapes(demo: tuple[Path, Result]) -> None:
    out, _ = demo
    verdict = json.loads((out / "diff.json").read_text())
    assert verdict["verdict"] == "pass"
    assert verdict["judged"] == ["closed_loop"]
    loop = verdict["closed_loop"]
    assert loop["baseline"]["escaped"] is False
    assert loop["baseline"]["time_s"] == pytest.approx(300.0)
    assert loop["candidate"]["escaped"] is True
    assert loop["candidate"]["collisions"] == 0
    assert loop["candidate"]["time_s"] < 30.0

    info = runner.invoke(app, ["info", str(out / "stuck.mcap"), "--json"])
    assert info.exit_code == 0, info.output
    summary = json.loads(info.stdout)
    assert summary["outcome"]["escaped"] is False
    states = {row["state"] for row in summary["fsm"]}
    follow = [r for r in summary["fsm"] if r["state"] == "FollowWall"]
    assert "FollowWall" in states
    assert max(r["to_s"] - r["from_s"] for r in follow) > 250.0


def test_the_closed_loop_summary_says_ok_only_of_what_it_checked(
    demo: tuple[Path, Result],
) -> None:
    _, result = demo
    closed = result.stdout.split("closed-loop re-simulation with the fix:", 1)[1]
    rows = {
        line.split("│")[0].strip(): [cell.strip() for cell in line.split("│")]
        for line in closed.splitlines()
        if "│" in line
    }
    # The FSM sequences differ (the fixed run goes to GoToGap): reported, not judged, never "ok".
    assert rows["FSM"][1] == "differs"
    assert "same sequence" not in rows["FSM"][3]
    # The re-simulation is far shorter than the 300 s recording: the ticks only one side has
    # are counted, not hidden behind "N aligned".
    assert rows["Ticks"][1] == "differs"
    assert "missing from the candidate" in rows["Ticks"][3]
    assert rows["Closed loop"][1] == "ok"
