from __future__ import annotations

import math

import numpy as np
import pytest

from pico_replay.sim import SimConfig, SimStreams, build_world, reset, step
from pico_replay.sim.base import cap_twist, draw_wheel_factors, integrate, mismatch_twist
from pico_replay.sim.simulator import SimOutput
from pico_replay.sim.world import World
from pico_stack.frames import Command
from pico_stack.geometry import Pose2
from pico_stack.maps.model import OdometryMode
from tests.pico_replay.sim.sim_support import map_of_segments, scenario_of, square_room

ROOM = map_of_segments(square_room(20.0))


def test_speed_cap_is_per_axis() -> None:
    cfg = SimConfig()
    assert cap_twist(Command(2.0, -2.0, 5.0), cfg) == (0.5, -0.5, 1.2)
    assert cap_twist(Command(-0.7, 0.4, -3.0), cfg) == (-0.5, 0.4, -1.2)
    assert cap_twist(Command(0.5, 0.5, 0.0), cfg) == (0.5, 0.5, 0.0)  # 0.71 m/s diagonally


def test_disable_speedcap_passes_the_command_through() -> None:
    cfg = SimConfig(disable_speedcap=True)
    assert cap_twist(Command(2.0, -2.0, 5.0), cfg) == (2.0, -2.0, 5.0)


def test_integration_is_pose_times_delta_in_the_robot_frame() -> None:
    pose = integrate(Pose2(1.0, 2.0, math.pi / 2), (0.3, 0.0, 0.6), 1.0)
    # translation along the heading at the start of the step, then the rotation
    assert (pose.x, pose.y, pose.a) == pytest.approx((1.0, 2.3, math.pi / 2 + 0.6))


def test_the_last_command_is_held_for_ever_and_applied_at_once() -> None:
    world = build_world(scenario_of(ROOM, Pose2(0.0, 0.0, 0.0)))
    streams = SimStreams.from_seed(0)
    state, _ = reset(world, streams)
    state, out = step(world, state, Command(vx=9.0), streams)  # capped to 0.5
    assert out.pose.x == pytest.approx(0.5 / 30)
    for _ in range(299):
        state, out = step(world, state, None, streams)
    assert out.pose.x == pytest.approx(5.0, abs=1e-9)
    assert out.pose.y == 0.0


def drive(
    mode: OdometryMode, start: Pose2, seed: int = 1, cycles: int = 600
) -> tuple[World, list[SimOutput]]:
    world = build_world(scenario_of(ROOM, start, odometry=mode))
    streams = SimStreams.from_seed(seed)
    state, out = reset(world, streams)
    outs = [out]
    rng = np.random.default_rng(5)
    for k in range(cycles):
        cmd = None
        if k % 45 == 0:
            vx, vy = rng.uniform(-0.6, 0.6, size=2)
            cmd = Command(float(vx), float(vy), float(rng.uniform(-1.5, 1.5)))
        state, out = step(world, state, cmd, streams)
        outs.append(out)
    return world, outs


def test_exact_odometry_is_the_true_pose_relative_to_the_start() -> None:
    start = Pose2(3.0, -2.0, 2.0)
    _world, outs = drive(OdometryMode.exact, start)
    assert (outs[0].odom.x, outs[0].odom.y, outs[0].odom.a) == (0.0, 0.0, 0.0)
    for out in outs:
        rel = start.between(out.pose)
        assert (out.odom.x, out.odom.y, out.odom.a) == pytest.approx((rel.x, rel.y, rel.a))
        assert -math.pi < out.odom.a <= math.pi
        assert out.odom.t_ns == out.laser.t_ns


def test_uncertain_odometry_integrates_the_commanded_twist_and_the_world_drifts() -> None:
    start = Pose2(1.0, 1.0, 0.5)
    _, exact = drive(OdometryMode.exact, start)
    _, uncertain = drive(OdometryMode.uncertain, start)
    # The commanded path (odometry of the uncertain run) is the true path of the exact run.
    for a, b in zip(exact, uncertain, strict=True):
        assert (b.odom.x, b.odom.y, b.odom.a) == pytest.approx((a.odom.x, a.odom.y, a.odom.a))
    drift = start.between(uncertain[-1].pose)
    odo = uncertain[-1].odom
    error = math.hypot(drift.x - odo.x, drift.y - odo.y)
    assert 0 < error < 0.2  # centimetres after 20 s, never zero


def test_unit_factors_leave_the_twist_unchanged() -> None:
    twist = (0.3, -0.2, 0.7)
    assert mismatch_twist(twist, (1.0, 1.0, 1.0), 0.1) == pytest.approx(twist)


def test_heading_rate_error_matches_the_wheel_mismatch_model() -> None:
    rng = np.random.default_rng(0)
    spread, lever, vx = 0.002, 0.1, 0.5
    rates = np.array(
        [
            mismatch_twist((vx, 0.0, 0.0), draw_wheel_factors(rng, spread), lever)[2]
            for _ in range(20000)
        ]
    )
    # w' = -vx (e1 - (e2 + e3) / 2) / (3 lw) with e_i ~ U(-s, s), Var e = s^2 / 3
    variance = vx**2 * (spread**2 / 3) * 1.5 / (9 * lever**2)
    assert rates.var() == pytest.approx(variance, rel=0.05)
    assert abs(rates.mean()) < 4 * math.sqrt(variance / rates.size)
    assert np.abs(rates).max() <= vx * 2 * spread / (3 * lever) + 1e-12  # 0.0067 rad/s


def test_wheel_factors_are_redrawn_every_cycle_only_in_seconds_divisible_by_six() -> None:
    world = build_world(scenario_of(ROOM, Pose2(), odometry=OdometryMode.uncertain))
    streams = SimStreams.from_seed(2)
    state, _ = reset(world, streams)
    factors = {}
    for _ in range(30 * 8):
        state, out = step(world, state, None, streams)
        factors[out.t_ns] = state.wheel_factors
    by_second: dict[int, set[tuple[float, float, float]]] = {}
    for t_ns, f in factors.items():
        by_second.setdefault(t_ns // 1_000_000_000, set()).add(f)
    assert len(by_second[0]) >= 29
    assert len(by_second[6]) == 30
    for sec in (1, 2, 3, 4, 5, 7):
        assert len(by_second[sec]) == 1
    assert all(abs(a - 1.0) <= 0.002 for f in factors.values() for a in f)


def test_exact_mode_draws_no_wheel_factors() -> None:
    world = build_world(scenario_of(ROOM, Pose2(), odometry=OdometryMode.exact))
    streams = SimStreams.from_seed(2)
    state, _ = reset(world, streams)
    for _ in range(60):
        state, _ = step(world, state, Command(0.3, 0.0, 0.2), streams)
    assert state.wheel_factors == (1.0, 1.0, 1.0)
    fresh = SimStreams.from_seed(2)
    assert streams.wheels.random() == fresh.wheels.random()


def test_laser_noise_does_not_depend_on_the_wheel_stream() -> None:
    scans = []
    for mode in (OdometryMode.exact, OdometryMode.uncertain):
        world = build_world(scenario_of(ROOM, Pose2(), odometry=mode))
        streams = SimStreams.from_seed(4)
        state, out = reset(world, streams)
        seq = [out.laser.ranges.tobytes()]
        for _ in range(40):  # standing still: the same pose in both modes
            state, out = step(world, state, None, streams)
            seq.append(out.laser.ranges.tobytes())
        scans.append(seq)
    assert scans[0] == scans[1]
