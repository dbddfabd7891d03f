"""Replay speed, diff time and the cost of wall-clock pacing, measured in one run.

A 10-minute simulated run of the escape stack (the escape_basic room with its finish line
removed, so the stack keeps exploring) is recorded to a temporary log. Then:

* ``replay_realtime_factor``: logged seconds per wall second of an open-loop replay of the whole
  log through the same stack (target >= 100);
* ``diff_s_10min``: seconds to diff the replay against the recording (target <= 2);
* ``paced_ratio``: how much longer a replay paced by the log's own clock (as ``ros2 bag play``
  does) takes than ours; the paced replay is measured on the first ``--paced-seconds`` of the
  log and scaled to the whole log, since by construction it lasts as long as what it replays.

``--json`` prints exactly one JSON object with these figures and their targets.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pico_replay.run.records import TickRecord

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--minutes", type=float, default=10.0, help="length of the run")
    parser.add_argument("--paced-seconds", type=float, default=3.0)
    args = parser.parse_args()

    from pico_replay.diff import diff_runs
    from pico_replay.record import record
    from pico_replay.replay import Side, recorded_side, replay_ticks, run_side
    from pico_stack.maps import MissionKind, read_scenario
    from pico_stack.stacks import StackSpec, build_stack

    scenario = read_scenario(ROOT / "maps" / "escape_basic.scenario.json")
    scenario = dataclasses.replace(
        scenario,
        mission=MissionKind.drive,
        finish_line=None,
        time_limit_s=args.minutes * 60.0 + 1.0,
    )
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "ten_minutes.mcap"
        started = time.perf_counter()
        recorded_run = record(scenario, log, duration_s=args.minutes * 60.0)
        record_s = time.perf_counter() - started

        baseline = recorded_side(log)
        duration_s = (baseline.records[-1].tick.t_ns - baseline.records[0].tick.t_ns) / 1e9

        started = time.perf_counter()
        candidate = run_side(log, Side())
        replay_s = time.perf_counter() - started

        started = time.perf_counter()
        verdict = diff_runs(baseline.records, candidate.records)
        diff_s = time.perf_counter() - started

        # Wall-clock pacing: each tick waits until its logged time has passed.
        stack = build_stack(StackSpec.from_dict(baseline.spec))
        paced_records = [
            r
            for r in baseline.records
            if r.tick.t_ns - baseline.records[0].tick.t_ns <= args.paced_seconds * 1e9
        ]
        origin_ns = paced_records[0].tick.t_ns
        started = time.perf_counter()
        for _ in replay_ticks(_paced(paced_records, origin_ns, started), stack):
            pass
        paced_s = time.perf_counter() - started
        paced_span_s = (paced_records[-1].tick.t_ns - origin_ns) / 1e9

    factor = duration_s / replay_s
    paced_full_s = paced_s / max(paced_span_s, 1e-9) * duration_s
    figures = {
        "replay_realtime_factor": round(factor, 1),
        "replay_realtime_factor_target": 100.0,
        "diff_s_10min": round(diff_s, 3),
        "diff_s_10min_target": 2.0,
        "paced_ratio": round(paced_full_s / replay_s, 1),
        "log_duration_s": round(duration_s, 2),
        "ticks": len(baseline.records),
        "replay_s": round(replay_s, 3),
        "paced_s_measured": round(paced_s, 3),
        "paced_span_s": round(paced_span_s, 3),
        "record_s": round(record_s, 2),
        "self_diff_verdict": verdict.verdict.value,
        "recorded_ticks": recorded_run.ticks,
    }
    if args.json:
        print(json.dumps(figures))
        return
    print(f"log: {duration_s:.1f} s, {len(baseline.records)} ticks (recorded in {record_s:.1f} s)")
    print(f"replay: {replay_s:.2f} s = {factor:.0f}x real time (target >= 100x)")
    print(f"diff: {diff_s:.3f} s for the whole log (target <= 2 s); verdict {verdict.verdict}")
    print(
        f"wall-clock pacing: {paced_s:.2f} s for {paced_span_s:.2f} s of log, i.e. "
        f"{paced_full_s:.0f} s for the whole log, {paced_full_s / replay_s:.0f}x longer than ours"
    )


def _paced(records: list[TickRecord], origin_ns: int, started: float) -> Iterator[TickRecord]:
    for record in records:
        due = started + (record.tick.t_ns - origin_ns) / 1e9
        delay = due - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        yield record


if __name__ == "__main__":
    main()
