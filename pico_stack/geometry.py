"""Planar geometry shared by the stack and the simulator.

SE(2) poses and transforms, angle wrapping, and vectorized segment–segment and ray–segment
intersection. Intersections use the parametric form of the group 6 (2020) wiki: a segment is
``p + alpha * (q - p)`` with ``0 <= alpha <= 1``; equating two such forms gives a 2x2 linear system
whose determinant is the 2D cross product of the directions. A zero determinant means the lines
are parallel; they intersect only when also collinear, and then only where their extents overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Pose2",
    "cross2",
    "point_segment_distance",
    "polygon_self_intersection",
    "ray_segment_distances",
    "segments_intersect",
    "segments_intersect_any",
    "transform_points",
    "wrap_angle",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Relative tolerance under which two directions count as parallel.
PARALLEL_EPS = 1e-12


def wrap_angle(angle_rad: ArrayLike) -> FloatArray:
    """Wrap angles to ``(-pi, pi]``, element-wise."""
    a = np.asarray(angle_rad, dtype=np.float64)
    wrapped = np.remainder(a + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped == -np.pi, np.pi, wrapped)


def wrap(angle_rad: float) -> float:
    """Scalar :func:`wrap_angle`."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True, slots=True)
class Pose2:
    """A rigid transform in the plane, ``parent_from_child``: x, y in metres, yaw ``a`` in rad."""

    x: float = 0.0
    y: float = 0.0
    a: float = 0.0

    def compose(self, other: Pose2) -> Pose2:
        """``self * other``: apply ``other`` in this pose's frame."""
        c, s = math.cos(self.a), math.sin(self.a)
        return Pose2(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap(self.a + other.a),
        )

    def inverse(self) -> Pose2:
        c, s = math.cos(self.a), math.sin(self.a)
        return Pose2(-c * self.x - s * self.y, s * self.x - c * self.y, wrap(-self.a))

    def between(self, other: Pose2) -> Pose2:
        """``self⁻¹ * other``: ``other`` expressed in this pose's frame."""
        return self.inverse().compose(other)

    def apply(self, points: ArrayLike) -> FloatArray:
        """Map points ``(..., 2)`` from the child frame into the parent frame."""
        return transform_points(self, points)

    def as_array(self) -> FloatArray:
        return np.array([self.x, self.y, self.a])


def transform_points(pose: Pose2, points: ArrayLike) -> FloatArray:
    """Map points of shape ``(..., 2)`` from the child frame of ``pose`` into its parent frame."""
    p = np.asarray(points, dtype=np.float64)
    c, s = math.cos(pose.a), math.sin(pose.a)
    out = np.empty_like(p)
    out[..., 0] = pose.x + c * p[..., 0] - s * p[..., 1]
    out[..., 1] = pose.y + s * p[..., 0] + c * p[..., 1]
    return out


def cross2(u: ArrayLike, v: ArrayLike) -> FloatArray:
    """2D cross product ``u_x v_y - u_y v_x`` over the last axis."""
    a = np.asarray(u, dtype=np.float64)
    b = np.asarray(v, dtype=np.float64)
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def segments_intersect(
    p: ArrayLike, q: ArrayLike, r: ArrayLike, s: ArrayLike, *, eps: float = 1e-12
) -> BoolArray:
    """Whether segments ``p→q`` and ``r→s`` intersect (touching counts), broadcasting over leading
    axes. Points are ``(..., 2)``. Solves ``p + alpha (q - p) = r + beta (s - r)``; parallel pairs
    intersect only when collinear with overlapping extents.
    """
    p_ = np.asarray(p, dtype=np.float64)
    q_ = np.asarray(q, dtype=np.float64)
    r_ = np.asarray(r, dtype=np.float64)
    s_ = np.asarray(s, dtype=np.float64)
    d1 = q_ - p_
    d2 = s_ - r_
    w = r_ - p_
    den = cross2(d1, d2)
    scale = np.maximum(np.hypot(d1[..., 0], d1[..., 1]) * np.hypot(d2[..., 0], d2[..., 1]), 1e-300)
    parallel = np.abs(den) <= PARALLEL_EPS * scale
    safe = np.where(parallel, 1.0, den)
    alpha = cross2(w, d2) / safe
    beta = cross2(w, d1) / safe
    crossing = (alpha >= -eps) & (alpha <= 1 + eps) & (beta >= -eps) & (beta <= 1 + eps)

    # Parallel: collinear when w is parallel to d1 too; then project r and s onto p→q.
    len1_sq = np.einsum("...i,...i->...", d1, d1)
    collinear = np.abs(cross2(w, d1)) <= PARALLEL_EPS * np.maximum(
        np.hypot(w[..., 0], w[..., 1]) * np.sqrt(len1_sq), 1e-300
    )
    safe_len = np.where(len1_sq > 0, len1_sq, 1.0)
    t0 = np.einsum("...i,...i->...", w, d1) / safe_len
    t1 = np.einsum("...i,...i->...", s_ - p_, d1) / safe_len
    lo = np.minimum(t0, t1)
    hi = np.maximum(t0, t1)
    overlap = (hi >= -eps) & (lo <= 1 + eps)
    # A degenerate first segment (a point) lies on the second when it is within eps of it.
    point_on = point_segment_distance(p_, r_, s_) <= eps
    parallel_hit = np.where(len1_sq > 0, collinear & overlap, point_on)
    return np.asarray(np.where(parallel, parallel_hit, crossing), dtype=np.bool_)


