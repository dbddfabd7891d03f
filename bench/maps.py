"""Cost of validating map polygons: milliseconds per 1000-corner polygon.

Every reader of a map validates its cabinets, doors and start areas as simple polygons, and every
command on a log reads the map attached to it again, so a start area with many corners is paid
for by each ``pico info``, ``replay`` and ``golden check``. The pairwise test this replaced ran
in Python over all edge pairs (33-70 s per command for a 1000-corner start area); the swept,
vectorized :func:`pico_stack.geometry.polygon_self_intersection` must stay under the target.

Measures, on one core, the best of ``--repeats`` of: the self-intersection test alone on random
simple star-shaped polygons of 1000 corners, and reading a whole map whose start area has 1000
corners (JSON decode and every check). ``--check`` exits 1 when a figure misses its target
(50 ms for the test, 150 ms for the whole read).

    python bench/maps.py [--json] [--check] [--repeats 5]
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from functools import partial

import numpy as np
from _common import Target, finish, parser
from numpy.typing import NDArray

from pico_stack.geometry import polygon_self_intersection
from pico_stack.maps import parse_vector_map

CORNERS = 1000
#: The self-intersection test of one 1000-corner polygon.
TARGET_MS = 50.0
#: Reading the whole map (JSON decode, 1000 points and segments, ring order, the polygon test).
TARGET_READ_MS = 150.0


def star(corners: int, seed: int) -> NDArray[np.float64]:
    """A simple star-shaped polygon ``(corners, 2)``: sorted angles, radii 1-4 m."""
    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0.0, 2.0 * math.pi, corners))
    radius = rng.uniform(1.0, 4.0, corners)
    return np.stack([5 + radius * np.cos(angle), 5 + radius * np.sin(angle)], axis=1)


def map_text(polygon: NDArray[np.float64]) -> str:
    """Course JSON of a 10 m square room whose start area is ``polygon``."""
    room = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    points = room + [(float(x), float(y)) for x, y in polygon]
    k = polygon.shape[0]
    return json.dumps(
        {
            "points": [{"x": x, "y": y} for x, y in points],
            "walls": [[i, (i + 1) % 4] for i in range(4)],
            "start_area": [[[4 + i, 4 + (i + 1) % k] for i in range(k)]],
        }
    )


def best_ms(work: Callable[[], object], repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        work()
        best = min(best, (time.perf_counter() - t0) * 1000.0)
    return best


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--repeats", type=int, default=5)
    args = cli.parse_args()
    polygons = [star(CORNERS, seed) for seed in range(5)]
    assert all(polygon_self_intersection(p) is None for p in polygons)
    per_polygon = [best_ms(partial(polygon_self_intersection, p), args.repeats) for p in polygons]
    test_ms = float(np.median(per_polygon))
    text = map_text(polygons[0])
    read_ms = best_ms(lambda: parse_vector_map(text, "<bench>"), args.repeats)
    result = {
        "polygon_test_ms_per_1000_corners": round(test_ms, 2),
        "map_read_ms_1000_corner_start_area": round(read_ms, 2),
        "target_ms": TARGET_MS,
        "target_read_ms": TARGET_READ_MS,
        "corners": CORNERS,
    }

    def human() -> None:
        print(
            f"self-intersection test: {test_ms:.2f} ms per {CORNERS}-corner polygon "
            f"(target <= {TARGET_MS:g} ms)"
        )
        print(
            f"map with a {CORNERS}-corner start area: {read_ms:.2f} ms to read "
            f"(target <= {TARGET_READ_MS:g} ms)"
        )

    targets = [
        Target("polygon_test_ms_per_1000_corners", "<=", TARGET_MS),
        Target("map_read_ms_1000_corner_start_area", "<=", TARGET_READ_MS),
    ]
    return finish(args, result, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
