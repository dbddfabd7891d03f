"""Add a golden log to a suite: record a scenario, write its default tolerance file and its line
in the suite's ``README.md``.

The recording is ``pico record``'s (:func:`pico_replay.record.record`), so the log carries its
provenance (stack spec, seed, git commit and dirty flag, duration) and the scenario, map and
waypoint graph as attachments: :mod:`pico_replay.golden.update` can re-simulate it later from the
log alone.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pico_replay.errors import OutputExistsError
from pico_replay.files import atomic_write
from pico_replay.golden.suite import GoldenError
from pico_replay.log.reader import LogReader
from pico_replay.record import check_duration, load_scenario, record, stack_for
from pico_replay.run.records import Outcome, TickRecord

__all__ = [
    "DEFAULT_TOLERANCES",
    "AddResult",
    "add_golden",
    "describe_log",
    "set_readme_row",
]

#: The tolerance file a new golden log gets. Replaying a log through the stack that recorded it
#: is bit-exact, so these only absorb float noise of another platform or numpy build.
DEFAULT_TOLERANCES = """\
# Tolerances of this golden log (see pico_replay/diff/tolerances.py for every key).
# Open-loop replay through an unchanged stack reproduces the references exactly; these values only
# absorb floating-point noise from another platform or numpy build. Widen a key deliberately.
pose_m = 1e-6
heading_rad = 1e-6
link_cost = 1e-6
command_vx = 1e-6
command_vy = 1e-6
command_va = 1e-6
fsm_shift_ticks = 0
closed_loop_time_s = 0.0
"""

README_HEADER = "| log | scenario | seed | duration | what it covers |"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


@dataclass(frozen=True, slots=True)
class AddResult:
    log: Path
    tolerances: Path
    readme: Path
    ticks: int
    outcome: Outcome | None
    covers: str


def _states(records: Sequence[TickRecord]) -> list[str]:
    """The FSM states of a run in order of first visit."""
    seen: list[str] = []
    for tick_record in records:
        fsm = tick_record.trace.fsm
        if fsm is not None and fsm.state not in seen:
            seen.append(fsm.state)
    return seen


def _outcome_text(outcome: Outcome | None, duration_s: float) -> str:
    if outcome is None:
        return f"{duration_s:.0f} s"
    if outcome.escaped:
        text = f"escapes at {outcome.time_s:.1f} s"
    elif outcome.escaped is False:
        text = f"does not escape within {outcome.time_s:.0f} s"
    else:
        text = f"{outcome.time_s:.0f} s"
    return text + (f", {outcome.collisions} collisions" if outcome.collisions else "")


def describe_log(log: Path) -> tuple[str, str, str, str]:
    """``(scenario, seed, duration, what it covers)`` of a golden log, for its README line."""
    with LogReader(log) as reader:
        meta = reader.metadata()
        summary = reader.summary()
        records = list(reader.ticks())
    params = dict((meta.stack or {}).get("params", {}))
    states = ", ".join(_states(records)) or "none"
    covers = f"{_outcome_text(summary.outcome, summary.duration_s)}; FSM states {states}"
    if params:
        covers += "; " + ", ".join(f"{k} = {v}" for k, v in sorted(params.items()))
    return (meta.scenario or "?", str(meta.seed), f"{summary.duration_s:.1f} s", covers)


def set_readme_row(readme: Path, log: Path) -> None:
    """Add or replace the line of ``log`` in the table of ``readme`` (created if missing)."""
    cells = (f"`{log.name}`", *describe_log(log))
    row = "| " + " | ".join(c.replace("|", "/") for c in cells) + " |"
    lines = readme.read_text(encoding="utf-8").splitlines() if readme.is_file() else []
    mine = f"| `{log.name}` |"
    for i, line in enumerate(lines):
        if line.startswith(mine):
            lines[i] = row
            break
    else:
        if README_HEADER in lines:
            at = lines.index(README_HEADER) + 2
            while at < len(lines) and lines[at].startswith("|"):
                at += 1
            lines.insert(at, row)
        else:
            if not lines:
                lines = [f"# {readme.parent.name}/", "", "Golden logs of `pico golden check`."]
            lines += ["", README_HEADER, "|---|---|---|---|---|", row]
    atomic_write(readme, "\n".join(lines) + "\n")


def add_golden(
    scenario: Path,
    directory: Path,
    *,
    name: str | None = None,
    duration_s: float | None = None,
    seed: int | None = None,
    params: Sequence[tuple[str, str]] = (),
    force: bool = False,
    stack: str | None = None,
) -> AddResult:
    """Record ``scenario`` into ``directory/NAME.mcap`` (NAME defaults to the scenario's name),
    write ``NAME.toml`` with :data:`DEFAULT_TOLERANCES` unless it exists, and its README line.
    ``stack`` is the stack to record with (default as :func:`pico_replay.record.stack_for`).

    Raises :class:`OutputExistsError` if the log exists and not ``force``, and a ``PicoError``
    for a ``duration_s`` that is not a finite number > 0, before anything is written."""
    check_duration(duration_s)
    loaded = load_scenario(scenario)
    stem = name or loaded.name
    if not _NAME.match(stem):
        raise GoldenError(f"--name {stem!r}: use letters, digits, '_', '-' and '.' only")
    log = directory / f"{stem}.mcap"
    if log.exists() and not force:
        raise OutputExistsError(f"{log}: exists already (use --force to re-record it)")
    stack = stack_for(loaded, stack)  # a mission without a stack is refused before any write
    directory.mkdir(parents=True, exist_ok=True)
    result = record(
        loaded, log, stack=stack, params=params, seed=seed, duration_s=duration_s, force=force
    )
    tolerances = log.with_suffix(".toml")
    if not tolerances.exists():
        tolerances.write_text(DEFAULT_TOLERANCES, encoding="utf-8")
    readme = directory / "README.md"
    set_readme_row(readme, log)
    return AddResult(log, tolerances, readme, result.ticks, result.outcome, describe_log(log)[3])
