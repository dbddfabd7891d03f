"""The escape-room stack: perception → world model → monitor → strategy → control, per tick.

The information architecture of the group 6, Mobile Robot Control 2020 wiki (Perception, World
Model, Monitor & Strategy, Control), composed as a step function over an explicit, frozen state
(:class:`EscapeStackState`); :class:`EscapeStack` holds that state between calls, so drivers see
the ``step(tick) -> (Command, Trace)`` of ``pico_replay.run.records.Stack``. Every component is
replaceable through the registry (:mod:`pico_stack.stacks.registry`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Protocol

from pico_stack.control.motion import Objective
from pico_stack.frames import Command, FsmStatus, LaserScan, PoseEstimate, Tick, Trace
from pico_stack.perception.features import Features, ScanPoints
from pico_stack.strategy.escape import EscapeMemory, EscapeState, Guards
from pico_stack.world_model.model import WorldModel, debug_geometry, update_world_model

__all__ = [
    "ControlComponent",
    "EscapeStack",
    "EscapeStackState",
    "MonitorComponent",
    "PerceptionComponent",
    "StrategyComponent",
    "WorldModelComponent",
    "escape_step",
]

#: The FSM name in traces.
MACHINE = "escape"


class PerceptionComponent(Protocol):
    def __call__(self, scan: LaserScan, /) -> Features: ...


class WorldModelComponent(Protocol):
    def __call__(
        self, world: WorldModel, tick: Tick, features: Features | None, /
    ) -> WorldModel: ...


class MonitorComponent(Protocol):
    def __call__(self, world: WorldModel, memory: EscapeMemory, /) -> Guards: ...


class StrategyComponent(Protocol):
    def __call__(
        self, world: WorldModel, guards: Guards, memory: EscapeMemory, /
    ) -> tuple[EscapeMemory, Objective]: ...


class ControlComponent(Protocol):
    def __call__(self, objective: Objective, points: ScanPoints | None, /) -> Command: ...


@dataclass(frozen=True, slots=True)
class EscapeStackState:
    """Everything the escape stack remembers between ticks."""

    world: WorldModel = field(default_factory=WorldModel)
    memory: EscapeMemory = field(default_factory=EscapeMemory)
    ticks: int = 0


def escape_step(
    state: EscapeStackState,
    tick: Tick,
    perception: PerceptionComponent,
    monitor: MonitorComponent,
    strategy: StrategyComponent,
    control: ControlComponent,
    world_model: WorldModelComponent = update_world_model,
) -> tuple[EscapeStackState, Command, Trace]:
    """One control-loop iteration of the escape stack, as a function of its state."""
    features = perception(tick.laser) if tick.laser is not None else None
    world = world_model(state.world, tick, features)
    guards = monitor(world, state.memory)
    memory, objective = strategy(world, guards, state.memory)
    command = control(objective, world.points)
    moved = memory.state is not state.memory.state
    fsm = FsmStatus(
        MACHINE,
        memory.state.value,
        memory.event.value if moved and memory.event is not None else None,
    )
    pose = None if world.odom is None else PoseEstimate(world.odom.x, world.odom.y, world.odom.a)
    setpoint = objective.point if objective.kind == "point" else None
    trace = Trace(pose=pose, fsm=fsm, debug=debug_geometry(world, setpoint))
    return EscapeStackState(world, memory, state.ticks + 1), command, trace


@dataclass(slots=True)
class EscapeStack:
    """The escape stack with its state: ``step(tick) -> (Command, Trace)``."""

    perception: PerceptionComponent
    monitor: MonitorComponent
    strategy: StrategyComponent
    control: ControlComponent
    state: EscapeStackState = field(default_factory=EscapeStackState)
    world_model: WorldModelComponent = update_world_model

    #: The parts a timing wrapper times (pico_replay.run.timing.TimedStack), in the order of a step.
    timed_components: ClassVar[tuple[str, ...]] = (
        "perception",
        "world_model",
        "monitor",
        "strategy",
        "control",
    )

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        self.state, command, trace = escape_step(
            self.state,
            tick,
            self.perception,
            self.monitor,
            self.strategy,
            self.control,
            self.world_model,
        )
        return command, trace

    @property
    def fsm_state(self) -> EscapeState:
        return self.state.memory.state

    def reset(self) -> None:
        self.state = EscapeStackState()
