"""The IO records of the robot boundary: what crosses between the robot (or simulator) and the
stack.

They mirror the 2020 ``emc::IO`` API (emc_system at 82144ae, ``include/emc/io.h``):
``readLaserData`` and ``readOdometryData`` return the newest message since the previous call or
nothing, and ``sendBaseReference(vx, vy, va)``, ``speak(text)`` and ``sendOpendoorRequest()``
are the outputs of one control-loop iteration. Times are integer nanoseconds; every array is
read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DEBUG_SHAPES",
    "Command",
    "DebugGeometry",
    "FsmStatus",
    "LaserScan",
    "LinkCosts",
    "Odometry",
    "PoseEstimate",
    "Tick",
    "Trace",
    "readonly",
]

FloatArray = NDArray[np.float64]


def readonly(array: NDArray[np.generic] | list[float], dtype: type | None = None) -> NDArray:  # type: ignore[type-arg]
    """A C-contiguous copy of ``array`` (as ``dtype`` if given) with the write flag cleared."""
    out = np.array(array, dtype=dtype, copy=True, order="C")
    out.flags.writeable = False
    return out


@dataclass(frozen=True, slots=True, eq=False)
class LaserScan:
    """One laser scan. Beam ``i`` points at ``angle_min + i * angle_increment`` rad in the robot
    frame (x forward, y left); ``ranges[i]`` is its measured distance in metres (float32, as sent).
    """

    t_ns: int
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: NDArray[np.float32]

    def __post_init__(self) -> None:
        if not (self.ranges.dtype == np.float32 and not self.ranges.flags.writeable):
            object.__setattr__(self, "ranges", readonly(self.ranges, np.float32))

    @property
    def angles(self) -> FloatArray:
        """Beam angles in rad, robot frame, shape ``(N,)``."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.size, dtype=np.float64)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LaserScan):
            return NotImplemented
        return (
            self.t_ns == other.t_ns
            and self.angle_min == other.angle_min
            and self.angle_increment == other.angle_increment
            and self.range_min == other.range_min
            and self.range_max == other.range_max
            and np.array_equal(self.ranges, other.ranges)
        )

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, slots=True)
class Odometry:
    """Absolute odometry pose as in 2020: x, y in metres and yaw ``a`` in rad (-pi, pi]."""

    t_ns: int
    x: float
    y: float
    a: float


@dataclass(frozen=True, slots=True)
class Tick:
    """One control-loop iteration. ``laser``/``odom`` are ``None`` when no new message arrived since
    the previous tick, exactly like a ``read*Data`` call that returned false."""

    index: int
    t_ns: int
    laser: LaserScan | None
    odom: Odometry | None


@dataclass(frozen=True, slots=True)
class Command:
    """What one tick sends: a base reference in the robot frame (m/s, m/s, rad/s), an optional
    sentence to speak and whether to request the door to open."""

    vx: float = 0.0
    vy: float = 0.0
    va: float = 0.0
    speak: str | None = None
    open_door: bool = False


@dataclass(frozen=True, slots=True)
class PoseEstimate:
    """The stack's pose estimate in the map (or odometry) frame with 1-sigma uncertainties."""

    x: float
    y: float
    a: float
    sigma_xy_m: float = 0.0
    sigma_a_rad: float = 0.0
    frame: str = "odom"


@dataclass(frozen=True, slots=True)
class FsmStatus:
    """State of one finite state machine after a tick, and the event that moved it (if any)."""

    machine: str
    state: str
    event: str | None = None


@dataclass(frozen=True, slots=True, eq=False)
class LinkCosts:
    """Costs of the planner's waypoint links after a tick. ``edges[k] = (i, j)`` with ``i < j``;
    ``costs[k]`` its cost in metres-equivalent; ``path`` the waypoint ids of the current plan."""

    edges: NDArray[np.int32]
    costs: FloatArray
    path: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "edges", readonly(self.edges, np.int32).reshape(-1, 2))
        object.__setattr__(self, "costs", readonly(self.costs, np.float64))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LinkCosts):
            return NotImplemented
        return (
            np.array_equal(self.edges, other.edges)
            and np.array_equal(self.costs, other.costs)
            and self.path == other.path
        )

    __hash__ = None  # type: ignore[assignment]


def _empty(shape: tuple[int, ...]) -> FloatArray:
    return readonly(np.zeros(shape), np.float64)


#: The shape of each DebugGeometry array after its first axis, in field order.
DEBUG_SHAPES: Final = MappingProxyType(
    {
        "segments_in_robot": (2, 2),
        "corners_in_robot": (2,),
        "corner_convex": (),
        "gaps_in_robot": (2, 2),
        "setpoint_in_robot": (),
        "particles_in_map": (3,),
    }
)


@dataclass(frozen=True, slots=True, eq=False)
class DebugGeometry:
    """Optional geometry a stack exposes for plots, in the robot frame unless named otherwise.

    ``segments_in_robot`` (N, 2, 2) wall segments; ``corners_in_robot`` (M, 2) with
    ``corner_convex`` (M,) as 1.0/0.0; ``gaps_in_robot`` (K, 2, 2) gap end points;
    ``setpoint_in_robot`` (0 or 2,) the current target; ``particles_in_map`` (P, 3) x, y, a.
    """

    segments_in_robot: FloatArray = field(default_factory=lambda: _empty((0, 2, 2)))
    corners_in_robot: FloatArray = field(default_factory=lambda: _empty((0, 2)))
    corner_convex: FloatArray = field(default_factory=lambda: _empty((0,)))
    gaps_in_robot: FloatArray = field(default_factory=lambda: _empty((0, 2, 2)))
    setpoint_in_robot: FloatArray = field(default_factory=lambda: _empty((0,)))
    particles_in_map: FloatArray = field(default_factory=lambda: _empty((0, 3)))

    def __post_init__(self) -> None:
        for name, trailing in DEBUG_SHAPES.items():
            value = getattr(self, name)
            if value.flags.writeable or value.dtype != np.float64:
                value = readonly(value, np.float64)
                object.__setattr__(self, name, value)
            if value.shape[1:] != trailing or not value.ndim:
                want = "(n, " + ", ".join(map(str, trailing)) + ")" if trailing else "(n,)"
                raise ValueError(f"DebugGeometry.{name} has shape {value.shape}, expected {want}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DebugGeometry):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, name), getattr(other, name))
            for name in self.__dataclass_fields__
        )

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, slots=True)
class Trace:
    """What the stack reports about itself each tick."""

    pose: PoseEstimate | None = None
    fsm: FsmStatus | None = None
    links: LinkCosts | None = None
    debug: DebugGeometry | None = None
