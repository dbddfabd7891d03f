"""The local world model of the escape-room stack: what perception saw in the newest scan.

As in the group 6, Mobile Robot Control 2020 wiki it holds the line segments (begin/end index and
coordinates), the gaps (coordinates, coordinates with margin, size), the two exit walls and the
convex/concave corners, all in the robot frame, plus the raw laser scan and odometry of the tick.
It is renewed every tick that brings a new scan; a tick without one keeps the previous features.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pico_stack.frames import DebugGeometry, LaserScan, Odometry, Tick
from pico_stack.perception.features import Corner, Features, Gap, Line, ScanPoints, Vec2

__all__ = ["WorldModel", "debug_geometry", "update_world_model"]


@dataclass(frozen=True, slots=True)
class WorldModel:
    """The local world of one tick. ``laser``/``odom`` are the newest messages received so far
    (``None`` before the first); ``scan_t_ns`` is the time of the scan the features come from and
    ``points`` its usable points."""

    segments: tuple[Line, ...] = ()
    gaps: tuple[Gap, ...] = ()
    exit_walls: tuple[Line, ...] = ()
    corners: tuple[Corner, ...] = ()
    laser: LaserScan | None = None
    odom: Odometry | None = None
    scan_t_ns: int | None = None
    points: ScanPoints | None = None

    @property
    def best_gap(self) -> Gap | None:
        """The widest gap (the one whose walls are the exit walls), if any."""
        return max(self.gaps, key=lambda g: g.size) if self.gaps else None

    @property
    def closest_segment(self) -> Line | None:
        """The segment with the point closest to the robot, if any (ties: first in scan order)."""
        if not self.segments:
            return None
        return min(self.segments, key=lambda s: s.distance_to())

    @property
    def closest_wall(self) -> Line | None:
        """The wall closest to the robot by perpendicular distance to its line, if any (ties:
        first in scan order). A wall keeps its distance however little of it is in view."""
        if not self.segments:
            return None
        return min(self.segments, key=lambda s: s.line_distance())

    def reference_wall(self, by: str = "line") -> Line | None:
        """The wall to follow: :attr:`closest_wall` (``by="line"``) or
        :attr:`closest_segment` (``by="segment"``)."""
        return self.closest_wall if by == "line" else self.closest_segment


def update_world_model(previous: WorldModel, tick: Tick, features: Features | None) -> WorldModel:
    """The world model after ``tick``: the new features when the tick brought a scan
    (``features`` computed from ``tick.laser``), else the previous ones with the newest odometry."""
    odom = tick.odom if tick.odom is not None else previous.odom
    if tick.laser is None or features is None:
        if odom is previous.odom:
            return previous
        return dataclasses.replace(previous, odom=odom)
    return WorldModel(
        features.lines,
        features.gaps,
        features.exit_walls,
        features.corners,
        tick.laser,
        odom,
        tick.laser.t_ns,
        features.points,
    )


def debug_geometry(world: WorldModel, setpoint: Vec2 | None = None) -> DebugGeometry:
    """The world model as the trace's plot geometry (robot frame)."""
    seg = np.array([[s.begin, s.end] for s in world.segments], dtype=np.float64).reshape(-1, 2, 2)
    cor = np.array([c.point for c in world.corners], dtype=np.float64).reshape(-1, 2)
    convex = np.array([1.0 if c.convex else 0.0 for c in world.corners], dtype=np.float64)
    gaps = np.array([g.coords for g in world.gaps], dtype=np.float64).reshape(-1, 2, 2)
    sp = np.array(setpoint if setpoint is not None else [], dtype=np.float64)
    return DebugGeometry(
        segments_in_robot=seg,
        corners_in_robot=cor,
        corner_convex=convex,
        gaps_in_robot=gaps,
        setpoint_in_robot=sp,
    )
