"""Records of the known world: the course vector map, its doors and cabinets, the waypoint graph and
the scenario of a run. All coordinates are metres in the map frame (x right, y up, as in the course
JSON maps; emc-2020 reference §7.1). Arrays are read-only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import readonly
from pico_stack.geometry import Pose2

__all__ = [
    "Cabinet",
    "Door",
    "MissionKind",
    "MovingObject",
    "NoReturnMode",
    "OdometryMode",
    "Scenario",
    "StaticObject",
    "VectorMap",
    "WaypointGraph",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Side of the approach square in front of a 0.4 m cabinet front (2019 hospital rules).
CABINET_SQUARE_M = 0.4


def _segments_of_polygon(polygon: FloatArray) -> FloatArray:
    return np.stack([polygon, np.roll(polygon, -1, axis=0)], axis=1)


@dataclass(frozen=True, slots=True, eq=False)
class Cabinet:
    """A cabinet block. ``polygon (K, 2)`` lists its corners so that corner 0 → corner 1 is the
    front (the first segment of the course JSON)."""

    index: int
    polygon: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "polygon", readonly(self.polygon, np.float64))

    @property
    def segments(self) -> FloatArray:
        """Its outline as segments ``(K, 2, 2)``, the front first."""
        return _segments_of_polygon(self.polygon)

    @property
    def front(self) -> FloatArray:
        """The front ``(2, 2)``: corner 0 to corner 1."""
        return np.asarray(self.segments[0], dtype=np.float64)

    @property
    def front_normal(self) -> FloatArray:
        """Unit normal of the front pointing away from the cabinet's centroid."""
        a, b = self.front
        d = b - a
        n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-12)
        centroid = self.polygon.mean(axis=0)
        if float(np.dot((a + b) / 2 - centroid, n)) < 0:
            n = -n
        return n

    def approach_pose(self, distance_m: float | None = None) -> Pose2:
        """Pose in front of the cabinet facing it. ``distance_m`` from the front to the robot
        centre; default: the centre of the square whose side equals the front's length."""
        a, b = self.front
        length = float(np.hypot(*(b - a)))
        dist = length / 2 if distance_m is None else distance_m
        centre = (a + b) / 2 + dist * self.front_normal
        heading = math.atan2(-self.front_normal[1], -self.front_normal[0])
        return Pose2(float(centre[0]), float(centre[1]), heading)


@dataclass(frozen=True, slots=True, eq=False)
class Door:
    """A sliding door: a box of ``length_m`` × ``thickness_m`` centred at ``center`` with its long
    side along ``heading_rad``. When opened it slides along its length by ``length_m`` in
    direction ``slide_sign`` (±1) at the simulator's door speed. ``initially_open`` sets its
    state at t = 0."""

    index: int
    center: FloatArray
    heading_rad: float
    length_m: float
    thickness_m: float
    slide_sign: int = 1
    initially_open: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", readonly(self.center, np.float64))

    def polygon(self, offset_m: float = 0.0) -> FloatArray:
        """Corners ``(4, 2)`` after sliding ``offset_m`` along its length."""
        u = np.array([math.cos(self.heading_rad), math.sin(self.heading_rad)])
        v = np.array([-u[1], u[0]])
        c = self.center + self.slide_sign * offset_m * u
        hl, ht = self.length_m / 2, self.thickness_m / 2
        return np.array(
            [c - hl * u - ht * v, c + hl * u - ht * v, c + hl * u + ht * v, c - hl * u + ht * v]
        )

    def segments(self, offset_m: float = 0.0) -> FloatArray:
        return _segments_of_polygon(self.polygon(offset_m))

    @property
    def closed_segment(self) -> FloatArray:
        """The door's centre line ``(2, 2)`` when closed (what a planner link must not cross)."""
        u = np.array([math.cos(self.heading_rad), math.sin(self.heading_rad)])
        return np.array([self.center - self.length_m / 2 * u, self.center + self.length_m / 2 * u])


