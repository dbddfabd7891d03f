"""Closed-loop channel: how the re-simulated run ended compared with the recorded one.

Open-loop diffs answer "what would the candidate have computed"; a closed-loop re-simulation
answers "what would have happened", which an output-by-output comparison such as openpilot's
process replay cannot. A candidate regresses when it achieves less than the baseline did.
"""

from __future__ import annotations

from dataclasses import dataclass

from pico_replay.diff.tolerances import Tolerances
from pico_replay.run.records import Outcome

__all__ = ["ClosedLoopDiff", "diff_outcomes"]


@dataclass(frozen=True, slots=True)
class ClosedLoopDiff:
    """Both outcomes and a one-line reason per way the candidate did worse."""

    baseline: Outcome
    candidate: Outcome
    regressions: tuple[str, ...]

    @property
    def regression(self) -> bool:
        return bool(self.regressions)


def diff_outcomes(baseline: Outcome, candidate: Outcome, tolerances: Tolerances) -> ClosedLoopDiff:
    """Compare two outcomes. The candidate regresses when it no longer escapes or completes the
    mission where the baseline did, collides more often, visits cabinets that are not the
    baseline's sequence extended (fewer, or in another order), or takes longer than the
    baseline's ``time_s`` plus ``closed_loop_time_s``."""
    reasons: list[str] = []
    if baseline.escaped is True and candidate.escaped is not True:
        reasons.append(f"escaped: baseline true, candidate {_text(candidate.escaped)}")
    if baseline.mission_complete is True and candidate.mission_complete is not True:
        reasons.append(
            f"mission_complete: baseline true, candidate {_text(candidate.mission_complete)}"
        )
    if candidate.collisions > baseline.collisions:
        reasons.append(
            f"collisions: baseline {baseline.collisions}, candidate {candidate.collisions}"
        )
    base_cab = baseline.cabinets_visited or ()
    cand_cab = candidate.cabinets_visited or ()
    if cand_cab[: len(base_cab)] != base_cab:
        reasons.append(f"cabinets_visited: baseline {list(base_cab)}, candidate {list(cand_cab)}")
    if candidate.time_s > baseline.time_s + tolerances.closed_loop_time_s:
        reasons.append(
            f"time_s: baseline {baseline.time_s:.3f}, candidate {candidate.time_s:.3f}"
            f" (tolerance {tolerances.closed_loop_time_s:g} s)"
        )
    return ClosedLoopDiff(baseline, candidate, tuple(reasons))


def _text(value: bool | None) -> str:
    return "null" if value is None else str(value).lower()
