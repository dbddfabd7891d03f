"""Cost of the log: write overhead per tick, reader speed against rosbags, and file size.

A 10-minute simulated run (12 000 ticks at 20 Hz) is made of real closed-loop runs of the escape
stack on ``maps/escape_basic.scenario.json`` (seeds 1, 2, … until ten minutes are collected; each
escape ends a run, so the runs are concatenated with their ticks renumbered). Then:

* ``write_overhead_ratio``: what logging adds to a recording loop, relative to the stack. The same
  ticks are fed open-loop to a fresh escape stack twice over, once with only ``stack.step`` per
  tick and once with ``stack.step`` followed by :meth:`LogWriter.write_tick` (zstd; opening the
  writer and closing it, summary and fsync included, are inside the timed loop). The ratio is
  ``(t_with_writing - t_without) / t_without``, each the best of three runs, taken alternately in
  one process. Work the writer hands to its child process counts only as far as it slows the loop
  down (pipe writes, a shared core, waiting for the child at close); target 0.10.
* ``reader_vs_rosbags``: ticks per second of :meth:`LogReader.ticks` divided by ticks per second
  of reading the same file with ``rosbags.highlevel.AnyReader`` and deserializing every message;
  target 1.0 or more (best of three each).
* ``mb_per_minute``: file size (MB = 10⁶ bytes) per minute of run.

Also printed: ``writer_alone_us_per_tick``, the writer's loop without the stack (open to close,
best of three); there the child's compression is on the critical path, as nothing else runs.

    python bench/log.py [--json] [--minutes 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from pico_replay.log.metadata import Mission, RunMetadata, Source
from pico_replay.log.reader import LogReader
from pico_replay.log.schema import typestore
from pico_replay.log.writer import LogWriter
from pico_replay.run.lockstep import simulate, tick_time_ns
from pico_replay.run.records import TickRecord
from pico_stack.frames import Tick
from pico_stack.maps.files import read_scenario
from pico_stack.stacks.build import build_stack
from pico_stack.stacks.spec import StackSpec

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "maps" / "escape_basic.scenario.json"
WRITE_TARGET = 0.10
READER_TARGET = 1.0


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _best(runs: int, work: Callable[[], object]) -> float:
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def collect_run(minutes: float) -> tuple[list[TickRecord], float]:
    """Real ticks for ``minutes`` of run, and the seconds the lockstep loop spent on them."""
    scenario = read_scenario(SCENARIO)
    wanted = round(minutes * 60 * scenario.loop_hz)
    records: list[TickRecord] = []
    spent = 0.0
    seed = 1
    while len(records) < wanted:
        spec = StackSpec(stack="escape", seed=seed)
        stack = build_stack(spec, known_map=scenario.map, waypoints=scenario.waypoints)
        start = time.perf_counter()
        for record in simulate(scenario, stack, seed=seed):
            if len(records) == wanted:
                break
            index = len(records)
            tick = Tick(
                index, tick_time_ns(index, scenario.loop_hz), record.tick.laser, record.tick.odom
            )
            records.append(
                TickRecord(tick, record.command, record.trace, record.ground_truth, record.events)
            )
        spent += time.perf_counter() - start
        seed += 1
    return records, spent


def _meta() -> RunMetadata:
    return RunMetadata(Source.sim, scenario="bench", mission=Mission.escape, seed=1)


def loop_seconds(records: list[TickRecord], path: Path | None) -> float:
    """Seconds of one open-loop pass of a fresh escape stack over the ticks, each tick also
    written to a log at ``path`` if one is given (opening and closing it included)."""
    scenario = read_scenario(SCENARIO)
    stack = build_stack(StackSpec(stack="escape", seed=1), known_map=scenario.map)
    if path is None:
        start = time.perf_counter()
        for record in records:
            stack.step(record.tick)
        return time.perf_counter() - start
    start = time.perf_counter()
    with LogWriter(path, metadata=_meta(), force=True) as writer:
        for record in records:
            stack.step(record.tick)
            writer.write_tick(record)
        writer.close()
    return time.perf_counter() - start


def stack_and_write_seconds(records: list[TickRecord], path: Path) -> tuple[float, float]:
    """Best of three of :func:`loop_seconds` without and with writing, runs alternating."""
    without = with_writing = float("inf")
    for _ in range(3):
        without = min(without, loop_seconds(records, None))
        with_writing = min(with_writing, loop_seconds(records, path))
    return without, with_writing


def write_seconds(records: list[TickRecord], path: Path) -> float:
    def run() -> None:
        with LogWriter(path, metadata=_meta(), force=True) as writer:
            for record in records:
                writer.write_tick(record)

    return _best(3, run)


def our_read_seconds(path: Path) -> float:
    def run() -> None:
        with LogReader(path) as reader:
            for _ in reader.ticks():
                pass

    return _best(3, run)


def rosbags_read_seconds(path: Path) -> float:
    from rosbags.highlevel import AnyReader

    store = typestore()

    def run() -> None:
        with AnyReader([path], default_typestore=store) as reader:
            for connection, _, raw in reader.messages():
                reader.deserialize(raw, connection.msgtype)

    return _best(3, run)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--minutes", type=float, default=10.0, help="simulated run length")
    args = parser.parse_args()

    _log(f"simulating {args.minutes:g} min of escape runs …")
    records, loop_s = collect_run(args.minutes)
    n = len(records)
    _log(f"{n} ticks; measuring the stack with and without writing, the readers (best of 3) …")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        stack_s, with_writing_s = stack_and_write_seconds(records, path)
        alone_s = write_seconds(records, path)
        size = path.stat().st_size
        ours_s = our_read_seconds(path)
        rosbags_s = rosbags_read_seconds(path)
    write_s = with_writing_s - stack_s
    minutes = (records[-1].tick.t_ns - records[0].tick.t_ns) / 60e9 + 1 / (60 * 20)
    figures = {
        "write_overhead_ratio": write_s / stack_s,
        "write_overhead_target": WRITE_TARGET,
        "reader_vs_rosbags": (n / ours_s) / (n / rosbags_s),
        "reader_vs_rosbags_target": READER_TARGET,
        "mb_per_minute": size / 1e6 / minutes,
        "ticks": n,
        "write_us_per_tick": write_s / n * 1e6,
        "stack_step_us_per_tick": stack_s / n * 1e6,
        "writer_alone_us_per_tick": alone_s / n * 1e6,
        "lockstep_us_per_tick": loop_s / n * 1e6,
        "write_overhead_vs_lockstep": write_s / loop_s,
        "reader_ticks_per_s": n / ours_s,
        "rosbags_ticks_per_s": n / rosbags_s,
        "file_mb": size / 1e6,
    }
    if args.json:
        print(json.dumps(figures))
        return
    print(f"run: {n} ticks ({minutes:.1f} min at 20 Hz), real escape stack + simulator")
    print(
        f"write: +{figures['write_us_per_tick']:.1f} µs/tick on a stack step of "
        f"{figures['stack_step_us_per_tick']:.1f} µs/tick -> overhead "
        f"{figures['write_overhead_ratio']:.1%} (target ≤ {WRITE_TARGET:.0%}); "
        f"vs the whole lockstep tick {figures['write_overhead_vs_lockstep']:.1%}; "
        f"the writer alone {figures['writer_alone_us_per_tick']:.1f} µs/tick"
    )
    print(
        f"read: {figures['reader_ticks_per_s']:.0f} ticks/s vs rosbags AnyReader+deserialize "
        f"{figures['rosbags_ticks_per_s']:.0f} ticks/s -> {figures['reader_vs_rosbags']:.2f}× "
        f"(target ≥ {READER_TARGET:g}×)"
    )
    print(f"size: {figures['file_mb']:.1f} MB -> {figures['mb_per_minute']:.2f} MB per minute")


if __name__ == "__main__":
    main()
