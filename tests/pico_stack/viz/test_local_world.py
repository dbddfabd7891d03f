"""plotLocalWorld renders the local world model of a tick."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np

from pico_stack.frames import Tick
from pico_stack.params import PerceptionParams
from pico_stack.perception import perceive
from pico_stack.viz.local_world import plot_local_world, plotLocalWorld
from pico_stack.world_model import WorldModel, update_world_model
from tests.pico_stack.perception.scans import cast, room_with_exit


def _world() -> WorldModel:
    scan = cast(room_with_exit(0.6, 1.2), noise=0.01)
    return update_world_model(
        WorldModel(), Tick(0, 0, scan, None), perceive(scan, PerceptionParams())
    )


def test_renders_walls_corners_gap_and_robot() -> None:
    w = _world()
    img = plot_local_world(w, setpoint=(1.0, 0.5), size_px=400, px_per_m=60)
    assert isinstance(img, np.ndarray)
    assert img.shape == (400, 400, 3)
    assert img.dtype == np.uint8
    colours = {tuple(int(v) for v in p) for p in img.reshape(-1, 3)}
    assert (40, 40, 255) in colours  # the gap set-point
    assert (255, 255, 255) in colours  # walls
    assert (80, 220, 80) in colours  # a convex corner (the entrance)
    assert (255, 140, 40) in colours  # a concave corner (the room)
    assert (200, 200, 0) in colours  # PICO
    # the set-point is drawn where it is: robot +x up, +y left
    sx, sy = w.gaps[0].setpoint
    col, row = round(200 - sy * 60), round(200 - sx * 60)
    assert tuple(int(v) for v in img[row, col]) == (40, 40, 255)


def test_png_bytes_round_trip() -> None:
    data = plotLocalWorld(_world(), png=True)
    assert isinstance(data, bytes)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert decoded is not None
    assert decoded.shape == (500, 500, 3)


def test_empty_world_renders() -> None:
    img = plot_local_world(WorldModel())
    assert isinstance(img, np.ndarray)
    assert img.shape == (500, 500, 3)


def test_module_does_not_import_cv2_at_import_time() -> None:
    code = "import sys, pico_stack.viz.local_world; print('cv2' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
