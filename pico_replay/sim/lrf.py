"""The simulated laser range finder: a 2D ray caster over line segments with the 2020 quirks.

Facts reproduced (tue-robotics/emc_simulator@d25f16a ``src/main.cpp``, ``src/lrf.cpp``;
tue-robotics/geolib2@e8ebfc5 ``src/sensors/LaserRangeFinder.cpp``):

* beam ``i`` points at ``angle_min + i * increment`` in the robot frame, the sensor sits at the
  robot centre;
* a segment is dropped only when its *closest* point is farther than ``range_max``
  (geolib2 ``RenderResult::renderLine``); beams are not clipped one by one, so a ray to the far
  end of a near segment returns more than ``range_max``;
* every beam gets independent uniform noise in ``[-0.01, 0.01]`` m, also beams that hit nothing;
  in 2020 such a beam started at 0 and so reads ``0 ± 0.01`` (can be negative); since 2023 it is
  +inf (:class:`~pico_stack.maps.model.NoReturnMode`).

Method: instead of intersecting every beam with every segment (``O(N·M)``), each segment is
turned into the interval of beam indices it subtends as seen from the sensor (from the polar
angles of its end points, widened by one beam on each side against rounding), and only those
(segment, beam) pairs are intersected (see :func:`cast_ranges`); the nearest hit per beam is a
scatter-minimum. A segment subtends less than π, so the interval meets the ±2 rad fan in at most
two pieces. The slow obvious caster it must agree with lives in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.sim.config import SimConfig
from pico_stack.frames import LaserScan
from pico_stack.geometry import PARALLEL_EPS, Pose2
from pico_stack.maps.model import NoReturnMode

__all__ = [
    "LaserGeometry",
    "SegmentArrays",
    "cast_ranges",
    "closest_distance_sq",
    "laser_geometry",
    "noisy_scan",
    "segment_arrays",
    "segments_closest_sq",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_TWO_PI = 2.0 * math.pi
#: Squared length under which a segment is a point for the closest-point distance.
_DEGENERATE_SQ = 1e-24


@dataclass(frozen=True, slots=True, eq=False)
class LaserGeometry:
    """The beam fan: ``num_beams`` directions ``(cos, sin)`` in the robot frame."""

    angle_min_rad: float
    angle_increment_rad: float
    num_beams: int
    cos: FloatArray
    sin: FloatArray


def laser_geometry(config: SimConfig) -> LaserGeometry:
    """The beam fan of ``config``."""
    angles = config.angle_min_rad + config.angle_increment_rad * np.arange(config.num_beams)
    cos, sin = np.cos(angles), np.sin(angles)
    cos.flags.writeable = False
    sin.flags.writeable = False
    return LaserGeometry(
        config.angle_min_rad, config.angle_increment_rad, config.num_beams, cos, sin
    )


@dataclass(frozen=True, slots=True, eq=False)
class SegmentArrays:
    """Segments ``(S, 2, 2)`` in the world frame, with their start points ``ax, ay (S,)``,
    directions ``dx, dy (S,)`` and ``inv_len_sq (S,)`` (0 for a degenerate segment), prepared once
    for :func:`closest_distance_sq`."""

    segments: FloatArray
    ax: FloatArray
    ay: FloatArray
    dx: FloatArray
    dy: FloatArray
    inv_len_sq: FloatArray


def segment_arrays(segments: FloatArray) -> SegmentArrays:
    """Prepare ``segments (S, 2, 2)`` for :func:`closest_distance_sq`."""
    seg = np.ascontiguousarray(np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2))
    ax, ay = seg[:, 0, 0].copy(), seg[:, 0, 1].copy()
    dx, dy = seg[:, 1, 0] - ax, seg[:, 1, 1] - ay
    len_sq = dx * dx + dy * dy
    inv = np.divide(1.0, len_sq, out=np.zeros_like(len_sq), where=len_sq > _DEGENERATE_SQ)
    for arr in (seg, ax, ay, dx, dy, inv):
        arr.flags.writeable = False
    return SegmentArrays(seg, ax, ay, dx, dy, inv)


def closest_distance_sq(
    x: float, y: float, arrays: SegmentArrays, shift: FloatArray | None = None
) -> FloatArray:
    """Squared distance ``(S,)`` from point ``(x, y)`` to each segment, after translating segment
    ``i`` by ``shift[i]`` (``(S, 2)``) when given."""
    ax, ay = arrays.ax, arrays.ay
    if shift is not None:
        ax, ay = ax + shift[:, 0], ay + shift[:, 1]
    return _closest_sq(x, y, ax, ay, dx=arrays.dx, dy=arrays.dy, inv_len_sq=arrays.inv_len_sq)


def segments_closest_sq(x: float, y: float, segments: FloatArray) -> FloatArray:
    """Squared distance ``(S,)`` from point ``(x, y)`` to each of ``segments (S, 2, 2)``."""
    ax, ay = segments[:, 0, 0], segments[:, 0, 1]
    dx, dy = segments[:, 1, 0] - ax, segments[:, 1, 1] - ay
    len_sq = dx * dx + dy * dy
    inv = np.divide(1.0, len_sq, out=np.zeros_like(len_sq), where=len_sq > _DEGENERATE_SQ)
    return _closest_sq(x, y, ax, ay, dx=dx, dy=dy, inv_len_sq=inv)


def _closest_sq(
    x: float,
    y: float,
    ax: FloatArray,
    ay: FloatArray,
    *,
    dx: FloatArray,
    dy: FloatArray,
    inv_len_sq: FloatArray,
) -> FloatArray:
    wx = x - ax
    wy = y - ay
    t = (wx * dx + wy * dy) * inv_len_sq
    np.clip(t, 0.0, 1.0, out=t)
    ex = wx - t * dx
    ey = wy - t * dy
    return np.asarray(ex * ex + ey * ey)


def cast_ranges(pose: Pose2, segments: FloatArray, beams: LaserGeometry) -> FloatArray:
    """Exact distances ``(N,)`` from the sensor at ``pose`` (world frame) along each beam to the
    nearest of ``segments (S, 2, 2)`` (world frame), +inf where a beam meets none. The caller has
    already culled segments (the range quirk); no range limit is applied here.

    In the robot frame each segment is oriented ``A → B`` counter-clockwise as seen from the
    sensor (``cross(A, B) >= 0``). Beam ``u`` then hits it iff ``cross(A, u) >= 0`` and
    ``cross(u, B) >= 0``, at ``t = cross(A, B) / cross(u, B - A)``, where the denominator is the
    sum of the two tests; a beam parallel to the segment (denominator ~ 0) misses it.
    """
    out = np.full(beams.num_beams, np.inf)
    count = segments.shape[0]
    if count == 0:
        return out
    c, s = math.cos(pose.a), math.sin(pose.a)
    rel_x = segments[:, :, 0] - pose.x
    rel_y = segments[:, :, 1] - pose.y
    px = c * rel_x + s * rel_y  # (S, 2) end points in the robot frame
    py = c * rel_y - s * rel_x
    area = px[:, 0] * py[:, 1] - py[:, 0] * px[:, 1]  # cross(A, B) before orienting
    flip = area < 0.0
    ax = np.where(flip, px[:, 1], px[:, 0])
    ay = np.where(flip, py[:, 1], py[:, 0])
    bx = np.where(flip, px[:, 0], px[:, 1])
    by = np.where(flip, py[:, 0], py[:, 1])
    cross_ab = np.abs(area)

    # Beam-index interval each segment subtends (A ccw to B), in two pieces (shift 0 and -2 pi).
    ang_a = np.arctan2(ay, ax)
    span = np.remainder(np.arctan2(by, bx) - ang_a, _TWO_PI)
    inv = 1.0 / beams.angle_increment_rad
    f_lo = (ang_a - beams.angle_min_rad) * inv
    f_hi = f_lo + span * inv
    wrap = _TWO_PI * inv
    i_lo = np.ceil(np.concatenate([f_lo, f_lo - wrap])) - 1.0
    i_hi = np.floor(np.concatenate([f_hi, f_hi - wrap])) + 1.0
    np.maximum(i_lo, 0.0, out=i_lo)
    np.minimum(i_hi, beams.num_beams - 1.0, out=i_hi)
    n = (i_hi - i_lo + 1.0).astype(np.int64)
    np.maximum(n, 0, out=n)
    total = int(n.sum())
    if total == 0:
        return out

    # One entry per (segment, beam) pair.
    seg = np.repeat(np.concatenate([np.arange(count), np.arange(count)]), n)
    beam = np.arange(total) - np.repeat(np.cumsum(n) - n - i_lo.astype(np.int64), n)
    ux, uy = beams.cos[beam], beams.sin[beam]
    side_a = ax[seg] * uy - ay[seg] * ux  # cross(A, u)
    side_b = ux * by[seg] - uy * bx[seg]  # cross(u, B)
    den = side_a + side_b
    hit = (side_a >= 0.0) & (side_b >= 0.0) & (den > PARALLEL_EPS)
    t = np.where(hit, cross_ab[seg] / np.maximum(den, PARALLEL_EPS), np.inf)
    np.minimum.at(out, beam, t)
    return out


def noisy_scan(
    t_ns: int,
    exact_m: FloatArray,
    rng: np.random.Generator,
    config: SimConfig,
    no_return: NoReturnMode,
) -> LaserScan:
    """The published scan: ``exact_m (N,)`` (+inf = no return) plus uniform noise on every beam.

    Always draws exactly ``N`` numbers from ``rng``, whatever the scene."""
    noise = rng.uniform(-config.range_noise_m, config.range_noise_m, size=exact_m.shape[0])
    summed = exact_m + noise
    if no_return is NoReturnMode.emc2020:
        np.copyto(summed, noise, where=np.isinf(exact_m))
    ranges = summed.astype(np.float32)
    ranges.flags.writeable = False
    return LaserScan(
        t_ns=t_ns,
        angle_min=config.angle_min_rad,
        angle_increment=config.angle_increment_rad,
        range_min=config.range_min_m,
        range_max=config.range_max_m,
        ranges=ranges,
    )
