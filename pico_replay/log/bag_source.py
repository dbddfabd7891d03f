"""What a foreign recording is, and which of its topics an import reads.

``bag_kind`` tells a ROS 1 bag, a ROS 2 bag directory, a bare MCAP or a bare rosbag2 sqlite3
file apart by what is on disk (a directory with ``metadata.yaml``, a file's magic bytes), not by
its name: ``rosbags`` picks its reader from the suffix, so a ROS 2 directory named ``x.bag`` or
an MCAP file without ``.mcap`` would otherwise be opened with the wrong reader.

``choose_topics`` finds the laser, odometry and command topics of a bag from the topics' types:
the one topic of a type, or among several the conventional name (``/scan``, ``/odom``,
``/cmd_vel`` or ours). Odometry falls back to the ``odom`` → ``base_link`` / ``base_footprint``
transform on ``/tf`` (tf2_msgs/TFMessage, or ROS 1's tf/tfMessage); without odometry or
commands the import goes on with a warning. Every problem of the choice is reported at once, in
one line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any, Final

from pico_replay.errors import BagTopicError, LogError
from pico_replay.log import schema

__all__ = [
    "CMD_TYPES",
    "LASER_TYPES",
    "ODOM_TYPES",
    "TF_TYPES",
    "BagKind",
    "Choice",
    "Topics",
    "bag_kind",
    "choose_topics",
    "topic_table",
]

LASER_TYPES: Final = ("sensor_msgs/msg/LaserScan",)
ODOM_TYPES: Final = ("nav_msgs/msg/Odometry",)
TF_TYPES: Final = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
CMD_TYPES: Final = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")

#: Frames of the transform that is odometry on /tf (REP 105: odom -> base_link, or the
#: base_footprint of robots that have one).
ODOM_FRAME: Final = "odom"
BASE_FRAMES: Final = ("base_link", "base_footprint")

_ROS1_MAGIC: Final = b"#ROSBAG V2.0\n"
_MCAP_MAGIC: Final = b"\x89MCAP0\r\n"
_SQLITE_MAGIC: Final = b"SQLite format 3\x00"


class BagKind(StrEnum):
    """The kinds of recording ``rosbags`` reads; the value is the suffix its reader expects."""

    ros1 = ".bag"
    ros2 = ""  # a directory with metadata.yaml
    mcap = ".mcap"
    sqlite3 = ".db3"


def bag_kind(path: Path) -> BagKind:
    """The kind of recording at ``path``, from what is on disk.

    Raises :class:`LogError` (one line, naming the file) for anything else: a missing path, a
    folder without ``metadata.yaml``, an empty file, a ROS bag of another version than 2.0, or a
    file of another format.
    """
    if not path.exists():
        raise LogError(f"{path}: no such file or directory")
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return BagKind.ros2
        storage = sorted(p.name for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
        if storage:
            raise LogError(
                f"{path}: bag directory has no metadata.yaml (it holds {', '.join(storage)}; "
                "`ros2 bag reindex` can rebuild it)"
            )
        raise LogError(f"{path}: a folder that is not a ROS 2 bag directory (no metadata.yaml)")
    try:
        with path.open("rb") as f:
            head = f.read(16)
    except OSError as err:
        raise LogError(f"{path}: cannot read: {err.strerror or err}") from err
    if not head:
        raise LogError(f"{path}: empty file (0 bytes), not a bag")
    if head.startswith(_ROS1_MAGIC):
        return BagKind.ros1
    if head.startswith(_MCAP_MAGIC):
        return BagKind.mcap
    if head.startswith(_SQLITE_MAGIC):
        return BagKind.sqlite3
    if head.startswith((b"#ROSBAG V", b"#ROSRECORD V")):
        version = head.split(b"V", 1)[1].split(b"\n", 1)[0].decode("ascii", "replace")
        raise LogError(f"{path}: ROS bag format V{version} is not supported (only V2.0)")
    raise LogError(f"{path}: not a ROS 1 bag, ROS 2 bag directory or MCAP file")


@dataclass(frozen=True, slots=True)
class Choice:
    """The topic one role is read from (``None``: the bag has none), and how it was found."""

    topic: str | None
    msgtype: str | None
    count: int
    how: str  # "given", "only one of its type", "conventional name", "tf", "none"


@dataclass(frozen=True, slots=True)
class Topics:
    """The chosen laser, odometry and command topics, and warnings about the choice."""

    laser: Choice
    odom: Choice
    cmd: Choice
    warnings: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class _Role:
    name: str
    option: str
    types: tuple[str, ...]
    conventional: tuple[str, ...]


_LASER: Final = _Role("laser", "--laser-topic", LASER_TYPES, ("/scan", schema.LASER))
_ODOM: Final = _Role("odometry", "--odom-topic", ODOM_TYPES, ("/odom", schema.ODOM))
_CMD: Final = _Role("command", "--cmd-topic", CMD_TYPES, ("/cmd_vel", schema.CMD_VEL))


def _listing(topics: Mapping[str, tuple[str, int]], names: Sequence[str] | None = None) -> str:
    chosen = sorted(topics) if names is None else sorted(names)
    return ", ".join(f"{t} ({topics[t][0]}, {topics[t][1]} msgs)" for t in chosen) or "none"


class _Chooser:
    """Collects the problems of all roles, so that one error names them all."""

    def __init__(self, topics: Mapping[str, tuple[str, int]]) -> None:
        self.topics = topics
        self.usage: list[str] = []  # the options given (or missing) are wrong: exit 2
        self.missing: list[str] = []  # the bag lacks what an import needs: exit 3
        self.warnings: list[str] = []

    def given(self, role: _Role, topic: str, extra_types: tuple[str, ...] = ()) -> Choice:
        types = role.types + extra_types
        if topic not in self.topics:
            candidates = [t for t, (m, _) in self.topics.items() if m in types]
            self.usage.append(
                f"no topic {topic} ({role.option}); {role.name} topics: "
                f"{_listing(self.topics, candidates)}"
            )
            return Choice(None, None, 0, "none")
        msgtype, count = self.topics[topic]
        if msgtype not in types:
            self.usage.append(
                f"{role.option} {topic} has type {msgtype}, expected {' or '.join(types)}"
            )
            return Choice(None, None, 0, "none")
        return Choice(topic, msgtype, count, "given")

    def by_type(self, role: _Role) -> Choice | None:
        """The one topic of the role's types, or the conventional one among several;
        ``None`` when the bag has none (an ambiguity is recorded as a usage problem)."""
        candidates = sorted(t for t, (m, _) in self.topics.items() if m in role.types)
        if not candidates:
            return None
        pool = [t for t in candidates if self.topics[t][1] > 0] or candidates
        how = "only one of its type"
        if len(pool) > 1:
            conventional = [t for t in pool if t in role.conventional]
            if len(conventional) != 1:
                self.usage.append(
                    f"{len(candidates)} {role.name} topics: {_listing(self.topics, candidates)}; "
                    f"choose one with {role.option}"
                )
                return Choice(None, None, 0, "none")
            others = [t for t in candidates if t != conventional[0]]
            self.warnings.append(
                f"{role.name} topic {conventional[0]} chosen by its name; also "
                f"{', '.join(others)} ({role.option} picks another)"
            )
            pool, how = conventional, "conventional name"
        topic = pool[0]
        return Choice(topic, self.topics[topic][0], self.topics[topic][1], how)


def choose_topics(
    topics: Mapping[str, tuple[str, int]],
    source: Path,
    *,
    laser: str | None,
    odom: str | None,
    cmd: str | None,
) -> Topics:
    """Choose the topics of an import from ``topics`` (name → (type, message count)).

    A topic given by name must exist with a fitting type; ``odom`` may name a tf topic. Raises
    :class:`BagTopicError` (exit 2) when a given topic is wrong or a role is ambiguous, and
    :class:`LogError` (exit 3) when the bag has no (or an empty) laser topic; either names
    every problem in one line.
    """
    c = _Chooser(topics)
    laser_choice = c.given(_LASER, laser) if laser is not None else c.by_type(_LASER)
    if laser_choice is None:
        c.missing.append(f"no laser topic (sensor_msgs/msg/LaserScan); topics: {_listing(topics)}")
        laser_choice = Choice(None, None, 0, "none")
    elif laser_choice.topic is not None and laser_choice.count == 0:
        c.missing.append(f"laser topic {laser_choice.topic} has no messages")

    if odom is not None:
        odom_choice = c.given(_ODOM, odom, TF_TYPES)
        if odom_choice.msgtype in TF_TYPES:
            odom_choice = Choice(odom_choice.topic, odom_choice.msgtype, odom_choice.count, "tf")
    else:
        found = c.by_type(_ODOM)
        if found is None:
            found = _tf_choice(topics, c.warnings)
        odom_choice = found

    cmd_choice = c.given(_CMD, cmd) if cmd is not None else c.by_type(_CMD)
    if cmd_choice is None:
        wrong = sorted(t for t in topics if t.rsplit("/", 1)[-1] == "cmd_vel")
        what = (
            f"{', '.join(f'{t} has type {topics[t][0]}' for t in wrong)}, not a Twist"
            if wrong
            else "no command topic (geometry_msgs/msg/Twist or TwistStamped)"
        )
        c.warnings.append(f"{what}: the ticks' commands are zero")
        cmd_choice = Choice(None, None, 0, "none")

    if c.usage or c.missing:
        text = "; ".join([*c.missing, *c.usage])
        if c.missing:
            raise LogError(f"{source}: {text}")
        raise BagTopicError(f"{source}: {text}")
    return Topics(laser_choice, odom_choice, cmd_choice, tuple(c.warnings))


def _tf_choice(topics: Mapping[str, tuple[str, int]], warnings: list[str]) -> Choice:
    tf = sorted(t for t, (m, n) in topics.items() if m in TF_TYPES and n > 0)
    tf = [t for t in tf if t.rsplit("/", 1)[-1] == "tf"] or tf  # /tf before /tf_static
    if not tf:
        warnings.append(
            "no odometry topic (nav_msgs/msg/Odometry) and no /tf: the ticks have no odometry"
        )
        return Choice(None, None, 0, "none")
    topic = tf[0]
    warnings.append(
        f"no odometry topic (nav_msgs/msg/Odometry): odometry is the "
        f"{ODOM_FRAME} → {' or '.join(BASE_FRAMES)} transform on {topic}"
    )
    return Choice(topic, topics[topic][0], topics[topic][1], "tf")


def topic_table(reader: Any) -> dict[str, tuple[str, int]]:
    """``{topic: (type, message count)}`` of an open ``rosbags`` AnyReader."""
    out: dict[str, tuple[str, int]] = {}
    for connection in reader.connections:
        msgtype, count = out.get(connection.topic, (connection.msgtype, 0))
        out[connection.topic] = (msgtype, count + int(connection.msgcount))
    return out
