"""The parameter tree of the stack: nested frozen dataclasses with typed, validated overrides.

Names and defaults follow the escape-room software of group 6, Mobile Robot Control 2020 wiki
(``DGAP``, ``DEDGE``, ``MIN_LINE_LENGTH`` — 20 points, the value that escaped after 50 failed —
``MIN_GAP_SIZE``, ``GAP_MARGIN``, the turn-in-place angle of ``GoToPoint`` and the two distances of
``FollowWall``). The speed caps are those of the 2020 simulator (tue-robotics/emc_simulator@d25f16a,
``src/main.cpp``: 0.5 m/s per translational axis, 1.2 rad/s).

The tree is generic: every node is a frozen dataclass whose fields are scalars (``bool``,
``int``, ``float``, ``str``), tuples of scalars, ``Literal`` choices or further nodes. A stack that
needs more parameters (the hospital stack: localization, planning, potential field) adds a subtree
as a field of :class:`Params`; overriding, validation and (de)serialization need no change. A
field may carry bounds in its metadata (``ge``, ``gt``, ``le``) that :func:`apply_overrides` and
:func:`params_from_dict` enforce.

Overrides are dotted keys with string values, as typed on a command line
(``perception.min_line_length=20``). An unknown key or a value that does not parse raises
:class:`~pico_stack.errors.ParamError` with one line naming the key and the expected type.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any, Literal, TypeVar

from pico_stack.errors import ParamError

__all__ = [
    "ControlParams",
    "CornerMatchParams",
    "FollowWallParams",
    "HospitalParams",
    "LinkCostParams",
    "LocalizationParams",
    "MonitorParams",
    "Params",
    "PerceptionParams",
    "PlanningParams",
    "PotentialFieldParams",
    "RobotParams",
    "RouteParams",
    "SamplingParams",
    "apply_overrides",
    "get_param",
    "param_keys",
    "params_from_dict",
    "params_to_dict",
    "parse_override",
]

T = TypeVar("T")

JsonScalar = bool | int | float | str
JsonValue = JsonScalar | list["JsonValue"] | dict[str, "JsonValue"]


def _bounded(
    default: T, *, ge: float | None = None, gt: float | None = None, le: float | None = None
) -> T:
    """A dataclass field with a default and numeric bounds checked on override."""
    meta = {k: v for k, v in (("ge", ge), ("gt", gt), ("le", le)) if v is not None}
    return field(default=default, metadata=meta)


@dataclass(frozen=True, slots=True)
class PerceptionParams:
    """Line, edge and gap detection on one laser scan (group 6, 2020).

    ``dgap`` m: consecutive points farther apart than this start a new line. ``dedge`` m: a line
    whose inner points lie farther than this from its chord is split at the farthest one.
    ``min_line_length``: minimum number of points of a line; shorter ones are dropped.
    ``min_gap_size`` m: minimum width of an opening between subsequent lines. ``gap_margin`` m:
    how far the gap set-point is pulled in from the gap edges and towards the robot.
    ``min_gap_depth`` m: a gap must look out — some beam through it returns nothing or ends at
    least this far beyond it (an exit corridor is deep, a pocket behind a pillar is not).
    ``min_range`` m: returns closer than this (or than the scan's ``range_min``) are dropped, so
    the 2020 no-return value 0 ± 0.01 m never becomes a point.
    """

    dgap: float = _bounded(0.2, gt=0.0)
    dedge: float = _bounded(0.06, gt=0.0)
    min_line_length: int = _bounded(20, ge=2)
    min_gap_size: float = _bounded(0.45, gt=0.0)
    gap_margin: float = _bounded(0.2, ge=0.0)
    min_gap_depth: float = _bounded(1.0, ge=0.0)
    min_range: float = _bounded(0.03, ge=0.0)


@dataclass(frozen=True, slots=True)
class MonitorParams:
    """Distances (m) and counts of the escape monitor's guards.

    ``close_to_wall``: FindWall ends once the nearest wall is this close. ``corner_distance``:
    a concave corner ahead within this distance starts CrossToWall; ``corner_cone`` rad: how far
    off the heading it may lie. ``at_gap``: GoToGap ends within this distance of the set-point.
    ``gap_track``: in GoToGap, a gap whose set-point is within this distance of where the
    tracked set-point is expected (by odometry) is the same opening.
    ``gap_lost_ticks``: ticks without a gap before GoToGap falls back to FollowWall.
    ``finish_clear``: past the finish when no return ahead (x > 0) is closer than this.
    """

    close_to_wall: float = _bounded(0.7, gt=0.0)
    corner_distance: float = _bounded(0.9, gt=0.0)
    corner_cone: float = _bounded(0.8, gt=0.0, le=math.pi)
    at_gap: float = _bounded(0.2, gt=0.0)
    gap_track: float = _bounded(0.6, gt=0.0)
    gap_lost_ticks: int = _bounded(10, ge=1)
    finish_clear: float = _bounded(1.5, gt=0.0)


@dataclass(frozen=True, slots=True)
class FollowWallParams:
    """``FollowWall`` (group 6, 2020): the destination point lies ``wall_distance`` m from the
    wall and ``lookahead`` m from PICO. ``side``: which side of PICO the followed wall is kept on.
    ``closest_by``: how "the wall closest to the robot" is measured — ``line``: perpendicular
    distance to the wall's line; ``segment``: distance to the nearest point seen of it.
    """

    wall_distance: float = _bounded(0.45, gt=0.0)
    lookahead: float = _bounded(0.7, gt=0.0)
    side: Literal["left", "right"] = "right"
    closest_by: Literal["line", "segment"] = "line"


@dataclass(frozen=True, slots=True)
class ControlParams:
    """``GoToPoint`` (group 6, 2020) and the speed caps of the 2020 base.

    ``turn_in_place_angle`` rad: above this angle to the target PICO only turns. ``gain_v`` 1/s
    and ``gain_a`` 1/s: proportional gains on distance and angle. ``max_vx``/``max_vy`` m/s,
    ``max_va`` rad/s: per-axis caps. ``safety_distance`` m: returns closer than this to the
    footprint push PICO away and slow it down.
    """

    turn_in_place_angle: float = _bounded(0.9, gt=0.0, le=math.pi)
    gain_v: float = _bounded(1.2, gt=0.0)
    gain_a: float = _bounded(2.0, gt=0.0)
    max_vx: float = _bounded(0.5, gt=0.0)
    max_vy: float = _bounded(0.5, ge=0.0)
    max_va: float = _bounded(1.2, gt=0.0)
    safety_distance: float = _bounded(0.12, ge=0.0)
    follow_wall: FollowWallParams = field(default_factory=FollowWallParams)


@dataclass(frozen=True, slots=True)
class RobotParams:
    """The stack's copy of PICO's numbers (2020), shared by the hospital planner and the
    potential field. ``width_m``: 0.36 m, the 2020 collision footprint's (±0.18 m,
    emc_simulator@d25f16a ``src/main.cpp``; emc-2020 reference §3). ``max_forward_mps``,
    ``max_sideways_mps``, ``max_backward_mps``: the per-axis speed cap of the 2020 base, 0.5 m/s
    on each axis (§2; 0.5 m/s backwards too: the cap is on ``|vx|``). ``max_turn_radps``:
    1.2 rad/s.
    """

    width_m: float = _bounded(0.36, gt=0.0)
    max_forward_mps: float = _bounded(0.5, gt=0.0)
    max_sideways_mps: float = _bounded(0.5, ge=0.0)
    max_backward_mps: float = _bounded(0.5, ge=0.0)
    max_turn_radps: float = _bounded(1.2, gt=0.0)


@dataclass(frozen=True, slots=True)
class LinkCostParams:
    """Live link costs of the hospital planner (group 6, 2020 wiki, Control → Links).

    Each iteration, a link that meets a detected object, a closed door or an unknown corner has
    its cost raised by an increment, so a closed door "breaks" its link "over 10-20 iterations"
    and a single noisy sighting does not. ``mode``: ``per_iteration`` raises by ``increment_m``
    each iteration (the 2020 code, whose breaking time depended on the loop rate: the second
    failure of the final challenge); ``per_second`` raises by ``increment_m_per_s`` times the
    iteration's elapsed time (the wiki's recommended fix: "adding of weight based on time instead
    of iterations"). The two give the same costs at 20 Hz. ``broken_cost_m``: a link whose cost
    reaches this is broken and never planned over; 100, the ``blocked_cost`` by which ``pico
    replay --diff`` counts a link blocked, so the diff's blocked flips are the planner's. With
    the defaults a door's 1.1 m link seen closed at 20 Hz breaks after 15 iterations (0.75 s),
    inside the wiki's 10-20. ``soft_reset_below_m``: a soft reset returns the links raised by
    less than this to their length (seen blocked in at most three iterations at 20 Hz, 0.15 s;
    doors and static objects, seen for longer, stay raised). ``point_clearance_m``: a detected
    point or unknown corner meets a link when it lies within this distance of it (PICO's half
    width: on the link, PICO's side would touch it). The wiki gives none of these numbers: all
    are our choice.
    """

    mode: Literal["per_iteration", "per_second"] = "per_second"
    increment_m: float = _bounded(7.0, ge=0.0)
    increment_m_per_s: float = _bounded(140.0, ge=0.0)
    broken_cost_m: float = _bounded(100.0, gt=0.0)
    soft_reset_below_m: float = _bounded(25.0, ge=0.0)
    point_clearance_m: float = _bounded(0.18, ge=0.0)


@dataclass(frozen=True, slots=True)
class PlanningParams:
    """Global planning of the hospital stack: A* over the waypoint graph with live link costs.

    ``links``: how link costs rise and reset. The first step from the robot to the waypoints is
    checked with a corridor of PICO's width (``robot.width_m``), as the wiki prescribes; no
    number of its own.
    """

    links: LinkCostParams = field(default_factory=LinkCostParams)


@dataclass(frozen=True, slots=True)
class PotentialFieldParams:
    """The local planner of the hospital stack (group 6, 2020 wiki, Local path planning).

    From the wiki: ``radius_m`` 0.70 (every LRF point within it repels), ``repulsive_gain``
    2·10⁶ (the constant of ``F = c · (d − ρ)⁻²``), ``personal_margin_m`` 0.10 (the personal
    space is a circle of 0.10 m plus half PICO's width, ρ = 0.28 m), ``backward_factor`` 0.1
    (backwards at most 0.1 × the maximum speed).

    Our choice (the wiki gives no unit or number for them): the force is turned into a velocity
    by dividing by ``force_per_mps``; the attraction is ``attractive_gain_per_s`` m/s per metre
    to the target, times ``force_per_mps``, so its own scale cancels. With the wiki's ``c`` and
    distances in metres, 10¹² force units per m/s make a wall act only inside about 0.35 m: on
    the bundled hospital with 1000-beam scans, PICO sent at a target behind a wall stops 0.30 m
    from it, passes the 0.8 m doors, and driving to cabinet 0's waypoint (0.3 m in front of the
    cabinet) stops about 6 cm short of it, inside the 0.4 m square in front of the cabinet.
    ``min_gap_m``: ``d − ρ`` is clamped to at least this, so a point inside the personal
    space repels with a large but finite force. ``heading_gain_per_s``: turn rate per radian of
    heading error. ``min_range_m``: returns closer than this (or than the scan's ``range_min``,
    or beyond its ``range_max``) are not points (the 2020 no-return value is 0 ± 0.01 m).
    """

    radius_m: float = _bounded(0.70, gt=0.0)
    repulsive_gain: float = _bounded(2.0e6, ge=0.0)
    personal_margin_m: float = _bounded(0.10, ge=0.0)
    backward_factor: float = _bounded(0.1, ge=0.0, le=1.0)
    force_per_mps: float = _bounded(1.0e12, gt=0.0)
    attractive_gain_per_s: float = _bounded(1.0, gt=0.0)
    min_gap_m: float = _bounded(0.01, gt=0.0)
    heading_gain_per_s: float = _bounded(2.0, gt=0.0)
    min_range_m: float = _bounded(0.03, ge=0.0)


@dataclass(frozen=True, slots=True)
class CornerMatchParams:
    """The feature-based sensor model of the hospital particle filter (group 6, 2020 wiki,
    "Feature based sensor model"): per pair of an observed and an expected corner, one term
    ``1 / (1 + (|difference| / scale) ** power)`` (the inverse power of the difference) for each
    of x, y (robot frame, m), orientation (rad) and distance (m); their product, times
    ``type_mismatch_factor`` when a convex corner meets a concave one. The wiki gives no numbers:
    the scales, the power and the factor are our choice.

    ``match_radius_m``: an expected corner farther than this from an observed one (in position)
    does not match it at all; our addition, so each observed corner is compared with the few map
    corners near it instead of all of them (at 0.4 m the terms of x and y alone are below
    ``1e-2`` of a perfect match with the default scales).
    """

    scale_xy_m: float = _bounded(0.08, gt=0.0)
    scale_orientation_rad: float = _bounded(0.35, gt=0.0)
    scale_range_m: float = _bounded(0.08, gt=0.0)
    power: float = _bounded(2.0, gt=0.0)
    type_mismatch_factor: float = _bounded(0.05, ge=0.0, le=1.0)
    match_radius_m: float = _bounded(0.4, gt=0.0)


@dataclass(frozen=True, slots=True)
class SamplingParams:
    """The region particles are generated in (wiki: "Update the range where particles are
    generated according to this uncertainty"; "the particle range around PICO is made as an
    ellipse in order to focus more on the direction of larger drift").

    ``certainty_weight``: the certainty (m) is multiplied by this to give the ellipse's minor
    semi-axis (m), clipped to ``[min_radius_m, max_radius_m]``. ``drift_stretch``: the major
    semi-axis is the minor one plus this times the correction the last run made to the
    odometry-predicted position (m), along that correction. ``heading_weight`` rad/m: the
    certainty times this is the half-range of sampled headings, clipped to
    ``[min_heading_rad, pi]``. ``start_area``: ``xmin, ymin, xmax, ymax`` (m, map frame) where
    particles are drawn while the pose is unknown; empty: the map's first start area, else the
    whole map. All numbers are our choice (the wiki gives none).
    """

    certainty_weight: float = _bounded(2.0, gt=0.0)
    min_radius_m: float = _bounded(0.04, gt=0.0)
    max_radius_m: float = _bounded(0.8, gt=0.0)
    drift_stretch: float = _bounded(2.0, ge=0.0)
    heading_weight: float = _bounded(3.0, gt=0.0)
    min_heading_rad: float = _bounded(0.03, gt=0.0, le=math.pi)
    start_area: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True)
class LocalizationParams:
    """The Monte Carlo particle filter of the hospital stack (group 6, 2020 wiki, "Perception").

    ``particles``: particles generated per run (wiki: "NUMBEROFPARTICLES", in the configuration).
    ``resample_passes``: how many times the particles are resampled by weight per run (wiki:
    "one or several times"), with ``resampling`` ``multinomial`` or ``systematic``.
    ``min_corners``: corners needed to run the filter and compute the certainty (wiki: three, to
    constrain three degrees of freedom). ``max_corner_range_m``: observed and expected corners
    beyond this distance are not used (the LRF reaches 10 m; far corners are poorly placed by
    the edge detection). ``outlier_sigma``: in the certainty, an observed corner whose smallest
    distance to an expected one lies more than this many standard deviations above the mean of
    the others, and more than ``outlier_floor_m``, is an unknown object and neglected (repeated
    until none is); so is one that does not coincide with any expected corner, farther than
    ``coincide_m`` from all of them (once the pose has been confirmed). ``certain_below_m``: the
    pose is confirmed while the certainty (mean smallest distance, m) is below this;
    ``lost_above_m``: a confirmed pose is lost again when the certainty rises above this.
    ``promote_count``:
    an unknown corner seen this many times (while certain) within ``promote_match_m`` of the
    same place is added to the map (wiki, "Object detection"); ``promote_half_angle_rad``: the
    half opening of the cone it is then expected to be seen from (the rules: corners about right
    angles). Numbers other than three corners are our choice.
    """

    particles: int = _bounded(600, ge=1)
    resample_passes: int = _bounded(2, ge=1)
    resampling: Literal["multinomial", "systematic"] = "multinomial"
    min_corners: int = _bounded(3, ge=1)
    max_corner_range_m: float = _bounded(6.0, gt=0.0)
    outlier_sigma: float = _bounded(1.5, gt=0.0)
    outlier_floor_m: float = _bounded(0.05, ge=0.0)
    coincide_m: float = _bounded(0.3, gt=0.0)
    certain_below_m: float = _bounded(0.05, gt=0.0)
    lost_above_m: float = _bounded(0.15, gt=0.0)
    promote_count: int = _bounded(15, ge=1)
    promote_match_m: float = _bounded(0.1, gt=0.0)
    promote_half_angle_rad: float = _bounded(math.pi / 4, gt=0.0, le=math.pi / 2)
    match: CornerMatchParams = field(default_factory=CornerMatchParams)
    sampling: SamplingParams = field(default_factory=SamplingParams)


@dataclass(frozen=True, slots=True)
class RouteParams:
    """A scripted route for the hospital stack until it has a planner: map-frame waypoints
    ``x0, y0, x1, y1, ...`` (m) driven in order with ``GoToPoint`` on the localization estimate;
    ``reach_m``: a waypoint counts as reached within this distance. Empty: stand still.
    ``speed_scale``: the share of ``GoToPoint``'s translation speed used. ``search_turn_radps``:
    the turn rate of the wiki's LOCALIZATION FAILED state, "a small rotation", made while the
    scan shows fewer corners than ``localization.min_corners`` (our number)."""

    waypoints: tuple[float, ...] = ()
    reach_m: float = _bounded(0.15, gt=0.0)
    speed_scale: float = _bounded(0.6, gt=0.0, le=1.0)
    search_turn_radps: float = _bounded(1.2, ge=0.0)


def _hospital_perception() -> PerceptionParams:
    return PerceptionParams(min_line_length=5)


@dataclass(frozen=True, slots=True)
class HospitalParams:
    """What only the hospital stack uses. ``perception``: its own line and edge detection, the
    escape room's except ``MIN_LINE_LENGTH`` 5 points (our choice: the 0.2 m wall ends and door
    posts of the hospitals span about 16 beams at 3 m and a few at 5 m, and without them a
    corridor shows too few corners; in the seeded global localization runs of
    ``bench/localization.py``, 10 and 5 points converged in 0.72 and 0.82 of the hospital2019
    runs, and in all of hospital2020's). ``route``: the scripted route that stands in for the
    planner.
    ``localize_ticks``: ticks in LOCALIZATION without a confirmed position before PICO goes to
    LOCALIZATION FAILED (the wiki's threshold on "how many iterations PICO has made in finding its
    position"); ``turn_ticks``: how long its "small rotation" lasts there. Our numbers."""

    perception: PerceptionParams = field(default_factory=_hospital_perception)
    route: RouteParams = field(default_factory=RouteParams)
    localize_ticks: int = _bounded(15, ge=1)
    turn_ticks: int = _bounded(10, ge=1)


@dataclass(frozen=True, slots=True)
class Params:
    """The root of the tree: the escape stack's subtrees, the localization and the hospital's."""

    perception: PerceptionParams = field(default_factory=PerceptionParams)
    monitor: MonitorParams = field(default_factory=MonitorParams)
    control: ControlParams = field(default_factory=ControlParams)
    robot: RobotParams = field(default_factory=RobotParams)
    planning: PlanningParams = field(default_factory=PlanningParams)
    potential_field: PotentialFieldParams = field(default_factory=PotentialFieldParams)
    localization: LocalizationParams = field(default_factory=LocalizationParams)
    hospital: HospitalParams = field(default_factory=HospitalParams)


# --------------------------------------------------------------------------------------------
# Reflection over the tree


@cache
def _hints_cached(cls: Any) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _hints(cls: type) -> dict[str, Any]:
    """Resolved field annotations of a node class (cached per class)."""
    return _hints_cached(cls)


def _is_node(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"tuple of {_type_name(args[0])}"
        return "tuple (" + ", ".join(_type_name(a) for a in args) + ")"
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    return getattr(tp, "__name__", str(tp))


class _NotFiniteError(ValueError):
    """A float parameter given NaN or an infinity."""


def _problem(raw: object, tp: Any, err: Exception) -> str:
    """What is wrong with ``raw`` as a value of ``tp``, for the message."""
    if isinstance(err, _NotFiniteError):
        return f"{raw!r} must be finite"
    return f"{raw!r} is not a {_type_name(tp)}"


def _parse_scalar(text: str, tp: Any) -> Any:
    s = text.strip()
    if tp is bool:
        low = s.lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ValueError(s)
    if tp is int:
        return int(s)
    if tp is float:
        value = float(s)
        if not math.isfinite(value):
            raise _NotFiniteError(s)
        return value
    if tp is str:
        return s
    raise TypeError(tp)


def _parse(text: str, tp: Any) -> Any:
    """Parse a command-line string as ``tp``; ``ValueError`` when it does not fit."""
    origin = typing.get_origin(tp)
    if origin is Literal:
        for choice in typing.get_args(tp):
            if str(choice) == text.strip():
                return choice
        raise ValueError(text)
    if origin is tuple:
        inner = text.strip().strip("()[]")
        items = [p for p in (x.strip() for x in inner.split(",")) if p] if inner.strip() else []
        return _coerce(items, tp, parse=True)
    return _parse_scalar(text, tp)


def _coerce(value: Any, tp: Any, *, parse: bool = False) -> Any:
    """Check (or, with ``parse``, parse from strings) a JSON-like value against ``tp``."""
    origin = typing.get_origin(tp)
    if parse and isinstance(value, str) and origin is tuple:
        return _parse(value, tp)
    if origin is Literal:
        if parse:
            return _parse(str(value), tp)
        if value in typing.get_args(tp) and type(value) in {type(a) for a in typing.get_args(tp)}:
            return value
        raise ValueError(value)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(value)
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], parse=parse) for v in value)
        if len(args) != len(value):
            raise ValueError(value)
        return tuple(_coerce(v, a, parse=parse) for v, a in zip(value, args, strict=True))
    if parse:
        return _parse_scalar(str(value), tp)
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise _NotFiniteError(value)
            return float(value)
    elif tp is str and isinstance(value, str):
        return value
    raise ValueError(value)


def _check_bounds(key: str, value: Any, f: dataclasses.Field[Any], tp: Any) -> None:
    meta = f.metadata
    if not meta:
        return
    if "ge" in meta and not value >= meta["ge"]:
        raise ParamError(f"parameter {key}: {value!r} must be >= {meta['ge']} ({_type_name(tp)})")
    if "gt" in meta and not value > meta["gt"]:
        raise ParamError(f"parameter {key}: {value!r} must be > {meta['gt']} ({_type_name(tp)})")
    if "le" in meta and not value <= meta["le"]:
        raise ParamError(f"parameter {key}: {value!r} must be <= {meta['le']} ({_type_name(tp)})")


def _fields(node_cls: type) -> dict[str, dataclasses.Field[Any]]:
    return {f.name: f for f in dataclasses.fields(node_cls)}


def param_keys(cls: type = Params, prefix: str = "") -> tuple[str, ...]:
    """Every leaf key of the tree rooted at ``cls``, dotted, in declaration order."""
    out: list[str] = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        key = f"{prefix}{f.name}"
        if _is_node(tp):
            out.extend(param_keys(tp, key + "."))
        else:
            out.append(key)
    return tuple(out)


def get_param(params: object, key: str) -> Any:
    """The value at dotted ``key``; :class:`ParamError` when there is none."""
    node: Any = params
    for part in key.split("."):
        if not dataclasses.is_dataclass(node) or part not in _fields(type(node)):
            raise ParamError(f"unknown parameter {key!r}")
        node = getattr(node, part)
    return node


def parse_override(text: str) -> tuple[str, str]:
    """Split ``"a.b=value"`` into ``("a.b", "value")``."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ParamError(f"parameter override {text!r}: expected KEY=VALUE")
    return key.strip(), value


def _set(node: Any, parts: list[str], raw: Any, key: str, *, parse: bool) -> Any:
    cls = type(node)
    fields = _fields(cls)
    name = parts[0]
    if name not in fields:
        raise ParamError(f"unknown parameter {key!r}")
    tp = _hints(cls)[name]
    if _is_node(tp):
        if len(parts) == 1:
            raise ParamError(f"parameter {key!r} is a group, not a value")
        return dataclasses.replace(
            node, **{name: _set(getattr(node, name), parts[1:], raw, key, parse=parse)}
        )
    if len(parts) > 1:
        raise ParamError(f"unknown parameter {key!r}")
    try:
        value = _coerce(raw, tp, parse=parse)
    except (ValueError, TypeError) as err:
        raise ParamError(f"parameter {key}: {_problem(raw, tp, err)}") from err
    _check_bounds(key, value, fields[name], tp)
    return dataclasses.replace(node, **{name: value})


P = TypeVar("P")


def apply_overrides(params: P, overrides: Mapping[str, str] | Iterable[str]) -> P:
    """Return ``params`` with dotted-key overrides applied, parsed from strings.

    ``overrides`` is a mapping ``{"perception.min_line_length": "20"}`` or an iterable of
    ``"key=value"`` strings. Tuples are written ``1,2,3`` (brackets optional), bools as
    ``true/false``. Applied in the given order; later keys win.
    """
    items: Iterable[tuple[str, str]]
    if isinstance(overrides, Mapping):
        items = overrides.items()
    else:
        items = (parse_override(o) for o in overrides)
    out = params
    for key, raw in items:
        out = _set(out, key.split("."), raw, key, parse=True)
    return out


def params_to_dict(params: object) -> dict[str, JsonValue]:
    """The tree as a JSON-able nested dict (tuples become lists), in declaration order."""
    out: dict[str, JsonValue] = {}
    for f in dataclasses.fields(params):  # type: ignore[arg-type]
        value = getattr(params, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = params_to_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


def params_from_dict(
    data: Mapping[str, Any],
    cls: type[P] = Params,  # type: ignore[assignment]
    prefix: str = "",
) -> P:
    """Rebuild a tree from :func:`params_to_dict` output; missing keys keep their defaults,
    unknown keys and wrongly typed values raise :class:`ParamError`."""
    if not isinstance(data, Mapping):
        raise ParamError(f"parameter group {prefix.rstrip('.') or '<root>'}: expected an object")
    hints = _hints(cls)
    fields = _fields(cls)
    kwargs: dict[str, Any] = {}
    for name, raw in data.items():
        key = f"{prefix}{name}"
        if name not in fields:
            raise ParamError(f"unknown parameter {key!r}")
        tp = hints[name]
        if _is_node(tp):
            kwargs[name] = params_from_dict(raw, tp, key + ".")
            continue
        try:
            value = _coerce(raw, tp)
        except (ValueError, TypeError) as err:
            raise ParamError(f"parameter {key}: {_problem(raw, tp, err)}") from err
        _check_bounds(key, value, fields[name], tp)
        kwargs[name] = value
    return cls(**kwargs)
