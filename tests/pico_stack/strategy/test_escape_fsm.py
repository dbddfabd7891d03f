"""The escape monitor's guards and the FSM's transition table."""

from __future__ import annotations

import dataclasses

import pytest

from pico_stack.frames import Odometry, Tick
from pico_stack.params import Params
from pico_stack.perception import perceive
from pico_stack.strategy import (
    PRIORITY,
    TRANSITIONS,
    EscapeEvent,
    EscapeMemory,
    EscapeMonitor,
    EscapeState,
    EscapeStrategy,
    Guards,
    transition,
)
from pico_stack.world_model import WorldModel, update_world_model
from tests.pico_stack.perception.scans import cast, room, room_with_exit

S, E = EscapeState, EscapeEvent
P = Params()
MONITOR = EscapeMonitor(P.monitor, P.control.follow_wall)


def _world(walls, odom: Odometry | None = None) -> WorldModel:  # type: ignore[no-untyped-def]
    scan = cast(walls, noise=0.01)
    return update_world_model(WorldModel(), Tick(0, 0, scan, odom), perceive(scan, P.perception))


def test_table_covers_the_seed_states() -> None:
    states = {s for s, _ in TRANSITIONS} | set(TRANSITIONS.values())
    assert states == set(EscapeState)
    assert not any(s is S.Finished for s, _ in TRANSITIONS)  # final state
    assert PRIORITY[S.FollowWall] == (E.gap_found, E.corner_found, E.wall_lost)


@pytest.mark.parametrize(
    ("state", "guards", "expected"),
    [
        (S.FindWall, Guards(wall_found=True), (S.FindWall, None)),
        (S.FindWall, Guards(wall_found=True, close_to_wall=True), (S.FollowWall, E.close_to_wall)),
        (S.FindWall, Guards(gap_found=True, close_to_wall=True), (S.GoToGap, E.gap_found)),
        (S.FollowWall, Guards(wall_found=True, corner_found=True), (S.CrossToWall, E.corner_found)),
        (
            S.FollowWall,
            Guards(wall_found=True, gap_found=True, corner_found=True),
            (S.GoToGap, E.gap_found),
        ),
        (S.FollowWall, Guards(), (S.FindWall, E.wall_lost)),
        (S.CrossToWall, Guards(wall_found=True, corner_found=True), (S.CrossToWall, None)),
        (S.CrossToWall, Guards(wall_found=True), (S.FollowWall, E.wall_reached)),
        (S.GoToGap, Guards(gap_found=True), (S.GoToGap, None)),
        (S.GoToGap, Guards(gap_found=True, at_gap=True), (S.GoToFinish, E.at_gap)),
        (S.GoToGap, Guards(gap_lost=True), (S.FollowWall, E.gap_lost)),
        (S.GoToFinish, Guards(gap_found=True), (S.GoToFinish, None)),
        (S.GoToFinish, Guards(past_finish=True), (S.Finished, E.past_finish)),
        (S.Finished, Guards(past_finish=True, gap_found=True), (S.Finished, None)),
    ],
)
def test_transitions(
    state: EscapeState, guards: Guards, expected: tuple[EscapeState, EscapeEvent | None]
) -> None:
    assert transition(state, guards) == expected


def test_monitor_closed_room() -> None:
    g = MONITOR(_world(room(-0.5, -0.6, 2.0, 1.5)), EscapeMemory())
    assert g.wall_found
    assert g.close_to_wall
    assert not g.gap_found
    assert not g.exit_wall_found
    assert not g.past_finish


def test_monitor_sees_the_exit() -> None:
    g = MONITOR(_world(room_with_exit()), EscapeMemory())
    assert g.gap_found
    assert g.exit_wall_found
    assert not g.at_gap
    assert g.gap is not None


def test_monitor_corner_ahead_and_the_wall_beyond() -> None:
    # following the wall on the right (y = -0.45) towards an inside corner 0.8 m ahead
    walls = [((-1.0, -0.45), (0.6, -0.45)), ((0.6, -0.45), (0.6, 2.0))]
    g = MONITOR(_world(walls), EscapeMemory(state=S.FollowWall))
    assert g.corner_found
    assert g.corner is not None
    assert not g.corner.convex
    assert g.cross_wall is not None
    assert g.cross_wall.begin[0] == pytest.approx(0.6, abs=0.03)
    far = MONITOR(
        _world([((-1.0, -0.45), (3.0, -0.45)), ((3.0, -0.45), (3.0, 2.0))]),
        EscapeMemory(state=S.FollowWall),
    )
    assert not far.corner_found


def test_monitor_past_finish_when_nothing_is_ahead() -> None:
    behind = [((-0.5, -0.4), (-3.0, -0.4)), ((-3.0, 0.4), (-0.5, 0.4))]
    assert MONITOR(_world(behind), EscapeMemory()).past_finish
    assert not MONITOR(_world(room()), EscapeMemory()).past_finish


def test_gap_lost_counts_ticks_without_a_gap() -> None:
    w = _world(room())
    mem = EscapeMemory(state=S.GoToGap, ticks_without_gap=P.monitor.gap_lost_ticks - 2)
    assert not MONITOR(w, mem).gap_lost
    assert MONITOR(
        w, dataclasses.replace(mem, ticks_without_gap=mem.ticks_without_gap + 1)
    ).gap_lost


def test_strategy_goes_to_the_gap_and_tracks_it() -> None:
    strat = EscapeStrategy(P)
    odom = Odometry(0, 0.0, 0.0, 0.0)
    w = _world(room_with_exit(), odom)
    mem = EscapeMemory()
    g = MONITOR(w, mem)
    mem, obj = strat(w, g, mem)
    assert mem.state is S.GoToGap
    assert mem.event is E.gap_found
    assert obj.kind == "point"
    assert g.gap is not None
    assert obj.point == g.gap.setpoint
    assert mem.last_setpoint == obj.point
    # a tick later without a scan the tracked gap is still there
    g2 = MONITOR(w, mem)
    mem2, obj2 = strat(w, g2, mem)
    assert mem2.state is S.GoToGap
    assert mem2.ticks_in_state == 1
    assert obj2 == obj


def test_strategy_follows_the_closest_wall() -> None:
    strat = EscapeStrategy(P)
    w = _world(room(-0.5, -0.4, 3.0, 2.0))
    mem = EscapeMemory(state=S.FollowWall)
    mem2, obj = strat(w, MONITOR(w, mem), mem)
    assert mem2.state is S.FollowWall
    assert obj.kind == "wall"
    assert obj.wall == w.closest_wall
    assert obj.wall is not None
    assert obj.wall.line_distance() == pytest.approx(0.4, abs=0.02)
