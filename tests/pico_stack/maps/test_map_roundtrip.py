"""Writer → reader round trips: a map, waypoint graph and scenario written to JSON (as a log
attaches them) rebuild to the same records from the text alone."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from pico_stack.geometry import Pose2
from pico_stack.maps import (
    MissionKind,
    MovingObject,
    NoReturnMode,
    OdometryMode,
    Scenario,
    StaticObject,
    VectorMap,
    WaypointGraph,
    parse_vector_map,
    parse_waypoints,
    read_map,
    read_scenario,
    scenario_from_dict,
    scenario_to_dict,
    scenario_to_json,
    vector_map_to_json,
    waypoints_to_json,
)
from tests.pico_stack.maps.heightmap_support import hospital_image, write_image

MAPS = Path(__file__).resolve().parents[3] / "maps"
MAP_FILES = sorted(p for p in MAPS.glob("*.json") if p.name.count(".") == 1)
SCENARIOS = sorted(MAPS.glob("*.scenario.json"))


def assert_same_map(a: VectorMap, b: VectorMap) -> None:
    assert a.name == b.name
    assert np.array_equal(a.wall_segments, b.wall_segments)
    assert len(a.cabinets) == len(b.cabinets)
    for ca, cb in zip(a.cabinets, b.cabinets, strict=True):
        assert ca.index == cb.index
        assert np.array_equal(ca.polygon, cb.polygon)
    assert len(a.doors) == len(b.doors)
    for da, db in zip(a.doors, b.doors, strict=True):
        assert np.array_equal(da.center, db.center)
        assert (da.index, da.heading_rad, da.length_m, da.thickness_m) == (
            db.index,
            db.heading_rad,
            db.length_m,
            db.thickness_m,
        )
        assert (da.slide_sign, da.initially_open) == (db.slide_sign, db.initially_open)
    assert len(a.start_areas) == len(b.start_areas)
    for sa, sb in zip(a.start_areas, b.start_areas, strict=True):
        assert np.array_equal(sa, sb)


def assert_same_scenario(a: Scenario, b: Scenario) -> None:
    for f in fields(Scenario):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if f.name == "source":
            continue
        if f.name == "map":
            assert_same_map(va, vb)
        elif f.name == "waypoints":
            assert (va is None) == (vb is None)
            if va is not None:
                assert np.array_equal(va.positions, vb.positions)
                assert np.array_equal(va.links, vb.links)
                assert va.cabinet_waypoints == vb.cabinet_waypoints
        elif f.name == "static_objects":
            assert len(va) == len(vb)
            for oa, ob in zip(va, vb, strict=True):
                assert np.array_equal(oa.center, ob.center)
                assert (oa.heading_rad, oa.length_m, oa.width_m) == (
                    ob.heading_rad,
                    ob.length_m,
                    ob.width_m,
                )
        elif isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
            assert va is not None, f.name
            assert vb is not None, f.name
            assert np.array_equal(va, vb), f.name
        else:
            assert va == vb, f.name


@pytest.mark.parametrize("path", MAP_FILES, ids=lambda p: p.name)
def test_map_round_trip(path: Path) -> None:
    original = read_map(path)
    text = vector_map_to_json(original)
    rebuilt = parse_vector_map(text, source="map.json")
    assert_same_map(original, rebuilt)
    assert vector_map_to_json(rebuilt) == text, "writing is stable"


@pytest.mark.parametrize("doors", [True, False])
def test_drawn_heightmap_round_trips_as_course_json(tmp_path: Path, doors: bool) -> None:
    path = write_image(tmp_path / "floor.pgm", hospital_image(doors=doors))
    original = read_map(path)
    assert len(original.doors) == (2 if doors else 0)
    text = vector_map_to_json(original)
    rebuilt = parse_vector_map(text, source="map.json")
    assert_same_map(original, rebuilt)
    assert vector_map_to_json(rebuilt) == text, "writing is stable"


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenario_rebuilds_from_its_attachments(path: Path) -> None:
    scenario = read_scenario(path)
    attachments = {
        "map.json": vector_map_to_json(scenario.map),
        "scenario.json": scenario_to_json(scenario, "map.json", "waypoints.json"),
    }
    if scenario.waypoints is not None:
        attachments["waypoints.json"] = waypoints_to_json(scenario.waypoints, "map.json")
    # On a machine that has nothing but the attachments:
    d = json.loads(attachments["scenario.json"])
    assert d["map"] == "map.json"
    vector_map = parse_vector_map(attachments[d["map"]], source="map.json")
    waypoints = None
    if "waypoints" in d:
        waypoints = parse_waypoints(attachments[d["waypoints"]], source="waypoints.json")
    rebuilt = scenario_from_dict(d, vector_map, waypoints, source="scenario.json")
    assert_same_scenario(scenario, rebuilt)
    again = scenario_to_json(rebuilt, "map.json", "waypoints.json")
    assert again == attachments["scenario.json"]


def full_scenario(
    vector_map: VectorMap, mission: MissionKind, odometry: OdometryMode, no_return: NoReturnMode
) -> Scenario:
    return Scenario(
        name="everything",
        map=vector_map,
        mission=mission,
        start=Pose2(1.5, 1.25, -2.5),
        start_region=np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]),
        waypoints=WaypointGraph(np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5]]), np.array([[0, 1]])),
        finish_line=np.array([[0.1, 0.2], [0.3, 0.4]]),
        cabinet_order=(0, 1, 0),
        static_objects=(StaticObject(np.array([1.0, 1.1]), 0.3, 0.4, 0.5),),
        moving_objects=(
            MovingObject(0.2, 0.4, 1.5, True, 0.5, Pose2(1.0, 1.0, 0.0), Pose2(2.0, 1.0, 0.1)),
            MovingObject(1.0, 0.5, 2.0, False, 0.6, Pose2(0.7, 1.0, 0.0), Pose2(0.7, 2.0, 0.0)),
        ),
        door_open=(),
        odometry=odometry,
        no_return=no_return,
        loop_hz=30.0,
        time_limit_s=123.5,
        seed=987654321,
        description="all options set",
        stack="escape-g6",
        params=(("control.max_speed", "0.4"), ("perception.min_gap_size", "0.5")),
    )


@pytest.mark.parametrize("mission", list(MissionKind))
@pytest.mark.parametrize("odometry", list(OdometryMode))
@pytest.mark.parametrize("no_return", list(NoReturnMode))
def test_every_option_round_trips(
    mission: MissionKind, odometry: OdometryMode, no_return: NoReturnMode
) -> None:
    vector_map = read_map(MAPS / "hospital2019.json")
    scenario = full_scenario(vector_map, mission, odometry, no_return)
    d = json.loads(json.dumps(scenario_to_dict(scenario, "map.json", "w.json")))
    rebuilt = scenario_from_dict(d, vector_map, scenario.waypoints)
    assert_same_scenario(scenario, rebuilt)


def test_numeric_params_become_strings() -> None:
    vector_map = read_map(MAPS / "hospital2019.json")
    d: dict[str, object] = {
        "map": "m.json",
        "mission": "drive",
        "start": [3.5, 1.0, 0.0],
        "params": {"a.b": 0.25, "c": True, "d.e": "x"},
    }
    scenario = scenario_from_dict(d, vector_map)
    assert scenario.params == (("a.b", "0.25"), ("c", "true"), ("d.e", "x"))


def test_waypoint_links_listed_by_one_end_are_symmetrised() -> None:
    text = json.dumps(
        {
            "waypoints": [
                {"x": 0, "y": 0, "neighbours": [1, 2]},
                {"x": 1, "y": 0, "neighbours": []},
                {"x": 0, "y": 1, "neighbours": [0]},
            ]
        }
    )
    graph = parse_waypoints(text)
    assert graph.links.tolist() == [[0, 1], [0, 2]]
    assert graph.neighbours(1) == (0,)
    rebuilt = parse_waypoints(waypoints_to_json(graph))
    assert np.array_equal(rebuilt.links, graph.links)
    listed = json.loads(waypoints_to_json(graph))["waypoints"]
    assert [w["neighbours"] for w in listed] == [[1, 2], [0], [0]]
