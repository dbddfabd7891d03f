"""Control: drive towards a point, follow a wall, respect the base's speed caps (group 6, 2020)."""

from __future__ import annotations

from pico_stack.control.motion import (
    FOOTPRINT_HALF_LENGTH_M,
    FOOTPRINT_HALF_WIDTH_M,
    EscapeControl,
    Objective,
    cap_speeds,
    follow_wall,
    go_to_point,
    keep_clear,
)

__all__ = [
    "FOOTPRINT_HALF_LENGTH_M",
    "FOOTPRINT_HALF_WIDTH_M",
    "EscapeControl",
    "Objective",
    "cap_speeds",
    "follow_wall",
    "go_to_point",
    "keep_clear",
]
