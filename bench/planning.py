"""Cost per iteration of the hospital planner and of the potential field, against the 50 ms loop.

A drive on the bundled 2020 hospital (``maps/hospital2020.scenario.json``: doors 0 and 5 closed,
the box in the corridor) from room H to cabinets 0, 6, 3, 5 (the scenario's 0, 3, 5 with 6
first, so the drive goes up the corridor past the box and by closed door 0) at 20 Hz:
noise-free 1000-beam scans (±2 rad, as in 2020) of the walls, cabinets, closed doors and the box
from the true pose, which moves exactly as the potential field commands. Laser returns farther
than 0.1 m from every known wall and cabinet are the detected object points (in the map frame),
and a closed door within 2 m is seen closed. Each iteration the planner steps its link costs; it
plans (temporary links + A*) at the start, when it says a raised link is on its path, at each
cabinet (after a soft reset) and when a waypoint is not reached within 10 s (after a hard
reset: the failsafe).

The drive is recorded once; then its planner calls and its potential-field calls are replayed
``--repeats`` times each on one core, and the best mean is printed, in CPU time of this process
(``time.process_time``, so what other processes of a shared machine take does not count; the
same figures by the wall clock are printed as ``wall_*``):

* ``planner_ms_per_iteration``: link-cost update plus A* when needed; target <= 0.5 ms.
* ``planner_ms_per_iteration_all_points``: the same with every laser return passed as an
  object point (1000 per scan), the worst case of the link-cost update.
* ``plan_ms``: one plan (temporary links + A*), and ``plans``: how many the drive needed.
* ``potential_field_ms_per_step``: one potential-field command from a 1000-beam scan;
  target <= 0.3 ms.
* ``*_budget_ratio``: each of these over the 50 ms loop period, measured in the same run.

``--check`` exits 1 when a target is missed, with one line on stderr per missed figure.

    python bench/planning.py [--json] [--check] [--repeats 5] [--seconds 300] [--cabinets 0,6,3,5]
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
from _common import Target, finish, note, parser

from pico_stack.control.potential_field import potential_field
from pico_stack.frames import LaserScan
from pico_stack.geometry import Pose2, point_segment_distance, ray_segment_distances
from pico_stack.maps import Scenario, read_scenario
from pico_stack.params import Params
from pico_stack.planning import LinkObservations, Planner, PlannerState

ROOT = Path(__file__).resolve().parent.parent
LOOP_HZ = 20
DT_NS = 1_000_000_000 // LOOP_HZ
BUDGET_MS = 1000.0 / LOOP_HZ
TARGET_PLANNER_MS = 0.5
TARGET_FIELD_MS = 0.3
BEAMS = 1000
INC = 4.0 / (BEAMS - 1)
ANGLES = -2.0 + INC * np.arange(BEAMS)
REACH_M = 0.15
FAILSAFE_S = 10.0


@dataclass(frozen=True, slots=True)
class Tick:
    """What one iteration fed the planner and the field."""

    obs: LinkObservations
    obs_all: LinkObservations
    robot_xy: np.ndarray
    scan: LaserScan
    target: tuple[float, float]
    heading: float | None
    ops: tuple[str, ...]  # planner calls after step: "plan", "advance", "soft", "hard"
    goal: int


def _world(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Segments the scanner sees, and the known ones (walls and cabinets)."""
    seen = [s.map.static_segments()]
    closed = {d for d, is_open in s.door_open if not is_open}
    seen += [d.segments() for d in s.map.doors if d.index in closed]
    for obj in s.static_objects:
        c, h = obj.center, obj.heading_rad
        u = np.array([math.cos(h), math.sin(h)])
        v = np.array([-u[1], u[0]])
        hl, hw = obj.length_m / 2, obj.width_m / 2
        poly = np.array(
            [c - hl * u - hw * v, c + hl * u - hw * v, c + hl * u + hw * v, c - hl * u + hw * v]
        )
        seen.append(np.stack([poly, np.roll(poly, -1, axis=0)], axis=1))
    return np.concatenate(seen), s.map.static_segments()


