"""Heightmap images as vector maps: axes and scale of the 2020 simulator
(emc_simulator@d25f16a src/heightmap.cpp), door regions, and the real heightmaps in maps/."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from pico_stack.errors import MapError
from pico_stack.maps import heightmap_from_image, parse_heightmap, read_heightmap
from pico_stack.maps.heightmap import HEIGHTMAP_RESOLUTION_M, pixel_to_world

HEIGHTMAPS = Path(__file__).resolve().parents[3] / "maps" / "heightmaps"
RES = HEIGHTMAP_RESOLUTION_M


def small_image() -> np.ndarray:
    """40 rows × 60 columns: a 10 × 3 px wall block, a horizontal door (v = 100) and a vertical
    door (v = 150)."""
    img = np.full((40, 60), 255, dtype=np.uint8)
    img[10:20, 5:8] = 0
    img[30:32, 20:40] = 100
    img[2:10, 50:52] = 150
    return img


def test_axes_image_up_is_plus_x_and_image_left_is_plus_y() -> None:
    shape = (40, 60)
    up, down = pixel_to_world(30, 0, shape), pixel_to_world(30, 39, shape)
    left, right = pixel_to_world(0, 20, shape), pixel_to_world(59, 20, shape)
    assert up[0] > down[0]
    assert up[1] == down[1]
    assert left[1] > right[1]
    assert left[0] == right[0]
    assert up[0] - down[0] == pytest.approx(39 * RES)
    # Centred: the image centre is the world origin (to within the 1-pixel index convention).
    np.testing.assert_allclose(pixel_to_world(30, 19, shape), [0.0, 0.0], atol=1e-12)


def test_wall_block_corners_land_where_the_formula_says() -> None:
    m = heightmap_from_image(small_image())
    # x = (rows - py - 1) * res - rows * res / 2;  y = -(px * res - cols * res / 2)
    expected = {(0.225, 0.625), (0.225, 0.575), (0.0, 0.575), (0.0, 0.625)}
    got = {(round(float(x), 9), round(float(y), 9)) for x, y in m.points}
    assert got == expected
    assert m.walls.shape == (4, 2)


def test_door_regions_become_door_boxes() -> None:
    m = heightmap_from_image(small_image())
    assert len(m.doors) == 2
    by_heading = {d.heading_rad: d for d in m.doors}
    horizontal, vertical = by_heading[math.pi / 2], by_heading[0.0]
    assert horizontal.length_m == pytest.approx(20 * RES)
    assert horizontal.thickness_m == pytest.approx(40 / 20 * RES)
    assert horizontal.slide_sign == -1  # v = 100 < 128
    np.testing.assert_allclose(horizontal.center, [-0.2875, 0.0125])
    assert vertical.length_m == pytest.approx(8 * RES)
    assert vertical.thickness_m == pytest.approx(16 / 8 * RES)
    assert vertical.slide_sign == 1  # v = 150
    assert not any(d.initially_open for d in m.doors)


@pytest.mark.parametrize(
    ("value", "is_door"),
    [(40, False), (50, False), (51, True), (127, True), (204, True), (205, False), (254, False)],
)
def test_door_value_band(value: int, is_door: bool) -> None:
    img = np.full((20, 20), 255, dtype=np.uint8)
    img[0:4, :] = 0
    img[8:12, 5:15] = value
    m = heightmap_from_image(img)
    assert len(m.doors) == int(is_door)
    assert m.walls.shape[0] == (4 if is_door else 8)


def test_encoded_image_reads_like_the_array() -> None:
    ok, png = cv2.imencode(".png", small_image())
    assert ok
    a = parse_heightmap(png.tobytes(), source="small.png")
    b = heightmap_from_image(small_image())
    assert np.array_equal(a.wall_segments, b.wall_segments)
    assert a.name == "small"


def test_an_empty_heightmap_is_an_error() -> None:
    with pytest.raises(MapError, match=r"x\.png: no wall pixels"):
        heightmap_from_image(np.full((10, 10), 255, dtype=np.uint8), source="x.png")


def test_the_2022_heightmap_has_four_doors() -> None:
    path = HEIGHTMAPS / "emc_simulator_2022.pgm"
    m = read_heightmap(path)
    assert len(m.doors) == 4
    for door in m.doors:
        assert door.slide_sign == -1  # its doors are grey 127
        assert 0.9 <= door.length_m <= 1.5
        assert 0.15 <= door.thickness_m <= 0.2
    rows, cols = 569, 1100
    xmin, ymin, xmax, ymax = m.bounds()
    assert -rows * RES / 2 <= xmin < xmax <= rows * RES / 2
    assert -cols * RES / 2 <= ymin < ymax <= cols * RES / 2


@pytest.mark.parametrize(
    ("name", "shape"),
    [
        ("hospital2019_hosp.png", (384, 481)),
        ("hospital2019_hospobst1.png", (384, 481)),
        ("emc_simulator_2020_maze.pgm", (339, 336)),
    ],
)
def test_the_real_heightmaps_load_inside_their_image(name: str, shape: tuple[int, int]) -> None:
    m = read_heightmap(HEIGHTMAPS / name)
    assert m.doors == ()
    assert m.walls.shape[0] > 10
    rows, cols = shape
    xmin, ymin, xmax, ymax = m.bounds()
    assert -rows * RES / 2 <= xmin < xmax <= rows * RES / 2
    assert -cols * RES / 2 <= ymin < ymax <= cols * RES / 2
    lengths = np.hypot(*(m.wall_segments[:, 1] - m.wall_segments[:, 0]).T)
    assert lengths.min() > 0
