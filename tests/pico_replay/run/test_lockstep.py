from __future__ import annotations

import math
import time

import numpy as np
import pytest

from pico_replay.run.lockstep import at_cabinet, simulate, tick_time_ns
from pico_replay.run.records import EventKind, TickRecord
from pico_replay.run.scripted import CommandScript, SquareDriver
from pico_replay.sim import cycle_time_ns, cycles_until
from pico_stack.frames import Command
from pico_stack.geometry import Pose2
from pico_stack.maps.model import Cabinet, MissionKind, Scenario, VectorMap


def room(
    half: float = 5.0, extra: list[list[list[float]]] | None = None, **kw: object
) -> VectorMap:
    c = [(-half, -half), (half, -half), (half, half), (-half, half)]
    segs = [[list(c[i]), list(c[(i + 1) % 4])] for i in range(4)] + (extra or [])
    pts = np.array(segs, dtype=float).reshape(-1, 2)
    return VectorMap("room", pts, np.arange(len(pts)).reshape(-1, 2), **kw)  # type: ignore[arg-type]


def scenario(mission: MissionKind = MissionKind.drive, **kw: object) -> Scenario:
    kw.setdefault("start", Pose2())
    vmap = kw.pop("map", None) or room()
    return Scenario("t", vmap, mission, **kw)  # type: ignore[arg-type]


def test_clock_helpers_are_exact() -> None:
    assert [cycle_time_ns(k) for k in range(4)] == [0, 33_333_333, 66_666_666, 100_000_000]
    assert cycles_until(33_333_332) == 0
    assert cycles_until(33_333_333) == 1
    assert all(cycles_until(cycle_time_ns(k)) == k for k in range(5000))
    assert tick_time_ns(3, 20.0) == 150_000_000
    assert tick_time_ns(1, 30.0) == 33_333_333


def test_tick_count_and_times_at_20_hz() -> None:
    records = list(simulate(scenario(), CommandScript([]), duration_s=2.0))
    assert len(records) == 40
    assert [r.tick.t_ns for r in records] == [j * 50_000_000 for j in range(40)]
    assert [r.tick.index for r in records] == list(range(40))
    # 30 Hz sensors, 20 Hz loop: every tick has a new scan, the newest at or before it
    for r in records:
        assert r.tick.laser is not None
        assert r.tick.odom is not None
        assert r.tick.laser.t_ns == cycle_time_ns(cycles_until(r.tick.t_ns))


def test_a_loop_faster_than_the_simulator_gets_none_between_messages() -> None:
    script = CommandScript([])
    records = list(simulate(scenario(loop_hz=50.0), script, duration_s=1.0))
    assert len(records) == 50
    stamps = [r.tick.laser.t_ns for r in records if r.tick.laser is not None]
    assert len(stamps) == 30  # each of the 30 scans of the second delivered exactly once
    assert stamps == sorted(set(stamps))
    assert any(r.tick.laser is None for r in records)
    assert all((r.tick.laser is None) == (r.tick.odom is None) for r in records)


def test_the_command_of_a_tick_is_applied_from_the_next_cycle() -> None:
    script = CommandScript([Command(vx=0.3)] + [Command(vx=0.3)] * 10)
    records = list(simulate(scenario(loop_hz=30.0), script, duration_s=0.2))
    assert records[0].ground_truth == Pose2()
    first, second = records[1].ground_truth, records[2].ground_truth
    assert first is not None
    assert second is not None
    assert first.x == pytest.approx(0.3 / 30)  # cycle 1 used tick 0's command
    assert second.x == pytest.approx(0.6 / 30)


def test_the_run_never_reads_the_wall_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*_: object) -> float:
        raise AssertionError("wall clock used")

    for name in ("time", "monotonic", "perf_counter", "sleep", "time_ns", "monotonic_ns"):
        monkeypatch.setattr(time, name, forbidden)
    run = simulate(scenario(), SquareDriver(0.5), duration_s=3.0)
    outcome = run.run()
    assert outcome.time_s == 3.0
    assert run.end_reason == "duration"


def test_escape_ends_the_run_at_the_crossing() -> None:
    line = np.array([[2.0, -1.0], [2.0, 1.0]])
    run = simulate(scenario(MissionKind.escape, finish_line=line), CommandScript([Command(vx=0.5)]))
    records = list(run)
    assert run.outcome is not None
    assert run.outcome.escaped is True
    assert run.end_reason == "escaped"
    assert run.outcome.time_s == pytest.approx(cycle_time_ns(121) / 1e9)
    assert records[-1].events[-1].kind is EventKind.escaped
    assert run.outcome.mission_complete is None
    assert run.outcome.cabinets_visited is None


