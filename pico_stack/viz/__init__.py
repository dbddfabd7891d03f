"""OpenCV plots of maps and world models. ``cv2`` is imported inside the plotting functions, never
at import time, so importing this package is cheap."""

from __future__ import annotations

from pico_stack.viz.map_plot import MapView, render_map, render_scenario

__all__ = ["MapView", "render_map", "render_scenario"]
