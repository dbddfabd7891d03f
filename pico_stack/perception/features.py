"""Records of what perception finds in one laser scan: lines, corners and gaps, robot frame.

They are the ``Line`` and ``Gap`` structs of the group 6, Mobile Robot Control 2020 wiki (begin and
end index and coordinates of a line; a gap's coordinates, its coordinates with a margin and its
size) plus the convex/concave ``edge`` of their hospital localization. Coordinates are metres in
the robot frame (x forward, y left) as ``(x, y)`` tuples; indices are beam indices of the scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Corner", "Features", "Gap", "Line", "ScanPoints", "Vec2"]

Vec2 = tuple[float, float]
FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, slots=True, eq=False)
class ScanPoints:
    """The usable points of a scan: beam indices ``index (N,)`` and coordinates ``x, y (N,)`` in
    the robot frame, in scan order."""

    index: IntArray
    x: FloatArray
    y: FloatArray

    def __len__(self) -> int:
        return int(self.index.size)

    def point(self, i: int) -> Vec2:
        return (float(self.x[i]), float(self.y[i]))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ScanPoints):
            return NotImplemented
        return (
            np.array_equal(self.index, other.index)
            and np.array_equal(self.x, other.x)
            and np.array_equal(self.y, other.y)
        )

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, slots=True)
class Line:
    """A wall segment: its first and last point (beam indices and coordinates) and how many
    scan points support it. Points run in scan order (counter-clockwise seen from above)."""

    begin_index: int
    end_index: int
    begin: Vec2
    end: Vec2
    n_points: int

    @property
    def length(self) -> float:
        return math.dist(self.begin, self.end)

    def distance_to(self, p: Vec2 = (0.0, 0.0)) -> float:
        """Euclidean distance in m from ``p`` (default: the robot) to the segment."""
        return math.dist(p, self.closest_point(p))

    def line_distance(self, p: Vec2 = (0.0, 0.0)) -> float:
        """Perpendicular distance in m from ``p`` to the line through the segment (how far the
        wall is, however little of it is in view); the point distance for a zero-length line."""
        ax, ay = self.begin
        dx, dy = self.end[0] - ax, self.end[1] - ay
        length = math.hypot(dx, dy)
        if length == 0.0:
            return math.dist(p, self.begin)
        return abs(dx * (p[1] - ay) - dy * (p[0] - ax)) / length

    def closest_point(self, p: Vec2 = (0.0, 0.0)) -> Vec2:
        """The point of the segment closest to ``p``."""
        ax, ay = self.begin
        dx, dy = self.end[0] - ax, self.end[1] - ay
        len_sq = dx * dx + dy * dy
        t = 0.0 if len_sq == 0.0 else ((p[0] - ax) * dx + (p[1] - ay) * dy) / len_sq
        t = min(1.0, max(0.0, t))
        return (ax + t * dx, ay + t * dy)


@dataclass(frozen=True, slots=True)
class Corner:
    """A corner where two adjacent lines of one unbroken run of points meet (a split point).

    ``convex`` is true when the corner points towards the robot (the outside corner of a block
    or of a corridor entrance), false when it points away (the inside corner of a room). With the
    scan running counter-clockwise, a corner ``C`` between line ``A→C`` and line ``C→B`` is
    concave when the walk ``A→C→B`` turns left (``cross(C - A, B - C) > 0``) and convex when it
    turns right: the second wall turns towards the robot's side of the first one at a concave
    corner. (Not the same as "a convex corner lies on the robot's side of the chord ``A–B``":
    with the robot close to an inside corner the two walls span more than π of bearing, and the
    chord passes behind the robot.)
    ``lines`` are the indices of the two lines in :attr:`Features.lines`.

    ``orientation`` rad (robot frame) is the direction of the bisector of the corner pointing
    to the free side the robot sees it from: between the two walls for a concave corner, away
    from both for a convex one (the hospital localization compares it with the map's corners,
    :mod:`pico_stack.perception.map_corners`). ``range_m`` is the corner's distance.
    """

    index: int
    point: Vec2
    convex: bool
    lines: tuple[int, int]
    orientation: float = 0.0

    @property
    def range_m(self) -> float:
        return math.hypot(self.point[0], self.point[1])


@dataclass(frozen=True, slots=True)
class Gap:
    """An opening between two subsequent lines, at least ``MIN_GAP_SIZE`` wide.

    ``coords``: the near edge of the opening (the end of the line closer to the robot) and the
    closest point of the other line to it, so ``size`` (m) is the width of the opening rather
    than the distance between the two visible line ends. ``margin_coords``: both pulled
    ``GAP_MARGIN`` towards each other. ``setpoint``: the middle of the opening pulled
    ``GAP_MARGIN`` towards the robot, where PICO drives to. ``through``: unit vector pointing
    through the opening, away from the robot's side. ``walls``: the indices of the two exit
    walls in :attr:`Features.lines`, in scan order.
    """

    coords: tuple[Vec2, Vec2]
    margin_coords: tuple[Vec2, Vec2]
    setpoint: Vec2
    through: Vec2
    size: float
    walls: tuple[int, int]

    @property
    def middle(self) -> Vec2:
        (ax, ay), (bx, by) = self.coords
        return ((ax + bx) / 2.0, (ay + by) / 2.0)


@dataclass(frozen=True, slots=True)
class Features:
    """Everything perception extracted from one scan. ``exit_walls`` are the two lines bounding
    the widest gap (empty when there is no gap); ``points`` the usable scan points they come
    from."""

    lines: tuple[Line, ...] = ()
    corners: tuple[Corner, ...] = ()
    gaps: tuple[Gap, ...] = ()
    exit_walls: tuple[Line, ...] = ()
    points: ScanPoints | None = None
