"""Check one golden log: replay its recorded inputs through the working tree's stack and diff.

The candidate is an open-loop replay of the log's own recorded stack spec (optionally with
parameter overrides on top) built from the working tree; the baseline is the log's recorded
outputs; the tolerances are the log's own file (:func:`~pico_replay.diff.find_tolerance_file`).
This is openpilot's process-replay check: reference outputs on fixed inputs, never a comparison of
two closed-loop runs.

A log whose spec the working tree cannot build (a stack or component that is not registered any
more, a parameter key that no longer exists) or whose provenance is missing is an *error* that
names why: the suite refuses to guess what the reference should be compared with. So is an
incomplete log (cut short, a missing tick), unless the check is asked to go on with one; its
result then carries the reason (``incomplete``), in its headline, JSON and JUnit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pico_replay.diff import DiffResult, Verdict, diff_runs, resolve_tolerances
from pico_replay.golden.suite import Provenance, Revision, provenance
from pico_replay.log.reader import LogReader
from pico_replay.replay import Side, known_world, recorded_side, resolve_spec, run_side
from pico_replay.report import to_json
from pico_stack.errors import ParamError, PicoError, RegistryError
from pico_stack.stacks import build_stack

__all__ = ["LogResult", "check_log", "error_result", "findings_only"]


@dataclass(frozen=True, slots=True)
class LogResult:
    """The check of one golden log. ``diff`` is always set: for a log that could not be replayed
    it is an ``error`` diff whose ``errors`` hold ``error``."""

    name: str
    path: Path
    diff: DiffResult
    provenance: Provenance | None = None
    error: str | None = None
    crashed: bool = False  # the error is a crash of the stack (exit code 4), not a bad log

    @property
    def verdict(self) -> Verdict:
        return self.diff.verdict

    @property
    def exit_code(self) -> int:
        """4 for a crash of the stack, else the diff's: 0 pass, 1 regression, 3 error."""
        return 4 if self.crashed else self.diff.exit_code

    @property
    def incomplete(self) -> str | None:
        """Why the log is incomplete (checked anyway, by request), or ``None``."""
        return self.diff.incomplete

    def headline(self) -> str:
        """One line: verdict, log name and, for a regression, the first divergence."""
        line = self._headline()
        if self.incomplete is not None:
            line += f" (from an incomplete log: {self.incomplete})"
        return line

    def _headline(self) -> str:
        word = self.verdict.value.upper()
        if self.error is not None:
            return f"{word} {self.name}: {self.error}"
        diff = self.diff
        if diff.verdict is Verdict.ERROR:
            return f"{word} {self.name}: {'; '.join(diff.errors)}"
        first = diff.first_divergence
        if diff.verdict is Verdict.PASS:
            tail = "no divergence" if first is None else "within tolerance"
            return f"{word} {self.name}: {diff.ticks} ticks, {tail}"
        where = (
            f"first divergence at tick {first.tick} (t = {first.t_s:.3f} s) in {first.channel}"
            if first is not None
            else "no single divergent tick"
        )
        return f"{word} {self.name}: {where}; regressed: {', '.join(diff.regressions)}"

    def divergence_lines(self) -> list[str]:
        """The baseline and candidate values at the first divergence (empty if none)."""
        first = self.diff.first_divergence
        if first is None or self.verdict is Verdict.PASS:
            return []
        return [f"  baseline:  {first.baseline}", f"  candidate: {first.candidate}"]

    def provenance_note(self, working: Revision) -> str | None:
        """An informational line when the references come from another commit than ``working``."""
        if self.provenance is None:
            return None
        recorded = self.provenance.revision
        if recorded.commit == working.commit:
            return None
        return (
            f"  note: {self.name} was recorded by commit {recorded.label()}, the working tree is "
            f"at {working.label()} (informational)"
        )

    def to_json(self, working: Revision) -> dict[str, Any]:
        """This result as JSON: name, verdict, provenance and the diff of ``report.to_json``."""
        prov = self.provenance
        return {
            "name": self.name,
            "path": str(self.path),
            "verdict": self.verdict.value,
            "exit_code": self.exit_code,
            "error": self.error,
            "incomplete": self.incomplete,
            "provenance": prov.to_json() if prov is not None else None,
            "recorded_by_other_commit": (
                prov.revision.commit != working.commit if prov is not None else None
            ),
            "diff": to_json(self.diff),
        }


def error_result(
    name: str, path: Path, message: str, prov: Provenance | None = None, *, crashed: bool = False
) -> LogResult:
    """The result of a log that could not be checked at all (no data never passes)."""
    empty = diff_runs([], [])
    diff = dataclasses.replace(empty, errors=(message,))
    return LogResult(name, path, diff, prov, message, crashed)


def check_log(
    path: Path,
    params: Sequence[tuple[str, str]] = (),
    trust_log: bool = False,
    *,
    allow_incomplete: bool = False,
) -> LogResult:
    """Check the golden log at ``path`` with the working tree's stack (``params`` on top of its
    recorded spec). Never raises for a bad log: every problem becomes an ``error`` result (an
    incomplete log too unless ``allow_incomplete``), a crash of the stack a ``crashed`` one. An
    import path in the log's spec is an error unless ``trust_log`` (a log is data, see
    :func:`~pico_replay.replay.resolve_spec`)."""
    name = path.name
    prov: Provenance | None = None
    try:
        with LogReader(path, allow_incomplete=allow_incomplete) as reader:
            metadata = reader.metadata()
            prov = provenance(metadata, path)
            world = known_world(reader)
        side = Side(params=tuple(params), trust_log=trust_log)
        try:
            spec = resolve_spec(prov.stack, side, path, overridable=False)
            build_stack(
                spec, known_map=world.vector_map, waypoints=world.waypoints, mission=world.mission
            )
        except (RegistryError, ParamError) as err:
            message = f"recorded stack spec is unknown to the working tree: {err}"
            return error_result(name, path, message, prov)
        tolerances = resolve_tolerances(path)
        candidate = run_side(path, side, allow_incomplete=allow_incomplete)
        baseline = recorded_side(path, allow_incomplete=allow_incomplete)
    except PicoError as err:
        return error_result(name, path, str(err), prov, crashed=err.exit_code == 4)
    except Exception as err:  # the stack under test is arbitrary code: report, do not crash
        message = f"the stack raised {type(err).__name__}: {err}"
        return error_result(name, path, message, prov, crashed=True)
    diff = diff_runs(baseline.records, candidate.records, tolerances)
    diff = dataclasses.replace(diff, incomplete=candidate.incomplete or baseline.incomplete)
    return LogResult(name, path, findings_only(diff), prov)


def findings_only(diff: DiffResult) -> DiffResult:
    """``diff`` without the two runs its alignment holds: the reports need only the findings,
    and a result sent back from a worker process should not carry every tick of both runs."""
    alignment = dataclasses.replace(diff.alignment, baseline=(), candidate=())
    return dataclasses.replace(diff, alignment=alignment)
