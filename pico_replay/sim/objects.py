"""Moving objects as in the 2020 simulator (tue-robotics/emc_simulator@d25f16a
``src/moving_object.h``, ``src/main.cpp`` moving-object update).

An object is a ``length × width`` box (length along its own x) that keeps its heading. It starts
when the robot centre comes within ``trigger_radius`` of the object centre, then moves straight
towards its target at ``velocity``. It pauses while the robot centre is within
``½·√(length² + width²) + 0.3`` m of the object centre. When it is within 0.1 m of its target it
stops for good, or, with ``repeat``, swaps start and target and goes back (ping-pong). The laser
sees it and it counts in the collision test.

Choices of ours where the source leaves room: distances compare with ``<=`` for the trigger and
``<`` for the pause; a step never overshoots the target (it is clamped to the remaining distance);
the object is not snapped onto the target on arrival. The trigger is checked before the move in
the same cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pico_replay.sim.config import SimConfig
from pico_stack.maps.model import MovingObject

__all__ = ["ObjectState", "initial_object_state", "pause_radius", "step_object"]


@dataclass(frozen=True, slots=True)
class ObjectState:
    """Position of a moving object, the leg it is on (``origin`` → ``target``) and its phase."""

    x: float
    y: float
    origin: tuple[float, float]
    target: tuple[float, float]
    started: bool = False
    finished: bool = False


def initial_object_state(obj: MovingObject) -> ObjectState:
    return ObjectState(
        x=obj.init_pose.x,
        y=obj.init_pose.y,
        origin=(obj.init_pose.x, obj.init_pose.y),
        target=(obj.final_pose.x, obj.final_pose.y),
    )


def pause_radius(obj: MovingObject, config: SimConfig) -> float:
    """Robot–object centre distance under which the object waits."""
    return 0.5 * math.hypot(obj.length_m, obj.width_m) + config.object_pause_margin_m


def step_object(
    obj: MovingObject,
    state: ObjectState,
    robot_x: float,
    robot_y: float,
    *,
    dt_s: float,
    config: SimConfig,
) -> tuple[ObjectState, bool]:
    """One cycle of ``obj`` with the robot centre at ``(robot_x, robot_y)``. Returns the new state
    and whether the object was triggered in this cycle."""
    if state.finished:
        return state, False
    robot_dist = math.hypot(robot_x - state.x, robot_y - state.y)
    triggered_now = False
    if not state.started:
        if robot_dist > obj.trigger_radius_m:
            return state, False
        triggered_now = True
    if robot_dist < pause_radius(obj, config):
        return ObjectState(state.x, state.y, state.origin, state.target, True, False), triggered_now
    tx, ty = state.target
    ex, ey = tx - state.x, ty - state.y
    remaining = math.hypot(ex, ey)
    step = min(obj.velocity_mps * dt_s, remaining)
    if remaining > 0.0:
        x = state.x + step * ex / remaining
        y = state.y + step * ey / remaining
    else:
        x, y = state.x, state.y
    if math.hypot(tx - x, ty - y) <= config.object_arrive_m:
        if obj.repeat:
            return ObjectState(x, y, state.target, state.origin, True, False), triggered_now
        return ObjectState(x, y, state.origin, state.target, True, True), triggered_now
    return ObjectState(x, y, state.origin, state.target, True, False), triggered_now
