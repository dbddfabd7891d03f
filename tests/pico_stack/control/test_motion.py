"""GoToPoint, FollowWall, the speed caps and the keep-clear guard."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pico_stack.control import (
    EscapeControl,
    Objective,
    cap_speeds,
    follow_wall,
    go_to_point,
    keep_clear,
)
from pico_stack.frames import Command
from pico_stack.params import ControlParams, FollowWallParams
from pico_stack.perception import Line

C = ControlParams()
F = FollowWallParams()


def test_turns_in_place_when_the_target_is_far_off_heading() -> None:
    cmd = go_to_point((-1.0, 0.2), C)  # behind-left: atan2 = +2.94 rad
    assert cmd.vx == 0.0
    assert cmd.vy == 0.0
    assert cmd.va == pytest.approx(C.max_va)
    assert go_to_point((-1.0, -0.2), C).va == pytest.approx(-C.max_va)
    # just above / below the turn-in-place angle
    a = C.turn_in_place_angle
    above = go_to_point((math.cos(a + 0.01), math.sin(a + 0.01)), C)
    below = go_to_point((math.cos(a - 0.01), math.sin(a - 0.01)), C)
    assert above.vx == 0.0
    assert above.vy == 0.0
    assert below.vx > 0.0
    assert below.vy > 0.0


def test_turn_direction_follows_the_sign_of_the_angle() -> None:
    assert go_to_point((0.1, 1.0), C).va > 0.0
    assert go_to_point((0.1, -1.0), C).va < 0.0


def test_drives_straight_at_a_target_ahead() -> None:
    cmd = go_to_point((2.0, 0.0), C)
    assert cmd.vx == pytest.approx(C.max_vx)
    assert cmd.vy == 0.0
    assert cmd.va == 0.0
    near = go_to_point((0.1, 0.0), C)
    assert near.vx == pytest.approx(C.gain_v * 0.1)
    assert go_to_point((0.0, 0.0), C) == Command()


def test_translation_points_at_the_target() -> None:
    cmd = go_to_point((1.0, 0.5), C)
    assert math.atan2(cmd.vy, cmd.vx) == pytest.approx(math.atan2(0.5, 1.0))


@given(st.floats(-5, 5), st.floats(-5, 5))
def test_commands_respect_the_2020_caps(x: float, y: float) -> None:
    cmd = go_to_point((x, y), C)
    assert abs(cmd.vx) <= 0.5 + 1e-12
    assert abs(cmd.vy) <= 0.5 + 1e-12
    assert abs(cmd.va) <= 1.2 + 1e-12


def test_cap_speeds_keeps_direction() -> None:
    vx, vy, va = cap_speeds(2.0, 1.0, -3.0, C)
    assert vx == pytest.approx(0.5)
    assert vy == pytest.approx(0.25)
    assert va == -1.2
    vx, vy, _ = cap_speeds(0.2, 2.0, 0.0, C)
    assert vy == pytest.approx(0.5)
    assert vx == pytest.approx(0.05)


def _wall_right(dist: float) -> Line:
    # a wall on the robot's right, running along x at y = -dist, in scan order (ccw: -x to +x)
    return Line(0, 100, (-2.0, -dist), (3.0, -dist), 101)


def test_follow_wall_target_is_lookahead_away_and_wall_distance_off_the_wall() -> None:
    tx, ty = follow_wall(_wall_right(F.wall_distance), F)
    assert ty == pytest.approx(-F.wall_distance + F.wall_distance)  # on the offset line
    assert math.hypot(tx, ty) == pytest.approx(F.lookahead)
    assert tx > 0.0  # travel with the wall on the right: forward


def test_follow_wall_approaches_on_a_curve() -> None:
    far = follow_wall(_wall_right(1.0), F)
    assert far[1] == pytest.approx(-(1.0 - F.wall_distance))
    assert math.hypot(*far) == pytest.approx(F.lookahead)
    too_close = follow_wall(_wall_right(0.2), F)
    assert too_close[1] > 0.0  # steer away from a wall closer than wall_distance
    very_far = follow_wall(_wall_right(3.0), F)
    assert very_far == pytest.approx((0.0, -(3.0 - F.wall_distance)))  # straight at it


def test_follow_wall_left_side_travels_the_other_way() -> None:
    left = FollowWallParams(side="left")
    wall = Line(0, 100, (3.0, 0.45), (-2.0, 0.45), 101)  # ccw order on the left: +x to -x
    tx, _ = follow_wall(wall, left)
    assert tx > 0.0


def test_keep_clear_removes_motion_into_a_close_wall() -> None:
    x = np.array([0.3, 0.3, 0.3])
    y = np.array([-0.05, 0.0, 0.05])  # 0.22 m ahead of the footprint front
    cmd = keep_clear(Command(0.5, 0.0, 0.0), x, y, C)
    assert cmd == Command(0.5, 0.0, 0.0)  # beyond safety_distance: untouched
    x = np.array([0.15, 0.15])
    y = np.array([-0.01, 0.01])  # 7 cm ahead of the front
    cmd = keep_clear(Command(0.5, 0.0, 0.0), x, y, C)
    assert cmd.vx < 0.0  # pushed back
    side = keep_clear(Command(0.0, -0.5, 0.0), np.array([0.0]), np.array([-0.25]), C)
    assert side.vy > -0.5


def test_escape_control_dispatches_objectives() -> None:
    ctl = EscapeControl(C)
    assert ctl(Objective.stop()) == Command()
    assert ctl(Objective.go_to((2.0, 0.0))).vx == pytest.approx(0.5)
    assert ctl(Objective.follow(_wall_right(0.45))).vx > 0.0
