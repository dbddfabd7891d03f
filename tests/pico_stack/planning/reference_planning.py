"""Slow, obvious reference implementations of the planner's geometry and search, written from the
group 6 (2020) wiki's description, one pair or one node at a time in plain Python.

* Intersection (Control → Detecting intersections): segments ``p_i + alpha_i (q_i - p_i)``;
  equate two and solve the 2×2 system; they intersect when ``0 <= alpha_i <= 1`` and
  ``0 <= alpha_j <= 1``. Collinear pairs: intersect when their extents overlap.
* A point meets a link within a clearance of it; a temporary link is a corridor of PICO's width:
  the centre line and two lines at half the width on either side.
* The optimal path: Dijkstra's algorithm, which the wiki names as the always-optimal baseline of
  A*, over the robot plus every waypoint, scanning all nodes for the cheapest open one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Point = tuple[float, float]
Segment = tuple[Point, Point]


def ref_segments_intersect(p: Point, q: Point, r: Point, s: Point) -> bool:
    """Solve ``p + a (q - p) = r + b (s - r)`` by Cramer's rule."""
    d1 = (q[0] - p[0], q[1] - p[1])
    d2 = (s[0] - r[0], s[1] - r[1])
    w = (r[0] - p[0], r[1] - p[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) > 1e-12 * math.hypot(*d1) * math.hypot(*d2):
        a = (w[0] * d2[1] - w[1] * d2[0]) / den
        b = (w[0] * d1[1] - w[1] * d1[0]) / den
        return -1e-12 <= a <= 1 + 1e-12 and -1e-12 <= b <= 1 + 1e-12
    # Parallel: only collinear segments meet, where they overlap along p→q.
    if abs(w[0] * d1[1] - w[1] * d1[0]) > 1e-12 * max(math.hypot(*w) * math.hypot(*d1), 1e-300):
        return False
    len_sq = d1[0] ** 2 + d1[1] ** 2
    if len_sq == 0.0:
        return ref_point_segment_distance(p, r, s) <= 1e-12
    t0 = (w[0] * d1[0] + w[1] * d1[1]) / len_sq
    t1 = ((s[0] - p[0]) * d1[0] + (s[1] - p[1]) * d1[1]) / len_sq
    return max(t0, t1) >= 0.0 and min(t0, t1) <= 1.0


def ref_point_segment_distance(x: Point, a: Point, b: Point) -> float:
    d = (b[0] - a[0], b[1] - a[1])
    len_sq = d[0] ** 2 + d[1] ** 2
    t = 0.0 if len_sq == 0 else ((x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1]) / len_sq
    t = min(max(t, 0.0), 1.0)
    return math.hypot(x[0] - a[0] - t * d[0], x[1] - a[1] - t * d[1])


def ref_link_hits(
    links: Sequence[Segment],
    segments: Sequence[Segment],
    points: Sequence[Point],
    clearance: float,
) -> list[bool]:
    """Per link: does any segment cross it, or any point lie within ``clearance``?"""
    out = []
    for p, q in links:
        hit = any(ref_segments_intersect(p, q, r, s) for r, s in segments)
        hit = hit or any(ref_point_segment_distance(x, p, q) <= clearance for x in points)
        out.append(hit)
    return out


def ref_corridor_blocked(
    start: Point, end: Point, width: float, segments: Sequence[Segment], points: Sequence[Point]
) -> bool:
    """The three parallel lines of the corridor against every segment; points within half the
    width of the centre line."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dx, dy)
    nx, ny = (-dy / length, dx / length) if length > 1e-12 else (0.0, 0.0)
    h = width / 2
    lines = [
        (start, end),
        ((start[0] + h * nx, start[1] + h * ny), (end[0] + h * nx, end[1] + h * ny)),
        ((start[0] - h * nx, start[1] - h * ny), (end[0] - h * nx, end[1] - h * ny)),
    ]
    for p, q in lines:
        for r, s in segments:
            if ref_segments_intersect(p, q, r, s):
                return True
    return any(ref_point_segment_distance(x, start, end) <= h for x in points)


def ref_dijkstra(
    n: int,
    links: Sequence[tuple[int, int]],
    costs: Sequence[float],
    usable: Sequence[bool],
    first_costs: Sequence[float],
    goal: int,
) -> float:
    """Cost of the cheapest path from the robot (node ``n``) to ``goal``; ``inf`` if none."""
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n + 1)]
    for (i, j), c, ok in zip(links, costs, usable, strict=True):
        if ok and math.isfinite(c):
            adj[i].append((j, c))
            adj[j].append((i, c))
    for i, c in enumerate(first_costs):
        if math.isfinite(c):
            adj[n].append((i, c))
    dist = [math.inf] * (n + 1)
    dist[n] = 0.0
    done = [False] * (n + 1)
    for _ in range(n + 1):
        best = -1
        for v in range(n + 1):
            if not done[v] and (best < 0 or dist[v] < dist[best]):
                best = v
        if best < 0 or not math.isfinite(dist[best]):
            break
        done[best] = True
        for j, c in adj[best]:
            dist[j] = min(dist[j], dist[best] + c)
    return dist[goal]
