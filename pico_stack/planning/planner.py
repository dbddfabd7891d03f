"""The hospital stack's global planner: live link costs over the waypoint graph, A* from the robot,
soft and hard resets, as a step function over a frozen state.

Group 6, Mobile Robot Control 2020 wiki (Control → Links, Global path planning; Monitor;
Strategy → FAILSAFE, ATCABINET):

* Every link starts at its Euclidean length; a hard reset (the failsafe) puts every link back.
* Each iteration, a link that intersects a detected object, a closed door or an unknown corner
  has its cost raised by an increment, so a door breaks its link over 10-20 iterations while a
  noisy sighting only dents it (:class:`~pico_stack.params.LinkCostParams`).
* "Each iteration where a link is increased, it is considered whether the current path has
  become infeasible": :attr:`PlannerState.replan_needed` says that a raised link is on the
  current path; the caller then calls :meth:`Planner.plan` (the wiki's other two reasons to
  plan, a cabinet reached and the failsafe, are the strategy's to see).
* On arriving at a cabinet a soft reset returns the briefly raised links to their length; doors
  and static objects, which raised theirs far more, stay.

:meth:`Planner.step` is ``step(state, observations, dt_ns) -> state``: no I/O, no clock, no
randomness. The state converts to the trace record :class:`pico_stack.frames.LinkCosts`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import LinkCosts, readonly
from pico_stack.maps.model import VectorMap, WaypointGraph
from pico_stack.params import LinkCostParams, PlanningParams, RobotParams
from pico_stack.planning.astar import astar
from pico_stack.planning.graph import PlannerGraph, build_planner_graph
from pico_stack.planning.intersect import (
    corridor_blocked,
    links_hit_by_points,
    links_hit_by_segments,
)

__all__ = ["LinkObservations", "Planner", "PlannerState", "cost_increment"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

NS_PER_S = 1_000_000_000


def _empty(shape: tuple[int, ...]) -> FloatArray:
    return readonly(np.zeros(shape), np.float64)


@dataclass(frozen=True, slots=True, eq=False)
class LinkObservations:
    """What one iteration has seen, in the map frame (m).

    ``segments_in_map (K, 2, 2)``: line segments of detected objects. ``points_in_map (M, 2)``:
    points of detected objects (for instance laser returns the map does not explain).
    ``corners_in_map (C, 2)``: unknown corners. ``closed_doors``: indices of the map's doors seen
    closed (their centre line is the obstacle).
    """

    segments_in_map: FloatArray = field(default_factory=lambda: _empty((0, 2, 2)))
    points_in_map: FloatArray = field(default_factory=lambda: _empty((0, 2)))
    corners_in_map: FloatArray = field(default_factory=lambda: _empty((0, 2)))
    closed_doors: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "segments_in_map", readonly(self.segments_in_map, np.float64).reshape(-1, 2, 2)
        )
        object.__setattr__(
            self, "points_in_map", readonly(self.points_in_map, np.float64).reshape(-1, 2)
        )
        object.__setattr__(
            self, "corners_in_map", readonly(self.corners_in_map, np.float64).reshape(-1, 2)
        )

    @property
    def all_points(self) -> FloatArray:
        """Object points and unknown corners together ``(M + C, 2)``."""
        return np.concatenate([self.points_in_map, self.corners_in_map])


@dataclass(frozen=True, slots=True, eq=False)
class PlannerState:
    """The planner after an iteration.

    ``costs (E,)`` the link costs (m-equivalent, in the order of :attr:`PlannerGraph.links`);
    ``path`` the waypoints still to visit, the next one first, ending at ``goal`` (empty: no
    plan); ``raised (E,)`` the links raised by the last step; ``replan_needed``: a raised link
    lies on ``path``; ``iteration``: steps taken.
    """

    costs: FloatArray
    raised: BoolArray
    path: tuple[int, ...] = ()
    goal: int | None = None
    replan_needed: bool = False
    iteration: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "costs", readonly(self.costs, np.float64))
        object.__setattr__(self, "raised", readonly(self.raised, np.bool_))

    @property
    def next_waypoint(self) -> int | None:
        """The waypoint PICO drives to now, if there is a plan."""
        return self.path[0] if self.path else None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PlannerState):
            return NotImplemented
        return (
            np.array_equal(self.costs, other.costs)
            and np.array_equal(self.raised, other.raised)
            and self.path == other.path
            and self.goal == other.goal
            and self.replan_needed == other.replan_needed
            and self.iteration == other.iteration
        )

    __hash__ = None  # type: ignore[assignment]


def cost_increment(params: LinkCostParams, dt_ns: int) -> float:
    """What one iteration adds to a link it sees blocked (m): ``increment_m`` per iteration, or
    ``increment_m_per_s`` times the iteration's duration ``dt_ns`` (ns)."""
    if dt_ns < 0:
        raise ValueError(f"dt_ns must be >= 0, got {dt_ns}")
    if params.mode == "per_iteration":
        return params.increment_m
    return params.increment_m_per_s * (dt_ns / NS_PER_S)


