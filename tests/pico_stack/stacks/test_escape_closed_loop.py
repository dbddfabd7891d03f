"""The escape stack in closed loop with the simulator: the bundled escape rooms from seeded random
start poses, the 2020 failure of group 6 reproduced, and run-to-run determinism."""

from __future__ import annotations

import dataclasses
import time

import pytest

from pico_replay.run.lockstep import simulate
from pico_stack.frames import Trace
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import OdometryMode
from pico_stack.stacks import StackSpec, build_stack
from tests.pico_stack.stacks.escape_support import (
    ESCAPE_SCENARIOS,
    MAPS,
    load,
    random_starts,
    run_escape,
    state_runs,
)

#: Seed of the random start poses (one stream per room).
START_SEED = 2020
SUCCESS_RATE = 0.95


def _success(name: str, i: int, n: int, odometry: OdometryMode) -> bool:
    sc = load(name)
    start = random_starts(sc, n, START_SEED)[i]
    r = run_escape(sc, start=start, odometry=odometry, seed=i)
    return r.escaped and r.collisions == 0 and r.time_s <= 300.0


@pytest.mark.parametrize("name", ESCAPE_SCENARIOS)
def test_escapes_from_random_starts_fast_subset(name: str) -> None:
    sc = load(name)
    starts = random_starts(sc, 3, START_SEED)
    for i, start in enumerate(starts):
        odometry = OdometryMode.uncertain if i == 2 else OdometryMode.exact
        r = run_escape(sc, start=start, odometry=odometry, seed=i)
        assert r.escaped, (name, start, state_runs(r.states)[-5:])
        assert r.collisions == 0


@pytest.mark.slow
@pytest.mark.parametrize("odometry", [OdometryMode.exact, OdometryMode.uncertain])
def test_escapes_from_30_random_starts_per_room(odometry: OdometryMode) -> None:
    t0 = time.perf_counter()
    results = [_success(name, i, 30, odometry) for name in ESCAPE_SCENARIOS for i in range(30)]
    rate = sum(results) / len(results)
    print(
        f"{odometry.value}: {sum(results)}/{len(results)} escaped without collision "
        f"in {time.perf_counter() - t0:.1f} s"
    )
    assert rate >= SUCCESS_RATE


FAILURE = MAPS / "escape_failure2020"


def test_2020_failure_min_line_length_50_loops_in_follow_wall() -> None:
    sc = read_scenario(FAILURE / "min_line_length_50.scenario.json")
    r = run_escape(sc, params=dict(sc.params), seed=sc.seed)
    assert not r.escaped
    assert r.end_reason == "time_limit"
    assert r.collisions == 0
    assert set(r.states) == {"FollowWall"}  # one state for the whole run, as in 2020
    # ... while the reference direction keeps changing: the turn flips sign tick after tick
    flips = sum(1 for a, b in zip(r.commands, r.commands[1:], strict=False) if a.va * b.va < 0)
    assert flips > len(r.commands) // 4
    # and it never leaves the corner
    assert max(abs(p.x - sc.start.x) + abs(p.y - sc.start.y) for p in r.poses) < 0.1  # type: ignore[union-attr]


def test_2020_failure_min_line_length_20_escapes() -> None:
    sc = read_scenario(FAILURE / "min_line_length_20.scenario.json")
    r = run_escape(sc, params=dict(sc.params), seed=sc.seed)
    assert r.escaped
    assert r.collisions == 0
    assert r.time_s < 60.0
    assert state_runs(r.states)[0][0] == "FollowWall"
    assert "GoToGap" in r.states


def _traces(seed: int) -> list[tuple[object, Trace]]:
    sc = dataclasses.replace(load("escape_noisy"), odometry=OdometryMode.uncertain)
    stack = build_stack(StackSpec(seed=seed))
    return [(rec.command, rec.trace) for rec in simulate(sc, stack, seed=seed, duration_s=15.0)]


def test_same_seed_same_traces() -> None:
    a, b = _traces(11), _traces(11)
    assert len(a) == len(b) > 100
    assert a == b
