"""Pose channel: translation and wrapped heading error of the stack's pose estimate per tick.

The comparison is the pose part of ArduPilot's ``check_replay`` (which checks that the EKF outputs
replayed from a log match the logged ones) summarized with the usual trajectory metrics of
odometry evaluation: max, mean and 95th percentile of the per-tick errors.
Heading errors are wrapped to ``(-pi, pi]`` first, so ``3.13`` vs ``-3.13`` rad is 0.0232 rad.
A non-finite pose is a failure, never skipped; a pose on one side only is a divergence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.diff.align import Alignment
from pico_replay.diff.records import Divergence, JsonLike
from pico_replay.diff.tolerances import Tolerances
from pico_stack.frames import PoseEstimate
from pico_stack.geometry import wrap_angle

__all__ = ["PoseDiff", "diff_poses"]


@dataclass(frozen=True, slots=True)
class PoseDiff:
    """Pose errors over the ticks where both sides have a finite pose (``compared`` of them).

    Metres and radians; all zero when nothing was compared. ``first_over_tolerance_tick`` is the
    first tick that fails for any reason: an error over tolerance, a non-finite pose
    (``nan_count`` ticks) or a pose on one side only (``one_sided_count`` ticks).
    """

    compared: int
    max_m: float
    mean_m: float
    p95_m: float
    max_m_tick: int | None
    max_heading_rad: float
    mean_heading_rad: float
    p95_heading_rad: float
    over_tolerance_count: int
    first_over_tolerance_tick: int | None
    nan_count: int
    first_nan_tick: int | None
    one_sided_count: int
    first_one_sided_tick: int | None
    first_divergence: Divergence | None

    @property
    def regression(self) -> bool:
        return self.first_over_tolerance_tick is not None


def _summary(pose: PoseEstimate | None) -> JsonLike:
    if pose is None:
        return None
    return {"x": pose.x, "y": pose.y, "a": pose.a}


def _stack(poses: list[PoseEstimate | None]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``(N, 3)`` x, y, a with NaN rows where absent, and the ``(N,)`` presence mask."""
    present = np.fromiter((p is not None for p in poses), dtype=np.bool_, count=len(poses))
    values = np.full((len(poses), 3), np.nan)
    rows = [(p.x, p.y, p.a) for p in poses if p is not None]
    if rows:
        values[present] = np.asarray(rows, dtype=np.float64)
    return values, present


def _first(ticks: NDArray[np.int64], mask: NDArray[np.bool_]) -> int | None:
    hits = np.flatnonzero(mask)
    return int(ticks[hits[0]]) if hits.size else None


def _stats(values: NDArray[np.float64]) -> tuple[float, float, float]:
    if values.size == 0:
        return 0.0, 0.0, 0.0
    return float(values.max()), float(values.mean()), float(np.percentile(values, 95.0))


def diff_poses(alignment: Alignment, tolerances: Tolerances) -> PoseDiff:
    """Compare ``trace.pose`` of the aligned ticks; see :class:`PoseDiff`."""
    ticks = alignment.ticks
    base_poses = [r.trace.pose for r in alignment.baseline]
    cand_poses = [r.trace.pose for r in alignment.candidate]
    base, base_has = _stack(base_poses)
    cand, cand_has = _stack(cand_poses)

    one_sided = base_has ^ cand_has
    nonfinite = (base_has & ~np.isfinite(base).all(axis=1)) | (
        cand_has & ~np.isfinite(cand).all(axis=1)
    )
    valid = base_has & cand_has & ~nonfinite
    with np.errstate(invalid="ignore"):  # inf - inf on non-finite rows, masked out below
        delta = np.where(valid[:, None], cand - base, 0.0)
    trans_m = np.hypot(delta[:, 0], delta[:, 1])
    heading_rad = np.abs(wrap_angle(delta[:, 2]))
    over = valid & ((trans_m > tolerances.pose_m) | (heading_rad > tolerances.heading_rad))
    failed = over | nonfinite | one_sided

    max_m, mean_m, p95_m = _stats(trans_m[valid])
    max_h, mean_h, p95_h = _stats(heading_rad[valid])
    max_m_tick = (
        int(ticks[np.flatnonzero(valid)[np.argmax(trans_m[valid])]]) if valid.any() else None
    )

    first_divergence = None
    hits = np.flatnonzero(failed)
    if hits.size:
        k = int(hits[0])
        first_divergence = Divergence(
            tick=int(ticks[k]),
            t_s=float(alignment.t_s[k]),
            channel="pose",
            baseline=_summary(base_poses[k]),
            candidate=_summary(cand_poses[k]),
        )
    return PoseDiff(
        compared=int(valid.sum()),
        max_m=max_m,
        mean_m=mean_m,
        p95_m=p95_m,
        max_m_tick=max_m_tick,
        max_heading_rad=max_h,
        mean_heading_rad=mean_h,
        p95_heading_rad=p95_h,
        over_tolerance_count=int(over.sum()),
        first_over_tolerance_tick=_first(ticks, failed),
        nan_count=int(nonfinite.sum()),
        first_nan_tick=_first(ticks, nonfinite),
        one_sided_count=int(one_sided.sum()),
        first_one_sided_tick=_first(ticks, one_sided),
        first_divergence=first_divergence,
    )
