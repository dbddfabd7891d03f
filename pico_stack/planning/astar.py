"""A* over the waypoint graph, starting from the robot through temporary links.

Group 6, Mobile Robot Control 2020 wiki (Control → A* algorithm): "The first iteration calculates
the most promising path from the robot to any waypoint, taking collisions and PICO's width into
account. Next, each new iteration the current most promising path is extended into the most
promising direction, while preventing waypoints from being visited twice", until the most
promising path has reached the destination. "Most promising" is cost so far plus the Euclidean
distance to the destination; a link's cost is never below its length, so the heuristic never
overestimates and the path found is optimal.

The search is the textbook one (Hart, Nilsson and Raphael 1968) with a closed set, so a waypoint
is expanded at most once and a path never visits one twice. Ties in the priority queue go to the
smaller cost-so-far, then to the smaller waypoint id, so the result is deterministic.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.planning.graph import PlannerGraph

__all__ = ["SearchResult", "astar"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class SearchResult:
    """The waypoints from the first one after the robot to ``goal`` (empty when none is
    reachable), the total cost (m-equivalent; ``inf`` when none) and how many waypoints were
    expanded."""

    path: tuple[int, ...]
    cost: float
    expanded: int


def astar(
    graph: PlannerGraph,
    costs: FloatArray,
    usable: BoolArray,
    first_costs: FloatArray,
    goal: int,
) -> SearchResult:
    """Cheapest path from the robot to waypoint ``goal``.

    ``costs (E,)`` the links' current costs and ``usable (E,)`` which may be used (broken or
    non-finite ones may not). ``first_costs (N,)`` the cost of the temporary link from the robot
    to each waypoint (``inf`` where it is blocked): the robot is the start node, expanded first.
    """
    n = graph.n_waypoints
    h = graph.distances[goal].tolist()
    cost_l = costs.tolist()
    ok = (usable & np.isfinite(costs)).tolist()
    ptr = graph.adj_ptr.tolist()
    nodes = graph.adj_node.tolist()
    links = graph.adj_link.tolist()
    g = [math.inf] * n
    parent = [-1] * n
    closed = [False] * n
    heap: list[tuple[float, float, int]] = []
    first = first_costs.tolist()
    for i in range(n):
        c = first[i]
        if math.isfinite(c):
            g[i] = c
            heap.append((c + h[i], c, i))
    heapq.heapify(heap)
    expanded = 0
    while heap:
        _, gi, i = heapq.heappop(heap)
        if closed[i] or gi > g[i]:
            continue
        closed[i] = True
        expanded += 1
        if i == goal:
            path = [i]
            while parent[path[-1]] >= 0:
                path.append(parent[path[-1]])
            return SearchResult(tuple(reversed(path)), gi, expanded)
        for k in range(ptr[i], ptr[i + 1]):
            j = nodes[k]
            e = links[k]
            if closed[j] or not ok[e]:
                continue
            gj = gi + cost_l[e]
            if gj < g[j]:
                g[j] = gj
                parent[j] = i
                heapq.heappush(heap, (gj + h[j], gj, j))
    return SearchResult((), math.inf, expanded)
