"""The feature-based sensor model of the hospital particle filter, vectorized over particles ×
observed corners × nearby map corners.

From the group 6, Mobile Robot Control 2020 wiki ("Feature based sensor model"): for every particle
the known map corners are put into the particle's frame and those outside the LRF's range and field
of view are dropped; then, for each corner PICO observes and each corner the particle should
observe, a probability is the product of the inverse powers of the differences in x, y, orientation
and distance, multiplied by a small number when a convex corner meets a concave one. The highest
probability per observed corner is kept, and their sum is the particle's probability. We also drop a
map corner the particle could not see as a corner at all (from outside its viewing cone,
:mod:`pico_stack.perception.map_corners`), and one farther than ``match_radius_m`` from the observed
corner, so each observed corner is compared with only the map corners around it: a grid over the map
lists, per cell, the corners within that radius of the cell. Weights stay in linear space: each is a
sum of products of four factors in ``(0, 1]``, which cannot underflow, so logarithms would buy
nothing. The field-of-view test is the dot product of a corner's direction with the middle of the
field of view against the cosine of its half-width (the same test as comparing the bearing with both
limits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import readonly
from pico_stack.params import CornerMatchParams
from pico_stack.perception.features import Corner
from pico_stack.perception.map_corners import MapCorners

__all__ = [
    "CornerGrid",
    "FieldOfView",
    "Observed",
    "build_grid",
    "corner_weights",
    "match_term",
    "observed_corners",
    "visible",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class FieldOfView:
    """What the LRF can see: bearings ``angle_min..angle_max`` rad (robot frame) up to
    ``range_m`` m."""

    angle_min: float
    angle_max: float
    range_m: float


@dataclass(frozen=True, slots=True, eq=False)
class Observed:
    """Corners seen in one scan, robot frame: ``xy (K, 2)`` m, ``orientation (K,)`` rad,
    ``range_m (K,)``, ``convex (K,)``."""

    xy: FloatArray
    orientation: FloatArray
    range_m: FloatArray
    convex: BoolArray

    def __len__(self) -> int:
        return int(self.xy.shape[0])


def observed_corners(corners: tuple[Corner, ...], max_range_m: float) -> Observed:
    """The corners of a scan within ``max_range_m``, as arrays."""
    kept = [c for c in corners if c.range_m <= max_range_m]
    return Observed(
        readonly(np.array([c.point for c in kept], dtype=np.float64).reshape(-1, 2)),
        readonly(np.array([c.orientation for c in kept], dtype=np.float64)),
        readonly(np.array([c.range_m for c in kept], dtype=np.float64)),
        readonly(np.array([c.convex for c in kept], dtype=np.bool_)),
    )


@dataclass(frozen=True, slots=True, eq=False)
class CornerGrid:
    """Map corners with a lookup of the ones near a point. Cell ``(i, j)`` covers
    ``[x0 + i c, x0 + (i + 1) c) × [y0 + j c, ...)``; the corners within ``radius`` of cell
    ``q = i * ny + j`` are ``flat[start[q]:start[q + 1]]``, and the last cell (empty) serves
    every point outside the grid. The other arrays are the corners' fields by index (the cone
    directions also as separate x and y columns, which gather faster)."""

    corners: MapCorners
    radius: float
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    flat: IntArray
    start: IntArray
    px: FloatArray
    py: FloatArray
    orientation: FloatArray
    convex: BoolArray
    cone_a: FloatArray
    cone_b: FloatArray
    cone_ax: FloatArray
    cone_ay: FloatArray
    cone_bx: FloatArray
    cone_by: FloatArray

    def cells(self, x: FloatArray, y: FloatArray) -> IntArray:
        """The cell index of map points ``x, y (...)`` (the empty cell outside the grid)."""
        i = np.floor((x - self.x0) / self.cell)
        j = np.floor((y - self.y0) / self.cell)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return np.where(inside, i * self.ny + j, self.nx * self.ny).astype(np.intp)


def build_grid(corners: MapCorners, radius: float) -> CornerGrid:
    """The lookup grid of ``corners`` for matches within ``radius`` m (cells half that size)."""
    pts = corners.points
    if len(corners):
        lo = pts.min(axis=0) - radius
        hi = pts.max(axis=0) + radius
    else:
        lo = hi = np.zeros(2)
    cell = radius / 4.0
    nx = max(1, math.ceil(float(hi[0] - lo[0]) / cell))
    ny = max(1, math.ceil(float(hi[1] - lo[1]) / cell))
    rows: list[IntArray] = []
    for i in range(nx):
        cx0 = float(lo[0]) + i * cell
        for j in range(ny):
            cy0 = float(lo[1]) + j * cell
            qx = np.clip(pts[:, 0], cx0, cx0 + cell)
            qy = np.clip(pts[:, 1], cy0, cy0 + cell)
            rows.append(np.flatnonzero(np.hypot(pts[:, 0] - qx, pts[:, 1] - qy) <= radius))
    rows.append(np.zeros(0, dtype=np.intp))
    start = np.concatenate([[0], np.cumsum([r.size for r in rows])]).astype(np.intp)
    return CornerGrid(
        corners=corners,
        radius=radius,
        x0=float(lo[0]),
        y0=float(lo[1]),
        cell=cell,
        nx=nx,
        ny=ny,
        flat=readonly(np.concatenate(rows).astype(np.intp)),
        start=readonly(start),
        px=readonly(pts[:, 0], np.float64),
        py=readonly(pts[:, 1], np.float64),
        orientation=corners.orientation,
        convex=corners.convex,
        cone_a=corners.cone_a,
        cone_b=corners.cone_b,
        cone_ax=readonly(corners.cone_a[:, 0], np.float64),
        cone_ay=readonly(corners.cone_a[:, 1], np.float64),
        cone_bx=readonly(corners.cone_b[:, 0], np.float64),
        cone_by=readonly(corners.cone_b[:, 1], np.float64),
    )


def match_term(diff: FloatArray, scale: float, power: float) -> FloatArray:
    """``1 / (1 + (|diff| / scale) ** power)``: 1 for no difference, falling off as an inverse
    power."""
    z = np.abs(diff) / scale
    return np.asarray(1.0 / (1.0 + (z * z if power == 2.0 else z**power)))


def visible(
    local_x: FloatArray,
    local_y: FloatArray,
    viewer_from_corner: FloatArray,
    cone_a: FloatArray,
    cone_b: FloatArray,
    fov: FieldOfView,
) -> BoolArray:
    """Whether corners at ``local_x, local_y`` (particle frame, m) are within the LRF's range and
    field of view, seen from inside their viewing cones (``viewer_from_corner (..., 2)`` map
    frame)."""
    rng = np.hypot(local_x, local_y)
    bearing = np.arctan2(local_y, local_x)
    ca = cone_a[..., 0] * viewer_from_corner[..., 1] - cone_a[..., 1] * viewer_from_corner[..., 0]
    cb = viewer_from_corner[..., 0] * cone_b[..., 1] - viewer_from_corner[..., 1] * cone_b[..., 0]
    return np.asarray(
        (rng <= fov.range_m)
        & (bearing >= fov.angle_min)
        & (bearing <= fov.angle_max)
        & (ca >= 0.0)
        & (cb >= 0.0)
    )


def corner_weights(
    particles: FloatArray,
    observed: Observed,
    grid: CornerGrid,
    fov: FieldOfView,
    params: CornerMatchParams,
) -> FloatArray:
    """The probability of each particle ``(P, 3)`` (x m, y m, a rad, map frame): the sum over the
    observed corners of the best match among the map corners it should see. Shape ``(P,)``.

    Every (particle, observed corner) pair is put in the map frame and paired with the corners
    listed for its grid cell (a flat list of pairs, grouped by pair); the terms are computed on
    that list (after dropping entries beyond the match radius) and the best of each group kept
    with ``maximum.reduceat``."""
    n = particles.shape[0]
    k = len(observed)
    if k == 0 or n == 0:
        return np.zeros(n)
    c, s = np.cos(particles[:, 2]), np.sin(particles[:, 2])
    ox, oy = observed.xy[:, 0], observed.xy[:, 1]
    mx = particles[:, 0:1] + c[:, None] * ox - s[:, None] * oy  # (P, K) observed, map frame
    my = particles[:, 1:2] + s[:, None] * ox + c[:, None] * oy
    cell = grid.cells(mx, my).ravel()
    first = grid.start[cell]
    count = grid.start[cell + 1] - first
    total = int(count.sum())
    if total == 0:
        return np.zeros(n)
    group = np.repeat(np.arange(n * k), count)  # the (particle, observed) pair of each entry
    offsets = np.cumsum(count) - count
    idx = grid.flat[np.repeat(first - offsets, count) + np.arange(total)]
    jj = group // k
    cj, sj = c[jj], s[jj]
    gx, gy = grid.px[idx], grid.py[idx]
    ex = gx - mx.ravel()[group]
    ey = gy - my.ravel()[group]
    dx = cj * ex + sj * ey  # the difference in the particle's frame
    dy = cj * ey - sj * ex
    d2 = dx * dx + dy * dy
    # Only entries within the match radius go on (fewer than half of them).
    near = np.flatnonzero(d2 <= params.match_radius_m * params.match_radius_m)
    best = np.zeros(n * k)
    if near.size == 0:
        return np.zeros(n)
    group, idx, jj, dx, dy = group[near], idx[near], jj[near], dx[near], dy[near]
    gx, gy = gx[near], gy[near]
    kk = group - jj * k
    lx = ox[kk] + dx  # the map corner in the particle's frame
    ly = oy[kk] + dy
    rng = np.sqrt(lx * lx + ly * ly)
    vx = particles[jj, 0] - gx  # the particle seen from the corner
    vy = particles[jj, 1] - gy
    mid, half = (fov.angle_min + fov.angle_max) / 2.0, (fov.angle_max - fov.angle_min) / 2.0
    ok = (
        (rng <= fov.range_m)
        & (lx * math.cos(mid) + ly * math.sin(mid) >= rng * math.cos(half))
        & (grid.cone_ax[idx] * vy >= grid.cone_ay[idx] * vx)
        & (vx * grid.cone_by[idx] >= vy * grid.cone_bx[idx])
    )
    dphi = grid.orientation[idx] - particles[jj, 2] - observed.orientation[kk]
    dphi -= (2 * math.pi) * np.round(dphi / (2 * math.pi))
    p = _product_of_terms(dx, dy, dphi, rng - observed.range_m[kk], params)
    p = np.where(grid.convex[idx] != observed.convex[kk], p * params.type_mismatch_factor, p)
    p = np.where(ok, p, 0.0)
    # Entries stay grouped by pair: the best of each group with maximum.reduceat.
    starts = np.flatnonzero(np.concatenate([[True], group[1:] != group[:-1]]))
    best[group[starts]] = np.maximum.reduceat(p, starts)
    return np.asarray(best.reshape(n, k).sum(axis=1))


def _product_of_terms(
    dx: FloatArray, dy: FloatArray, dphi: FloatArray, drange: FloatArray, params: CornerMatchParams
) -> FloatArray:
    """The product of the four :func:`match_term` s (one division when the power is 2)."""
    if params.power != 2.0:
        return (
            match_term(dx, params.scale_xy_m, params.power)
            * match_term(dy, params.scale_xy_m, params.power)
            * match_term(dphi, params.scale_orientation_rad, params.power)
            * match_term(drange, params.scale_range_m, params.power)
        )
    ixy = 1.0 / (params.scale_xy_m * params.scale_xy_m)
    iphi = 1.0 / (params.scale_orientation_rad * params.scale_orientation_rad)
    irange = 1.0 / (params.scale_range_m * params.scale_range_m)
    den = (1.0 + dx * dx * ixy) * (1.0 + dy * dy * ixy)
    den *= 1.0 + dphi * dphi * iphi
    den *= 1.0 + drange * drange * irange
    return np.asarray(1.0 / den)
