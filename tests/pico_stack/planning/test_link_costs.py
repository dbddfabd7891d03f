"""Live link costs: increments per iteration or per second, breaking, resets, the replan flag."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pico_stack.frames import LinkCosts
from pico_stack.params import LinkCostParams, PlanningParams
from pico_stack.planning import (
    LinkObservations,
    Planner,
    PlannerState,
    cost_increment,
    links_hit_by_points,
    links_hit_by_segments,
)
from tests.pico_stack.planning.reference_planning import ref_link_hits
from tests.pico_stack.planning.support import hospital_planner, planner_for

MS = 1_000_000

#: A 2 × 1 m ladder: 0 (0,0) – 1 (2,0) along the bottom, 2 (0,1) – 3 (2,1) along the top,
#: rungs 0–2 and 1–3. Link order (sorted): (0,1), (0,2), (1,3), (2,3).
LADDER = [(0.0, 0.0), (2.0, 0.0), (0.0, 1.0), (2.0, 1.0)]
RUNGS = [(0, 1), (0, 2), (1, 3), (2, 3)]
#: A segment across the bottom link only.
ACROSS_BOTTOM = LinkObservations(segments_in_map=np.array([[[1.0, -0.25], [1.0, 0.25]]]))
#: The robot just left of node 0, behind a wall at x = 0.3 that hides nodes 1 and 3 from it.
ROBOT = np.array([-0.1, 0.0])
SHIELD = [((0.3, -0.5), (0.3, 0.5))]


def ladder(**links: object) -> Planner:
    params = PlanningParams(links=LinkCostParams(**links))  # type: ignore[arg-type]
    return planner_for(LADDER, RUNGS, walls=SHIELD, params=params)


def test_a_seen_segment_raises_the_link_it_crosses_by_the_increment() -> None:
    planner = ladder(mode="per_iteration", increment_m=1.5)
    state = planner.initial_state()
    for n in range(1, 4):
        state = planner.step(state, ACROSS_BOTTOM, 50 * MS)
        assert state.costs.tolist() == [2.0 + 1.5 * n, 1.0, 1.0, 2.0]
        assert state.raised.tolist() == [True, False, False, False]
        assert state.iteration == n
    quiet = planner.step(state, LinkObservations(), 50 * MS)
    assert quiet.costs.tolist() == state.costs.tolist()
    assert not quiet.raised.any()


def test_per_second_scales_the_increment_with_the_elapsed_time() -> None:
    planner = ladder(mode="per_second", increment_m_per_s=2.0)
    state = planner.step(planner.initial_state(), ACROSS_BOTTOM, 250 * MS)
    assert state.costs[0] == 2.5  # 2 m/s × 0.25 s
    state = planner.step(state, ACROSS_BOTTOM, 500 * MS)
    assert state.costs[0] == 3.5
    assert cost_increment(LinkCostParams(mode="per_second", increment_m_per_s=2.0), 0) == 0.0
    assert cost_increment(LinkCostParams(mode="per_iteration", increment_m=0.5), 10**9) == 0.5
    with pytest.raises(ValueError, match="dt_ns must be >= 0"):
        planner.step(state, ACROSS_BOTTOM, -1)


def test_points_and_unknown_corners_raise_links_within_the_clearance() -> None:
    planner = ladder(mode="per_iteration", increment_m=1.0, point_clearance_m=0.25)
    # 0.2 m above the bottom link: within 0.25 of it, 0.8 from the top one
    near = LinkObservations(points_in_map=np.array([[1.0, 0.2]]))
    start = planner.initial_state()

    def raised(obs: LinkObservations) -> list[bool]:
        return [bool(v) for v in planner.step(start, obs, MS).raised]

    assert raised(near) == [True, False, False, False]
    assert raised(LinkObservations(corners_in_map=np.array([[2.1, 0.5]]))) == [
        False,
        False,
        True,  # 0.1 m beside rung 1–3
        False,
    ]
    far = LinkObservations(points_in_map=np.array([[1.0, 0.5], [3.0, 0.5], [-5.0, 9.0]]))
    assert raised(far) == [False] * 4
    beyond_end = LinkObservations(points_in_map=np.array([[2.2, -0.1]]))  # 0.22 from node 1
    assert raised(beyond_end) == [True, False, True, False]


def test_a_closed_door_breaks_its_link_in_10_to_20_iterations_at_20_hz() -> None:
    planner = hospital_planner()
    k = planner.graph.link_of(21, 51)  # through door 0, room A – corridor
    door0 = LinkObservations(closed_doors=(0,))
    state = planner.initial_state()
    iterations = 0
    while not planner.broken(state)[k]:
        state = planner.step(state, door0, 50 * MS)
        iterations += 1
        assert state.raised.sum() == 1
    assert iterations == 15  # from 1.1 m to 100 m at 7 m per 50 ms iteration
    assert 10 <= iterations <= 20
    assert planner.broken(state).sum() == 1
    with pytest.raises(ValueError, match="closed door 8 is not a door of the map"):
        planner.step(state, LinkObservations(closed_doors=(8,)), 50 * MS)


def test_replanning_is_needed_only_when_a_raised_link_is_on_the_path() -> None:
    planner = ladder(mode="per_iteration", increment_m=1.0)
    state = planner.plan(planner.initial_state(), ROBOT, 1)  # along the bottom
    assert state.path == (0, 1)
    assert state.next_waypoint == 0
    top = LinkObservations(segments_in_map=np.array([[[1.0, 0.75], [1.0, 1.25]]]))
    assert not planner.step(state, top, MS).replan_needed
    blocked = planner.step(state, ACROSS_BOTTOM, MS)
    assert blocked.replan_needed
    assert planner.plan(blocked, ROBOT, 1).replan_needed is False
    assert not planner.step(planner.advance(state), ACROSS_BOTTOM, MS).replan_needed  # path (1,)


def test_raised_links_change_the_plan_once_the_detour_is_cheaper() -> None:
    planner = ladder(mode="per_iteration", increment_m=1.0)
    state = planner.plan(planner.initial_state(), ROBOT, 1)
    paths, replans = [], []
    for _ in range(3):
        state = planner.step(state, ACROSS_BOTTOM, MS)
        replans.append(state.replan_needed)
        if state.replan_needed:
            state = planner.plan(state, ROBOT, 1)
        paths.append(state.path)
    # 0.1 + (2 + 1) = 3.1 beats the detour straight to 2 then 3, 1 (1.005 + 2 + 1); 4.1 does not;
    # once on the detour, the bottom link is off the path and needs no replanning
    assert paths == [(0, 1), (2, 3, 1), (2, 3, 1)]
    assert replans == [True, True, False]


def test_soft_reset_forgets_brief_sightings_and_keeps_doors() -> None:
    planner = ladder(
        mode="per_iteration", increment_m=1.5, soft_reset_below_m=5.0, broken_cost_m=20.0
    )
    state = planner.initial_state()
    top = LinkObservations(segments_in_map=np.array([[[1.0, 0.75], [1.0, 1.25]]]))
    for _ in range(3):  # top link +4.5: below the soft-reset threshold
        state = planner.step(state, top, MS)
    for _ in range(14):  # bottom link +21: a door
        state = planner.step(state, ACROSS_BOTTOM, MS)
    assert state.costs.tolist() == [23.0, 1.0, 1.0, 6.5]
    assert planner.broken(state).tolist() == [True, False, False, False]
    soft = planner.soft_reset(state)
    assert soft.costs.tolist() == [23.0, 1.0, 1.0, 2.0]
    hard = planner.hard_reset(state)
    assert hard.costs.tolist() == [2.0, 1.0, 1.0, 2.0]
    assert not planner.broken(hard).any()


def test_link_costs_record_holds_edges_costs_and_the_remaining_path() -> None:
    planner = ladder()
    state = planner.plan(planner.initial_state(), ROBOT, 3)
    record = planner.link_costs(state)
    assert isinstance(record, LinkCosts)
    assert record.edges.dtype == np.int32
    assert record.edges.tolist() == [list(r) for r in RUNGS]
    assert record.costs.tolist() == [2.0, 1.0, 1.0, 2.0]
    assert record.path == state.path == (2, 3)  # 1.005 + 2 < 0.1 + 2 + 1
    assert planner.link_costs(planner.advance(state)).path == (3,)


def test_the_step_is_deterministic_and_leaves_its_input_alone() -> None:
    planner = hospital_planner()
    rng = np.random.default_rng(7)
    obs = [
        LinkObservations(
            segments_in_map=rng.uniform(0, 6, (3, 2, 2)),
            points_in_map=rng.uniform([0, -4.6], [6.7, 6.4], (40, 2)),
            closed_doors=(0, 5),
        )
        for _ in range(20)
    ]

    def run() -> PlannerState:
        state = planner.plan(planner.initial_state(), np.array([5.3, -3.5]), 3)
        for o in obs:
            state = planner.step(state, o, 50 * MS)
            if state.replan_needed:
                state = planner.plan(state, np.array([5.3, -3.5]), 3)
        return state

    first = planner.initial_state()
    assert run() == run()
    assert first == planner.initial_state()


# --- agreement with the reference of the wiki's parametric test -----------------------------

# on a 0.25 m grid, so that collinear and touching cases are frequent
coord = st.floats(-1.0, 7.0, allow_nan=False).map(lambda v: round(v * 4) / 4)
points = st.tuples(coord, coord)
segments = st.tuples(points, points)


@settings(max_examples=60, deadline=None)
@given(st.lists(segments, max_size=6), st.lists(points, max_size=12))
def test_link_hits_agree_with_the_reference(
    segs: list[tuple[tuple[float, float], tuple[float, float]]], pts: list[tuple[float, float]]
) -> None:
    planner = hospital_planner()
    g = planner.graph
    links = [(tuple(g.positions[i].tolist()), tuple(g.positions[j].tolist())) for i, j in g.links]
    clearance = g.point_clearance_m
    want = ref_link_hits(links, segs, pts, clearance)
    got = links_hit_by_segments(g, np.array(segs).reshape(-1, 2, 2)) | links_hit_by_points(
        g, np.array(pts).reshape(-1, 2)
    )
    assert got.tolist() == want


# --- properties -------------------------------------------------------------------------------

observation = st.builds(
    lambda segs, pts, doors: LinkObservations(
        segments_in_map=np.array(segs).reshape(-1, 2, 2),
        points_in_map=np.array(pts).reshape(-1, 2),
        closed_doors=tuple(doors),
    ),
    st.lists(segments, max_size=3),
    st.lists(points, max_size=6),
    st.lists(st.integers(0, 7), max_size=2),
)
action = st.one_of(
    st.tuples(st.just("step"), observation, st.integers(0, 400 * MS)),
    st.tuples(st.just("soft"), st.none(), st.just(0)),
    st.tuples(st.just("hard"), st.none(), st.just(0)),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(action, min_size=1, max_size=25), st.sampled_from(["per_iteration", "per_second"]))
def test_costs_never_decrease_except_by_a_reset(
    actions: list[tuple[str, LinkObservations | None, int]], mode: str
) -> None:
    base = hospital_planner()
    params = PlanningParams(links=LinkCostParams(mode=mode))  # type: ignore[arg-type]
    planner = Planner(base.graph, params, base.robot)
    state = planner.initial_state()
    for kind, obs, dt in actions:
        before = state.costs
        if kind == "step":
            assert obs is not None
            state = planner.step(state, obs, dt)
            assert np.all(state.costs >= before)
            positive = cost_increment(params.links, dt) > 0
            assert np.array_equal(state.costs > before, state.raised & positive)
        elif kind == "soft":
            state = planner.soft_reset(state)
            assert np.all(state.costs >= planner.graph.lengths)
        else:
            state = planner.hard_reset(state)
            assert np.array_equal(state.costs, planner.graph.lengths)
        assert np.all(state.costs >= planner.graph.lengths)


def _time_to_break(planner: Planner, hz: int) -> float:
    door0 = LinkObservations(closed_doors=(0,))
    k = planner.graph.link_of(21, 51)
    state = planner.initial_state()
    dt = 10**9 // hz
    for n in range(1, 100_000):
        state = planner.step(state, door0, dt)
        if planner.broken(state)[k]:
            return n * dt / 1e9
    return math.inf


@settings(max_examples=40, deadline=None)
@given(st.floats(5.0, 400.0), st.floats(2.0, 150.0))
def test_per_second_breaks_after_the_same_time_at_5_and_20_hz(rate: float, broken: float) -> None:
    base = hospital_planner()
    links = LinkCostParams(mode="per_second", increment_m_per_s=rate, broken_cost_m=broken)
    planner = Planner(base.graph, PlanningParams(links=links), base.robot)
    slow, fast = _time_to_break(planner, 5), _time_to_break(planner, 20)
    assert abs(slow - fast) <= 0.2 + 1e-9  # one iteration at 5 Hz
    length = planner.graph.lengths[planner.graph.link_of(21, 51)]
    assert slow == pytest.approx((broken - length) / rate, abs=0.2 + 1e-9)


def test_per_iteration_breaks_four_times_later_at_5_hz() -> None:
    base = hospital_planner()
    planner = Planner(
        base.graph, PlanningParams(links=LinkCostParams(mode="per_iteration")), base.robot
    )
    slow, fast = _time_to_break(planner, 5), _time_to_break(planner, 20)
    assert fast == pytest.approx(0.75)  # 15 iterations of 50 ms
    assert slow == pytest.approx(3.0)  # the same 15 iterations, 200 ms each
    assert slow - fast > 0.2  # more than one 5 Hz iteration apart: the 2020 failure


def test_many_points_through_the_grid_agree_with_the_reference() -> None:
    g = hospital_planner().graph
    rng = np.random.default_rng(11)
    # a scan's worth of points over the building and beyond it (outside the grid)
    pts = rng.uniform([-1.0, -6.0], [8.0, 8.0], (1000, 2))
    links = [(tuple(g.positions[i].tolist()), tuple(g.positions[j].tolist())) for i, j in g.links]
    want = ref_link_hits(links, [], [(float(x), float(y)) for x, y in pts], g.point_clearance_m)
    got = links_hit_by_points(g, pts)
    assert got.tolist() == want
    assert 0 < got.sum() < g.n_links
    assert not links_hit_by_points(g, np.array([[np.nan, 1.0], [np.inf, 0.0]])).any()
