"""The simulator as a pure step: ``step(world, state, command, streams) -> (state, output)``.

It reproduces one cycle of the 2020 course simulator (tue-robotics/emc_simulator@d25f16a
``src/main.cpp`` main loop), in its order: take the newest command (if any) → move the base →
move the objects → collision test → door requests → slide the doors → re-draw the wheel factors
→ publish laser and odometry. Cycle ``k`` is at ``cycle_time_ns(k)`` (see
:mod:`pico_replay.sim.config`); :func:`reset` gives cycle 0 (the initial state, published as is)
and each :func:`step` the next cycle.

Randomness comes only from :class:`SimStreams`: one generator for laser noise (exactly N draws
per cycle) and one for the wheel factors (three draws per re-draw), spawned from the run seed with
separate ``spawn_key``s, so drawing more numbers in one never changes the other. The start pose
uses a stream of the scenario seed (:mod:`pico_replay.sim.world`).

Odometry (30 Hz, absolute, yaw in (-pi, pi]): ``exact`` is ``start⁻¹ ∘ true pose``; ``uncertain``
integrates the commanded, capped twist from (0, 0, 0) while the world moves with the twist of the
wheel-mismatch model, whose factors are re-drawn after every cycle that falls in a simulated
second with ``sec % 6 == 0`` (2020: wall-clock seconds) and held otherwise.

A command is held for ever (no watchdog); ``open_door`` and ``speak`` act once, in the cycle that
receives them. Collisions are reported on the first cycle of each contact and never stop the
robot. The finish line fires once, when the segment between consecutive true centres crosses it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.run.records import EventKind, SimEvent
from pico_replay.sim.base import Twist, cap_twist, draw_wheel_factors, integrate, mismatch_twist
from pico_replay.sim.collision import footprint_radius, footprint_touches
from pico_replay.sim.config import NS_PER_S, cycle_time_ns
from pico_replay.sim.doors import DoorState, advance_door, initial_door_state, request_door
from pico_replay.sim.lrf import (
    cast_ranges,
    closest_distance_sq,
    noisy_scan,
)
from pico_replay.sim.objects import ObjectState, initial_object_state, step_object
from pico_replay.sim.shapes import polygon_segments, segments_cross
from pico_replay.sim.world import World
from pico_stack.frames import Command, LaserScan, Odometry
from pico_stack.geometry import Pose2
from pico_stack.maps.model import OdometryMode

__all__ = [
    "SIM_SPAWN_KEY",
    "SimOutput",
    "SimState",
    "SimStreams",
    "dynamic_segments",
    "exact_ranges",
    "reset",
    "step",
]

FloatArray = NDArray[np.float64]

#: The simulator's child of the run's root seed: ``SeedSequence(seed, spawn_key=(SIM_SPAWN_KEY,))``.
SIM_SPAWN_KEY = 0

_UNIT_FACTORS: Twist = (1.0, 1.0, 1.0)
_NO_SEGMENTS = np.zeros((0, 2, 2))


@dataclass(frozen=True, slots=True)
class SimStreams:
    """The simulator's random streams: ``laser`` noise and ``wheels`` mismatch factors."""

    laser: np.random.Generator
    wheels: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> SimStreams:
        """Streams of run seed ``seed``: spawn keys ``(SIM_SPAWN_KEY, 0)`` and ``(.., 1)``."""

        def child(i: int) -> np.random.Generator:
            seq = np.random.SeedSequence(seed, spawn_key=(SIM_SPAWN_KEY, i))
            return np.random.Generator(np.random.PCG64(seq))

        return cls(laser=child(0), wheels=child(1))


@dataclass(frozen=True, slots=True)
class SimState:
    """Everything that changes during a run, after cycle ``cycle``. ``pose`` is the true pose in
    the map frame, ``twist`` the commanded (capped) twist in force, ``odom_pose`` the integrated
    odometry (uncertain mode), ``wheel_factors`` the mismatch factors for the next cycle."""

    cycle: int
    pose: Pose2
    twist: Twist
    odom_pose: Pose2
    wheel_factors: Twist
    doors: tuple[DoorState, ...]
    objects: tuple[ObjectState, ...]
    in_contact: bool = False
    escaped: bool = False


