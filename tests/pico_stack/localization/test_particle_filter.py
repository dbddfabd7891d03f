"""The hospital particle filter: the vectorized model and run against the slow per-particle
reference, resampling, summaries, certainty with unknown corners, the sampling region, odometry
between runs and the promotion of unknown corners."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pico_stack.frames import LaserScan, Odometry
from pico_stack.geometry import Pose2, ray_segment_distances
from pico_stack.localization import (
    FieldOfView,
    Observed,
    ParticleFilterLocalization,
    SamplingRegion,
    build_grid,
    certainty,
    corner_weights,
    next_region,
    normalise,
    resample,
    run_filter,
    sample_particles,
)
from pico_stack.localization.filter import inliers, mean_pose
from pico_stack.localization.model import observed_corners
from pico_stack.localization.tracker import count_unknown, odometry_update
from pico_stack.maps.files import read_map
from pico_stack.params import LocalizationParams, Params
from pico_stack.perception import perceive
from pico_stack.perception.map_corners import MapCorners, corners_of_map
from tests.pico_stack.localization import reference_pf as ref
from tests.pico_stack.perception.scans import ANGLE_INC, ANGLE_MIN, N_BEAMS

MAPS = Path(__file__).resolve().parents[3] / "maps"
FOV = FieldOfView(-2.0, 2.0, 6.0)
P = Params()


def scan_at(segments: np.ndarray, pose: Pose2, seed: int = 0) -> LaserScan:
    """A 2020-like scan (1000 beams, +-0.01 m noise, 0 for no return) from ``pose``."""
    angles = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    r = ray_segment_distances(np.array([pose.x, pose.y]), angles + pose.a, segments)
    r = np.where(np.isfinite(r), r, 0.0) + np.random.default_rng(seed).uniform(-0.01, 0.01, N_BEAMS)
    return LaserScan(0, ANGLE_MIN, ANGLE_INC, 0.01, 10.0, r.astype(np.float32))


def observed_at(name: str, pose: Pose2, extra: np.ndarray | None = None) -> Observed:
    vmap = read_map(MAPS / f"{name}.json")
    segs = (
        vmap.static_segments() if extra is None else np.concatenate([vmap.static_segments(), extra])
    )
    f = perceive(scan_at(segs, pose), P.hospital.perception)
    return observed_corners(f.corners, P.localization.max_corner_range_m)


def ref_known(mc: MapCorners) -> list[ref.RefCorner]:
    return [
        ref.RefCorner(float(p[0]), float(p[1]), float(o), bool(c), tuple(a), tuple(b))
        for p, o, c, a, b in zip(
            mc.points, mc.orientation, mc.convex, mc.cone_a, mc.cone_b, strict=True
        )
    ]


def ref_observed(obs: Observed) -> list[ref.RefCorner]:
    return [
        ref.RefCorner(float(p[0]), float(p[1]), float(o), bool(c))
        for p, o, c in zip(obs.xy, obs.orientation, obs.convex, strict=True)
    ]


CASES = [
    ("hospital2020", Pose2(5.3, -3.8, 0.4)),
    ("hospital2020", Pose2(3.5, -1.0, 1.6)),
    ("hospital2019", Pose2(3.5, 1.0, -2.0)),
]


@pytest.mark.parametrize(("name", "pose"), CASES)
def test_weights_match_the_reference(name: str, pose: Pose2) -> None:
    vmap = read_map(MAPS / f"{name}.json")
    mc = corners_of_map(vmap)
    grid = build_grid(mc, P.localization.match.match_radius_m)
    obs = observed_at(name, pose)
    assert len(obs) >= 3
    rng = np.random.default_rng(5)
    near = np.array([pose.x, pose.y, pose.a]) + rng.normal(0, [0.1, 0.1, 0.1], (150, 3))
    x0, y0, x1, y1 = vmap.bounds()
    anywhere = np.column_stack(
        [rng.uniform(x0, x1, 100), rng.uniform(y0, y1, 100), rng.uniform(-math.pi, math.pi, 100)]
    )
    particles = np.concatenate([near, anywhere])
    fast = corner_weights(particles, obs, grid, FOV, P.localization.match)
    known, seen = ref_known(mc), ref_observed(obs)
    fov = (FOV.angle_min, FOV.angle_max, FOV.range_m)
    slow = np.array(
        [ref.probability(tuple(p), seen, known, fov, P.localization.match) for p in particles]
    )
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-12)
    # the true pose scores best among the nearby ones
    assert (
        fast[0:150].max()
        <= corner_weights(
            np.array([[pose.x, pose.y, pose.a]]), obs, grid, FOV, P.localization.match
        )[0]
        * 1.05
    )


@pytest.mark.parametrize("method", ["multinomial", "systematic"])
@pytest.mark.parametrize(("name", "pose"), CASES[:2])
def test_a_run_matches_the_reference_for_the_same_seed(name: str, pose: Pose2, method: str) -> None:
    vmap = read_map(MAPS / f"{name}.json")
    mc = corners_of_map(vmap)
    params = dataclasses.replace(
        P.localization,
        particles=120,
        resample_passes=3,
        resampling=method,  # type: ignore[arg-type]
    )
    grid = build_grid(mc, params.match.match_radius_m)
    obs = observed_at(name, pose)
    center = Pose2(pose.x + 0.05, pose.y - 0.04, pose.a + 0.03)
    region = SamplingRegion("ellipse", center, 0.3, 0.15, 0.7, 0.2)
    fast = run_filter(region, obs, grid, FOV, params, np.random.default_rng(11))
    particles, weights, mean = ref.run(
        (center.x, center.y, center.a),
        (0.3, 0.15, 0.7),
        0.2,
        ref_observed(obs),
        ref_known(mc),
        (FOV.angle_min, FOV.angle_max, FOV.range_m),
        params,
        np.random.default_rng(11),
    )
    np.testing.assert_allclose(fast.particles, np.array(particles), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.weights, np.array(weights), rtol=1e-9, atol=1e-15)
    assert fast.estimate.x == pytest.approx(mean[0], abs=1e-9)
    assert fast.estimate.y == pytest.approx(mean[1], abs=1e-9)
    assert fast.estimate.a == pytest.approx(mean[2], abs=1e-9)
    # one run of 120 particles in a 0.3 m ellipse already lands near the truth
    assert math.hypot(fast.estimate.x - pose.x, fast.estimate.y - pose.y) < 0.1


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0.0, 1e6), min_size=1, max_size=50))
def test_normalised_weights_sum_to_one(values: list[float]) -> None:
    w = normalise(np.array(values))
    assert w.sum() == pytest.approx(1.0)
    assert (w >= 0).all()


@pytest.mark.parametrize("method", ["multinomial", "systematic"])
def test_resampling_follows_the_weights(method: str) -> None:
    w = normalise(np.array([0.0, 1.0, 3.0, 0.0]))
    idx = resample(w, method, np.random.default_rng(0))  # type: ignore[arg-type]
    assert set(idx.tolist()) <= {1, 2}
    big = normalise(np.tile(np.array([0.0, 1.0, 3.0, 0.0]), 1000))
    counts = np.bincount(resample(big, method, np.random.default_rng(1)) % 4, minlength=4)  # type: ignore[arg-type]
    assert counts[0] == counts[3] == 0
    assert counts[2] / counts[1] == pytest.approx(3.0, rel=0.1)


def test_mean_pose_wraps_headings() -> None:
    m = mean_pose(np.array([[0.0, 0.0, math.pi - 0.1], [2.0, 0.0, -math.pi + 0.1]]))
    assert (m.x, m.y) == (1.0, 0.0)
    assert abs(abs(m.a) - math.pi) < 1e-12


@settings(max_examples=25, deadline=None)
@given(
    st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3), st.floats(0.01, 1.0),
    st.floats(0.0, 1.0), st.floats(-3.2, 3.2), st.floats(0.0, 3.0),
)  # fmt: skip
def test_sampled_particles_lie_in_the_ellipse(
    x: float, y: float, a: float, minor: float, extra: float, direction: float, half: float
) -> None:
    region = SamplingRegion("ellipse", Pose2(x, y, a), minor + extra, minor, direction, half)
    p = sample_particles(region, 200, np.random.default_rng(0))
    c, s = math.cos(direction), math.sin(direction)
    u = c * (p[:, 0] - x) + s * (p[:, 1] - y)
    v = -s * (p[:, 0] - x) + c * (p[:, 1] - y)
    assert ((u / (minor + extra)) ** 2 + (v / minor) ** 2 <= 1 + 1e-9).all()
    assert (np.abs(p[:, 2] - a) <= half + 1e-12).all()


def test_particles_of_an_area_lie_in_it() -> None:
    tri = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]])
    p = sample_particles(SamplingRegion.area(tri), 500, np.random.default_rng(3))
    assert p.shape == (500, 3)
    assert ((p[:, 0] >= 0) & (p[:, 1] >= 0) & (p[:, 0] / 2 + p[:, 1] <= 1)).all()
    assert p[:, 2].min() < -2.5
    assert p[:, 2].max() > 2.5


def test_the_next_region_grows_with_the_certainty_and_stretches_along_the_drift() -> None:
    sp = P.localization.sampling
    small = next_region(Pose2(1, 2, 0), 0.001, (0.0, 0.0), sp)
    assert small.minor_m == small.major_m == sp.min_radius_m
    assert small.heading_half_rad == sp.min_heading_rad
    big = next_region(Pose2(1, 2, 0), 0.1, (0.0, 0.05), sp)
    assert big.minor_m == pytest.approx(sp.certainty_weight * 0.1)
    assert big.major_m == pytest.approx(big.minor_m + sp.drift_stretch * 0.05)
    assert big.direction_rad == pytest.approx(math.pi / 2)
    huge = next_region(Pose2(1, 2, 0), 10.0, (0.0, 0.0), sp)
    assert huge.minor_m == sp.max_radius_m
    assert huge.heading_half_rad == pytest.approx(math.pi)


def test_inliers_reject_one_unknown_corner_among_three() -> None:
    assert inliers(np.array([0.01, 0.012, 0.6]), 1.5, 0.05).tolist() == [True, True, False]
    assert inliers(np.array([0.01, 0.012, 0.011]), 1.5, 0.05).all()
    d = np.array([0.01, 0.02, 0.015, 0.5, 0.7])
    assert inliers(d, 1.5, 0.05).tolist() == [True, True, True, False, False]


def test_certainty_neglects_an_unknown_object_and_needs_three_corners() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    grid = build_grid(corners_of_map(vmap), P.localization.match.match_radius_m)
    pose = Pose2(5.3, -3.8, 0.4)
    # a 0.3 m box turned 45 degrees, 0.8 m ahead: its near corner and two faces are in view
    diamond = np.array([[5.8, -3.5], [6.0, -3.7], [6.2, -3.5], [6.0, -3.3]])
    box = np.stack([diamond, np.roll(diamond, -1, axis=0)], axis=1)
    clean = observed_at("hospital2020", pose)
    cluttered = observed_at("hospital2020", pose, box)
    assert len(cluttered) > len(clean)
    c1 = certainty(pose, clean, grid, FOV, P.localization)
    c2 = certainty(pose, cluttered, grid, FOV, P.localization)
    assert c1.value_m is not None
    assert c2.value_m is not None
    assert c1.value_m < 0.03
    assert c2.value_m < 0.03
    assert int((~c2.inliers).sum()) >= 1
    wrong = certainty(Pose2(5.1, -3.6, 0.3), clean, grid, FOV, P.localization)
    assert wrong.value_m is None or wrong.value_m > 0.1
    two = Observed(clean.xy[:2], clean.orientation[:2], clean.range_m[:2], clean.convex[:2])
    assert certainty(pose, two, grid, FOV, P.localization).value_m is None


def test_odometry_moves_the_estimate_and_the_region() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    loc = ParticleFilterLocalization(P.localization, np.random.default_rng(0))
    state = loc.start(vmap)
    assert state.region.kind == "polygon"
    state = dataclasses.replace(
        state,
        estimate=Pose2(1.0, 2.0, math.pi / 2),
        region=SamplingRegion("ellipse", Pose2(1.0, 2.0, math.pi / 2), 0.2, 0.1, 0.0, 0.1),
    )
    state = odometry_update(state, Odometry(0, 5.0, 5.0, 0.0))
    assert state.estimate == Pose2(1.0, 2.0, math.pi / 2)
    state = odometry_update(state, Odometry(1, 5.5, 5.0, 0.1))  # 0.5 m forward in odom
    assert state.estimate is not None
    assert state.estimate.x == pytest.approx(1.0)
    assert state.estimate.y == pytest.approx(2.5)
    assert state.estimate.a == pytest.approx(math.pi / 2 + 0.1)
    assert state.region.center == state.estimate
    assert (state.region.major_m, state.region.minor_m) == (0.2, 0.1)


def test_a_corner_seen_often_enough_is_promoted_into_the_map() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    params = dataclasses.replace(P.localization, promote_count=3)
    state = ParticleFilterLocalization(params, np.random.default_rng(0)).start(vmap)
    m = len(state.grid.corners)
    pt = np.array([[5.5, -3.0]])
    for k in range(2):
        state = count_unknown(state, pt + 0.01 * k, np.array([0.5]), np.array([True]), params)
    assert len(state.grid.corners) == m
    assert state.candidates[0].count == 2
    state = count_unknown(state, pt, np.array([0.5]), np.array([True]), params)
    assert len(state.grid.corners) == m + 1
    assert state.promoted == 1
    assert state.candidates == ()
    assert state.grid.corners.points[-1] == pytest.approx([5.5033, -2.9967], abs=1e-3)
    # a corner elsewhere or of the other kind is counted apart
    state = count_unknown(state, pt, np.array([0.5]), np.array([False]), params)
    state = count_unknown(state, pt + 1.0, np.array([0.5]), np.array([True]), params)
    assert [c.count for c in state.candidates] == [1, 1]


def test_global_localization_from_the_start_area_converges_on_a_still_robot() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    segs = vmap.static_segments()
    truth = Pose2(5.2, -3.9, 0.5)
    loc = ParticleFilterLocalization(P.localization, np.random.default_rng(42))
    state = loc.start(vmap)
    perception_params = P.hospital.perception
    for k in range(40):
        scan = scan_at(segs, truth, seed=k)
        corners = perceive(scan, perception_params).corners
        state = loc.step(state, Odometry(k, 0.0, 0.0, 0.0), scan, corners)
    assert state.estimate is not None
    assert state.confirmed(P.localization)
    assert math.hypot(state.estimate.x - truth.x, state.estimate.y - truth.y) < 0.05
    assert abs(math.remainder(state.estimate.a - truth.a, 2 * math.pi)) < math.radians(2)


def test_the_same_seed_gives_the_same_run_and_another_seed_another() -> None:
    vmap = read_map(MAPS / "hospital2020.json")
    grid = build_grid(corners_of_map(vmap), 0.4)
    obs = observed_at("hospital2020", Pose2(5.3, -3.8, 0.4))
    region = SamplingRegion.area(vmap.start_areas[0])
    params = LocalizationParams()
    a = run_filter(region, obs, grid, FOV, params, np.random.default_rng(1))
    b = run_filter(region, obs, grid, FOV, params, np.random.default_rng(1))
    c = run_filter(region, obs, grid, FOV, params, np.random.default_rng(2))
    assert np.array_equal(a.survivors, b.survivors)
    assert not np.array_equal(a.particles, c.particles)
