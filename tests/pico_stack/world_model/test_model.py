"""The local world model: renewed by each scan, kept on ticks without one."""

from __future__ import annotations

import numpy as np

from pico_stack.frames import Odometry, Tick
from pico_stack.params import PerceptionParams
from pico_stack.perception import Line, perceive
from pico_stack.world_model import WorldModel, debug_geometry, update_world_model
from tests.pico_stack.perception.scans import cast, room_with_exit


def test_update_with_and_without_a_scan() -> None:
    scan = cast(room_with_exit(), noise=0.01)
    feats = perceive(scan, PerceptionParams())
    odom = Odometry(0, 0.0, 0.0, 0.0)
    w1 = update_world_model(WorldModel(), Tick(0, 0, scan, odom), feats)
    assert w1.segments == feats.lines
    assert w1.gaps == feats.gaps
    assert w1.exit_walls == feats.exit_walls
    assert w1.corners == feats.corners
    assert w1.laser is scan
    assert w1.odom is odom
    assert w1.scan_t_ns == 0
    assert w1.best_gap is not None
    same = update_world_model(w1, Tick(1, 50, None, None), None)
    assert same is w1
    odom2 = Odometry(50, 0.1, 0.0, 0.0)
    w2 = update_world_model(w1, Tick(1, 50, None, odom2), None)
    assert w2.segments == w1.segments
    assert w2.odom is odom2


def test_closest_wall_by_line_and_by_segment() -> None:
    # a short piece whose line passes close, and a long wall farther away
    short = Line(0, 30, (1.0, -0.3), (1.5, -0.3), 31)  # line 0.3 m away, nearest point 1.04 m
    long = Line(40, 200, (0.5, 0.6), (-2.0, 0.6), 161)  # 0.6 m / 0.78 m
    w = WorldModel(segments=(short, long))
    assert w.closest_wall is short
    assert w.closest_segment is long
    assert w.reference_wall("segment") is long


def test_debug_geometry_shapes() -> None:
    scan = cast(room_with_exit(), noise=0.01)
    feats = perceive(scan, PerceptionParams())
    w = update_world_model(WorldModel(), Tick(0, 0, scan, None), feats)
    dbg = debug_geometry(w, (1.0, 0.0))
    assert dbg.segments_in_robot.shape == (len(w.segments), 2, 2)
    assert dbg.corners_in_robot.shape == (len(w.corners), 2)
    assert dbg.gaps_in_robot.shape == (len(w.gaps), 2, 2)
    assert np.array_equal(dbg.setpoint_in_robot, [1.0, 0.0])
    assert debug_geometry(WorldModel()).segments_in_robot.shape == (0, 2, 2)
