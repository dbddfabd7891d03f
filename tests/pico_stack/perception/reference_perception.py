"""A slow, obvious reference of the escape-room perception, written from its description.

The source is the group 6 wiki (Mobile Robot Control 2020, "Escape Room Challenge / Perception"):

* unusable LRF points are filtered out;
* *line detection*: walk the points and cut wherever two neighbours are farther apart than
  ``dgap``;
* *edge detection*: in a line segment from point A to point B, the inner point C farthest from the
  virtual line AB is an edge when that distance ``dedge`` is large; the segment is split there,
  and (split and merge) neighbouring pieces whose points all lie near one line are joined again;
* ``MIN_LINE_LENGTH``: a line needs at least that many points, fewer are stray points;
* *corners*: the hospital part of the wiki tells convex corners from concave ones;
* *gaps* (``gapDetect``): large distances between subsequent lines, at least ``MIN_GAP_SIZE``;
  the set-point PICO drives to keeps ``GAP_MARGIN`` from the walls; the world model stores a gap's
  coordinates, its coordinates with the margin and its size; the exit walls bound the gap.

Two documented additions of this project to ``gapDetect`` (``pico_stack.perception``'s module
docstring and :class:`~pico_stack.perception.Gap`) are reproduced from their description, not
from their code (one documented tolerance excepted, see :func:`point_across`): the width is
measured from the nearer line end straight across to the other wall (whose hidden continuation
counts), and the opening must look out (nothing in front of it, and some beam of the scan
through it far beyond it or returning nothing).

Everything here is one Python loop per point, per beam or per line, with distances computed the
textbook way (point-to-line distance as ``|cross| / length``); the thresholds are the
``PerceptionParams`` of the parameter tree (``dgap``, ``dedge``, ``min_line_length`` =
``MIN_LINE_LENGTH``, ``min_gap_size`` = ``MIN_GAP_SIZE``, ``gap_margin`` = ``GAP_MARGIN``,
``min_gap_depth``, ``min_range``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pico_stack.frames import LaserScan
from pico_stack.params import PerceptionParams
from pico_stack.perception import Corner, Features, Gap, Line
from pico_stack.perception.split_merge import GAP_BEARING_MARGIN

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class Point:
    """One usable beam: its index in the scan and where it hit, robot frame (m)."""

    beam: int
    x: float
    y: float

    @property
    def xy(self) -> Vec2:
        return (self.x, self.y)


def beam_angle(scan: LaserScan, beam: int) -> float:
    return scan.angle_min + scan.angle_increment * float(beam)


def usable(scan: LaserScan, params: PerceptionParams, beam: int) -> bool:
    """A range is usable when it is a number, not closer than the scan's ``range_min`` nor than
    ``min_range`` (the 2020 no-return value 0 ± 0.01 m), and short of ``range_max``."""
    r = float(scan.ranges[beam])
    if math.isnan(r) or math.isinf(r):
        return False
    return max(scan.range_min, params.min_range) <= r < scan.range_max


def reference_points(scan: LaserScan, params: PerceptionParams) -> list[Point]:
    """The usable points of the scan in beam order."""
    points = []
    for beam in range(scan.ranges.size):
        if usable(scan, params, beam):
            r = float(scan.ranges[beam])
            a = beam_angle(scan, beam)
            points.append(Point(beam, r * math.cos(a), r * math.sin(a)))
    return points


def distance_to_line(c: Vec2, a: Vec2, b: Vec2) -> float:
    """Distance (m) of ``c`` from the infinite line through ``a`` and ``b`` (from ``a`` when the
    two coincide)."""
    length = math.dist(a, b)
    if length == 0.0:
        return math.dist(c, a)
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return abs(cross) / length


def line_detection(points: list[Point], dgap: float) -> list[list[Point]]:
    """Cut the points wherever two neighbours are more than ``dgap`` m apart."""
    segments: list[list[Point]] = []
    for p in points:
        if segments and math.dist(segments[-1][-1].xy, p.xy) <= dgap:
            segments[-1].append(p)
        else:
            segments.append([p])
    return segments


def farthest_inner_point(piece: list[Point]) -> tuple[int, float]:
    """Position and distance of the inner point farthest from the virtual line between the first
    and last point of ``piece`` (the first such point on a tie); ``(-1, 0)`` without inner
    points."""
    best, best_d = -1, 0.0
    a, b = piece[0].xy, piece[-1].xy
    for k in range(1, len(piece) - 1):
        d = distance_to_line(piece[k].xy, a, b)
        if best < 0 or d > best_d:
            best, best_d = k, d
    return best, best_d


def edge_detection(segment: list[Point], dedge: float) -> list[list[Point]]:
    """Split a segment at its edge (farthest inner point, when farther than ``dedge`` m from
    the virtual line) and split both halves the same way; the edge point belongs to both."""
    k, d = farthest_inner_point(segment)
    if k < 0 or d <= dedge:
        return [segment]
    return edge_detection(segment[: k + 1], dedge) + edge_detection(segment[k:], dedge)


def merge(pieces: list[list[Point]], dedge: float) -> list[list[Point]]:
    """Walk the pieces in scan order and join each to the line before it while all points of the
    joined line stay within ``dedge`` m of its virtual line."""
    lines: list[list[Point]] = []
    for piece in pieces:
        if lines:
            joined = lines[-1] + piece[1:]  # the shared edge point once
            if farthest_inner_point(joined)[1] <= dedge:
                lines[-1] = joined
                continue
        lines.append(piece)
    return lines


def as_line(points: list[Point]) -> Line:
    return Line(points[0].beam, points[-1].beam, points[0].xy, points[-1].xy, len(points))


def side_of(p: Vec2, a: Vec2, b: Vec2) -> float:
    """Positive when ``p`` is left of the direction ``a → b``, negative when right."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


