"""Which points of a vector map lie outside its walls: in the open space around the building
rather than in a room, even when they are inside the map's bounding box.

A course map's walls are loose segments, not a closed ring: an escape room is open at the end of
its exit corridor, a hospital's walls stop at its doorways and a heightmap's walls are the
outlines of wall strokes. So "inside" is decided by what surrounds a point, the visibility form
of the ray-casting point-in-polygon test: from the point, :data:`RAY_COUNT` rays in evenly spaced
directions are cast against every wall, cabinet side and closed door side, and the point is
*outside* when at least half of them leave the map without meeting any. For walls that form a
closed ring this is exactly point-in-polygon (no ray escapes from inside; from outside, every
direction away from the ring, at least half of them, does). For open walls it allows openings of
up to half the view: a robot in an escape room sees out only through its exit corridor, while a
point beside the building sees the open half-plane.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pico_stack.geometry import ray_segment_distances
from pico_stack.maps.model import VectorMap

__all__ = ["RAY_COUNT", "escaping_fraction", "outside_walls"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Directions cast from a point (one every half degree).
RAY_COUNT = 720

#: Segments tested against all rays at once (bounds the memory of one test).
_SEGMENT_BLOCK = 2048


def _outlines(vector_map: VectorMap) -> FloatArray:
    """Every wall, cabinet side and closed door side as segments ``(S, 2, 2)``."""
    parts = [vector_map.wall_segments.reshape(-1, 2, 2), vector_map.cabinet_segments]
    parts += [door.segments() for door in vector_map.doors]
    return np.concatenate(parts)


def escaping_fraction(segments: ArrayLike, point: ArrayLike, rays: int = RAY_COUNT) -> float:
    """The fraction of ``rays`` evenly spaced directions from ``point (2,)`` that meet none of
    ``segments (S, 2, 2)`` (metres, map frame)."""
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    angles = np.arange(rays) * (2 * np.pi / rays)
    hit = np.zeros(rays, dtype=np.bool_)
    for start in range(0, seg.shape[0], _SEGMENT_BLOCK):
        block = seg[start : start + _SEGMENT_BLOCK]
        hit |= np.isfinite(ray_segment_distances(point, angles, block))
    return float(np.count_nonzero(~hit)) / rays


def outside_walls(vector_map: VectorMap, points: ArrayLike) -> BoolArray:
    """For each map point ``(N, 2)`` in metres: does it lie outside the map's walls (at least
    half of the directions from it meet no wall, cabinet or door; see the module docstring)?"""
    xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    segments = _outlines(vector_map)
    return np.array([escaping_fraction(segments, p) >= 0.5 for p in xy], dtype=np.bool_)
