"""Test support for the simulator: a slow, obvious reference ray caster and small maps."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pico_stack.geometry import Pose2
from pico_stack.maps.model import MissionKind, Scenario, VectorMap

FloatArray = NDArray[np.float64]


def reference_ranges(
    pose: Pose2,
    segments: FloatArray,
    *,
    num_beams: int = 1000,
    angle_min: float = -2.0,
    angle_max: float = 2.0,
    range_max: float = 10.0,
) -> list[float]:
    """One beam at a time, one segment at a time, in the world frame: skip a segment whose closest
    point is beyond ``range_max`` (geolib2's quirk), else solve ``o + t u = a + alpha (b - a)``."""
    increment = (angle_max - angle_min) / (num_beams - 1)
    out: list[float] = []
    for i in range(num_beams):
        theta = pose.a + angle_min + i * increment
        ux, uy = math.cos(theta), math.sin(theta)
        best = math.inf
        for (ax, ay), (bx, by) in segments.tolist():
            dx, dy = bx - ax, by - ay
            len_sq = dx * dx + dy * dy
            s = 0.0 if len_sq == 0 else ((pose.x - ax) * dx + (pose.y - ay) * dy) / len_sq
            s = min(max(s, 0.0), 1.0)
            if math.hypot(ax + s * dx - pose.x, ay + s * dy - pose.y) > range_max:
                continue
            den = ux * dy - uy * dx
            if abs(den) <= 1e-12:
                continue
            wx, wy = ax - pose.x, ay - pose.y
            t = (wx * dy - wy * dx) / den
            alpha = (wx * uy - wy * ux) / den
            if t >= 0 and 0 <= alpha <= 1:
                best = min(best, t)
        out.append(best)
    return out


def map_of_segments(segments: FloatArray | list[list[list[float]]], **kwargs: object) -> VectorMap:
    """A VectorMap whose walls are exactly ``segments (W, 2, 2)``."""
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    points = seg.reshape(-1, 2)
    return VectorMap("test", points, np.arange(len(points)).reshape(-1, 2), **kwargs)  # type: ignore[arg-type]


def square_room(half_m: float = 2.0) -> list[list[list[float]]]:
    """Walls of a square room ``[-half, half]²`` centred on the origin."""
    h = half_m
    corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
    return [[list(corners[i]), list(corners[(i + 1) % 4])] for i in range(4)]


def scenario_of(vmap: VectorMap, start: Pose2 | None = None, **kwargs: object) -> Scenario:
    """A drive scenario on ``vmap`` starting at ``start`` (default: the origin)."""
    start = Pose2() if start is None else start
    return Scenario("test", vmap, MissionKind.drive, start=start, **kwargs)  # type: ignore[arg-type]
