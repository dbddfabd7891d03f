"""Reader and writer of the course vector-map JSON.

The format is the one the course gives students (tue-robotics/emc_examples@cb80f96
``json_example/src/map.json`` and ``example.cpp``; the 2019 hospital map of winsmen/emc2019@323d960
``src/finalmap.json``)::

    {"name": "hospital2020",                          optional, default: the file's stem
     "points":   [{"x": m, "y": m}, ...],             other keys ("_comment") are ignored
     "walls":    [[i, j], ...],                       one segment between two point indices
     "cabinets": [[[i, j], [j, k], ...], ...],        a closed ring of segments, FRONT first
     "doors":    [[[i, j], ...], ...],                optional: a closed ring or one segment
     "door_states": [{"open": bool, "slide": 1 | -1, "box": {...}}, ...],   optional, ours
     "start_area": [[[i, j], ...], ...]}              optional closed rings

Other top-level keys are refused (a misspelt ``"cabinet"`` would otherwise drop every cabinet
silently), except comments: keys that start with ``_``. Coordinates are metres in the map frame
(x right, y up), each below 10⁶ m in magnitude. A cabinet's segments may come in any
order as long as they form one closed ring; its polygon starts with the front's two corners.

A door is converted to a :class:`~pico_stack.maps.model.Door` box: its long side (the direction of
its longest segment) gives ``length_m`` and ``heading_rad`` (normalised to (-pi/2, pi/2]), its
extent across gives ``thickness_m``, at least :data:`MIN_DOOR_THICKNESS_M`. ``door_states[k]``
(our extension, ignored by course readers) sets door ``k``'s initial state (``open``, default
closed as in the 2020 simulator), its slide direction along ``heading_rad`` (``slide``, default
+1) and optionally its exact ``box`` (``center``, ``heading_rad``, ``length_m``, ``thickness_m``)
so that a written map reads back bit for bit; a box must agree with the door's segments.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pico_stack.geometry import wrap
from pico_stack.maps._doc import MAX_COORDINATE_M, Doc, PathLike, dump_json, field, read_bytes
from pico_stack.maps.model import Cabinet, Door, VectorMap

__all__ = [
    "MIN_DOOR_THICKNESS_M",
    "parse_vector_map",
    "read_vector_map",
    "vector_map_from_dict",
    "vector_map_to_dict",
    "vector_map_to_json",
]

FloatArray = NDArray[np.float64]

#: A door given as one segment (or a flat ring) gets at least this thickness, in metres.
MIN_DOOR_THICKNESS_M = 0.05

#: How closely a door's ``box`` must match its segments, in metres (and radians).
_BOX_TOLERANCE = 1e-6

_KNOWN_KEYS = ("name", "points", "walls", "cabinets", "doors", "door_states", "start_area")


def read_vector_map(path: PathLike) -> VectorMap:
    """Read a course vector-map JSON file."""
    return parse_vector_map(read_bytes(path), source=str(path))


def parse_vector_map(data: str | bytes, source: str = "<map>") -> VectorMap:
    """Parse course vector-map JSON text; ``source`` names it in errors."""
    doc = Doc(source)
    return vector_map_from_dict(doc.parse(data), source=source)


def vector_map_from_dict(d: dict[str, object], source: str = "<map>") -> VectorMap:
    """Build a :class:`VectorMap` from a decoded course JSON object, validating every field."""
    doc = Doc(source)
    doc.obj(d, "")
    doc.only(d, "", _KNOWN_KEYS)
    name = Path(source).stem if source and not source.startswith("<") else "map"
    if "name" in d:
        name = doc.string(d["name"], "name")

    raw_points = doc.array(doc.require(d, "points", ""), "points")
    xy: list[tuple[float, float]] = []
    for k, raw in enumerate(raw_points):
        # The common case without building field names; anything else gets the checked path.
        if type(raw) is dict and _plain(raw.get("x")) and _plain(raw.get("y")):
            xy.append((float(raw["x"]), float(raw["y"])))
            continue
        where = field("points", k)
        p = doc.obj(raw, where)
        xy.append(
            (
                doc.coordinate(doc.require(p, "x", where), field(where, "x")),
                doc.coordinate(doc.require(p, "y", where), field(where, "y")),
            )
        )
    points = np.array(xy, dtype=np.float64).reshape(-1, 2)
    n_points = len(raw_points)

    def segment(value: object, parent: str, key: int) -> tuple[int, int]:
        """A wall or ring segment ``value`` at ``parent[key]``."""
        if type(value) is list and len(value) == 2:
            i, j = value
            if (
                type(i) is int
                and type(j) is int
                and 0 <= i < n_points
                and 0 <= j < n_points
                and xy[i] != xy[j]
            ):
                return i, j
        where = field(parent, key)
        pair = doc.array(value, where)
        if len(pair) != 2:
            doc.fail(where, f"expected a point-index pair [i, j], got a list of {len(pair)}")
        i = doc.index(pair[0], field(where, 0), n_points, "points")
        j = doc.index(pair[1], field(where, 1), n_points, "points")
        if i == j or np.array_equal(points[i], points[j]):
            doc.fail(where, f"zero-length segment (points {i} and {j} coincide)")
        return i, j

    raw_walls = doc.array(doc.require(d, "walls", ""), "walls")
    walls = np.array(
        [segment(w, "walls", k) for k, w in enumerate(raw_walls)], dtype=np.int64
    ).reshape(-1, 2)
    if walls.shape[0] == 0:
        doc.fail("walls", "empty: a map needs at least one wall")

    def rings(key: str) -> list[tuple[str, list[tuple[int, int]]]]:
        out = []
        for k, raw in enumerate(doc.array(d[key], key) if key in d else []):
            where = field(key, k)
            segs = [segment(s, where, m) for m, s in enumerate(doc.array(raw, where))]
            out.append((where, segs))
        return out

    cabinets = []
    for k, (where, segs) in enumerate(rings("cabinets")):
        if len(segs) < 3:
            doc.fail(where, f"a cabinet needs at least 3 segments, got {len(segs)}")
        polygon = points[_ring_order(doc, segs, where)]
        doc.simple_polygon(polygon, where)
        cabinets.append(Cabinet(index=k, polygon=polygon))

    start_areas = []
    for where, segs in rings("start_area"):
        if len(segs) < 3:
            doc.fail(where, f"a start area needs at least 3 segments, got {len(segs)}")
        polygon = points[_ring_order(doc, segs, where)]
        doc.simple_polygon(polygon, where)
        start_areas.append(polygon)

    door_rings = rings("doors")
    raw_states = doc.array(d["door_states"], "door_states") if "door_states" in d else []
    if "door_states" in d and len(raw_states) != len(door_rings):
        doc.fail("door_states", f"has {len(raw_states)} entries for {len(door_rings)} doors")
    doors = []
    for k, (where, segs) in enumerate(door_rings):
        if len(segs) == 1:
            corners = points[list(segs[0])]
            ring = False
        elif len(segs) >= 3:
            corners = points[_ring_order(doc, segs, where)]
            doc.simple_polygon(corners, where)
            ring = True
        else:
            doc.fail(where, "a door is one segment or a closed ring of at least 3, got 2")
        door = _door_from_corners(k, corners)
        if raw_states:
            door = _apply_state(doc, door, raw_states[k], field("door_states", k), ring)
        doors.append(door)

    return VectorMap(
        name=name,
        points=points,
        walls=walls,
        cabinets=tuple(cabinets),
        doors=tuple(doors),
        start_areas=tuple(start_areas),
        source=source,
    )


def _plain(value: object) -> bool:
    """Whether ``value`` is an int or float coordinate that needs no message: finite and inside
    ``±MAX_COORDINATE_M`` (NaN fails the comparison)."""
    return type(value) in (int, float) and -MAX_COORDINATE_M < value < MAX_COORDINATE_M  # type: ignore[operator]


def _ring_order(doc: Doc, segs: list[tuple[int, int]], where: str) -> list[int]:
    """Point indices of a closed ring of segments, starting with the first segment's ``i, j``."""
    ends: dict[int, list[int]] = {}
    for m, (i, j) in enumerate(segs):
        ends.setdefault(i, []).append(m)
        ends.setdefault(j, []).append(m)
    for p in sorted(ends):
        if len(ends[p]) != 2:
            doc.fail(
                where,
                f"not a closed ring: point {p} ends {len(ends[p])} segment"
                + ("" if len(ends[p]) == 1 else "s"),
            )
    start, current = segs[0]
    order = [start]
    used = {0}
    while current != start:
        order.append(current)
        nxt = next((m for m in ends[current] if m not in used), None)
        if nxt is None:
            break
        used.add(nxt)
        i, j = segs[nxt]
        current = j if i == current else i
    if len(used) != len(segs):
        doc.fail(where, f"not one closed ring: {len(segs) - len(used)} segments form another loop")
    return order


