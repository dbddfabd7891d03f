"""The known world: course vector maps, waypoint graphs, cabinets, scenarios and their readers."""

from __future__ import annotations

from pico_stack.maps.files import MapFile, read_any, read_map, read_scenario
from pico_stack.maps.heightmap import heightmap_from_image, parse_heightmap, read_heightmap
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
from pico_stack.maps.scenario_json import scenario_from_dict, scenario_to_dict, scenario_to_json
from pico_stack.maps.vector_json import (
    parse_vector_map,
    read_vector_map,
    vector_map_from_dict,
    vector_map_to_dict,
    vector_map_to_json,
)
from pico_stack.maps.waypoints_json import (
    parse_waypoints,
    read_waypoints,
    waypoints_from_dict,
    waypoints_to_dict,
    waypoints_to_json,
)

__all__ = [
    "Cabinet",
    "Door",
    "MapFile",
    "MissionKind",
    "MovingObject",
    "NoReturnMode",
    "OdometryMode",
    "Scenario",
    "StaticObject",
    "VectorMap",
    "WaypointGraph",
    "heightmap_from_image",
    "parse_heightmap",
    "parse_vector_map",
    "parse_waypoints",
    "read_any",
    "read_heightmap",
    "read_map",
    "read_scenario",
    "read_vector_map",
    "read_waypoints",
    "scenario_from_dict",
    "scenario_to_dict",
    "scenario_to_json",
    "vector_map_from_dict",
    "vector_map_to_dict",
    "vector_map_to_json",
    "waypoints_from_dict",
    "waypoints_to_dict",
    "waypoints_to_json",
]
