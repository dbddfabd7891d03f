"""Perception: lines, corners and gaps of one laser scan, in the robot frame (group 6, 2020)."""

from __future__ import annotations

from pico_stack.perception.features import Corner, Features, Gap, Line, ScanPoints, Vec2
from pico_stack.perception.split_merge import (
    SplitMergePerception,
    detect_corners,
    detect_gaps,
    perceive,
    scan_points,
    split_edges,
    split_runs,
)

__all__ = [
    "Corner",
    "Features",
    "Gap",
    "Line",
    "ScanPoints",
    "SplitMergePerception",
    "Vec2",
    "detect_corners",
    "detect_gaps",
    "perceive",
    "scan_points",
    "split_edges",
    "split_runs",
]
