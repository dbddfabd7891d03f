"""A* from the robot: the first step through corridor-checked temporary links, optimality, and the
properties a plan must have (no waypoint twice, no broken link, never through a wall)."""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pico_stack.geometry import segments_intersect
from pico_stack.maps import WaypointGraph
from pico_stack.params import PlanningParams, RobotParams
from pico_stack.planning import (
    LinkObservations,
    Planner,
    astar,
    build_planner_graph,
    corridor_blocked,
)
from tests.pico_stack.planning.reference_planning import ref_corridor_blocked, ref_dijkstra
from tests.pico_stack.planning.support import box_map, hospital, hospital_planner, planner_for

# A wall across x = 1 with an opening between y = -gap/2 and +gap/2.
WALL_TOP = ((1.0, 0.0), (1.0, 3.0))
WALL_BOTTOM = ((1.0, 0.0), (1.0, -3.0))


def opening(gap: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [((1.0, gap / 2), (1.0, 3.0)), ((1.0, -gap / 2), (1.0, -3.0))]


def test_the_corridor_needs_picos_width_not_just_the_centre_line() -> None:
    start, end = np.array([0.0, 0.0]), np.array([[2.0, 0.0]])
    for gap, blocked in ((0.30, True), (0.36, True), (0.40, False), (1.0, False)):
        walls = np.array(opening(gap))
        assert corridor_blocked(start, end, 0.36, walls, np.zeros((0, 2))).tolist() == [blocked]
        # the centre line alone always fits through
        assert corridor_blocked(start, end, 0.0, walls, np.zeros((0, 2))).tolist() == [False]
    # a point inside the corridor blocks it; one outside does not
    no_walls = np.zeros((0, 2, 2))
    assert corridor_blocked(start, end, 0.36, no_walls, np.array([[1.0, 0.17]])).tolist() == [True]
    assert corridor_blocked(start, end, 0.36, no_walls, np.array([[1.0, 0.19]])).tolist() == [False]
    # the robot on the waypoint: the corridor is the point itself
    assert corridor_blocked(
        start, start[None], 0.36, np.array(opening(0.3)), np.zeros((0, 2))
    ).tolist() == [False]


def test_the_first_step_goes_to_any_waypoint_the_robot_can_reach_directly() -> None:
    # waypoints 0 (2, 0) behind a 0.3 m opening, 1 (2, 1.5) behind the wall, 2 (0, 1) beside it
    planner = planner_for(
        [(2.0, 0.0), (2.0, 1.5), (0.0, 1.0)], [(0, 1), (1, 2)], walls=opening(0.3)
    )
    first = planner.first_step_costs(np.array([0.0, 0.0]))
    assert first[0] == math.inf  # the centre line passes the opening, PICO does not
    assert first[1] == math.inf
    assert first[2] == 1.0
    wide = planner_for([(2.0, 0.0), (2.0, 1.5), (0.0, 1.0)], [(0, 1), (1, 2)], walls=opening(0.6))
    assert wide.first_step_costs(np.array([0.0, 0.0]))[0] == 2.0
    # seen objects and closed doors block temporary links too
    obs = LinkObservations(segments_in_map=np.array([[[-0.5, 0.5], [0.5, 0.5]]]))
    assert planner.first_step_costs(np.array([0.0, 0.0]), obs)[2] == math.inf


def test_plans_around_an_opening_too_narrow_for_pico() -> None:
    planner = planner_for(
        [(2.0, 0.0), (2.0, 1.5), (0.0, 1.0)], [(0, 1), (1, 2)], walls=opening(0.3)
    )
    state = planner.plan(planner.initial_state(), np.array([0.0, 0.0]), 0)
    assert state.path == (2, 1, 0)
    assert state.goal == 0
    on_goal = planner.plan(planner.initial_state(), np.array([2.0, 0.0]), 0)
    assert on_goal.path == (0,)


def test_no_path_when_the_goal_is_cut_off() -> None:
    planner = planner_for(
        [(2.0, 0.0), (2.0, 1.5), (0.0, 1.0)], [(0, 1), (1, 2)], walls=opening(0.3)
    )
    state = planner.initial_state()
    k = planner.graph.link_of(1, 2)
    broken = np.array(state.costs)
    broken[k] = planner.params.links.broken_cost_m  # exactly at the threshold: broken
    cut = replace(state, costs=broken)
    assert planner.broken(cut)[k]
    assert planner.plan(cut, np.array([0.0, 0.0]), 0).path == ()
    with pytest.raises(ValueError, match="goal waypoint 3"):
        planner.plan(state, np.array([0.0, 0.0]), 3)


def test_hospital_plan_from_the_start_area_to_cabinet_0_and_3() -> None:
    planner = hospital_planner()
    state = planner.initial_state()
    robot = np.array([5.3, -3.6])  # in the start area of room H
    to0 = planner.plan(state, robot, planner.graph.cabinet_goal(0).waypoint)
    assert to0.path[-1] == 0
    assert to0.path == (0,) or to0.path[-2] in (81, 84, 85, 86, 87)
    to3 = planner.plan(state, robot, 3)
    # out of room H through door 3 (80–14), up the corridor, into room F/G … and room B to 3
    assert to3.path[0] in (80, 81, 85)
    assert (80, 14) in pairwise(to3.path)
    assert to3.path[-1] == 3
    # door 3 seen closed until it breaks: the plan leaves room H another way or not at all
    door3 = LinkObservations(closed_doors=(3,))
    while not planner.broken(state)[planner.graph.link_of(14, 80)]:
        state = planner.step(state, door3, 50_000_000)
    rerouted = planner.plan(state, robot, 3)
    assert (80, 14) not in pairwise(rerouted.path)
    assert (14, 80) not in pairwise(rerouted.path)


# --- reference agreement ------------------------------------------------------------------------

coord = st.floats(-2.0, 4.0, allow_nan=False).map(lambda v: round(v * 8) / 8)
point = st.tuples(coord, coord)


@settings(max_examples=80, deadline=None)
@given(
    point,
    st.lists(point, min_size=1, max_size=6),
    st.lists(st.tuples(point, point), max_size=6),
    st.lists(point, max_size=4),
    st.sampled_from([0.0, 0.25, 0.36]),
)
def test_corridor_agrees_with_the_reference(
    start: tuple[float, float],
    ends: list[tuple[float, float]],
    segs: list[tuple[tuple[float, float], tuple[float, float]]],
    pts: list[tuple[float, float]],
    width: float,
) -> None:
    got = corridor_blocked(
        np.array(start),
        np.array(ends),
        width,
        np.array(segs).reshape(-1, 2, 2),
        np.array(pts).reshape(-1, 2),
    )
    want = [ref_corridor_blocked(start, e, width, segs, pts) for e in ends]
    assert got.tolist() == want


# --- properties over random graphs ----------------------------------------------------------------


@st.composite
def graphs(
    draw: st.DrawFn,
) -> tuple[np.ndarray, list[tuple[int, int]], list[float], list[bool], list[float], int]:
    n = draw(st.integers(2, 12))
    pos = draw(st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), min_size=n, max_size=n))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    links = sorted(set(draw(st.lists(st.sampled_from(pairs), min_size=1, max_size=3 * n))))
    p = np.array(pos)
    lengths = [float(np.hypot(*(p[j] - p[i]))) for i, j in links]
    extra = draw(
        st.lists(
            st.sampled_from([0.0, 0.0, 0.5, 3.0, math.inf]),
            min_size=len(links),
            max_size=len(links),
        )
    )
    costs = [length + e for length, e in zip(lengths, extra, strict=True)]
    usable = draw(st.lists(st.booleans(), min_size=len(links), max_size=len(links)))
    first = draw(st.lists(st.sampled_from([1.0, math.inf]), min_size=n, max_size=n))
    goal = draw(st.integers(0, n - 1))
    return p, links, costs, usable, first, goal


