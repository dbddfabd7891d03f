"""Cost of the log: write overhead per tick, reader speed against rosbags, and file size.

A 10-minute simulated run (12 000 ticks at 20 Hz) is made of real closed-loop runs of the escape
stack on ``maps/escape_basic.scenario.json`` (seeds 1, 2, … until ten minutes are collected; each
escape ends a run, so the runs are concatenated with their ticks renumbered). Then:

* ``write_overhead_ratio``: what logging adds to each tick of a recording loop, relative to the
  stack. Two fresh escape stacks are fed the same ticks open-loop in alternating blocks of 200
  ticks (ten one-second chunks): one only runs ``stack.step``, the other runs ``stack.step``
  followed by :meth:`LogWriter.write_tick` (zstd). Pairing the blocks in time cancels the drift of
  a shared machine, which moves a whole pass by ±30 % between runs; which stack goes first
  alternates. The ratio is the median over the pairs of the per-tick difference, divided by the
  median per-tick time of the stack alone; the median of five such passes is printed. Work the
  writer hands to its child process counts only as far as it slows the loop down (pipe writes,
  a shared core); target 0.10.
* ``write_overhead_ratio_whole_run``: the same passes summed over the whole run, with opening
  the writer (starting its child) and closing it (waiting for the child, summary, fsync)
  included; those two are also printed on their own (``writer_open_ms``, ``writer_close_ms``):
  they are paid once per log, not per tick.
* ``reader_vs_rosbags``: ticks per second of :meth:`LogReader.ticks` divided by ticks per second
  of reading the same file with ``rosbags.highlevel.AnyReader`` and deserializing every message;
  target 1.0 or more. Five pairs of whole-file reads, alternating; the median of the pairs'
  ratios.
* ``mb_per_minute``: file size (MB = 10⁶ bytes) per minute of run; with ``zstd_level{1,3}_ratio``
  and ``_us_per_chunk``, how the chunks compress at the sink's level 1 and at zstd's default 3.

Also printed: ``writer_alone_us_per_tick``, the writer's loop without the stack (open to close,
best of three); there the child's compression is on the critical path, as nothing else runs.

    python bench/log.py [--json] [--check] [--minutes 10]

``--check`` exits 1 when the write overhead or the reader misses its target.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from _common import Target, finish, parser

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
#: Ticks per block of a paired pass: ten chunks of one second at 20 Hz.
BLOCK = 200
#: Paired passes over the run; their median is the figure.
PASSES = 5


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


@dataclass(frozen=True)
class PairedPass:
    """One paired pass of :func:`paired_pass`: per-block seconds of both stacks, and the
    writer's open and close."""

    stack_s: list[float]
    with_writing_s: list[float]
    open_s: float
    close_s: float

    def steady_write_s(self) -> float:
        """Median over the pairs of what writing added, per tick."""
        diffs = [b - a for a, b in zip(self.stack_s, self.with_writing_s, strict=True)]
        return statistics.median(diffs) / BLOCK

    def stack_tick_s(self) -> float:
        """Median over the blocks of the stack's time per tick."""
        return statistics.median(self.stack_s) / BLOCK

    def steady_ratio(self) -> float:
        return self.steady_write_s() / self.stack_tick_s()

    def whole_run_ratio(self) -> float:
        stack = sum(self.stack_s)
        return (sum(self.with_writing_s) + self.open_s + self.close_s - stack) / stack


def paired_pass(records: list[TickRecord], path: Path) -> PairedPass:
    """Feed ``records`` to two fresh escape stacks in alternating blocks, the second one also
    writing every tick to a log at ``path`` (see the module docstring)."""
    scenario = read_scenario(SCENARIO)
    alone = build_stack(StackSpec(stack="escape", seed=1), known_map=scenario.map)
    logged = build_stack(StackSpec(stack="escape", seed=1), known_map=scenario.map)
    clock = time.perf_counter
    stack_s: list[float] = []
    with_writing_s: list[float] = []
    path.unlink(missing_ok=True)  # a new log, as a recording writes (no old file to free)
    start = clock()
    writer = LogWriter(path, metadata=_meta(), force=True)
    open_s = clock() - start
    step, write = logged.step, writer.write_tick
    for k, first in enumerate(range(0, len(records) - BLOCK + 1, BLOCK)):
        part = records[first : first + BLOCK]
        for writing in (k % 2 == 1, k % 2 == 0):
            start = clock()
            if writing:
                for record in part:
                    step(record.tick)
                    write(record)
            else:
                for record in part:
                    alone.step(record.tick)
            (with_writing_s if writing else stack_s).append(clock() - start)
    start = clock()
    writer.close()
    return PairedPass(stack_s, with_writing_s, open_s, clock() - start)


def write_seconds(records: list[TickRecord], path: Path) -> float:
    def run() -> None:
        with LogWriter(path, metadata=_meta(), force=True) as writer:
            for record in records:
                writer.write_tick(record)

    return _best(3, run)


def _read_ours(path: Path) -> None:
    with LogReader(path) as reader:
        for _ in reader.ticks():
            pass


def _read_rosbags(path: Path) -> None:
    from rosbags.highlevel import AnyReader

    store = typestore()
    with AnyReader([path], default_typestore=store) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)


def read_seconds(path: Path, pairs: int = 5) -> tuple[list[float], list[float]]:
    """Seconds of reading ``path`` whole with our reader and with rosbags, ``pairs`` times each,
    alternating (which goes first alternates too), after one untimed read of each."""
    _read_ours(path)
    _read_rosbags(path)
    ours: list[float] = []
    theirs: list[float] = []
    for k in range(pairs):
        for mine in (k % 2 == 0, k % 2 == 1):
            start = time.perf_counter()
            (_read_ours if mine else _read_rosbags)(path)
            (ours if mine else theirs).append(time.perf_counter() - start)
    return ours, theirs


