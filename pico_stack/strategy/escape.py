"""Monitor and strategy of the escape-room challenge: guards, a transition table and objectives.

The split follows the group 6, Mobile Robot Control 2020 wiki: *Monitor* maps the world model to
discrete guards (a wall, a gap, a corner or the exit walls found, plus the guards the transitions
need: close to a wall, at the gap, gap lost, past the finish), and *Strategy* runs the finite state
machine FindWall → FollowWall ⇄ CrossToWall → GoToGap → GoToFinish → Finished, telling control what
to do in each state. FindWall drives to the nearest wall; FollowWall follows the wall closest to
PICO (renewed every tick, as in 2020); CrossToWall cuts a concave corner ahead by following the
wall beyond it; GoToGap drives to the gap set-point; GoToFinish drives through the opening and
down the exit corridor.

The monitor owns the guards, the FSM owns the transitions: :data:`TRANSITIONS` maps
``(state, event)`` to the next state, and in each state the events are tried in the order of
:data:`PRIORITY`; the first one whose guard holds fires.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from pico_stack.control.motion import Objective
from pico_stack.frames import Odometry
from pico_stack.geometry import Pose2
from pico_stack.params import FollowWallParams, MonitorParams, Params
from pico_stack.perception.features import Corner, Gap, Line, Vec2
from pico_stack.world_model.model import WorldModel

__all__ = [
    "PRIORITY",
    "TRANSITIONS",
    "EscapeEvent",
    "EscapeMemory",
    "EscapeMonitor",
    "EscapeState",
    "EscapeStrategy",
    "Guards",
    "transition",
]


class EscapeState(StrEnum):
    FindWall = "FindWall"
    FollowWall = "FollowWall"
    CrossToWall = "CrossToWall"
    GoToGap = "GoToGap"
    GoToFinish = "GoToFinish"
    Finished = "Finished"


class EscapeEvent(StrEnum):
    close_to_wall = "close_to_wall"
    gap_found = "gap_found"
    corner_found = "corner_found"
    wall_reached = "wall_reached"
    wall_lost = "wall_lost"
    at_gap = "at_gap"
    gap_lost = "gap_lost"
    past_finish = "past_finish"


S, E = EscapeState, EscapeEvent

#: The transition table of the escape FSM.
TRANSITIONS: dict[tuple[EscapeState, EscapeEvent], EscapeState] = {
    (S.FindWall, E.gap_found): S.GoToGap,
    (S.FindWall, E.close_to_wall): S.FollowWall,
    (S.FollowWall, E.gap_found): S.GoToGap,
    (S.FollowWall, E.corner_found): S.CrossToWall,
    (S.FollowWall, E.wall_lost): S.FindWall,
    (S.CrossToWall, E.gap_found): S.GoToGap,
    (S.CrossToWall, E.wall_reached): S.FollowWall,
    (S.GoToGap, E.at_gap): S.GoToFinish,
    (S.GoToGap, E.gap_lost): S.FollowWall,
    (S.GoToFinish, E.past_finish): S.Finished,
}

#: Per state, the order in which events are tried.
PRIORITY: dict[EscapeState, tuple[EscapeEvent, ...]] = {
    state: tuple(ev for (st, ev) in TRANSITIONS if st is state) for state in EscapeState
}


@dataclass(frozen=True, slots=True)
class Guards:
    """The monitor's view of one tick. ``corner`` is the concave corner ahead (if any) and
    ``cross_wall`` the wall beyond it that CrossToWall follows. ``gap`` is the gap to drive to:
    in GoToGap the one tracked from the previous ticks, else the widest."""

    wall_found: bool = False
    close_to_wall: bool = False
    gap_found: bool = False
    at_gap: bool = False
    gap_lost: bool = False
    corner_found: bool = False
    exit_wall_found: bool = False
    past_finish: bool = False
    corner: Corner | None = None
    cross_wall: Line | None = None
    gap: Gap | None = None

    def holds(self, event: EscapeEvent) -> bool:
        """Whether the guard of ``event`` holds."""
        if event is E.wall_reached:
            return not self.corner_found
        if event is E.wall_lost:
            return not self.wall_found
        return bool(getattr(self, event.value))


@dataclass(frozen=True, slots=True)
class EscapeMemory:
    """The strategy's explicit state between ticks: FSM state, the event of the last transition,
    ticks since then, consecutive ticks without the gap, and the set-point of the gap being
    driven to with the odometry pose it was seen from (GoToGap keeps tracking the same opening
    by it, and rides out a tick or two without seeing it)."""

    state: EscapeState = S.FindWall
    event: EscapeEvent | None = None
    ticks_in_state: int = 0
    ticks_without_gap: int = 0
    last_setpoint: Vec2 | None = None
    last_setpoint_odom: Odometry | None = None


def transition(state: EscapeState, guards: Guards) -> tuple[EscapeState, EscapeEvent | None]:
    """One FSM step: the first event of ``PRIORITY[state]`` whose guard holds, and its target."""
    for event in PRIORITY[state]:
        if guards.holds(event):
            return TRANSITIONS[(state, event)], event
    return state, None


def _bearing(p: Vec2) -> float:
    return math.atan2(p[1], p[0])


@dataclass(frozen=True, slots=True)
class EscapeMonitor:
    """The registered monitor component: guards from the world model and the memory."""

    params: MonitorParams
    follow: FollowWallParams

    def __call__(self, world: WorldModel, memory: EscapeMemory) -> Guards:
        p = self.params
        closest = world.closest_segment
        gap = self._gap(world, memory)
        corner, cross_wall = self._corner_ahead(world)
        missing = 0 if gap is not None else memory.ticks_without_gap + 1
        past = False
        if world.points is not None:
            x, y = world.points.x, world.points.y
            ahead = x > 0.0
            past = not bool(
                np.any(x[ahead] * x[ahead] + y[ahead] * y[ahead] < p.finish_clear * p.finish_clear)
            )
        return Guards(
            wall_found=closest is not None,
            close_to_wall=closest is not None and closest.distance_to() < p.close_to_wall,
            gap_found=gap is not None,
            at_gap=gap is not None and math.hypot(*gap.setpoint) < p.at_gap,
            gap_lost=missing >= p.gap_lost_ticks,
            corner_found=corner is not None,
            exit_wall_found=len(world.exit_walls) == 2,
            past_finish=past,
            corner=corner,
            cross_wall=cross_wall,
            gap=gap,
        )

    def _gap(self, world: WorldModel, memory: EscapeMemory) -> Gap | None:
        """In GoToGap the gap whose set-point is nearest to where the tracked one is expected
        (within ``gap_track``), else the widest gap."""
        if memory.state is not S.GoToGap or memory.last_setpoint is None:
            return world.best_gap
        ex, ey = reproject(memory.last_setpoint, memory.last_setpoint_odom, world.odom)
        best: Gap | None = None
        best_d = self.params.gap_track
        for g in world.gaps:
            d = math.hypot(g.setpoint[0] - ex, g.setpoint[1] - ey)
            if d < best_d:
                best, best_d = g, d
        return best

    def _corner_ahead(self, world: WorldModel) -> tuple[Corner | None, Line | None]:
        best: Corner | None = None
        best_d = math.inf
        for c in world.corners:
            if c.convex:
                continue
            d = math.hypot(*c.point)
            if (
                d < self.params.corner_distance
                and abs(_bearing(c.point)) < self.params.corner_cone
                and d < best_d
            ):
                best, best_d = c, d
        if best is None:
            return None, None
        # Travelling begin→end keeps the wall on the right, so the wall beyond the corner is the
        # later line in scan order; with the wall on the left it is the earlier one.
        k = best.lines[1] if self.follow.side == "right" else best.lines[0]
        return best, world.segments[k]


def reproject(point: Vec2, seen_from: Odometry | None, now: Odometry | None) -> Vec2:
    """``point`` (robot frame at ``seen_from``) in the robot frame at ``now``, by odometry."""
    if seen_from is None or now is None:
        return point
    delta = Pose2(now.x, now.y, now.a).between(Pose2(seen_from.x, seen_from.y, seen_from.a))
    out = delta.apply(np.array(point))
    return (float(out[0]), float(out[1]))


def _finish_target(world: WorldModel, lookahead: float) -> Vec2:
    """Where to drive in GoToFinish: through the opening most straight ahead, else along the
    corridor, centred between the nearest returns left and right, else straight on."""
    ahead: Gap | None = None
    for g in world.gaps:
        if g.middle[0] > 0.0 and (
            ahead is None or abs(_bearing(g.middle)) < abs(_bearing(ahead.middle))
        ):
            ahead = g
    if ahead is not None:
        mx, my = ahead.middle
        return (mx + lookahead * ahead.through[0], my + lookahead * ahead.through[1])
    if world.points is not None:
        x, y = world.points.x, world.points.y
        beside = np.abs(x) < 0.4
        left = y[beside & (y > 0.0)]
        right = y[beside & (y < 0.0)]
        if left.size and right.size:
            return (lookahead, (float(left.min()) + float(right.max())) / 2.0)
    return (lookahead, 0.0)


@dataclass(frozen=True, slots=True)
class EscapeStrategy:
    """The registered strategy component: the FSM step plus the objective of the new state."""

    params: Params

    def __call__(
        self, world: WorldModel, guards: Guards, memory: EscapeMemory
    ) -> tuple[EscapeMemory, Objective]:
        state, event = transition(memory.state, guards)
        gap = guards.gap
        if state is not S.GoToGap:
            last, last_odom = None, None
        elif gap is not None:
            last, last_odom = gap.setpoint, world.odom
        else:
            last, last_odom = memory.last_setpoint, memory.last_setpoint_odom
        new = EscapeMemory(
            state=state,
            event=event if event is not None else memory.event,
            ticks_in_state=0 if event is not None else memory.ticks_in_state + 1,
            ticks_without_gap=0 if gap is not None else memory.ticks_without_gap + 1,
            last_setpoint=last,
            last_setpoint_odom=last_odom,
        )
        return new, self._objective(state, world, guards, new)

    def _objective(
        self, state: EscapeState, world: WorldModel, guards: Guards, memory: EscapeMemory
    ) -> Objective:
        follow = self.params.control.follow_wall
        closest = world.reference_wall(follow.closest_by)
        if state is S.FindWall:
            near = world.closest_segment
            if near is None:
                return Objective.go_to((follow.lookahead, 0.0))
            px, py = near.closest_point()
            d = math.hypot(px, py)
            k = max(d - follow.wall_distance, 0.0) / d if d > 0.0 else 0.0
            return Objective.go_to((px * k, py * k)) if k > 0.0 else Objective.follow(near)
        if state is S.FollowWall:
            return Objective.follow(closest) if closest is not None else Objective.stop()
        if state is S.CrossToWall:
            wall = guards.cross_wall if guards.cross_wall is not None else closest
            return Objective.follow(wall) if wall is not None else Objective.stop()
        if state is S.GoToGap:
            gap = guards.gap
            if gap is not None:
                return Objective.go_to(gap.setpoint)
            if memory.last_setpoint is not None:
                return Objective.go_to(
                    reproject(memory.last_setpoint, memory.last_setpoint_odom, world.odom)
                )
            return Objective.stop()
        if state is S.GoToFinish:
            return Objective.go_to(_finish_target(world, follow.lookahead))
        return Objective.stop()
