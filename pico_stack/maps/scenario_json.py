"""The scenario JSON of this project: everything that fixes one simulated run.

Moving objects use the keys of the 2020 simulator config (tue-robotics/emc_simulator@d25f16a
``src/jsonconfig.h``, ``moving_object.h``); odometry ``exact``/``uncertain`` is its
``uncertain_odom``. The rest is ours::

    {"name": "escape_corner",                       optional, default: the file's stem
     "description": "...",                          optional
     "map": "escape_corner.json",                   course JSON or heightmap, relative to this file
     "waypoints": "hospital2020_waypoints.json",    optional, relative to this file
     "mission": "escape" | "hospital" | "drive",
     "start": [x, y, theta],                        optional; missing or null: random start
     "start_region": [[x, y], ...],                 optional polygon for the random start
                                                    (default: the map's start_area)
     "finish_line": [[x, y], [x, y]],               required for escape
     "cabinet_order": [0, 3, 5],                    required for hospital
     "static_objects": [{"pose": [x, y, theta], "length": m, "width": m}],
     "moving_objects": [{"length": m, "width": m, "trigger_radius": m, "repeat": bool,
                         "velocity": m/s, "init_pose": [x, y, theta], "final_pose": [...]}],
     "door_open": {"0": false, "3": true},          door index -> initial state override
     "odometry": "exact" | "uncertain",             default exact
     "no_return": "emc2020" | "modern",             default emc2020
     "loop_hz": 20, "time_limit_s": 300, "seed": 0,  0.1-1000 Hz, at most 86400 s, < 2**64
     "stack": "escape-g6",                          optional stack name
     "params": {"perception.min_gap_size": "0.5"},  optional overrides, dotted key -> value
     "compute_time": "fixed:120ms"}                 optional: none, fixed:DURATION, measured[:xF]
                                                    (checked by the tool, as stack and params)

Poses are metres and radians in the map frame; every coordinate and size is below 10⁶ m. A fixed
start must lie inside the map's bounds and not outside its walls
(:func:`pico_stack.maps.enclosure.outside_walls`). The functions here are pure: the caller loads the
map and waypoint graph (:func:`pico_stack.maps.files.read_scenario` resolves the paths).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TypedDict

import numpy as np
from numpy.typing import NDArray

from pico_stack.geometry import Pose2, wrap
from pico_stack.maps._doc import MAX_COORDINATE_M, Doc, dump_json, field
from pico_stack.maps.enclosure import outside_walls
from pico_stack.maps.model import (
    MissionKind,
    MovingObject,
    NoReturnMode,
    OdometryMode,
    Scenario,
    StaticObject,
    VectorMap,
    WaypointGraph,
)

__all__ = [
    "LOOP_HZ_RANGE",
    "MAX_TIME_LIMIT_S",
    "SCENARIO_KEYS",
    "scenario_from_dict",
    "scenario_to_dict",
    "scenario_to_json",
]

SCENARIO_KEYS = (
    "name",
    "description",
    "map",
    "waypoints",
    "mission",
    "start",
    "start_region",
    "finish_line",
    "cabinet_order",
    "static_objects",
    "moving_objects",
    "door_open",
    "odometry",
    "no_return",
    "loop_hz",
    "time_limit_s",
    "seed",
    "stack",
    "params",
    "compute_time",
)

FloatArray = NDArray[np.float64]

_MOVING_KEYS = (
    "length",
    "width",
    "trigger_radius",
    "repeat",
    "velocity",
    "init_pose",
    "final_pose",
)

_PARAM_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*", re.ASCII)
_DOOR_KEY = re.compile(r"[0-9]{1,9}", re.ASCII)

#: The control loop rate a scenario may ask for, in Hz (the range ``pico import --rate`` takes).
LOOP_HZ_RANGE = (0.1, 1000.0)

#: The longest time limit of a scenario, in seconds (one day of simulated time).
MAX_TIME_LIMIT_S = 86_400.0

#: The fastest a moving object may go, in m/s.
MAX_SPEED_MPS = 100.0


def scenario_from_dict(
    d: dict[str, object],
    map: VectorMap,
    waypoints: WaypointGraph | None = None,
    source: str = "<scenario>",
    *,
    start: tuple[float, float, float] | None = None,
) -> Scenario:
    """Build a :class:`Scenario` on the already loaded ``map`` (and ``waypoints``) from a decoded
    scenario object, validating every field against them. The ``map``/``waypoints`` references in
    ``d`` must be strings but are not followed here. ``start`` ``(x, y, theta)``, when given,
    replaces the document's start and gets the same checks, reported as ``--start`` (the option
    of ``pico record`` that sets it)."""
    doc = Doc(source)
    doc.obj(d, "")
    doc.only(d, "", SCENARIO_KEYS)
    doc.string(doc.require(d, "map", ""), "map")
    if "waypoints" in d:
        doc.string(d["waypoints"], "waypoints")
    name = Path(source).stem if source and not source.startswith("<") else "scenario"
    if "name" in d:
        name = doc.string(d["name"], "name")
    description = doc.string(d["description"], "description") if "description" in d else ""
    mission = MissionKind(
        doc.choice(doc.require(d, "mission", ""), "mission", (m.value for m in MissionKind))
    )
    places = _Places(doc, map)
    if start is not None:
        start_pose: Pose2 | None = places.start(list(start), "--start")
    else:
        start_pose = places.start(d["start"], "start") if d.get("start") is not None else None
    start_region = places.region(d["start_region"]) if "start_region" in d else None
    if start_pose is None and start_region is None and not map.start_areas:
        doc.fail("start", f"missing, and map {map.name!r} has no start_area for a random start")
    _check_cabinet_waypoints(doc, map, waypoints)
    finish_line = places.finish_line(d["finish_line"]) if "finish_line" in d else None
    if finish_line is None and mission is MissionKind.escape:
        doc.fail("finish_line", "missing (an escape mission ends at its finish line)")
    cabinet_order: tuple[int, ...] = ()
    if "cabinet_order" in d:
        raw = doc.array(d["cabinet_order"], "cabinet_order")
        cabinet_order = tuple(
            doc.index(c, field("cabinet_order", k), len(map.cabinets), "cabinets")
            for k, c in enumerate(raw)
        )
    if mission is MissionKind.hospital and not cabinet_order:
        doc.fail("cabinet_order", "missing or empty (a hospital mission visits cabinets)")

    return Scenario(
        name=name,
        map=map,
        mission=mission,
        start=start_pose,
        start_region=start_region,
        waypoints=waypoints,
        finish_line=finish_line,
        cabinet_order=cabinet_order,
        static_objects=tuple(
            places.static_object(o, field("static_objects", k))
            for k, o in enumerate(_list(doc, d, "static_objects"))
        ),
        moving_objects=tuple(
            _moving_object(doc, o, field("moving_objects", k))
            for k, o in enumerate(_list(doc, d, "moving_objects"))
        ),
        door_open=_door_open(doc, d, map),
        description=description,
        source=source,
        **_run_settings(doc, d),
    )


class _Places:
    """Checked places on ``map``: inside its bounds and, for a start pose, not outside its
    walls (:func:`pico_stack.maps.enclosure.outside_walls`)."""

    def __init__(self, doc: Doc, map: VectorMap) -> None:
        self.doc = doc
        self.map = map
        self.bounds = map.bounds()

    def inside(self, xy: FloatArray, where: str) -> None:
        xmin, ymin, xmax, ymax = self.bounds
        x, y = float(xy[0]), float(xy[1])
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            self.doc.fail(
                where,
                f"({x:g}, {y:g}) lies outside the map [{xmin:g}, {xmax:g}] × [{ymin:g}, {ymax:g}]",
            )

    def start(self, value: object, where: str) -> Pose2:
        x, y, a = self.doc.pose(value, where)
        self.inside(np.array([x, y]), where)
        if bool(outside_walls(self.map, np.array([[x, y]]))[0]):
            self.doc.fail(
                where,
                f"({x:g}, {y:g}) lies outside the walls of map {self.map.name!r} "
                "(at least half of the directions from it meet no wall)",
            )
        return Pose2(x, y, wrap(a))

    def region(self, value: object) -> FloatArray:
        raw = self.doc.array(value, "start_region")
        region = np.array(
            [self.doc.point(p, field("start_region", k)) for k, p in enumerate(raw)]
        ).reshape(-1, 2)
        self.doc.simple_polygon(region, "start_region")
        for k, p in enumerate(region):
            self.inside(p, field("start_region", k))
        return region

    def finish_line(self, value: object) -> FloatArray:
        raw = self.doc.array(value, "finish_line")
        if len(raw) != 2:
            self.doc.fail("finish_line", f"expected two points [[x, y], [x, y]], got {len(raw)}")
        line = np.array([self.doc.point(p, field("finish_line", k)) for k, p in enumerate(raw)])
        if float(np.hypot(*(line[1] - line[0]))) <= 1e-9:
            self.doc.fail("finish_line", "has zero length")
        for k, p in enumerate(line):
            self.inside(p, field("finish_line", k))
        return line

    def static_object(self, value: object, where: str) -> StaticObject:
        doc = self.doc
        o = doc.obj(value, where)
        doc.only(o, where, ("pose", "length", "width"))
        x, y, a = doc.pose(doc.require(o, "pose", where), field(where, "pose"))
        self.inside(np.array([x, y]), field(where, "pose"))
        return StaticObject(
            center=np.array([x, y]),
            heading_rad=wrap(a),
            length_m=doc.length(doc.require(o, "length", where), field(where, "length")),
            width_m=doc.length(doc.require(o, "width", where), field(where, "width")),
        )


def _check_cabinet_waypoints(doc: Doc, map: VectorMap, waypoints: WaypointGraph | None) -> None:
    if (
        waypoints is not None
        and waypoints.cabinet_waypoints
        and map.cabinets
        and len(waypoints.cabinet_waypoints) != len(map.cabinets)
    ):
        doc.fail(
            "waypoints",
            f"graph has waypoints for {len(waypoints.cabinet_waypoints)} cabinets, "
            f"map {map.name!r} has {len(map.cabinets)}",
        )


def _moving_object(doc: Doc, value: object, where: str) -> MovingObject:
    o = doc.obj(value, where)
    doc.only(o, where, _MOVING_KEYS)
    for key in _MOVING_KEYS:
        doc.require(o, key, where)
    init = doc.pose(o["init_pose"], field(where, "init_pose"))
    final = doc.pose(o["final_pose"], field(where, "final_pose"))
    velocity = doc.positive(o["velocity"], field(where, "velocity"))
    if velocity > MAX_SPEED_MPS:
        doc.fail(
            field(where, "velocity"), f"must be at most {MAX_SPEED_MPS:g} m/s, got {velocity:g}"
        )
    return MovingObject(
        length_m=doc.length(o["length"], field(where, "length")),
        width_m=doc.length(o["width"], field(where, "width")),
        trigger_radius_m=doc.within(
            o["trigger_radius"], field(where, "trigger_radius"), 0.0, MAX_COORDINATE_M, "m"
        ),
        repeat=doc.boolean(o["repeat"], field(where, "repeat")),
        velocity_mps=velocity,
        init_pose=Pose2(*init),
        final_pose=Pose2(*final),
    )


def _door_open(doc: Doc, d: dict[str, object], map: VectorMap) -> tuple[tuple[int, bool], ...]:
    door_open: dict[int, bool] = {}
    if "door_open" in d:
        overrides = doc.obj(d["door_open"], "door_open")
        for key, value in overrides.items():
            where = field("door_open", key)
            # ASCII digits only: str.isdigit() accepts "²", which int() refuses, and int()
            # accepts other scripts' digits ("٣") and "1_0".
            if not _DOOR_KEY.fullmatch(key):
                doc.fail(where, 'door key must be a door index such as "0"')
            index = doc.index(int(key), where, len(map.doors), "doors")
            door_open[index] = doc.boolean(value, where)
    return tuple(sorted(door_open.items()))


class _RunSettings(TypedDict):
    odometry: OdometryMode
    no_return: NoReturnMode
    loop_hz: float
    time_limit_s: float
    seed: int
    stack: str | None
    params: tuple[tuple[str, str], ...]
    compute_time: str | None


def _run_settings(doc: Doc, d: dict[str, object]) -> _RunSettings:
    odometry = OdometryMode.exact
    if "odometry" in d:
        odometry = OdometryMode(
            doc.choice(d["odometry"], "odometry", (m.value for m in OdometryMode))
        )
    no_return = NoReturnMode.emc2020
    if "no_return" in d:
        no_return = NoReturnMode(
            doc.choice(d["no_return"], "no_return", (m.value for m in NoReturnMode))
        )
    loop_hz = 20.0
    if "loop_hz" in d:
        loop_hz = doc.within(doc.positive(d["loop_hz"], "loop_hz"), "loop_hz", *LOOP_HZ_RANGE, "Hz")
    time_limit_s = 300.0
    if "time_limit_s" in d:
        time_limit_s = doc.positive(d["time_limit_s"], "time_limit_s")
        if time_limit_s > MAX_TIME_LIMIT_S:
            doc.fail(
                "time_limit_s", f"must be at most {MAX_TIME_LIMIT_S:g} s, got {time_limit_s:g}"
            )
    seed = 0
    if "seed" in d:
        seed = doc.integer(d["seed"], "seed")
        if seed < 0:
            doc.fail("seed", f"must be >= 0, got {seed}" if seed > -(10**20) else "must be >= 0")
        if seed >= 2**64:
            doc.fail("seed", "must be below 2**64")
    stack = doc.string(d["stack"], "stack") if d.get("stack") is not None else None

    params: dict[str, str] = {}
    if "params" in d:
        for key, value in doc.obj(d["params"], "params").items():
            where = field("params", key)
            if not _PARAM_KEY.fullmatch(key):
                doc.fail(where, "not a dotted parameter name such as perception.min_gap_size")
            if isinstance(value, bool):
                params[key] = "true" if value else "false"
            elif isinstance(value, str):
                params[key] = value
            else:
                params[key] = repr(doc.number(value, where))
    return _RunSettings(
        odometry=odometry,
        no_return=no_return,
        loop_hz=loop_hz,
        time_limit_s=time_limit_s,
        seed=seed,
        stack=stack,
        params=tuple(sorted(params.items())),
        compute_time=(
            doc.string(d["compute_time"], "compute_time")
            if d.get("compute_time") is not None
            else None
        ),
    )


def _list(doc: Doc, d: dict[str, object], key: str) -> list[object]:
    return doc.array(d[key], key) if key in d else []


def _pose(p: Pose2) -> list[float]:
    return [p.x, p.y, p.a]


def scenario_to_dict(
    scenario: Scenario, map_ref: str, waypoints_ref: str | None = None
) -> dict[str, object]:
    """The scenario JSON object of ``scenario``, naming its map ``map_ref`` and, when it has a
    waypoint graph, that graph ``waypoints_ref`` (default ``"waypoints.json"``)."""
    out: dict[str, object] = {"name": scenario.name}
    if scenario.description:
        out["description"] = scenario.description
    out["map"] = map_ref
    if scenario.waypoints is not None:
        out["waypoints"] = waypoints_ref or "waypoints.json"
    out["mission"] = scenario.mission.value
    out["start"] = None if scenario.start is None else _pose(scenario.start)
    if scenario.start_region is not None:
        out["start_region"] = scenario.start_region.tolist()
    if scenario.finish_line is not None:
        out["finish_line"] = scenario.finish_line.tolist()
    if scenario.cabinet_order:
        out["cabinet_order"] = list(scenario.cabinet_order)
    out["static_objects"] = [
        {
            "pose": [float(o.center[0]), float(o.center[1]), o.heading_rad],
            "length": o.length_m,
            "width": o.width_m,
        }
        for o in scenario.static_objects
    ]
    out["moving_objects"] = [
        {
            "length": o.length_m,
            "width": o.width_m,
            "trigger_radius": o.trigger_radius_m,
            "repeat": o.repeat,
            "velocity": o.velocity_mps,
            "init_pose": _pose(o.init_pose),
            "final_pose": _pose(o.final_pose),
        }
        for o in scenario.moving_objects
    ]
    out["door_open"] = {str(k): v for k, v in scenario.door_open}
    out["odometry"] = scenario.odometry.value
    out["no_return"] = scenario.no_return.value
    out["loop_hz"] = scenario.loop_hz
    out["time_limit_s"] = scenario.time_limit_s
    out["seed"] = scenario.seed
    if scenario.stack is not None:
        out["stack"] = scenario.stack
    out["params"] = dict(scenario.params)
    if scenario.compute_time is not None:
        out["compute_time"] = scenario.compute_time
    return out


def scenario_to_json(scenario: Scenario, map_ref: str, waypoints_ref: str | None = None) -> str:
    """``scenario`` as scenario JSON text (see :func:`scenario_to_dict`)."""
    return dump_json(scenario_to_dict(scenario, map_ref, waypoints_ref))
