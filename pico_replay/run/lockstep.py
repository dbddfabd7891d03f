"""The lockstep driver: a stack and the simulator advanced together in simulated time only.

Clock. Simulator cycle ``k`` is at ``k * 10**9 // 30`` ns (:mod:`pico_replay.sim.config`); control
tick ``j`` of a loop at ``loop_hz`` is at ``floor(j * 10**9 / loop_hz)`` ns, computed exactly with
the rate as a fraction. Before tick ``j`` every cycle at or before its time has run. The tick
carries the newest laser scan and odometry published since the previous tick, or ``None`` when
nothing new arrived (the 2020 ``emc::IO::read*Data`` semantics, queue size 1). The command a tick
returns reaches the simulator at the next cycle: its twist holds from then on; ``open_door`` and
``speak`` act once. When several ticks fall between two cycles (a loop faster than 30 Hz), the
newest twist and the newest sentence win and a door request from any of them is kept, as with one
ROS topic per output.

The run ends, after the tick that observed it, at

* the scenario time limit (a ``time_limit`` event) or the optional ``duration_s`` (no event):
  ticks run while ``t < limit``, so ``duration_s * loop_hz`` ticks (rounded up);
* an escape (escape mission): at once, no grace period;
* a collision, when ``stop_on_collision`` (default: yes for escape and hospital missions, as a
  bump ends a challenge trial, 2018 escape-room rules);
* a completed hospital mission.

Hospital scoring (our reading of the 2019 hospital rules, which 2020 followed): a cabinet counts
as reached when the stack ``speak``s while the robot centre is inside the square in front of the
*next* cabinet of ``Scenario.cabinet_order`` (side = the front's length, adjacent to the front)
and its heading is within ±0.3 rad of facing the cabinet; the pose is the true pose of the cycle
that receives the sentence. The driver never sleeps and never reads the wall clock.

Compute time. Under a compute-time model other than ``none`` (:mod:`pico_replay.run.compute`) a
step that starts at ``t`` costs ``c`` ns of simulated time: the simulator keeps running meanwhile
with the last command held, the tick's command reaches it at the first cycle after ``t + c``, and
the next tick starts as ``emc::Rate`` would start it (late, when ``c`` exceeds the loop period).
Sensor messages published during the step are read by the next tick. A stack that reports its
timing (:class:`pico_replay.run.timing.TimedStack`) gets it into each record, with the charged cost;
``measured`` needs one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from pico_replay.run.compute import ComputeCost, RateSchedule
from pico_replay.run.records import EventKind, Outcome, SimEvent, Stack, TickRecord
from pico_replay.run.timing import StepTiming
from pico_replay.sim.config import NS_PER_S, SimConfig, cycle_time_ns
from pico_replay.sim.simulator import SimOutput, SimStreams, reset, step
from pico_replay.sim.world import World, build_world
from pico_stack.frames import Command, LaserScan, Odometry, Tick
from pico_stack.geometry import Pose2, wrap
from pico_stack.maps.model import Cabinet, MissionKind, Scenario

__all__ = [
    "HEADING_TOLERANCE_RAD",
    "SimRun",
    "at_cabinet",
    "simulate",
    "tick_time_ns",
]

#: How far the heading may be off facing the cabinet when announcing it.
HEADING_TOLERANCE_RAD = 0.3


def tick_time_ns(index: int, loop_hz: float) -> int:
    """Time of control tick ``index`` in ns: ``floor(index * 1e9 / loop_hz)``, exactly."""
    rate = Fraction(loop_hz).limit_denominator(1_000_000)
    return int(index * NS_PER_S / rate)


def at_cabinet(cabinet: Cabinet, pose: Pose2, tolerance_rad: float = HEADING_TOLERANCE_RAD) -> bool:
    """Whether a robot at ``pose`` (map frame) is in the approach square of ``cabinet`` and faces
    it within ``tolerance_rad``."""
    a, b = cabinet.front
    side = float(np.hypot(*(b - a)))
    goal = cabinet.approach_pose()
    local = goal.between(Pose2(pose.x, pose.y, pose.a))
    inside = abs(local.x) <= side / 2 and abs(local.y) <= side / 2
    return inside and abs(wrap(pose.a - goal.a)) <= tolerance_rad


@dataclass(frozen=True, slots=True)
class _Pending:
    """What the stack sent since the simulator's last cycle (one queue per topic)."""

    command: Command | None = None

    def add(self, command: Command) -> _Pending:
        prev = self.command
        if prev is None:
            return _Pending(command)
        return _Pending(
            Command(
                vx=command.vx,
                vy=command.vy,
                va=command.va,
                speak=command.speak if command.speak is not None else prev.speak,
                open_door=command.open_door or prev.open_door,
            )
        )


class SimRun:
    """An iterator of :class:`TickRecord` of one simulated run; :attr:`outcome` and
    :attr:`end_reason` are set once it is exhausted (:meth:`run` drains it)."""

    def __init__(self, records: Iterator[TickRecord], world: World) -> None:
        self._records = records
        self.world = world
        self.outcome: Outcome | None = None
        self.end_reason: str | None = None

    def __iter__(self) -> Iterator[TickRecord]:
        return self

    def __next__(self) -> TickRecord:
        return next(self._records)

    def run(self) -> Outcome:
        """Run to the end and return the outcome."""
        for _ in self:
            pass
        assert self.outcome is not None
        return self.outcome


