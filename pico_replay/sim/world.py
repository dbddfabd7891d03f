"""The static part of a simulated run, built once from a :class:`~pico_stack.maps.model.Scenario`.

A :class:`World` holds everything that does not change during a run: wall, cabinet and static
object segments (prepared for culling), solid polygons for the corner-inside test, the doors, the
moving-object specifications, the finish line, the modes and the start pose.

Start pose: ``Scenario.start`` when given; otherwise drawn uniformly (by area) in
``Scenario.start_region`` or else the map's start areas, with a uniform heading in ``[-pi, pi)``,
from a stream of the *scenario* seed, so every run of a scenario starts at the same pose whatever
the run's seed (the escape-room rule "a random start pose, the same for all groups").
A start pose in collision is refused; a drawn one is re-drawn (up to 1000 times).

In 2020 the robot always started at the simulator's world origin facing +x
(tue-robotics/emc_simulator@d25f16a ``src/main.cpp``); odometry starts at (0, 0, 0) there. Our
ground truth is in the map frame, and odometry is relative to the start pose, which reproduces it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from pico_replay.errors import SimError
from pico_replay.sim.collision import footprint_radius, footprint_touches
from pico_replay.sim.config import SimConfig
from pico_replay.sim.lrf import (
    LaserGeometry,
    SegmentArrays,
    closest_distance_sq,
    laser_geometry,
    segment_arrays,
)
from pico_replay.sim.shapes import box_polygon, points_in_polygon, polygon_segments
from pico_stack.geometry import Pose2
from pico_stack.maps.model import (
    Door,
    MovingObject,
    NoReturnMode,
    OdometryMode,
    Scenario,
)

__all__ = [
    "START_STREAM_KEY",
    "World",
    "build_world",
    "moving_object_polygon",
    "start_in_collision",
]

FloatArray = NDArray[np.float64]

#: ``spawn_key`` of the start-pose stream under the scenario seed.
START_STREAM_KEY = (0x5354, 0)

_MAX_START_DRAWS = 1000


@dataclass(frozen=True, slots=True, eq=False)
class World:
    """The static world of a run. ``static`` are the segments that never move (walls, cabinets,
    static objects), labelled by ``static_labels``; ``solids`` the closed polygons among them
    (with bounding circles ``(x, y, radius)`` in ``solid_circles``). ``dynamic`` are the
    outlines (4 segments each) of the closed doors, then of the moving objects centred at the
    origin; ``door_slide (D, 2)`` the unit direction each door slides in and ``object_corners
    (O, 4, 2)`` the moving objects' corners relative to their centres."""

    name: str
    config: SimConfig
    beams: LaserGeometry
    static: SegmentArrays
    static_labels: tuple[str, ...]
    solids: tuple[FloatArray, ...]
    solid_labels: tuple[str, ...]
    solid_circles: tuple[tuple[float, float, float], ...]
    doors: tuple[Door, ...]
    doors_open_at_start: tuple[bool, ...]
    dynamic: SegmentArrays
    door_slide: FloatArray
    moving_objects: tuple[MovingObject, ...]
    object_corners: FloatArray
    finish_line: FloatArray | None
    odometry: OdometryMode
    no_return: NoReturnMode
    start: Pose2


def moving_object_polygon(obj: MovingObject, x: float, y: float) -> FloatArray:
    """Corners ``(4, 2)`` of ``obj`` centred at ``(x, y)`` (it keeps its initial heading)."""
    return box_polygon(x, y, obj.init_pose.a, obj.length_m, obj.width_m)


