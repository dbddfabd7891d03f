"""Local planning of the hospital stack: the potential field of group 6 (Mobile Robot Control 2020
wiki, Control → Local path planning - Potential field).

"A potential force is created by the sum of an attractive force, coming from the target location,
and a repulsive force field, coming from LRF data points around the robot. Every LRF point which is
inside the potential field radius (... 70 cm) is taken into account creating a repulsive force
vector": ``F = c · (d − ρ)⁻²`` with ``c = 2·10⁶``, ``d`` the point's distance and ``ρ`` the
personal space, a circle of 10 cm plus half PICO's width (the wiki's "radius robot + personal
space": one radius, 0.28 m for PICO's 0.36 m). The force points from the LRF point to the robot
and is "split into the vector in x and in y direction". "The attractive field has a linear decay
towards the goal": the attraction is proportional to the distance to the target; we saturate it
at PICO's maximum forward speed (as a velocity), so a target far away cannot pull PICO into the
personal space of a wall in between. The sum is capped: forwards and sideways at PICO's maximum
speed, backwards at 0.1 times it.

How the force becomes a velocity, and the attraction's size, the wiki leaves open; see
:class:`~pico_stack.params.PotentialFieldParams`. The translation is scaled, keeping its
direction, so that the forward and sideways caps hold; a backward component over its cap is then
clipped on its own, so PICO still slides sideways away from what is ahead of it.

Heading (not in the wiki's field, which only moves PICO): PICO turns to face the target while it
drives (the LRF sees ±2 rad ahead, so it keeps seeing where it goes), or to a given heading
(``heading_rad``, robot frame) such as the cabinet's at a cabinet waypoint, at
``heading_gain_per_s`` per radian of error within the turn-rate cap. Within
``ALIGN_RADIUS_M`` of the target without a given heading it keeps its heading.

Everything is in the robot frame: x forward, y left, metres, seconds, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import Command, LaserScan
from pico_stack.geometry import wrap
from pico_stack.params import PotentialFieldParams, RobotParams

__all__ = [
    "ALIGN_RADIUS_M",
    "PotentialField",
    "cap_field_velocity",
    "personal_space_m",
    "potential_field",
    "repulsive_force",
    "scan_points",
]

FloatArray = NDArray[np.float64]

#: Closer than this to the target (m) "the direction of the target" is noise: keep the heading.
ALIGN_RADIUS_M = 0.05


def personal_space_m(params: PotentialFieldParams, robot: RobotParams) -> float:
    """ρ: the personal-space radius (m), ``personal_margin_m`` plus half PICO's width."""
    return params.personal_margin_m + 0.5 * robot.width_m


def scan_points(
    scan: LaserScan, params: PotentialFieldParams, within_m: float = math.inf
) -> tuple[FloatArray, FloatArray]:
    """The usable returns of ``scan`` as points ``x, y (K,)`` (m, robot frame): finite, at least
    ``max(min_range_m, range_min)``, at most ``range_max`` and at most ``within_m``."""
    r = scan.ranges
    lo = max(params.min_range_m, scan.range_min)
    hi = min(scan.range_max, within_m)
    idx = np.flatnonzero((r >= lo) & (r <= hi))  # NaN compares false: dropped
    angles = scan.angle_min + scan.angle_increment * idx
    rr = r[idx].astype(np.float64)
    return rr * np.cos(angles), rr * np.sin(angles)


def repulsive_force(
    x: FloatArray, y: FloatArray, params: PotentialFieldParams, robot: RobotParams
) -> tuple[float, float]:
    """Sum of ``c (d − ρ)⁻²`` over the points ``x, y (K,)`` (robot frame, m) within
    ``radius_m``, each pointing from the point to the robot; ``d − ρ`` clamped to at least
    ``min_gap_m``. In force units (see :class:`~pico_stack.params.PotentialFieldParams`)."""
    d = np.hypot(x, y)
    near = (d <= params.radius_m) & (d > 0.0)
    if not near.any():
        return 0.0, 0.0
    dn = d[near]
    gap = np.maximum(dn - personal_space_m(params, robot), params.min_gap_m)
    scale = params.repulsive_gain / (gap * gap * dn)  # magnitude / d: unit vector × magnitude
    return -float(np.dot(scale, x[near])), -float(np.dot(scale, y[near]))


def cap_field_velocity(
    vx: float, vy: float, robot: RobotParams, backward_factor: float
) -> tuple[float, float]:
    """The field's caps (m/s, robot frame): scale ``(vx, vy)`` keeping its direction so that
    ``vx <= max_forward_mps`` and ``|vy| <= max_sideways_mps``; then clip ``vx`` to at least
    ``-backward_factor * max_backward_mps``."""
    scale = 1.0
    if vx > robot.max_forward_mps:
        scale = robot.max_forward_mps / vx
    if abs(vy) * scale > robot.max_sideways_mps:
        scale = robot.max_sideways_mps / abs(vy)
    vx, vy = vx * scale, vy * scale
    back = backward_factor * robot.max_backward_mps
    return max(vx, -back), vy


def potential_field(
    scan: LaserScan,
    target_in_robot: tuple[float, float],
    params: PotentialFieldParams,
    robot: RobotParams,
    heading_rad: float | None = None,
) -> Command:
    """The base reference of one iteration: drive towards ``target_in_robot`` (m, robot frame)
    through the field of ``scan``; turn towards the target, or to ``heading_rad`` (robot frame,
    rad) when given."""
    tx, ty = target_in_robot
    k = params.force_per_mps
    fx, fy = repulsive_force(*scan_points(scan, params, params.radius_m), params, robot)
    ax, ay = params.attractive_gain_per_s * tx, params.attractive_gain_per_s * ty
    pull = math.hypot(ax, ay)
    if pull > robot.max_forward_mps:  # saturate, so a far target cannot outpull the walls
        ax, ay = ax * robot.max_forward_mps / pull, ay * robot.max_forward_mps / pull
    vx, vy = cap_field_velocity(ax + fx / k, ay + fy / k, robot, params.backward_factor)
    if heading_rad is not None:
        error = wrap(heading_rad)
    elif math.hypot(tx, ty) > ALIGN_RADIUS_M:
        error = math.atan2(ty, tx)
    else:
        error = 0.0
    va = max(-robot.max_turn_radps, min(robot.max_turn_radps, params.heading_gain_per_s * error))
    return Command(vx, vy, va)


@dataclass(frozen=True, slots=True)
class PotentialField:
    """The local planner as a component: its parameters and PICO's, called once per tick."""

    params: PotentialFieldParams
    robot: RobotParams

    def __call__(
        self,
        scan: LaserScan,
        target_in_robot: tuple[float, float],
        heading_rad: float | None = None,
    ) -> Command:
        return potential_field(scan, target_in_robot, self.params, self.robot, heading_rad)
