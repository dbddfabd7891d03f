"""What ``pico info`` reports about a log, as one record with its machine-readable form.

The JSON keys are the contract of DESIGN.md ("Machine-readable outputs"): ``duration_s``,
``source``, ``seed``, ``stack``, ``topics`` (type, count, rate_hz), ``outcome`` (escaped,
mission_complete, cabinets_visited, collisions, time_s) and ``fsm`` (machine, state, from_s,
to_s); a field that does not apply is ``null``. FSM times are seconds since the first tick.

The outcome is the ``pico_outcome`` record the writer stored at close; a simulated log without it
(a recording cut short) gets one derived from the ``/sim/events`` that survived, flagged
``outcome_derived``. Logs not from the simulator have no mission outcome: only ``time_s``.

An incomplete log is read as far as it goes (``pico info`` shows what it recovered): its
``incomplete`` is true and ``problem`` (and ``incomplete_reason``, the same) says why, whether that
was known on open or found while reading (a missing tick).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pico_replay.log import schema
from pico_replay.log.metadata import Source, derive_outcome
from pico_replay.log.reader import LogReader, LogSummary, Timeline
from pico_replay.run.records import Outcome

__all__ = ["LogInfo", "log_info"]


@dataclass(frozen=True, slots=True)
class LogInfo:
    """A log's summary, FSM timeline and outcome (``None`` for runs not from the simulator)."""

    summary: LogSummary
    timeline: Timeline
    outcome: Outcome | None
    outcome_derived: bool

    @property
    def is_pico_log(self) -> bool:
        """A log of pico's (ticks, or the ``pico_run`` record of a run without any)."""
        return schema.TICK in self.summary.topics or self.summary.metadata is not None

    @property
    def incomplete_reason(self) -> str | None:
        return self.summary.problem

    def outcome_json(self) -> dict[str, Any]:
        if self.outcome is None:
            return {
                "escaped": None,
                "mission_complete": None,
                "cabinets_visited": None,
                "collisions": None,
                "time_s": self.summary.duration_s if self.is_pico_log else None,
            }
        o = self.outcome
        return {
            "escaped": o.escaped,
            "mission_complete": o.mission_complete,
            "cabinets_visited": list(o.cabinets_visited)
            if o.cabinets_visited is not None
            else None,
            "collisions": o.collisions,
            "time_s": o.time_s,
        }

    def fsm_json(self) -> list[dict[str, Any]]:
        start = self.summary.start_ns or 0
        return [
            {
                "machine": run.machine,
                "state": run.state,
                "from_s": (run.from_ns - start) / 1e9,
                "to_s": (run.to_ns - start) / 1e9,
            }
            for run in self.timeline.fsm
        ]

    def to_json(self) -> dict[str, Any]:
        """The ``pico info --json`` object."""
        s, meta = self.summary, self.summary.metadata
        return {
            "duration_s": s.duration_s,
            "source": meta.source.value if meta is not None else None,
            "seed": meta.seed if meta is not None else None,
            "stack": dict(meta.stack) if meta is not None and meta.stack is not None else None,
            "topics": {
                topic: {"type": t.msgtype, "count": t.count, "rate_hz": s.rate_hz(topic)}
                for topic, t in sorted(s.topics.items())
            },
            "outcome": self.outcome_json(),
            "fsm": self.fsm_json(),
            "path": str(s.path),
            "ticks": s.tick_count,
            "scenario": meta.scenario if meta is not None else None,
            "mission": meta.mission.value if meta is not None and meta.mission else None,
            "tool_version": meta.tool_version if meta is not None else None,
            "git_commit": meta.git_commit if meta is not None else None,
            "git_dirty": meta.git_dirty if meta is not None else None,
            "attachments": [a.name for a in s.attachments],
            "incomplete": s.incomplete,
            "problem": s.problem,
            "incomplete_reason": s.problem,
            "interrupted": s.interrupted,
            "outcome_derived": self.outcome_derived,
            "events": len(self.timeline.events),
        }


def log_info(path: Path) -> LogInfo:
    """Read what ``pico info`` shows, of an incomplete log too (its reason in the summary's
    ``problem``); raises :class:`LogError` for an unreadable file."""
    with LogReader(path, allow_incomplete=True) as reader:
        timeline = reader.timeline()  # (which checks the ticks too)
        reason = reader.incomplete_reason
        summary = dataclasses.replace(
            reader.summary(), incomplete=reason is not None, problem=reason
        )
    outcome, derived = summary.outcome, False
    meta = summary.metadata
    if (
        outcome is None
        and meta is not None
        and meta.source is Source.sim
        and summary.start_ns is not None
        and summary.end_ns is not None
    ):
        outcome = derive_outcome(timeline.events, meta.mission, summary.start_ns, summary.end_ns)
        derived = True
    return LogInfo(summary, timeline, outcome, derived)
