"""The known world: course vector maps, waypoint graphs, cabinets, scenarios and their readers."""

from __future__ import annotations

from pico_stack.maps.model import (
    Cabinet,
    Door,
    MissionKind,
    MovingObject,
    NoReturnMode,
    OdometryMode,
    Scenario,
    StaticObject,
    VectorMap,
    WaypointGraph,
)

__all__ = [
    "Cabinet",
    "Door",
    "MissionKind",
    "MovingObject",
    "NoReturnMode",
    "OdometryMode",
    "Scenario",
    "StaticObject",
    "VectorMap",
    "WaypointGraph",
]
