"""A slow, per-particle reference of one particle-filter run, written from the group 6, Mobile
Robot Control 2020 wiki ("Perception"): one Python loop per particle, per known corner and per
observed corner, no numpy vectorization.

    for all NUMBEROFPARTICLES do
        Generate particle with random position and orientation
        Translate the global position of the (known) corners to the local coordinate frame
        Filter out the corners not within the LRF range of the particle
        Calculate probability by comparing the seen corners of the particle with PICO's
    end
    Weighting the probabilities of all the particles to sum up to one
    Resample the particles according to weight
    Calculate the average of the remaining particles

"The probability is then calculated by a function, that takes the inverse power of the calculated
difference between the values of the corners that are considered. These values are the x-location,
y-location, orientation and distance of the corner. A general probability is then created by
taking the product of these individual probabilities. When a convex and a concave corner are
compared, this general probability is multiplied by a small number. [...] For each corner that
PICO observes the highest probability is saved. The sum of these probabilities results in the
final probability for the particle."

The numbers and the documented recipes of this project (the term ``1 / (1 + (|d| / scale) ** p)``,
the match radius, the viewing cone, how random numbers are drawn) come from the docstrings of
``pico_stack.params`` and ``pico_stack.localization.filter``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_stack.params import CornerMatchParams, LocalizationParams


@dataclass(frozen=True)
class RefCorner:
    x: float
    y: float
    orientation: float
    convex: bool
    cone_a: tuple[float, float] = (0.0, 0.0)
    cone_b: tuple[float, float] = (0.0, 0.0)


def _term(diff: float, scale: float, power: float) -> float:
    return float(1.0 / (1.0 + (abs(diff) / scale) ** power))


def _wrap(a: float) -> float:
    return math.remainder(a, 2 * math.pi)


def expected_for_particle(
    particle: tuple[float, float, float],
    known: list[RefCorner],
    fov: tuple[float, float, float],
) -> list[tuple[float, float, float, float, bool]]:
    """The known corners in the particle's frame that it should see: (x, y, orientation,
    distance, convex)."""
    x, y, a = particle
    amin, amax, range_m = fov
    out = []
    for k in known:
        # translate the global position of the corner to the particle's frame
        lx = math.cos(a) * (k.x - x) + math.sin(a) * (k.y - y)
        ly = -math.sin(a) * (k.x - x) + math.cos(a) * (k.y - y)
        dist = math.hypot(lx, ly)
        # filter out the corners not within the LRF range and field of view
        if dist > range_m:
            continue
        bearing = math.atan2(ly, lx)
        if bearing < amin or bearing > amax:
            continue
        # and those the particle cannot see as a corner (outside the corner's viewing cone)
        vx, vy = x - k.x, y - k.y
        if k.cone_a[0] * vy - k.cone_a[1] * vx < 0 or vx * k.cone_b[1] - vy * k.cone_b[0] < 0:
            continue
        out.append((lx, ly, k.orientation - a, dist, k.convex))
    return out


def probability(
    particle: tuple[float, float, float],
    observed: list[RefCorner],
    known: list[RefCorner],
    fov: tuple[float, float, float],
    params: CornerMatchParams,
) -> float:
    """The particle's probability: the sum over observed corners of the best match."""
    expected = expected_for_particle(particle, known, fov)
    total = 0.0
    for o in observed:
        o_range = math.hypot(o.x, o.y)
        best = 0.0
        for ex, ey, eo, er, ec in expected:
            if math.hypot(ex - o.x, ey - o.y) > params.match_radius_m:
                continue
            p = (
                _term(ex - o.x, params.scale_xy_m, params.power)
                * _term(ey - o.y, params.scale_xy_m, params.power)
                * _term(_wrap(eo - o.orientation), params.scale_orientation_rad, params.power)
                * _term(er - o_range, params.scale_range_m, params.power)
            )
            if ec != o.convex:
                p *= params.type_mismatch_factor
            best = max(best, p)
        total += best
    return total


def sample_ellipse(
    center: tuple[float, float, float],
    axes: tuple[float, float, float],
    heading_half: float,
    n: int,
    rng: np.random.Generator,
) -> list[tuple[float, float, float]]:
    """``n`` particles in an ellipse (semi-axes ``major, minor`` along ``direction``): the draws
    are ``rng.random((n, 3))``, radius fraction ``sqrt(u0)``, angle ``2 pi u1``, heading
    ``center + half (2 u2 - 1)``."""
    major, minor, direction = axes
    u = rng.random((n, 3))
    out = []
    for i in range(n):
        r = math.sqrt(float(u[i, 0]))
        t = 2 * math.pi * float(u[i, 1])
        ex, ey = major * r * math.cos(t), minor * r * math.sin(t)
        px = center[0] + math.cos(direction) * ex - math.sin(direction) * ey
        py = center[1] + math.sin(direction) * ex + math.cos(direction) * ey
        out.append((px, py, center[2] + heading_half * (2 * float(u[i, 2]) - 1)))
    return out


def resample_once(weights: list[float], method: str, rng: np.random.Generator) -> list[int]:
    """Draw ``len(weights)`` indices: particle ``i`` for a uniform ``u`` in
    ``[cdf[i-1], cdf[i])``."""
    n = len(weights)
    cdf = []
    acc = 0.0
    for w in weights:
        acc += w
        cdf.append(acc)
    cdf[-1] = 1.0
    if method == "multinomial":
        us = [float(u) for u in rng.random(n)]
    else:  # systematic: one draw, evenly spaced
        u0 = float(rng.random())
        us = [(i + u0) / n for i in range(n)]
    out = []
    for u in us:
        i = 0
        while i < n - 1 and cdf[i] <= u:
            i += 1
        out.append(i)
    return out


def run(
    center: tuple[float, float, float],
    axes: tuple[float, float, float],
    heading_half: float,
    observed: list[RefCorner],
    known: list[RefCorner],
    fov: tuple[float, float, float],
    params: LocalizationParams,
    rng: np.random.Generator,
) -> tuple[list[tuple[float, float, float]], list[float], tuple[float, float, float]]:
    """One run: particles, normalised weights and the mean of the survivors."""
    particles = sample_ellipse(center, axes, heading_half, params.particles, rng)
    probs = [probability(p, observed, known, fov, params.match) for p in particles]
    total = sum(probs)
    weights = [p / total for p in probs] if total > 0 else [1 / len(probs)] * len(probs)
    survivors, w = particles, weights
    for _ in range(params.resample_passes):
        survivors = [survivors[i] for i in resample_once(w, params.resampling, rng)]
        # after resampling, each survivor's probability is the share of times it was chosen;
        # every copy carries one share
        w = [1 / len(survivors)] * len(survivors)
    mx = sum(p[0] for p in survivors) / len(survivors)
    my = sum(p[1] for p in survivors) / len(survivors)
    ma = math.atan2(sum(math.sin(p[2]) for p in survivors), sum(math.cos(p[2]) for p in survivors))
    return particles, weights, (mx, my, ma)
