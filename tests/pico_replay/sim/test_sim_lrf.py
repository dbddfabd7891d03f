from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pico_replay.sim import SimConfig, SimState, SimStreams, World, build_world, reset, step
from pico_replay.sim.lrf import cast_ranges, laser_geometry, segments_closest_sq
from pico_replay.sim.simulator import exact_ranges
from pico_stack.frames import Command
from pico_stack.geometry import Pose2
from pico_stack.maps.model import NoReturnMode
from tests.pico_replay.sim.sim_support import (
    map_of_segments,
    reference_ranges,
    scenario_of,
    square_room,
)

BEAMS = laser_geometry(SimConfig())
ANGLES = -2.0 + 4.0 / 999 * np.arange(1000)


@pytest.mark.parametrize("heading", [0.0, 0.3, -1.0, math.pi, 2.5])
def test_square_room_from_the_centre_matches_the_analytic_ranges(heading: float) -> None:
    walls = np.array(square_room(2.0))
    got = cast_ranges(Pose2(0.0, 0.0, heading), walls, BEAMS)
    world_angles = heading + ANGLES
    expected = 2.0 / np.maximum(np.abs(np.cos(world_angles)), np.abs(np.sin(world_angles)))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_off_centre_in_a_rectangle_straight_ahead_and_sideways() -> None:
    walls = np.array([[[0, 0], [5, 0]], [[5, 0], [5, 3]], [[5, 3], [0, 3]], [[0, 3], [0, 0]]])
    pose = Pose2(1.0, 1.0, 0.0)
    got = cast_ranges(pose, walls.astype(float), BEAMS)
    mid = int(np.argmin(np.abs(ANGLES)))  # beam closest to straight ahead
    assert got[mid] == pytest.approx(4.0 / math.cos(ANGLES[mid]), abs=1e-9)
    left = int(np.argmin(np.abs(ANGLES - math.pi / 2)))
    assert got[left] == pytest.approx(2.0 / math.cos(ANGLES[left] - math.pi / 2), abs=1e-9)


segment_maps = st.lists(
    st.lists(st.floats(-12.0, 12.0, allow_nan=False), min_size=4, max_size=4),
    min_size=1,
    max_size=20,
)


def world_at(walls: np.ndarray, pose: Pose2, **kwargs: object) -> tuple[World, SimState]:
    """A world of ``walls`` and its cycle-0 state moved to ``pose`` (the start is put far away,
    so building never refuses a start in collision)."""
    world = build_world(scenario_of(map_of_segments(walls), Pose2(1e4, 1e4, 0.0), **kwargs))
    state, _ = reset(world, SimStreams.from_seed(0))
    return world, replace(state, pose=pose)


@settings(max_examples=15, deadline=None)
@given(
    segs=segment_maps,
    x=st.floats(-6, 6),
    y=st.floats(-6, 6),
    a=st.floats(-math.pi, math.pi),
)
def test_agrees_with_the_reference_caster_on_random_maps(
    segs: list[list[float]], x: float, y: float, a: float
) -> None:
    walls = np.array(segs).reshape(-1, 2, 2)
    pose = Pose2(x, y, a)
    # A sensor inside a wall sees it at 0 in every direction; a robot is never there.
    assume(bool((segments_closest_sq(x, y, walls) > 1e-6).all()))
    world, state = world_at(walls, pose)
    got = exact_ranges(world, state)
    ref = np.array(reference_ranges(pose, walls))
    assert np.array_equal(np.isinf(got), np.isinf(ref))
    finite = np.isfinite(ref)
    np.testing.assert_allclose(got[finite], ref[finite], rtol=0, atol=1e-9)


def test_agrees_with_the_reference_on_a_seeded_batch_of_maps() -> None:
    rng = np.random.default_rng(7)
    for _ in range(8):
        walls = rng.uniform(-9, 9, size=(int(rng.integers(5, 60)), 2, 2))
        x, y = rng.uniform(-4, 4, size=2)
        pose = Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        world, state = world_at(walls, pose)
        got = exact_ranges(world, state)
        ref = np.array(reference_ranges(pose, walls))
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        finite = np.isfinite(ref)
        np.testing.assert_allclose(got[finite], ref[finite], rtol=0, atol=1e-9)


