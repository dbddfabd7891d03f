"""Small planar shapes the simulator is made of: boxes, polygon outlines, point-in-polygon."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["box_polygon", "points_in_polygon", "polygon_segments", "segments_cross"]

Point = tuple[float, float]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def box_polygon(
    x: float, y: float, heading_rad: float, length_m: float, width_m: float
) -> FloatArray:
    """Corners ``(4, 2)`` (counter-clockwise) of a ``length_m`` × ``width_m`` box centred at
    ``(x, y)`` whose length lies along ``heading_rad``."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    hl, hw = length_m / 2, width_m / 2
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    out = np.empty((4, 2))
    out[:, 0] = x + c * local[:, 0] - s * local[:, 1]
    out[:, 1] = y + s * local[:, 0] + c * local[:, 1]
    return out


def polygon_segments(polygon: FloatArray) -> FloatArray:
    """The closed outline ``(K, 2, 2)`` of corners ``(K, 2)``."""
    return np.stack([polygon, np.roll(polygon, -1, axis=0)], axis=1)


def points_in_polygon(points: FloatArray, polygon: FloatArray) -> BoolArray:
    """Whether each of ``points (N, 2)`` lies strictly inside ``polygon (K, 2)`` (even–odd rule)."""
    px = points[:, None, 0]
    py = points[:, None, 1]
    ax, ay = polygon[None, :, 0], polygon[None, :, 1]
    bx, by = np.roll(polygon[:, 0], -1)[None, :], np.roll(polygon[:, 1], -1)[None, :]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    crossings = straddles & (px < x_cross)
    return np.asarray(crossings.sum(axis=1) % 2 == 1, dtype=np.bool_)


def segments_cross(p: Point, q: Point, a: Point, b: Point) -> bool:
    """Whether segment ``p → q`` meets segment ``a → b`` (touching counts; collinear overlapping
    segments count). Scalar version of :func:`pico_stack.geometry.segments_intersect`."""

    def orient(u: Point, v: Point, w: Point) -> float:
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])

    def within(u: Point, v: Point, w: Point) -> bool:
        return min(u[0], v[0]) <= w[0] <= max(u[0], v[0]) and min(u[1], v[1]) <= w[1] <= max(
            u[1], v[1]
        )

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return (
        (d1 == 0 and within(a, b, p))
        or (d2 == 0 and within(a, b, q))
        or (d3 == 0 and within(p, q, a))
        or (d4 == 0 and within(p, q, b))
    )
