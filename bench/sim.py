"""Real-time factor of the simulator (laser + base + objects) on the 2020 hospital, one core.

Loads the 2020 hospital vector map from ``maps/`` when it exists; otherwise generates a building
of the same size (about 7 × 10 m, rooms off a corridor, 7 cabinets, 2 doors) and says so on
stderr. Two moving objects are shaped as in the 2021 hospital config
(tue-robotics/emc_simulator@e79f59a ``hospitalconfig.json``) and placed near the
start. The robot drives a slow circle near the start.

    python bench/sim.py [--json] [--check] [--seconds 120]

``--check`` exits 1 when the real-time factor misses its target.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from _common import Target, finish, note, parser

from pico_replay.sim import SimStreams, build_world, reset, step
from pico_stack.frames import Command
from pico_stack.geometry import Pose2
from pico_stack.maps.model import (
    Cabinet,
    Door,
    MissionKind,
    MovingObject,
    OdometryMode,
    Scenario,
    StaticObject,
    VectorMap,
)

TARGET = 100.0
ROOT = Path(__file__).resolve().parent.parent


def _find_map() -> VectorMap | None:
    candidates = sorted((ROOT / "maps").glob("*hospital*2020*.json"))
    if not candidates:
        return None
    try:
        from pico_stack.maps.vector_json import read_vector_map
    except ImportError:
        return None
    return read_vector_map(candidates[0])


def _split(a: tuple[float, float], b: tuple[float, float], piece_m: float) -> list[list[float]]:
    n = max(1, math.ceil(math.dist(a, b) / piece_m))
    xs, ys = np.linspace(a[0], b[0], n + 1), np.linspace(a[1], b[1], n + 1)
    return [[xs[i], ys[i], xs[i + 1], ys[i + 1]] for i in range(n)]


def generated_hospital() -> VectorMap:
    """A 7 × 10 m building: rooms either side of a corridor (x 3.0–4.5), door gaps, 7 cabinets."""
    walls: list[list[float]] = []
    for a, b in [((0, 0), (7, 0)), ((7, 0), (7, 10)), ((7, 10), (0, 10)), ((0, 10), (0, 0))]:
        walls += _split(a, b, 0.5)
    for x in (3.0, 4.5):
        for y0 in np.arange(0.0, 10.0, 2.5):
            walls += _split((x, y0), (x, y0 + 1.6), 0.5)
            walls += _split((x, y0 + 2.4), (x, y0 + 2.5), 0.5)
    for y in (2.5, 5.0, 7.5):
        walls += _split((0, y), (3.0, y), 0.5) + _split((4.5, y), (7, y), 0.5)
    seg = np.array(walls).reshape(-1, 2, 2)
    points = seg.reshape(-1, 2)
    cabinets = tuple(
        Cabinet(i, np.array([[x, y], [x + 0.4, y], [x + 0.4, y + 0.4], [x, y + 0.4]]))
        for i, (x, y) in enumerate(
            [(0.2, 0.2), (2.4, 2.9), (0.2, 5.4), (6.4, 0.2), (6.4, 2.9), (6.4, 5.4), (0.2, 9.4)]
        )
    )
    doors = (
        Door(0, np.array([3.0, 2.0]), math.pi / 2, 0.8, 0.05),
        Door(1, np.array([4.5, 7.0]), math.pi / 2, 0.8, 0.05, initially_open=True),
    )
    return VectorMap(
        "generated hospital",
        points,
        np.arange(len(points)).reshape(-1, 2),
        cabinets=cabinets,
        doors=doors,
    )


def scenario(vector_map: VectorMap, start: Pose2) -> Scenario:
    """The bench run: two moving objects shaped as in the 2021 hospital config and one static box,
    placed relative to the start so that they are in view."""

    def at(dx: float, dy: float, a: float) -> Pose2:
        return Pose2(start.x + dx, start.y + dy, a)

    up = math.pi / 2
    movers = (
        MovingObject(1.0, 0.5, 2.0, False, 0.6, at(0.9, -1.0, up), at(0.9, 3.0, up)),
        MovingObject(0.2, 0.4, 10.0, True, 0.5, at(-1.0, -1.5, 0.0), at(-1.0, 2.0, 0.0)),
    )
    boxes = (StaticObject(np.array([start.x, start.y - 0.8]), 0.3, 0.4, 0.4),)
    return Scenario(
        "bench",
        vector_map,
        MissionKind.hospital,
        start=start,
        moving_objects=movers,
        static_objects=boxes,
        odometry=OdometryMode.uncertain,
    )


def drive(cycle: int) -> Command | None:
    """A slow circle of radius 0.25 m (0.1 m/s, 0.4 rad/s), sent once a second."""
    return Command(0.1, 0.0, 0.4) if cycle % 30 == 0 else None


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--seconds", type=float, default=120.0, help="simulated seconds")
    args = cli.parse_args()
    vector_map = _find_map()
    if vector_map is None:
        note("bench/sim.py: no maps/*hospital*2020*.json; using a generated map of similar size")
        vector_map = generated_hospital()
        start = Pose2(3.75, 0.8, math.pi / 2)
    else:
        start_area = vector_map.start_areas[0] if vector_map.start_areas else None
        centre = start_area.mean(axis=0) if start_area is not None else np.zeros(2)
        start = Pose2(float(centre[0]), float(centre[1]), 0.0)
    world = build_world(scenario(vector_map, start))
    streams = SimStreams.from_seed(0)
    state, _ = reset(world, streams)
    cycles = round(args.seconds * world.config.cycle_hz)
    began = time.perf_counter()
    for k in range(cycles):
        state, _ = step(world, state, drive(k), streams)
    wall_s = time.perf_counter() - began
    factor = args.seconds / wall_s
    result = {
        "real_time_factor": round(factor, 1),
        "target": TARGET,
        "ms_per_cycle": round(1e3 * wall_s / cycles, 4),
    }

    def human() -> None:
        print(f"map: {vector_map.name} ({world.static.segments.shape[0]} static segments)")
        print(
            f"{cycles} cycles in {wall_s:.2f} s: {result['ms_per_cycle']} ms per cycle, "
            f"real-time factor {factor:.0f}x (target {TARGET:.0f}x)"
        )

    targets = [Target("real_time_factor", ">=", TARGET)]
    return finish(args, result, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
