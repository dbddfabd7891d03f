"""The world model: the local features of the newest scan plus the raw inputs of the tick."""

from __future__ import annotations

from pico_stack.world_model.model import WorldModel, debug_geometry, update_world_model

__all__ = ["WorldModel", "debug_geometry", "update_world_model"]
