"""Test support for closed-loop escape runs: the bundled escape scenarios, seeded random start
poses inside their rooms, and one run of the escape stack through the lockstep simulator."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pico_replay.run.lockstep import simulate
from pico_replay.sim.world import build_world, start_in_collision
from pico_stack.frames import Command
from pico_stack.geometry import Pose2, point_segment_distance, ray_segment_distances
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import OdometryMode, Scenario
from pico_stack.stacks import StackSpec, build_stack

MAPS = Path(__file__).resolve().parents[3] / "maps"
ESCAPE_SCENARIOS = ("escape_basic", "escape_corner", "escape_narrow", "escape_noisy")

#: Closest a random start's centre may be to a wall (m).
START_CLEARANCE_M = 0.3


def load(name: str) -> Scenario:
    return read_scenario(MAPS / f"{name}.scenario.json")


@dataclass(frozen=True)
class RunResult:
    escaped: bool
    collisions: int
    time_s: float
    end_reason: str
    states: tuple[str, ...]
    commands: tuple[Command, ...]
    poses: tuple[Pose2, ...]


def run_escape(
    scenario: Scenario,
    *,
    start: Pose2 | None = None,
    params: dict[str, str] | None = None,
    odometry: OdometryMode | None = None,
    seed: int = 0,
    time_limit_s: float | None = None,
) -> RunResult:
    """One closed-loop run of the escape stack (default components) on ``scenario``."""
    changes: dict[str, Any] = {}
    if start is not None:
        changes["start"] = start
    if odometry is not None:
        changes["odometry"] = odometry
    if time_limit_s is not None:
        changes["time_limit_s"] = time_limit_s
    sc = dataclasses.replace(scenario, **changes) if changes else scenario
    stack = build_stack(StackSpec.create(params=params or {}, seed=seed))
    run = simulate(sc, stack, seed=seed)
    states: list[str] = []
    commands: list[Command] = []
    poses: list[Pose2] = []
    for rec in run:
        assert rec.trace.fsm is not None
        states.append(rec.trace.fsm.state)
        commands.append(rec.command)
        assert rec.ground_truth is not None
        poses.append(rec.ground_truth)
    out = run.outcome
    assert out is not None
    assert run.end_reason is not None
    return RunResult(
        bool(out.escaped),
        out.collisions,
        out.time_s,
        run.end_reason,
        tuple(states),
        tuple(commands),
        tuple(poses),
    )


def room_box(scenario: Scenario) -> tuple[float, float, float, float]:
    """The axis-aligned extent of the room around the start area: from several points of the
    start area, the nearest wall along ±x and ±y (so a ray through the exit does not count)."""
    area = scenario.map.start_areas[0]
    walls = scenario.map.wall_segments
    lo, hi = area.min(axis=0), area.max(axis=0)
    dirs = np.array([math.pi, 0.0, -math.pi / 2, math.pi / 2])
    x0 = y0 = -math.inf
    x1 = y1 = math.inf
    for fx in np.linspace(0.0, 1.0, 5):
        for fy in np.linspace(0.0, 1.0, 5):
            o = lo + (hi - lo) * np.array([fx, fy])
            d = ray_segment_distances(o, dirs, walls)
            x0, x1 = max(x0, o[0] - d[0]), min(x1, o[0] + d[1])
            y0, y1 = max(y0, o[1] - d[2]), min(y1, o[1] + d[3])
    return (float(x0), float(y0), float(x1), float(y1))


def random_starts(scenario: Scenario, n: int, seed: int) -> list[Pose2]:
    """``n`` start poses uniform in the room (at least ``START_CLEARANCE_M`` from every wall,
    collision-free), heading uniform, from ``numpy.random.default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = room_box(scenario)
    walls = scenario.map.wall_segments
    world = build_world(dataclasses.replace(scenario, start=Pose2((x0 + x1) / 2, (y0 + y1) / 2)))
    out: list[Pose2] = []
    while len(out) < n:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        a = rng.uniform(-math.pi, math.pi)
        p = np.array([x, y])
        if float(point_segment_distance(p, walls[:, 0], walls[:, 1]).min()) < START_CLEARANCE_M:
            continue
        pose = Pose2(float(x), float(y), float(a))
        if start_in_collision(world, pose):
            continue
        out.append(pose)
    return out


def state_runs(states: tuple[str, ...]) -> list[tuple[str, int]]:
    """Consecutive runs of equal FSM states with their lengths in ticks."""
    out: list[tuple[str, int]] = []
    for s in states:
        if out and out[-1][0] == s:
            out[-1] = (s, out[-1][1] + 1)
        else:
            out.append((s, 1))
    return out
