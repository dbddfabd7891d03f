"""The verdict: pass / regression / error, exit codes, the earliest divergence, closed loop."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pico_replay.diff import EXIT_CODES, Tolerances, Verdict, diff_runs
from pico_replay.run.records import Outcome, TickRecord
from pico_stack.frames import Command

MakeRun = Callable[..., list[TickRecord]]


def test_identical_runs_pass_with_zero_metrics(run: MakeRun) -> None:
    records = run(20)
    result = diff_runs(records, records)
    assert result.verdict is Verdict.PASS
    assert result.exit_code == 0
    assert result.ticks == 20
    assert result.first_divergence is None
    assert result.divergence_horizon_tick is None
    assert result.regressions == ()
    assert result.errors == ()
    assert (result.pose.max_m, result.pose.max_heading_rad, result.links.max_delta) == (0, 0, 0)
    assert result.fsm.edits == ()
    assert result.closed_loop is None


@pytest.mark.parametrize(
    ("base_n", "cand_n", "error"),
    [(0, 5, "baseline: no ticks"), (5, 0, "candidate: no ticks"), (0, 0, "baseline: no ticks")],
)
def test_no_data_never_passes(run: MakeRun, base_n: int, cand_n: int, error: str) -> None:
    result = diff_runs(run(base_n), run(cand_n))
    assert result.verdict is Verdict.ERROR
    assert result.exit_code == 3
    assert error in result.errors
    assert result.ticks == 0


def test_disjoint_and_duplicated_ticks_are_errors(run: MakeRun) -> None:
    disjoint = diff_runs(run(3), run(3, first_index=10))
    assert disjoint.verdict is Verdict.ERROR
    assert "no tick index in common" in disjoint.errors[0]
    records = run(3)
    duplicated = diff_runs([*records, records[1]], records)
    assert duplicated.errors == ("baseline: tick 1 appears 2 times",)
    assert duplicated.verdict is Verdict.ERROR


def test_missing_and_extra_ticks_regress(run: MakeRun) -> None:
    base = run(10)
    short = diff_runs(base, base[:7])
    assert short.verdict is Verdict.REGRESSION
    assert short.exit_code == 1
    assert short.regressions == ("ticks",)
    assert short.alignment.missing == (7, 8, 9)
    assert short.first_divergence is not None
    assert (short.first_divergence.channel, short.first_divergence.tick) == ("ticks", 7)
    assert short.first_divergence.candidate is None
    long = diff_runs(base[:7], base)
    assert long.alignment.extra == (7, 8, 9)
    assert long.verdict is Verdict.REGRESSION


def test_first_divergence_is_the_earliest_over_all_channels(run: MakeRun) -> None:
    base = run(10)
    poses = [(0.1 * k + (0.5 if k >= 6 else 0.0), 0.0, 0.0) for k in range(10)]
    commands = [Command(vx=0.5 if k < 4 else 0.3) for k in range(10)]
    states = ["DRIVE"] * 8 + ["TURN"] * 2
    result = diff_runs(base, run(10, poses=poses, commands=commands, states=states))
    assert result.regressions == ("pose", "fsm", "commands")
    assert result.first_divergence is not None
    assert (result.first_divergence.channel, result.first_divergence.tick) == ("command", 4)
    assert result.first_divergence.t_s == pytest.approx(0.2)
    assert result.divergence_horizon_tick == 4
    assert result.pose.first_over_tolerance_tick == 6
    assert result.fsm.first_divergent_tick == 8


def test_ties_prefer_traces_over_commands(run: MakeRun) -> None:
    poses = [(0.1 * k + (0.5 if k >= 3 else 0.0), 0.0, 0.0) for k in range(5)]
    commands = [Command(vx=0.5 if k < 3 else 0.3) for k in range(5)]
    result = diff_runs(run(5), run(5, poses=poses, commands=commands))
    assert result.first_divergence is not None
    assert result.first_divergence.channel == "pose"


def test_tolerances_turn_a_regression_into_a_pass(run: MakeRun) -> None:
    poses = [(0.1 * k + 0.01, 0.0, 0.0) for k in range(5)]
    cand = run(5, poses=poses)
    assert diff_runs(run(5), cand).verdict is Verdict.REGRESSION
    assert diff_runs(run(5), cand, Tolerances(pose_m=0.02)).verdict is Verdict.PASS


def _outcome(**changes: object) -> Outcome:
    base = Outcome(
        escaped=None, mission_complete=True, cabinets_visited=(0, 3), collisions=0, time_s=120.0
    )
    return dataclasses.replace(base, **changes)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("candidate", "reason"),
    [
        (_outcome(mission_complete=False), "mission_complete"),
        (_outcome(collisions=2), "collisions"),
        (_outcome(cabinets_visited=(3, 0)), "cabinets_visited"),
        (_outcome(cabinets_visited=(0,)), "cabinets_visited"),
        (_outcome(time_s=121.0), "time_s"),
    ],
)
def test_closed_loop_regressions(run: MakeRun, candidate: Outcome, reason: str) -> None:
    records = run(5)
    result = diff_runs(records, records, closed_loop=(_outcome(), candidate))
    assert result.verdict is Verdict.REGRESSION
    assert result.regressions == ("closed_loop",)
    assert result.closed_loop is not None
    assert result.closed_loop.regressions[0].startswith(reason)


def test_closed_loop_improvement_passes(run: MakeRun) -> None:
    records = run(5)
    better = _outcome(cabinets_visited=(0, 3, 1), time_s=100.0)
    result = diff_runs(records, records, closed_loop=(_outcome(), better))
    assert result.verdict is Verdict.PASS
    slower = diff_runs(
        records,
        records,
        Tolerances(closed_loop_time_s=5.0),
        closed_loop=(_outcome(), _outcome(time_s=124.0)),
    )
    assert slower.verdict is Verdict.PASS


def test_exit_codes() -> None:
    assert EXIT_CODES == {Verdict.PASS: 0, Verdict.REGRESSION: 1, Verdict.ERROR: 3}


_tick = st.tuples(
    st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10)),
    st.sampled_from(["A", "B", "C"]),
    st.lists(st.floats(0, 1e4) | st.just(math.inf), min_size=3, max_size=3),
    st.floats(-1, 1),
)


@given(st.lists(_tick, min_size=1, max_size=25))
def test_a_run_diffed_with_itself_always_passes(
    run: MakeRun, ticks: list[tuple[tuple[float, float, float], str, list[float], float]]
) -> None:
    records = run(
        len(ticks),
        poses=[p for p, *_ in ticks],
        states=[s for _, s, *_ in ticks],
        costs=[c for *_, c, _ in ticks],
        commands=[Command(vx=v) for *_, v in ticks],
    )
    result = diff_runs(records, records)
    assert result.verdict is Verdict.PASS
    assert result.first_divergence is None
    assert result.pose.max_m == 0.0
    assert result.links.max_delta == 0.0