@settings(max_examples=150, deadline=None)
@given(graphs(), st.tuples(st.floats(0, 10), st.floats(0, 10)))
def test_astar_is_optimal_simple_and_never_uses_a_broken_link(
    case: tuple[np.ndarray, list[tuple[int, int]], list[float], list[bool], list[float], int],
    robot: tuple[float, float],
) -> None:
    pos, links, costs, usable, first_mask, goal = case
    graph = build_planner_graph(
        WaypointGraph(pos, np.array(links)), box_map([((50, 50), (51, 50))]), point_clearance_m=0.18
    )
    # the graph sorts and deduplicates its links; keep the drawn costs with their link
    order = {tuple(r): k for k, r in enumerate(graph.links.tolist())}
    c = np.full(graph.n_links, math.nan)
    u = np.zeros(graph.n_links, dtype=bool)
    for (i, j), cost, ok in zip(links, costs, usable, strict=True):
        c[order[(i, j)]] = cost
        u[order[(i, j)]] = ok
    rxy = np.array(robot)
    first = np.where(np.isfinite(first_mask), np.hypot(*(pos - rxy).T), math.inf)
    result = astar(graph, c, u, first, goal)
    best = ref_dijkstra(
        len(pos), graph.links.tolist(), c.tolist(), u.tolist(), first.tolist(), goal
    )
    if not result.path:
        assert best == math.inf
        return
    path = result.path
    assert path[-1] == goal
    assert len(set(path)) == len(path)  # no waypoint twice
    assert math.isfinite(first[path[0]])
    ids = [graph.link_of(i, j) for i, j in pairwise(path)]
    assert all(k >= 0 and u[k] and math.isfinite(c[k]) for k in ids)  # no broken link
    total = first[path[0]] + sum(c[k] for k in ids)
    assert result.cost == pytest.approx(total)
    assert result.cost == pytest.approx(best)  # optimal
    straight = float(np.hypot(*(pos[goal] - rxy)))
    assert result.cost >= straight - 1e-9  # never shorter than the straight line


