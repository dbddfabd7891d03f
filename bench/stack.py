"""Cost per tick of the escape stack and its real-time factor against a 20 Hz control loop.

Records the ticks of closed-loop runs of the escape stack on the bundled escape rooms (simulator
scans: 1000 beams, 2020 noise and no-return values), then replays those ticks through freshly
built stacks on one core and times only ``stack.step``. When the simulator or the maps are not
available it falls back to synthetic scans of a rectangular room with an exit (said on stderr).
Target: at least 100x real time, i.e. at most 0.5 ms per tick.

    python bench/stack.py [--json] [--check] [--repeats 5]

``--check`` exits 1 when the cost per tick misses its target.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from _common import Target, finish, note, parser

from pico_stack.frames import LaserScan, Odometry, Tick
from pico_stack.stacks import StackSpec, build_stack

ROOT = Path(__file__).resolve().parent.parent
LOOP_HZ = 20.0
TARGET_RTF = 100.0
TARGET_MS = 1000.0 / LOOP_HZ / TARGET_RTF
ROOMS = ("escape_basic", "escape_corner", "escape_narrow", "escape_noisy")


def recorded_ticks() -> list[Tick]:
    """The ticks the escape stack consumed in one run of each bundled escape room."""
    from pico_replay.run.lockstep import simulate
    from pico_stack.maps.files import read_scenario

    ticks: list[Tick] = []
    for name in ROOMS:
        scenario = read_scenario(ROOT / "maps" / f"{name}.scenario.json")
        stack = build_stack(StackSpec(seed=scenario.seed))
        ticks += [rec.tick for rec in simulate(scenario, stack, duration_s=60.0)]
    return ticks


def synthetic_ticks(n: int = 2000) -> list[Tick]:
    """Scans of a 4 × 3 m room with a 0.8 m exit, the robot on a slow circle inside it."""
    from pico_stack.geometry import Pose2, ray_segment_distances

    walls = np.array(
        [
            [[0, 0], [1.6, 0]],
            [[2.4, 0], [4, 0]],
            [[4, 0], [4, 3]],
            [[4, 3], [0, 3]],
            [[0, 3], [0, 0]],
            [[1.6, 0], [1.6, -4]],
            [[2.4, 0], [2.4, -4]],
        ],
        dtype=np.float64,
    )
    rng = np.random.default_rng(0)
    angles = -2.0 + (4.0 / 999) * np.arange(1000)
    ticks = []
    for k in range(n):
        t = k / LOOP_HZ
        pose = Pose2(2 + math.cos(0.2 * t), 1.5 + math.sin(0.2 * t), 0.2 * t + math.pi / 2)
        r = ray_segment_distances(np.array([pose.x, pose.y]), angles + pose.a, walls, no_hit=0.0)
        r = r + rng.uniform(-0.01, 0.01, r.size)
        t_ns = int(k * 1e9 / LOOP_HZ)
        scan = LaserScan(t_ns, -2.0, 4.0 / 999, 0.01, 10.0, r.astype(np.float32))
        ticks.append(Tick(k, t_ns, scan, Odometry(t_ns, pose.x, pose.y, pose.a)))
    return ticks


def measure(ticks: list[Tick], repeats: int) -> float:
    """Best-of-``repeats`` mean cost of ``step`` in ms over ``ticks`` (fresh stack per repeat)."""
    best = math.inf
    for _ in range(repeats):
        stack = build_stack(StackSpec())
        t0 = time.perf_counter()
        for tick in ticks:
            stack.step(tick)
        best = min(best, (time.perf_counter() - t0) / len(ticks) * 1000.0)
    return best


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--repeats", type=int, default=5)
    args = cli.parse_args()
    try:
        ticks = recorded_ticks()
        source = "simulator"
    except (ImportError, OSError) as err:
        note(f"bench/stack.py: no simulator or maps ({err}); synthetic scans")
        ticks = synthetic_ticks()
        source = "synthetic"
    ms = measure(ticks, args.repeats)
    rtf = (1000.0 / LOOP_HZ) / ms
    result = {
        "escape_ms_per_tick": round(ms, 4),
        "escape_realtime_factor": round(rtf, 1),
        "target_ms_per_tick": TARGET_MS,
        "target_realtime_factor": TARGET_RTF,
        "ticks": len(ticks),
        "scans": source,
    }

    def human() -> None:
        print(f"escape stack: {ms:.3f} ms/tick over {len(ticks)} ticks ({source} scans)")
        print(
            f"real-time factor vs {LOOP_HZ:.0f} Hz: {rtf:.0f}x (target {TARGET_RTF:.0f}x, "
            f"<= {TARGET_MS} ms/tick)"
        )

    targets = [Target("escape_realtime_factor", ">=", TARGET_RTF)]
    return finish(args, result, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
