"""The swept, vectorized polygon self-intersection test agrees with a slow, obvious reference on
random polygons.

The reference is the textbook orientation test (Cormen et al., *Introduction to Algorithms*,
§33.1 "Determining whether two line segments intersect"): two segments meet when each straddles
the line through the other, or when an end point of one lies on the other. It runs in exact
integer arithmetic over every pair of non-adjacent edges, in order, so the polygons are drawn on
an integer grid where touching is exact and a near miss is far from the fast code's tolerance.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pico_stack.geometry import polygon_self_intersection, segments_intersect

Point = tuple[int, int]


def orientation(p: Point, q: Point, r: Point) -> int:
    """Sign of the turn p → q → r: 1 counter-clockwise, -1 clockwise, 0 collinear."""
    cross = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    return (cross > 0) - (cross < 0)


def on_segment(p: Point, q: Point, r: Point) -> bool:
    """Whether r, collinear with p and q, lies within their bounding box."""
    return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])


def meet(p1: Point, p2: Point, p3: Point, p4: Point) -> bool:
    d1, d2 = orientation(p3, p4, p1), orientation(p3, p4, p2)
    d3, d4 = orientation(p1, p2, p3), orientation(p1, p2, p4)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return (
        (d1 == 0 and on_segment(p3, p4, p1))
        or (d2 == 0 and on_segment(p3, p4, p2))
        or (d3 == 0 and on_segment(p1, p2, p3))
        or (d4 == 0 and on_segment(p1, p2, p4))
    )


def first_crossing(corners: list[Point]) -> tuple[int, int] | None:
    k = len(corners)
    for i in range(k):
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue  # adjacent through the closing edge
            a, b = corners[i], corners[(i + 1) % k]
            c, d = corners[j], corners[(j + 1) % k]
            if meet(a, b, c, d):
                return i, j
    return None


def distinct_neighbours(corners: list[Point]) -> bool:
    return all(corners[k] != corners[(k + 1) % len(corners)] for k in range(len(corners)))


corner = st.tuples(st.integers(-6, 6), st.integers(-6, 6))
polygons = st.lists(corner, min_size=3, max_size=14).filter(distinct_neighbours)


@settings(max_examples=200, deadline=None)
@given(polygons, st.integers(1, 40))
def test_the_swept_test_agrees_with_the_reference(corners: list[Point], chunk: int) -> None:
    polygon = np.array(corners, dtype=np.float64)
    assert polygon_self_intersection(polygon, chunk_pairs=chunk) == first_crossing(corners)


@settings(max_examples=60, deadline=None)
@given(polygons, st.floats(-1e5, 1e5), st.floats(-1e5, 1e5), st.sampled_from([0.01, 1.0, 1000.0]))
def test_moving_and_scaling_does_not_change_the_answer(
    corners: list[Point], dx: float, dy: float, scale: float
) -> None:
    polygon = np.array(corners, dtype=np.float64) * scale + np.array([dx, dy])
    assert polygon_self_intersection(polygon) == first_crossing(corners)


def test_a_large_simple_polygon_and_its_one_crossing() -> None:
    rng = np.random.default_rng(7)
    angle = np.sort(rng.uniform(0, 2 * np.pi, 3000))
    radius = rng.uniform(1, 2, 3000)
    star = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
    assert polygon_self_intersection(star) is None
    # A spike from corner 10 out across the far side makes the outline cross itself there.
    spiked = star.copy()
    spiked[10] = 3 * star[1500] / np.hypot(*star[1500])
    found = polygon_self_intersection(spiked, chunk_pairs=1000)
    assert found is not None
    i, j = found
    ends = np.roll(spiked, -1, axis=0)
    assert bool(segments_intersect(spiked[i], ends[i], spiked[j], ends[j], eps=1e-9))
    assert 9 in found or 10 in found
