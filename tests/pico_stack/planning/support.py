"""Shared inputs of the planner tests: the bundled 2020 hospital and small graphs built in code."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from pico_stack.maps import Scenario, VectorMap, WaypointGraph, read_scenario
from pico_stack.params import Params, PlanningParams, RobotParams
from pico_stack.planning import Planner

ROOT = Path(__file__).resolve().parents[3]


@cache
def hospital() -> Scenario:
    return read_scenario(ROOT / "maps" / "hospital2020.scenario.json")


@cache
def hospital_planner() -> Planner:
    s = hospital()
    assert s.waypoints is not None
    return Planner.build(s.waypoints, s.map, Params().planning, Params().robot)


def box_map(walls: list[tuple[tuple[float, float], tuple[float, float]]]) -> VectorMap:
    """A vector map made of the given wall segments only."""
    points = np.array([p for w in walls for p in w], dtype=np.float64).reshape(-1, 2)
    idx = np.arange(points.shape[0]).reshape(-1, 2)
    return VectorMap(name="test", points=points, walls=idx)


def planner_for(
    positions: list[tuple[float, float]],
    links: list[tuple[int, int]],
    walls: list[tuple[tuple[float, float], tuple[float, float]]] | None = None,
    params: PlanningParams | None = None,
    robot: RobotParams | None = None,
) -> Planner:
    graph = WaypointGraph(np.array(positions, dtype=np.float64), np.array(links).reshape(-1, 2))
    vmap = box_map(walls or [((100.0, 100.0), (101.0, 100.0))])
    return Planner.build(graph, vmap, params or PlanningParams(), robot or RobotParams())
