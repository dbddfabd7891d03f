"""``ray_segment_distances``: exact cases, shapes, and a property against a slow reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pico_stack.geometry import ray_segment_distances

Seg = tuple[tuple[float, float], tuple[float, float]]


def _one(origin: tuple[float, float], angle: float, segments: list[Seg], **kw: float) -> float:
    out = ray_segment_distances(np.array(origin), np.array([angle]), np.array(segments), **kw)
    assert out.shape == (1,)
    return float(out[0])


def test_perpendicular_wall_ahead() -> None:
    assert _one((0.0, 0.0), 0.0, [((2.0, -1.0), (2.0, 1.0))]) == 2.0
    # from another origin, looking up (+y): the wall y = 3 is 2 m away
    assert _one((1.0, 1.0), math.pi / 2, [((0.0, 3.0), (2.0, 3.0))]) == pytest.approx(2.0)


def test_the_nearest_of_several_walls_wins_in_any_order() -> None:
    near, far = ((2.0, -1.0), (2.0, 1.0)), ((5.0, -1.0), (5.0, 1.0))
    assert _one((0.0, 0.0), 0.0, [far, near]) == 2.0
    assert _one((0.0, 0.0), 0.0, [near, far]) == 2.0


def test_a_wall_behind_the_ray_is_missed() -> None:
    behind = ((-2.0, -1.0), (-2.0, 1.0))
    assert _one((0.0, 0.0), 0.0, [behind]) == math.inf
    assert _one((0.0, 0.0), 0.0, [behind], no_hit=0.0) == 0.0  # the 2020 no-return value
    assert _one((0.0, 0.0), math.pi, [behind]) == pytest.approx(2.0)


def test_parallel_and_collinear_walls_are_missed() -> None:
    parallel = ((0.0, 1.0), (5.0, 1.0))
    collinear = ((1.0, 0.0), (3.0, 0.0))  # along the ray itself: a grazing beam
    back_wall = ((6.0, -1.0), (6.0, 1.0))
    assert _one((0.0, 0.0), 0.0, [parallel]) == math.inf
    assert _one((0.0, 0.0), 0.0, [collinear]) == math.inf
    # a grazing beam along a wall face returns the next wall, as a real scanner would
    assert _one((0.0, 0.0), 0.0, [collinear, parallel, back_wall]) == 6.0


def test_end_points_count_as_hits_and_just_past_them_do_not() -> None:
    assert _one((0.0, 0.0), 0.0, [((2.0, -1.0), (2.0, 0.0))]) == 2.0  # alpha = 1
    assert _one((0.0, 0.0), 0.0, [((2.0, 0.0), (2.0, 1.0))]) == 2.0  # alpha = 0
    assert _one((0.0, 0.0), 0.0, [((2.0, -1.0), (2.0, -1e-9))]) == math.inf
    assert _one((0.0, 0.0), 0.0, [((2.0, 1e-9), (2.0, 1.0))]) == math.inf


def test_a_wall_through_the_origin_is_at_distance_zero() -> None:
    assert _one((0.0, 0.0), 0.0, [((0.0, -1.0), (0.0, 1.0))]) == 0.0


def test_shapes() -> None:
    walls = np.array([[[2.0, -5.0], [2.0, 5.0]]])
    # angles of any shape are flattened: one distance per ray
    grid = np.zeros((3, 4))
    out = ray_segment_distances(np.zeros(2), grid, walls)
    assert out.shape == (12,)
    assert out.dtype == np.float64
    assert np.all(out == 2.0)
    # segments may come flat, (M, 4)
    flat = ray_segment_distances(np.zeros(2), np.zeros(2), walls.reshape(1, 4))
    assert np.array_equal(flat, [2.0, 2.0])
    # no segments: every ray misses; no rays: an empty result
    none = ray_segment_distances(np.zeros(2), np.zeros(5), np.zeros((0, 2, 2)), no_hit=-1.0)
    assert np.array_equal(none, np.full(5, -1.0))
    assert ray_segment_distances(np.zeros(2), np.zeros(0), walls).shape == (0,)
    # a fan of rays against one wall: each ray its own distance 2 / cos(angle)
    angles = np.linspace(-1.0, 1.0, 9)
    fan = ray_segment_distances(np.zeros(2), angles, walls)
    assert fan == pytest.approx(2.0 / np.cos(angles))


def _reference(origin: tuple[float, float], angle: float, segments: list[Seg]) -> float:
    """Turn the world so that the ray runs along +x from the origin: a segment is hit where it
    crosses the x axis at x >= 0; one that stays on one side, or lies along the axis, is not."""
    c, s = math.cos(angle), math.sin(angle)
    best = math.inf
    for (ax, ay), (bx, by) in segments:
        x1, y1 = (
            c * (ax - origin[0]) + s * (ay - origin[1]),
            -s * (ax - origin[0]) + c * (ay - origin[1]),
        )
        x2, y2 = (
            c * (bx - origin[0]) + s * (by - origin[1]),
            -s * (bx - origin[0]) + c * (by - origin[1]),
        )
        if y1 == y2 or (y1 > 0.0 and y2 > 0.0) or (y1 < 0.0 and y2 < 0.0):
            continue
        x = x1 + (x2 - x1) * (y1 / (y1 - y2))
        if x >= 0.0:
            best = min(best, x)
    return best


def _clear_of_edges(origin: tuple[float, float], angle: float, segments: list[Seg]) -> bool:
    """No end point within 1e-6 m of the ray's line, no crossing within 1e-6 m of the origin
    and no segment within 1e-3 rad of parallel: there rounding decides, not the method."""
    c, s = math.cos(angle), math.sin(angle)
    for (ax, ay), (bx, by) in segments:
        y1 = -s * (ax - origin[0]) + c * (ay - origin[1])
        y2 = -s * (bx - origin[0]) + c * (by - origin[1])
        length = math.hypot(bx - ax, by - ay)
        if abs(y1) < 1e-6 or abs(y2) < 1e-6 or abs(y1 - y2) < 1e-3 * length:
            return False
        if y1 * y2 < 0.0:
            x1 = c * (ax - origin[0]) + s * (ay - origin[1])
            x2 = c * (bx - origin[0]) + s * (by - origin[1])
            if abs(x1 + (x2 - x1) * (y1 / (y1 - y2))) < 1e-6:
                return False
    return True


coord = st.floats(-10.0, 10.0, allow_nan=False)
point = st.tuples(coord, coord)
segment = st.tuples(point, point).filter(lambda s: math.dist(s[0], s[1]) > 1e-3)


@settings(max_examples=200, deadline=None)
@given(
    origin=point,
    angles=st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=8),
    segments=st.lists(segment, min_size=1, max_size=6),
)
def test_agrees_with_a_slow_reference(
    origin: tuple[float, float], angles: list[float], segments: list[Seg]
) -> None:
    assume(all(_clear_of_edges(origin, a, segments) for a in angles))
    fast = ray_segment_distances(np.array(origin), np.array(angles), np.array(segments))
    for k, angle in enumerate(angles):
        expected = _reference(origin, angle, segments)
        if math.isinf(expected):
            assert math.isinf(fast[k])
        else:
            assert fast[k] == pytest.approx(expected, rel=1e-9, abs=1e-9)