def _box_of(corners: FloatArray) -> tuple[FloatArray, float, float, float]:
    """``(center, heading_rad, length_m, thickness_m)`` of the box aligned with the longest edge
    of ``corners (K, 2)``, without the minimum thickness."""
    edges = np.roll(corners, -1, axis=0) - corners
    if corners.shape[0] == 2:
        edges = edges[:1]
    longest = edges[int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))]
    heading = math.atan2(float(longest[1]), float(longest[0]))
    if heading <= -math.pi / 2 or heading > math.pi / 2:
        heading = wrap(heading + math.pi)
    u = np.array([math.cos(heading), math.sin(heading)])
    v = np.array([-u[1], u[0]])
    s, t = corners @ u, corners @ v
    center = (s.min() + s.max()) / 2 * u + (t.min() + t.max()) / 2 * v
    return center, heading, float(s.max() - s.min()), float(t.max() - t.min())


def _door_from_corners(index: int, corners: FloatArray) -> Door:
    center, heading, length, thickness = _box_of(corners)
    return Door(
        index=index,
        center=center,
        heading_rad=heading,
        length_m=length,
        thickness_m=max(thickness, MIN_DOOR_THICKNESS_M),
    )


def _apply_state(doc: Doc, door: Door, raw: object, where: str, ring: bool) -> Door:
    state = doc.obj(raw, where)
    doc.only(state, where, ("open", "slide", "box"))
    is_open = doc.boolean(state["open"], field(where, "open")) if "open" in state else False
    slide = 1
    if "slide" in state:
        slide = doc.integer(state["slide"], field(where, "slide"))
        if slide not in (1, -1):
            doc.fail(field(where, "slide"), f"must be 1 or -1, got {slide}")
    center, heading, length, thickness = door.center, door.heading_rad, door.length_m, None
    if "box" in state:
        bw = field(where, "box")
        box = doc.obj(state["box"], bw)
        doc.only(box, bw, ("center", "heading_rad", "length_m", "thickness_m"))
        center = doc.point(doc.require(box, "center", bw), field(bw, "center"))
        heading = doc.number(doc.require(box, "heading_rad", bw), field(bw, "heading_rad"))
        length = doc.length(doc.require(box, "length_m", bw), field(bw, "length_m"))
        thickness = doc.length(doc.require(box, "thickness_m", bw), field(bw, "thickness_m"))
        if float(np.hypot(*(center - door.center))) > _BOX_TOLERANCE:
            doc.fail(field(bw, "center"), "does not match the door's segments")
        if abs(length - door.length_m) > _BOX_TOLERANCE:
            doc.fail(field(bw, "length_m"), "does not match the door's segments")
        if ring and abs(thickness - door.thickness_m) > _BOX_TOLERANCE:
            doc.fail(field(bw, "thickness_m"), "does not match the door's segments")
        if length > thickness and abs(math.sin(heading - door.heading_rad)) > _BOX_TOLERANCE:
            doc.fail(field(bw, "heading_rad"), "does not match the door's segments")
    return Door(
        index=door.index,
        center=center,
        heading_rad=heading,
        length_m=length,
        thickness_m=door.thickness_m if thickness is None else thickness,
        slide_sign=slide,
        initially_open=is_open,
    )


