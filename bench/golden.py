"""Benchmark: wall time of a golden suite checked with ``--jobs 1`` and ``--jobs 2``.

The bundled fixtures are short (10–30 s each), so checking them is dominated by starting worker
processes. To measure the parallel check itself the benchmark records its own temporary suite of
longer logs: ``--seconds`` (default 200) of the 2020 escape-room failure scenario with
``MIN_LINE_LENGTH = 50`` (PICO never escapes, so the run lasts the whole time), copied ``--logs``
times (default 6) under different names. Every log is then a full replay of ``--seconds × 20``
ticks plus its diff. It times :func:`pico_replay.golden.runners.run_checks` over the suite with
one job (in process) and with two worker processes (start-up included), checks that both give the
same results, and prints the speed-up. Target: at least 1.7× on two cores. The machines this
runs on are shared, so each configuration is timed ``--repeat`` times (default 3), alternating,
and the best time of each is used.

    python bench/golden.py [--json] [--check] [--seconds 200] [--logs 6] [--repeat 3]

``--check`` exits 1 when the speed-up misses its target or the two runs disagree.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from _common import Target, finish, parser

from pico_replay.golden.add import add_golden
from pico_replay.golden.runners import run_checks
from pico_replay.golden.suite import discover, working_revision

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "maps" / "escape_failure2020" / "min_line_length_50.scenario.json"
TARGET = 1.7


def _suite(folder: Path, seconds: float, copies: int) -> list[Path]:
    first = add_golden(SCENARIO, folder, name="long_0", duration_s=seconds).log
    for k in range(1, copies):
        shutil.copyfile(first, folder / f"long_{k}.mcap")
        shutil.copyfile(first.with_suffix(".toml"), folder / f"long_{k}.toml")
    return discover(folder)


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--seconds", type=float, default=200.0, help="simulated seconds per log")
    cli.add_argument("--logs", type=int, default=6, help="logs in the suite")
    cli.add_argument("--repeat", type=int, default=3, help="timings of each configuration")
    args = cli.parse_args()

    with tempfile.TemporaryDirectory(prefix="pico-bench-golden-") as tmp:
        logs = _suite(Path(tmp), args.seconds, args.logs)
        working = working_revision()
        one_s = two_s = float("inf")
        for _ in range(max(args.repeat, 1)):
            started = time.perf_counter()
            serial = run_checks(logs, jobs=1, working=working)
            one_s = min(one_s, time.perf_counter() - started)
            started = time.perf_counter()
            parallel = run_checks(logs, jobs=2, working=working)
            two_s = min(two_s, time.perf_counter() - started)
        ticks = sum(r.diff.ticks for r in serial.results)
    identical = serial.to_json() == parallel.to_json()
    figures = {
        "logs": len(logs),
        "ticks_per_log": ticks // max(len(logs), 1),
        "cpus": os.cpu_count(),
        "wall_s_1_job": round(one_s, 3),
        "wall_s_2_jobs": round(two_s, 3),
        "speedup_2_jobs": round(one_s / two_s, 3) if two_s > 0 else None,
        "target_speedup_2_jobs": TARGET,
        "identical_results": identical,
        "verdict": serial.verdict.value,
    }
    targets = [
        Target("speedup_2_jobs", ">=", TARGET),
        Target("identical_results", "==", True),
    ]

    def human() -> None:
        print(
            f"golden suite of {len(logs)} logs × {figures['ticks_per_log']} ticks: "
            f"--jobs 1 {one_s:.2f} s, --jobs 2 {two_s:.2f} s, "
            f"speed-up {figures['speedup_2_jobs']}× (target ≥ {TARGET}×), "
            f"results identical: {identical}"
        )

    return finish(args, figures, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
