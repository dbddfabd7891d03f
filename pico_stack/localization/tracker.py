"""The hospital localization over time: odometry between filter runs, the sampling region that
follows the certainty, and unknown corners promoted into the map (group 6, Mobile Robot Control
2020 wiki: "Updating using odometry data", "Configuration parameters/Conditions on localization",
"Object detection").

Per tick, :meth:`ParticleFilterLocalization.step`:

1. moves the estimate (and the sampling region with it) by the odometry increment since the
   previous odometry message;
2. with a new scan showing at least ``min_corners`` corners, runs the filter
   (:func:`~pico_stack.localization.filter.run_filter`) in the sampling region and takes the
   mean of the survivors as the estimate;
3. computes the certainty at the estimate (a corner farther than ``coincide_m`` from every
   expected one counts as unknown only once the position has been confirmed); with fewer than
   ``min_corners`` corners left it is not computed and the region keeps its size while it
   moves with odometry, otherwise the certainty sets the next region (an ellipse stretched
   along the drift);
4. while certain, counts the corners the certainty rejected (unknown objects) at their map
   position; a corner counted ``promote_count`` times is added to the map the filter uses.

Before the first run the region is the start area (or the whole map) with any heading.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import LaserScan, Odometry
from pico_stack.geometry import Pose2
from pico_stack.localization.filter import (
    PfResult,
    SamplingRegion,
    certainty,
    next_region,
    run_filter,
)
from pico_stack.localization.model import (
    CornerGrid,
    FieldOfView,
    Observed,
    build_grid,
    observed_corners,
)
from pico_stack.maps.model import VectorMap
from pico_stack.params import LocalizationParams
from pico_stack.perception.features import Corner
from pico_stack.perception.map_corners import MapCorners, corners_of_map

__all__ = [
    "Candidate",
    "LocalizationState",
    "ParticleFilterLocalization",
    "initial_region",
]

FloatArray = NDArray[np.float64]

#: How many unknown corners are counted at most (the most often seen are kept).
MAX_CANDIDATES = 256


@dataclass(frozen=True, slots=True)
class Candidate:
    """An unknown corner being counted: mean map position (m), orientation (rad), type, count."""

    x: float
    y: float
    orientation: float
    convex: bool
    count: int


@dataclass(frozen=True, slots=True, eq=False)
class LocalizationState:
    """What the localization remembers. ``estimate`` is ``None`` until the first run;
    ``certainty_m`` is the last computed certainty (``None`` before one could be computed);
    ``region`` where the next run samples; ``last`` the newest filter run of this state (for
    plots) and ``observed_in_map (K, 2)`` the corners it used; ``was_confirmed`` whether the
    position has ever been confirmed; ``promoted`` the map corners added
    from unknown objects, ``candidates`` the ones being counted."""

    region: SamplingRegion
    grid: CornerGrid
    estimate: Pose2 | None = None
    certainty_m: float | None = None
    odom: Odometry | None = None
    last: PfResult | None = None
    observed_in_map: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    observed: Observed | None = None
    runs: int = 0
    was_confirmed: bool = False
    promoted: int = 0
    candidates: tuple[Candidate, ...] = ()

    def confirmed(self, params: LocalizationParams) -> bool:
        """Whether the position is confirmed: certainty computed and below the threshold."""
        return self.certainty_m is not None and self.certainty_m < params.certain_below_m


def initial_region(vmap: VectorMap, params: LocalizationParams) -> SamplingRegion:
    """The start area of ``params`` (a box), else the map's first start area, else its bounds."""
    box = params.sampling.start_area
    if len(box) == 4:
        x0, y0, x1, y1 = box
        return SamplingRegion.area(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
    if vmap.start_areas:
        return SamplingRegion.area(vmap.start_areas[0])
    x0, y0, x1, y1 = vmap.bounds()
    return SamplingRegion.area(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))


def _fov(scan: LaserScan, params: LocalizationParams) -> FieldOfView:
    last = scan.angle_min + scan.angle_increment * (scan.ranges.size - 1)
    lo, hi = sorted((scan.angle_min, last))
    return FieldOfView(lo, hi, min(scan.range_max, params.max_corner_range_m))


