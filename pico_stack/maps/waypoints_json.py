"""Reader and writer of the waypoint-graph JSON of the hospital planner.

The group 6 (2020) stack read "JSON-files containing each waypoint and its neighbours" and "a file
containing information on which waypoints represent which cabinets, and which heading is required
to face the cabinet" (group 6 wiki, Hospital Challenge → Waypoints). Their files were not found, so
this project defines the format, close to the student ``nodes``/``nodelinks`` variant of the
course map::

    {"map": "hospital2020.json",                          optional, for readers only
     "waypoints": [{"id": 0, "x": m, "y": m, "neighbours": [1, 5, 7]}, ...],
     "cabinets":  [{"cabinet": 0, "waypoint": 12, "heading_rad": 0.0}, ...]}

``id`` is optional and, when given, must equal the waypoint's position in the list. Links are
undirected and **symmetrised**: a link listed by either end counts for both, so a neighbour list may
name only the waypoints "ahead". A waypoint may not list itself or the same neighbour twice.
``cabinets`` lists every cabinet 0..C-1 once (any order): the waypoint in front of it and the
heading (map frame, rad) that faces it there.
"""

from __future__ import annotations

import numpy as np

from pico_stack.maps._doc import Doc, PathLike, dump_json, field, read_bytes
from pico_stack.maps.model import WaypointGraph

__all__ = [
    "parse_waypoints",
    "read_waypoints",
    "waypoints_from_dict",
    "waypoints_to_dict",
    "waypoints_to_json",
]


def read_waypoints(path: PathLike) -> WaypointGraph:
    """Read a waypoint-graph JSON file."""
    return parse_waypoints(read_bytes(path), source=str(path))


def parse_waypoints(data: str | bytes, source: str = "<waypoints>") -> WaypointGraph:
    """Parse waypoint-graph JSON text; ``source`` names it in errors."""
    return waypoints_from_dict(Doc(source).parse(data), source=source)


def waypoints_from_dict(d: dict[str, object], source: str = "<waypoints>") -> WaypointGraph:
    """Build a :class:`WaypointGraph` from a decoded waypoint-graph object, validating it."""
    doc = Doc(source)
    doc.obj(d, "")
    doc.only(d, "", ("map", "waypoints", "cabinets"))
    if "map" in d:
        doc.string(d["map"], "map")
    raw = doc.array(doc.require(d, "waypoints", ""), "waypoints")
    if not raw:
        doc.fail("waypoints", "empty: a graph needs at least one waypoint")
    n = len(raw)
    positions = np.zeros((n, 2))
    links: set[tuple[int, int]] = set()
    for k, item in enumerate(raw):
        where = field("waypoints", k)
        w = doc.obj(item, where)
        doc.only(w, where, ("id", "x", "y", "neighbours"))
        if "id" in w:
            wid = doc.integer(w["id"], field(where, "id"))
            if wid != k:
                doc.fail(field(where, "id"), f"is {wid}, expected {k} (ids are list positions)")
        positions[k, 0] = doc.coordinate(doc.require(w, "x", where), field(where, "x"))
        positions[k, 1] = doc.coordinate(doc.require(w, "y", where), field(where, "y"))
        nw = field(where, "neighbours")
        seen: set[int] = set()
        for m, value in enumerate(doc.array(doc.require(w, "neighbours", where), nw)):
            j = doc.index(value, field(nw, m), n, "waypoints")
            if j == k:
                doc.fail(field(nw, m), f"waypoint {k} lists itself")
            if j in seen:
                doc.fail(field(nw, m), f"waypoint {j} listed twice")
            seen.add(j)
            links.add((min(j, k), max(j, k)))

    cabinets: dict[int, tuple[int, float]] = {}
    raw_cabinets = doc.array(d["cabinets"], "cabinets") if "cabinets" in d else []
    for k, item in enumerate(raw_cabinets):
        where = field("cabinets", k)
        c = doc.obj(item, where)
        doc.only(c, where, ("cabinet", "waypoint", "heading_rad"))
        cab = doc.integer(doc.require(c, "cabinet", where), field(where, "cabinet"))
        if not 0 <= cab < len(raw_cabinets):
            doc.fail(
                field(where, "cabinet"),
                f"cabinet index {cab} out of range ({len(raw_cabinets)} cabinets listed)",
            )
        if cab in cabinets:
            doc.fail(field(where, "cabinet"), f"cabinet {cab} listed twice")
        wp = doc.index(doc.require(c, "waypoint", where), field(where, "waypoint"), n, "waypoints")
        heading = doc.number(doc.require(c, "heading_rad", where), field(where, "heading_rad"))
        cabinets[cab] = (wp, heading)

    return WaypointGraph(
        positions=positions,
        links=np.array(sorted(links), dtype=np.int64).reshape(-1, 2),
        cabinet_waypoints=tuple(cabinets[c] for c in range(len(cabinets))),
        source=source,
    )


def waypoints_to_dict(graph: WaypointGraph, map_ref: str | None = None) -> dict[str, object]:
    """The JSON object of ``graph``; every link is listed by both ends."""
    out: dict[str, object] = {}
    if map_ref is not None:
        out["map"] = map_ref
    out["waypoints"] = [
        {"id": k, "x": float(x), "y": float(y), "neighbours": list(graph.neighbours(k))}
        for k, (x, y) in enumerate(graph.positions)
    ]
    out["cabinets"] = [
        {"cabinet": c, "waypoint": wp, "heading_rad": heading}
        for c, (wp, heading) in enumerate(graph.cabinet_waypoints)
    ]
    return out


def waypoints_to_json(graph: WaypointGraph, map_ref: str | None = None) -> str:
    """``graph`` as waypoint-graph JSON text, one waypoint per line."""
    return dump_json(waypoints_to_dict(graph, map_ref))
