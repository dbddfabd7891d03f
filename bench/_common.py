"""What every benchmark shares: its command line and how its figures meet their targets.

Each ``bench/*.py`` measures some figures, declares the targets they must meet, and hands both to
:func:`finish`:

* without options it prints its human-readable lines;
* ``--json`` prints one JSON object on stdout and nothing else: the figures under their own keys
  (scripts rely on those; they are never renamed), plus ``targets`` (each target with its
  comparison, value and whether it is met) and ``missed`` (the names of the figures that miss);
* ``--check`` makes a missed target fail the run: one line on stderr per missed figure, naming
  it, its value and its target, and exit code 1. Without ``--check`` a benchmark reports and
  exits 0, whatever it measured.

Progress and diagnostics go to stderr (:func:`note`), so ``--json`` output stays one object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["Target", "finish", "note", "parser", "results"]

Comparison = Literal[">=", "<=", "=="]


@dataclass(frozen=True, slots=True)
class Target:
    """``figure`` must compare to ``value`` as ``op`` says (``>=`` at least, ``<=`` at most,
    ``==`` exactly, e.g. ``identical_results == True``). A figure that is missing, ``None`` or
    not a number where a number is needed misses its target."""

    figure: str
    op: Comparison
    value: float | bool | str

    def met(self, measured: object) -> bool:
        if self.op == "==":
            return measured == self.value
        if isinstance(measured, bool) or not isinstance(measured, int | float):
            return False
        if isinstance(self.value, bool) or not isinstance(self.value, int | float):
            return False
        if math.isnan(measured):
            return False
        return measured >= self.value if self.op == ">=" else measured <= self.value

    def describe(self) -> str:
        return f"{self.op} {self.value}"


def parser(doc: str | None) -> argparse.ArgumentParser:
    """An argument parser with the options every benchmark takes, described by the first line of
    the benchmark's docstring; the benchmark adds its own options to it."""
    first = (doc or "").strip().splitlines()
    p = argparse.ArgumentParser(description=first[0] if first else None)
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object of the figures and their targets, nothing else on stdout",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="exit 1, naming each figure on stderr, when any figure misses its target",
    )
    return p


def note(message: str) -> None:
    """Progress or a diagnostic: stderr, never stdout."""
    print(message, file=sys.stderr, flush=True)


def results(
    figures: Mapping[str, object], targets: Sequence[Target]
) -> tuple[dict[str, object], list[str]]:
    """The JSON object of a run and the stderr lines of its missed targets."""
    table: dict[str, object] = {}
    missed: list[str] = []
    lines: list[str] = []
    for target in targets:
        measured = figures.get(target.figure)
        met = target.met(measured)
        table[target.figure] = {
            "op": target.op,
            "target": target.value,
            "value": measured,
            "met": met,
        }
        if not met:
            missed.append(target.figure)
            lines.append(f"{target.figure} = {measured} misses its target {target.describe()}")
    obj: dict[str, object] = {**figures, "targets": table, "missed": missed}
    return obj, lines


def finish(
    args: argparse.Namespace,
    figures: Mapping[str, object],
    targets: Sequence[Target],
    human: Callable[[], None],
    *,
    script: str,
) -> int:
    """Report a run (``human()`` prints the plain lines; ``--json`` replaces them with one JSON
    object) and return its exit code: 1 under ``--check`` when a target is missed, else 0."""
    obj, missed_lines = results(figures, targets)
    if args.json:
        print(json.dumps(obj))
    else:
        human()
    name = f"bench/{Path(script).name}"
    if args.check and missed_lines:
        for line in missed_lines:
            print(f"{name}: {line}", file=sys.stderr)
        return 1
    return 0