def segments_intersect_any(
    p: ArrayLike, q: ArrayLike, walls: ArrayLike, *, eps: float = 1e-12
) -> BoolArray:
    """For each segment ``p[i]→q[i]`` ``(N, 2)``: does it meet any of ``walls (M, 2, 2)``?"""
    p_ = np.asarray(p, dtype=np.float64).reshape(-1, 1, 2)
    q_ = np.asarray(q, dtype=np.float64).reshape(-1, 1, 2)
    w = np.asarray(walls, dtype=np.float64).reshape(1, -1, 2, 2)
    if w.shape[1] == 0:
        return np.zeros(p_.shape[0], dtype=np.bool_)
    hits = segments_intersect(p_, q_, w[..., 0, :], w[..., 1, :], eps=eps)
    return np.asarray(hits.any(axis=1), dtype=np.bool_)


def polygon_self_intersection(
    polygon: ArrayLike, *, eps: float = 1e-9, chunk_pairs: int = 1 << 18
) -> tuple[int, int] | None:
    """The first pair ``(i, j)``, ``i < j``, in order of ``i`` then ``j``, of non-adjacent edges
    of the closed polygon ``(K, 2)`` that meet (touching counts, as :func:`segments_intersect`
    with ``eps``); ``None`` when there is none. Edge ``i`` runs from corner ``i`` to corner
    ``i + 1`` (the last one back to corner 0).

    A sweep over x prunes the pairs: edges sorted by the left end of their bounding boxes
    (padded by the tolerance), each is paired only with the later edges that start before it
    ends and whose y ranges overlap; the remaining pairs are tested vectorized, at most
    ``chunk_pairs`` at a time. The result is that of testing every pair, in
    ``O(K log K + pairs)``.
    """
    a = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    k = a.shape[0]
    if k < 4:
        return None  # every two edges of a triangle are adjacent
    b = np.roll(a, -1, axis=0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    span = float(np.max(hi.max(axis=0) - lo.min(axis=0)))
    pad = eps * (np.hypot(*(b - a).T) + span) + 1e-300
    lo, hi = lo - pad[:, None], hi + pad[:, None]
    order = np.argsort(lo[:, 0], kind="stable")
    ends = np.searchsorted(lo[order, 0], hi[order, 0], side="right")
    counts = np.maximum(ends - np.arange(k) - 1, 0)
    first = np.cumsum(counts) - counts  # pair number of each sorted edge's first candidate
    best: int | None = None
    start = 0
    while start < k:
        stop = max(int(np.searchsorted(first, first[start] + chunk_pairs, side="left")), start + 1)
        n = counts[start:stop]
        pos = np.repeat(np.arange(start, stop), n)
        pairs = pos + 1 + (np.arange(pos.size) - np.repeat(first[start:stop] - first[start], n))
        i, j = order[pos], order[pairs]
        keep = (lo[i, 1] <= hi[j, 1]) & (lo[j, 1] <= hi[i, 1])
        i, j = np.minimum(i[keep], j[keep]), np.maximum(i[keep], j[keep])
        keep = (j - i > 1) & ~((i == 0) & (j == k - 1))
        i, j = i[keep], j[keep]
        hit = segments_intersect(a[i], b[i], a[j], b[j], eps=eps)
        if bool(hit.any()):
            code = int((i[hit] * k + j[hit]).min())
            best = code if best is None else min(best, code)
        start = stop
    return None if best is None else divmod(best, k)


def point_segment_distance(points: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Euclidean distance from ``points (..., 2)`` to segments ``a→b (..., 2)``, broadcasting."""
    p = np.asarray(points, dtype=np.float64)
    a_ = np.asarray(a, dtype=np.float64)
    b_ = np.asarray(b, dtype=np.float64)
    d = b_ - a_
    len_sq = np.einsum("...i,...i->...", d, d)
    t = np.einsum("...i,...i->...", p - a_, d) / np.where(len_sq > 0, len_sq, 1.0)
    t = np.clip(np.where(len_sq > 0, t, 0.0), 0.0, 1.0)
    closest = a_ + t[..., None] * d
    diff = p - closest
    return np.asarray(np.hypot(diff[..., 0], diff[..., 1]))


def ray_segment_distances(
    origin: ArrayLike, angles_rad: ArrayLike, segments: ArrayLike, *, no_hit: float = np.inf
) -> FloatArray:
    """Distance along each ray from ``origin (2,)`` at ``angles_rad (N,)`` (world frame) to the
    nearest of ``segments (M, 2, 2)``; ``no_hit`` where a ray meets none.

    Ray ``o + t u`` (t >= 0) against segment ``a + alpha (b - a)``: ``t = cross(a - o, d) /
    cross(u, d)``, ``alpha = cross(a - o, u) / cross(u, d)``. A ray parallel to a segment is treated
    as missing it (a grazing ray along a wall face returns the next wall, as a real scanner would).
    Memory is ``O(N * M)``; callers with many segments pass a pre-culled subset.
    """
    o = np.asarray(origin, dtype=np.float64).reshape(2)
    ang = np.asarray(angles_rad, dtype=np.float64).reshape(-1)
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    out = np.full(ang.shape[0], no_hit, dtype=np.float64)
    if seg.shape[0] == 0 or ang.shape[0] == 0:
        return out
    ux = np.cos(ang)[:, None]
    uy = np.sin(ang)[:, None]
    ax = seg[None, :, 0, 0] - o[0]
    ay = seg[None, :, 0, 1] - o[1]
    dx = seg[None, :, 1, 0] - seg[None, :, 0, 0]
    dy = seg[None, :, 1, 1] - seg[None, :, 0, 1]
    den = ux * dy - uy * dx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * dy - ay * dx) / den
        alpha = (ax * uy - ay * ux) / den
    valid = (np.abs(den) > PARALLEL_EPS) & (t >= 0.0) & (alpha >= 0.0) & (alpha <= 1.0)
    t = np.where(valid, t, np.inf)
    best = t.min(axis=1)
    hit = np.isfinite(best)
    out[hit] = best[hit]
    return out
