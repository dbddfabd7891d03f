"""Control: drive towards a point, follow a wall, respect the base's speed caps, and the hospital
stack's potential field (group 6, 2020)."""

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
from pico_stack.control.potential_field import PotentialField, potential_field

__all__ = [
    "FOOTPRINT_HALF_LENGTH_M",
    "FOOTPRINT_HALF_WIDTH_M",
    "EscapeControl",
    "Objective",
    "PotentialField",
    "cap_speeds",
    "follow_wall",
    "go_to_point",
    "keep_clear",
    "potential_field",
]
