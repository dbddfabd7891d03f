"""The terminal summary leads with the verdict and the first divergence."""

from __future__ import annotations

import io
from collections.abc import Callable

from rich.console import Console

from pico_replay.diff import DiffResult, diff_runs
from pico_replay.report.terminal import print_summary
from pico_replay.run.records import TickRecord

MakeRun = Callable[..., list[TickRecord]]


def _render(result: DiffResult, name: str | None = None) -> list[str]:
    buffer = io.StringIO()
    console = Console(file=buffer, width=120, color_system=None)
    print_summary(result, console, name=name)
    return buffer.getvalue().splitlines()


def test_pass_names_the_verdict_first(run: MakeRun) -> None:
    records = run(8)
    lines = _render(diff_runs(records, records), name="escape_01.mcap")
    assert lines[0].startswith("PASS")
    assert "escape_01.mcap" in lines[0]
    assert "8 ticks" in lines[0]
    text = "\n".join(lines)
    assert "Channels" in text
    assert "FAIL" not in text


def test_regression_leads_with_the_first_divergence(run: MakeRun) -> None:
    base = run(8)
    cand = run(8, states=["DRIVE"] * 5 + ["TURN"] * 3, paths=[(0, 1, 2)] * 6 + [(0, 2)] * 2)
    lines = _render(diff_runs(base, cand))
    assert lines[0].startswith("REGRESSION")
    assert "tick 5" in lines[0]
    assert "t = 0.250 s" in lines[0]
    assert "fsm" in lines[0]
    assert "DRIVE" in lines[1]
    assert lines[1].lstrip().startswith("baseline")
    assert "TURN" in lines[2]
    assert lines[2].lstrip().startswith("candidate")
    text = "\n".join(lines)
    assert "FSM edits" in text
    assert "Planned path" in text
    assert "Time in state" in text


def test_error_names_the_verdict_and_the_problem(run: MakeRun) -> None:
    lines = _render(diff_runs(run(3), []))
    assert lines[0].startswith("ERROR")
    assert any("candidate: no ticks" in line for line in lines)
