"""The run description stored in a log: MCAP metadata records ``pico_run`` and ``pico_outcome``.

MCAP metadata values must be strings (mcap spec, "Metadata" record), so every field is stored as
text and a field that is ``None`` is left out. ``pico_run`` is written first, when the log is
opened; ``pico_outcome`` last, when it is closed, so a log cut short has the first and not the
second, and :func:`derive_outcome` rebuilds a best-effort outcome from the ``/sim/events`` that
survived.

The stack's revision is read with ``git rev-parse HEAD`` and ``git status --porcelain`` in the
directory of the stack's package (git-rev-parse(1), git-status(1)); it is ``None`` outside a git
checkout.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import Any, Final

from pico_replay import __version__
from pico_replay.errors import LogError
from pico_replay.run.records import EventKind, Outcome, SimEvent

__all__ = [
    "OUTCOME_RECORD",
    "RUN_RECORD",
    "SOURCE_INCOMPLETE",
    "Mission",
    "RunMetadata",
    "Source",
    "derive_outcome",
    "git_revision",
    "outcome_from_record",
    "outcome_to_record",
]

RUN_RECORD: Final = "pico_run"
OUTCOME_RECORD: Final = "pico_outcome"
#: The ``pico_run`` field of a log written from an incomplete log: why that log was incomplete.
#: A log with it is incomplete too (:class:`~pico_replay.log.reader.LogReader`).
SOURCE_INCOMPLETE: Final = "source_incomplete"


class Source(StrEnum):
    """Where the ticks of a log come from."""

    sim = "sim"  # the closed-loop simulator of pico_replay
    bag = "bag"  # imported from a ROS bag or foreign MCAP
    robot = "robot"  # recorded live on the robot


class Mission(StrEnum):
    """The challenge a run attempts; decides which outcome fields apply."""

    escape = "escape"
    hospital = "hospital"


def _bool_text(value: bool) -> str:
    return "true" if value else "false"


def _parse_bool(name: str, text: str) -> bool:
    if text not in ("true", "false"):
        raise LogError(f"metadata field {name!r} is {text!r}, expected true or false")
    return text == "true"


@dataclass(frozen=True, slots=True)
class RunMetadata:
    """What a log says about its run.

    ``stack`` is the stack spec as a JSON-able mapping (``StackSpec.to_dict()``); ``extra`` holds
    free-form string fields (e.g. the bag a log was imported from).
    """

    source: Source
    tool_version: str = __version__
    scenario: str | None = None
    mission: Mission | None = None
    seed: int | None = None
    stack: Mapping[str, Any] | None = None
    git_commit: str | None = None
    git_dirty: bool | None = None
    extra: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    def to_record(self) -> dict[str, str]:
        """The ``pico_run`` metadata record (string values, ``None`` fields left out)."""
        out = dict(sorted(self.extra.items()))
        out["source"] = self.source.value
        out["tool_version"] = self.tool_version
        if self.scenario is not None:
            out["scenario"] = self.scenario
        if self.mission is not None:
            out["mission"] = self.mission.value
        if self.seed is not None:
            out["seed"] = str(self.seed)
        if self.stack is not None:
            out["stack"] = json.dumps(self.stack, sort_keys=True, separators=(",", ":"))
        if self.git_commit is not None:
            out["git_commit"] = self.git_commit
        if self.git_dirty is not None:
            out["git_dirty"] = _bool_text(self.git_dirty)
        return out

    @classmethod
    def from_record(cls, record: Mapping[str, str]) -> RunMetadata:
        """Parse a ``pico_run`` record; raises :class:`LogError` naming a bad field."""
        known = {"source", "tool_version", "scenario", "mission", "seed", "stack"}
        known |= {"git_commit", "git_dirty"}
        try:
            source = Source(record.get("source", ""))
            mission = Mission(record["mission"]) if "mission" in record else None
            seed = int(record["seed"]) if "seed" in record else None
            stack = json.loads(record["stack"]) if "stack" in record else None
        except (ValueError, json.JSONDecodeError) as err:
            raise LogError(f"metadata record {RUN_RECORD!r} is invalid: {err}") from err
        if stack is not None and not isinstance(stack, dict):
            raise LogError(f"metadata field 'stack' is not a JSON object: {record['stack']!r}")
        dirty = record.get("git_dirty")
        return cls(
            source=source,
            tool_version=record.get("tool_version", ""),
            scenario=record.get("scenario"),
            mission=mission,
            seed=seed,
            stack=stack,
            git_commit=record.get("git_commit"),
            git_dirty=None if dirty is None else _parse_bool("git_dirty", dirty),
            extra=MappingProxyType({k: v for k, v in sorted(record.items()) if k not in known}),
        )


def outcome_to_record(outcome: Outcome, *, interrupted: bool = False) -> dict[str, str]:
    """The ``pico_outcome`` metadata record of ``outcome``."""
    out = {"collisions": str(outcome.collisions), "time_s": repr(float(outcome.time_s))}
    if outcome.escaped is not None:
        out["escaped"] = _bool_text(outcome.escaped)
    if outcome.mission_complete is not None:
        out["mission_complete"] = _bool_text(outcome.mission_complete)
    if outcome.cabinets_visited is not None:
        out["cabinets_visited"] = json.dumps(list(outcome.cabinets_visited))
    out["interrupted"] = _bool_text(interrupted)
    return out


def outcome_from_record(record: Mapping[str, str]) -> tuple[Outcome, bool]:
    """Parse a ``pico_outcome`` record into the outcome and whether the run was interrupted."""
    try:
        cabinets = record.get("cabinets_visited")
        outcome = Outcome(
            escaped=_parse_bool("escaped", record["escaped"]) if "escaped" in record else None,
            mission_complete=(
                _parse_bool("mission_complete", record["mission_complete"])
                if "mission_complete" in record
                else None
            ),
            cabinets_visited=(
                tuple(int(c) for c in json.loads(cabinets)) if cabinets is not None else None
            ),
            collisions=int(record["collisions"]),
            time_s=float(record["time_s"]),
        )
        interrupted = _parse_bool("interrupted", record.get("interrupted", "false"))
    except (KeyError, ValueError, TypeError, json.JSONDecodeError) as err:
        raise LogError(f"metadata record {OUTCOME_RECORD!r} is invalid: {err!r}") from err
    if not math.isfinite(outcome.time_s):
        raise LogError(f"metadata record {OUTCOME_RECORD!r} has time_s {outcome.time_s}")
    return outcome, interrupted


_FIRST_INT: Final = re.compile(r"-?\d+")


def derive_outcome(
    events: Iterable[SimEvent], mission: Mission | None, start_ns: int, end_ns: int
) -> Outcome:
    """A best-effort outcome from the simulator events of a run (e.g. a log cut short).

    Collisions are counted as events; a cabinet is the first integer in a ``cabinet_reached``
    event's detail; ``time_s`` is the time of the ``escaped`` event, else the run's span.
    ``mission_complete`` is known only for the escape mission (escaped or not).
    """
    collisions = 0
    escaped_at: int | None = None
    cabinets: list[int] = []
    for event in events:
        if event.kind is EventKind.collision:
            collisions += 1
        elif event.kind is EventKind.escaped and escaped_at is None:
            escaped_at = event.t_ns
        elif event.kind is EventKind.cabinet_reached:
            match = _FIRST_INT.search(event.detail)
            if match is not None:
                cabinets.append(int(match.group()))
    escaped = None if mission is Mission.hospital else escaped_at is not None
    end = escaped_at if escaped_at is not None else end_ns
    return Outcome(
        escaped=escaped,
        mission_complete=escaped if mission is Mission.escape else None,
        cabinets_visited=tuple(cabinets) if mission is Mission.hospital or cabinets else None,
        collisions=collisions,
        time_s=(end - start_ns) / 1e9,
    )


def git_revision(directory: Path) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout holding ``directory``; ``(None, None)`` if none."""
    try:
        head = subprocess.run(
            ["git", "-C", str(directory), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
        status = subprocess.run(
            ["git", "-C", str(directory), "status", "--porcelain"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head.stdout.strip(), bool(status.stdout.strip())
