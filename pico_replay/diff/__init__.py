"""The diff engine of ``pico replay --diff``: align two runs by tick, compare poses, FSM states,
link costs and commands under tolerances, and decide pass / regression / error."""

from __future__ import annotations

from pico_replay.diff.align import Alignment, align
from pico_replay.diff.closed_loop import ClosedLoopDiff, diff_outcomes
from pico_replay.diff.commands import CommandDiff, diff_commands
from pico_replay.diff.fsm import FsmDiff, FsmEdit, FsmRun, StateTime, diff_fsm
from pico_replay.diff.links import BlockedFlip, EdgeSetChange, LinkDiff, PathChange, diff_links
from pico_replay.diff.pose import PoseDiff, diff_poses
from pico_replay.diff.records import Divergence, TickRange, tick_ranges
from pico_replay.diff.tolerances import (
    ToleranceError,
    Tolerances,
    find_tolerance_file,
    load_tolerances,
    resolve_tolerances,
    with_overrides,
)
from pico_replay.diff.verdict import EXIT_CODES, DiffResult, Verdict, diff_runs

__all__ = [
    "EXIT_CODES",
    "Alignment",
    "BlockedFlip",
    "ClosedLoopDiff",
    "CommandDiff",
    "DiffResult",
    "Divergence",
    "EdgeSetChange",
    "FsmDiff",
    "FsmEdit",
    "FsmRun",
    "LinkDiff",
    "PathChange",
    "PoseDiff",
    "StateTime",
    "TickRange",
    "ToleranceError",
    "Tolerances",
    "Verdict",
    "align",
    "diff_commands",
    "diff_fsm",
    "diff_links",
    "diff_outcomes",
    "diff_poses",
    "diff_runs",
    "find_tolerance_file",
    "load_tolerances",
    "resolve_tolerances",
    "tick_ranges",
    "with_overrides",
]
