"""Hand-built laser scans for the perception tests: the 2020 LRF (1000 beams over -2..+2 rad,
index 0 on the right, range 0.01..10 m) cast against a few wall segments, with optional uniform
noise and the 2020 no-return value 0 ± 0.01 m for beams that hit nothing."""

from __future__ import annotations

import numpy as np

from pico_stack.frames import LaserScan
from pico_stack.geometry import ray_segment_distances

N_BEAMS = 1000
ANGLE_MIN = -2.0
ANGLE_INC = 4.0 / 999


def cast(
    walls: list[tuple[tuple[float, float], tuple[float, float]]],
    *,
    noise: float = 0.0,
    seed: int = 0,
    no_return: str = "emc2020",
) -> LaserScan:
    """A scan from the robot at the origin facing +x, walls given in the robot frame."""
    angles = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    seg = np.array(walls, dtype=np.float64).reshape(-1, 2, 2)
    r = ray_segment_distances(np.zeros(2), angles, seg, no_hit=np.inf)
    miss = ~np.isfinite(r)
    r = np.where(miss, 0.0 if no_return == "emc2020" else np.inf, r)
    rng = np.random.default_rng(seed)
    jitter = rng.uniform(-0.01, 0.01, N_BEAMS) if no_return == "emc2020" else 0.0
    r = r + np.where(miss, jitter, rng.uniform(-noise, noise, N_BEAMS) if noise else 0.0)
    return LaserScan(0, ANGLE_MIN, ANGLE_INC, 0.01, 10.0, r.astype(np.float32))


def room(
    x0: float = -1.0, y0: float = -1.5, x1: float = 2.0, y1: float = 1.5
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """A closed rectangular room around the robot (robot frame)."""
    return [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]


def room_with_exit(
    exit_lo: float = -0.4, exit_hi: float = 0.4, corridor: float = 4.0
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """A room 3 m ahead, 3 m wide, with a corridor through its front wall (x = 2) between
    y = exit_lo and y = exit_hi, ``corridor`` m long and open at the far end."""
    return [
        ((-1.0, -1.5), (2.0, -1.5)),
        ((2.0, -1.5), (2.0, exit_lo)),
        ((2.0, exit_lo), (2.0 + corridor, exit_lo)),
        ((2.0 + corridor, exit_hi), (2.0, exit_hi)),
        ((2.0, exit_hi), (2.0, 1.5)),
        ((2.0, 1.5), (-1.0, 1.5)),
        ((-1.0, 1.5), (-1.0, -1.5)),
    ]
