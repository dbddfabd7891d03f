"""Convex and concave corners of a known map, from its wall geometry, once per map.

The hospital localization of group 6, Mobile Robot Control 2020 wiki, compares the corners PICO
sees (:func:`~pico_stack.perception.split_merge.detect_corners`) with the known corners of the map.
A map corner here is where wall (or cabinet) segments meet at an angle. Segments are first split
where the end of another segment lies on them (a cabinet standing against a wall), overlapping
directions merged, and the directions leaving each junction sorted by angle.

Whether a corner is convex or concave depends on the side it is seen from, so each corner is
stored with its *viewing cone*: the directions from the corner in which a viewer must stand to see
both of its walls. Between two walls that meet at less than 180°, a viewer inside the wedge sees a
concave corner; a viewer in the opposite wedge (both directions reversed) sees the same junction as
a convex corner. A junction of two segments can so give a concave and a convex corner, a junction
of three or more only the concave corners of its wedges. Which of them exist depends on where the
free space is: a concave corner needs free space inside its wedge, a convex one free space in
front of it and solid behind it. A point is free when a ray from it crosses the map's segments an
odd number of times (majority of five rays): the maps are closed outlines of the free space, an
outer wall around the building and thick walls and cabinets as closed outlines inside it (both
bundled hospitals are). ``orientation`` is the bisector of the cone, pointing to the viewer, as for
a corner in a scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import readonly
from pico_stack.maps.model import VectorMap

__all__ = ["MapCorners", "corners_of_map", "corners_of_segments", "free_space", "in_cone"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Points closer than this (m) are one junction; a T-point closer than this to a segment splits it.
SNAP_M = 1e-6
#: Directions closer than this (rad) are one; wedges within this of 180° are straight walls.
ANGLE_EPS = 1e-3
#: How far from a corner (m) its free and solid sides are probed.
PROBE_M = 0.01
#: Directions (rad) of the parity rays, chosen off the axes so they miss vertices.
_RAY_ANGLES = (0.1, 1.3, 2.5, 3.7, 5.0)


def free_space(points: FloatArray, segments: FloatArray) -> BoolArray:
    """Whether ``points (N, 2)`` lie in the free space bounded by ``segments (S, 2, 2)``: an odd
    number of crossings along at least three of five rays."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 1, 2)
    a = segments[None, :, 0, :]
    d = segments[None, :, 1, :] - a
    w = a - p
    votes = np.zeros(p.shape[0], dtype=np.int64)
    for ang in _RAY_ANGLES:
        ux, uy = math.cos(ang), math.sin(ang)
        den = ux * d[..., 1] - uy * d[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
            al = (w[..., 0] * uy - w[..., 1] * ux) / den
        hits = (np.abs(den) > 1e-12) & (t > 0.0) & (al >= 0.0) & (al < 1.0)
        votes += hits.sum(axis=1) % 2
    return np.asarray(votes >= 3)


@dataclass(frozen=True, slots=True, eq=False)
class MapCorners:
    """Corners of a map (map frame): ``points (M, 2)`` m, ``orientation (M,)`` rad, ``convex (M,)``
    and the viewing cone from ``cone_a (M, 2)`` counter-clockwise to ``cone_b (M, 2)`` (unit
    vectors, opening below 180°)."""

    points: FloatArray
    orientation: FloatArray
    convex: BoolArray
    cone_a: FloatArray
    cone_b: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", readonly(self.points, np.float64).reshape(-1, 2))
        object.__setattr__(self, "orientation", readonly(self.orientation, np.float64))
        object.__setattr__(self, "convex", readonly(self.convex, np.bool_))
        object.__setattr__(self, "cone_a", readonly(self.cone_a, np.float64).reshape(-1, 2))
        object.__setattr__(self, "cone_b", readonly(self.cone_b, np.float64).reshape(-1, 2))

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def extended(self, other: MapCorners) -> MapCorners:
        """These corners followed by ``other``'s."""
        return MapCorners(
            np.concatenate([self.points, other.points]),
            np.concatenate([self.orientation, other.orientation]),
            np.concatenate([self.convex, other.convex]),
            np.concatenate([self.cone_a, other.cone_a]),
            np.concatenate([self.cone_b, other.cone_b]),
        )


def in_cone(cone_a: FloatArray, cone_b: FloatArray, d: FloatArray) -> BoolArray:
    """Whether offsets ``d (..., 2)`` (viewer minus corner) lie in the cones ``cone_a → cone_b``
    (``(..., 2)``, broadcasting), boundaries included."""
    ca = cone_a[..., 0] * d[..., 1] - cone_a[..., 1] * d[..., 0]
    cb = d[..., 0] * cone_b[..., 1] - d[..., 1] * cone_b[..., 0]
    return np.asarray((ca >= 0.0) & (cb >= 0.0))


def _split_at_t_points(segments: FloatArray) -> FloatArray:
    """Split every segment where an end point of another segment lies inside it."""
    ends = segments.reshape(-1, 2)
    out: list[FloatArray] = []
    for p, q in segments:
        d = q - p
        len_sq = float(d @ d)
        if len_sq <= SNAP_M * SNAP_M:
            continue
        t = (ends - p) @ d / len_sq
        foot = p + t[:, None] * d
        near = np.hypot(*(ends - foot).T) <= SNAP_M
        inner = near & (t > SNAP_M / math.sqrt(len_sq)) & (t < 1.0 - SNAP_M / math.sqrt(len_sq))
        cuts = np.unique(np.round(t[inner], 12))
        knots = [p, *(p + c * d for c in cuts), q]
        out += [np.array([knots[k], knots[k + 1]]) for k in range(len(knots) - 1)]
    return np.array(out, dtype=np.float64).reshape(-1, 2, 2)


def _wedges(dirs: list[float]) -> list[tuple[float, float]]:
    """CCW wedges ``(start, end)`` (rad) between consecutive distinct directions at a junction."""
    angles = sorted(dirs)
    uniq: list[float] = []
    for a in angles:
        if not uniq or a - uniq[-1] > ANGLE_EPS:
            uniq.append(a)
    if len(uniq) > 1 and uniq[0] + 2 * math.pi - uniq[-1] <= ANGLE_EPS:
        uniq.pop()
    n = len(uniq)
    if n < 2:
        return []
    return [(uniq[k], uniq[(k + 1) % n] + (2 * math.pi if k == n - 1 else 0.0)) for k in range(n)]


def corners_of_segments(segments: FloatArray) -> MapCorners:
    """The corners of walls ``segments (S, 2, 2)`` (m), ordered by junction position (x, then y)
    and then by orientation, so the result does not depend on the order of the segments."""
    seg = _split_at_t_points(np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2))
    junctions: dict[tuple[float, float], list[float]] = {}
    for p, q in seg:
        for a, b in ((p, q), (q, p)):
            key = (round(float(a[0]) / SNAP_M) * SNAP_M, round(float(a[1]) / SNAP_M) * SNAP_M)
            junctions.setdefault(key, []).append(math.atan2(b[1] - a[1], b[0] - a[0]))
    rows: list[tuple[float, float, float, bool, float, float]] = []
    for (x, y), dirs in sorted(junctions.items()):
        wedges = _wedges(dirs)
        small = [(s, e) for s, e in wedges if e - s < math.pi - ANGLE_EPS]
        for s, e in small:
            rows.append((x, y, (s + e) / 2.0, False, s, e))
        if len(wedges) == 2 and len(small) == 1:
            s, e = small[0]
            rows.append((x, y, (s + e) / 2.0 + math.pi, True, s + math.pi, e + math.pi))
    if rows:
        probe = np.array(
            [
                [x + s * PROBE_M * math.cos(o), y + s * PROBE_M * math.sin(o)]
                for x, y, o, _, _, _ in rows
                for s in (1.0, -1.0)
            ]
        )
        free = free_space(probe, seg).reshape(-1, 2)
        # A concave corner needs its wedge free; a convex one free in front, solid behind.
        rows = [
            r
            for r, (front, back) in zip(rows, free.tolist(), strict=True)
            if front and (not r[3] or not back)
        ]
    rows.sort(key=lambda r: (r[0], r[1], math.remainder(r[2], 2 * math.pi)))
    arr = np.array([[r[0], r[1], r[2], r[4], r[5]] for r in rows], dtype=np.float64).reshape(-1, 5)
    return MapCorners(
        arr[:, :2],
        np.remainder(arr[:, 2] + math.pi, 2 * math.pi) - math.pi,
        np.array([r[3] for r in rows], dtype=np.bool_),
        np.stack([np.cos(arr[:, 3]), np.sin(arr[:, 3])], axis=1),
        np.stack([np.cos(arr[:, 4]), np.sin(arr[:, 4])], axis=1),
    )


def corners_of_map(vmap: VectorMap) -> MapCorners:
    """The corners of ``vmap``'s walls and cabinets (doors may be open, so they are left out)."""
    return corners_of_segments(vmap.static_segments())