def simulate(
    scenario: Scenario,
    stack: Stack,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    stop_on_collision: bool | None = None,
    on_tick: Callable[[TickRecord], None] | None = None,
    config: SimConfig | None = None,
    compute: ComputeCost | None = None,
) -> SimRun:
    """Run ``stack`` against ``scenario`` in lockstep with the simulator.

    ``seed`` is the run's root seed (default ``scenario.seed``); the start pose depends on the
    scenario seed only. ``on_tick`` is called with every record before it is yielded.
    ``compute`` is the compute-time model (default: steps are free).
    Raises :class:`~pico_replay.errors.SimError` when the scenario cannot be simulated."""
    world = build_world(scenario, config)
    run = SimRun(iter(()), world)
    run._records = _drive(
        run,
        scenario,
        world,
        stack,
        SimStreams.from_seed(scenario.seed if seed is None else seed),
        duration_s=duration_s,
        stop_on_collision=stop_on_collision,
        on_tick=on_tick,
        compute=compute or ComputeCost(),
    )
    return run


def _drive(
    run: SimRun,
    scenario: Scenario,
    world: World,
    stack: Stack,
    streams: SimStreams,
    *,
    duration_s: float | None,
    stop_on_collision: bool | None,
    on_tick: Callable[[TickRecord], None] | None,
    compute: ComputeCost,
) -> Iterator[TickRecord]:
    hz = world.config.cycle_hz
    limit_ns = round(scenario.time_limit_s * NS_PER_S)
    end_ns = limit_ns if duration_s is None else min(limit_ns, round(duration_s * NS_PER_S))
    bump_ends = (
        scenario.mission in {MissionKind.escape, MissionKind.hospital}
        if stop_on_collision is None
        else stop_on_collision
    )
    hospital = scenario.mission is MissionKind.hospital
    cabinets = {c.index: c for c in scenario.map.cabinets}
    visited: list[int] = []
    collisions = 0
    escaped = False

    state, out = reset(world, streams)
    laser: LaserScan | None = out.laser
    odom: Odometry | None = out.odom
    events: list[SimEvent] = []
    pending = _Pending()
    index = 0
    reason = "time_limit"
    end_t_ns = end_ns
    schedule = RateSchedule(scenario.loop_hz)
    t_ns = 0

    def advance(until_ns: int) -> None:
        """Run the cycles up to ``until_ns``; the first one takes what the stack sent."""
        nonlocal state, out, laser, odom, pending
        while cycle_time_ns(state.cycle + 1, hz) <= until_ns:
            state, out = step(world, state, pending.command, streams)
            pending = _Pending()
            laser, odom = out.laser, out.odom
            events.extend(out.events)
            if hospital and out.spoken is not None:
                events.extend(_score_cabinet(scenario, cabinets, visited, out))

    while True:
        if t_ns >= end_ns:
            break
        advance(t_ns)
        ground_truth, seen = state.pose, tuple(events)
        events = []
        tick = Tick(index, t_ns, laser, odom)
        laser = odom = None
        command, trace = stack.step(tick)
        timing = getattr(stack, "last_timing", None)
        timing = timing if isinstance(timing, StepTiming) else None
        cost_ns = 0 if compute.free else compute.cost_ns(index, timing)
        if timing is not None and cost_ns:
            timing = timing._replace(cost_ns=cost_ns)
        if cost_ns:
            # The world goes on while the stack computes, the last command held; this tick's
            # command lands at the first cycle after t + cost.
            advance(t_ns + cost_ns)  # (its events and messages are the next tick's)
        pending = pending.add(command)
        record = TickRecord(tick, command, trace, ground_truth, seen, timing)

        done: str | None = None
        for event in record.events:
            if event.kind is EventKind.collision:
                collisions += 1
                if bump_ends and done is None:
                    done, end_t_ns = "collision", event.t_ns
            elif event.kind is EventKind.escaped:
                escaped = True
                if scenario.mission is MissionKind.escape and done is None:
                    done, end_t_ns = "escaped", event.t_ns
            elif event.kind is EventKind.cabinet_reached and len(visited) == len(
                scenario.cabinet_order
            ):
                done, end_t_ns = "mission_complete", event.t_ns
        index += 1
        t_ns = schedule.after(cost_ns)
        if done is None and t_ns >= end_ns and end_ns == limit_ns:
            record = dataclasses.replace(
                record,
                events=(*record.events, SimEvent(limit_ns, EventKind.time_limit, "time limit")),
            )
        if on_tick is not None:
            on_tick(record)
        yield record
        if done is not None:
            reason = done
            break
    if reason == "time_limit" and end_ns != limit_ns:
        reason = "duration"

    run.end_reason = reason
    run.outcome = Outcome(
        escaped=escaped if scenario.mission is MissionKind.escape else None,
        mission_complete=(len(visited) == len(scenario.cabinet_order)) if hospital else None,
        cabinets_visited=tuple(visited) if hospital else None,
        collisions=collisions,
        time_s=end_t_ns / NS_PER_S,
    )


def _score_cabinet(
    scenario: Scenario, cabinets: dict[int, Cabinet], visited: list[int], out: SimOutput
) -> list[SimEvent]:
    """Count the next cabinet of the order if the robot announced it from its square."""
    if len(visited) >= len(scenario.cabinet_order):
        return []
    target = scenario.cabinet_order[len(visited)]
    cabinet = cabinets.get(target)
    if cabinet is None or not at_cabinet(cabinet, out.pose):
        return []
    visited.append(target)
    return [SimEvent(out.t_ns, EventKind.cabinet_reached, f"cabinet {target}: {out.spoken}")]
