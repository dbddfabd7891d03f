"""Trivial scripted stacks for tests and examples: no perception, no map, odometry only."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from pico_stack.frames import Command, FsmStatus, Odometry, PoseEstimate, Tick, Trace
from pico_stack.geometry import wrap

__all__ = ["CommandScript", "SquareDriver", "SquareState"]


class CommandScript:
    """Sends ``commands[tick.index]``, then the last one for ever (an empty script sends zeros)."""

    def __init__(self, commands: Sequence[Command]) -> None:
        self.commands = tuple(commands)
        self.ticks: list[Tick] = []

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        self.ticks.append(tick)
        if not self.commands:
            return Command(), Trace()
        return self.commands[min(tick.index, len(self.commands) - 1)], Trace()


@dataclass(frozen=True, slots=True)
class SquareState:
    """Where the square driver is: side ``side`` (0..), phase ``drive`` or ``turn``, and the
    odometry pose at which the phase began."""

    side: int = 0
    phase: str = "drive"
    began: Odometry | None = None
    last: Odometry | None = None


class SquareDriver:
    """Drives a counter-clockwise square of ``side_m`` by odometry: straight at ``speed_mps``, then
    a quarter turn at ``turn_radps``, ``sides`` times, then stops."""

    def __init__(
        self,
        side_m: float = 1.0,
        *,
        speed_mps: float = 0.3,
        turn_radps: float = 0.6,
        sides: int = 4,
    ) -> None:
        self.side_m = side_m
        self.speed_mps = speed_mps
        self.turn_radps = turn_radps
        self.sides = sides
        self.state = SquareState()

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        st = self.state
        odom = tick.odom if tick.odom is not None else st.last
        if odom is None:
            return Command(), Trace()
        st = replace(st, last=odom, began=st.began if st.began is not None else odom)
        began = st.began
        assert began is not None
        if st.side >= self.sides:
            command = Command()
        elif st.phase == "drive":
            if math.hypot(odom.x - began.x, odom.y - began.y) >= self.side_m:
                st = replace(st, phase="turn", began=odom)
                command = Command(va=self.turn_radps)
            else:
                command = Command(vx=self.speed_mps)
        elif abs(wrap(odom.a - began.a)) >= math.pi / 2:
            st = replace(st, side=st.side + 1, phase="drive", began=odom)
            command = Command(vx=self.speed_mps) if st.side < self.sides else Command()
        else:
            command = Command(va=self.turn_radps)
        self.state = st
        trace = Trace(
            pose=PoseEstimate(odom.x, odom.y, odom.a),
            fsm=FsmStatus("square", f"{st.phase} {st.side}"),
        )
        return command, trace
