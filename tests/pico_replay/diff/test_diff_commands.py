"""Command channel and the divergence horizon."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from pico_replay.diff import CommandDiff, Tolerances, align, diff_commands
from pico_replay.run.records import TickRecord
from pico_stack.frames import Command

MakeRun = Callable[..., list[TickRecord]]


def _diff(base: list[Command], cand: list[Command], run: MakeRun, **tol: Any) -> CommandDiff:
    b = run(len(base), commands=base)
    c = run(len(cand), commands=cand)
    return diff_commands(align(b, c), Tolerances(**tol))


def test_equal_commands_never_diverge(run: MakeRun) -> None:
    cmds = [Command(vx=0.5, va=0.1 * k) for k in range(5)]
    d = _diff(cmds, cmds, run)
    assert d.first_divergent_tick is None
    assert d.max_abs == (0.0, 0.0, 0.0)
    assert not d.regression


def test_horizon_is_first_tick_beyond_tolerance(run: MakeRun) -> None:
    base = [Command(vx=0.5)] * 6
    cand = [Command(vx=0.5), Command(vx=0.501), Command(vx=0.501), Command(vx=0.45)] + [
        Command(vx=0.5)
    ] * 2
    assert _diff(base, cand, run).first_divergent_tick == 1
    loose = _diff(base, cand, run, command_vx=0.01)
    assert loose.first_divergent_tick == 3
    assert loose.max_abs[0] == pytest.approx(0.05)
    assert loose.divergent_count == 1
    assert loose.first_divergence is not None
    assert loose.first_divergence.baseline == {
        "vx": 0.5,
        "vy": 0.0,
        "va": 0.0,
        "speak": None,
        "open_door": False,
    }


@pytest.mark.parametrize(
    ("axis", "key"), [("vx", "command_vx"), ("vy", "command_vy"), ("va", "command_va")]
)
def test_each_axis_has_its_own_tolerance(run: MakeRun, axis: str, key: str) -> None:
    base = [Command()] * 2
    cand = [Command(), Command(**{axis: 0.2})]  # type: ignore[arg-type]
    assert _diff(base, cand, run, **{key: 0.3}).first_divergent_tick is None
    assert _diff(base, cand, run, **{key: 0.1}).first_divergent_tick == 1


def test_speak_and_door_requests_count(run: MakeRun) -> None:
    base = [Command(), Command(), Command()]
    cand = [Command(), Command(speak="cabinet 2"), Command(open_door=True)]
    d = _diff(base, cand, run)
    assert d.first_divergent_tick == 1
    assert (d.speak_mismatches, d.open_door_mismatches) == (1, 1)


def test_non_finite_command_diverges(run: MakeRun) -> None:
    d = _diff([Command()] * 2, [Command(), Command(va=math.nan)], run, command_va=math.inf)
    assert d.first_divergent_tick == 1
    assert d.nan_count == 1
    assert d.max_abs == (0.0, 0.0, 0.0)
