"""Fuzz of the map, waypoint-graph, scenario and heightmap readers: a bundled document with one
value anywhere in it replaced by random JSON (huge, tiny and non-finite numbers, wrong types,
unicode keys, random strings), a key deleted or a key added. The reader either returns a valid
record or raises :class:`MapError` with one line that names the file; never another exception.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pico_stack.errors import MapError
from pico_stack.maps import (
    Scenario,
    VectorMap,
    parse_heightmap,
    parse_vector_map,
    parse_waypoints,
    read_map,
    read_waypoints,
    scenario_from_dict,
)
from pico_stack.maps._doc import MAX_COORDINATE_M, Doc
from pico_stack.maps.scenario_json import LOOP_HZ_RANGE, MAX_TIME_LIMIT_S

MAPS = Path(__file__).resolve().parents[3] / "maps"
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SPECIAL_NUMBERS = [
    0,
    -0.0,
    -1,
    0.5,
    1e-300,
    5e-324,
    1e300,
    1e308,
    -1e308,
    math.nan,
    math.inf,
    -math.inf,
    MAX_COORDINATE_M,
    2**53 + 1,
    2**63,
    2**64,
    10**30,
    10**400,
]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.sampled_from(SPECIAL_NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["0", "²", "٣", "1_0", "escape", "hospital", "exact", "[x, y, theta]", "\n"]),
)
json_values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=10,
)
keys = st.one_of(st.text(max_size=8), st.sampled_from(["cabinet", "_comment", "²", "a\nb", ""]))


def mutate(data: st.DataObject, doc: Any) -> Any:
    """``doc`` with one random change somewhere in it (``data`` draws the choices)."""
    out = copy.deepcopy(doc)
    parent: Any = None
    key: Any = None
    node = out
    depth = data.draw(st.integers(0, 6))
    while isinstance(node, dict | list) and node and depth > 0:
        depth -= 1
        key = data.draw(
            st.sampled_from(sorted(node) if isinstance(node, dict) else range(len(node)))
        )
        parent, node = node, node[key]
    action = data.draw(st.sampled_from(["replace", "delete", "add"]))
    if action == "add" and isinstance(node, dict):
        node[data.draw(keys)] = data.draw(json_values)
    elif action == "add" and isinstance(node, list):
        node.insert(data.draw(st.integers(0, len(node))), data.draw(json_values))
    elif action == "delete" and parent is not None:
        del parent[key]
    elif parent is not None:
        parent[key] = data.draw(json_values)
    else:
        out = data.draw(json_values)
    return out


def load(name: str) -> Any:
    return json.loads((MAPS / name).read_text())


def assert_map_error(err: MapError, source: str) -> None:
    message = str(err)
    assert message.startswith(f"{source}: "), message
    assert "\n" not in message, message
    assert "\r" not in message, message


def assert_valid_map(vector_map: VectorMap) -> None:
    assert np.isfinite(vector_map.points).all()
    assert np.abs(vector_map.points).max() < MAX_COORDINATE_M
    assert vector_map.walls.shape[0] >= 1
    xmin, ymin, xmax, ymax = vector_map.bounds()
    assert all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax))


def read_text_and_dict(text: str, doc: Any, source: str) -> None:
    """Parse ``text`` and, as a second way in, build from the decoded ``doc`` (which may hold
    numbers JSON text cannot)."""
    for from_text in (True, False):
        try:
            assert_valid_map(
                parse_vector_map(text, source) if from_text else _map_from(doc, source)
            )
        except MapError as err:
            assert_map_error(err, source)


def _map_from(doc: Any, source: str) -> VectorMap:
    from pico_stack.maps import vector_map_from_dict

    return vector_map_from_dict(Doc(source).obj(doc, ""), source)


@FUZZ
@given(st.data(), st.sampled_from(["escape_noisy.json", "hospital2020.json", "hospital2019.json"]))
def test_fuzzed_maps_read_or_fail_in_one_line(data: st.DataObject, name: str) -> None:
    doc = mutate(data, load(name))
    read_text_and_dict(json.dumps(doc), doc, f"maps/{name}")


@FUZZ
@given(st.data())
def test_fuzzed_waypoint_graphs_read_or_fail_in_one_line(data: st.DataObject) -> None:
    doc = mutate(data, load("hospital2020.waypoints.json"))
    source = "maps/hospital2020.waypoints.json"
    try:
        graph = parse_waypoints(json.dumps(doc), source)
    except MapError as err:
        assert_map_error(err, source)
    else:
        assert np.isfinite(graph.positions).all()


def assert_valid_scenario(scenario: Scenario) -> None:
    lo, hi = LOOP_HZ_RANGE
    assert lo <= scenario.loop_hz <= hi
    assert 0 < scenario.time_limit_s <= MAX_TIME_LIMIT_S
    assert 0 <= scenario.seed < 2**64
    if scenario.start is not None:
        assert all(math.isfinite(v) for v in (scenario.start.x, scenario.start.y, scenario.start.a))
    for obj in scenario.moving_objects:
        assert 0 < obj.velocity_mps < math.inf
        assert 0 < obj.length_m < MAX_COORDINATE_M


SCENARIOS = {
    "escape_corner.scenario.json": ("escape_corner.json", None),
    "hospital2020.scenario.json": ("hospital2020.json", "hospital2020.waypoints.json"),
}


@FUZZ
@given(st.data(), st.sampled_from(sorted(SCENARIOS)))
def test_fuzzed_scenarios_read_or_fail_in_one_line(data: st.DataObject, name: str) -> None:
    map_name, graph_name = SCENARIOS[name]
    vector_map = read_map(MAPS / map_name)
    graph = read_waypoints(MAPS / graph_name) if graph_name else None
    doc = mutate(data, load(name))
    source = f"maps/{name}"
    for text_first in (True, False):
        try:
            d = Doc(source).parse(json.dumps(doc)) if text_first else Doc(source).obj(doc, "")
            assert_valid_scenario(scenario_from_dict(d, vector_map, graph, source))
        except MapError as err:
            assert_map_error(err, source)


@FUZZ
@given(
    st.sampled_from([b"P5", b"P2", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"BM", b""]),
    st.binary(max_size=64),
    st.integers(0, 70_000),
    st.integers(0, 70_000),
)
def test_fuzzed_heightmaps_read_or_fail_in_one_line(
    magic: bytes, tail: bytes, cols: int, rows: int
) -> None:
    if magic.startswith(b"P"):
        data = magic + f"\n{cols} {rows}\n255\n".encode() + tail
    elif magic.startswith(b"\x89PNG"):
        data = magic + cols.to_bytes(4, "big") + rows.to_bytes(4, "big") + tail
    elif magic == b"BM":
        data = magic + bytes(16) + cols.to_bytes(4, "little") + rows.to_bytes(4, "little") + tail
    else:
        data = tail
    try:
        assert_valid_map(parse_heightmap(data, source="fuzz.pgm"))
    except MapError as err:
        assert_map_error(err, "fuzz.pgm")
