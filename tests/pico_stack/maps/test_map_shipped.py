"""Every shipped map, waypoint graph and scenario loads, and the designed maps follow the course
rules: escape rooms (2018 escape-room rules) and the 2020 hospital (cabinets of the 2020 simulator,
waypoint graph properties of the group 6 wiki)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pico_stack.geometry import (
    cross2,
    point_segment_distance,
    ray_segment_distances,
    segments_intersect_any,
)
from pico_stack.maps import (
    MissionKind,
    OdometryMode,
    Scenario,
    VectorMap,
    WaypointGraph,
    read_any,
    read_map,
    read_scenario,
    read_waypoints,
)

MAPS = Path(__file__).resolve().parents[3] / "maps"
JSON_FILES = sorted(MAPS.glob("*.json"))
SCENARIOS = sorted(MAPS.glob("*.scenario.json"))
ESCAPES = sorted(MAPS.glob("escape_*.scenario.json"))

#: The seven cabinets hard-coded in the 2020 simulator (emc_simulator@d25f16a
#: src/visualization.cpp), first edge = front, and the heading that faces each.
CABINETS_2020 = [
    ([(6.1, -2.8), (6.1, -3.2), (6.5, -3.2), (6.5, -2.8)], 0.0),
    ([(2.3, -2.8), (1.9, -2.8), (1.9, -2.4), (2.3, -2.4)], math.pi / 2),
    ([(0.2, -0.8), (0.6, -0.8), (0.6, -0.4), (0.2, -0.4)], math.pi / 2),
    ([(0.6, 0.6), (0.2, 0.6), (0.2, 0.2), (0.6, 0.2)], -math.pi / 2),
    ([(2.3, 2.6), (1.9, 2.6), (1.9, 2.2), (2.3, 2.2)], -math.pi / 2),
    ([(0.2, 5.8), (0.6, 5.8), (0.6, 6.2), (0.2, 6.2)], math.pi / 2),
    ([(6.5, 3.0), (6.1, 3.0), (6.1, 2.6), (6.5, 2.6)], -math.pi / 2),
]


def test_the_expected_files_are_shipped() -> None:
    names = {p.name for p in JSON_FILES}
    assert {"hospital2019.json", "hospital2020.json", "hospital2020.waypoints.json"} <= names
    assert len(ESCAPES) >= 3
    assert not (MAPS / "heightmaps").exists(), "no copied heightmaps: tests draw their own"
    assert (MAPS / "README.md").is_file()


@pytest.mark.parametrize("path", JSON_FILES, ids=lambda p: p.name)
def test_every_shipped_file_loads(path: Path) -> None:
    item = read_any(path)
    if path.name.endswith(".scenario.json"):
        assert isinstance(item, Scenario)
    elif path.name.endswith(".waypoints.json"):
        assert isinstance(item, WaypointGraph)
    else:
        assert isinstance(item, VectorMap)
        assert item.walls.shape[0] > 0


def test_the_2019_hospital_has_the_published_figures_and_names_its_source() -> None:
    path = MAPS / "hospital2019.json"
    m = read_map(path)
    assert (m.points.shape[0], m.walls.shape[0], len(m.cabinets)) == (56, 40, 4)
    assert m.bounds() == pytest.approx((0.0, 0.0, 6.7, 6.4))
    # 2019 cabinet 1 is the 2020 cabinet 3: front (0.6, 0.6) -> (0.2, 0.6), faced at -90°.
    np.testing.assert_allclose(m.cabinets[1].polygon, CABINETS_2020[3][0])
    pose = m.cabinets[1].approach_pose()
    assert (pose.x, pose.y, pose.a) == pytest.approx((0.4, 0.8, -math.pi / 2))
    # Written by our own map writer, with the source of its figures named in the file.
    text = path.read_text()
    assert text == vector_map_to_json_with_source(m, text)
    assert "winsmen/emc2019 src/finalmap.json at 323d960dde2ad17a0b4aee3b46a876df68a04843" in text


def vector_map_to_json_with_source(m: VectorMap, text: str) -> str:
    """What our writer makes of ``m``, with the file's ``_source`` comment put back after the
    name."""
    import json

    from pico_stack.maps._doc import dump_json
    from pico_stack.maps.vector_json import vector_map_to_dict

    d = vector_map_to_dict(m)
    out: dict[str, object] = {"name": d.pop("name"), "_source": json.loads(text)["_source"]}
    out.update(d)
    return dump_json(out)


# -- escape rooms ------------------------------------------------------------------------------


def _corridor(scenario: Scenario) -> tuple[float, float, float, float, list[int]]:
    """Width, finish depth into the corridor, corridor wall length, the angle between the corridor
    walls and the room wall at the mouth (rad), and the corridor walls' indices, derived from the
    walls the finish line's end points lie on (within 1 mm: the files round to 0.1 mm)."""
    assert scenario.finish_line is not None
    walls = scenario.map.wall_segments
    sides = []
    side_ids = []
    for end in scenario.finish_line:
        d = point_segment_distance(end, walls[:, 0], walls[:, 1])
        hits = np.flatnonzero(d < 1e-3)
        assert hits.size == 1, "each finish-line end lies on one corridor wall"
        sides.append(walls[hits[0]])
        side_ids.append(int(hits[0]))
    (a0, a1), (b0, _) = sides
    u = (a1 - a0) / np.hypot(*(a1 - a0))
    width = float(abs(cross2(u, b0 - a0)))

    # The mouth end of each corridor wall is the one that continues into another wall.
    def mouth(seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        for end in seg:
            touching = [
                w
                for w in walls
                if not np.array_equal(w, seg)
                and min(np.hypot(*(w[0] - end)), np.hypot(*(w[1] - end))) < 1e-9
            ]
            if touching:
                w = touching[0]
                far = w[1] if np.hypot(*(w[0] - end)) < 1e-9 else w[0]
                return end, far - end
        raise AssertionError("corridor wall does not meet the room")

    mouth_a, room_dir = mouth(sides[0])
    mouth_b, _ = mouth(sides[1])
    centre_mouth = (mouth_a + mouth_b) / 2
    centre_finish = scenario.finish_line.mean(axis=0)
    depth = float(np.hypot(*(centre_finish - centre_mouth)))
    length = float(np.hypot(*(a1 - a0)))
    cosang = abs(float(np.dot(u, room_dir / np.hypot(*room_dir))))
    return width, depth, length, math.acos(min(cosang, 1.0)), side_ids


@pytest.mark.parametrize("path", ESCAPES, ids=lambda p: p.name)
def test_escape_rooms_follow_the_rules(path: Path) -> None:
    s = read_scenario(path)
    assert s.mission is MissionKind.escape
    assert (s.loop_hz, s.time_limit_s, s.odometry) == (20.0, 300.0, OdometryMode.exact)
    width, depth, length, angle, corridor_walls = _corridor(s)
    assert 0.5 <= width <= 1.5
    assert depth > 3.0
    assert length > depth + 0.2, "corridor walls run a bit past the finish line"
    assert abs(angle - math.pi / 2) < math.radians(3), "corridor perpendicular to the wall"
    room_walls = np.delete(s.map.wall_segments, corridor_walls, axis=0).reshape(-1, 2)
    size = np.ptp(room_walls, axis=0)
    assert np.all((size >= 4.0) & (size <= 7.0)), "course rooms are about 4-7 m"
    # Start area: inside the room, at least 0.4 m from every wall; almost every ray from it hits a
    # wall (only the corridor and the small gaps let rays out).
    (area,) = s.map.start_areas
    walls = s.map.wall_segments
    for corner in area:
        assert point_segment_distance(corner, walls[:, 0], walls[:, 1]).min() >= 0.4
        angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
        ranges = ray_segment_distances(corner, angles, walls)
        assert np.mean(np.isfinite(ranges) & (ranges < 8.0)) > 0.8
    edges = np.stack([area, np.roll(area, -1, axis=0)], axis=1)
    assert not segments_intersect_any(edges[:, 0], edges[:, 1], walls).any()


def test_the_corner_room_needs_a_turn_of_more_than_90_degrees() -> None:
    s = read_scenario(MAPS / "escape_corner.scenario.json")
    assert s.start is not None
    assert s.finish_line is not None
    walls = s.map.wall_segments
    start = np.array([s.start.x, s.start.y])
    d = point_segment_distance(start, walls[:, 0], walls[:, 1])
    assert d.min() < 0.6, "starts in a corner, close to the walls"
    target = s.finish_line.mean(axis=0)
    bearing = math.atan2(target[1] - start[1], target[0] - start[0]) - s.start.a
    bearing = math.remainder(bearing, 2 * math.pi)
    assert bearing < -math.pi / 2, "exit is behind-right: more than 90° clockwise"
    # Its back faces the nearest wall: the ray straight behind hits within 0.7 m.
    back = ray_segment_distances(start, np.array([s.start.a + math.pi]), walls)
    assert back[0] < 0.7


def test_the_noisy_room_has_small_gaps_and_stray_walls() -> None:
    m = read_map(MAPS / "escape_noisy.json")
    lengths = np.hypot(*(m.wall_segments[:, 1] - m.wall_segments[:, 0]).T)
    strays = lengths[lengths <= 0.2]
    assert strays.size >= 4
    assert strays.min() >= 0.03
    # Gaps: wall end points that touch no other wall, paired with the nearest such end.
    ends = m.wall_segments.reshape(-1, 2)
    free = [p for p in ends if np.sum(np.all(np.isclose(ends, p), axis=1)) == 1]
    gaps = []
    for p in free:
        others = [q for q in free if not np.array_equal(p, q)]
        gaps.append(min(float(np.hypot(*(q - p))) for q in others))
    small = [g for g in gaps if g < 0.3]
    assert len(small) >= 6  # 4 gaps, two ends each, plus stray pieces near each other


# -- the 2020 hospital -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def hospital() -> Scenario:
    return read_scenario(MAPS / "hospital2020.scenario.json")


def test_hospital_has_the_2020_cabinets(hospital: Scenario) -> None:
    m = hospital.map
    assert len(m.cabinets) == 7
    for cab, (corners, _) in zip(m.cabinets, CABINETS_2020, strict=True):
        np.testing.assert_allclose(cab.polygon, corners)
    assert len(m.doors) >= 4
    (area,) = m.start_areas
    w, h = np.ptp(area, axis=0)
    assert w == pytest.approx(1.0)
    assert h == pytest.approx(1.0)
    assert m.bounds()[1] < -4.0, "extends to y < 0 of the 2019 frame"


def test_hospital_scenario(hospital: Scenario) -> None:
    assert hospital.mission is MissionKind.hospital
    assert hospital.cabinet_order == (0, 3, 5)
    assert hospital.start is None
    assert hospital.map.start_areas
    assert any(not is_open for _, is_open in hospital.door_open)
    assert hospital.moving_objects
    assert hospital.odometry is OdometryMode.uncertain
    assert hospital.time_limit_s == 600.0


def _components(graph: WaypointGraph) -> int:
    n = graph.positions.shape[0]
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in graph.links:
        parent[find(int(i))] = find(int(j))
    return len({find(i) for i in range(n)})


def test_hospital_waypoint_graph(hospital: Scenario) -> None:
    graph = hospital.waypoints
    assert graph is not None
    n = graph.positions.shape[0]
    assert 85 <= n <= 95
    degrees = [len(graph.neighbours(k)) for k in range(n)]
    assert min(degrees) >= 3
    assert max(degrees) <= 8
    assert _components(graph) == 1
    p, q = graph.positions[graph.links[:, 0]], graph.positions[graph.links[:, 1]]
    assert not segments_intersect_any(p, q, hospital.map.static_segments()).any()


def test_closing_a_door_breaks_links_but_keeps_the_graph_usable(hospital: Scenario) -> None:
    graph = hospital.waypoints
    assert graph is not None
    p, q = graph.positions[graph.links[:, 0]], graph.positions[graph.links[:, 1]]
    for door in hospital.map.doors:
        broken = segments_intersect_any(p, q, door.segments())
        assert broken.any(), f"door {door.index} lies on some link"
    # Several routes: closing any one door, or the scenario's closed doors, keeps every waypoint
    # (so every cabinet) reachable.
    closed_sets = [[d] for d in hospital.map.doors]
    closed_sets.append([hospital.map.doors[i] for i, is_open in hospital.door_open if not is_open])
    for closed in closed_sets:
        segs = np.concatenate([d.segments() for d in closed])
        keep = ~segments_intersect_any(p, q, segs)
        reduced = WaypointGraph(graph.positions, graph.links[keep], graph.cabinet_waypoints)
        assert _components(reduced) == 1, [d.index for d in closed]


def test_cabinet_waypoints_face_their_cabinets(hospital: Scenario) -> None:
    graph = hospital.waypoints
    assert graph is not None
    assert len(graph.cabinet_waypoints) == 7
    for cab, (wp, heading) in zip(hospital.map.cabinets, graph.cabinet_waypoints, strict=True):
        front = cab.front
        centre = front.mean(axis=0)
        pos = graph.positions[wp]
        assert float(np.hypot(*(pos - centre))) == pytest.approx(0.3)
        assert float(np.dot(pos - centre, front[1] - front[0])) == pytest.approx(0.0, abs=1e-9)
        assert heading == pytest.approx(CABINETS_2020[cab.index][1])
        look = np.array([math.cos(heading), math.sin(heading)])
        assert float(np.dot(look, centre - pos)) == pytest.approx(0.3)


def test_hospital_waypoints_file_stands_alone(hospital: Scenario) -> None:
    graph = read_waypoints(MAPS / "hospital2020.waypoints.json")
    assert hospital.waypoints is not None
    assert np.array_equal(graph.positions, hospital.waypoints.positions)
    assert np.array_equal(graph.links, hospital.waypoints.links)
    assert graph.cabinet_waypoints == tuple((c, h) for c, (_, h) in enumerate(CABINETS_2020))
