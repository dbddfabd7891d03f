"""Which planner links meet what PICO has seen, vectorised over links × obstacles.

Group 6, Mobile Robot Control 2020 wiki (Control → Detecting intersections): a segment is
``p_start + alpha (p_end - p_start)`` with ``0 <= alpha <= 1``; two segments intersect when the
solution of equating them has both parameters in ``[0, 1]`` (:func:`pico_stack.geometry.
segments_intersect`, which also settles the collinear cases). A point has no extent, so a
detected point or unknown corner meets a link when its foot on the link (``alpha`` clipped to
``[0, 1]``) lies within a clearance of it. The temporary links from the robot to the waypoints
are tested as a corridor of PICO's width: the centre line and one parallel line on each side
(the wiki's "two additional temporary links ... on both sides").

Segments are tested as one links × segments matrix; points are looked up in a grid over the
links, so their cost grows with the pairs that are near each other. A corridor tests its centre
line first and its two sides only where the centre line is clear.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pico_stack.geometry import PARALLEL_EPS, point_segment_distance
from pico_stack.planning.graph import GRID_CELL_M, PlannerGraph

__all__ = ["corridor_blocked", "links_hit_by_points", "links_hit_by_segments"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Slack on the intersection parameters, as in :func:`pico_stack.geometry.segments_intersect`:
#: touching counts.
_EPS = 1e-12


def _as_segments(segments: FloatArray) -> FloatArray:
    return np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)


def _as_points(points: FloatArray) -> FloatArray:
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


def _crossing(
    px: FloatArray,
    py: FloatArray,
    qx: FloatArray,
    qy: FloatArray,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
) -> BoolArray:
    """Whether segments ``p→q`` and ``a→b`` meet (touching counts), broadcasting coordinates.

    The parametric test with the division multiplied out: with ``d1 = q - p``, ``d2 = b - a``,
    ``w = a - p`` and ``den = d1 × d2``, the solution ``alpha = (w × d2) / den``, ``beta =
    (w × d1) / den`` lies in ``[0, 1]²`` exactly when ``(w × d2) den >= 0``, ``(w × d1) den >=
    0``, ``|w × d2| <= |den|`` and ``|w × d1| <= |den|`` (each with a slack of ``1e-12`` in
    ``alpha`` and ``beta``, so touching counts despite rounding). Parallel pairs (``den``
    within rounding of zero) meet only when collinear, and then where their extents along
    ``p→q`` overlap, as in :func:`pico_stack.geometry.segments_intersect`.
    """
    d1x, d1y = qx - px, qy - py
    d2x, d2y = bx - ax, by - ay
    wx, wy = ax - px, ay - py
    den = d1x * d2y - d1y * d2x
    na = wx * d2y - wy * d2x
    nb = wx * d1y - wy * d1x
    size = np.abs(den)
    low = -_EPS * size * size  # alpha, beta >= -eps
    high = size + _EPS * size  # |alpha|, |beta| <= 1 + eps
    hit = (na * den >= low) & (nb * den >= low) & (np.abs(na) <= high) & (np.abs(nb) <= high)
    len1_sq = d1x * d1x + d1y * d1y
    parallel = size * size <= PARALLEL_EPS**2 * (len1_sq * (d2x * d2x + d2y * d2y))
    if not parallel.any():
        return np.asarray(hit, dtype=np.bool_)
    hit &= ~parallel
    idx = np.nonzero(parallel)
    shape = den.shape

    def at(v: FloatArray | float) -> FloatArray:
        return np.asarray(np.broadcast_to(v, shape)[idx])

    # Collinear: w is parallel to d1 as well (the point a lies on the line p→q).
    w_sq = at(wx * wx + wy * wy)
    l1 = at(len1_sq)
    on_line = nb[idx] ** 2 <= PARALLEL_EPS**2 * np.maximum(w_sq * l1, 1e-300)
    if not on_line.any():
        return np.asarray(hit, dtype=np.bool_)
    # Extents of a→b along p→q, in units of |d1|; a point p→q (l1 = 0) lies on a→b when it is
    # within the rounding of a or b's span (its projection on a→b falls in [0, 1]).
    e1x, e1y, l1s = at(d1x), at(d1y), np.where(l1 > 0.0, l1, 1.0)
    t0 = (at(wx) * e1x + at(wy) * e1y) / l1s
    t1 = t0 + (at(d2x) * e1x + at(d2y) * e1y) / l1s
    overlap = (np.maximum(t0, t1) >= 0.0) & (np.minimum(t0, t1) <= 1.0)
    g2x, g2y = at(d2x), at(d2y)
    l2 = g2x * g2x + g2y * g2y
    s_on = -(at(wx) * g2x + at(wy) * g2y) / np.where(l2 > 0.0, l2, 1.0)
    na_on = na[idx] ** 2 <= PARALLEL_EPS**2 * np.maximum(w_sq * l2, 1e-300)
    point_on = (s_on >= 0.0) & (s_on <= 1.0) & (l2 > 0.0) & na_on | (w_sq == 0.0)
    sel = tuple(i[on_line] for i in idx)
    hit[sel] = np.where(l1 > 0.0, overlap, point_on)[on_line]
    return np.asarray(hit, dtype=np.bool_)


def _crossing_matrix(p: FloatArray, q: FloatArray, segments: FloatArray) -> BoolArray:
    """``(N, K)``: whether segment ``p[i]→q[i]`` ``(N, 2)`` meets ``segments[k]`` ``(K, 2, 2)``."""
    n, k = p.shape[0], segments.shape[0]
    if n == 0 or k == 0:
        return np.zeros((n, k), dtype=np.bool_)
    return _crossing(
        p[:, 0:1],
        p[:, 1:2],
        q[:, 0:1],
        q[:, 1:2],
        segments[None, :, 0, 0],
        segments[None, :, 0, 1],
        segments[None, :, 1, 0],
        segments[None, :, 1, 1],
    )


def _fan_blocked(p0: FloatArray, q: FloatArray, segments: FloatArray) -> BoolArray:
    """``(N,)``: whether the segment from the one point ``p0 (2,)`` to ``q[i]`` meets any of
    ``segments (K, 2, 2)``.

    All these segments start at ``p0``, so a wall can only cut the one to ``q[i]`` when the
    direction of ``q[i]`` lies within the arc the wall subtends from ``p0`` and the wall comes
    closer to ``p0`` than ``q[i]``; the exact test runs on those pairs only.
    """
    n = q.shape[0]
    blocked = np.zeros(n, dtype=np.bool_)
    if n == 0 or segments.shape[0] == 0:
        return blocked
    a = segments[:, 0] - p0
    b = segments[:, 1] - p0
    ang_a = np.arctan2(a[:, 1], a[:, 0])
    span = np.remainder(np.arctan2(b[:, 1], b[:, 0]) - ang_a + np.pi, 2 * np.pi) - np.pi
    lo = np.where(span >= 0.0, ang_a, ang_a + span)
    width = np.abs(span) + 1e-9
    near = point_segment_distance(p0, segments[:, 0], segments[:, 1])
    through = near <= 1e-9  # a wall through p0 may cut every direction
    d = q - p0
    ang_q = np.arctan2(d[:, 1], d[:, 0])
    dist_q = np.hypot(d[:, 0], d[:, 1])
    within = np.remainder(ang_q[:, None] - lo[None, :], 2 * np.pi) <= width[None, :]
    cand = (within | through[None, :]) & (near[None, :] <= dist_q[:, None])
    i, k = np.nonzero(cand)
    if i.size:
        hit = _crossing(
            p0[0], p0[1], q[i, 0], q[i, 1],
            segments[k, 0, 0], segments[k, 0, 1], segments[k, 1, 0], segments[k, 1, 1],
        )  # fmt: skip
        blocked[i[hit]] = True
    return blocked


def links_hit_by_segments(graph: PlannerGraph, segments: FloatArray) -> BoolArray:
    """``(E,)``: which links intersect any of ``segments (K, 2, 2)`` (m, map frame)."""
    seg = _as_segments(segments)
    out = np.zeros(graph.n_links, dtype=np.bool_)
    a = graph.positions[graph.links[:, 0]]
    b = graph.positions[graph.links[:, 1]]
    if seg.shape[0]:
        out |= _crossing_matrix(a, b, seg).any(axis=1)
    return out


def links_hit_by_points(graph: PlannerGraph, points: FloatArray) -> BoolArray:
    """``(E,)``: which links pass within ``graph.point_clearance_m`` of any of ``points (M, 2)``
    (m, map frame). Points are looked up in the graph's grid, so only nearby links are tested."""
    pts = _as_points(points)
    out = np.zeros(graph.n_links, dtype=np.bool_)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if pts.shape[0] == 0 or graph.n_links == 0:
        return out
    nx, ny = graph.grid_shape
    cell_f = np.floor((pts - graph.grid_origin) / GRID_CELL_M)
    inside = (cell_f[:, 0] >= 0) & (cell_f[:, 0] < nx) & (cell_f[:, 1] >= 0) & (cell_f[:, 1] < ny)
    if not inside.any():
        return out
    pts = pts[inside]
    cell = (cell_f[inside, 1] * nx + cell_f[inside, 0]).astype(np.int64)
    start = graph.grid_ptr[cell]
    counts = graph.grid_ptr[cell + 1] - start
    total = int(counts.sum())
    if total == 0:
        return out
    which = np.repeat(np.arange(pts.shape[0]), counts)
    offsets = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    link = graph.grid_links[np.repeat(start, counts) + offsets]
    # Distance from each point to its candidate link: foot at alpha clipped to [0, 1].
    a = graph.link_start[link]
    d = graph.link_dir[link]
    rel = pts[which] - a
    alpha = np.clip((rel[:, 0] * d[:, 0] + rel[:, 1] * d[:, 1]) * graph.link_inv_len_sq[link], 0, 1)
    ex = rel[:, 0] - alpha * d[:, 0]
    ey = rel[:, 1] - alpha * d[:, 1]
    near = ex * ex + ey * ey <= graph.point_clearance_m**2
    out[link[near]] = True
    return out