def build_world(scenario: Scenario, config: SimConfig | None = None) -> World:
    """Build the static world of ``scenario``; raises :class:`SimError` when it cannot run."""
    cfg = SimConfig() if config is None else config
    vmap = scenario.map
    parts: list[FloatArray] = [vmap.wall_segments.reshape(-1, 2, 2)]
    labels: list[str] = [f"wall {i}" for i in range(vmap.walls.shape[0])]
    solids: list[FloatArray] = []
    solid_labels: list[str] = []
    for cab in vmap.cabinets:
        parts.append(cab.segments)
        labels += [f"cabinet {cab.index}"] * cab.segments.shape[0]
        solids.append(np.array(cab.polygon))
        solid_labels.append(f"cabinet {cab.index}")
    for k, box in enumerate(scenario.static_objects):
        poly = box_polygon(
            float(box.center[0]), float(box.center[1]), box.heading_rad, box.length_m, box.width_m
        )
        parts.append(polygon_segments(poly))
        labels += [f"static object {k}"] * 4
        solids.append(poly)
        solid_labels.append(f"static object {k}")

    door_open = [d.initially_open for d in vmap.doors]
    for index, is_open in scenario.door_open:
        if not 0 <= index < len(door_open):
            raise SimError(
                f"{_label(scenario)}: door_open names door {index}, "
                f"but the map has {len(door_open)} doors"
            )
        door_open[index] = is_open

    centers = np.array([p.mean(axis=0) for p in solids]).reshape(-1, 2)
    radii = np.array(
        [float(np.hypot(*(p - c).T).max()) for p, c in zip(solids, centers, strict=True)]
    )
    object_corners = np.array(
        [moving_object_polygon(o, 0.0, 0.0) for o in scenario.moving_objects]
    ).reshape(-1, 4, 2)
    static = segment_arrays(np.concatenate(parts) if parts else np.zeros((0, 2, 2)))
    world = World(
        name=scenario.name,
        config=cfg,
        beams=laser_geometry(cfg),
        static=static,
        static_labels=tuple(labels),
        solids=tuple(solids),
        solid_labels=tuple(solid_labels),
        solid_circles=tuple(
            (float(c[0]), float(c[1]), float(r)) for c, r in zip(centers, radii, strict=True)
        ),
        doors=tuple(vmap.doors),
        doors_open_at_start=tuple(door_open),
        dynamic=segment_arrays(
            np.concatenate(
                [polygon_segments(d.polygon()) for d in vmap.doors]
                + [polygon_segments(p) for p in object_corners]
                + [np.zeros((0, 2, 2))]
            )
        ),
        door_slide=np.array(
            [
                (d.slide_sign * math.cos(d.heading_rad), d.slide_sign * math.sin(d.heading_rad))
                for d in vmap.doors
            ]
        ).reshape(-1, 2),
        moving_objects=tuple(scenario.moving_objects),
        object_corners=object_corners,
        finish_line=None if scenario.finish_line is None else np.array(scenario.finish_line),
        odometry=scenario.odometry,
        no_return=scenario.no_return,
        start=Pose2(),
    )
    start = _resolve_start(scenario, world)
    return replace(world, start=start)


def start_in_collision(world: World, pose: Pose2) -> bool:
    """Whether the footprint at ``pose`` touches a wall, cabinet, static or moving object."""
    reach = footprint_radius(world.config) + world.config.contact_distance_m
    near = closest_distance_sq(pose.x, pose.y, world.static) <= reach * reach
    segments = world.static.segments[near]
    movers = tuple(
        moving_object_polygon(o, o.init_pose.x, o.init_pose.y) for o in world.moving_objects
    )
    if movers:
        segments = np.concatenate([segments, *(polygon_segments(p) for p in movers)])
    return footprint_touches(pose, segments, world.solids + movers, world.config)


def _resolve_start(scenario: Scenario, world: World) -> Pose2:
    if scenario.start is not None:
        start = scenario.start
        if start_in_collision(world, start):
            raise SimError(
                f"{_label(scenario)}: start pose ({start.x:.3f}, {start.y:.3f}, "
                f"{start.a:.3f}) is in collision"
            )
        return start
    regions = (
        (scenario.start_region,) if scenario.start_region is not None else scenario.map.start_areas
    )
    regions = tuple(np.asarray(r, dtype=np.float64).reshape(-1, 2) for r in regions)
    if not regions:
        raise SimError(
            f"{_label(scenario)}: no start pose, no start_region and the map has no start area"
        )
    rng = np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(scenario.seed, spawn_key=START_STREAM_KEY))
    )
    areas = np.array([_polygon_area(r) for r in regions])
    if not bool((areas > 0).any()):
        raise SimError(f"{_label(scenario)}: the start area has zero area")
    weights = areas / areas.sum()
    for _ in range(_MAX_START_DRAWS):
        region = regions[int(rng.choice(len(regions), p=weights))]
        lo, hi = region.min(axis=0), region.max(axis=0)
        point = rng.uniform(lo, hi)
        heading = float(rng.uniform(-math.pi, math.pi))
        if not bool(points_in_polygon(point[None, :], region)[0]):
            continue
        pose = Pose2(float(point[0]), float(point[1]), heading)
        if not start_in_collision(world, pose):
            return pose
    raise SimError(f"{_label(scenario)}: no collision-free start pose found in the start area")


def _label(scenario: Scenario) -> str:
    """How a message names ``scenario``: its file, else its name."""
    return scenario.source if scenario.source else f"scenario {scenario.name!r}"


def _polygon_area(polygon: FloatArray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