def record(seconds: float, cabinets: list[int]) -> tuple[list[Tick], Planner, list[int]]:
    """Drive to ``cabinets`` once; the inputs and planner calls of every tick, and the cabinets
    reached."""
    s = read_scenario(ROOT / "maps" / "hospital2020.scenario.json")
    assert s.waypoints is not None
    p = Params()
    planner = Planner.build(s.waypoints, s.map, p.planning, p.robot)
    seen, known = _world(s)
    closed = [d for d in s.map.doors if dict(s.door_open).get(d.index, d.initially_open) is False]
    pose = Pose2(5.3, -3.6, math.pi / 2)
    state = planner.initial_state()
    order = list(cabinets)
    reached: list[int] = []
    ticks: list[Tick] = []
    since_waypoint = 0.0
    for _ in range(int(seconds * LOOP_HZ)):
        if not order:
            break
        r = ray_segment_distances([pose.x, pose.y], ANGLES + pose.a, seen, no_hit=0.0)
        scan = LaserScan(0, -2.0, INC, 0.01, 10.0, r.astype(np.float32))
        valid = r > 0.03
        pts = pose.apply(np.stack([r * np.cos(ANGLES), r * np.sin(ANGLES)], axis=1)[valid])
        dist = point_segment_distance(pts[:, None], known[None, :, 0], known[None, :, 1]).min(
            axis=1
        )
        doors = tuple(d.index for d in closed if np.hypot(*(d.center - [pose.x, pose.y])) < 2.0)
        obs = LinkObservations(points_in_map=pts[dist > 0.1], closed_doors=doors)
        obs_all = LinkObservations(points_in_map=pts, closed_doors=doors)
        xy = np.array([pose.x, pose.y])
        goal = planner.graph.cabinet_goal(order[0])
        ops: list[str] = []
        state = planner.step(state, obs, DT_NS)
        if state.replan_needed or state.goal != goal.waypoint:
            state = planner.plan(state, xy, goal.waypoint, obs)
            ops.append("plan")
        since_waypoint += 1.0 / LOOP_HZ
        if since_waypoint > FAILSAFE_S:
            state = planner.plan(planner.hard_reset(state), xy, goal.waypoint, obs)
            ops += ["hard", "plan"]
            since_waypoint = 0.0
        heading = None
        if state.path:
            wp = state.path[0]
            if np.hypot(*(planner.graph.positions[wp] - xy)) < REACH_M:
                state = planner.advance(state)
                ops.append("advance")
                since_waypoint = 0.0
                if not state.path:  # at the cabinet: next one, after a soft reset
                    reached.append(order.pop(0))
                    state = planner.soft_reset(state)
                    ops.append("soft")
        target_xy = planner.graph.positions[state.path[0]] if state.path else xy
        rel = pose.inverse().apply(target_xy)
        if len(state.path) == 1:
            heading = goal.heading_rad - pose.a
        target = (float(rel[0]), float(rel[1]))
        ticks.append(Tick(obs, obs_all, xy, scan, target, heading, tuple(ops), goal.waypoint))
        cmd = potential_field(scan, target, p.potential_field, p.robot, heading)
        dt = 1.0 / LOOP_HZ
        pose = pose.compose(Pose2(cmd.vx * dt, cmd.vy * dt, cmd.va * dt))
    return ticks, planner, reached


def replay_planner(
    planner: Planner, ticks: list[Tick], all_points: bool, clock: Callable[[], float]
) -> tuple[float, list[float]]:
    """Mean ms per iteration over ``ticks``, and the ms of each plan, by ``clock`` (s)."""
    state: PlannerState = planner.initial_state()
    plans: list[float] = []
    t0 = clock()
    for t in ticks:
        obs = t.obs_all if all_points else t.obs
        state = planner.step(state, obs, DT_NS)
        for op in t.ops:
            if op == "plan":
                a = clock()
                state = planner.plan(state, t.robot_xy, t.goal, obs)
                plans.append((clock() - a) * 1000.0)
            elif op == "advance":
                state = planner.advance(state)
            elif op == "soft":
                state = planner.soft_reset(state)
            else:
                state = planner.hard_reset(state)
    return (clock() - t0) / len(ticks) * 1000.0, plans


def replay_field(ticks: list[Tick], clock: Callable[[], float]) -> float:
    p = Params()
    t0 = clock()
    for t in ticks:
        potential_field(t.scan, t.target, p.potential_field, p.robot, t.heading)
    return (clock() - t0) / len(ticks) * 1000.0


