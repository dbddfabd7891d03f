"""The hospital stack, as far as it exists: perception and localization every tick, and a scripted
route for its motion.

Perception (the split-and-merge lines and corners, :mod:`pico_stack.perception.split_merge`) and the
particle-filter localization (:mod:`pico_stack.localization`) are those of the group 6, Mobile Robot
Control 2020 wiki. The planning, monitor and strategy of the wiki's hospital FSM are not built yet:
until they are, PICO stays in ``LOCALIZATION`` until its position is confirmed (going to
``LOCALIZATION_FAILED`` for a small rotation, as in the wiki, while it sees fewer than three corners
or after ``hospital.localize_ticks`` without success), and then drives the waypoints of
``hospital.route.waypoints`` (map frame) one after the other with ``GoToPoint`` on the localization
estimate (``DRIVE``), stopping when it loses its position (back to ``LOCALIZATION``) and at the end
of the route (``DONE``). This scripted route is a stand-in for the planner, for tests and
measurements of the localization while driving.

Trace: the pose estimate in the map frame with the particle spread as its uncertainty, the FSM
``hospital`` state, and debug geometry with the scan's lines and corners (robot frame), the current
route target and the resampled particles (map frame). The certainty and the sampling ellipse are on
:attr:`HospitalStack.localization`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from pico_stack.control.motion import go_to_point, keep_clear
from pico_stack.frames import (
    Command,
    DebugGeometry,
    FsmStatus,
    LaserScan,
    Odometry,
    PoseEstimate,
    Tick,
    Trace,
)
from pico_stack.geometry import Pose2
from pico_stack.localization.tracker import LocalizationState
from pico_stack.params import Params
from pico_stack.perception.features import Corner, Features, ScanPoints

__all__ = [
    "HospitalStack",
    "HospitalState",
    "LocalizationComponent",
    "hospital_step",
]

#: The FSM name in traces.
MACHINE = "hospital"


class PerceptionComponent(Protocol):
    def __call__(self, scan: LaserScan, /) -> Features: ...


class LocalizationComponent(Protocol):
    def step(
        self,
        state: LocalizationState,
        odom: Odometry | None,
        scan: LaserScan | None,
        corners: tuple[Corner, ...] | None,
        /,
    ) -> LocalizationState: ...


@dataclass(frozen=True, slots=True)
class HospitalState:
    """What the hospital stack remembers: the localization, the FSM state, the next route
    waypoint, the newest scan's features and how many ticks the FSM has been in its state."""

    localization: LocalizationState
    fsm: str = "LOCALIZATION"
    waypoint: int = 0
    features: Features | None = None
    ticks_in_state: int = 0


def _route(params: Params) -> list[tuple[float, float]]:
    w = params.hospital.route.waypoints
    return [(w[i], w[i + 1]) for i in range(0, len(w) - 1, 2)]


def _debug(state: HospitalState, target: tuple[float, float] | None) -> DebugGeometry:
    f = state.features
    seg = np.zeros((0, 2, 2))
    cor = np.zeros((0, 2))
    convex = np.zeros(0)
    if f is not None:
        seg = np.array([[s.begin, s.end] for s in f.lines], dtype=np.float64).reshape(-1, 2, 2)
        cor = np.array([c.point for c in f.corners], dtype=np.float64).reshape(-1, 2)
        convex = np.array([1.0 if c.convex else 0.0 for c in f.corners], dtype=np.float64)
    loc = state.localization
    particles = loc.last.survivors if loc.last is not None else np.zeros((0, 3))
    return DebugGeometry(
        segments_in_robot=seg,
        corners_in_robot=cor,
        corner_convex=convex,
        setpoint_in_robot=np.array(target if target is not None else [], dtype=np.float64),
        particles_in_map=particles,
    )


