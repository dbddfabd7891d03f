"""A slow, obvious reference of the escape perception (one Python loop per step, no numpy
vectorization) that the fast implementation in ``pico_stack.perception`` must match exactly."""

from __future__ import annotations

import math

from pico_stack.frames import LaserScan
from pico_stack.params import PerceptionParams
from pico_stack.perception import Corner, Features, Gap, Line

Vec2 = tuple[float, float]


def reference_points(scan: LaserScan, params: PerceptionParams) -> list[tuple[int, float, float]]:
    lo = max(scan.range_min, params.min_range)
    out = []
    for i in range(scan.ranges.size):
        r = float(scan.ranges[i])
        if not math.isfinite(r) or r < lo or r >= scan.range_max:
            continue
        a = scan.angle_min + scan.angle_increment * float(i)
        out.append((i, r * math.cos(a), r * math.sin(a)))
    return out


def _chord(pts: list[tuple[int, float, float]], s: int, e: int) -> tuple[int, float, float]:
    ax, ay = pts[s][1], pts[s][2]
    vx, vy = pts[e][1] - ax, pts[e][2] - ay
    length = math.sqrt(vx * vx + vy * vy)
    best_k, best = -1, -1.0
    for k in range(s + 1, e):
        px, py = pts[k][1], pts[k][2]
        if length == 0.0:
            dx, dy = px - ax, py - ay
            d = math.sqrt(dx * dx + dy * dy)
        else:
            d = abs(vx * (py - ay) - vy * (px - ax))
        if d > best:
            best_k, best = k, d
    return best_k, max(best, 0.0), length


def _too_far(cross: float, length: float, dedge: float) -> bool:
    return cross > dedge * length if length > 0.0 else cross > dedge


def _split(
    pts: list[tuple[int, float, float]], s: int, e: int, dedge: float
) -> list[tuple[int, int]]:
    k, cross, length = _chord(pts, s, e)
    if k >= 0 and _too_far(cross, length, dedge):
        return _split(pts, s, k, dedge) + _split(pts, k, e, dedge)
    return [(s, e)]


def _across(line: Line, p: Vec2, lo: float, hi: float) -> Vec2:
    ax, ay = line.begin
    dx, dy = line.end[0] - ax, line.end[1] - ay
    len_sq = dx * dx + dy * dy
    if len_sq == 0.0:
        return line.begin
    t = ((p[0] - ax) * dx + (p[1] - ay) * dy) / len_sq
    foot = (ax + t * dx, ay + t * dy)
    if 0.0 <= t <= 1.0:
        return foot
    b = math.atan2(foot[1], foot[0])
    if lo - 0.02 <= b <= hi + 0.02:
        return line.begin if t < 0.0 else line.end
    return foot


def reference_perceive(scan: LaserScan, params: PerceptionParams) -> Features:
    pts = reference_points(scan, params)
    runs: list[tuple[int, int]] = []
    start = 0
    for k in range(1, len(pts)):
        dx, dy = pts[k][1] - pts[k - 1][1], pts[k][2] - pts[k - 1][2]
        if math.sqrt(dx * dx + dy * dy) > params.dgap:
            runs.append((start, k - 1))
            start = k
    if pts:
        runs.append((start, len(pts) - 1))

    lines: list[Line] = []
    for s0, e0 in runs:
        pieces = _split(pts, s0, e0, params.dedge)
        if len(pieces) >= 3:  # merge neighbours whose union fits
            merged = [pieces[0]]
            for s, e in pieces[1:]:
                ps = merged[-1][0]
                k, cross, length = _chord(pts, ps, e)
                if not _too_far(cross, length, params.dedge):
                    merged[-1] = (ps, e)
                else:
                    merged.append((s, e))
            pieces = merged
        for s, e in pieces:
            if e - s + 1 >= params.min_line_length:
                lines.append(
                    Line(
                        pts[s][0],
                        pts[e][0],
                        (pts[s][1], pts[s][2]),
                        (pts[e][1], pts[e][2]),
                        e - s + 1,
                    )
                )

    corners = []
    for i in range(len(lines) - 1):
        a, b = lines[i], lines[i + 1]
        if a.end_index == b.begin_index:
            (ax, ay), (cx, cy), (bx, by) = a.begin, a.end, b.end
            turn = (cx - ax) * (by - cy) - (cy - ay) * (bx - cx)
            if scan.angle_increment < 0:
                turn = -turn
            convex = turn < 0.0
            # The corner's orientation is the bisector of the angle between its two walls,
            # seen from the corner, turned round for a convex corner so it faces the robot.
            to_a = math.atan2(ay - cy, ax - cx)
            to_b = math.atan2(by - cy, bx - cx)
            mid = to_a + math.remainder(to_b - to_a, 2 * math.pi) / 2
            if convex:
                mid += math.pi
            orientation = math.remainder(mid, 2 * math.pi)
            corners.append(Corner(a.end_index, a.end, convex, (i, i + 1), orientation))

    gaps = []
    m = params.gap_margin
    for i in range(len(lines) - 1):
        a, b = lines[i], lines[i + 1]
        e, s = a.end, b.begin
        if math.dist(e, s) < params.min_gap_size:
            continue
        lo, hi = sorted((math.atan2(e[1], e[0]), math.atan2(s[1], s[0])))
        if math.hypot(*e) <= math.hypot(*s):
            pa, pb = e, _across(b, e, lo, hi)
        else:
            pa, pb = _across(a, s, lo, hi), s
        size = math.dist(pa, pb)
        if size < params.min_gap_size:
            continue
        # Beams through the opening.
        ia = (math.atan2(pa[1], pa[0]) - scan.angle_min) / scan.angle_increment
        ib = (math.atan2(pb[1], pb[0]) - scan.angle_min) / scan.angle_increment
        i_lo, i_hi = math.ceil(min(ia, ib)), math.floor(max(ia, ib))
        if i_hi < i_lo:
            continue
        through = [p for p in pts if i_lo <= p[0] <= i_hi]
        deep = len(through) < i_hi - i_lo + 1
        cx, cy = pb[0] - pa[0], pb[1] - pa[1]
        robot_neg = cx * (0.0 - pa[1]) - cy * (0.0 - pa[0]) < 0.0
        blocked = False
        for _, x, y in through:
            side = (cx * (y - pa[1]) - cy * (x - pa[0])) / math.hypot(cx, cy)
            beyond = side if robot_neg else -side
            if beyond < -params.dgap:
                blocked = True
            if beyond >= params.min_gap_depth:
                deep = True
        if blocked or not deep:
            continue
        ux, uy = cx / size, cy / size
        mx, my = (pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0
        if size > 2.0 * m:
            margin = ((pa[0] + m * ux, pa[1] + m * uy), (pb[0] - m * ux, pb[1] - m * uy))
        else:
            margin = ((mx, my), (mx, my))
        nx, ny = -uy, ux
        if nx * (0.0 - mx) + ny * (0.0 - my) < 0.0:
            nx, ny = -nx, -ny
        gaps.append(Gap((pa, pb), margin, (mx + m * nx, my + m * ny), (-nx, -ny), size, (i, i + 1)))

    exit_walls: tuple[Line, ...] = ()
    if gaps:
        best = gaps[0]
        for g in gaps[1:]:
            if g.size > best.size:
                best = g
        exit_walls = (lines[best.walls[0]], lines[best.walls[1]])
    return Features(tuple(lines), tuple(corners), tuple(gaps), exit_walls, None)