def vector_map_to_dict(vector_map: VectorMap) -> dict[str, object]:
    """The course JSON object of ``vector_map``. Cabinet, door and start-area corners reuse equal
    points of ``vector_map.points`` and are appended otherwise; doors are written as their box
    polygon plus a ``door_states`` entry with the exact box, so the result reads back to the same
    walls, cabinets, doors and start areas."""
    points = [(float(x), float(y)) for x, y in vector_map.points]
    lookup: dict[tuple[float, float], int] = {}
    for k, p in enumerate(points):
        lookup.setdefault(p, k)

    def ring(polygon: FloatArray) -> list[list[int]]:
        ids = []
        for x, y in polygon:
            p = (float(x), float(y))
            if p not in lookup:
                lookup[p] = len(points)
                points.append(p)
            ids.append(lookup[p])
        return [[ids[k], ids[(k + 1) % len(ids)]] for k in range(len(ids))]

    out: dict[str, object] = {"name": vector_map.name}
    walls = [[int(i), int(j)] for i, j in vector_map.walls]
    cabinets = [ring(c.polygon) for c in vector_map.cabinets]
    doors = [ring(door.polygon()) for door in vector_map.doors]
    states = [
        {
            "open": door.initially_open,
            "slide": door.slide_sign,
            "box": {
                "center": [float(door.center[0]), float(door.center[1])],
                "heading_rad": door.heading_rad,
                "length_m": door.length_m,
                "thickness_m": door.thickness_m,
            },
        }
        for door in vector_map.doors
    ]
    start_area = [ring(a) for a in vector_map.start_areas]
    out["points"] = [{"x": x, "y": y} for x, y in points]
    out["walls"] = walls
    out["cabinets"] = cabinets
    if doors:
        out["doors"] = doors
        out["door_states"] = states
    if start_area:
        out["start_area"] = start_area
    return out


def vector_map_to_json(vector_map: VectorMap) -> str:
    """``vector_map`` as course JSON text (see :func:`vector_map_to_dict`), one line per item."""
    return dump_json(vector_map_to_dict(vector_map))