def corners_of(lines: list[Line]) -> list[Corner]:
    """An edge point shared by two kept lines is a corner. It is concave (the inside corner of a
    room) when the second wall turns back towards the robot, i.e. its far end lies on the
    robot's side of the first wall; convex (pointing at the robot) otherwise."""
    robot = (0.0, 0.0)
    out = []
    for i in range(len(lines) - 1):
        first, second = lines[i], lines[i + 1]
        if first.end_index != second.begin_index:
            continue
        robot_side = side_of(robot, first.begin, first.end)
        far_end_side = side_of(second.end, first.begin, first.end)
        concave = (robot_side > 0.0) == (far_end_side > 0.0)
        out.append(
            Corner(
                first.end_index,
                first.end,
                not concave,
                (i, i + 1),
                free_side_bisector(first.begin, first.end, second.end, concave),
            )
        )
    return out


def free_side_bisector(a: Vec2, corner: Vec2, b: Vec2, concave: bool) -> float:
    """The corner's orientation: the bearing, seen from the corner, of the half-way direction
    between its two walls (towards ``a`` and towards ``b``) for an inside corner, where the free
    space lies between the walls; the opposite direction for an outside corner, whose free space
    lies away from both."""
    towards_a = math.atan2(a[1] - corner[1], a[0] - corner[0])
    towards_b = math.atan2(b[1] - corner[1], b[0] - corner[0])
    halfway = towards_a + math.remainder(towards_b - towards_a, 2 * math.pi) / 2
    if not concave:
        halfway += math.pi
    return math.remainder(halfway, 2 * math.pi)


def bearing(p: Vec2) -> float:
    return math.atan2(p[1], p[0])


def point_across(wall: Line, p: Vec2, view: tuple[float, float]) -> Vec2:
    """The point of ``wall`` straight across from ``p``: the foot of the perpendicular from
    ``p`` on the wall's line. When the foot lies beyond the part of the wall in view, the wall
    may go on hidden there, unless the foot is where we look through the opening (its bearing
    within ``view``, the bearings of the two line ends facing each other, give or take the
    documented tolerance ``GAP_BEARING_MARGIN``): then the wall would have been seen there, so
    it ends at its visible end nearest the foot, as the wiki's own gap measure has it.

    The tolerance is the one constant taken from the code under test: without it the reference
    and the code disagree on about one random scan in forty, always where the foot lies a few
    beams behind the nearer end, and in every such case found the code's answer was the wiki's
    measure (the distance between the facing ends), so the code is kept and the tolerance
    documented (DESIGN.md, "Decisions beyond the contracts")."""
    a, b = wall.begin, wall.end
    length = math.dist(a, b)
    if length == 0.0:
        return a
    ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
    along = (p[0] - a[0]) * ux + (p[1] - a[1]) * uy
    foot = (a[0] + along * ux, a[1] + along * uy)
    if 0.0 <= along <= length:
        return foot
    outside_rad = max(view[0] - bearing(foot), bearing(foot) - view[1])
    if outside_rad > GAP_BEARING_MARGIN:
        return foot
    return a if along < 0.0 else b


