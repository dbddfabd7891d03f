"""The verdict of a diff: every channel compared, the earliest divergence, pass or regression.

:func:`diff_runs` aligns a baseline and a candidate run, compares each channel and decides:
``error`` when the input is unusable (no ticks, duplicated ticks, nothing in common, malformed
link costs), ``regression`` when any channel left its tolerance or a tick is missing on one side,
``pass`` otherwise. An empty comparison never passes: a replay that produced nothing must not
look like one that matched (the failure mode every log-replay checker, openpilot's and
ArduPilot's alike, has to guard against).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from pico_replay.diff.align import Alignment, align
from pico_replay.diff.closed_loop import ClosedLoopDiff, diff_outcomes
from pico_replay.diff.commands import CommandDiff, diff_commands
from pico_replay.diff.fsm import FsmDiff, diff_fsm
from pico_replay.diff.links import LinkDiff, diff_links
from pico_replay.diff.pose import PoseDiff, diff_poses
from pico_replay.diff.records import CHANNELS, Divergence
from pico_replay.diff.tolerances import Tolerances
from pico_replay.run.records import Outcome, TickRecord

__all__ = ["CHANNELS_JUDGED", "EXIT_CODES", "DiffResult", "Verdict", "diff_runs"]

#: Every channel a diff can judge, in report order.
CHANNELS_JUDGED: tuple[str, ...] = ("ticks", "pose", "fsm", "links", "commands", "closed_loop")


class Verdict(StrEnum):
    PASS = "pass"
    REGRESSION = "regression"
    ERROR = "error"  # unreadable or incomplete input


#: Process exit code per verdict (2, a usage error, is raised before any diff runs).
EXIT_CODES: dict[Verdict, int] = {Verdict.PASS: 0, Verdict.REGRESSION: 1, Verdict.ERROR: 3}


@dataclass(frozen=True, slots=True, eq=False)
class DiffResult:
    """Everything one diff found. ``ticks`` is the number of ticks compared; ``regressions`` the
    channels that regressed (of ``ticks``, ``pose``, ``fsm``, ``links``, ``commands``,
    ``closed_loop``); ``judged`` the channels whose findings could make one (a closed-loop
    comparison reports the others but judges only the outcome); ``errors`` why the input was
    unusable; ``incomplete`` why a log it compared was incomplete (when the user chose to go on
    with one), else ``None``."""

    verdict: Verdict
    ticks: int
    alignment: Alignment
    first_divergence: Divergence | None
    pose: PoseDiff
    fsm: FsmDiff
    links: LinkDiff
    commands: CommandDiff
    closed_loop: ClosedLoopDiff | None
    tolerances: Tolerances
    regressions: tuple[str, ...]
    errors: tuple[str, ...]
    judged: tuple[str, ...] = CHANNELS_JUDGED
    incomplete: str | None = None

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.verdict]

    @property
    def divergence_horizon_tick(self) -> int | None:
        """First tick whose command differs beyond tolerance: later recorded frames no longer
        match where the candidate would have driven."""
        return self.commands.first_divergent_tick


def diff_runs(
    baseline: Sequence[TickRecord],
    candidate: Sequence[TickRecord],
    tolerances: Tolerances | None = None,
    closed_loop: tuple[Outcome, Outcome] | None = None,
    *,
    judge: Sequence[str] | None = None,
) -> DiffResult:
    """Diff two runs tick by tick (and, given ``(baseline, candidate)`` outcomes, how they
    ended) under ``tolerances`` (default: exactly equal).

    ``judge`` names the channels whose findings make a regression (default: all). A closed-loop
    comparison judges ``("closed_loop",)`` only: two re-simulated runs drift apart tick by tick by
    design, so their trace differences are reported but the outcomes decide."""
    tol = tolerances or Tolerances()
    alignment = align(baseline, candidate)
    pose = diff_poses(alignment, tol)
    fsm = diff_fsm(alignment, tol)
    links = diff_links(alignment, tol)
    commands = diff_commands(alignment, tol)
    loop = diff_outcomes(closed_loop[0], closed_loop[1], tol) if closed_loop else None

    errors = alignment.errors + links.errors
    flags = {
        "ticks": alignment.first_unmatched is not None,
        "pose": pose.regression,
        "fsm": fsm.regression,
        "links": links.regression,
        "commands": commands.regression,
        "closed_loop": loop is not None and loop.regression,
    }
    judged = tuple(name for name in flags if judge is None or name in judge)
    regressions = tuple(name for name, failed in flags.items() if failed and name in judged)
    if errors:
        verdict = Verdict.ERROR
    elif regressions:
        verdict = Verdict.REGRESSION
    else:
        verdict = Verdict.PASS

    candidates = [
        d
        for d in (
            alignment.first_unmatched,
            pose.first_divergence,
            fsm.first_divergence,
            links.first_divergence,
            commands.first_divergence,
        )
        if d is not None
    ]
    first = min(candidates, key=lambda d: (d.tick, CHANNELS.index(d.channel)), default=None)
    return DiffResult(
        verdict=verdict,
        ticks=len(alignment),
        alignment=alignment,
        first_divergence=first,
        pose=pose,
        fsm=fsm,
        links=links,
        commands=commands,
        closed_loop=loop,
        tolerances=tol,
        regressions=regressions,
        errors=errors,
        judged=judged,
    )