def _planner_ms(
    planner: Planner, ticks: list[Tick], all_points: bool, clock: Callable[[], float]
) -> float:
    return replay_planner(planner, ticks, all_points, clock)[0]


def best(repeats: int, f: Callable[[], float]) -> float:
    return min(f() for _ in range(max(repeats, 1)))


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--repeats", type=int, default=5)
    cli.add_argument("--seconds", type=float, default=300.0, help="longest simulated drive")
    cli.add_argument("--cabinets", default="0,6,3,5", help="cabinet order (default 0, 6, 3, 5)")
    args = cli.parse_args()
    try:
        cabinets = [int(c) for c in args.cabinets.split(",")]
    except ValueError:
        note(f"bench/planning.py: --cabinets {args.cabinets!r} is not comma-separated numbers")
        return 2
    ticks, planner, reached = record(args.seconds, cabinets)
    note(f"bench/planning.py: drive recorded, {len(ticks)} iterations, cabinets {reached}")
    measured: dict[str, dict[str, float]] = {}
    for name, clock in (("cpu", time.process_time), ("wall", time.perf_counter)):
        planner_ms = best(args.repeats, partial(_planner_ms, planner, ticks, False, clock))
        all_ms = best(args.repeats, partial(_planner_ms, planner, ticks, True, clock))
        field_ms = best(args.repeats, partial(replay_field, ticks, clock))
        measured[name] = {"planner": planner_ms, "all": all_ms, "field": field_ms}
    _, plans = replay_planner(planner, ticks, False, time.process_time)
    cpu, wall = measured["cpu"], measured["wall"]
    planner_ms, all_ms, field_ms = cpu["planner"], cpu["all"], cpu["field"]
    figures: dict[str, object] = {
        "planner_ms_per_iteration": round(planner_ms, 4),
        "planner_ms_per_iteration_all_points": round(all_ms, 4),
        "plan_ms": round(float(np.mean(plans)), 4) if plans else None,
        "plan_ms_max": round(max(plans), 4) if plans else None,
        "plans": len(plans),
        "potential_field_ms_per_step": round(field_ms, 4),
        "planner_budget_ratio": round(planner_ms / BUDGET_MS, 5),
        "planner_all_points_budget_ratio": round(all_ms / BUDGET_MS, 5),
        "potential_field_budget_ratio": round(field_ms / BUDGET_MS, 5),
        "wall_planner_ms_per_iteration": round(wall["planner"], 4),
        "wall_planner_ms_per_iteration_all_points": round(wall["all"], 4),
        "wall_potential_field_ms_per_step": round(wall["field"], 4),
        "target_planner_ms": TARGET_PLANNER_MS,
        "target_potential_field_ms": TARGET_FIELD_MS,
        "loop_budget_ms": BUDGET_MS,
        "iterations": len(ticks),
        "beams": BEAMS,
        "cabinets_reached": reached,
    }

    def human() -> None:
        print(
            f"hospital2020, {len(ticks)} iterations at {LOOP_HZ} Hz, {BEAMS}-beam scans, "
            f"cabinets reached {reached}"
        )
        print(
            f"planner: {planner_ms:.3f} ms/iteration (target <= {TARGET_PLANNER_MS}), "
            f"{planner_ms / BUDGET_MS:.4f} of the {BUDGET_MS:.0f} ms loop; "
            f"{len(plans)} plans of {figures['plan_ms']} ms (max {figures['plan_ms_max']})"
        )
        print(f"planner, every return an object point: {all_ms:.3f} ms/iteration")
        print(
            f"potential field: {field_ms:.3f} ms/step (target <= {TARGET_FIELD_MS}), "
            f"{field_ms / BUDGET_MS:.4f} of the loop"
        )
        print(
            f"(CPU time of this process; wall clock: planner {wall['planner']:.3f}, all points "
            f"{wall['all']:.3f}, potential field {wall['field']:.3f} ms)"
        )

    targets = [
        Target("planner_ms_per_iteration", "<=", TARGET_PLANNER_MS),
        Target("potential_field_ms_per_step", "<=", TARGET_FIELD_MS),
    ]
    return finish(args, figures, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
