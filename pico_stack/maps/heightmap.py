"""Reader of the course simulator's heightmap images (PGM/PNG) as vector maps.

The convention is the 2020 simulator's (tue-robotics/emc_simulator@d25f16a ``src/heightmap.cpp``):

* **0.025 m per pixel**, the image centred on the world origin (where the robot starts, facing
  image-up): ``origin_x = -cols * res / 2``, ``origin_y = -rows * res / 2``;
* pixel ``(px, py)`` (column, row) maps to world ``x = (rows - py - 1) * res + origin_y`` (image up
  is +x) and ``y = -(px * res + origin_x)`` (image left is +y);
* 255 is free space; any other value is wall, except **doors**: 4-connected regions with
  ``50 < v < 205``. A door's length is the long side of its bounding box, its thickness the pixel
  count divided by that longest extent; it slides in the negative direction when ``v < 128``.

The result stays in that heightmap world frame (not the frame of a course JSON map). Walls are the
outlines of the wall pixels, traced with ``cv2.findContours`` (outer boundaries and holes) and
simplified with ``cv2.approxPolyDP`` at :data:`APPROX_TOLERANCE_PX`; a contour point is the
pixel's index mapped by the formula above, as the simulator does for its wall meshes. The
simulator converts door pixels with ``cols - px - 1`` instead of ``px`` (a 1-pixel offset fixed
upstream in 2023, commit 1bb2138); this reader uses the wall formula for doors too. Door boxes lie
along world x (heading 0) when taller than wide in the image and along world y (heading pi/2)
otherwise; ``slide_sign`` is relative to that heading. Single isolated wall pixels give no wall.

Size: at most :data:`MAX_HEIGHTMAP_PIXELS` (4096 × 4096) pixels. The width and height in a PNG,
PNM or BMP header are checked before the image is decoded, so a small file declaring a giant
image is refused without allocating it; an empty file or a 0 × 0 image is refused too.
"""

from __future__ import annotations

import math
import re
import struct
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pico_stack.errors import MapError
from pico_stack.maps._doc import PathLike, read_bytes
from pico_stack.maps.model import Door, VectorMap

__all__ = [
    "APPROX_TOLERANCE_PX",
    "HEIGHTMAP_RESOLUTION_M",
    "MAX_HEIGHTMAP_PIXELS",
    "heightmap_from_image",
    "image_size",
    "parse_heightmap",
    "pixel_to_world",
    "read_heightmap",
]

FloatArray = NDArray[np.float64]

#: Metres per pixel of the course heightmaps.
HEIGHTMAP_RESOLUTION_M = 0.025

#: Contour simplification tolerance in pixels (``approxPolyDP`` epsilon).
APPROX_TOLERANCE_PX = 1.0

#: The largest heightmap read, in pixels (4096 × 4096: a 102 m square at 0.025 m per pixel). A
#: PNG, PNM or BMP file declaring more is refused from its header, before it is decoded.
MAX_HEIGHTMAP_PIXELS = 4096 * 4096

_PNM_HEADER = re.compile(rb"P[1-6](?:\s|#[^\n]*\n)+(\d+)(?:\s|#[^\n]*\n)+(\d+)")

_DOOR_LOW, _DOOR_HIGH, _DOOR_NEGATIVE_BELOW = 50, 205, 128


def read_heightmap(path: PathLike) -> VectorMap:
    """Read a heightmap image file (PGM, PNG, anything OpenCV decodes) as a vector map."""
    return parse_heightmap(read_bytes(path), source=str(path))


def image_size(data: bytes) -> tuple[int, int] | None:
    """``(columns, rows)`` declared by the header of PNG, PNM (PGM, PPM, PBM) or BMP image bytes;
    ``None`` for other or truncated data."""
    if data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) >= 24 and data[12:16] == b"IHDR":
        cols, rows = struct.unpack(">II", data[16:24])
        return int(cols), int(rows)
    match = _PNM_HEADER.match(data[:1024])
    if match is not None:
        return int(match.group(1)), int(match.group(2))
    if data.startswith(b"BM") and len(data) >= 26:
        cols, rows = struct.unpack("<ii", data[18:26])
        return abs(int(cols)), abs(int(rows))
    return None


def _check_size(cols: int, rows: int, source: str) -> None:
    if cols == 0 or rows == 0:
        raise MapError(f"{source}: empty image ({cols} × {rows} pixels)")
    if cols * rows > MAX_HEIGHTMAP_PIXELS:
        raise MapError(
            f"{source}: {cols} × {rows} pixels is more than a heightmap may have "
            f"({MAX_HEIGHTMAP_PIXELS} pixels, e.g. 4096 × 4096)"
        )


