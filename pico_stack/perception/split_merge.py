"""Line, edge, corner and gap detection on one laser scan.

The method is the escape-room perception of group 6, Mobile Robot Control 2020 wiki:

1. *Unusable points* are dropped: non-finite ranges, ranges below the scan's ``range_min`` (or
   ``perception.min_range``, which also drops the 2020 simulator's no-return value 0 ± 0.01 m,
   tue-robotics/emc_simulator@d25f16a ``src/lrf.cpp``) and ranges at or beyond ``range_max``.
2. *Line detection*: the points are cut wherever two neighbours are farther apart than ``dgap``.
3. *Edge detection*: in each run, the inner point farthest from the chord A–B of its end points
   is an edge when that distance exceeds ``dedge``; the run is split there and both halves are
   split again (split-and-merge: afterwards, neighbouring lines whose union fits within ``dedge``
   of its chord are merged back). The edge point belongs to both lines.
4. ``MIN_LINE_LENGTH``: lines with fewer points are stray points and are dropped.
5. *Corners*: the edge point between two kept lines of one run; convex or concave as defined in
   :class:`~pico_stack.perception.features.Corner` (the hospital-challenge extension of the wiki),
   with the orientation of its bisector (towards the free side) and its range.
6. *Gaps* (``gapDetect``): two subsequent lines whose facing ends are at least ``MIN_GAP_SIZE``
   apart. The opening is measured from the nearer end across to the other line (to the foot of
   the perpendicular on its extension when that part of it may be hidden, so an object standing
   in front of a wall opens no gap beside it), and it must look out: no beam through it ends more
   than ``dgap`` in front of it, and one returns nothing or ends at least ``min_gap_depth``
   beyond it (a wall seen at a grazing angle breaks into stray points that lie *on* the opening,
   and a pocket behind a pillar is shallow; an exit corridor is deep). The set-point keeps
   ``GAP_MARGIN`` from both walls and lies ``GAP_MARGIN`` in front of the opening. The depth test
   and the measure across are additions of this project to the wiki's method.

The point conversion, neighbour distances and chord distances are vectorized; the recursion over
runs is a loop over a handful of lines per scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import LaserScan
from pico_stack.params import PerceptionParams
from pico_stack.perception.features import Corner, Features, Gap, Line, ScanPoints, Vec2

#: Bearing tolerance (rad) for "the foot across the opening is where we look through it".
GAP_BEARING_MARGIN = 0.02

__all__ = [
    "SplitMergePerception",
    "detect_corners",
    "detect_gaps",
    "perceive",
    "scan_points",
    "split_edges",
    "split_runs",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def _trig(scan: LaserScan) -> tuple[FloatArray, FloatArray]:
    angles = scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size, dtype=np.float64)
    return np.cos(angles), np.sin(angles)


def scan_points(
    scan: LaserScan,
    params: PerceptionParams,
    trig: tuple[FloatArray, FloatArray] | None = None,
) -> ScanPoints:
    """Drop unusable beams and convert the rest to robot-frame points. ``trig`` may pass the
    cosines and sines of the beam angles, shape ``(N,)`` each, cached by the caller."""
    r = scan.ranges.astype(np.float64)
    lo = max(scan.range_min, params.min_range)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(r) & (r >= lo) & (r < scan.range_max)
    index = np.flatnonzero(valid)
    cos, sin = _trig(scan) if trig is None else trig
    rv = r[index]
    x, y = rv * cos[index], rv * sin[index]
    for a in (index, x, y):
        a.flags.writeable = False
    return ScanPoints(index, x, y)


def split_runs(points: ScanPoints, dgap: float) -> list[tuple[int, int]]:
    """Cut the points where neighbours are farther apart than ``dgap`` m. Returns inclusive
    ``(first, last)`` positions into ``points``, in scan order."""
    n = len(points)
    if n == 0:
        return []
    dx = np.diff(points.x)
    dy = np.diff(points.y)
    breaks = np.flatnonzero(np.sqrt(dx * dx + dy * dy) > dgap)
    starts = [0, *(int(b) + 1 for b in breaks)]
    ends = [*(int(b) for b in breaks), n - 1]
    return list(zip(starts, ends, strict=True))


def _farthest_from_chord(x: FloatArray, y: FloatArray, s: int, e: int) -> tuple[int, float, float]:
    """Position of the inner point of ``s..e`` farthest from chord ``s–e``, its |cross| value and
    the chord length (distance = cross / length). ``(-1, 0, L)`` when there is no inner point."""
    ax, ay = float(x[s]), float(y[s])
    vx, vy = float(x[e]) - ax, float(y[e]) - ay
    length = math.sqrt(vx * vx + vy * vy)
    if e - s < 2:
        return -1, 0.0, length
    xs = x[s + 1 : e]
    ys = y[s + 1 : e]
    if length == 0.0:
        ddx = xs - ax
        ddy = ys - ay
        dist = np.sqrt(ddx * ddx + ddy * ddy)
        k = int(np.argmax(dist))
        return s + 1 + k, float(dist[k]), 0.0
    cross = np.abs(vx * (ys - ay) - vy * (xs - ax))
    k = int(np.argmax(cross))
    return s + 1 + k, float(cross[k]), length


def _exceeds(cross: float, length: float, dedge: float) -> bool:
    # distance = cross / length > dedge, written without the division; a degenerate chord
    # (length 0) carries the plain distance in ``cross``.
    return cross > dedge * length if length > 0.0 else cross > dedge


def split_edges(points: ScanPoints, run: tuple[int, int], dedge: float) -> list[tuple[int, int]]:
    """Split one run recursively at the inner point farthest from the chord while that distance
    exceeds ``dedge`` m, then merge neighbours whose union stays within ``dedge``. Returns
    inclusive ``(first, last)`` positions; neighbours share their split point."""
    x, y = points.x, points.y
    out: list[tuple[int, int]] = []
    todo = [run]
    while todo:
        s, e = todo.pop()
        k, cross, length = _farthest_from_chord(x, y, s, e)
        if k >= 0 and _exceeds(cross, length, dedge):
            todo.append((k, e))
            todo.append((s, k))
        else:
            out.append((s, e))
    if len(out) < 3:
        return out  # two halves of one split never merge back
    merged = [out[0]]
    for s, e in out[1:]:
        ps, _ = merged[-1]
        k, cross, length = _farthest_from_chord(x, y, ps, e)
        if not _exceeds(cross, length, dedge):
            merged[-1] = (ps, e)
        else:
            merged.append((s, e))
    return merged


def _line(points: ScanPoints, s: int, e: int) -> Line:
    return Line(
        int(points.index[s]), int(points.index[e]), points.point(s), points.point(e), e - s + 1
    )


def detect_corners(lines: list[Line], ccw: bool = True) -> tuple[Corner, ...]:
    """Corners between neighbouring lines that share their split point (same beam index)."""
    out: list[Corner] = []
    sign = 1.0 if ccw else -1.0
    for i in range(len(lines) - 1):
        a, b = lines[i], lines[i + 1]
        if a.end_index != b.begin_index:
            continue
        (ax, ay), (cx, cy), (bx, by) = a.begin, a.end, b.end
        turn = sign * ((cx - ax) * (by - cy) - (cy - ay) * (bx - cx))
        convex = turn < 0.0
        out.append(Corner(a.end_index, a.end, convex, (i, i + 1), _bisector(a, b, convex)))
    return tuple(out)


def _bisector(a: Line, b: Line, convex: bool) -> float:
    """Orientation (rad) of the corner where ``a`` ends and ``b`` begins: the bisector of the
    two walls seen from the corner, turned round for a convex corner so it points to the free
    side (see :class:`~pico_stack.perception.features.Corner`)."""
    (cx, cy) = a.end
    ux, uy = a.begin[0] - cx, a.begin[1] - cy
    vx, vy = b.end[0] - cx, b.end[1] - cy
    lu, lv = math.hypot(ux, uy), math.hypot(vx, vy)
    if lu == 0.0 or lv == 0.0:
        return math.atan2(-cy, -cx)
    bx, by = ux / lu + vx / lv, uy / lu + vy / lv
    if math.hypot(bx, by) < 1e-9:  # straight: no side is preferred, face the robot
        return math.atan2(-cy, -cx)
    return math.atan2(-by, -bx) if convex else math.atan2(by, bx)


def _across(line: Line, p: Vec2, gap_lo: float, gap_hi: float) -> Vec2:
    """The point of ``line`` across the opening from ``p``: the foot of the perpendicular from
    ``p`` on the line's extension when that foot is not where we look through the opening
    (bearing outside ``[gap_lo, gap_hi]`` rad, widened by ``GAP_BEARING_MARGIN``; the wall may go
    on hidden there), else the closest point of the segment."""
    ax, ay = line.begin
    dx, dy = line.end[0] - ax, line.end[1] - ay
    len_sq = dx * dx + dy * dy
    if len_sq == 0.0:
        return line.begin
    t = ((p[0] - ax) * dx + (p[1] - ay) * dy) / len_sq
    if 0.0 <= t <= 1.0:
        return (ax + t * dx, ay + t * dy)
    fx, fy = ax + t * dx, ay + t * dy
    bearing = math.atan2(fy, fx)
    if gap_lo - GAP_BEARING_MARGIN <= bearing <= gap_hi + GAP_BEARING_MARGIN:
        return line.begin if t < 0.0 else line.end
    return (fx, fy)


def _see_through(
    points: ScanPoints,
    pa: Vec2,
    pb: Vec2,
    scan_geometry: tuple[float, float, int],
    params: PerceptionParams,
) -> bool:
    """Whether the beams whose bearings lie between ``pa`` and ``pb`` show an opening: none ends
    more than ``dgap`` in front of the line pa–pb, and one returns nothing (or beyond range) or
    ends at least ``min_gap_depth`` beyond it. ``scan_geometry`` is ``(angle_min,
    angle_increment, beam count)`` of the scan; bearings outside the field of view have no beam,
    so they show nothing (an opening reaching behind the scanner is not seen to look out)."""
    angle_min, inc, beams = scan_geometry
    ia = (math.atan2(pa[1], pa[0]) - angle_min) / inc
    ib = (math.atan2(pb[1], pb[0]) - angle_min) / inc
    i_lo = max(math.ceil(min(ia, ib)), 0)
    i_hi = min(math.floor(max(ia, ib)), beams - 1)
    if i_hi < i_lo:
        return False
    lo = int(np.searchsorted(points.index, i_lo, side="left"))
    hi = int(np.searchsorted(points.index, i_hi, side="right"))
    # A beam through the opening that returned nothing usable looks out.
    deep = hi - lo < i_hi - i_lo + 1
    if hi > lo:
        cx, cy = pb[0] - pa[0], pb[1] - pa[1]
        side = (cx * (points.y[lo:hi] - pa[1]) - cy * (points.x[lo:hi] - pa[0])) / math.hypot(
            cx, cy
        )
        beyond = side if cx * (0.0 - pa[1]) - cy * (0.0 - pa[0]) < 0.0 else -side
        if bool(np.any(beyond < -params.dgap)):
            return False
        deep = deep or float(beyond.max()) >= params.min_gap_depth
    return deep


def detect_gaps(
    points: ScanPoints,
    lines: list[Line],
    params: PerceptionParams,
    scan_geometry: tuple[float, float, int],
) -> tuple[Gap, ...]:
    """Openings between subsequent lines (``gapDetect``); ``scan_geometry`` is ``(angle_min,
    angle_increment, beam count)`` of the scan, to find the beams that look through an
    opening."""
    out: list[Gap] = []
    m = params.gap_margin
    for i in range(len(lines) - 1):
        a, b = lines[i], lines[i + 1]
        e, s = a.end, b.begin
        if math.dist(e, s) < params.min_gap_size:
            continue
        # Measure the opening from the nearer end across to the other line; ``pa`` lies on
        # line a, ``pb`` on line b.
        lo_b, hi_b = sorted((math.atan2(e[1], e[0]), math.atan2(s[1], s[0])))
        if math.hypot(*e) <= math.hypot(*s):
            pa, pb = e, _across(b, e, lo_b, hi_b)
        else:
            pa, pb = _across(a, s, lo_b, hi_b), s
        size = math.dist(pa, pb)
        if size < params.min_gap_size:
            continue
        if not _see_through(points, pa, pb, scan_geometry, params):
            continue
        ux, uy = (pb[0] - pa[0]) / size, (pb[1] - pa[1]) / size
        mx, my = (pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0
        if size > 2.0 * m:
            margin = ((pa[0] + m * ux, pa[1] + m * uy), (pb[0] - m * ux, pb[1] - m * uy))
        else:
            margin = ((mx, my), (mx, my))
        # Normal of the opening pointing to the robot's side.
        nx, ny = -uy, ux
        if nx * (0.0 - mx) + ny * (0.0 - my) < 0.0:
            nx, ny = -nx, -ny
        out.append(Gap((pa, pb), margin, (mx + m * nx, my + m * ny), (-nx, -ny), size, (i, i + 1)))
    return tuple(out)


def perceive(
    scan: LaserScan,
    params: PerceptionParams,
    trig: tuple[FloatArray, FloatArray] | None = None,
) -> Features:
    """Lines, corners, gaps and exit walls of one scan (robot frame)."""
    points = scan_points(scan, params, trig)
    kept: list[Line] = []
    for run in split_runs(points, params.dgap):
        for s, e in split_edges(points, run, params.dedge):
            if e - s + 1 >= params.min_line_length:
                kept.append(_line(points, s, e))
    corners = detect_corners(kept, scan.angle_increment >= 0.0)
    geometry = (scan.angle_min, scan.angle_increment, int(scan.ranges.size))
    gaps = detect_gaps(points, kept, params, geometry)
    exit_walls: tuple[Line, ...] = ()
    if gaps:
        best = max(gaps, key=lambda g: g.size)
        exit_walls = (kept[best.walls[0]], kept[best.walls[1]])
    return Features(tuple(kept), corners, gaps, exit_walls, points)


@dataclass(slots=True)
class SplitMergePerception:
    """The registered perception component: :func:`perceive` with the beam cosines and sines
    cached per scan geometry (a pure cache; it does not change any result)."""

    params: PerceptionParams
    _trig_key: tuple[float, float, int] | None = field(default=None, repr=False)
    _trig: tuple[FloatArray, FloatArray] | None = field(default=None, repr=False)

    def __call__(self, scan: LaserScan) -> Features:
        key = (scan.angle_min, scan.angle_increment, int(scan.ranges.size))
        if key != self._trig_key or self._trig is None:
            self._trig = _trig(scan)
            self._trig_key = key
        return perceive(scan, self.params, self._trig)