def hospital_step(
    state: HospitalState,
    tick: Tick,
    params: Params,
    perception: PerceptionComponent,
    localization: LocalizationComponent,
) -> tuple[HospitalState, Command, Trace]:
    """One control-loop iteration of the hospital stack, as a function of its state."""
    features = perception(tick.laser) if tick.laser is not None else None
    loc = localization.step(
        state.localization,
        tick.odom,
        tick.laser,
        features.corners if features is not None else None,
    )
    points: ScanPoints | None = (
        features.points
        if features is not None
        else (state.features.points if state.features else None)
    )
    route = _route(params)
    fsm, waypoint, event = state.fsm, state.waypoint, None
    lp, hp = params.localization, params.hospital
    confirmed = loc.confirmed(lp)
    few = features is not None and loc.observed is not None and len(loc.observed) < lp.min_corners
    if fsm in ("LOCALIZATION", "LOCALIZATION_FAILED") and confirmed:
        fsm, event = ("DRIVE", "confirmed") if waypoint < len(route) else ("DONE", "confirmed")
    elif fsm == "LOCALIZATION" and few:
        fsm, event = "LOCALIZATION_FAILED", "too_few_corners"
    elif fsm == "LOCALIZATION" and state.ticks_in_state + 1 >= hp.localize_ticks:
        fsm, event = "LOCALIZATION_FAILED", "not_confirmed"
    elif fsm == "LOCALIZATION_FAILED" and state.ticks_in_state + 1 >= hp.turn_ticks and not few:
        fsm, event = "LOCALIZATION", "turned"
    elif fsm == "DRIVE" and (loc.certainty_m is None or loc.certainty_m > lp.lost_above_m):
        fsm, event = "LOCALIZATION", "lost"
    command = Command()
    if fsm == "LOCALIZATION_FAILED":
        command = Command(va=params.hospital.route.search_turn_radps)
    target: tuple[float, float] | None = None
    if fsm == "DRIVE" and loc.estimate is not None:
        est = loc.estimate
        wx, wy = route[waypoint]
        if math.hypot(wx - est.x, wy - est.y) <= params.hospital.route.reach_m:
            waypoint += 1
            if waypoint >= len(route):
                fsm, event = "DONE", "route_done"
        if fsm == "DRIVE":
            wx, wy = route[waypoint]
            local = est.inverse().apply(np.array([wx, wy]))
            target = (float(local[0]), float(local[1]))
            cmd = go_to_point(target, params.control)
            k = params.hospital.route.speed_scale
            command = Command(cmd.vx * k, cmd.vy * k, cmd.va)
            if points is not None:
                command = keep_clear(command, points.x, points.y, params.control)
    ticks = state.ticks_in_state + 1 if fsm == state.fsm else 0
    new = HospitalState(
        loc, fsm, waypoint, features if features is not None else state.features, ticks
    )
    pose = None
    if loc.estimate is not None:
        sxy = loc.last.sigma_xy_m if loc.last is not None else 0.0
        sa = loc.last.sigma_a_rad if loc.last is not None else 0.0
        pose = PoseEstimate(loc.estimate.x, loc.estimate.y, loc.estimate.a, sxy, sa, "map")
    trace = Trace(pose=pose, fsm=FsmStatus(MACHINE, fsm, event), debug=_debug(new, target))
    return new, command, trace


@dataclass(slots=True)
class HospitalStack:
    """The hospital stack with its state: ``step(tick) -> (Command, Trace)``."""

    params: Params
    perception: PerceptionComponent
    localizer: LocalizationComponent
    initial: HospitalState
    state: HospitalState = field(init=False)

    def __post_init__(self) -> None:
        self.state = self.initial

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        self.state, command, trace = hospital_step(
            self.state, tick, self.params, self.perception, self.localizer
        )
        return command, trace

    @property
    def localization(self) -> LocalizationState:
        return self.state.localization

    @property
    def estimate(self) -> Pose2 | None:
        return self.state.localization.estimate

    def reset(self) -> None:
        self.state = self.initial
