"""Low-level control of the escape-room stack: drive to a point, follow a wall, cap the speeds.

``go_to_point`` and ``follow_wall`` are the ``GoToPoint()`` and ``FollowWall()`` functions of the
group 6, Mobile Robot Control 2020 wiki. ``GoToPoint`` steers towards a point given in robot
coordinates and only turns on the spot when the angle to it is above a tunable angle; the target is
renewed every tick, so drift never accumulates. ``FollowWall`` builds that target from two
distances: from the wall to the destination point and from PICO to the destination point, so PICO
approaches the wall on a smooth curve and then runs parallel to it. The caps are those of the 2020
base (tue-robotics/emc_simulator@d25f16a ``src/main.cpp``: |vx|, |vy| ≤ 0.5 m/s, |va| ≤ 1.2 rad/s).
The base is holonomic in 2020, so PICO translates straight at the target while it turns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import Command
from pico_stack.params import ControlParams, FollowWallParams
from pico_stack.perception.features import Line, ScanPoints, Vec2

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

FloatArray = NDArray[np.float64]

#: The 2020 collision footprint: corners (±0.08, ±0.18) m (emc_simulator@d25f16a main.cpp).
FOOTPRINT_HALF_LENGTH_M = 0.08
FOOTPRINT_HALF_WIDTH_M = 0.18


@dataclass(frozen=True, slots=True)
class Objective:
    """What strategy asks of control this tick: ``stop``; ``point``: go to ``point`` (robot
    frame, m); ``wall``: follow ``wall``."""

    kind: Literal["stop", "point", "wall"]
    point: Vec2 | None = None
    wall: Line | None = None

    @classmethod
    def stop(cls) -> Objective:
        return cls("stop")

    @classmethod
    def go_to(cls, point: Vec2) -> Objective:
        return cls("point", point=point)

    @classmethod
    def follow(cls, wall: Line) -> Objective:
        return cls("wall", wall=wall)


def cap_speeds(
    vx: float, vy: float, va: float, params: ControlParams
) -> tuple[float, float, float]:
    """Scale the translation (keeping its direction) so each axis is within its cap, and clip the
    turn rate. m/s, m/s, rad/s in the robot frame."""
    scale = 1.0
    if abs(vx) > params.max_vx:
        scale = params.max_vx / abs(vx)
    if abs(vy) * scale > params.max_vy:
        scale = params.max_vy / abs(vy) if params.max_vy > 0.0 else 0.0
    va_c = max(-params.max_va, min(params.max_va, va))
    return vx * scale, vy * scale if params.max_vy > 0.0 else 0.0, va_c


def go_to_point(target: Vec2, params: ControlParams) -> Command:
    """Base reference towards ``target`` (robot frame, m). Turns on the spot while the angle to
    the target exceeds ``turn_in_place_angle``; otherwise translates towards it with a speed
    proportional to its distance while turning to face it."""
    x, y = target
    dist = math.hypot(x, y)
    if dist < 1e-6:
        return Command()
    angle = math.atan2(y, x)
    va = params.gain_a * angle
    if abs(angle) > params.turn_in_place_angle:
        _, _, va = cap_speeds(0.0, 0.0, va, params)
        return Command(0.0, 0.0, va)
    speed = params.gain_v * dist
    vx, vy, va = cap_speeds(speed * x / dist, speed * y / dist, va, params)
    return Command(vx, vy, va)


def follow_wall(wall: Line, params: FollowWallParams) -> Vec2:
    """The destination point (robot frame, m) for following ``wall``.

    With ``F`` the foot of the perpendicular from PICO on the wall's line and ``n`` the unit
    normal from the wall towards PICO, ``Q = F + wall_distance * n`` lies on the line parallel to
    the wall at the wanted distance; the destination is the point of that line ``lookahead`` from
    PICO in the direction of travel (``Q`` itself when PICO is farther than ``lookahead`` from
    it). Lines run counter-clockwise around PICO, so travelling from ``begin`` to ``end`` keeps
    the wall on PICO's right.
    """
    (ax, ay), (bx, by) = wall.begin, wall.end
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    if length == 0.0:
        return (0.0, 0.0)
    tx, ty = dx / length, dy / length
    if params.side == "left":
        tx, ty = -tx, -ty
    along = -(ax * tx + ay * ty)
    fx, fy = ax + along * tx, ay + along * ty
    fd = math.hypot(fx, fy)
    if fd > 1e-9:
        nx, ny = -fx / fd, -fy / fd
    else:  # on the wall's line: step to the side the wall keeps free
        nx, ny = (ty, -tx) if params.side == "left" else (-ty, tx)
    qx, qy = fx + params.wall_distance * nx, fy + params.wall_distance * ny
    q_sq = qx * qx + qy * qy
    s = math.sqrt(max(params.lookahead * params.lookahead - q_sq, 0.0))
    return (qx + s * tx, qy + s * ty)


def keep_clear(command: Command, x: FloatArray, y: FloatArray, params: ControlParams) -> Command:
    """Push the command away from scan points ``x, y (N,)`` (robot frame, m) that come within
    ``safety_distance`` of the footprint rectangle, and remove the velocity component towards
    them, so PICO slides along a wall it grazes instead of hitting it."""
    margin = params.safety_distance
    if margin <= 0.0 or x.size == 0:
        return command
    hl, hw = FOOTPRINT_HALF_LENGTH_M, FOOTPRINT_HALF_WIDTH_M
    ex = np.maximum(np.abs(x) - hl, 0.0)
    ey = np.maximum(np.abs(y) - hw, 0.0)
    gap = np.sqrt(ex * ex + ey * ey)
    close = np.flatnonzero(gap < margin)
    if close.size == 0:
        return command
    vx, vy = command.vx, command.vy
    push_x = push_y = 0.0
    for k in close[np.argsort(gap[close], kind="stable")][:16]:
        gx = math.copysign(float(ex[k]), float(x[k]))
        gy = math.copysign(float(ey[k]), float(y[k]))
        g = math.hypot(gx, gy)
        if g < 1e-9:
            continue
        ux, uy = gx / g, gy / g  # from the footprint towards the point
        toward = vx * ux + vy * uy
        if toward > 0.0:
            vx -= toward * ux
            vy -= toward * uy
        depth = (margin - g) / margin
        push_x -= depth * ux
        push_y -= depth * uy
    push = math.hypot(push_x, push_y)
    if push > 1.0:
        push_x, push_y = push_x / push, push_y / push
    vx += 0.5 * params.max_vx * push_x
    vy += 0.5 * params.max_vx * push_y
    vx, vy, va = cap_speeds(vx, vy, command.va, params)
    return Command(vx, vy, va, command.speak, command.open_door)


@dataclass(frozen=True, slots=True)
class EscapeControl:
    """The registered control component: turns an :class:`Objective` into a base reference,
    with :func:`keep_clear` applied against the usable scan points when given."""

    params: ControlParams

    def __call__(self, objective: Objective, points: ScanPoints | None = None) -> Command:
        if objective.kind == "point" and objective.point is not None:
            cmd = go_to_point(objective.point, self.params)
        elif objective.kind == "wall" and objective.wall is not None:
            cmd = go_to_point(follow_wall(objective.wall, self.params.follow_wall), self.params)
        else:
            return Command()
        if points is not None:
            cmd = keep_clear(cmd, points.x, points.y, self.params)
        return cmd
