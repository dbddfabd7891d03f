"""The potential field of the hospital stack: repulsion, attraction, caps, heading, closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pico_stack.control.potential_field import (
    PotentialField,
    cap_field_velocity,
    personal_space_m,
    potential_field,
    repulsive_force,
    scan_points,
)
from pico_stack.frames import LaserScan
from pico_stack.geometry import Pose2, ray_segment_distances
from pico_stack.params import Params, PotentialFieldParams, RobotParams

PF = PotentialFieldParams()
ROBOT = RobotParams()
N = 1000
INC = 4.0 / (N - 1)
ANGLES = -2.0 + INC * np.arange(N)


def scan_of(ranges: np.ndarray) -> LaserScan:
    return LaserScan(0, -2.0, INC, 0.01, 10.0, ranges.astype(np.float32))


def empty_scan() -> LaserScan:
    return scan_of(np.zeros(N))  # the 2020 no-return value: nothing seen


def reference_field(scan: LaserScan, target: tuple[float, float]) -> tuple[float, float]:
    """The wiki's field beam by beam: every LRF point within 0.70 m pushes with
    2e6 (d - (0.18 + 0.10))^-2 away from it (over force_per_mps, in m/s), the target pulls
    linearly at 1 m/s per metre up to 0.5 m/s."""
    fx = fy = 0.0
    for i, r in enumerate(scan.ranges.tolist()):
        if not (0.03 <= r <= 10.0) or r > 0.70:
            continue
        a = scan.angle_min + i * scan.angle_increment
        gap = max(r - 0.28, 0.01)
        f = 2.0e6 / gap**2
        fx -= f * math.cos(a)
        fy -= f * math.sin(a)
    ax, ay = target
    pull = math.hypot(ax, ay)
    if pull > 0.5:  # the attraction saturates at the maximum forward speed
        ax, ay = ax * 0.5 / pull, ay * 0.5 / pull
    return ax + fx / PF.force_per_mps, ay + fy / PF.force_per_mps


def test_the_numbers_of_the_wiki_and_of_pico() -> None:
    p = Params()
    assert p.potential_field.radius_m == 0.70
    assert p.potential_field.repulsive_gain == 2.0e6
    assert p.potential_field.backward_factor == 0.1
    assert personal_space_m(p.potential_field, p.robot) == pytest.approx(0.28)  # 0.10 + 0.36 / 2
    assert (p.robot.max_forward_mps, p.robot.max_sideways_mps, p.robot.max_turn_radps) == (
        0.5,
        0.5,
        1.2,
    )


def test_one_point_ahead_pushes_back_by_c_over_the_gap_squared() -> None:
    x, y = np.array([0.5]), np.array([0.0])
    fx, fy = repulsive_force(x, y, PF, ROBOT)
    assert fx == pytest.approx(-2.0e6 / (0.5 - 0.28) ** 2)
    assert fy == 0.0
    # at 45° to the left: split into x and y
    d = 0.4
    fx, fy = repulsive_force(np.array([d / math.sqrt(2)]), np.array([d / math.sqrt(2)]), PF, ROBOT)
    f = 2.0e6 / (d - 0.28) ** 2
    assert (fx, fy) == pytest.approx((-f / math.sqrt(2), -f / math.sqrt(2)))
    # outside the 0.70 m radius: nothing; inside the personal space: clamped, finite
    assert repulsive_force(np.array([0.71]), np.array([0.0]), PF, ROBOT) == (0.0, 0.0)
    assert repulsive_force(np.array([0.2]), np.array([0.0]), PF, ROBOT)[0] == pytest.approx(
        -2.0e6 / 0.01**2
    )


def test_no_return_values_are_not_points() -> None:
    r = np.full(N, 0.5)
    r[:10] = 0.0  # 2020 no return
    r[10:20] = -0.005
    r[20:30] = np.inf
    r[30:40] = np.nan
    r[40:50] = 11.0  # beyond range_max
    x, _ = scan_points(scan_of(r), PF)
    assert x.size == N - 50


def test_free_space_drives_at_the_target_within_the_caps() -> None:
    cmd = potential_field(empty_scan(), (0.3, 0.0), PF, ROBOT)
    assert (cmd.vx, cmd.vy, cmd.va) == pytest.approx((0.3, 0.0, 0.0))  # linear: 1 m/s per metre
    far = potential_field(empty_scan(), (4.0, 3.0), PF, ROBOT)
    assert far.vx == pytest.approx(0.4)  # saturated at 0.5 m/s, direction kept
    assert far.vy == pytest.approx(0.3)
    side = potential_field(empty_scan(), (0.2, -3.0), PF, ROBOT)
    assert (side.vx, side.vy) == pytest.approx(
        (0.1 / np.hypot(0.2, 3.0), -1.5 / np.hypot(0.2, 3.0))
    )


def test_backwards_is_capped_at_a_tenth_of_the_maximum_speed() -> None:
    cmd = potential_field(empty_scan(), (-0.4, 0.3), PF, ROBOT)
    assert cmd.vx == pytest.approx(-0.05)
    assert cmd.vy == pytest.approx(0.3)  # sideways is not cut with it
    assert cap_field_velocity(-0.04, 0.0, ROBOT, 0.1) == (-0.04, 0.0)
    assert cap_field_velocity(-3.0, 0.2, ROBOT, 0.1) == pytest.approx((-0.05, 0.2))


def test_a_wall_ahead_stops_pico_outside_its_personal_space() -> None:
    # a wall across x = 0.30 m, 2 cm outside the personal space; the target beyond it
    wall = np.array([[[0.30, -3.0], [0.30, 3.0]]])
    r = ray_segment_distances([0.0, 0.0], ANGLES, wall, no_hit=0.0)
    cmd = potential_field(scan_of(r), (5.0, 0.0), PF, ROBOT)
    assert cmd.vx < 0.0  # pushed back though the target is beyond the wall
    assert cmd.vx >= -0.05
    assert cmd.vy == pytest.approx(0.0, abs=1e-9)  # symmetric


def test_vectorised_field_agrees_with_the_beam_by_beam_reference() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        r = rng.uniform(0.25, 1.2, N)
        r[rng.random(N) < 0.1] = 0.0
        scan = scan_of(r)
        target = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))
        vx, vy = reference_field(scan, target)
        want = cap_field_velocity(vx, vy, ROBOT, 0.1)
        cmd = potential_field(scan, target, PF, ROBOT)
        assert (cmd.vx, cmd.vy) == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_heading_turns_to_the_target_or_to_the_given_heading() -> None:
    ahead_left = potential_field(empty_scan(), (1.0, 1.0), PF, ROBOT)
    assert ahead_left.va == pytest.approx(min(2.0 * math.pi / 4, 1.2))
    slight = potential_field(empty_scan(), (1.0, -0.1), PF, ROBOT)
    assert slight.va == pytest.approx(2.0 * math.atan2(-0.1, 1.0))
    at_target = potential_field(empty_scan(), (0.01, 0.02), PF, ROBOT)
    assert at_target.va == 0.0
    # at a cabinet: align with the cabinet's heading (robot frame), here 0.3 rad to the right
    align = potential_field(empty_scan(), (0.0, 0.0), PF, ROBOT, heading_rad=-0.3)
    assert (align.vx, align.vy, align.va) == pytest.approx((0.0, 0.0, -0.6))
    assert potential_field(
        empty_scan(), (0.0, 0.0), PF, ROBOT, heading_rad=2 * math.pi + 0.1
    ).va == (pytest.approx(0.2))
    assert PotentialField(PF, ROBOT)(empty_scan(), (0.0, 0.0), -0.3) == align


patch = st.tuples(st.integers(0, N - 1), st.integers(1, 300), st.floats(0.0, 2.0))


@settings(max_examples=80, deadline=None)
@given(
    st.floats(0.0, 3.0),
    st.lists(patch, max_size=6),
    st.floats(-5, 5),
    st.floats(-5, 5),
    st.one_of(st.none(), st.floats(-10, 10)),
)
def test_commands_respect_the_caps(
    base: float,
    patches: list[tuple[int, int, float]],
    tx: float,
    ty: float,
    heading: float | None,
) -> None:
    ranges = np.full(N, base)
    for start, width, value in patches:  # walls and objects at any distance, even inside 0.28 m
        ranges[start : start + width] = value
    cmd = potential_field(scan_of(ranges), (tx, ty), PF, ROBOT, heading)
    assert cmd.vx <= 0.5 + 1e-12
    assert cmd.vx >= -0.05 - 1e-12
    assert abs(cmd.vy) <= 0.5 + 1e-12
    assert abs(cmd.va) <= 1.2 + 1e-12


def _drive(
    walls: np.ndarray, start: Pose2, goal: tuple[float, float], ticks: int
) -> tuple[Pose2, float]:
    """Closed loop at 20 Hz with exact motion and noise-free 1000-beam scans; the closest return
    seen."""
    pose, closest = start, math.inf
    for _ in range(ticks):
        r = ray_segment_distances([pose.x, pose.y], ANGLES + pose.a, walls, no_hit=0.0)
        seen = r[r > 0.03]
        closest = min(closest, float(seen.min())) if seen.size else closest
        rel = pose.inverse().apply(np.array(goal))
        cmd = potential_field(scan_of(r), (float(rel[0]), float(rel[1])), PF, ROBOT)
        pose = pose.compose(Pose2(cmd.vx * 0.05, cmd.vy * 0.05, cmd.va * 0.05))
    return pose, closest


def test_closed_loop_stops_in_front_of_a_wall_it_is_sent_through() -> None:
    room = np.array(
        [[[2.0, -2.0], [2.0, 2.0]], [[-2.0, -2.0], [2.0, -2.0]], [[-2.0, 2.0], [2.0, 2.0]]]
    )
    pose, closest = _drive(room, Pose2(0.0, 0.0, 0.0), (3.0, 0.0), 200)
    assert closest > personal_space_m(PF, ROBOT) - 0.01
    assert 2.0 - pose.x == pytest.approx(0.30, abs=0.02)


def test_closed_loop_reaches_a_cabinet_waypoint_within_the_square() -> None:
    # a 0.4 m cabinet front at x = 2; its waypoint 0.3 m in front of it
    cabinet = np.array(
        [[[2.0, -0.2], [2.0, 0.2]], [[2.0, 0.2], [2.4, 0.2]], [[2.0, -0.2], [2.4, -0.2]]]
    )
    pose, _ = _drive(cabinet, Pose2(0.5, 0.0, 0.0), (1.7, 0.0), 200)
    assert 2.0 - pose.x < 0.4  # inside the 0.4 × 0.4 m square in front of the cabinet
    assert 2.0 - pose.x > 0.3  # the field keeps it just short of the waypoint (2020 final)
    assert abs(pose.y) < 1e-6


def test_closed_loop_passes_a_door_of_0_8_m() -> None:
    door = np.array([[[1.0, 0.4], [1.0, 3.0]], [[1.0, -0.4], [1.0, -3.0]]])
    pose, closest = _drive(door, Pose2(0.0, 0.0, 0.0), (2.5, 0.0), 200)
    assert pose.x == pytest.approx(2.5, abs=0.01)
    assert closest > 0.38