def parse_heightmap(data: bytes, source: str = "<heightmap>") -> VectorMap:
    """Decode heightmap image bytes; ``source`` names them in errors. Images of more than
    :data:`MAX_HEIGHTMAP_PIXELS` pixels are refused (before decoding when the header says so)."""
    import cv2

    if not data:
        raise MapError(f"{source}: empty file (0 bytes)")
    declared = image_size(data)
    if declared is not None:
        _check_size(*declared, source)
    try:
        image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_GRAYSCALE)
    except cv2.error as err:
        raise MapError(f"{source}: not an image OpenCV can decode ({err.err or 'error'})") from err
    if image is None:
        raise MapError(f"{source}: not an image OpenCV can decode (expected PGM or PNG)")
    _check_size(int(image.shape[1]), int(image.shape[0]), source)
    name = Path(source).stem if not source.startswith("<") else "heightmap"
    return heightmap_from_image(np.asarray(image, dtype=np.uint8), name=name, source=source)


def pixel_to_world(
    px: NDArray[np.float64] | float, py: NDArray[np.float64] | float, shape: tuple[int, int]
) -> FloatArray:
    """World ``(..., 2)`` points in metres of pixel column ``px`` and row ``py`` of an image of
    ``shape = (rows, cols)`` (fractional pixels allowed)."""
    rows, cols = shape
    res = HEIGHTMAP_RESOLUTION_M
    origin_x, origin_y = -cols * res / 2, -rows * res / 2
    x = (rows - np.asarray(py, dtype=np.float64) - 1) * res + origin_y
    y = -(np.asarray(px, dtype=np.float64) * res + origin_x)
    return np.stack([x, y], axis=-1)


def heightmap_from_image(
    image: NDArray[np.uint8],
    name: str = "heightmap",
    source: str = "<heightmap>",
    approx_tolerance_px: float = APPROX_TOLERANCE_PX,
) -> VectorMap:
    """Vector map of a grey ``image (rows, cols)`` uint8 heightmap (see the module docstring)."""
    import cv2

    if image.ndim != 2 or image.dtype != np.uint8 or min(image.shape) == 0:
        raise MapError(f"{source}: expected a non-empty 8-bit grey image, got {image.shape}")
    shape = (int(image.shape[0]), int(image.shape[1]))
    door_mask = (image > _DOOR_LOW) & (image < _DOOR_HIGH)
    wall_mask = (image < 255) & ~door_mask

    doors = []
    n_labels, labels, stats, _ = cv2.connectedComponentsWithStats(
        door_mask.astype(np.uint8), connectivity=4
    )
    for label in range(1, int(n_labels)):
        x0, y0, w, h, count = (int(v) for v in stats[label])
        rows_idx, cols_idx = np.nonzero(labels[y0 : y0 + h, x0 : x0 + w] == label)
        value = int(image[y0 + rows_idx[0], x0 + cols_idx[0]])  # first pixel in raster order
        longest = max(w, h)
        center = pixel_to_world(x0 + (w - 1) / 2, y0 + (h - 1) / 2, shape)
        doors.append(
            Door(
                index=label - 1,
                center=center,
                heading_rad=0.0 if h > w else math.pi / 2,
                length_m=longest * HEIGHTMAP_RESOLUTION_M,
                thickness_m=count / longest * HEIGHTMAP_RESOLUTION_M,
                slide_sign=-1 if value < _DOOR_NEGATIVE_BELOW else 1,
            )
        )

    contours, _ = cv2.findContours(wall_mask.astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    points: list[FloatArray] = []
    walls: list[tuple[int, int]] = []
    for contour in contours:
        approx = np.asarray(
            cv2.approxPolyDP(contour, approx_tolerance_px, True), dtype=np.float64
        ).reshape(-1, 2)
        keep = np.ones(len(approx), dtype=bool)
        keep[1:] = np.any(approx[1:] != approx[:-1], axis=1)
        approx = approx[keep]
        if len(approx) > 2 and np.array_equal(approx[0], approx[-1]):
            approx = approx[:-1]
        k = len(approx)
        if k < 2:
            continue
        base = sum(len(p) for p in points)
        points.append(pixel_to_world(approx[:, 0], approx[:, 1], shape))
        if k == 2:
            walls.append((base, base + 1))
        else:
            walls.extend((base + m, base + (m + 1) % k) for m in range(k))
    if not walls:
        raise MapError(f"{source}: no wall pixels (every pixel is free or door)")
    return VectorMap(
        name=name,
        points=np.concatenate(points),
        walls=np.array(walls, dtype=np.int64),
        doors=tuple(doors),
        source=source,
    )
