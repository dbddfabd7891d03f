"""Escape perception on hand-built scans, and the fast implementation against the reference."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pico_stack.frames import LaserScan
from pico_stack.params import Params, PerceptionParams, apply_overrides
from pico_stack.perception import (
    Features,
    ScanPoints,
    SplitMergePerception,
    perceive,
    scan_points,
    split_edges,
    split_runs,
)
from tests.pico_stack.perception.reference_perception import reference_perceive, reference_points
from tests.pico_stack.perception.scans import (
    ANGLE_INC,
    ANGLE_MIN,
    N_BEAMS,
    cast,
    room,
    room_with_exit,
)

P = PerceptionParams()


def _scan(ranges: np.ndarray) -> LaserScan:
    return LaserScan(0, ANGLE_MIN, ANGLE_INC, 0.01, 10.0, ranges.astype(np.float32))


def _same(a: Features, b: Features) -> None:
    assert a.lines == b.lines
    assert [dataclasses.replace(c, orientation=0.0) for c in a.corners] == [
        dataclasses.replace(c, orientation=0.0) for c in b.corners
    ]
    for ca, cb in zip(a.corners, b.corners, strict=True):
        assert abs(math.remainder(ca.orientation - cb.orientation, 2 * math.pi)) < 1e-9
    assert a.gaps == b.gaps
    assert a.exit_walls == b.exit_walls


def _close(value: object, expected: object) -> None:
    if isinstance(expected, float):
        assert isinstance(value, float)
        assert value == pytest.approx(expected, rel=0.0, abs=1e-9)
    elif isinstance(expected, tuple):
        assert isinstance(value, tuple)
        assert len(value) == len(expected)
        for v, e in zip(value, expected, strict=True):
            _close(v, e)
    elif dataclasses.is_dataclass(expected):
        assert type(value) is type(expected)
        for f in dataclasses.fields(expected):
            _close(getattr(value, f.name), getattr(expected, f.name))
    else:
        assert value == expected


def _agree(fast: Features, reference: Features) -> None:
    """The fast features agree with the reference's: the same lines, corners, gaps and exit
    walls (indices, counts, kinds exactly; coordinates within 1e-9 m, since the reference
    computes them by other formulas)."""
    for name in ("lines", "corners", "gaps", "exit_walls"):
        _close(getattr(fast, name), getattr(reference, name))


def test_unusable_points_are_dropped() -> None:
    r = np.full(N_BEAMS, 2.0)
    r[0:10] = 0.0  # 2020 no return
    r[10:20] = -0.009  # ... with negative noise
    r[20:30] = 0.0099  # ... with positive noise, still below min_range
    r[30:35] = np.nan
    r[35:40] = np.inf
    r[40:45] = 10.0  # at range_max
    r[45:50] = 12.0  # beyond (2020 does not clip beams one by one)
    pts = scan_points(_scan(r), P)
    assert pts.index[0] == 50
    assert len(pts) == N_BEAMS - 50
    assert np.allclose(np.hypot(pts.x, pts.y), 2.0, atol=1e-6)


def test_points_are_in_robot_frame_index_zero_on_the_right() -> None:
    r = np.full(N_BEAMS, 1.0)
    pts = scan_points(_scan(r), P)
    assert pts.y[0] < 0 < pts.y[-1]  # beam 0 at -2 rad: right side
    assert math.isclose(math.atan2(pts.y[0], pts.x[0]), -2.0, abs_tol=1e-9)


def test_all_no_return_scan_has_no_features() -> None:
    scan = cast([], no_return="emc2020")
    assert float(scan.ranges.min()) < 0.0  # the 2020 values can be negative
    f = perceive(scan, P)
    assert f.lines == ()
    assert f.gaps == ()
    assert f.corners == ()


def test_line_detection_splits_at_dgap() -> None:
    # two parallel walls at different depths: a jump larger than dgap between them
    scan = cast([((1.0, -3.0), (1.0, 0.0)), ((1.5, 0.0), (1.5, 3.0))])
    runs = split_runs(scan_points(scan, P), P.dgap)
    assert len(runs) == 2


def test_corner_of_a_room_is_concave() -> None:
    # an inside corner ahead-left: walls x = 1 and y = 1 meet at (1, 1)
    f = perceive(cast([((1.0, -1.5), (1.0, 1.0)), ((1.0, 1.0), (-1.0, 1.0))]), P)
    assert len(f.lines) == 2
    (c,) = f.corners
    assert not c.convex
    assert math.dist(c.point, (1.0, 1.0)) < 0.02


def test_corner_of_a_block_is_convex() -> None:
    # the outside corner of a box pointing at the robot: (1, 0) with faces to (2, -1) and (2, 1)
    f = perceive(cast([((2.0, -1.0), (1.0, 0.0)), ((1.0, 0.0), (2.0, 1.0))]), P)
    (c,) = f.corners
    assert c.convex
    assert math.dist(c.point, (1.0, 0.0)) < 0.02


def test_inside_corner_close_to_the_robot_is_concave() -> None:
    # 0.3 m from both walls: the two walls span more than pi of bearing, and the chord between
    # their far ends passes behind the robot, yet the corner is the inside corner of a room
    f = perceive(cast([((0.3, -5.0), (0.3, 0.3)), ((0.3, 0.3), (-5.0, 0.3))]), P)
    (c,) = f.corners
    assert not c.convex
    assert math.dist(c.point, (0.3, 0.3)) < 0.02


def test_an_opening_reaching_out_of_view_must_be_seen_to_look_out() -> None:
    # Behind on the right, a wall (x from -1.8 to 0.1) runs out of the field of view at -2 rad
    # and a nearer wall stands in front of where it goes on. Measured across, the opening
    # between them reaches behind the scanner; the beams that exist there end on the two walls,
    # less than min_gap_depth beyond the opening, so nothing shows that it looks out. Beams
    # outside the field of view were once counted as "returned nothing", which made it a gap.
    walls = [((-1.8, -3.4), (0.1, -5.3)), ((-0.55, -2.0), (-0.3, -4.0))]
    params = PerceptionParams(min_gap_depth=1.3)
    for noise in (0.0, 0.01):
        scan = cast(walls, noise=noise)
        f = perceive(scan, params)
        assert len(f.lines) >= 2
        assert f.gaps == ()
        _agree(f, reference_perceive(scan, params))
    # with a shallower depth the same walls do make a gap (the far wall runs away from it)
    assert len(perceive(cast(walls), P).gaps) == 1


def test_closed_room_has_four_concave_corners_and_no_gap() -> None:
    f = perceive(cast(room(), noise=0.01), P)
    assert f.gaps == ()
    assert f.exit_walls == ()
    assert all(not c.convex for c in f.corners)
    assert len(f.corners) >= 2  # the corners behind the robot are out of view


def test_exit_is_a_gap_with_setpoint_clear_of_the_walls() -> None:
    f = perceive(cast(room_with_exit(-0.4, 0.4), noise=0.01), P)
    assert len(f.gaps) == 1
    g = f.gaps[0]
    assert g.size == pytest.approx(0.8, abs=0.05)
    # seen straight on, the corridor walls join the room wall at the entrance corners, so the
    # opening is where the corridor walls leave the view, inside the corridor
    assert 2.0 < g.middle[0] < 6.0
    assert abs(g.middle[1]) < 0.05
    # set-point GAP_MARGIN in front of the opening, towards the robot
    assert g.setpoint[0] == pytest.approx(g.middle[0] - P.gap_margin, abs=0.01)
    assert abs(g.setpoint[1]) < 0.05
    (m1, m2) = g.margin_coords
    assert math.dist(m1, m2) == pytest.approx(0.8 - 2 * P.gap_margin, abs=0.05)
    assert g.through[0] > 0.99  # through the opening is away from the robot
    assert f.exit_walls == (f.lines[g.walls[0]], f.lines[g.walls[1]])
    # the two entrance corners are convex
    convex = [c for c in f.corners if c.convex]
    assert {round(c.point[1], 1) for c in convex} <= {-0.4, 0.4}


def test_exit_seen_obliquely_measures_the_corridor_width() -> None:
    # exit off to the left: the near corner hides part of the far corridor wall
    f = perceive(cast(room_with_exit(0.6, 1.2), noise=0.01), P)
    assert len(f.gaps) == 1
    assert f.gaps[0].size == pytest.approx(0.6, abs=0.06)


def test_gap_narrower_than_min_gap_size_is_ignored() -> None:
    f = perceive(cast(room_with_exit(-0.15, 0.15)), P)
    assert f.gaps == ()


def test_corridor_far_end_is_a_gap_ahead() -> None:
    # inside a 0.8 m corridor, open 3 m ahead
    walls = [((-1.0, -0.4), (3.0, -0.4)), ((3.0, 0.4), (-1.0, 0.4))]
    f = perceive(cast(walls, noise=0.01), P)
    assert len(f.lines) == 2
    (g,) = f.gaps
    assert g.middle[0] > 2.5
    assert g.size == pytest.approx(0.8, abs=0.05)


def test_pillar_pocket_is_not_an_exit() -> None:
    # a box 1 m ahead in front of a wall: the openings beside it are shallow pockets
    walls = [
        *room(),
        ((1.2, -0.3), (1.2, 0.3)),
        ((1.2, 0.3), (1.4, 0.3)),
        ((1.4, 0.3), (1.4, -0.3)),
        ((1.4, -0.3), (1.2, -0.3)),
    ]
    f = perceive(cast(walls, noise=0.01), P)
    assert f.gaps == ()


def test_min_line_length_drops_stray_points() -> None:
    # a 5 cm piece 2 m away covers ~6 beams: not a line
    walls = [*room(), ((1.5, 0.6), (1.5, 0.65))]
    f = perceive(cast(walls), P)
    assert all(ln.n_points >= P.min_line_length for ln in f.lines)
    assert not any(math.dist(ln.begin, (1.5, 0.6)) < 0.1 for ln in f.lines)


def test_noise_does_not_split_a_straight_wall() -> None:
    f = perceive(cast([((1.0, -2.0), (1.0, 2.0))], noise=0.01), P)
    assert len(f.lines) == 1
    assert f.corners == ()


def test_edge_split_shares_the_split_point() -> None:
    scan = cast([((1.0, -1.5), (1.0, 1.0)), ((1.0, 1.0), (-1.0, 1.0))])
    pts = scan_points(scan, P)
    (run,) = split_runs(pts, P.dgap)
    pieces = split_edges(pts, run, P.dedge)
    assert len(pieces) == 2
    assert pieces[0][1] == pieces[1][0]


def test_component_caches_trig_without_changing_results() -> None:
    scan = cast(room_with_exit(), noise=0.01)
    comp = SplitMergePerception(P)
    _same(comp(scan), perceive(scan, P))
    _same(comp(scan), perceive(scan, P))


Wall = tuple[tuple[float, float], tuple[float, float]]

HAND_BUILT: list[list[Wall]] = [
    room(),
    room_with_exit(),
    room_with_exit(0.6, 1.2),
    room_with_exit(-1.2, -0.5),
    [((1.0, -1.5), (1.0, 1.0)), ((1.0, 1.0), (-1.0, 1.0))],
    [((2.0, -1.0), (1.0, 0.0)), ((1.0, 0.0), (2.0, 1.0))],
    [((-1.0, -0.4), (3.0, -0.4)), ((3.0, 0.4), (-1.0, 0.4))],
    [],
]


#: The parameter tree's perception node with the wiki's MIN_LINE_LENGTH of the 2020 challenge
#: (50 points) and with the fix (20, the default).
WIKI_PARAMS = [
    apply_overrides(Params(), ["perception.min_line_length=50"]).perception,
    Params().perception,
]


@pytest.mark.parametrize("walls", HAND_BUILT)
@pytest.mark.parametrize("noise", [0.0, 0.01])
@pytest.mark.parametrize("params", WIKI_PARAMS, ids=["mll50", "mll20"])
def test_fast_matches_reference_on_hand_built_scans(
    walls: list[Wall], noise: float, params: PerceptionParams
) -> None:
    scan = cast(walls, noise=noise, seed=3)
    _agree(perceive(scan, params), reference_perceive(scan, params))


def _random_scan(rng: np.random.Generator) -> LaserScan:
    """Random polygon-ish walls plus noise, no-returns, NaNs and far beams."""
    walls: list[Wall] = []
    for _ in range(int(rng.integers(1, 7))):
        a = rng.uniform(-4, 4, 2)
        b = a + rng.uniform(-3, 3, 2)
        walls.append(((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    scan = cast(walls, noise=0.01, seed=int(rng.integers(1 << 30)))
    r = scan.ranges.copy()
    k = rng.integers(0, N_BEAMS, 20)
    r[k[:5]] = np.nan
    r[k[5:10]] = 11.0
    r[k[10:]] = rng.uniform(-0.01, 0.01, 10)
    return _scan(r)


# 461 and 470: openings that reach out of the field of view (see the test above)
@pytest.mark.parametrize("seed", [*range(40), 461, 470])
def test_fast_matches_reference_on_random_scans(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scan = _random_scan(rng)
    params = PerceptionParams(
        dgap=float(rng.uniform(0.05, 0.4)),
        dedge=float(rng.uniform(0.01, 0.2)),
        min_line_length=int(rng.integers(2, 60)),
        min_gap_size=float(rng.uniform(0.2, 1.0)),
        min_gap_depth=float(rng.uniform(0.0, 2.0)),
    )
    fast = perceive(scan, params)
    _agree(fast, reference_perceive(scan, params))
    assert fast.points is not None
    ref_pts = reference_points(scan, params)
    assert fast.points == ScanPoints(
        np.array([p.beam for p in ref_pts], dtype=np.intp),
        np.array([p.x for p in ref_pts]),
        np.array([p.y for p in ref_pts]),
    )
