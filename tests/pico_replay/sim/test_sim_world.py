"""Doors, moving objects, collisions, the finish line and the start pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pico_replay.errors import SimError
from pico_replay.run.records import EventKind
from pico_replay.sim import SimStreams, build_world, reset, step
from pico_replay.sim.simulator import SimOutput, SimState, exact_ranges
from pico_replay.sim.world import World
from pico_stack.frames import Command
from pico_stack.geometry import Pose2
from pico_stack.maps.model import Door, MovingObject, Scenario, StaticObject
from tests.pico_replay.sim.sim_support import map_of_segments, scenario_of, square_room

BIG = square_room(20.0)


def run(
    scenario: Scenario, commands: dict[int, Command], cycles: int
) -> tuple[World, list[SimState], list[SimOutput]]:
    world = build_world(scenario)
    streams = SimStreams.from_seed(0)
    state, out = reset(world, streams)
    states, outs = [state], [out]
    for k in range(cycles):
        state, out = step(world, state, commands.get(k), streams)
        states.append(state)
        outs.append(out)
    return world, states, outs


def kinds(outs: list[SimOutput], kind: EventKind) -> list[int]:
    return [i for i, o in enumerate(outs) for e in o.events if e.kind is kind]


# --- doors -----------------------------------------------------------------------------------

DOOR = Door(0, np.array([1.0, 0.0]), math.pi / 2, 0.8, 0.1)  # across the x axis, 1 m ahead


def door_scenario(start: Pose2, **kwargs: object) -> Scenario:
    return scenario_of(map_of_segments(square_room(5.0), doors=(DOOR,)), start, **kwargs)


def test_a_door_out_of_reach_does_not_open() -> None:
    _, states, outs = run(door_scenario(Pose2(-0.1, 0.0, 0.0)), {0: Command(open_door=True)}, 30)
    assert kinds(outs, EventKind.door_request) == [1]
    assert kinds(outs, EventKind.door_opening) == []
    assert states[-1].doors[0].offset_m == 0.0


def test_a_door_slides_at_0_3_mps_for_one_length_and_opens_once() -> None:
    cmds = {0: Command(open_door=True), 100: Command(open_door=True)}
    _, states, outs = run(door_scenario(Pose2(0.2, 0.3, 0.0)), cmds, 150)
    assert kinds(outs, EventKind.door_opening) == [1]
    assert states[30].doors[0].offset_m == pytest.approx(0.3, abs=1e-9)  # 1 s after the request
    assert states[60].doors[0].offset_m == pytest.approx(0.6, abs=1e-9)
    assert states[81].doors[0].offset_m == pytest.approx(0.8)  # stopped after one length
    assert states[150].doors[0].offset_m == pytest.approx(0.8)
    assert not states[150].doors[0].opening


def test_the_laser_sees_the_door_move() -> None:
    cmds = {0: Command(open_door=True)}
    world, states, _ = run(door_scenario(Pose2(0.2, 0.0, 0.0)), cmds, 90)
    ahead = 499  # the beam just right of straight ahead
    before = exact_ranges(world, states[0])[ahead]
    assert before == pytest.approx(0.75, abs=1e-3)  # the door face at x = 0.95
    halfway = exact_ranges(world, states[15])[ahead]
    assert halfway == pytest.approx(0.75, abs=1e-3)  # slid 0.15 m of 0.8: still in the way
    after = exact_ranges(world, states[90])[ahead]
    assert after == pytest.approx(4.8, abs=1e-2)  # the far wall


def test_scenario_door_state_overrides_the_map() -> None:
    world, states, _ = run(door_scenario(Pose2(0.2, 0.0, 0.0), door_open=((0, True),)), {}, 1)
    assert states[0].doors[0].offset_m == pytest.approx(0.8)
    with pytest.raises(SimError, match="door 3"):
        build_world(door_scenario(Pose2(), door_open=((3, True),)))
    del world


def test_doors_are_not_in_the_collision_test() -> None:
    _, _, outs = run(door_scenario(Pose2(0.2, 0.0, 0.0)), {0: Command(vx=0.5)}, 90)
    assert outs[-1].pose.x > 1.5  # drove through the closed door
    assert kinds(outs, EventKind.collision) == []


# --- moving objects --------------------------------------------------------------------------


def mover(repeat: bool, trigger: float = 2.0) -> MovingObject:
    return MovingObject(0.4, 0.2, trigger, repeat, 0.6, Pose2(3.0, 3.0, 0.0), Pose2(6.0, 3.0, 0.0))


def test_a_moving_object_waits_for_the_trigger_then_moves_at_its_velocity() -> None:
    scenario = scenario_of(
        map_of_segments(BIG), Pose2(0.0, 3.0, 0.0), moving_objects=(mover(False),)
    )
    _, states, outs = run(scenario, {0: Command(vx=0.5)}, 150)
    started = kinds(outs, EventKind.object_started)
    assert len(started) == 1
    k = started[0]
    robot_x = outs[k].pose.x
    assert 3.0 - robot_x <= 2.0 < 3.0 - outs[k - 1].pose.x
    assert states[k - 1].objects[0].x == 3.0
    # moving 0.6 m/s away from a robot at 0.5 m/s: no pause
    assert states[k + 30].objects[0].x == pytest.approx(3.0 + 0.6 * 31 / 30, abs=1e-9)


def test_a_moving_object_pauses_while_the_robot_is_close() -> None:
    obj = MovingObject(0.4, 0.2, 5.0, False, 0.5, Pose2(1.0, 0.0, 0.0), Pose2(5.0, 0.0, 0.0))
    scenario = scenario_of(map_of_segments(BIG), Pose2(0.3, 0.0, 0.0), moving_objects=(obj,))
    _, states, _ = run(scenario, {}, 30)
    # pause radius 0.5·√(0.4² + 0.2²) + 0.3 = 0.52 m: 0.7 m away it moves
    assert states[30].objects[0].x > 1.0
    scenario = scenario_of(map_of_segments(BIG), Pose2(0.6, 0.0, 0.0), moving_objects=(obj,))
    _, states, _ = run(scenario, {}, 30)
    assert states[30].objects[0].x == 1.0
    assert states[30].objects[0].started


def test_a_moving_object_stops_for_good_or_ping_pongs() -> None:
    far = Pose2(-15.0, -15.0, 0.0)
    once = scenario_of(map_of_segments(BIG), far, moving_objects=(mover(False, 50.0),))
    _, states, _ = run(once, {}, 30 * 7)
    final = states[-1].objects[0]
    assert final.finished
    assert 5.9 <= final.x <= 6.0
    assert states[-31].objects[0].x == final.x
    repeat = scenario_of(map_of_segments(BIG), far, moving_objects=(mover(True, 50.0),))
    _, states, _ = run(repeat, {}, 30 * 8)
    xs = [s.objects[0].x for s in states]
    turn = int(np.argmax(xs))
    assert 5.9 <= xs[turn] <= 6.0
    assert xs[-1] < xs[turn] - 1.0  # on its way back
    assert not states[-1].objects[0].finished


def test_the_laser_sees_a_moving_object() -> None:
    obj = MovingObject(0.4, 0.4, 0.0, False, 0.5, Pose2(2.0, 0.0, 0.0), Pose2(4.0, 0.0, 0.0))
    world, states, _ = run(scenario_of(map_of_segments(BIG), Pose2(), moving_objects=(obj,)), {}, 0)
    assert exact_ranges(world, states[0])[499] == pytest.approx(1.8, abs=1e-3)


# --- collisions ------------------------------------------------------------------------------


def test_a_collision_is_reported_once_per_contact_and_the_robot_drives_on() -> None:
    walls = [*BIG, [[1.0, -1.0], [1.0, 1.0]]]
    scenario = scenario_of(map_of_segments(walls), Pose2(0.0, 0.0, 0.0))
    cmds = {0: Command(vx=0.5), 90: Command(vx=-0.5)}
    _, _states, outs = run(scenario, cmds, 180)
    hits = kinds(outs, EventKind.collision)
    assert len(hits) == 2  # going there and coming back
    assert outs[hits[0]].pose.x + 0.08 >= 1.0 - 0.001
    assert outs[hits[0] - 1].pose.x + 0.08 < 1.0 - 0.001
    assert outs[89].pose.x > 1.2  # not stopped by the wall
    assert "wall 4" in outs[hits[0]].events[0].detail


def test_a_thin_wall_between_the_corners_counts() -> None:
    # A 0.1 m stub entering the footprint's front edge between its corners (|y| < 0.18).
    walls = [*BIG, [[0.05, 0.0], [0.3, 0.0]]]
    scenario = scenario_of(map_of_segments(walls), Pose2(-0.5, 0.0, 0.0))
    _, _, outs = run(scenario, {0: Command(vx=0.3)}, 60)
    assert len(kinds(outs, EventKind.collision)) == 1


def test_static_objects_collide_and_are_seen() -> None:
    box = StaticObject(np.array([2.0, 0.0]), 0.0, 0.4, 0.4)
    scenario = scenario_of(map_of_segments(BIG), Pose2(), static_objects=(box,))
    _, _, outs = run(scenario, {0: Command(vx=0.5)}, 150)
    assert len(kinds(outs, EventKind.collision)) == 1
    world2 = build_world(scenario)
    state, _ = reset(world2, SimStreams.from_seed(0))
    assert exact_ranges(world2, state)[499] == pytest.approx(1.8, abs=1e-3)


def test_a_start_pose_in_collision_is_refused_in_one_line() -> None:
    walls = [*BIG, [[0.0, -1.0], [0.0, 1.0]]]
    with pytest.raises(SimError) as err:
        build_world(scenario_of(map_of_segments(walls), Pose2(0.05, 0.0, 0.0)))
    assert "in collision" in str(err.value)
    assert "\n" not in str(err.value)


# --- finish line and start pose --------------------------------------------------------------


def test_crossing_the_finish_line_is_reported_once() -> None:
    line = np.array([[2.0, -1.0], [2.0, 1.0]])
    scenario = scenario_of(map_of_segments(BIG), Pose2(), finish_line=line)
    _, states, outs = run(scenario, {0: Command(vx=0.5), 150: Command(vx=-0.5)}, 300)
    escaped = kinds(outs, EventKind.escaped)
    assert escaped == [121]  # x = 0.5 · 121 / 30 = 2.0167 m, the first pose past x = 2
    assert states[-1].escaped


def test_a_drawn_start_lies_in_the_region_and_depends_on_the_scenario_seed_only() -> None:
    region = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])
    vmap = map_of_segments(BIG)
    starts = []
    for seed in (1, 1, 2):
        s = Scenario("t", vmap, scenario_of(vmap).mission, start_region=region, seed=seed)
        starts.append(build_world(s).start)
    assert starts[0] == starts[1] != starts[2]
    for p in starts:
        assert 1.0 <= p.x <= 2.0
        assert 1.0 <= p.y <= 2.0
        assert -math.pi <= p.a < math.pi
    s = Scenario("t", vmap, scenario_of(vmap).mission, start_region=region, seed=1)
    world = build_world(s)
    a, _ = reset(world, SimStreams.from_seed(5))
    b, _ = reset(world, SimStreams.from_seed(6))
    assert a.pose == b.pose


def test_map_start_area_is_used_without_a_start() -> None:
    area = np.array([[3.0, 3.0], [4.0, 3.0], [4.0, 4.0], [3.0, 4.0]])
    vmap = map_of_segments(BIG, start_areas=(area,))
    world = build_world(Scenario("t", vmap, scenario_of(vmap).mission, seed=3))
    assert 3.0 <= world.start.x <= 4.0
    assert 3.0 <= world.start.y <= 4.0
    with pytest.raises(SimError, match="no start"):
        build_world(Scenario("t", map_of_segments(BIG), scenario_of(vmap).mission))
