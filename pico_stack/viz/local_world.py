"""``plotLocalWorld``: the local world model of one tick drawn with OpenCV, robot-centred.

The debugging plot of the group 6, Mobile Robot Control 2020 wiki: the local walls, the edges
(corners) told apart as convex or concave, the gaps with their set-point (the bright red circle of
the wiki) and PICO's safe space around its footprint. The robot sits in the middle facing up
(robot +x is image up, robot +y image left), as in the 2020 simulator's viewer
(tue-robotics/emc_simulator@d25f16a ``src/visualization.cpp``). ``cv2`` is imported inside the
function, so importing this module is cheap.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pico_stack.control.motion import FOOTPRINT_HALF_LENGTH_M, FOOTPRINT_HALF_WIDTH_M
from pico_stack.perception.features import Vec2
from pico_stack.world_model.model import WorldModel

__all__ = ["plotLocalWorld", "plot_local_world"]

Image = NDArray[np.uint8]

# BGR colours.
_BACKGROUND = (30, 30, 30)
_POINTS = (110, 110, 110)
_WALL = (255, 255, 255)
_EXIT_WALL = (0, 200, 255)
_CONVEX = (80, 220, 80)
_CONCAVE = (255, 140, 40)
_GAP = (0, 0, 200)
_SETPOINT = (40, 40, 255)
_TARGET = (255, 0, 255)
_ROBOT = (200, 200, 0)
_SAFE = (90, 90, 0)


def plot_local_world(
    world: WorldModel,
    *,
    setpoint: Vec2 | None = None,
    size_px: int = 500,
    px_per_m: float = 50.0,
    safe_space_m: float = 0.1,
    png: bool = False,
) -> Image | bytes:
    """Render ``world`` as a BGR image ``(size_px, size_px, 3)`` uint8, or PNG bytes with
    ``png``. ``setpoint`` (robot frame, m) is the current control target, drawn in magenta;
    ``safe_space_m`` the margin drawn around the 2020 footprint (0.16 × 0.36 m)."""
    import cv2

    img = np.zeros((size_px, size_px, 3), dtype=np.uint8)
    img[:] = _BACKGROUND
    c = size_px / 2.0

    def px(p: Vec2) -> tuple[int, int]:
        # robot x forward -> image up, robot y left -> image left
        return (round(c - p[1] * px_per_m), round(c - p[0] * px_per_m))

    if world.points is not None:
        for x, y in zip(world.points.x.tolist(), world.points.y.tolist(), strict=True):
            cv2.circle(img, px((x, y)), 1, _POINTS, -1)
    exits = set(world.exit_walls)
    for seg in world.segments:
        colour = _EXIT_WALL if seg in exits else _WALL
        cv2.line(img, px(seg.begin), px(seg.end), colour, 2, cv2.LINE_AA)
    for corner in world.corners:
        cv2.circle(img, px(corner.point), 5, _CONVEX if corner.convex else _CONCAVE, 2)
    for gap in world.gaps:
        cv2.line(img, px(gap.coords[0]), px(gap.coords[1]), _GAP, 1, cv2.LINE_AA)
        for mc in gap.margin_coords:
            cv2.circle(img, px(mc), 3, _GAP, -1)
        cv2.circle(img, px(gap.setpoint), 6, _SETPOINT, -1)
    if setpoint is not None:
        cv2.drawMarker(img, px(setpoint), _TARGET, cv2.MARKER_CROSS, 12, 2)
    hl, hw = FOOTPRINT_HALF_LENGTH_M, FOOTPRINT_HALF_WIDTH_M
    m = safe_space_m
    cv2.rectangle(img, px((hl + m, hw + m)), px((-hl - m, -hw - m)), _SAFE, 1)
    cv2.rectangle(img, px((hl, hw)), px((-hl, -hw)), _ROBOT, -1)
    cv2.arrowedLine(img, px((0.0, 0.0)), px((0.35, 0.0)), _ROBOT, 2, tipLength=0.3)
    if png:
        ok, buf = cv2.imencode(".png", img)
        if not ok:  # pragma: no cover - encoding a valid uint8 image does not fail
            raise RuntimeError("PNG encoding failed")
        return bytes(buf.tobytes())
    return img


#: The seed's name for :func:`plot_local_world`.
plotLocalWorld = plot_local_world  # noqa: N816 - the name the group 6 wiki uses