# --- hospital2020: a planned path never crosses a known wall --------------------------------------


def test_the_waypoint_links_keep_clear_of_walls_and_cabinets() -> None:
    g = hospital_planner().graph
    a, b = g.positions[g.links[:, 0]], g.positions[g.links[:, 1]]
    s = g.static_segments
    hits = segments_intersect(a[:, None], b[:, None], s[None, :, 0], s[None, :, 1])
    assert not hits.any()


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 88),
    st.floats(-0.4, 0.4),
    st.floats(-0.4, 0.4),
    st.integers(0, 88),
    st.lists(st.integers(0, 221), max_size=8),
)
def test_a_planned_path_on_hospital2020_never_crosses_a_wall(
    near: int, dx: float, dy: float, goal: int, dented: list[int]
) -> None:
    planner = hospital_planner()
    g = planner.graph
    robot = g.positions[near] + np.array([dx, dy])
    costs = np.array(planner.initial_state().costs)
    costs[dented] += 100.0  # some links broken
    state = planner.plan(replace(planner.initial_state(), costs=costs), robot, goal)
    path = state.path
    assume(path)
    walls = hospital().map.wall_segments
    pts = np.concatenate([robot[None], g.positions[list(path)]])
    hits = segments_intersect(pts[:-1, None], pts[1:, None], walls[None, :, 0], walls[None, :, 1])
    assert not hits.any()
    assert all(not planner.broken(state)[g.link_of(i, j)] for i, j in pairwise(path))
    assert len(set(path)) == len(path)
    assert path[-1] == goal


def test_a_wider_pico_has_fewer_first_steps() -> None:
    base = hospital_planner()
    narrow = Planner(base.graph, PlanningParams(), RobotParams(width_m=0.01))
    robot = np.array([3.5, -4.3])  # close to the corridor's bottom wall
    wide_first = base.first_step_costs(robot)
    narrow_first = narrow.first_step_costs(robot)
    assert np.all(np.isinf(narrow_first) <= np.isinf(wide_first))  # a wider robot fits fewer
    assert np.isinf(wide_first).sum() > np.isinf(narrow_first).sum()