@dataclass(frozen=True, slots=True)
class SimOutput:
    """What cycle ``t_ns`` published and observed: the scan, odometry, the true pose (map frame),
    events of this cycle and the sentence spoken in it (if any)."""

    t_ns: int
    laser: LaserScan
    odom: Odometry
    pose: Pose2
    events: tuple[SimEvent, ...] = ()
    spoken: str | None = None


def reset(world: World, streams: SimStreams) -> tuple[SimState, SimOutput]:
    """Cycle 0: the robot at ``world.start``, at rest, doors and objects at their start."""
    factors = _UNIT_FACTORS
    if world.odometry is OdometryMode.uncertain:
        factors = draw_wheel_factors(streams.wheels, world.config.wheel_factor_spread)
    state = SimState(
        cycle=0,
        pose=world.start,
        twist=(0.0, 0.0, 0.0),
        odom_pose=Pose2(),
        wheel_factors=factors,
        doors=tuple(
            initial_door_state(d, o)
            for d, o in zip(world.doors, world.doors_open_at_start, strict=True)
        ),
        objects=tuple(initial_object_state(o) for o in world.moving_objects),
    )
    dist_sq = closest_distance_sq(state.pose.x, state.pose.y, world.static)
    return state, _publish(world, state, streams, dist_sq, events=(), spoken=None)


