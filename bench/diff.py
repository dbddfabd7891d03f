"""Benchmark: the diff of a 10-minute log (20 Hz, 12 000 ticks, 90 planner links per tick).

Builds a synthetic baseline and a candidate that drifts in pose, breaks a link earlier, re-plans
and changes state, then times :func:`pico_replay.diff.diff_runs` (best of three) and the JSON
report. Target: the diff takes at most 2 s. ``--json`` prints one JSON object and nothing else;
``--check`` exits 1 when the diff takes longer.

    python bench/diff.py [--json] [--check]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _common import Target, finish, parser

from pico_replay.diff import diff_runs
from pico_replay.report.json_report import dumps
from pico_replay.run.records import TickRecord
from pico_stack.frames import Command, FsmStatus, LinkCosts, PoseEstimate, Tick, Trace

TICKS = 12_000
EDGES = 90
PERIOD_NS = 50_000_000  # 20 Hz
TARGET_S = 2.0
STATES = ("DRIVETOCABINET", "ATCABINET", "LOCALIZE", "FAILSAFE")


def synthetic_run(candidate: bool, seed: int = 6) -> list[TickRecord]:
    """A run of :data:`TICKS` ticks; the candidate differs from the baseline in every channel."""
    rng = np.random.default_rng(seed)
    edges = np.stack([np.arange(EDGES), np.arange(EDGES) + 1], axis=1).astype(np.int32)
    base_costs = rng.uniform(0.5, 4.0, EDGES)
    t = np.arange(TICKS)
    xs, ys, yaws = 0.001 * t, np.sin(t / 500.0), np.mod(t / 300.0, 2 * np.pi) - np.pi
    drift = 1e-4 * rng.standard_normal((TICKS, 3)) if candidate else np.zeros((TICKS, 3))
    door_at = 5_000 if candidate else 5_200
    records = []
    for k in range(TICKS):
        costs = base_costs.copy()
        if k >= door_at:
            costs[17] = 100.0 + (k - door_at)
        state = STATES[(k // (1_000 if not candidate or k < 8_000 else 900)) % len(STATES)]
        path = (0, 1, 2, 17, 18) if k < door_at else (0, 1, 2, 40, 41, 18)
        records.append(
            TickRecord(
                tick=Tick(k, k * PERIOD_NS, None, None),
                command=Command(vx=0.5, va=0.1 * float(np.sin(k / 50.0)) + drift[k, 2]),
                trace=Trace(
                    pose=PoseEstimate(xs[k] + drift[k, 0], ys[k] + drift[k, 1], yaws[k]),
                    fsm=FsmStatus("hospital", state, None),
                    links=LinkCosts(edges, costs, path),
                ),
            )
        )
    return records


def main() -> int:
    args = parser(__doc__).parse_args()
    baseline = synthetic_run(candidate=False)
    candidate = synthetic_run(candidate=True)

    diff_s = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        result = diff_runs(baseline, candidate)
        diff_s = min(diff_s, time.perf_counter() - start)
    start = time.perf_counter()
    dumps(result)
    json_s = time.perf_counter() - start

    figures = {
        "diff_s_10min": round(diff_s, 4),
        "diff_s_10min_target": TARGET_S,
        "diff_ratio_to_target": round(diff_s / TARGET_S, 4),
        "json_s_10min": round(json_s, 4),
        "ticks": TICKS,
        "edges": EDGES,
        "verdict": result.verdict.value,
    }

    def human() -> None:
        for key, value in figures.items():
            print(f"{key:>22}: {value}")

    targets = [Target("diff_s_10min", "<=", TARGET_S)]
    return finish(args, figures, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
