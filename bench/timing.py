"""Cost of timing every component of the escape stack, against the stack's own tick.

Every recording and replay wraps the stack in :class:`pico_replay.run.timing.TimedStack` (a
``time.perf_counter_ns`` reading at the start of the step and after each of its five components), so
the wrapper must not slow the stack it measures. Records the ticks of closed-loop runs of the
bundled escape rooms (as bench/stack.py does), then replays them on one core through untimed and
timed stacks in alternating blocks (untimed, timed, timed, untimed, ...), a fresh stack per block,
each block timed in CPU time of this process (``time.process_time``: on a shared machine, other
processes then count far less than in wall time). The overhead is the median over pairs of
neighbouring blocks of timed / untimed - 1, so drift of the machine hits both sides of a pair alike;
the best block of each is reported too. ``--check`` exits 1 when the overhead is over its target of
3 % of the untimed tick.

    python bench/timing.py [--json] [--check] [--blocks 30] [--seconds 5]

"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from _common import Target, finish, note, parser

from pico_replay.run.timing import TimedStack
from pico_stack.frames import Tick
from pico_stack.stacks import StackSpec, build_stack

ROOT = Path(__file__).resolve().parent.parent
ROOMS = ("escape_basic", "escape_corner", "escape_narrow", "escape_noisy")
TARGET_OVERHEAD = 0.03


def recorded_ticks(seconds: float) -> list[Tick]:
    """The ticks the escape stack consumed in ``seconds`` of each bundled escape room."""
    from pico_replay.run.lockstep import simulate
    from pico_stack.maps.files import read_scenario

    ticks: list[Tick] = []
    for name in ROOMS:
        scenario = read_scenario(ROOT / "maps" / f"{name}.scenario.json")
        stack = build_stack(StackSpec(seed=scenario.seed))
        ticks += [rec.tick for rec in simulate(scenario, stack, duration_s=seconds)]
    return ticks


def block_ms(ticks: list[Tick], timed: bool) -> float:
    """Mean ms per tick of one pass over ``ticks`` through a fresh (timed) stack."""
    stack = build_stack(StackSpec())
    runner = TimedStack(stack, time.perf_counter_ns) if timed else stack
    t0 = time.process_time()
    for tick in ticks:
        runner.step(tick)
    return (time.process_time() - t0) / len(ticks) * 1000.0


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--blocks", type=int, default=30, help="blocks of each kind")
    cli.add_argument("--seconds", type=float, default=5.0, help="run time per room")
    args = cli.parse_args()
    if args.blocks < 1 or not args.seconds > 0:
        note("bench/timing.py: --blocks must be at least 1 and --seconds more than 0")
        return 2
    ticks = recorded_ticks(args.seconds)
    note(f"bench/timing.py: {len(ticks)} ticks recorded; {args.blocks} blocks of each kind")
    untimed: list[float] = []
    timed: list[float] = []
    for k in range(args.blocks):
        order = (False, True) if k % 2 == 0 else (True, False)
        for is_timed in order:
            (timed if is_timed else untimed).append(block_ms(ticks, is_timed))
    best_untimed, best_timed = min(untimed), min(timed)
    overhead = statistics.median(t / u for t, u in zip(timed, untimed, strict=True)) - 1.0
    best_overhead = best_timed / best_untimed - 1.0
    result = {
        "untimed_ms_per_tick": round(best_untimed, 4),
        "timed_ms_per_tick": round(best_timed, 4),
        "overhead": round(overhead, 4),
        "best_overhead": round(best_overhead, 4),
        "target_overhead": TARGET_OVERHEAD,
        "ticks": len(ticks),
        "blocks": args.blocks,
    }

    def human() -> None:
        print(
            f"escape stack over {len(ticks)} ticks: untimed {best_untimed:.4f} ms/tick, "
            f"timed {best_timed:.4f} ms/tick (best of {args.blocks} alternating blocks each)"
        )
        print(
            f"overhead of timing every component: {overhead:+.2%} (median of pairs; best blocks "
            f"{best_overhead:+.2%}; target <= {TARGET_OVERHEAD:.0%})"
        )

    targets = [Target("overhead", "<=", TARGET_OVERHEAD)]
    return finish(args, result, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