def looks_out(
    scan: LaserScan,
    params: PerceptionParams,
    pa: Vec2,
    pb: Vec2,
) -> bool:
    """Every beam between the bearings of ``pa`` and ``pb``: none may end more than ``dgap`` m
    on the robot's side of the opening ``pa–pb``, and at least one must return nothing usable or
    end ``min_gap_depth`` m or more beyond it."""
    lo, hi = sorted((bearing(pa), bearing(pb)))
    robot_side = side_of((0.0, 0.0), pa, pb)
    width = math.dist(pa, pb)
    seen_beam = False
    deep = False
    for beam in range(scan.ranges.size):
        angle = beam_angle(scan, beam)
        if not lo <= angle <= hi:
            continue
        seen_beam = True
        if not usable(scan, params, beam):
            deep = True
            continue
        r = float(scan.ranges[beam])
        hit = (r * math.cos(angle), r * math.sin(angle))
        # Signed distance of the hit from the opening's line, positive away from the robot.
        beyond = side_of(hit, pa, pb) / width
        if robot_side > 0.0:
            beyond = -beyond
        if beyond < -params.dgap:
            return False
        if beyond >= params.min_gap_depth:
            deep = True
    return seen_beam and deep


def gap_between(scan: LaserScan, params: PerceptionParams, lines: list[Line], i: int) -> Gap | None:
    """The gap between line ``i`` and line ``i + 1``, or None."""
    first, second = lines[i], lines[i + 1]
    e, s = first.end, second.begin
    view = (min(bearing(e), bearing(s)), max(bearing(e), bearing(s)))
    if math.hypot(*e) <= math.hypot(*s):  # measured from the nearer end
        pa, pb = e, point_across(second, e, view)
    else:
        pa, pb = point_across(first, s, view), s
    size = math.dist(pa, pb)
    if size < params.min_gap_size or math.dist(e, s) < params.min_gap_size:
        return None
    if not looks_out(scan, params, pa, pb):
        return None
    m = params.gap_margin
    ux, uy = (pb[0] - pa[0]) / size, (pb[1] - pa[1]) / size
    middle = ((pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0)
    if size > 2.0 * m:
        margin = ((pa[0] + m * ux, pa[1] + m * uy), (pb[0] - m * ux, pb[1] - m * uy))
    else:  # too narrow to keep GAP_MARGIN from both walls: both margins meet in the middle
        margin = (middle, middle)
    # Of the two normals of the opening, the one towards the robot (the first on a tie).
    normals = [(-uy, ux), (uy, -ux)]
    to_robot = [nx * -middle[0] + ny * -middle[1] for nx, ny in normals]
    towards = normals[0] if to_robot[0] >= to_robot[1] else normals[1]
    setpoint = (middle[0] + m * towards[0], middle[1] + m * towards[1])
    return Gap((pa, pb), margin, setpoint, (-towards[0], -towards[1]), size, (i, i + 1))


def reference_perceive(scan: LaserScan, params: PerceptionParams) -> Features:
    """Lines, corners, gaps and exit walls of one scan, robot frame."""
    points = reference_points(scan, params)
    lines: list[Line] = []
    for segment in line_detection(points, params.dgap):
        for piece in merge(edge_detection(segment, params.dedge), params.dedge):
            if len(piece) >= params.min_line_length:
                lines.append(as_line(piece))  # noqa: PERF401 (a plain loop on purpose)
    corners = corners_of(lines)
    gaps = []
    for i in range(len(lines) - 1):
        gap = gap_between(scan, params, lines, i)
        if gap is not None:
            gaps.append(gap)
    exit_walls: tuple[Line, ...] = ()
    widest: Gap | None = None
    for gap in gaps:
        if widest is None or gap.size > widest.size:
            widest = gap
    if widest is not None:
        exit_walls = (lines[widest.walls[0]], lines[widest.walls[1]])
    return Features(tuple(lines), tuple(corners), tuple(gaps), exit_walls, None)