@dataclass(frozen=True, slots=True, eq=False)
class VectorMap:
    """A course vector map: ``points (P, 2)``, ``walls (W, 2)`` as point-index pairs, cabinets,
    doors and optional start-area polygons. ``source`` names the file it came from."""

    name: str
    points: FloatArray
    walls: IntArray
    cabinets: tuple[Cabinet, ...] = ()
    doors: tuple[Door, ...] = ()
    start_areas: tuple[FloatArray, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", readonly(self.points, np.float64).reshape(-1, 2))
        object.__setattr__(self, "walls", readonly(self.walls, np.int64).reshape(-1, 2))
        object.__setattr__(
            self, "start_areas", tuple(readonly(a, np.float64) for a in self.start_areas)
        )

    @property
    def wall_segments(self) -> FloatArray:
        """Walls as coordinates ``(W, 2, 2)``."""
        return np.asarray(self.points[self.walls], dtype=np.float64)

    @property
    def cabinet_segments(self) -> FloatArray:
        if not self.cabinets:
            return np.zeros((0, 2, 2))
        return np.concatenate([c.segments for c in self.cabinets])

    def static_segments(self) -> FloatArray:
        """Everything that never moves: walls and cabinets ``(S, 2, 2)``."""
        return np.concatenate([self.wall_segments, self.cabinet_segments])

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` over walls, cabinets and doors."""
        pts = [self.points.reshape(-1, 2)]
        pts += [c.polygon for c in self.cabinets] + [d.polygon() for d in self.doors]
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


@dataclass(frozen=True, slots=True, eq=False)
class WaypointGraph:
    """Waypoints ``positions (N, 2)`` and undirected ``links (E, 2)`` with ``i < j``, sorted.
    ``cabinet_waypoints[c] = (waypoint id, heading that faces cabinet c)``."""

    positions: FloatArray
    links: IntArray
    cabinet_waypoints: tuple[tuple[int, float], ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", readonly(self.positions, np.float64).reshape(-1, 2))
        links = np.sort(np.asarray(self.links, dtype=np.int64).reshape(-1, 2), axis=1)
        links = np.unique(links, axis=0) if links.size else links
        object.__setattr__(self, "links", readonly(links, np.int64).reshape(-1, 2))

    def neighbours(self, i: int) -> tuple[int, ...]:
        a = self.links[self.links[:, 0] == i, 1]
        b = self.links[self.links[:, 1] == i, 0]
        return tuple(sorted(int(x) for x in np.concatenate([a, b])))

    @property
    def link_lengths(self) -> FloatArray:
        d = self.positions[self.links[:, 1]] - self.positions[self.links[:, 0]]
        return np.asarray(np.hypot(d[:, 0], d[:, 1]))


@dataclass(frozen=True, slots=True, eq=False)
class StaticObject:
    """An unknown static box (not in the map the stack is given): centre, heading,
    length × width."""

    center: FloatArray
    heading_rad: float
    length_m: float
    width_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", readonly(self.center, np.float64))


@dataclass(frozen=True, slots=True)
class MovingObject:
    """A moving box as in the 2020 simulator config (emc-2020 §6.3): ``length_m`` along its own
    x, ``width_m``; starts when the robot comes within ``trigger_radius_m``, moves from
    ``init_pose`` to ``final_pose`` at ``velocity_mps``, pauses near the robot and ping-pongs
    when ``repeat``."""

    length_m: float
    width_m: float
    trigger_radius_m: float
    repeat: bool
    velocity_mps: float
    init_pose: Pose2
    final_pose: Pose2


class MissionKind(StrEnum):
    escape = "escape"
    hospital = "hospital"
    drive = "drive"


class OdometryMode(StrEnum):
    """``exact``: odometry is the true pose relative to the start (2020 default config);
    ``uncertain``: it integrates the commanded twist while the world moves with the
    three-wheel-mismatch twist (2020 ``uncertain_odom: true``)."""

    exact = "exact"
    uncertain = "uncertain"


class NoReturnMode(StrEnum):
    """What a beam that hits nothing reports: ``emc2020`` 0 ± noise (so it can be negative);
    ``modern`` +inf (2023 onwards)."""

    emc2020 = "emc2020"
    modern = "modern"


@dataclass(frozen=True, slots=True, eq=False)
class Scenario:
    """Everything that fixes one simulated run.

    ``start`` is a pose in the map frame; when ``None`` the start is drawn from the map's start
    area (or ``start_region``) with the scenario's seed, heading uniform. ``finish_line (2, 2)``
    ends an escape run when the robot's centre crosses it; ``cabinet_order`` is a hospital mission.
    ``door_open`` overrides the map doors' initial state by door index.
    """

    name: str
    map: VectorMap
    mission: MissionKind
    start: Pose2 | None = None
    start_region: FloatArray | None = None
    waypoints: WaypointGraph | None = None
    finish_line: FloatArray | None = None
    cabinet_order: tuple[int, ...] = ()
    static_objects: tuple[StaticObject, ...] = ()
    moving_objects: tuple[MovingObject, ...] = ()
    door_open: tuple[tuple[int, bool], ...] = ()
    odometry: OdometryMode = OdometryMode.exact
    no_return: NoReturnMode = NoReturnMode.emc2020
    loop_hz: float = 20.0
    time_limit_s: float = 300.0
    seed: int = 0
    description: str = ""
    source: str = ""
    stack: str | None = None
    params: tuple[tuple[str, str], ...] = field(default=())
    #: the compute-time model a recording uses unless told otherwise ("fixed:120ms"; its
    #: syntax is the tool's, pico_replay.run.timing.parse_compute_time)
    compute_time: str | None = None

    def __post_init__(self) -> None:
        if self.finish_line is not None:
            object.__setattr__(self, "finish_line", readonly(self.finish_line, np.float64))
        if self.start_region is not None:
            object.__setattr__(self, "start_region", readonly(self.start_region, np.float64))
