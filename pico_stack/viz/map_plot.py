"""OpenCV preview of a vector map: walls, cabinets (front highlighted), doors, start areas, the
finish line, static and moving objects and the waypoint graph with its ids.

The map frame has x right and y up; the image has y down, so a map point ``(x, y)`` lands at
column ``(x - xmin) * s`` and row ``(ymax - y) * s`` (plus a margin) for ``s`` pixels per metre.
``cv2`` is imported inside the functions so that importing this module stays cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.maps.model import Scenario, VectorMap, WaypointGraph

__all__ = [
    "MAX_GRID_LINES",
    "MAX_IMAGE_SIDE_PX",
    "MapView",
    "grid_step_m",
    "render_map",
    "render_scenario",
]

#: The largest image side a preview may have, in pixels (8192² BGR is 192 MiB).
MAX_IMAGE_SIDE_PX = 8192

#: At most this many grid lines are drawn along each axis; the grid coarsens to 2, 5, 10, 20 … m.
MAX_GRID_LINES = 200

#: The smallest image side in pixels: a tiny ``px_per_m`` still gives a readable picture.
_MIN_SIDE_PX = 16

#: Pixel coordinates handed to OpenCV are clamped to this magnitude (int32 drawing arithmetic).
_MAX_PIXEL = 1 << 28

FloatArray = NDArray[np.float64]
Image = NDArray[np.uint8]
Color = tuple[int, int, int]

# BGR colours.
_WHITE: Color = (255, 255, 255)
_GRID: Color = (235, 235, 235)
_WALL: Color = (30, 30, 30)
_CABINET: Color = (140, 180, 210)
_CABINET_EDGE: Color = (40, 80, 120)
_FRONT: Color = (0, 0, 220)
_DOOR_CLOSED: Color = (0, 140, 255)
_DOOR_OPEN: Color = (120, 200, 255)
_START_AREA: Color = (200, 240, 200)
_START_EDGE: Color = (40, 150, 40)
_FINISH: Color = (200, 60, 0)
_LINK: Color = (230, 200, 150)
_WAYPOINT: Color = (150, 80, 0)
_CAB_WAYPOINT: Color = (0, 0, 200)
_STATIC: Color = (150, 150, 150)
_MOVING: Color = (180, 0, 180)
_TEXT: Color = (60, 60, 60)


@dataclass(frozen=True, slots=True)
class MapView:
    """The transform from map metres to image pixels: ``px_per_m`` and the map point drawn at the
    image's top-left corner ``(x_left, y_top)``; ``size = (width, height)`` in pixels."""

    px_per_m: float
    x_left: float
    y_top: float
    size: tuple[int, int]

    @classmethod
    def fit(
        cls,
        bounds: tuple[float, float, float, float],
        px_per_m: float = 80.0,
        margin_m: float = 0.5,
        max_side_px: int = 1600,
    ) -> MapView:
        """A view of ``bounds = (xmin, ymin, xmax, ymax)`` with ``margin_m`` around it, scaled
        down when the larger side would exceed ``max_side_px`` (at most
        :data:`MAX_IMAGE_SIDE_PX`) and up when it would be under 16 pixels. Raises
        ``ValueError`` for a scale or bounds that are not finite and positive."""
        if not (math.isfinite(px_per_m) and px_per_m > 0):
            raise ValueError(f"px_per_m must be finite and > 0, got {px_per_m!r}")
        if not all(math.isfinite(v) for v in (*bounds, margin_m)):
            raise ValueError(f"map bounds must be finite, got {bounds!r}")
        side = min(max_side_px, MAX_IMAGE_SIDE_PX)
        xmin, ymin, xmax, ymax = bounds
        w_m, h_m = xmax - xmin + 2 * margin_m, ymax - ymin + 2 * margin_m
        longest = max(w_m, h_m, 1e-9)
        scale = max(min(px_per_m, side / longest), min(_MIN_SIDE_PX, side) / longest)
        size = (
            min(max(math.ceil(w_m * scale), 1), side),
            min(max(math.ceil(h_m * scale), 1), side),
        )
        return cls(scale, xmin - margin_m, ymax + margin_m, size)

    def px(self, xy: FloatArray) -> NDArray[np.int32]:
        """Pixel coordinates ``(..., 2)`` (column, row) of map points ``(..., 2)``."""
        p = np.asarray(xy, dtype=np.float64)
        col = (p[..., 0] - self.x_left) * self.px_per_m
        row = (self.y_top - p[..., 1]) * self.px_per_m
        pixels = np.clip(np.rint(np.stack([col, row], axis=-1)), -_MAX_PIXEL, _MAX_PIXEL)
        return pixels.astype(np.int32)

    def pt(self, xy: FloatArray) -> tuple[int, int]:
        c, r = self.px(xy)
        return int(c), int(r)


