"""Re-record golden references, deliberately: stage the new log beside the old, show what
changes, replace it atomically only when asked.

Two ways, and the default is openpilot's: references are replay outputs on fixed inputs.

* **re-replay** (default, open loop): the log's recorded inputs (laser, odometry, tick schedule,
  ground truth, simulator events, outcome) stay as they are; the commands and traces become those
  of the working tree's stack. The outcome cannot change, because the inputs did not.
* **re-simulate** (``resimulate=True``, closed loop): the scenario attached to the log is run
  again with the working tree's stack, the same seed, spec and duration; inputs, outputs and outcome
  are all new. This is how the suite follows a stack whose behaviour changed on purpose (a new
  route through the room), at the price of new inputs.

Either way the new log keeps its provenance: the spec it ran (the recorded spec with any
overrides), its seed, and the git commit and dirty flag of the working tree, with the previous
spec and commit under ``recorded_stack`` / ``recorded_git_commit``.

An incomplete golden log (cut short, a missing tick) is not updated unless asked to go on with
it; the staged log then says it was made from an incomplete log (``source_incomplete``), and so
is incomplete itself.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pico_replay.diff import DiffResult, diff_runs, resolve_tolerances
from pico_replay.golden.suite import Provenance, provenance
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import part_path
from pico_replay.replay import Side, recorded_side, run_side, self_check
from pico_replay.run.records import Outcome

__all__ = ["UpdatePlan", "apply_update", "discard_update", "stage_update", "staged_path"]


def staged_path(log: Path) -> Path:
    """Where the update of ``log`` is staged: a hidden file in the same folder (same file
    system, so the replacement is one atomic rename)."""
    return log.with_name(f".{log.stem}.staged{log.suffix}")


@dataclass(frozen=True, slots=True)
class UpdatePlan:
    """A staged update of one golden log: the new log at ``staged``, how it differs from the
    references it replaces (``diff`` under the log's tolerances, ``first_change`` the first
    bit-level difference as ``(tick, field)``), and the outcomes before and after."""

    log: Path
    staged: Path
    mode: str  # "open-loop" (re-replay) or "closed-loop" (re-simulation)
    diff: DiffResult
    first_change: tuple[int, str] | None
    ticks_before: int
    ticks_after: int
    old_outcome: Outcome | None
    new_outcome: Outcome | None
    old: Provenance
    new: Provenance
    incomplete: str | None = None  # why the golden log is incomplete (updated anyway, by request)

    @property
    def changed(self) -> bool:
        """Whether the new references differ from the old at all: bit for bit, or (re-simulated)
        in outcome. A re-replay keeps the inputs, so its outcome is the recorded one by
        construction; the staged log's is derived from the carried-over events and may round
        the end time differently, which is not a change of the references."""
        return (
            self.first_change is not None
            or self.ticks_before != self.ticks_after
            or (self.mode == "closed-loop" and self.old_outcome != self.new_outcome)
        )


def stage_update(
    log: Path,
    *,
    resimulate: bool = False,
    params: Sequence[tuple[str, str]] = (),
    trust_log: bool = False,
    allow_incomplete: bool = False,
) -> UpdatePlan:
    """Write the updated log of ``log`` to :func:`staged_path` and describe the change.

    Raises a ``PicoError`` when the log has no provenance, its spec cannot be built (or names an
    import path and not ``trust_log``), (with ``resimulate``) it has no attached scenario, or it
    is incomplete and not ``allow_incomplete``."""
    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        old = provenance(reader.metadata(), log)
    staged = staged_path(log)
    try:
        new_run = run_side(
            log,
            Side(params=tuple(params), trust_log=trust_log),
            closed_loop=resimulate,
            out=staged,
            force=True,
            allow_incomplete=allow_incomplete,
        )
        before = recorded_side(log, allow_incomplete=allow_incomplete)
        with LogReader(staged, allow_incomplete=allow_incomplete) as reader:
            new = provenance(reader.metadata(), staged)
            new_outcome = reader.summary().outcome
        tolerances = resolve_tolerances(log)
        outcomes = None
        if resimulate and before.outcome is not None and new_outcome is not None:
            outcomes = (before.outcome, new_outcome)
        diff = diff_runs(
            before.records,
            new_run.records,
            tolerances,
            closed_loop=outcomes,
            judge=("closed_loop",) if resimulate else None,
        )
        exact = self_check(before.records, new_run.records)
    except BaseException:
        discard_update_path(staged)
        raise
    return UpdatePlan(
        log=log,
        staged=staged,
        mode="closed-loop" if resimulate else "open-loop",
        diff=diff,
        first_change=(exact.tick, exact.where or "") if exact.tick is not None else None,
        ticks_before=len(before.records),
        ticks_after=len(new_run.records),
        old_outcome=before.outcome,
        new_outcome=new_outcome,
        old=old,
        new=new,
        incomplete=before.incomplete or new_run.incomplete,
    )


def apply_update(plan: UpdatePlan) -> Path:
    """Replace the golden log by its staged update (one atomic rename); returns the log."""
    os.replace(plan.staged, plan.log)
    return plan.log


def discard_update(plan: UpdatePlan) -> None:
    """Drop a staged update; the golden log stays as it was."""
    discard_update_path(plan.staged)


def discard_update_path(staged: Path) -> None:
    """Remove a staged log and its unfinished ``.part``, if any."""
    staged.unlink(missing_ok=True)
    part_path(staged).unlink(missing_ok=True)
