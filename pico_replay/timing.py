"""The tool's side of time as an input: the wall clock, and the compute-time model of a run.

:func:`timed` wraps a stack in :class:`pico_replay.run.timing.TimedStack` with
``time.perf_counter_ns`` (the only clock: pico_stack never reads one itself), so every recording
and replay logs ``/stack/timing``. :func:`compute_cost` turns a model into the per-step costs the
lockstep driver charges, reading a ``recorded`` model's times from its log. A log stores its
model in the ``pico_run`` metadata field ``compute_time``; :func:`replay_cost` is what a
re-simulation of that log charges by default: nothing for ``none``, else the times the log
itself was charged (so a ``measured`` run re-simulates deterministically).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Final

from pico_replay.errors import LogError
from pico_replay.log import schema
from pico_replay.log.metadata import RunMetadata
from pico_replay.log.reader import LogReader
from pico_replay.run.compute import ComputeCost
from pico_replay.run.timing import (
    ComputeTime,
    ComputeTimeError,
    ComputeTimeKind,
    TimedStack,
    parse_compute_time,
)

__all__ = [
    "COMPUTE_TIME_FIELD",
    "compute_cost",
    "compute_time_of",
    "parse_option",
    "recorded_costs",
    "replay_cost",
    "timed",
]

#: The ``pico_run`` metadata field that holds a run's compute-time model.
COMPUTE_TIME_FIELD: Final = "compute_time"


def timed(stack: object) -> TimedStack:
    """``stack`` with its steps and components timed by the wall clock."""
    return TimedStack(stack, time.perf_counter_ns)


def parse_option(text: str, option: str = "--compute-time") -> ComputeTime:
    """A model given on the command line; the error names the option."""
    try:
        return parse_compute_time(text)
    except ComputeTimeError as err:
        raise ComputeTimeError(f"{option} {err}") from err


def compute_time_of(metadata: RunMetadata, log: Path) -> ComputeTime:
    """The model a log was recorded with (``none`` for a log that names none)."""
    text = metadata.extra.get(COMPUTE_TIME_FIELD)
    if text is None:
        return ComputeTime()
    try:
        return parse_compute_time(text)
    except ComputeTimeError as err:
        raise LogError(f"{log}: metadata field {COMPUTE_TIME_FIELD!r}: {err}") from err


def recorded_costs(log: Path) -> tuple[int, ...]:
    """What each tick of ``log`` cost: the charged time under its model, or, for a log recorded
    without one, the measured time of each step."""
    with LogReader(log) as reader:
        free = compute_time_of(reader.metadata(), log).kind is ComputeTimeKind.none
        if schema.TIMING not in reader.summary().topics:
            raise LogError(f"{log}: has no {schema.TIMING} topic to take step times from")
        costs: list[int] = []
        for record in reader.ticks():
            if record.timing is None:
                raise LogError(f"{log}: tick {record.tick.index} has no {schema.TIMING} message")
            cost = record.timing.total_ns if free else record.timing.cost_ns
            if cost < 0:
                raise LogError(f"{log}: tick {record.tick.index}: negative step time {cost} ns")
            costs.append(cost)
    if not costs:
        raise LogError(f"{log}: has no {schema.TIMING} messages to take step times from")
    return tuple(costs)


def compute_cost(model: ComputeTime) -> ComputeCost:
    """The driver's cost model for ``model`` (reading a ``recorded`` model's log)."""
    if model.kind is ComputeTimeKind.recorded:
        assert model.log is not None
        return ComputeCost(model, recorded_costs(Path(model.log)))
    return ComputeCost(model)


def replay_cost(log: Path, metadata: RunMetadata, override: ComputeTime | None) -> ComputeCost:
    """What a re-simulation of ``log`` charges: ``override`` when given, else nothing for a log
    recorded without a model, else the times the log itself was charged."""
    if override is not None:
        return compute_cost(override)
    if compute_time_of(metadata, log).kind is ComputeTimeKind.none:
        return ComputeCost()
    return ComputeCost(ComputeTime(ComputeTimeKind.recorded, log=str(log)), recorded_costs(log))
