"""Pose channel: translation and wrapped heading errors with known answers."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pico_replay.diff import PoseDiff, Tolerances, align, diff_poses
from pico_replay.run.records import TickRecord

MakeRun = Callable[..., list[TickRecord]]


def _diff(base: list[TickRecord], cand: list[TickRecord], **tol: Any) -> PoseDiff:
    return diff_poses(align(base, cand), Tolerances(**tol))


def test_identical_poses_have_zero_error(run: MakeRun) -> None:
    records = run(10)
    d = _diff(records, records)
    assert (d.max_m, d.mean_m, d.p95_m, d.max_heading_rad) == (0.0, 0.0, 0.0, 0.0)
    assert d.compared == 10
    assert d.first_over_tolerance_tick is None
    assert d.first_divergence is None
    assert not d.regression


def test_translation_error_is_euclidean(run: MakeRun) -> None:
    base = run(4, poses=[(0.0, 0.0, 0.0)] * 4)
    cand = run(4, poses=[(0.0, 0.0, 0.0), (3.0, 4.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0)])
    d = _diff(base, cand)
    assert d.max_m == pytest.approx(5.0)
    assert d.max_m_tick == 1
    assert d.mean_m == pytest.approx(6.0 / 4)
    assert d.p95_m == pytest.approx(float(np.percentile([0.0, 5.0, 1.0, 0.0], 95)))
    assert d.first_over_tolerance_tick == 1
    assert d.over_tolerance_count == 2
    assert d.first_divergence is not None
    assert d.first_divergence.channel == "pose"
    assert d.first_divergence.baseline == {"x": 0.0, "y": 0.0, "a": 0.0}
    assert d.first_divergence.candidate == {"x": 3.0, "y": 4.0, "a": 0.0}


def test_heading_error_wraps_around_pi(run: MakeRun) -> None:
    base = run(2, poses=[(0.0, 0.0, 3.13), (0.0, 0.0, -math.pi + 0.01)])
    cand = run(2, poses=[(0.0, 0.0, -3.13), (0.0, 0.0, math.pi - 0.01)])
    d = _diff(base, cand)
    assert d.max_heading_rad == pytest.approx(2 * math.pi - 6.26, abs=1e-12)
    assert d.max_heading_rad == pytest.approx(0.0232, abs=5e-5)
    assert d.max_m == 0.0


def test_errors_within_tolerance_pass(run: MakeRun) -> None:
    base = run(5)
    cand = run(5, poses=[(0.1 * k + 0.01, 0.0, 0.005) for k in range(5)])
    assert not _diff(base, cand, pose_m=0.02, heading_rad=0.01).regression
    assert _diff(base, cand, pose_m=0.005, heading_rad=0.01).first_over_tolerance_tick == 0
    assert _diff(base, cand, pose_m=0.02, heading_rad=0.001).first_over_tolerance_tick == 0


@pytest.mark.parametrize("bad", [math.nan, math.inf])
@pytest.mark.parametrize("side", ["baseline", "candidate"])
def test_non_finite_pose_is_a_failure_never_skipped(run: MakeRun, bad: float, side: str) -> None:
    poses = [(0.1 * k, 0.0, 0.0) for k in range(6)]
    poses[3] = (bad, 0.0, 0.0)
    clean, dirty = run(6), run(6, poses=poses)
    base, cand = (dirty, clean) if side == "baseline" else (clean, dirty)
    d = _diff(base, cand, pose_m=math.inf, heading_rad=math.inf)
    assert d.nan_count == 1
    assert d.first_nan_tick == 3
    assert d.regression
    assert d.first_over_tolerance_tick == 3
    assert d.compared == 5
    assert math.isfinite(d.max_m)


def test_pose_on_one_side_only_is_a_divergence(run: MakeRun) -> None:
    poses = [(0.1 * k, 0.0, 0.0) for k in range(5)]
    with_gap: list[tuple[float, float, float] | None] = list(poses)
    with_gap[2] = None
    d = _diff(run(5, poses=poses), run(5, poses=with_gap))
    assert d.one_sided_count == 1
    assert d.first_one_sided_tick == 2
    assert d.first_divergence is not None
    assert d.first_divergence.candidate is None
    assert d.regression


def test_no_pose_on_either_side_is_not_compared(run: MakeRun) -> None:
    records = run(3, poses=[None, None, None])
    d = _diff(records, records)
    assert d.compared == 0
    assert not d.regression
    assert d.max_m == 0.0


def _reference(base: list[TickRecord], cand: list[TickRecord]) -> tuple[float, float]:
    """Slow, obvious per-tick max translation and heading error."""
    max_m = max_h = 0.0
    for b, c in zip(base, cand, strict=True):
        pb, pc = b.trace.pose, c.trace.pose
        assert pb is not None
        assert pc is not None
        max_m = max(max_m, math.hypot(pc.x - pb.x, pc.y - pb.y))
        dh = (pc.a - pb.a) % (2 * math.pi)
        max_h = max(max_h, min(dh, 2 * math.pi - dh))
    return max_m, max_h


_pose = st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-4 * math.pi, 4 * math.pi))


@given(st.lists(st.tuples(_pose, _pose), min_size=1, max_size=30))
def test_vectorized_metrics_agree_with_reference_and_are_symmetric(
    run: MakeRun, pairs: list[tuple[tuple[float, float, float], tuple[float, float, float]]]
) -> None:
    base = run(len(pairs), poses=[b for b, _ in pairs])
    cand = run(len(pairs), poses=[c for _, c in pairs])
    forward, backward = _diff(base, cand), _diff(cand, base)
    max_m, max_h = _reference(base, cand)
    assert forward.max_m == pytest.approx(max_m, abs=1e-9)
    assert forward.max_heading_rad == pytest.approx(max_h, abs=1e-9)
    assert forward.max_heading_rad <= math.pi
    assert (forward.max_m, forward.mean_m, forward.p95_m) == pytest.approx(
        (backward.max_m, backward.mean_m, backward.p95_m)
    )
    assert forward.max_heading_rad == pytest.approx(backward.max_heading_rad, abs=1e-12)
