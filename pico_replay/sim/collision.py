"""Contact between the robot footprint and the world.

2020 (tue-robotics/emc_simulator@d25f16a ``src/main.cpp``, collision check): the four corners
(±0.08, ±0.18) m of the robot frame are each tested for lying within 0.001 m of, or inside, the
wall mesh and every moving object; doors are not tested, and a contact only draws "COLLISION!":
the robot is not stopped.

Our world is made of zero-thickness segments, so a corner test alone would let a thin wall pass
between two corners. In addition to the corner test (a corner within ``contact_distance`` of a
segment, or inside a solid polygon: cabinet, static box, moving object) we therefore count a
footprint edge that crosses a segment, and a segment end point inside the footprint. That
addition is ours, not 2020's.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pico_replay.sim.config import SimConfig
from pico_replay.sim.shapes import points_in_polygon
from pico_stack.geometry import Pose2, point_segment_distance, segments_intersect

__all__ = ["footprint_corners", "footprint_radius", "footprint_touches"]

FloatArray = NDArray[np.float64]


def footprint_radius(config: SimConfig) -> float:
    """Distance from the robot centre to a footprint corner."""
    return math.hypot(config.footprint_half_length_m, config.footprint_half_width_m)


def footprint_corners(pose: Pose2, config: SimConfig) -> FloatArray:
    """The four footprint corners ``(4, 2)`` in the world frame, in outline order."""
    hl, hw = config.footprint_half_length_m, config.footprint_half_width_m
    return pose.apply(np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]))


def footprint_touches(
    pose: Pose2, segments: FloatArray, solids: tuple[FloatArray, ...], config: SimConfig
) -> bool:
    """Whether the footprint at ``pose`` touches any of ``segments (K, 2, 2)`` or lies (a corner)
    inside any polygon of ``solids``. Pass only the segments near the robot."""
    corners = footprint_corners(pose, config)
    if segments.shape[0]:
        a, b = segments[None, :, 0], segments[None, :, 1]
        if bool(
            (point_segment_distance(corners[:, None], a, b) <= config.contact_distance_m).any()
        ):
            return True
        nxt = corners[[1, 2, 3, 0]]
        if bool(segments_intersect(corners[:, None], nxt[:, None], a, b).any()):
            return True
        ends = segments.reshape(-1, 2)
        c, s = math.cos(pose.a), math.sin(pose.a)
        rx, ry = ends[:, 0] - pose.x, ends[:, 1] - pose.y
        lx, ly = c * rx + s * ry, c * ry - s * rx
        inside = (np.abs(lx) <= config.footprint_half_length_m) & (
            np.abs(ly) <= config.footprint_half_width_m
        )
        if bool(inside.any()):
            return True
    return any(bool(points_in_polygon(corners, poly).any()) for poly in solids)