def corridor_blocked(
    start: FloatArray,
    ends: FloatArray,
    width_m: float,
    segments: FloatArray,
    points: FloatArray,
) -> BoolArray:
    """``(N,)``: whether the corridor of ``width_m`` from ``start (2,)`` to each of ``ends
    (N, 2)`` is blocked (m, map frame).

    A corridor is blocked when its centre line or one of the two lines parallel to it at
    ``width_m / 2`` on either side meets one of ``segments (K, 2, 2)``, or when one of
    ``points (M, 2)`` lies within ``width_m / 2`` of its centre line. A corridor of length zero
    (the robot on the waypoint) is the point itself.
    """
    p0 = np.asarray(start, dtype=np.float64).reshape(2)
    q = np.asarray(ends, dtype=np.float64).reshape(-1, 2)
    n = q.shape[0]
    d = q - p0
    length = np.hypot(d[:, 0], d[:, 1])
    safe = np.where(length > 1e-12, length, 1.0)
    half = 0.5 * width_m
    normal = np.where(
        (length > 1e-12)[:, None], np.stack([-d[:, 1], d[:, 0]], axis=1) / safe[:, None], 0.0
    )
    segs = _as_segments(segments)
    pts = _as_points(points)
    pts = pts[np.isfinite(pts).all(axis=1)]
    blocked = np.zeros(n, dtype=np.bool_)
    blocked |= _fan_blocked(p0, q, segs)
    if pts.shape[0]:
        open_ = np.flatnonzero(~blocked)
        near = point_segment_distance(pts[None, :, :], p0, q[open_, None, :]) <= half
        blocked[open_[near.any(axis=1)]] = True
    open_ = np.flatnonzero(~blocked)
    if segs.shape[0] and open_.size:
        side = half * normal[open_]
        p = np.concatenate([p0 + side, p0 - side])
        e = np.concatenate([q[open_] + side, q[open_] - side])
        side_hit = _crossing_matrix(p, e, segs).any(axis=1).reshape(2, -1).any(axis=0)
        blocked[open_[side_hit]] = True
    return blocked
