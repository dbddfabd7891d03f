"""Sliding doors as in the 2020 simulator (tue-robotics/emc_simulator@d25f16a ``src/main.cpp``,
door handling after the collision test; ``src/heightmap.cpp`` builds the door boxes).

A door is a box that, once opened, slides along its own length at 0.3 m/s and stops after one
door length; it never rotates and opens only once. An ``open_door`` request opens every closed
door whose centre frame (x along the door) contains the robot centre within ``|x| <= length / 2``
and ``|y| <= 1 m``. The laser sees a door at its current position; the 2020 collision test does not
include doors, and neither does ours.

Within a cycle a request is handled before the doors move, so a door requested in cycle ``k`` has
slid ``0.3 * dt`` at the end of cycle ``k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from pico_replay.sim.config import SimConfig
from pico_stack.maps.model import Door

__all__ = ["DoorState", "advance_door", "door_in_reach", "initial_door_state", "request_door"]


@dataclass(frozen=True, slots=True)
class DoorState:
    """``offset_m`` slid so far (0 = closed, ``length`` = fully open); ``opening`` while it slides;
    ``triggered`` once it has started opening (or was open from the start)."""

    offset_m: float = 0.0
    opening: bool = False
    triggered: bool = False


def initial_door_state(door: Door, is_open: bool) -> DoorState:
    """A door at the start of a run: closed, or fully slid open."""
    if is_open:
        return DoorState(offset_m=door.length_m, opening=False, triggered=True)
    return DoorState()


def door_in_reach(door: Door, x: float, y: float, config: SimConfig) -> bool:
    """Whether a robot centred at ``(x, y)`` may open ``door`` (its closed centre frame)."""
    c, s = math.cos(door.heading_rad), math.sin(door.heading_rad)
    rx, ry = x - float(door.center[0]), y - float(door.center[1])
    along = c * rx + s * ry
    across = -s * rx + c * ry
    return abs(along) <= door.length_m / 2 and abs(across) <= config.door_reach_m


def request_door(door: Door, state: DoorState, x: float, y: float, config: SimConfig) -> DoorState:
    """Handle an ``open_door`` request from a robot at ``(x, y)``."""
    if state.triggered or not door_in_reach(door, x, y, config):
        return state
    return replace(state, opening=True, triggered=True)


def advance_door(door: Door, state: DoorState, dt_s: float, config: SimConfig) -> DoorState:
    """Slide an opening door for one cycle; it stops after one door length."""
    if not state.opening:
        return state
    offset = state.offset_m + config.door_speed_mps * dt_s
    if offset >= door.length_m:
        return DoorState(offset_m=door.length_m, opening=False, triggered=True)
    return replace(state, offset_m=offset)
