"""Convex and concave corners: orientation and range in a scan, viewing cones in a map, and the
two agreeing when a scan is cast from a known pose in a bundled hospital."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pico_stack.frames import LaserScan
from pico_stack.geometry import Pose2, ray_segment_distances
from pico_stack.maps.files import read_map
from pico_stack.params import PerceptionParams
from pico_stack.perception import perceive
from pico_stack.perception.map_corners import corners_of_map, corners_of_segments, free_space
from tests.pico_stack.perception.scans import ANGLE_INC, ANGLE_MIN, N_BEAMS, cast, room

MAPS = Path(__file__).resolve().parents[3] / "maps"


def _deg(a: float) -> float:
    return math.degrees(math.remainder(a, 2 * math.pi))


def test_scan_corner_of_a_room_points_into_the_room() -> None:
    f = perceive(cast(room(-1.0, -1.5, 2.0, 1.5)), PerceptionParams())
    far_left = [c for c in f.corners if c.point[0] > 1.9 and c.point[1] > 1.4]
    assert len(far_left) == 1
    c = far_left[0]
    assert not c.convex
    assert _deg(c.orientation) == pytest.approx(-135.0, abs=3.0)
    assert c.range_m == pytest.approx(math.hypot(2.0, 1.5), abs=0.03)


def test_scan_corner_of_a_block_points_at_the_robot() -> None:
    # A 1 m block whose nearest corner is at (1, 0), edges along +-45 degrees.
    s = math.sqrt(0.5)
    block = [
        ((1.0, 0.0), (1.0 + s, s)),
        ((1.0 + s, -s), (1.0, 0.0)),
    ]
    f = perceive(cast(block), PerceptionParams(min_line_length=5))
    (c,) = f.corners
    assert c.convex
    assert c.point[0] == pytest.approx(1.0, abs=0.02)
    assert abs(math.remainder(c.orientation - math.pi, 2 * math.pi)) < math.radians(3.0)


def test_map_corners_of_a_room_are_concave_and_face_inwards() -> None:
    square = np.array([[0, 0], [4, 0], [4, 3], [0, 3]], dtype=np.float64)
    walls = np.stack([square, np.roll(square, -1, axis=0)], axis=1)
    mc = corners_of_segments(walls)
    assert len(mc) == 4
    assert not mc.convex.any()
    pairs = zip(mc.points.tolist(), mc.orientation.tolist(), strict=True)
    got = {(x, y): round(_deg(a)) for (x, y), a in pairs}
    assert got == {(0.0, 0.0): 45, (4.0, 0.0): 135, (4.0, 3.0): -135, (0.0, 3.0): -45}


def test_map_corners_of_a_block_in_a_room_are_convex_and_face_outwards() -> None:
    room_pts = np.array([[0, 0], [4, 0], [4, 3], [0, 3]], dtype=np.float64)
    block = np.array([[1, 1], [2, 1], [2, 2], [1, 2]], dtype=np.float64)
    walls = np.concatenate(
        [
            np.stack([room_pts, np.roll(room_pts, -1, axis=0)], axis=1),
            np.stack([block, np.roll(block, -1, axis=0)], axis=1),
        ]
    )
    mc = corners_of_segments(walls)
    rows = zip(mc.points.tolist(), mc.orientation.tolist(), mc.convex.tolist(), strict=True)
    convex = {(x, y): round(_deg(a)) for (x, y), a, cv in rows if cv}
    assert convex == {(1.0, 1.0): -135, (2.0, 1.0): -45, (2.0, 2.0): 45, (1.0, 2.0): 135}
    assert int((~mc.convex).sum()) == 4  # the room's own corners


def test_a_wall_stub_splits_the_wall_it_stands_on() -> None:
    # A room whose bottom wall carries a 0.2 m thick stub reaching up to y = 1, drawn as the
    # outline of the free space: the stub's base gives two concave corners, its top two convex.
    outline = np.array(
        [[0, 0], [1.9, 0], [1.9, 1], [2.1, 1], [2.1, 0], [4, 0], [4, 3], [0, 3]], dtype=np.float64
    )
    walls = np.stack([outline, np.roll(outline, -1, axis=0)], axis=1)
    mc = corners_of_segments(walls)
    rows = zip(mc.points.tolist(), mc.convex.tolist(), strict=True)
    kinds = {(round(x, 1), round(y, 1)): cv for (x, y), cv in rows}
    assert kinds[(1.9, 0.0)] is False
    assert kinds[(2.1, 0.0)] is False
    assert kinds[(1.9, 1.0)] is True
    assert kinds[(2.1, 1.0)] is True
    assert len(mc) == 8


def test_free_space_of_a_bundled_map() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    segs = vmap.static_segments()
    start = vmap.start_areas[0].mean(axis=0)
    inside_wall = np.array([2.6, -4.3])  # in the 0.2 m stub at x 2.5..2.7
    outside = np.array([-1.0, 0.0])
    cabinet = vmap.cabinets[0].polygon.mean(axis=0)
    assert free_space(np.array([start, inside_wall, outside, cabinet]), segs).tolist() == [
        True,
        False,
        False,
        False,
    ]


@pytest.mark.parametrize(
    ("name", "pose"),
    [
        ("hospital2020", Pose2(5.3, -3.8, 0.4)),
        ("hospital2020", Pose2(3.5, -1.0, 1.6)),
        ("hospital2019", Pose2(3.5, 1.0, -2.0)),
        ("hospital2019", Pose2(5.5, 3.0, 2.5)),
    ],
)
def test_scan_corners_are_map_corners_of_the_same_kind(name: str, pose: Pose2) -> None:
    vmap = read_map(MAPS / f"{name}.json")
    angles = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    r = ray_segment_distances(np.array([pose.x, pose.y]), angles + pose.a, vmap.static_segments())
    r = np.where(np.isfinite(r), r, 0.0) + np.random.default_rng(0).uniform(-0.01, 0.01, N_BEAMS)
    scan = LaserScan(0, ANGLE_MIN, ANGLE_INC, 0.01, 10.0, r.astype(np.float32))
    f = perceive(scan, PerceptionParams(min_line_length=10))
    mc = corners_of_map(vmap)
    near = [c for c in f.corners if c.range_m < 5.0]
    assert len(near) >= 2
    for c in near:
        p = pose.apply(np.array(c.point))
        d = np.hypot(*(mc.points - p).T)
        k = int(np.argmin(d))
        assert d[k] < 0.05, (c, p)
        assert bool(mc.convex[k]) == c.convex
        assert abs(math.remainder(mc.orientation[k] - (c.orientation + pose.a), 2 * math.pi)) < 0.15
