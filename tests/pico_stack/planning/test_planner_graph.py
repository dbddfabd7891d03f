"""The planner's static graph on the bundled 2020 hospital: lengths, cabinets, doors, adjacency."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pico_stack.planning import CabinetGoal
from tests.pico_stack.planning.support import hospital, hospital_planner


def test_initial_costs_are_the_euclidean_lengths() -> None:
    planner = hospital_planner()
    g = planner.graph
    assert g.n_waypoints == 89
    assert g.n_links == 222
    state = planner.initial_state()
    a, b = g.positions[g.links[:, 0]], g.positions[g.links[:, 1]]
    assert np.array_equal(state.costs, np.hypot(*(b - a).T))
    assert not state.raised.any()
    assert state.path == ()
    assert state.next_waypoint is None
    # waypoint 7 (3.1, -4.2) to 8 (3.9, -4.2): 0.8 m
    assert state.costs[g.link_of(7, 8)] == pytest.approx(0.8)


def test_the_heuristic_is_the_euclidean_distance_between_waypoints() -> None:
    g = hospital_planner().graph
    assert g.distances.shape == (89, 89)
    assert g.distances[0, 1] == pytest.approx(math.hypot(5.8 - 2.1, -3.0 + 3.1))
    assert np.array_equal(g.distances, g.distances.T)


def test_adjacency_lists_every_link_both_ways() -> None:
    s = hospital()
    assert s.waypoints is not None
    g = hospital_planner().graph
    for i in range(g.n_waypoints):
        lo, hi = g.adj_ptr[i], g.adj_ptr[i + 1]
        assert tuple(g.adj_node[lo:hi].tolist()) == s.waypoints.neighbours(i)
        for j, k in zip(g.adj_node[lo:hi], g.adj_link[lo:hi], strict=True):
            assert sorted(g.links[k].tolist()) == sorted([i, int(j)])
            assert g.link_of(i, int(j)) == k == g.link_of(int(j), i)
    assert g.link_of(0, 1) == -1


def test_waypoints_0_to_6_face_cabinets_0_to_6() -> None:
    s = hospital()
    g = hospital_planner().graph
    assert len(g.cabinets) == 7
    for c, cabinet in enumerate(s.map.cabinets):
        goal = g.cabinet_goal(c)
        assert goal == CabinetGoal(c, c, goal.heading_rad)
        pose = cabinet.approach_pose(0.3)  # 0.3 m in front of the centre of its front
        assert g.positions[c] == pytest.approx([pose.x, pose.y], abs=1e-9)
        assert math.cos(goal.heading_rad - pose.a) == pytest.approx(1.0)
    with pytest.raises(KeyError, match="cabinet 7"):
        g.cabinet_goal(7)


def test_each_door_breaks_the_link_through_its_doorway() -> None:
    g = hospital_planner().graph
    through = {
        d: [tuple(g.links[k].tolist()) for k in np.flatnonzero(g.door_hits[:, d])] for d in range(8)
    }
    # maps/README.md: door 0 room A–corridor, 3 corridor–room H, 5 room I–room E, 7 room F–G
    assert through == {
        0: [(21, 51)],
        1: [(15, 56)],
        2: [(9, 61)],
        3: [(14, 80)],
        4: [(20, 74)],
        5: [(68, 75)],
        6: [(35, 67)],
        7: [(57, 60)],
    }


def test_the_graph_is_read_only() -> None:
    g = hospital_planner().graph
    with pytest.raises(ValueError, match="read-only"):
        g.positions[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        hospital_planner().initial_state().costs[0] = 1.0