def step(
    world: World, state: SimState, command: Command | None, streams: SimStreams
) -> tuple[SimState, SimOutput]:
    """Advance one cycle. ``command`` is the newest command received since the previous cycle, or
    ``None`` when none arrived (the previous twist stays in force)."""
    cfg = world.config
    dt = cfg.dt_s
    cycle = state.cycle + 1
    t_ns = cycle_time_ns(cycle, cfg.cycle_hz)
    events: list[SimEvent] = []
    twist = state.twist if command is None else cap_twist(command, cfg)
    uncertain = world.odometry is OdometryMode.uncertain

    # Base.
    world_twist = (
        mismatch_twist(twist, state.wheel_factors, cfg.wheel_lever_m) if uncertain else twist
    )
    pose = integrate(state.pose, world_twist, dt)
    odom_pose = integrate(state.odom_pose, twist, dt) if uncertain else state.odom_pose

    # Moving objects.
    objects: list[ObjectState] = []
    for k, (obj, ost) in enumerate(zip(world.moving_objects, state.objects, strict=True)):
        new, started = step_object(obj, ost, pose.x, pose.y, dt_s=dt, config=cfg)
        if started:
            events.append(SimEvent(t_ns, EventKind.object_started, f"moving object {k}"))
        objects.append(new)

    # Collision.
    static_dist_sq = closest_distance_sq(pose.x, pose.y, world.static)
    touched = _contact(world, pose, objects, static_dist_sq)
    if touched is not None and not state.in_contact:
        events.append(SimEvent(t_ns, EventKind.collision, touched))

    # Doors.
    doors = list(state.doors)
    if command is not None and command.open_door:
        events.append(SimEvent(t_ns, EventKind.door_request, f"at ({pose.x:.3f}, {pose.y:.3f})"))
        for i, door in enumerate(world.doors):
            before = doors[i]
            doors[i] = request_door(door, before, pose.x, pose.y, cfg)
            if doors[i].opening and not before.opening:
                events.append(SimEvent(t_ns, EventKind.door_opening, f"door {door.index}"))
    doors = [advance_door(d, s, dt, cfg) for d, s in zip(world.doors, doors, strict=True)]

    # Finish line.
    escaped = state.escaped
    if not escaped and world.finish_line is not None:
        (ax, ay), (bx, by) = world.finish_line.tolist()
        if segments_cross((state.pose.x, state.pose.y), (pose.x, pose.y), (ax, ay), (bx, by)):
            escaped = True
            events.append(SimEvent(t_ns, EventKind.escaped, f"at ({pose.x:.3f}, {pose.y:.3f})"))

    # Wheel factors for the next cycle.
    factors = state.wheel_factors
    if uncertain and (t_ns // NS_PER_S) % cfg.wheel_resample_period_s == 0:
        factors = draw_wheel_factors(streams.wheels, cfg.wheel_factor_spread)

    new_state = SimState(
        cycle=cycle,
        pose=pose,
        twist=twist,
        odom_pose=odom_pose,
        wheel_factors=factors,
        doors=tuple(doors),
        objects=tuple(objects),
        in_contact=touched is not None,
        escaped=escaped,
    )
    spoken = None if command is None else command.speak
    return new_state, _publish(
        world, new_state, streams, static_dist_sq, events=tuple(events), spoken=spoken
    )


def dynamic_segments(world: World, state: SimState) -> FloatArray:
    """Segments ``(K, 2, 2)`` of the doors (at their current offset) and moving objects."""
    return world.dynamic.segments + _dynamic_shift(world, state)[:, None, :]


def _dynamic_shift(world: World, state: SimState) -> FloatArray:
    """Translation ``(K, 2)`` of each of ``world.dynamic``'s segments in ``state``."""
    shifts = [
        (d.offset_m * float(slide[0]), d.offset_m * float(slide[1]))
        for d, slide in zip(state.doors, world.door_slide, strict=True)
    ]
    shifts += [(o.x, o.y) for o in state.objects]
    return np.repeat(np.array(shifts).reshape(-1, 2), 4, axis=0)


def _contact(
    world: World, pose: Pose2, objects: list[ObjectState], static_dist_sq: FloatArray
) -> str | None:
    """What the footprint touches (a label), or ``None``. Doors do not count (2020)."""
    cfg = world.config
    reach = footprint_radius(cfg) + cfg.contact_distance_m
    if static_dist_sq.shape[0] and float(static_dist_sq.min()) <= reach * reach:
        for i in np.flatnonzero(static_dist_sq <= reach * reach):
            seg = world.static.segments[i : i + 1]
            if footprint_touches(pose, seg, (), cfg):
                return world.static_labels[int(i)]
    for (cx, cy, radius), poly, label in zip(
        world.solid_circles, world.solids, world.solid_labels, strict=True
    ):
        if math.hypot(cx - pose.x, cy - pose.y) <= radius + reach and footprint_touches(
            pose, _NO_SEGMENTS, (poly,), cfg
        ):
            return f"inside {label}"
    for k, (obj, ost) in enumerate(zip(world.moving_objects, objects, strict=True)):
        half_diagonal = 0.5 * math.hypot(obj.length_m, obj.width_m)
        if math.hypot(ost.x - pose.x, ost.y - pose.y) > half_diagonal + reach:
            continue
        poly = world.object_corners[k] + np.array([ost.x, ost.y])
        if footprint_touches(pose, polygon_segments(poly), (poly,), cfg):
            return f"moving object {k}"
    return None


def exact_ranges(
    world: World, state: SimState, static_dist_sq: FloatArray | None = None
) -> FloatArray:
    """Noise-free ranges ``(N,)`` in m of the scan in ``state`` (float64, +inf = no return).

    The 2020 range quirk: a segment is dropped only when its closest point is beyond
    ``range_max``; the others give full ray distances. ``static_dist_sq`` are the squared
    distances of the static segments from the robot centre, when already computed."""
    pose = state.pose
    if static_dist_sq is None:
        static_dist_sq = closest_distance_sq(pose.x, pose.y, world.static)
    limit_sq = world.config.range_max_m * world.config.range_max_m
    visible = world.static.segments[static_dist_sq <= limit_sq]
    if world.dynamic.segments.shape[0]:
        shift = _dynamic_shift(world, state)
        keep = closest_distance_sq(pose.x, pose.y, world.dynamic, shift) <= limit_sq
        moved = world.dynamic.segments[keep] + shift[keep][:, None, :]
        visible = np.concatenate([visible, moved])
    return cast_ranges(pose, visible, world.beams)


def _publish(
    world: World,
    state: SimState,
    streams: SimStreams,
    static_dist_sq: FloatArray,
    *,
    events: tuple[SimEvent, ...],
    spoken: str | None,
) -> SimOutput:
    cfg = world.config
    t_ns = cycle_time_ns(state.cycle, cfg.cycle_hz)
    pose = state.pose
    exact = exact_ranges(world, state, static_dist_sq)
    laser = noisy_scan(t_ns, exact, streams.laser, cfg, world.no_return)
    if world.odometry is OdometryMode.uncertain:
        odom_pose = state.odom_pose
    elif pose == world.start:
        odom_pose = Pose2()  # exactly (0, 0, 0), not rounding noise
    else:
        odom_pose = world.start.between(pose)
    odom = Odometry(t_ns, odom_pose.x, odom_pose.y, odom_pose.a)
    return SimOutput(t_ns, laser, odom, pose, events, spoken)
