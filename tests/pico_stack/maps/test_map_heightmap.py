"""Heightmap images as vector maps: axes and scale of the 2020 simulator
(emc_simulator@d25f16a src/heightmap.cpp), door regions, and floors drawn with OpenCV as PGM and
PNG files."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from pico_stack.errors import MapError
from pico_stack.maps import heightmap_from_image, parse_heightmap, read_heightmap
from pico_stack.maps.heightmap import HEIGHTMAP_RESOLUTION_M, pixel_to_world
from tests.pico_stack.maps.heightmap_support import HOSPITAL_SHAPE, hospital_image, write_image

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


def _world(px: float, py: float, shape: tuple[int, int]) -> tuple[float, float]:
    """The simulator's formula, written out: image up is +x, image left is +y, centred."""
    rows, cols = shape
    return (rows - py - 1) * RES - rows * RES / 2, -(px * RES - cols * RES / 2)


@pytest.mark.parametrize("suffix", [".pgm", ".png"])
def test_a_drawn_floor_with_grey_doors_reads_from_its_file(tmp_path: Path, suffix: str) -> None:
    path = write_image(tmp_path / f"floor{suffix}", hospital_image())
    m = read_heightmap(path)
    assert m.name == "floor"
    assert len(m.doors) == 2
    for door in m.doors:
        assert door.slide_sign == -1  # grey 127 < 128
        assert door.length_m == pytest.approx(40 * RES)
        assert door.thickness_m == pytest.approx(6 * RES)
        assert not door.initially_open
    by_heading = {d.heading_rad: d for d in m.doors}
    # taller than wide in the image (rows 100-139, columns 150-155): along world x
    np.testing.assert_allclose(by_heading[0.0].center, _world(152.5, 119.5, HOSPITAL_SHAPE))
    # wider than tall (rows 120-125, columns 250-289): along world y
    np.testing.assert_allclose(by_heading[math.pi / 2].center, _world(269.5, 122.5, HOSPITAL_SHAPE))
    # the walls stay inside the outer wall, drawn from pixel 8 to 391 and 8 to 231
    xmin, ymin, xmax, ymax = m.bounds()
    (x_lo, y_hi), (x_hi, y_lo) = _world(8, 231, HOSPITAL_SHAPE), _world(391, 8, HOSPITAL_SHAPE)
    assert (xmin, xmax) == pytest.approx((x_lo, x_hi))
    assert (ymin, ymax) == pytest.approx((y_lo, y_hi))
    lengths = np.hypot(*(m.wall_segments[:, 1] - m.wall_segments[:, 0]).T)
    assert lengths.min() > 0


def test_pgm_and_png_of_one_image_give_the_same_map(tmp_path: Path) -> None:
    image = hospital_image()
    a = read_heightmap(write_image(tmp_path / "a.pgm", image))
    b = read_heightmap(write_image(tmp_path / "a.png", image))
    assert np.array_equal(a.wall_segments, b.wall_segments)
    assert [d.center.tolist() for d in a.doors] == [d.center.tolist() for d in b.doors]


def test_a_floor_without_doors_has_open_doorways(tmp_path: Path) -> None:
    m = read_heightmap(write_image(tmp_path / "maze.pgm", hospital_image(doors=False)))
    assert m.doors == ()
    # The block of 30 x 20 px (columns 60-89, rows 60-79) is one closed outline of 4 walls.
    corners = {_world(px, py, HOSPITAL_SHAPE) for px in (60, 89) for py in (60, 79)}
    got = {(round(float(x), 9), round(float(y), 9)) for x, y in m.points}
    assert {(round(x, 9), round(y, 9)) for x, y in corners} <= got