@dataclass(frozen=True, slots=True, eq=False)
class Planner:
    """The global planner of one map and waypoint graph with its parameters."""

    graph: PlannerGraph
    params: PlanningParams
    robot: RobotParams

    @classmethod
    def build(
        cls,
        waypoints: WaypointGraph,
        vector_map: VectorMap,
        params: PlanningParams,
        robot: RobotParams,
    ) -> Planner:
        graph = build_planner_graph(
            waypoints, vector_map, point_clearance_m=params.links.point_clearance_m
        )
        return cls(graph, params, robot)

    # -- state -------------------------------------------------------------------------------

    def initial_state(self) -> PlannerState:
        """Every link at its Euclidean length, no plan."""
        return PlannerState(
            costs=self.graph.lengths, raised=np.zeros(self.graph.n_links, dtype=np.bool_)
        )

    def excess(self, state: PlannerState) -> FloatArray:
        """``(E,)`` how far each link's cost is above its length (m)."""
        return np.asarray(state.costs - self.graph.lengths)

    def broken(self, state: PlannerState) -> BoolArray:
        """``(E,)`` links that are broken: their cost is ``broken_cost_m`` or more (or not
        finite)."""
        costs = state.costs
        return np.asarray(~np.isfinite(costs) | (costs >= self.params.links.broken_cost_m))

    def _doors(self, observations: LinkObservations) -> list[int]:
        n = self.graph.door_segments.shape[0]
        for d in observations.closed_doors:
            if not 0 <= d < n:
                raise ValueError(f"closed door {d} is not a door of the map (0..{n - 1})")
        return sorted(set(observations.closed_doors))

    def links_seen_blocked(self, observations: LinkObservations) -> BoolArray:
        """``(E,)`` links that meet a detected segment, point or unknown corner or pass through a
        door seen closed."""
        g = self.graph
        hit = links_hit_by_segments(g, observations.segments_in_map)
        hit |= links_hit_by_points(g, observations.all_points)
        doors = self._doors(observations)
        if doors:
            hit |= g.door_hits[:, doors].any(axis=1)
        return hit

    def step(self, state: PlannerState, observations: LinkObservations, dt_ns: int) -> PlannerState:
        """One iteration of the live link costs: raise every link seen blocked by the increment
        of ``dt_ns`` (ns since the previous iteration) and say whether the plan must be made
        again."""
        hit = self.links_seen_blocked(observations)
        increment = cost_increment(self.params.links, dt_ns)
        raised = hit if increment > 0.0 else np.zeros_like(hit)
        costs = state.costs + np.where(raised, increment, 0.0)
        on_path = self.graph.path_links(state.path)
        replan = bool(on_path.size and raised[on_path].any())
        return replace(
            state,
            costs=costs,
            raised=raised,
            replan_needed=replan,
            iteration=state.iteration + 1,
        )

    def soft_reset(self, state: PlannerState) -> PlannerState:
        """Links raised by less than ``soft_reset_below_m`` go back to their length (on arriving
        at a cabinet: forget noise and passers-by, keep doors and static objects)."""
        small = self.excess(state) < self.params.links.soft_reset_below_m
        return replace(state, costs=np.where(small, self.graph.lengths, state.costs))

    def hard_reset(self, state: PlannerState) -> PlannerState:
        """Every link back to its length (the failsafe: forget all doors and objects)."""
        return replace(state, costs=self.graph.lengths)

    # -- planning ----------------------------------------------------------------------------

    def first_step_costs(
        self, robot_xy: FloatArray, observations: LinkObservations | None = None
    ) -> FloatArray:
        """``(N,)`` the cost of the temporary link from ``robot_xy`` (m, map frame) to each
        waypoint: its length, or ``inf`` when a corridor of PICO's width along it meets a wall,
        a cabinet, a door seen closed or a detected object."""
        g = self.graph
        obs = observations if observations is not None else LinkObservations()
        doors = self._doors(obs)
        segments = np.concatenate([g.static_segments, g.door_segments[doors], obs.segments_in_map])
        start = np.asarray(robot_xy, dtype=np.float64).reshape(2)
        blocked = corridor_blocked(start, g.positions, self.robot.width_m, segments, obs.all_points)
        d = g.positions - start
        return np.where(blocked, math.inf, np.hypot(d[:, 0], d[:, 1]))

    def plan(
        self,
        state: PlannerState,
        robot_xy: FloatArray,
        goal: int,
        observations: LinkObservations | None = None,
    ) -> PlannerState:
        """Plan from ``robot_xy`` (m, map frame) to waypoint ``goal`` over the links that are
        not broken, through the temporary first links; an empty path when there is none."""
        if not 0 <= goal < self.graph.n_waypoints:
            raise ValueError(f"goal waypoint {goal} not in 0..{self.graph.n_waypoints - 1}")
        first = self.first_step_costs(robot_xy, observations)
        result = astar(self.graph, state.costs, ~self.broken(state), first, goal)
        return replace(state, path=result.path, goal=goal, replan_needed=False)

    def advance(self, state: PlannerState) -> PlannerState:
        """The next waypoint has been reached: drop it from the path."""
        return replace(state, path=state.path[1:])

    def link_costs(self, state: PlannerState) -> LinkCosts:
        """The trace record of ``state``: edges, costs and the remaining path."""
        return LinkCosts(self.graph.links.astype(np.int32), state.costs, state.path)
