"""Records produced by the lockstep driver, shared by record, replay and the log writer."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

from pico_replay.run.timing import StepTiming
from pico_stack.frames import Command, Tick, Trace
from pico_stack.geometry import Pose2

__all__ = ["EventKind", "Outcome", "SimEvent", "Stack", "TickRecord"]


class Stack(Protocol):
    """What the drivers need of a stack: one control-loop iteration over its own explicit state."""

    def step(self, tick: Tick) -> tuple[Command, Trace]: ...


class EventKind(StrEnum):
    collision = "collision"  # a footprint corner touched a wall, cabinet or object
    door_request = "door_request"  # the robot asked for a door to open
    door_opening = "door_opening"  # a door within reach started to slide
    object_started = "object_started"  # a moving object was triggered
    escaped = "escaped"  # the robot's centre crossed the finish line
    cabinet_reached = "cabinet_reached"  # the robot announced a cabinet while inside its square
    time_limit = "time_limit"  # the scenario's time limit ran out


@dataclass(frozen=True, slots=True)
class SimEvent:
    """Something the simulator observed at simulated time ``t_ns``; ``detail`` is human-readable
    (e.g. which wall or door)."""

    t_ns: int
    kind: EventKind
    detail: str = ""


@dataclass(frozen=True, slots=True)
class TickRecord:
    """One control tick of a run: what the stack got and answered, and (for simulated runs) the
    ground-truth pose at the tick and the simulator events since the previous tick. ``timing``
    is what the step took (a measurement, not part of the stack's deterministic output) and,
    under a compute-time model, the simulated time it was charged."""

    tick: Tick
    command: Command
    trace: Trace
    ground_truth: Pose2 | None = None
    events: tuple[SimEvent, ...] = ()
    timing: StepTiming | None = None


@dataclass(frozen=True, slots=True)
class Outcome:
    """How a run ended, as `pico info --json` reports it; ``None`` where a field does not apply."""

    escaped: bool | None
    mission_complete: bool | None
    cabinets_visited: tuple[int, ...] | None
    collisions: int
    time_s: float