def zstd_levels(path: Path) -> dict[str, float]:
    """How the log's chunk records compress with zstd level 1 (the sink's) and level 3 (the
    library's default): compressed over uncompressed size, and the time per chunk (best of 3)."""
    import zstandard
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with path.open("rb") as stream:
        chunks = [
            zstandard.ZstdDecompressor().decompress(r.data, max_output_size=r.uncompressed_size)
            for r in StreamReader(stream, emit_chunks=True).records
            if isinstance(r, Chunk)
        ]
    total = sum(map(len, chunks))
    out = {}
    for level in (1, 3):
        compress = zstandard.ZstdCompressor(level=level).compress
        out[f"zstd_level{level}_ratio"] = sum(len(compress(c)) for c in chunks) / total
        seconds = _best(3, lambda compress=compress: [compress(c) for c in chunks])  # type: ignore[misc]
        out[f"zstd_level{level}_us_per_chunk"] = seconds / len(chunks) * 1e6
    return out


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--minutes", type=float, default=10.0, help="simulated run length")
    args = cli.parse_args()

    _log(f"simulating {args.minutes:g} min of escape runs …")
    records, loop_s = collect_run(args.minutes)
    n = len(records)
    _log(f"{n} ticks; {PASSES} paired passes of the stack with and without writing, the readers …")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        write_seconds(records[:200], path)  # builds the typestore once, as any first log does
        passes = [paired_pass(records, path) for _ in range(PASSES)]
        alone_s = write_seconds(records, path)
        size = path.stat().st_size
        levels = zstd_levels(path)
        ours, theirs = read_seconds(path)
    pass_ratios = [p.steady_ratio() for p in passes]
    steady = statistics.median(pass_ratios)
    write_s = statistics.median(p.steady_write_s() for p in passes)
    stack_s = statistics.median(p.stack_tick_s() for p in passes)
    minutes = (records[-1].tick.t_ns - records[0].tick.t_ns) / 60e9 + 1 / (60 * 20)
    figures: dict[str, Any] = {
        "write_overhead_ratio": steady,
        "write_overhead_target": WRITE_TARGET,
        "write_overhead_ratio_whole_run": statistics.median(p.whole_run_ratio() for p in passes),
        "write_overhead_ratio_passes": pass_ratios,
        "writer_open_ms": statistics.median(p.open_s for p in passes) * 1e3,
        "writer_close_ms": statistics.median(p.close_s for p in passes) * 1e3,
        "reader_vs_rosbags": statistics.median(b / a for a, b in zip(ours, theirs, strict=True)),
        "reader_vs_rosbags_target": READER_TARGET,
        "mb_per_minute": size / 1e6 / minutes,
        "ticks": n,
        "write_us_per_tick": write_s * 1e6,
        "stack_step_us_per_tick": stack_s * 1e6,
        "writer_alone_us_per_tick": alone_s / n * 1e6,
        "lockstep_us_per_tick": loop_s / n * 1e6,
        "write_overhead_vs_lockstep": write_s / (loop_s / n),
        "reader_ticks_per_s": n / statistics.median(ours),
        "rosbags_ticks_per_s": n / statistics.median(theirs),
        "file_mb": size / 1e6,
        **levels,
    }
    targets = [
        Target("write_overhead_ratio", "<=", WRITE_TARGET),
        Target("reader_vs_rosbags", ">=", READER_TARGET),
    ]
    return finish(args, figures, targets, lambda: _print(figures, n, minutes), script=__file__)


def _print(figures: dict[str, Any], n: int, minutes: float) -> None:
    pass_ratios = figures["write_overhead_ratio_passes"]
    print(f"run: {n} ticks ({minutes:.1f} min at 20 Hz), real escape stack + simulator")
    print(
        f"write: +{figures['write_us_per_tick']:.1f} µs/tick on a stack step of "
        f"{figures['stack_step_us_per_tick']:.1f} µs/tick -> overhead "
        f"{figures['write_overhead_ratio']:.1%} (target ≤ {WRITE_TARGET:.0%}); "
        f"vs the whole lockstep tick {figures['write_overhead_vs_lockstep']:.1%}; "
        f"the writer alone {figures['writer_alone_us_per_tick']:.1f} µs/tick"
    )
    print(
        f"  passes {', '.join(f'{r:.1%}' for r in pass_ratios)}; "
        f"whole run {figures['write_overhead_ratio_whole_run']:.1%} with opening "
        f"({figures['writer_open_ms']:.1f} ms) and closing ({figures['writer_close_ms']:.1f} ms)"
    )
    print(
        f"read: {figures['reader_ticks_per_s']:.0f} ticks/s vs rosbags AnyReader+deserialize "
        f"{figures['rosbags_ticks_per_s']:.0f} ticks/s -> {figures['reader_vs_rosbags']:.2f}× "
        f"(target ≥ {READER_TARGET:g}×)"
    )
    print(
        f"size: {figures['file_mb']:.1f} MB -> {figures['mb_per_minute']:.2f} MB per minute; "
        f"chunks at zstd level 1 {figures['zstd_level1_ratio']:.3f} of their size in "
        f"{figures['zstd_level1_us_per_chunk']:.0f} µs each, at level 3 "
        f"{figures['zstd_level3_ratio']:.3f} in {figures['zstd_level3_us_per_chunk']:.0f} µs"
    )


if __name__ == "__main__":
    sys.exit(main())
