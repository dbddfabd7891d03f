"""Replay speed and the diff of a 10-minute log against a changed version, measured in one run.

A 10-minute simulated run of the escape stack (the escape_basic room with its finish line
removed, so the stack keeps exploring) is recorded to a temporary log. Then:

* ``replay_realtime_factor``: logged seconds per wall second of an open-loop replay of the whole
  log through the log's own stack (target >= 100);
* ``replay_vs_record``: how many times faster that replay is than the recording of the same
  run was (simulator, stack and log writer, timed in this run): what replaying a log saves
  over re-running the scenario (no target);
* ``diff_s_10min``: seconds to diff the recording against a replay with a changed parameter,
  ``--set perception.min_line_length=50`` by default (the 2020 threshold), so that the diff has
  real divergences to find and report (target <= 2). ``diff_found_divergence`` must be true:
  a diff that finds nothing between two different versions is not measured.

    python bench/replay.py [--json] [--check] [--minutes 10] [--set KEY=VALUE]

``--check`` exits 1 when a figure misses its target.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from _common import Target, finish, note, parser

ROOT = Path(__file__).resolve().parents[1]
REPLAY_TARGET = 100.0
DIFF_TARGET_S = 2.0


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--minutes", type=float, default=10.0, help="length of the run")
    cli.add_argument(
        "--set",
        dest="change",
        default="perception.min_line_length=50",
        metavar="KEY=VALUE",
        help="the parameter change of the version diffed against the recording",
    )
    args = cli.parse_args()
    key, sep, value = args.change.partition("=")
    if not sep or not key:
        cli.error(f"--set {args.change!r}: expected KEY=VALUE")

    from pico_replay.diff import diff_runs
    from pico_replay.record import record
    from pico_replay.replay import Side, recorded_side, run_side
    from pico_stack.maps import MissionKind, read_scenario

    scenario = read_scenario(ROOT / "maps" / "escape_basic.scenario.json")
    scenario = dataclasses.replace(
        scenario,
        mission=MissionKind.drive,
        finish_line=None,
        time_limit_s=args.minutes * 60.0 + 1.0,
    )
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "ten_minutes.mcap"
        note(f"recording {args.minutes:g} min …")
        started = time.perf_counter()
        recorded_run = record(scenario, log, duration_s=args.minutes * 60.0)
        record_s = time.perf_counter() - started

        baseline = recorded_side(log)
        duration_s = (baseline.records[-1].tick.t_ns - baseline.records[0].tick.t_ns) / 1e9

        note("replaying through the recorded stack …")
        started = time.perf_counter()
        run_side(log, Side())
        replay_s = time.perf_counter() - started

        note(f"replaying with --set {key}={value} and diffing …")
        changed = run_side(log, Side(params=((key, value),)))
        started = time.perf_counter()
        result = diff_runs(baseline.records, changed.records)
        diff_s = time.perf_counter() - started

    factor = duration_s / replay_s
    first = result.first_divergence
    figures: dict[str, object] = {
        "replay_realtime_factor": round(factor, 1),
        "replay_realtime_factor_target": REPLAY_TARGET,
        "replay_vs_record": round(record_s / replay_s, 2),
        "diff_s_10min": round(diff_s, 3),
        "diff_s_10min_target": DIFF_TARGET_S,
        "diff_against": f"{key}={value}",
        "diff_verdict": result.verdict.value,
        "diff_found_divergence": first is not None,
        "diff_first_divergence_tick": first.tick if first is not None else None,
        "diff_divergence_horizon_tick": result.divergence_horizon_tick,
        "diff_regressions": list(result.regressions),
        "log_duration_s": round(duration_s, 2),
        "ticks": len(baseline.records),
        "replay_s": round(replay_s, 3),
        "record_s": round(record_s, 2),
        "recorded_ticks": recorded_run.ticks,
    }
    targets = [
        Target("replay_realtime_factor", ">=", REPLAY_TARGET),
        Target("diff_s_10min", "<=", DIFF_TARGET_S),
        Target("diff_found_divergence", "==", True),
    ]

    def human() -> None:
        print(
            f"log: {duration_s:.1f} s, {len(baseline.records)} ticks (recorded in {record_s:.1f} s)"
        )
        print(
            f"replay: {replay_s:.2f} s = {factor:.0f}x real time (target >= {REPLAY_TARGET:g}x), "
            f"{record_s / replay_s:.1f}x faster than recording the run"
        )
        where = f"first divergence at tick {first.tick} ({first.channel})" if first else "none"
        print(
            f"diff against --set {key}={value}: {diff_s:.3f} s for the whole log "
            f"(target <= {DIFF_TARGET_S:g} s); verdict {result.verdict.value}, {where}; "
            f"regressed: {', '.join(result.regressions) or 'nothing'}"
        )

    return finish(args, figures, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