@dataclass(slots=True)
class ParticleFilterLocalization:
    """The registered localization component (``factory(params, rng)``): the filter's parameters
    and its own random stream. :meth:`start` gives the initial state for a known map;
    :meth:`step` the state after one tick. It draws random numbers only in filter runs."""

    params: LocalizationParams
    rng: np.random.Generator

    def start(self, vmap: VectorMap) -> LocalizationState:
        grid = build_grid(corners_of_map(vmap), self.params.match.match_radius_m)
        return LocalizationState(region=initial_region(vmap, self.params), grid=grid)

    def step(
        self,
        state: LocalizationState,
        odom: Odometry | None,
        scan: LaserScan | None,
        corners: tuple[Corner, ...] | None,
    ) -> LocalizationState:
        """The state after a tick that brought ``odom`` and ``scan`` (each ``None`` when nothing
        new arrived); ``corners`` are those perception found in ``scan``."""
        state = odometry_update(state, odom)
        if scan is None or corners is None:
            return state
        p = self.params
        observed = observed_corners(corners, p.max_corner_range_m)
        if len(observed) < p.min_corners:
            return dataclasses.replace(state, observed=observed, observed_in_map=np.zeros((0, 2)))
        fov = _fov(scan, p)
        predicted = state.estimate
        result = run_filter(state.region, observed, state.grid, fov, p, self.rng)
        estimate = result.estimate
        # Until the pose has been confirmed once it may be far off, so every corner counts.
        coincide = p.coincide_m if state.was_confirmed else math.inf
        cert = certainty(estimate, observed, state.grid, fov, p, coincide_m=coincide)
        state = dataclasses.replace(
            state,
            estimate=estimate,
            last=result,
            observed=observed,
            observed_in_map=cert.in_map,
            runs=state.runs + 1,
        )
        if cert.value_m is None:
            return dataclasses.replace(state, region=state.region.moved_to(estimate))
        correction = (
            (0.0, 0.0)
            if predicted is None
            else (estimate.x - predicted.x, estimate.y - predicted.y)
        )
        state = dataclasses.replace(
            state,
            certainty_m=cert.value_m,
            region=next_region(estimate, cert.value_m, correction, p.sampling),
            was_confirmed=state.was_confirmed or cert.value_m < p.certain_below_m,
        )
        if state.confirmed(p):
            outliers = ~cert.inliers
            state = count_unknown(
                state,
                cert.in_map[outliers],
                observed.orientation[outliers] + estimate.a,
                observed.convex[outliers],
                p,
            )
        return state


def odometry_update(state: LocalizationState, odom: Odometry | None) -> LocalizationState:
    """Move the estimate and the sampling region by the odometry increment since the previous
    message (odometry is absolute, so the increment is ``previous⁻¹ ∘ new``)."""
    if odom is None:
        return state
    prev = state.odom
    if prev is None or state.estimate is None:
        return dataclasses.replace(state, odom=odom)
    delta = Pose2(prev.x, prev.y, prev.a).between(Pose2(odom.x, odom.y, odom.a))
    estimate = state.estimate.compose(delta)
    return dataclasses.replace(
        state, odom=odom, estimate=estimate, region=state.region.moved_to(estimate)
    )


def count_unknown(
    state: LocalizationState,
    points: FloatArray,
    orientation: FloatArray,
    convex: NDArray[np.bool_],
    params: LocalizationParams,
) -> LocalizationState:
    """Count unknown corners at map ``points (U, 2)``; promote those seen ``promote_count``
    times into the map the filter uses."""
    if points.shape[0] == 0:
        return state
    cands = list(state.candidates)
    for (x, y), a, cv in zip(points.tolist(), orientation.tolist(), convex.tolist(), strict=True):
        best, best_d = -1, params.promote_match_m
        for i, c in enumerate(cands):
            d = math.hypot(c.x - x, c.y - y)
            if c.convex == cv and d <= best_d:
                best, best_d = i, d
        if best < 0:
            cands.append(Candidate(x, y, math.remainder(a, 2 * math.pi), bool(cv), 1))
            continue
        c = cands[best]
        n = c.count + 1
        da = math.remainder(a - c.orientation, 2 * math.pi)
        cands[best] = Candidate(
            c.x + (x - c.x) / n,
            c.y + (y - c.y) / n,
            math.remainder(c.orientation + da / n, 2 * math.pi),
            c.convex,
            n,
        )
    ready = [c for c in cands if c.count >= params.promote_count]
    waiting = tuple(c for c in cands if c.count < params.promote_count)
    if len(waiting) > MAX_CANDIDATES:  # bounded memory: forget the rarest
        waiting = tuple(sorted(waiting, key=lambda c: -c.count)[:MAX_CANDIDATES])
    if not ready:
        return dataclasses.replace(state, candidates=waiting)
    h = params.promote_half_angle_rad
    pts = np.array([[c.x, c.y] for c in ready])
    ori = np.array([c.orientation for c in ready])
    added = MapCorners(
        pts,
        ori,
        np.array([c.convex for c in ready]),
        np.stack([np.cos(ori - h), np.sin(ori - h)], axis=1),
        np.stack([np.cos(ori + h), np.sin(ori + h)], axis=1),
    )
    grid = build_grid(state.grid.corners.extended(added), state.grid.radius)
    return dataclasses.replace(
        state, grid=grid, candidates=waiting, promoted=state.promoted + len(ready)
    )
