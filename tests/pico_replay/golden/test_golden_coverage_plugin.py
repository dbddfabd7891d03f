"""``pico golden coverage`` and the pytest plugin ``--pico-golden``."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.golden.coverage import known_machines, suite_coverage
from pico_replay.golden.suite import discover
from pico_stack.strategy import TRANSITIONS

from .conftest import Forge

runner = CliRunner()


def test_known_machine_is_the_escape_transition_table() -> None:
    escape = known_machines()["escape"]
    assert len(escape.transitions) == len(TRANSITIONS)
    assert ("GoToFinish", "past_finish", "Finished") in escape.transitions
    assert "FindWall" in escape.states


def test_coverage_counts_states_and_lists_what_is_not_covered(suite: Path) -> None:
    report = suite_coverage(discover(suite))
    escape = next(m for m in report.machines if m.machine == "escape")
    ticks = sum(escape.state_ticks.values())
    assert ticks == 220  # 6 s + 5 s at 20 Hz, one FSM status per tick
    assert escape.uncovered_states is not None
    assert "Finished" in escape.uncovered_states
    assert escape.uncovered_transitions is not None
    covered = {(a, ev, b) for (a, b, ev) in escape.transitions}
    assert covered.isdisjoint(escape.uncovered_transitions)
    assert covered | set(escape.uncovered_transitions) == set(
        known_machines()["escape"].transitions
    )
    assert report.logs_with_links == ()


def test_coverage_json_and_text(suite: Path) -> None:
    result = runner.invoke(app, ["golden", "coverage", str(suite), "--json"])
    data = json.loads(result.stdout)
    assert result.exit_code == 0
    assert data["fsm"][0]["machine"] == "escape"
    assert data["links"]["logs_with_links"] == []
    text = runner.invoke(app, ["golden", "coverage", str(suite)]).stdout
    assert "NOT COVERED escape/GoToFinish→Finished (past_finish)" in text
    assert "no log records link costs" in text


def _pytest(folder: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    loaded = any(ep.name == "pico_golden" for ep in entry_points(group="pytest11"))
    plugin = [] if loaded else ["-p", "pico_replay.golden.pytest_plugin"]
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *plugin]
    args += ["--pico-golden", str(folder), str(cwd)]
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, check=False)


def test_pytest_plugin_reports_each_log_and_the_first_divergence(
    suite: Path, tmp_path: Path, forge: Forge
) -> None:
    empty = tmp_path / "project"
    empty.mkdir()
    done = _pytest(suite, empty)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 passed" in done.stdout

    # References recorded with min_line_length 20 but claiming 50: the replay must diverge.
    log = suite / "escape_noisy.mcap"
    spec = {
        "stack": "escape",
        "components": {},
        "params": {"perception.min_line_length": "50"},
        "seed": 3,
    }
    forge(log, log, stack=spec)
    done = _pytest(suite, empty)
    assert done.returncode == 1
    assert "1 failed, 1 passed" in done.stdout
    assert "REGRESSION escape_noisy.mcap: first divergence at tick" in done.stdout
    assert "  baseline:  {" in done.stdout
    assert f"golden[{suite}]::escape_noisy.mcap" in done.stdout


def test_links_and_unknown_machines_are_covered_without_guessing(tmp_path: Path) -> None:
    import numpy as np

    from pico_replay.log.metadata import RunMetadata, Source
    from pico_replay.log.writer import LogWriter
    from pico_replay.run.records import TickRecord
    from pico_stack.frames import Command, FsmStatus, LinkCosts, Tick, Trace

    edges = np.array([[0, 1], [1, 2], [2, 3]], dtype=np.int32)
    states = ("DRIVE", "DRIVE", "AT_CABINET", "AT_CABINET")
    costs = ([1.0, 1.0, 1.0], [1.0, 5.0, 1.0], [1.0, 5.0, 1.0], [1.0, 5.0, 1.0])
    paths = ((0, 1, 2), (2, 1), (), ())
    log = tmp_path / "synthetic.mcap"
    with LogWriter(log, metadata=RunMetadata(source=Source.sim)) as writer:
        for k in range(4):
            trace = Trace(
                fsm=FsmStatus("hospital", states[k], "arrived" if k == 2 else None),
                links=LinkCosts(edges, np.array(costs[k]), paths[k]),
            )
            writer.write_tick(
                TickRecord(Tick(k, (k + 1) * 50_000_000, None, None), Command(), trace)
            )
    report = suite_coverage([log])
    hospital = next(m for m in report.machines if m.machine == "hospital")
    assert hospital.transitions == {("DRIVE", "AT_CABINET", "arrived"): 1}
    assert hospital.uncovered_transitions is None  # not a machine pico_stack defines
    assert report.logs_with_links == ("synthetic.mcap",)
    assert report.cost_changed_edges == {(1, 2): 1}
    assert report.path_edges == {(0, 1): 1, (1, 2): 2}
