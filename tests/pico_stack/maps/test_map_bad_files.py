"""Every kind of bad map, waypoint or scenario file gives one :class:`MapError` line that names the
file and the field, never a traceback or a bare ``KeyError``."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from pico_stack.errors import MapError
from pico_stack.maps import (
    read_any,
    read_map,
    read_scenario,
    read_vector_map,
    read_waypoints,
    vector_map_from_dict,
)
from pico_stack.maps.heightmap import MAX_HEIGHTMAP_PIXELS


def square_map() -> dict[str, Any]:
    """A 4 × 4 m room, one cabinet, one door, one start area."""
    pts = [(0, 0), (4, 0), (4, 4), (0, 4), (1, 1), (1.4, 1), (1.4, 1.4), (1, 1.4)]
    pts += [(2, 3.9), (2.8, 3.9), (2.8, 4.0), (2, 4.0), (2, 2), (3, 2), (3, 3), (2, 3)]
    return {
        "points": [{"x": x, "y": y} for x, y in pts],
        "walls": [[0, 1], [1, 2], [2, 3], [3, 0]],
        "cabinets": [[[4, 5], [5, 6], [6, 7], [7, 4]]],
        "doors": [[[8, 9], [9, 10], [10, 11], [11, 8]]],
        "start_area": [[[12, 13], [13, 14], [14, 15], [15, 12]]],
    }


def square_graph() -> dict[str, Any]:
    return {
        "waypoints": [
            {"id": 0, "x": 1.2, "y": 1.8, "neighbours": [1, 2]},
            {"id": 1, "x": 3.0, "y": 1.0, "neighbours": [2]},
            {"id": 2, "x": 3.0, "y": 3.0, "neighbours": []},
        ],
        "cabinets": [{"cabinet": 0, "waypoint": 0, "heading_rad": -1.5707963267948966}],
    }


def square_scenario() -> dict[str, Any]:
    return {
        "map": "room.json",
        "waypoints": "room.waypoints.json",
        "mission": "hospital",
        "cabinet_order": [0],
        "moving_objects": [
            {
                "length": 0.2,
                "width": 0.4,
                "trigger_radius": 1.0,
                "repeat": True,
                "velocity": 0.5,
                "init_pose": [1.0, 3.0, 0.0],
                "final_pose": [3.0, 3.0, 0.0],
            }
        ],
        "door_open": {"0": False},
    }


def with_text(base: dict[str, Any], old: str, number: str) -> str:
    """``base`` as JSON text with its first ``old`` (``'"x": 4'``) given the literal ``number``."""
    key = old.split(":", maxsplit=1)[0]
    return json.dumps(base).replace(old, f"{key}: {number}", 1)


def edit(base: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """``base`` with the value at ``path`` (``a.b.0``) replaced, or deleted when ``value`` is
    ``DELETE``."""
    out = copy.deepcopy(base)
    *parents, last = path.split(".")
    node: Any = out
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    k: Any = int(last) if isinstance(node, list) else last
    if value is DELETE:
        del node[k]
    else:
        node[k] = value
    return out


DELETE = object()

# (id, edited document, field named in the message, text in the message)
MAP_CASES: list[tuple[str, dict[str, Any] | str, str, str]] = [
    ("no points", edit(square_map(), "points", DELETE), "points", "missing"),
    ("no walls", edit(square_map(), "walls", DELETE), "walls", "missing"),
    ("empty walls", edit(square_map(), "walls", []), "walls", "empty"),
    ("points not a list", edit(square_map(), "points", {"x": 1}), "points", "expected a list"),
    ("point not an object", edit(square_map(), "points.2", [4, 4]), "points[2]", "object"),
    ("point without y", edit(square_map(), "points.2.y", DELETE), "points[2].y", "missing"),
    ("string coordinate", edit(square_map(), "points.1.x", "4"), "points[1].x", "number"),
    ("bool coordinate", edit(square_map(), "points.1.x", True), "points[1].x", "number"),
    ("wall index too big", edit(square_map(), "walls.3.1", 57), "walls[3][1]", "57 out of range"),
    ("negative index", edit(square_map(), "walls.0.0", -1), "walls[0][0]", "out of range"),
    ("float index", edit(square_map(), "walls.0.0", 0.5), "walls[0][0]", "integer"),
    ("wall of three", edit(square_map(), "walls.1", [1, 2, 3]), "walls[1]", "pair"),
    ("zero-length wall", edit(square_map(), "walls.1", [1, 1]), "walls[1]", "zero-length"),
    ("cabinet of two", edit(square_map(), "cabinets.0", [[4, 5], [5, 4]]), "cabinets[0]", "3"),
    (
        "open cabinet",
        edit(square_map(), "cabinets.0", [[4, 5], [5, 6], [6, 7], [7, 5]]),
        "cabinets[0]",
        "not a closed ring",
    ),
    (
        "cabinet index out of range",
        edit(square_map(), "cabinets.0.2.1", 99),
        "cabinets[0][2][1]",
        "out of range (16 points)",
    ),
    (
        "self-intersecting cabinet",
        edit(square_map(), "cabinets.0", [[4, 5], [5, 7], [7, 6], [6, 4]]),
        "cabinets[0]",
        "self-intersecting",
    ),
    (
        "two loops in one start area",
        edit(
            square_map(),
            "start_area.0",
            [[12, 13], [13, 14], [14, 12], [4, 5], [5, 6], [6, 4]],
        ),
        "start_area[0]",
        "another loop",
    ),
    ("door of two", edit(square_map(), "doors.0", [[8, 9], [9, 10]]), "doors[0]", "got 2"),
    ("door states count", edit(square_map(), "door_states", []), "door_states", "0 entries"),
    (
        "door slide",
        edit(square_map(), "door_states", [{"slide": 2}]),
        "door_states[0].slide",
        "1 or -1",
    ),
    (
        "door state key",
        edit(square_map(), "door_states", [{"opened": True}]),
        "door_states[0].opened",
        "unknown key",
    ),
    (
        "door box elsewhere",
        edit(
            square_map(),
            "door_states",
            [{"box": {"center": [0, 0], "heading_rad": 0, "length_m": 0.8, "thickness_m": 0.1}}],
        ),
        "door_states[0].box.center",
        "does not match",
    ),
    ("name not a string", edit(square_map(), "name", 3), "name", "string"),
    ("not JSON", "{walls: [}", "", "invalid JSON at line 1"),
    ("not an object", "[1, 2]", "", "expected an object"),
    ("NaN", with_text(square_map(), '"x": 4', "NaN"), "points[1].x", "must be finite, got nan"),
    ("Infinity", with_text(square_map(), '"y": 4', "Infinity"), "points[2].y", "must be finite"),
    ("1e400", with_text(square_map(), '"x": 4', "1e400"), "points[1].x", "must be finite, got inf"),
    ("101 digits", with_text(square_map(), '"x": 4', "1" * 101), "", "integer of 101 digits"),
    ("5000 digits", with_text(square_map(), '"x": 4', "1" * 5000), "", "integer of 5000 digits"),
    ("far point", edit(square_map(), "points.1.x", 1e308), "points[1].x", "within ±1e+06 m"),
    ("unknown key", edit(square_map(), "cabinet", []), "cabinet", "unknown key (known: cabinets"),
    ("unicode key", edit(square_map(), "wälls", []), "wälls", "unknown key"),
    ("control key", edit(square_map(), "a\nb", 1), '["a\\nb"]', "unknown key"),
    (
        "door box too long",
        edit(
            square_map(),
            "door_states",
            [{"box": {"center": [2.4, 3.95], "heading_rad": 0, "length_m": 1e9, "thickness_m": 1}}],
        ),
        "door_states[0].box.length_m",
        "below 1e+06 m",
    ),
]

GRAPH_CASES: list[tuple[str, dict[str, Any] | str, str, str]] = [
    ("no waypoints", edit(square_graph(), "waypoints", DELETE), "waypoints", "missing"),
    ("empty", edit(square_graph(), "waypoints", []), "waypoints", "empty"),
    (
        "neighbour out of range",
        edit(square_graph(), "waypoints.1.neighbours", [7]),
        "waypoints[1].neighbours[0]",
        "waypoint index 7 out of range (3 waypoints)",
    ),
    (
        "self link",
        edit(square_graph(), "waypoints.1.neighbours", [1]),
        "waypoints[1].neighbours[0]",
        "lists itself",
    ),
    (
        "twice",
        edit(square_graph(), "waypoints.0.neighbours", [1, 1]),
        "waypoints[0].neighbours[1]",
        "listed twice",
    ),
    ("wrong id", edit(square_graph(), "waypoints.2.id", 5), "waypoints[2].id", "expected 2"),
    ("no x", edit(square_graph(), "waypoints.0.x", DELETE), "waypoints[0].x", "missing"),
    (
        "cabinet waypoint out of range",
        edit(square_graph(), "cabinets.0.waypoint", 3),
        "cabinets[0].waypoint",
        "out of range",
    ),
    (
        "cabinet index gap",
        edit(square_graph(), "cabinets.0.cabinet", 1),
        "cabinets[0].cabinet",
        "out of range",
    ),
    ("unknown key", edit(square_graph(), "links", []), "links", "unknown key"),
]

SCENARIO_CASES: list[tuple[str, dict[str, Any] | str, str, str]] = [
    ("no map", edit(square_scenario(), "map", DELETE), "map", "missing"),
    ("missing map file", edit(square_scenario(), "map", "nope.json"), "map", "no such file"),
    ("no mission", edit(square_scenario(), "mission", DELETE), "mission", "missing"),
    ("bad mission", edit(square_scenario(), "mission", "fly"), "mission", "'fly'"),
    ("typo key", edit(square_scenario(), "time_limit", 3), "time_limit", "unknown key"),
    ("zero loop", edit(square_scenario(), "loop_hz", 0), "loop_hz", "> 0"),
    ("fast loop", edit(square_scenario(), "loop_hz", 1e300), "loop_hz", "between 0.1 and 1000"),
    ("slow loop", edit(square_scenario(), "loop_hz", 1e-300), "loop_hz", "between 0.1 and 1000"),
    ("long limit", edit(square_scenario(), "time_limit_s", 1e308), "time_limit_s", "at most 86400"),
    ("negative seed", edit(square_scenario(), "seed", -1), "seed", ">= 0"),
    ("huge seed", edit(square_scenario(), "seed", 2**64), "seed", "below 2**64"),
    ("float seed", edit(square_scenario(), "seed", 1e300), "seed", "below 2**64"),
    (
        "seed digits",
        with_text(square_scenario(), '"map": "room.json"', '"room.json", "seed": ' + "9" * 4400),
        "",
        "integer of 4400 digits",
    ),
    (
        "NaN start",
        with_text(square_scenario(), '"mission": "hospital"', '"hospital", "start": [NaN, 1, 0]'),
        "start[0]",
        "must be finite",
    ),
    ("far start", edit(square_scenario(), "start", [1e300, 1, 0]), "start[0]", "within ±1e+06 m"),
    (
        "NaN heading",
        with_text(square_scenario(), '"mission": "hospital"', '"hospital", "start": [1, 1, NaN]'),
        "start[2]",
        "must be finite",
    ),
    (
        "huge object",
        edit(square_scenario(), "moving_objects.0.length", 1e300),
        "moving_objects[0].length",
        "below 1e+06 m",
    ),
    (
        "fast object",
        edit(square_scenario(), "moving_objects.0.velocity", 1e300),
        "moving_objects[0].velocity",
        "at most 100 m/s",
    ),
    ("odometry", edit(square_scenario(), "odometry", "noisy"), "odometry", "exact, uncertain"),
    ("cabinet", edit(square_scenario(), "cabinet_order", [0, 4]), "cabinet_order[1]", "range"),
    ("no cabinets", edit(square_scenario(), "cabinet_order", []), "cabinet_order", "empty"),
    (
        "escape without finish",
        edit(square_scenario(), "mission", "escape"),
        "finish_line",
        "missing",
    ),
    ("start of two", edit(square_scenario(), "start", [1, 2]), "start", "[x, y, theta]"),
    ("start outside", edit(square_scenario(), "start", [9, 2, 0]), "start", "outside the map"),
    ("door key", edit(square_scenario(), "door_open", {"front": True}), "door_open.front", "index"),
    ("superscript door", edit(square_scenario(), "door_open", {"²": True}), "door_open.²", "index"),
    ("arabic door", edit(square_scenario(), "door_open", {"٣": True}), "door_open.٣", "index"),
    (
        "underscore door",
        edit(square_scenario(), "door_open", {"1_0": True}),
        "door_open.1_0",
        "index",
    ),
    (
        "long door",
        edit(square_scenario(), "door_open", {"9" * 5000: True}),
        'door_open["' + "9" * 40 + '…"]',
        "index",
    ),
    ("door index", edit(square_scenario(), "door_open", {"3": True}), "door_open.3", "range"),
    ("door value", edit(square_scenario(), "door_open", {"0": "yes"}), "door_open.0", "true"),
    (
        "moving object key",
        edit(square_scenario(), "moving_objects.0.speed", 1.0),
        "moving_objects[0].speed",
        "unknown key",
    ),
    (
        "moving object missing",
        edit(square_scenario(), "moving_objects.0.velocity", DELETE),
        "moving_objects[0].velocity",
        "missing",
    ),
    (
        "moving object pose",
        edit(square_scenario(), "moving_objects.0.init_pose", [1, "a", 0]),
        "moving_objects[0].init_pose[1]",
        "number",
    ),
    ("params key", edit(square_scenario(), "params", {"a..b": "1"}), "params.a..b", "dotted"),
    ("params value", edit(square_scenario(), "params", {"a.b": [1]}), "params.a.b", "number"),
    (
        "start region",
        edit(square_scenario(), "start_region", [[1, 1], [2, 2]]),
        "start_region",
        "3 corners",
    ),
    (
        "static object",
        edit(square_scenario(), "static_objects", [{"pose": [1, 1, 0], "length": 0, "width": 1}]),
        "static_objects[0].length",
        "> 0",
    ),
]


def write(tmp_path: Path, name: str, doc: dict[str, Any] | str) -> Path:
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def assert_one_line(err: MapError, path: Path, where: str, text: str) -> None:
    message = str(err)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    if where:
        assert f": {where}: " in message, message
    assert text in message, message


def test_the_valid_documents_load(tmp_path: Path) -> None:
    write(tmp_path, "room.json", square_map())
    write(tmp_path, "room.waypoints.json", square_graph())
    scenario = read_scenario(write(tmp_path, "room.scenario.json", square_scenario()))
    assert scenario.map.cabinets[0].front.tolist() == [[1, 1], [1.4, 1]]
    assert scenario.waypoints is not None
    assert scenario.waypoints.neighbours(2) == (0, 1), "links are symmetrised"
    assert scenario.door_open == ((0, False),)


@pytest.mark.parametrize(("case", "doc", "where", "text"), MAP_CASES, ids=[c[0] for c in MAP_CASES])
def test_bad_maps(
    tmp_path: Path, case: str, doc: dict[str, Any] | str, where: str, text: str
) -> None:
    path = write(tmp_path, "bad.json", doc)
    for reader in (read_vector_map, read_map, read_any):
        with pytest.raises(MapError) as info:
            reader(path)
        assert_one_line(info.value, path, where, text)


@pytest.mark.parametrize(
    ("case", "doc", "where", "text"), GRAPH_CASES, ids=[c[0] for c in GRAPH_CASES]
)
def test_bad_waypoint_graphs(
    tmp_path: Path, case: str, doc: dict[str, Any] | str, where: str, text: str
) -> None:
    path = write(tmp_path, "bad.waypoints.json", doc)
    with pytest.raises(MapError) as info:
        read_waypoints(path)
    assert_one_line(info.value, path, where, text)


@pytest.mark.parametrize(
    ("case", "doc", "where", "text"), SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES]
)
def test_bad_scenarios(
    tmp_path: Path, case: str, doc: dict[str, Any] | str, where: str, text: str
) -> None:
    write(tmp_path, "room.json", square_map())
    write(tmp_path, "room.waypoints.json", square_graph())
    path = write(tmp_path, "bad.scenario.json", doc)
    with pytest.raises(MapError) as info:
        read_scenario(path)
    assert_one_line(info.value, path, where, text)


def test_an_error_in_the_referenced_map_names_the_map(tmp_path: Path) -> None:
    map_path = write(tmp_path, "room.json", edit(square_map(), "walls.3.1", 57))
    write(tmp_path, "room.waypoints.json", square_graph())
    with pytest.raises(MapError) as info:
        read_scenario(write(tmp_path, "s.scenario.json", square_scenario()))
    assert_one_line(info.value, map_path, "walls[3][1]", "point index 57 out of range (16 points)")


def test_graph_and_map_must_agree_on_cabinets(tmp_path: Path) -> None:
    write(tmp_path, "room.json", edit(square_map(), "cabinets", []))
    write(tmp_path, "room.waypoints.json", square_graph())
    path = write(tmp_path, "s.scenario.json", edit(square_scenario(), "cabinet_order", [0]))
    with pytest.raises(MapError) as info:
        read_scenario(path)
    assert_one_line(info.value, path, "cabinet_order[0]", "out of range (0 cabinets)")


def test_unreadable_files(tmp_path: Path) -> None:
    missing = tmp_path / "missing.json"
    with pytest.raises(MapError, match=r"missing\.json: no such file"):
        read_any(missing)
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(MapError, match="not UTF-8"):
        read_any(binary)
    image = tmp_path / "broken.png"
    image.write_bytes(b"not a png")
    with pytest.raises(MapError, match=r"broken\.png: not an image"):
        read_map(image)
    unknown = write(tmp_path, "what.json", {"hello": 1})
    with pytest.raises(MapError, match="not a map, waypoint graph or scenario"):
        read_any(unknown)


def test_a_map_given_as_scenario_says_so(tmp_path: Path) -> None:
    path = write(tmp_path, "room.json", square_map())
    with pytest.raises(MapError, match=r"room\.json: is a map, not a scenario"):
        read_scenario(path)


def test_an_integer_beyond_a_float_from_a_dict() -> None:
    # JSON text cannot carry it (integers are limited to 100 digits); a dict built in code can.
    with pytest.raises(MapError) as info:
        vector_map_from_dict(edit(square_map(), "points.1.x", 10**400), source="room.json")
    assert str(info.value) == (
        "room.json: points[1].x: must be finite, got an integer too large for a number"
    )


def test_comment_keys_are_allowed_in_a_strict_map(tmp_path: Path) -> None:
    vector_map = read_map(write(tmp_path, "room.json", edit(square_map(), "_comment", "drawn")))
    assert vector_map.walls.shape == (4, 2)


def test_a_folder_is_a_folder(tmp_path: Path) -> None:
    folder = tmp_path / "room.json"
    folder.mkdir()
    for reader in (read_map, read_any, read_scenario):
        with pytest.raises(MapError) as info:
            reader(folder)
        assert str(info.value) == f"{folder}: is a folder, not a file"
    path = write(tmp_path, "s.scenario.json", edit(square_scenario(), "waypoints", DELETE))
    with pytest.raises(MapError) as info:
        read_scenario(path)
    assert_one_line(info.value, path, "map", f"{folder} is a folder, not a file")


def _pgm_header(cols: int, rows: int) -> bytes:
    return f"P5\n# drawn\n{cols} {rows}\n255\n".encode()


def _png(cols: int, rows: int) -> bytes:
    import cv2
    import numpy as np

    ok, buf = cv2.imencode(".png", np.full((rows, cols), 255, dtype=np.uint8))
    assert ok
    return bytes(buf.tobytes())


@pytest.mark.parametrize(
    ("name", "data", "text"),
    [
        ("empty.pgm", b"", "empty file (0 bytes)"),
        ("zero.pgm", _pgm_header(0, 0), "empty image (0 × 0 pixels)"),
        ("giant.pgm", _pgm_header(100_000, 100_000), "100000 × 100000 pixels is more than"),
        ("wide.pgm", _pgm_header(MAX_HEIGHTMAP_PIXELS + 1, 1), "is more than a heightmap may have"),
        (
            "giant.png",
            _png(4, 4)[:16] + (60_000).to_bytes(4, "big") * 2 + _png(4, 4)[24:],
            "60000 × 60000 pixels",
        ),
        ("truncated.png", _png(4, 4)[:40], "not an image OpenCV can decode"),
    ],
)
def test_empty_and_giant_heightmaps_are_refused(
    tmp_path: Path, name: str, data: bytes, text: str
) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(MapError) as info:
        read_map(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert "\n" not in message
    assert text in message


def l_room() -> dict[str, Any]:
    """An L-shaped room: the 4 × 4 m square without its top-right 2 × 2 m quarter."""
    pts = [(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)]
    return {
        "points": [{"x": x, "y": y} for x, y in pts],
        "walls": [[k, (k + 1) % len(pts)] for k in range(len(pts))],
    }


def l_scenario(start: list[float] | None) -> dict[str, Any]:
    return {"map": "l.json", "mission": "drive", "start": start}


def test_a_start_in_the_bounds_but_outside_the_walls_is_outside(tmp_path: Path) -> None:
    write(tmp_path, "l.json", l_room())
    assert read_scenario(write(tmp_path, "in.scenario.json", l_scenario([1, 3, 0]))).start
    path = write(tmp_path, "out.scenario.json", l_scenario([3.5, 3.5, 0]))
    with pytest.raises(MapError) as info:
        read_scenario(path)
    assert_one_line(info.value, path, "start", "(3.5, 3.5) lies outside the walls of map 'l'")


def test_a_start_override_gets_the_checks_of_the_start(tmp_path: Path) -> None:
    write(tmp_path, "l.json", l_room())
    path = write(tmp_path, "none.scenario.json", l_scenario(None))
    with pytest.raises(MapError, match="start: missing"):
        read_scenario(path)
    # A scenario without a start (and no start area) runs with the option's start.
    scenario = read_scenario(path, start=(1.0, 1.0, 7.0))
    assert scenario.start is not None
    assert (scenario.start.x, scenario.start.y) == (1.0, 1.0)
    assert -3.15 < scenario.start.a < 3.15
    nan = float("nan")
    cases = [
        ((nan, nan, nan), "--start[0]", "must be finite, got nan"),
        ((1.0, float("inf"), 0.0), "--start[1]", "must be finite, got inf"),
        ((1.0, 1.0, nan), "--start[2]", "must be finite"),
        ((9.0, 1.0, 0.0), "--start", "outside the map"),
        ((3.5, 3.5, 0.0), "--start", "outside the walls"),
    ]
    for start, where, text in cases:
        with pytest.raises(MapError) as info:
            read_scenario(path, start=start)
        assert_one_line(info.value, path, where, text)


def test_a_map_override_is_validated_with_the_scenario(tmp_path: Path) -> None:
    write(tmp_path, "l.json", l_room())
    small = write(tmp_path, "small.json", edit(l_room(), "points.1.x", 1.5))
    path = write(tmp_path, "s.scenario.json", l_scenario([3, 1, 0]))
    assert read_scenario(path).map.name == "l"
    with pytest.raises(MapError) as info:
        read_scenario(path, map_path=small)
    assert_one_line(info.value, path, "start", "outside the walls of map 'small'")


def star(corners: int, seed: int = 0) -> list[tuple[float, float]]:
    """A simple star-shaped polygon of ``corners`` corners around (5, 5), radii 1-4 m."""
    import numpy as np

    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0, 2 * np.pi, corners))
    radius = rng.uniform(1, 4, corners)
    return [(5 + r * np.cos(a), 5 + r * np.sin(a)) for a, r in zip(angle, radius, strict=True)]


def test_a_start_area_of_1000_corners_is_validated(tmp_path: Path) -> None:
    room = [(0, 0), (10, 0), (10, 10), (0, 10)]
    corners = star(1000)
    points = room + corners
    ring = [[4 + k, 4 + (k + 1) % 1000] for k in range(1000)]
    doc: dict[str, Any] = {
        "points": [{"x": float(x), "y": float(y)} for x, y in points],
        "walls": [[k, (k + 1) % 4] for k in range(4)],
        "start_area": [ring],
    }
    assert read_map(write(tmp_path, "star.json", doc)).start_areas[0].shape == (1000, 2)
    # Swapping two corners far apart makes the ring cross itself; the first crossing is named.
    crossed = copy.deepcopy(doc)
    crossed["points"][4 + 100], crossed["points"][4 + 600] = (
        doc["points"][4 + 600],
        doc["points"][4 + 100],
    )
    path = write(tmp_path, "crossed.json", crossed)
    with pytest.raises(MapError) as info:
        read_map(path)
    assert_one_line(info.value, path, "start_area[0]", "polygon is self-intersecting (edges ")
