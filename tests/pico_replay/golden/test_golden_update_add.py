"""``pico golden update`` and ``pico golden add``: deliberate, atomic, with provenance."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.diff import Verdict
from pico_replay.golden.check import check_log
from pico_replay.golden.update import apply_update, stage_update, staged_path
from pico_replay.log.reader import LogReader
from pico_stack.params import apply_overrides
from pico_stack.stacks import StackSpec

from .conftest import MAPS

runner = CliRunner()
MLL50 = "perception.min_line_length=50"


def invoke(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["golden", *args])
    return result.exit_code, result.stdout, result.stderr


def test_update_refuses_without_yes_off_a_terminal_and_keeps_the_log(suite: Path) -> None:
    log = suite / "escape_noisy.mcap"
    before = log.read_bytes()

    code, out, err = invoke("update", str(log), "--set", MLL50)

    assert code == 2
    assert "refusing to replace 1 golden logs without --yes" in err
    assert "update escape_noisy.mcap (re-replay):" in out
    assert log.read_bytes() == before
    assert not staged_path(log).exists()


def test_update_with_yes_makes_a_regressed_suite_pass(suite: Path) -> None:
    code, _, _ = invoke("check", str(suite), "--set", MLL50)
    assert code == 1

    code, out, _ = invoke("update", str(suite), "--set", MLL50, "--yes")
    assert code == 0
    assert "check of the old references: regression, first divergence at tick" in out
    assert f"replaced {suite / 'escape_noisy.mcap'}" in out

    assert invoke("check", str(suite), "--set", MLL50)[0] == 0
    assert invoke("check", str(suite))[0] == 0  # the override is now part of the spec
    with LogReader(suite / "escape_noisy.mcap") as reader:
        meta = reader.metadata()
    assert meta.stack is not None
    assert meta.stack["params"] == {"perception.min_line_length": "50"}
    assert meta.seed == 3
    assert meta.git_dirty is not None
    assert meta.extra["replay_mode"] == "open-loop"
    assert meta.extra["recorded_stack"].startswith("{")


def test_re_replay_keeps_the_inputs_after_a_change_of_default(
    suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = suite / "escape_noisy.mcap"
    with LogReader(log) as reader:
        inputs_before = [(r.tick, r.ground_truth, r.events) for r in reader.ticks()]
    original = StackSpec.resolved_params

    def changed_default(self: StackSpec, root: object = None) -> object:
        return apply_overrides(original(self, root), {"perception.min_line_length": "50"})  # type: ignore[arg-type]

    monkeypatch.setattr(StackSpec, "resolved_params", changed_default)
    assert check_log(log).verdict is Verdict.REGRESSION
    plan = stage_update(log)
    assert plan.changed
    assert plan.diff.verdict is Verdict.REGRESSION
    apply_update(plan)
    assert check_log(log).verdict is Verdict.PASS
    with LogReader(log) as reader:
        inputs_after = [(r.tick, r.ground_truth, r.events) for r in reader.ticks()]
    assert len(inputs_after) == len(inputs_before)
    assert all(
        a[0].index == b[0].index and a[1:] == b[1:]
        for a, b in zip(inputs_after, inputs_before, strict=True)
    )


def test_an_unchanged_log_is_left_alone(suite: Path) -> None:
    log = suite / "escape_noisy.mcap"
    before = log.read_bytes()
    code, out, _ = invoke("update", str(log), "--yes")
    assert code == 0
    assert "unchanged escape_noisy.mcap" in out
    assert "nothing to update" in out
    assert log.read_bytes() == before


def test_resimulate_re_records_from_the_attached_scenario(suite: Path) -> None:
    log = suite / "escape_noisy.mcap"
    code, out, _ = invoke("update", str(log), "--resimulate", "--set", MLL50, "--yes")
    assert code == 0
    assert "update escape_noisy.mcap (re-simulate):" in out
    assert "  outcome: " in out
    with LogReader(log) as reader:
        meta = reader.metadata()
    assert meta.extra["replay_mode"] == "closed-loop"
    assert meta.extra["duration_s"] == "6.0"  # the re-simulation ends where the recording did
    assert check_log(log, [("perception.min_line_length", "50")]).verdict is Verdict.PASS


def test_add_records_a_log_with_tolerances_and_a_readme_line(tmp_path: Path) -> None:
    folder = tmp_path / "suite"
    scenario = str(MAPS / "escape_noisy.scenario.json")
    code, out, _ = invoke("add", scenario, str(folder), "--duration", "3", "--name", "short")
    assert code == 0
    assert out.startswith(f"added {folder / 'short.mcap'} (60 ticks")
    assert (folder / "short.toml").read_text().startswith("# Tolerances of this golden log")
    readme = (folder / "README.md").read_text()
    assert "| `short.mcap` | escape_noisy | 3 | " in readme
    assert "FSM " in readme
    assert invoke("check", str(folder))[0] == 0

    code, _, err = invoke("add", scenario, str(folder), "--duration", "3", "--name", "short")
    assert code == 2
    assert "exists already" in err
    code, _, err = invoke("add", scenario, str(folder), "--name", "../evil")
    assert code == 2
