"""Global planning of the hospital stack: the waypoint graph, live link costs and A* (group 6,
Mobile Robot Control 2020 wiki, Control → Global path planning)."""

from __future__ import annotations

from pico_stack.planning.astar import SearchResult, astar
from pico_stack.planning.graph import CabinetGoal, PlannerGraph, build_planner_graph
from pico_stack.planning.intersect import (
    corridor_blocked,
    links_hit_by_points,
    links_hit_by_segments,
)
from pico_stack.planning.planner import LinkObservations, Planner, PlannerState, cost_increment

__all__ = [
    "CabinetGoal",
    "LinkObservations",
    "Planner",
    "PlannerGraph",
    "PlannerState",
    "SearchResult",
    "astar",
    "build_planner_graph",
    "corridor_blocked",
    "cost_increment",
    "links_hit_by_points",
    "links_hit_by_segments",
]