def test_time_limit_ends_the_run_with_an_event() -> None:
    run = simulate(scenario(MissionKind.escape, time_limit_s=1.0), CommandScript([]))
    records = list(run)
    assert len(records) == 20
    assert records[-1].events[-1].kind is EventKind.time_limit
    assert run.outcome is not None
    assert run.outcome.escaped is False
    assert run.outcome.time_s == 1.0
    assert run.end_reason == "time_limit"


def wall_ahead() -> VectorMap:
    return room(extra=[[[1.0, -1.0], [1.0, 1.0]]])


def test_a_bump_ends_a_challenge_run_but_not_a_drive() -> None:
    cmds = CommandScript([Command(vx=0.5)])
    challenge = simulate(scenario(MissionKind.escape, map=wall_ahead()), cmds)
    assert challenge.run().collisions == 1
    assert challenge.end_reason == "collision"
    free = simulate(scenario(MissionKind.drive, map=wall_ahead()), cmds, duration_s=4.0)
    outcome = free.run()
    assert outcome.collisions == 1
    assert free.end_reason == "duration"
    forced = simulate(
        scenario(MissionKind.drive, map=wall_ahead()), cmds, duration_s=4.0, stop_on_collision=True
    )
    assert forced.run().time_s < 2.0


CABINET = Cabinet(0, np.array([[0.2, 2.0], [-0.2, 2.0], [-0.2, 2.4], [0.2, 2.4]]))


def test_at_cabinet_square_and_heading() -> None:
    goal = CABINET.approach_pose()
    assert (goal.x, goal.y, goal.a) == pytest.approx((0.0, 1.8, math.pi / 2))
    assert at_cabinet(CABINET, Pose2(0.15, 1.65, math.pi / 2 + 0.25))
    assert not at_cabinet(CABINET, Pose2(0.25, 1.8, math.pi / 2))
    assert not at_cabinet(CABINET, Pose2(0.0, 1.8, math.pi / 2 + 0.35))


def hospital(start: Pose2) -> Scenario:
    return scenario(
        MissionKind.hospital, map=room(cabinets=(CABINET,)), start=start, cabinet_order=(0,)
    )


def test_speaking_in_front_of_the_next_cabinet_completes_the_mission() -> None:
    script = CommandScript([Command(), Command(speak="I arrived at cabinet zero")])
    run = simulate(hospital(Pose2(0.0, 1.8, math.pi / 2)), script)
    records: list[TickRecord] = list(run)
    assert run.outcome is not None
    assert run.outcome.cabinets_visited == (0,)
    assert run.outcome.mission_complete is True
    assert run.end_reason == "mission_complete"
    assert any(e.kind is EventKind.cabinet_reached for e in records[-1].events)


def test_speaking_facing_away_does_not_count() -> None:
    script = CommandScript([Command(speak="here")])
    run = simulate(hospital(Pose2(0.0, 1.8, -math.pi / 2)), script, duration_s=1.0)
    outcome = run.run()
    assert outcome.cabinets_visited == ()
    assert outcome.mission_complete is False


def test_the_square_driver_comes_back_to_its_start() -> None:
    run = simulate(scenario(start=Pose2(-1.0, -1.0, 0.3)), SquareDriver(1.0), duration_s=30.0)
    records = list(run)
    end = records[-1].ground_truth
    assert end is not None
    assert math.hypot(end.x + 1.0, end.y + 1.0) < 0.15  # turn overshoot at 20 Hz
    assert run.outcome is not None
    assert run.outcome.collisions == 0
    xs = [r.ground_truth.x for r in records if r.ground_truth is not None]
    assert max(xs) - min(xs) > 0.9


def test_two_runs_with_the_same_seed_are_identical_and_on_tick_sees_every_record() -> None:
    seen: list[TickRecord] = []

    def scans(seed: int) -> list[bytes]:
        run = simulate(
            scenario(), SquareDriver(0.5), seed=seed, duration_s=2.0, on_tick=seen.append
        )
        return [r.tick.laser.ranges.tobytes() for r in run if r.tick.laser is not None]

    a, b, c = scans(1), scans(1), scans(2)
    assert a == b
    assert a != c
    assert len(seen) == 3 * 40
