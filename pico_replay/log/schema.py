"""The topics, message types and frames of a pico log, and the typestore that (de)serializes them.

A pico log is an MCAP file with the ``ros2`` profile: every message is CDR-encoded and its channel
carries a ``ros2msg`` schema, as rosbag2 writes them (rosbag2 ``rosbag2_storage_mcap``; the MCAP
"ros2" profile, https://mcap.dev/spec/registry#ros2). Standard types come from the rosbags
``ROS2_HUMBLE`` typestore; our own types (``pico_msgs/msg/*``) are ``.msg`` text files shipped next
to this module, registered with :func:`rosbags.typesys.get_types_from_msg` and embedded in the file
in full (dependencies included), so any ROS 2 reader (rosbags ``AnyReader``, ``mcap_ros2``,
Foxglove) decodes them without this package.

Frames follow the 2020 simulator (``emc_simulator`` finalchallenge2020 ``src/main.cpp``): scans in
``"/pico/laser"``, odometry in ``"odomframe"``.
"""

from __future__ import annotations

import functools
from importlib import resources
from types import MappingProxyType
from typing import Any, Final

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

__all__ = [
    "CMD_VEL",
    "DEBUG",
    "EVENTS",
    "FSM",
    "GROUND_TRUTH",
    "LASER",
    "LASER_FRAME",
    "LINKS",
    "ODOM",
    "ODOM_FRAME",
    "OPEN_DOOR",
    "OWN_TYPES",
    "POSE",
    "REQUIRED_TOPICS",
    "SPEAK",
    "TICK",
    "TIMING",
    "TOPIC_TYPES",
    "msgdef",
    "typestore",
]

TICK: Final = "/pico/tick"
LASER: Final = "/pico/laser"
ODOM: Final = "/pico/odom"
CMD_VEL: Final = "/pico/cmd_vel"
SPEAK: Final = "/pico/speak"
OPEN_DOOR: Final = "/pico/open_door"
POSE: Final = "/stack/pose"
FSM: Final = "/stack/fsm"
LINKS: Final = "/stack/links"
DEBUG: Final = "/stack/debug/geometry"
GROUND_TRUTH: Final = "/sim/ground_truth"
EVENTS: Final = "/sim/events"
TIMING: Final = "/stack/timing"

LASER_FRAME: Final = "/pico/laser"
ODOM_FRAME: Final = "odomframe"

#: Topic -> message type, in the order a tick's messages are written (and channels registered).
TOPIC_TYPES: Final = MappingProxyType(
    {
        TICK: "pico_msgs/msg/Tick",
        LASER: "sensor_msgs/msg/LaserScan",
        ODOM: "nav_msgs/msg/Odometry",
        CMD_VEL: "geometry_msgs/msg/Twist",
        SPEAK: "std_msgs/msg/String",
        OPEN_DOOR: "std_msgs/msg/Empty",
        POSE: "geometry_msgs/msg/PoseWithCovarianceStamped",
        FSM: "pico_msgs/msg/FsmState",
        LINKS: "pico_msgs/msg/LinkCosts",
        DEBUG: "pico_msgs/msg/DebugGeometry",
        GROUND_TRUTH: "geometry_msgs/msg/PoseStamped",
        EVENTS: "pico_msgs/msg/SimEvent",
        TIMING: "pico_msgs/msg/StackTiming",
    }
)

#: Topics every pico log has (one message per tick each).
REQUIRED_TOPICS: Final = (TICK, CMD_VEL)

#: Our own message types, in dependency order (they only depend on builtin_interfaces).
OWN_TYPES: Final = (
    "pico_msgs/msg/Tick",
    "pico_msgs/msg/FsmState",
    "pico_msgs/msg/LinkCosts",
    "pico_msgs/msg/DebugGeometry",
    "pico_msgs/msg/SimEvent",
    "pico_msgs/msg/StackTiming",
)


def _own_msg_text(msgtype: str) -> str:
    package, _, name = msgtype.split("/")
    path = resources.files(__package__).joinpath(package).joinpath("msg").joinpath(f"{name}.msg")
    return path.read_text(encoding="utf-8")


@functools.cache
def typestore() -> Any:
    """The ROS 2 Humble typestore with ``pico_msgs`` registered (built once, then shared)."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    for msgtype in OWN_TYPES:
        store.register(get_types_from_msg(_own_msg_text(msgtype), msgtype))
    return store


@functools.cache
def msgdef(msgtype: str) -> str:
    """The full ``ros2msg`` text of ``msgtype`` (dependencies appended), as rosbag2 embeds it."""
    text: str = typestore().generate_msgdef(msgtype, ros_version=2)[0]
    if msgtype in OWN_TYPES:
        # generate_msgdef drops comments; embed our documented text and keep its dependencies.
        _, sep, dependencies = text.partition("=" * 80)
        text = _own_msg_text(msgtype).rstrip("\n") + "\n" + sep + dependencies
    return text
