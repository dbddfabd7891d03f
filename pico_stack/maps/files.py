"""Reading map files by kind: a map (course JSON or heightmap image), a scenario with the map and
waypoint graph it names, or any of them recognised from its content.

The only I/O is reading the files named; everything returned is a validated record.
"""

from __future__ import annotations

import os
from pathlib import Path

from pico_stack.errors import MapError
from pico_stack.maps._doc import Doc, PathLike, read_bytes
from pico_stack.maps.heightmap import parse_heightmap
from pico_stack.maps.model import Scenario, VectorMap, WaypointGraph
from pico_stack.maps.scenario_json import scenario_from_dict
from pico_stack.maps.vector_json import vector_map_from_dict
from pico_stack.maps.waypoints_json import waypoints_from_dict

__all__ = ["IMAGE_SUFFIXES", "MapFile", "read_any", "read_map", "read_scenario"]

#: File name suffixes read as heightmap images; everything else is read as JSON.
IMAGE_SUFFIXES = (".pgm", ".png", ".pnm", ".ppm", ".bmp")

MapFile = VectorMap | WaypointGraph | Scenario


def _is_image(path: PathLike) -> bool:
    return Path(path).suffix.lower() in IMAGE_SUFFIXES


def read_map(path: PathLike) -> VectorMap:
    """Read a vector map: a heightmap image by its suffix, course JSON otherwise."""
    data = read_bytes(path)
    if _is_image(path):
        return parse_heightmap(data, source=str(path))
    return vector_map_from_dict(Doc(str(path)).parse(data), source=str(path))


def read_scenario(
    path: PathLike,
    *,
    map_path: PathLike | None = None,
    start: tuple[float, float, float] | None = None,
) -> Scenario:
    """Read a scenario JSON file and the map (and waypoint graph) it names, relative to it.

    ``map_path`` replaces the map it names and ``start`` ``(x, y, theta)`` its start pose; the
    scenario is validated against them as if the file said so (``pico record --map/--start``)."""
    source = str(path)
    doc = Doc(source)
    return _scenario(doc, doc.parse(read_bytes(path)), Path(path), map_path, start)


def _existing(doc: Doc, key: str, target: Path) -> Path:
    if target.is_dir():
        doc.fail(key, f"{os.fspath(target)} is a folder, not a file")
    if not target.is_file():
        doc.fail(key, f"no such file {os.fspath(target)}")
    return target


def _scenario(
    doc: Doc,
    d: dict[str, object],
    path: Path,
    map_override: PathLike | None = None,
    start: tuple[float, float, float] | None = None,
) -> Scenario:
    if "map" not in d and ("walls" in d or isinstance(d.get("waypoints"), list)):
        kind = "map" if "walls" in d else "waypoint graph"
        doc.fail("", f"is a {kind}, not a scenario (scenarios are the *.scenario.json files)")
    map_path = path.parent / doc.string(doc.require(d, "map", ""), "map")
    if map_override is None:
        vector_map = read_map(_existing(doc, "map", map_path))
    else:
        vector_map = read_map(map_override)
    waypoints = None
    if "waypoints" in d:
        wp_path = _existing(doc, "waypoints", path.parent / doc.string(d["waypoints"], "waypoints"))
        wp_source = str(wp_path)
        waypoints = waypoints_from_dict(Doc(wp_source).parse(read_bytes(wp_path)), wp_source)
    return scenario_from_dict(d, vector_map, waypoints, source=doc.source, start=start)


def read_any(path: PathLike) -> MapFile:
    """Read a map, waypoint graph or scenario file, recognised by suffix and top-level keys:
    ``points`` → vector map, ``waypoints`` without ``mission`` → waypoint graph, ``mission`` →
    scenario."""
    if _is_image(path):
        return read_map(path)
    source = str(path)
    doc = Doc(source)
    d = doc.parse(read_bytes(path))
    if "mission" in d:
        return _scenario(doc, d, Path(path))
    if "points" in d or "walls" in d:
        return vector_map_from_dict(d, source=source)
    if "waypoints" in d:
        return waypoints_from_dict(d, source=source)
    raise MapError(
        f"{source}: not a map, waypoint graph or scenario "
        "(expected a top-level 'points', 'waypoints' or 'mission' key)"
    )
