"""The simulated holonomic base: speed cap, three-wheel mismatch and pose integration.

2020 behaviour (tue-robotics/emc_simulator@d25f16a ``src/main.cpp``, ``src/virtualbase.h``,
``src/world.cpp``): the commanded twist (robot frame) is capped one axis at a time and applied at
once (no acceleration limit); it stays in force until the next command (no watchdog). With
``uncertain_odom`` each of the three omni-wheel speeds is scaled by a factor ``a_i`` and mapped back
to a perturbed twist that moves the world, while odometry integrates the commanded twist.

Integration is the 2020 ``pose * delta(v * dt, w * dt)``: the translation of one cycle is taken
along the robot axes at the start of the cycle and the rotation applied after it (a first-order
step, not the exact SE(2) exponential). Both the world and uncertain odometry use it.
"""

from __future__ import annotations

import math

import numpy as np

from pico_replay.sim.config import SimConfig
from pico_stack.frames import Command
from pico_stack.geometry import Pose2

__all__ = ["Twist", "cap_twist", "draw_wheel_factors", "integrate", "mismatch_twist"]

#: (vx m/s, vy m/s, va rad/s) in the robot frame.
Twist = tuple[float, float, float]

_SQRT3_2 = math.sqrt(3.0) / 2.0
_SQRT3_3 = math.sqrt(3.0) / 3.0


def cap_twist(command: Command, config: SimConfig) -> Twist:
    """The twist the base applies for ``command``: each axis clipped to its cap unless
    ``config.disable_speedcap``. Non-finite components are treated as 0."""
    vx, vy, va = (v if math.isfinite(v) else 0.0 for v in (command.vx, command.vy, command.va))
    if config.disable_speedcap:
        return (vx, vy, va)
    return (
        min(max(vx, -config.max_vx_mps), config.max_vx_mps),
        min(max(vy, -config.max_vy_mps), config.max_vy_mps),
        min(max(va, -config.max_va_radps), config.max_va_radps),
    )


def mismatch_twist(twist: Twist, factors: Twist, lever_m: float) -> Twist:
    """The twist the world moves with when the wheel speeds are scaled by ``factors``:
    ``v1 = vx - lw w``, ``v2 = -vx/2 - (√3/2) vy - lw w``, ``v3 = -vx/2 + (√3/2) vy - lw w``,
    back as ``vx' = ⅔v1 - ⅓v2 - ⅓v3``, ``vy' = (√3/3)(v3 - v2)``, ``w' = -(v1+v2+v3)/(3 lw)``."""
    vx, vy, va = twist
    v1 = factors[0] * (vx - lever_m * va)
    v2 = factors[1] * (-0.5 * vx - _SQRT3_2 * vy - lever_m * va)
    v3 = factors[2] * (-0.5 * vx + _SQRT3_2 * vy - lever_m * va)
    return (
        (2.0 * v1 - v2 - v3) / 3.0,
        _SQRT3_3 * (v3 - v2),
        -(v1 + v2 + v3) / (3.0 * lever_m),
    )


def draw_wheel_factors(rng: np.random.Generator, spread: float) -> Twist:
    """Three factors ``1 + U(-spread, spread)`` (always exactly three draws)."""
    a = 1.0 + rng.uniform(-spread, spread, size=3)
    return (float(a[0]), float(a[1]), float(a[2]))


def integrate(pose: Pose2, twist: Twist, dt_s: float) -> Pose2:
    """``pose * delta(v dt, w dt)`` with the twist in the robot frame."""
    return pose.compose(Pose2(twist[0] * dt_s, twist[1] * dt_s, twist[2] * dt_s))