def test_range_quirk_a_near_segment_returns_its_full_distance_beyond_range_max() -> None:
    # A wall 9 m ahead, 40 m wide: its closest point is at 9 m, so it is kept, and the beams
    # towards its far parts report more than 10 m.
    walls = np.array([[[9.0, -20.0], [9.0, 20.0]]])
    world, state = world_at(walls, Pose2())
    got = exact_ranges(world, state)
    ahead = (np.cos(ANGLES) > 0) & (np.abs(9.0 * np.tan(ANGLES)) <= 20.0)
    expected = np.where(ahead, 9.0 / np.cos(ANGLES), np.inf)
    np.testing.assert_allclose(got, expected, atol=1e-9)
    assert got[ahead].max() > 20.0


def test_range_quirk_a_segment_whose_closest_point_is_beyond_range_max_is_invisible() -> None:
    walls = np.array([[[10.5, -3.0], [10.5, 3.0]]])
    world, state = world_at(walls, Pose2())
    assert np.isinf(exact_ranges(world, state)).all()


def scan_of(walls: np.ndarray, mode: NoReturnMode, seed: int = 0) -> np.ndarray:
    world = build_world(scenario_of(map_of_segments(walls), Pose2(), no_return=mode))
    _, out = reset(world, SimStreams.from_seed(seed))
    return np.asarray(out.laser.ranges)


def test_no_return_in_2020_mode_is_zero_plus_noise_and_can_be_negative() -> None:
    walls = np.array([[[3.0, -0.5], [3.0, 0.5]]])  # only a few beams hit
    ranges = scan_of(walls, NoReturnMode.emc2020)
    misses = np.abs(ranges) <= 0.0100001
    assert misses.sum() > 900
    assert (ranges[misses] < 0).any()
    assert (ranges[misses] > 0).any()
    hits = ~misses
    assert np.all(np.abs(ranges[hits] - 3.0 / np.cos(ANGLES[hits])) <= 0.0100001)


def test_no_return_in_modern_mode_is_inf() -> None:
    walls = np.array([[[3.0, -0.5], [3.0, 0.5]]])
    ranges = scan_of(walls, NoReturnMode.modern)
    assert np.isinf(ranges).sum() > 900
    assert np.isfinite(ranges).sum() > 0


def test_scan_record_has_the_2020_fan_and_float32_ranges() -> None:
    world = build_world(scenario_of(map_of_segments(square_room()), Pose2()))
    _, out = reset(world, SimStreams.from_seed(0))
    scan = out.laser
    assert scan.ranges.dtype == np.float32
    assert scan.ranges.shape == (1000,)
    assert not scan.ranges.flags.writeable
    assert (scan.angle_min, scan.angle_increment) == (-2.0, 4.0 / 999)
    assert (scan.range_min, scan.range_max) == (0.01, 10.0)


def test_noise_is_uniform_within_one_centimetre_on_every_beam() -> None:
    world = build_world(scenario_of(map_of_segments(square_room()), Pose2()))
    streams = SimStreams.from_seed(3)
    state, out = reset(world, streams)
    exact = exact_ranges(world, state)
    errors = []
    for _ in range(20):
        state, out = step(world, state, None, streams)
        errors.append(out.laser.ranges.astype(np.float64) - exact)
    err = np.concatenate(errors)
    assert np.abs(err).max() <= 0.01 + 1e-6
    assert np.abs(err).max() > 0.0099
    assert abs(err.mean()) < 2e-4
    assert err.std() == pytest.approx(0.02 / math.sqrt(12), rel=0.03)


def run_scans(seed: int, cycles: int) -> list[bytes]:
    walls = np.array(square_room(3.0))
    world = build_world(scenario_of(map_of_segments(walls), Pose2(0.5, -0.2, 0.4)))
    streams = SimStreams.from_seed(seed)
    state, out = reset(world, streams)
    scans = [out.laser.ranges.tobytes()]
    for k in range(cycles):
        command = Command(0.2, 0.05, 0.3) if k % 90 == 0 else None
        state, out = step(world, state, command, streams)
        scans.append(out.laser.ranges.tobytes())
    return scans


def test_same_seed_gives_byte_identical_scans_over_1000_cycles() -> None:
    assert run_scans(11, 1000) == run_scans(11, 1000)


def test_different_seed_gives_different_noise() -> None:
    a, b = run_scans(11, 3), run_scans(12, 3)
    assert all(x != y for x, y in zip(a, b, strict=True))
