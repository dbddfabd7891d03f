"""One run of the hospital particle filter and its summaries, after the group 6, Mobile Robot
Control 2020 wiki ("Perception"). The pseudo code there::

    for all NUMBEROFPARTICLES do
        Generate particle with random position and orientation
        Translate the global position of the (known) corners to the local frame of the particle
        Filter out the corners not within the LRF range of the particle
        Calculate probability by comparing the seen corners of the particle with PICO's
    end
    Weighting the probabilities of all the particles to sum up to one
    Resample the particles according to weight
    Calculate the average of the remaining particles
    Calculate the uncertainty by comparing the corners PICO sees with the corners the computed
        average position should see
    Update the range where particles are generated according to this uncertainty

The model (:mod:`pico_stack.localization.model`) gives the probabilities; this module holds the
algorithm (sampling region, normalisation, resampling by name, one or several times) and the
summaries (the mean of the survivors, the spread of the weighted particles, the certainty).

Random numbers, in this order per run: the particles (:func:`sample_particles`), then one draw
per resampling pass (:func:`resample`). The recipes are exact, so a reference written from them
draws the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import readonly
from pico_stack.geometry import Pose2
from pico_stack.localization.model import (
    CornerGrid,
    FieldOfView,
    Observed,
    corner_weights,
    visible,
)
from pico_stack.params import LocalizationParams, SamplingParams

__all__ = [
    "Certainty",
    "PfResult",
    "SamplingRegion",
    "certainty",
    "inliers",
    "mean_pose",
    "next_region",
    "normalise",
    "resample",
    "run_filter",
    "sample_particles",
    "spread",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: Attempts of the rejection sampling in a polygon before giving up on a degenerate one.
_MAX_POLYGON_ROUNDS = 64


@dataclass(frozen=True, slots=True, eq=False)
class SamplingRegion:
    """Where particles are generated. ``polygon`` kind: uniformly inside ``polygon (V, 2)`` (map
    frame, m) with any heading. ``ellipse`` kind: inside the ellipse around ``center`` with
    semi-axes ``major_m`` along ``direction_rad`` and ``minor_m`` across it, headings within
    ``heading_half_rad`` of ``center.a``."""

    kind: Literal["polygon", "ellipse"]
    center: Pose2 = field(default_factory=Pose2)
    major_m: float = 0.0
    minor_m: float = 0.0
    direction_rad: float = 0.0
    heading_half_rad: float = math.pi
    polygon: FloatArray | None = None

    def __post_init__(self) -> None:
        if self.polygon is not None:
            object.__setattr__(self, "polygon", readonly(self.polygon, np.float64).reshape(-1, 2))

    @classmethod
    def area(cls, polygon: FloatArray) -> SamplingRegion:
        return cls("polygon", polygon=polygon)

    def moved_to(self, center: Pose2) -> SamplingRegion:
        """The same region around ``center`` (an ellipse only; a polygon stays where it is)."""
        if self.kind == "polygon":
            return self
        return SamplingRegion(
            "ellipse",
            center,
            self.major_m,
            self.minor_m,
            self.direction_rad,
            self.heading_half_rad,
        )


def _inside(points: FloatArray, polygon: FloatArray) -> BoolArray:
    """Even-odd test of ``points (N, 2)`` against ``polygon (V, 2)``."""
    x, y = points[:, 0:1], points[:, 1:2]
    ax, ay = polygon[None, :, 0], polygon[None, :, 1]
    bx, by = np.roll(polygon[:, 0], -1)[None], np.roll(polygon[:, 1], -1)[None]
    straddle = (ay > y) != (by > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = ax + (y - ay) * (bx - ax) / (by - ay)
    return np.asarray((straddle & (x < xi)).sum(axis=1) % 2 == 1)


def sample_particles(region: SamplingRegion, n: int, rng: np.random.Generator) -> FloatArray:
    """``n`` particles ``(n, 3)`` (x, y, a) in ``region``.

    Ellipse: ``u = rng.random((n, 3))``; radius fraction ``sqrt(u0)``, angle ``2 pi u1``, heading
    ``center.a + heading_half (2 u2 - 1)``. Polygon: rounds of ``rng.random((2 n, 3))`` over the
    bounding box (x, y from ``u0, u1``, heading ``pi (2 u2 - 1)``), keeping the points inside in
    draw order until there are ``n``.
    """
    if region.kind == "ellipse":
        u = rng.random((n, 3))
        r = np.sqrt(u[:, 0])
        t = 2.0 * math.pi * u[:, 1]
        ex, ey = region.major_m * r * np.cos(t), region.minor_m * r * np.sin(t)
        cd, sd = math.cos(region.direction_rad), math.sin(region.direction_rad)
        c = region.center
        out = np.empty((n, 3))
        out[:, 0] = c.x + cd * ex - sd * ey
        out[:, 1] = c.y + sd * ex + cd * ey
        out[:, 2] = c.a + region.heading_half_rad * (2.0 * u[:, 2] - 1.0)
        return out
    assert region.polygon is not None
    poly = region.polygon
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    kept: list[FloatArray] = []
    have = 0
    for _ in range(_MAX_POLYGON_ROUNDS):
        u = rng.random((2 * n, 3))
        cand = np.empty((2 * n, 3))
        cand[:, 0] = lo[0] + (hi[0] - lo[0]) * u[:, 0]
        cand[:, 1] = lo[1] + (hi[1] - lo[1]) * u[:, 1]
        cand[:, 2] = math.pi * (2.0 * u[:, 2] - 1.0)
        cand = cand[_inside(cand[:, :2], poly)]
        kept.append(cand)
        have += cand.shape[0]
        if have >= n:
            break
    got = np.concatenate(kept)
    if got.shape[0] < n:  # a degenerate polygon: fall back to its bounding box
        u = rng.random((n - got.shape[0], 3))
        extra = np.stack(
            [
                lo[0] + (hi[0] - lo[0]) * u[:, 0],
                lo[1] + (hi[1] - lo[1]) * u[:, 1],
                math.pi * (2.0 * u[:, 2] - 1.0),
            ],
            axis=1,
        )
        got = np.concatenate([got, extra])
    return np.asarray(got[:n])


def normalise(weights: FloatArray) -> FloatArray:
    """Weights scaled to sum to one; uniform when they are all zero."""
    total = float(weights.sum())
    if total <= 0.0 or not math.isfinite(total):
        return np.full(weights.shape, 1.0 / max(weights.size, 1))
    return np.asarray(weights / total)


def resample(
    weights: FloatArray, method: Literal["multinomial", "systematic"], rng: np.random.Generator
) -> IntArray:
    """Indices of ``n = weights.size`` particles drawn by normalised ``weights``.

    ``multinomial``: ``u = rng.random(n)``; ``systematic``: ``u = (arange(n) + rng.random()) / n``.
    Particle ``i`` is chosen for each ``u`` with ``cdf[i - 1] <= u < cdf[i]``, ``cdf`` the
    cumulative sum of the weights (the last entry set to exactly one).
    """
    n = weights.size
    cdf = np.cumsum(weights)
    cdf[-1] = 1.0
    u = rng.random(n) if method == "multinomial" else (np.arange(n) + rng.random()) / n
    return np.asarray(np.minimum(np.searchsorted(cdf, u, side="right"), n - 1), dtype=np.intp)


def mean_pose(particles: FloatArray) -> Pose2:
    """The average of ``particles (N, 3)``: arithmetic in x, y, circular in the heading."""
    a = math.atan2(float(np.sin(particles[:, 2]).sum()), float(np.cos(particles[:, 2]).sum()))
    return Pose2(float(particles[:, 0].mean()), float(particles[:, 1].mean()), a)


def spread(particles: FloatArray, weights: FloatArray, mean: Pose2) -> tuple[float, float]:
    """1-sigma spread of weighted ``particles`` about ``mean``: position (m, the root of the mean
    of the two variances) and heading (rad)."""
    dx = particles[:, 0] - mean.x
    dy = particles[:, 1] - mean.y
    da = np.remainder(particles[:, 2] - mean.a + math.pi, 2 * math.pi) - math.pi
    var_xy = float(np.dot(weights, dx * dx + dy * dy)) / 2.0
    return math.sqrt(var_xy), math.sqrt(float(np.dot(weights, da * da)))


@dataclass(frozen=True, slots=True, eq=False)
class Certainty:
    """The certainty of a pose: ``value_m`` the mean smallest distance from the corners seen to
    the corners the pose should see (``None`` when fewer than the minimum of corners remain),
    ``inliers (K,)`` the observed corners used, ``distances_m (K,)`` each one's smallest distance
    and ``in_map (K, 2)`` the observed corners in the map frame."""

    value_m: float | None
    inliers: BoolArray
    distances_m: FloatArray
    in_map: FloatArray


def expected_corners(pose: Pose2, grid: CornerGrid, fov: FieldOfView) -> IntArray:
    """Indices of the map corners ``pose`` should see (range, field of view, viewing cone)."""
    px, py = grid.px, grid.py
    c, s = math.cos(pose.a), math.sin(pose.a)
    rx, ry = px - pose.x, py - pose.y
    lx, ly = c * rx + s * ry, -s * rx + c * ry
    viewer = np.stack([-rx, -ry], axis=-1)
    seen = visible(lx, ly, viewer, grid.cone_a, grid.cone_b, fov)
    return np.asarray(np.flatnonzero(seen), dtype=np.intp)


def inliers(distances: FloatArray, sigma: float, floor_m: float) -> BoolArray:
    """Which ``distances (K,)`` are not outliers. A distance is an outlier when it exceeds both
    ``floor_m`` and the mean of the other inliers plus ``sigma`` of their standard deviations;
    outliers are removed and the test repeated until none is left (each corner is compared with
    the others, so one unknown corner among three stands out)."""
    k = distances.size
    keep = np.ones(k, dtype=np.bool_)
    for _ in range(k):
        idx = np.flatnonzero(keep)
        if idx.size < 2:
            break
        d = distances[idx]
        total, total_sq, n = float(d.sum()), float((d * d).sum()), idx.size - 1
        mean = (total - d) / n
        var = np.maximum((total_sq - d * d) / n - mean * mean, 0.0)
        out = d > np.maximum(floor_m, mean + sigma * np.sqrt(var))
        if not bool(out.any()):
            break
        keep[idx[out]] = False
    return keep


def certainty(
    pose: Pose2,
    observed: Observed,
    grid: CornerGrid,
    fov: FieldOfView,
    params: LocalizationParams,
    *,
    coincide_m: float | None = None,
) -> Certainty:
    """The certainty measure of the wiki ("Conditions on localization"): for each corner PICO
    sees, put in the map frame at ``pose``, the smallest distance to a corner ``pose`` should see;
    corners that do not coincide with a known one (farther than ``coincide_m``) or whose distance
    deviates too much from the others' (:func:`inliers`) are unknown objects and left out; the
    mean of the rest, when at least ``min_corners`` remain. ``coincide_m`` overrides the
    parameter of that name (the tracker lifts it until the pose has been confirmed once)."""
    k = len(observed)
    c, s = math.cos(pose.a), math.sin(pose.a)
    ox, oy = observed.xy[:, 0], observed.xy[:, 1]
    in_map = np.stack([pose.x + c * ox - s * oy, pose.y + s * ox + c * oy], axis=-1)
    expect = expected_corners(pose, grid, fov)
    if expect.size == 0 or k == 0:
        return Certainty(None, np.zeros(k, dtype=np.bool_), np.full(k, np.inf), in_map)
    ex, ey = grid.px[expect], grid.py[expect]
    d = np.hypot(in_map[:, 0:1] - ex[None], in_map[:, 1:2] - ey[None]).min(axis=1)
    limit = params.coincide_m if coincide_m is None else coincide_m
    keep = inliers(d, params.outlier_sigma, params.outlier_floor_m) & (d <= limit)
    value = float(d[keep].mean()) if int(keep.sum()) >= params.min_corners else None
    return Certainty(value, keep, d, in_map)


@dataclass(frozen=True, slots=True, eq=False)
class PfResult:
    """One filter run: the ``particles (P, 3)`` generated with their normalised ``weights``, the
    ``survivors (P, 3)`` after resampling, the ``estimate`` (their mean) and the weighted
    ``sigma_xy_m``/``sigma_a_rad`` spread of the generated particles about it."""

    particles: FloatArray
    weights: FloatArray
    survivors: FloatArray
    estimate: Pose2
    sigma_xy_m: float
    sigma_a_rad: float


def run_filter(
    region: SamplingRegion,
    observed: Observed,
    grid: CornerGrid,
    fov: FieldOfView,
    params: LocalizationParams,
    rng: np.random.Generator,
) -> PfResult:
    """Generate, weigh, resample ``resample_passes`` times (after each pass the survivors' weights
    are the share of times each was chosen), and average."""
    particles = sample_particles(region, params.particles, rng)
    weights = normalise(corner_weights(particles, observed, grid, fov, params.match))
    survivors, w = particles, weights
    for _ in range(params.resample_passes):
        survivors = survivors[resample(w, params.resampling, rng)]
        w = np.full(survivors.shape[0], 1.0 / survivors.shape[0])
    estimate = mean_pose(survivors)
    sxy, sa = spread(particles, weights, estimate)
    return PfResult(particles, weights, survivors, estimate, sxy, sa)


def next_region(
    estimate: Pose2, certainty_m: float, correction: tuple[float, float], params: SamplingParams
) -> SamplingRegion:
    """The sampling region of the next run (wiki: "Update the range where particles are
    generated according to this uncertainty"): an ellipse around ``estimate`` whose minor
    semi-axis is ``certainty_weight × certainty``, stretched along ``correction`` (m, the shift
    the run made to the odometry-predicted position, i.e. the drift), with headings within
    ``heading_weight × certainty``."""
    minor = min(
        max(params.certainty_weight * certainty_m, params.min_radius_m), params.max_radius_m
    )
    drift = math.hypot(*correction)
    major = min(minor + params.drift_stretch * drift, max(params.max_radius_m, minor))
    direction = math.atan2(correction[1], correction[0]) if drift > 0.0 else 0.0
    heading = min(max(params.heading_weight * certainty_m, params.min_heading_rad), math.pi)
    return SamplingRegion("ellipse", estimate, major, minor, direction, heading)
