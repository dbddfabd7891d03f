"""The OpenCV map preview draws what the map holds, deterministically, and the viz package does
not import cv2 until a plot is drawn."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pico_stack.maps import read_scenario
from pico_stack.viz import MapView, render_map, render_scenario
from pico_stack.viz.map_plot import MAX_GRID_LINES, MAX_IMAGE_SIDE_PX, grid_step_m

MAPS = Path(__file__).resolve().parents[3] / "maps"


def test_importing_viz_does_not_import_cv2() -> None:
    code = "import sys, pico_stack.viz, pico_stack.maps; print('cv2' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_hospital_preview_shows_walls_cabinet_fronts_and_closed_doors() -> None:
    scenario = read_scenario(MAPS / "hospital2020.scenario.json")
    img = render_scenario(scenario, px_per_m=50)
    view = MapView.fit(scenario.map.bounds(), 50)
    assert img.shape == (view.size[1], view.size[0], 3)
    assert img.dtype == np.uint8
    # A wall point is drawn dark.
    c, r = view.pt(scenario.map.wall_segments[0].mean(axis=0))
    assert img[r, c].max() < 100
    # Cabinet 0's front is drawn red (BGR: high red, low blue/green).
    c, r = view.pt(scenario.map.cabinets[0].front.mean(axis=0))
    b, g, red = (int(v) for v in img[r, c])
    assert red > 180
    assert max(b, g) < 60
    # Door 0 is closed in this scenario: filled orange at its centre.
    closed = dict(scenario.door_open)
    door = scenario.map.doors[0]
    assert closed[0] is False
    c, r = view.pt(door.center)
    assert tuple(int(v) for v in img[r, c]) == (0, 140, 255)
    # Door 2 is open: its centre stays background-coloured (not filled).
    c, r = view.pt(scenario.map.doors[2].center)
    assert tuple(int(v) for v in img[r, c]) != (0, 140, 255)


def test_rendering_is_deterministic_and_capped() -> None:
    scenario = read_scenario(MAPS / "escape_corner.scenario.json")
    a = render_scenario(scenario)
    b = render_map(scenario.map, scenario.waypoints, scenario)
    assert np.array_equal(a, b)
    small = render_map(scenario.map, max_side_px=200)
    assert max(small.shape[:2]) <= 200


def test_the_grid_coarsens_to_a_bounded_number_of_lines() -> None:
    assert grid_step_m(10.0, 8.0, 80.0) == 1.0
    for width_m, px_per_m in [(2e6, 1e-3), (1e308, 1.0), (450.0, 80.0), (10.0, 1e-9)]:
        step = grid_step_m(width_m, 1.0, px_per_m)
        assert width_m / step <= MAX_GRID_LINES
        assert step * px_per_m >= 4.0 or step >= width_m / MAX_GRID_LINES
        mantissa = step / 10 ** np.floor(np.log10(step))
        assert round(mantissa, 9) in (1.0, 2.0, 5.0)


def test_the_view_is_bounded_whatever_the_scale() -> None:
    bounds = (0.0, 0.0, 6.0, 4.0)
    assert MapView.fit(bounds, 1e300, max_side_px=10**9).size[0] == MAX_IMAGE_SIDE_PX
    tiny = MapView.fit(bounds, 1e-9)
    assert max(tiny.size) == 16
    for bad in (float("nan"), float("inf"), 0.0, -1.0):
        with pytest.raises(ValueError, match="px_per_m"):
            MapView.fit(bounds, bad)
    far = MapView.fit((-1e6, -1e6, 1e6, 1e6), 80.0)
    assert far.size == (1600, 1600)
    assert np.abs(far.px(np.array([[1e300, -1e300]]))).max() <= 2**28