def grid_step_m(width_m: float, height_m: float, px_per_m: float) -> float:
    """The grid spacing in metres: 1, 2 or 5 × 10ⁿ, at least 1 m, with at most
    :data:`MAX_GRID_LINES` lines along either side and lines at least 4 pixels apart."""
    need = max(1.0, max(width_m, height_m) / MAX_GRID_LINES, 4.0 / px_per_m)
    exponent = math.floor(math.log10(need))
    for mantissa in (1.0, 2.0, 5.0, 10.0):
        step = mantissa * 10.0**exponent
        if step >= need:
            return step
    return 10.0 ** (exponent + 1)


def _box(center: FloatArray, heading_rad: float, length_m: float, width_m: float) -> FloatArray:
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = np.array([-u[1], u[0]])
    hl, hw = length_m / 2, width_m / 2
    return np.array(
        [
            center - hl * u - hw * v,
            center + hl * u - hw * v,
            center + hl * u + hw * v,
            center - hl * u + hw * v,
        ]
    )


def render_map(
    vector_map: VectorMap,
    waypoints: WaypointGraph | None = None,
    scenario: Scenario | None = None,
    *,
    px_per_m: float = 80.0,
    margin_m: float = 0.5,
    max_side_px: int = 1600,
    show_ids: bool = True,
) -> Image:
    """A BGR image ``(H, W, 3)`` uint8 of ``vector_map`` with the optional waypoint graph and the
    scenario's start, finish line, objects and door states drawn on top."""
    import cv2

    view = MapView.fit(vector_map.bounds(), px_per_m, margin_m, max_side_px)
    width, height = view.size
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    s = view.px_per_m
    font = cv2.FONT_HERSHEY_SIMPLEX
    small = max(0.3, min(0.45, s / 200))
    # Anti-aliasing only for text: hard-edged lines keep the PNG previews small.
    aa = cv2.LINE_8
    aa_text = cv2.LINE_AA

    def text(label: str, xy: FloatArray, color: Color = _TEXT, scale: float = small) -> None:
        c, r = view.pt(xy)
        cv2.putText(img, label, (c + 3, r - 3), font, scale, color, 1, aa_text)

    def poly(points: FloatArray, fill: Color | None, edge: Color, thickness: int = 1) -> None:
        pts = view.px(points).reshape(-1, 1, 2)
        if fill is not None:
            cv2.fillPoly(img, [pts], fill, aa)
        cv2.polylines(img, [pts], True, edge, thickness, aa)

    def arrow(pose_xy: FloatArray, heading: float, length_m: float, color: Color) -> None:
        tip = pose_xy + length_m * np.array([math.cos(heading), math.sin(heading)])
        cv2.arrowedLine(img, view.pt(pose_xy), view.pt(tip), color, 2, aa, tipLength=0.3)

    # A grid of whole metres (coarser on large maps or small scales), anchored at multiples.
    x0, y1 = view.x_left, view.y_top
    x1, y0 = x0 + width / s, y1 - height / s
    step = grid_step_m(x1 - x0, y1 - y0, s)
    for k in range(math.ceil(x0 / step), math.floor(x1 / step) + 1):
        c = view.pt(np.array([k * step, 0.0]))[0]
        cv2.line(img, (c, 0), (c, height - 1), _GRID, 1)
    for k in range(math.ceil(y0 / step), math.floor(y1 / step) + 1):
        r = view.pt(np.array([0.0, k * step]))[1]
        cv2.line(img, (0, r), (width - 1, r), _GRID, 1)

    for area in vector_map.start_areas:
        poly(area, _START_AREA, _START_EDGE)
    if scenario is not None and scenario.start_region is not None:
        poly(scenario.start_region, _START_AREA, _START_EDGE)

    if waypoints is not None:
        for i, j in waypoints.links:
            a, b = waypoints.positions[i], waypoints.positions[j]
            cv2.line(img, view.pt(a), view.pt(b), _LINK, 1)

    for a, b in vector_map.wall_segments:
        cv2.line(img, view.pt(a), view.pt(b), _WALL, 2, aa)

    for cab in vector_map.cabinets:
        poly(cab.polygon, _CABINET, _CABINET_EDGE)
        front = cab.front
        cv2.line(img, view.pt(front[0]), view.pt(front[1]), _FRONT, 3, aa)
        text(f"C{cab.index}", cab.polygon.mean(axis=0) + np.array([-0.15, -0.05]), _FRONT)

    door_open = {d.index: d.initially_open for d in vector_map.doors}
    if scenario is not None:
        door_open.update(dict(scenario.door_open))
    for door in vector_map.doors:
        if door_open[door.index]:
            poly(door.polygon(), None, _DOOR_OPEN, 1)
        else:
            poly(door.polygon(), _DOOR_CLOSED, _DOOR_CLOSED, 1)
        text(f"D{door.index}", door.center, _DOOR_CLOSED)

    if waypoints is not None:
        cabinet_ids = {wp for wp, _ in waypoints.cabinet_waypoints}
        for k, xy in enumerate(waypoints.positions):
            color = _CAB_WAYPOINT if k in cabinet_ids else _WAYPOINT
            cv2.circle(img, view.pt(xy), 3, color, -1, aa)
            if show_ids:
                text(str(k), xy, color)
        for wp, heading in waypoints.cabinet_waypoints:
            arrow(waypoints.positions[wp], heading, 0.25, _CAB_WAYPOINT)

    if scenario is not None:
        if scenario.finish_line is not None:
            a, b = scenario.finish_line
            cv2.line(img, view.pt(a), view.pt(b), _FINISH, 3, aa)
            text("finish", b, _FINISH)
        for obj in scenario.static_objects:
            poly(_box(obj.center, obj.heading_rad, obj.length_m, obj.width_m), _STATIC, _WALL)
        for mov in scenario.moving_objects:
            start = np.array([mov.init_pose.x, mov.init_pose.y])
            end = np.array([mov.final_pose.x, mov.final_pose.y])
            poly(_box(start, mov.init_pose.a, mov.length_m, mov.width_m), None, _MOVING, 2)
            cv2.arrowedLine(img, view.pt(start), view.pt(end), _MOVING, 1, aa, tipLength=0.05)
        if scenario.start is not None:
            xy = np.array([scenario.start.x, scenario.start.y])
            cv2.circle(img, view.pt(xy), max(3, round(0.2 * s)), _START_EDGE, 2, aa)
            arrow(xy, scenario.start.a, 0.4, _START_EDGE)

    title = vector_map.name if scenario is None else f"{scenario.name} ({scenario.mission.value})"
    cv2.putText(img, title, (8, 20), font, 0.55, _TEXT, 1, aa_text)
    bar = round(step * s)  # scale bar of one grid step, bottom left
    cv2.line(img, (8, height - 10), (8 + bar, height - 10), _TEXT, 2)
    cv2.putText(img, f"{step:g} m", (12 + bar, height - 6), font, 0.4, _TEXT, 1, aa_text)
    return img


def render_scenario(
    scenario: Scenario,
    *,
    px_per_m: float = 80.0,
    margin_m: float = 0.5,
    max_side_px: int = 1600,
    show_ids: bool = True,
) -> Image:
    """:func:`render_map` of the scenario's map with its waypoint graph and scenario layers."""
    return render_map(
        scenario.map,
        scenario.waypoints,
        scenario,
        px_per_m=px_per_m,
        margin_m=margin_m,
        max_side_px=max_side_px,
        show_ids=show_ids,
    )
