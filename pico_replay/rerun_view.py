"""Write runs of the PICO stack (one run, or a baseline and a candidate of a replay diff) to a rerun
``.rrd`` recording with a blueprint that lays them out.

This is the viewer end of ``pico view`` and ``pico replay --diff``: the map and waypoint graph
(static, under ``/map``), per run the laser in the map frame, the estimated and true trajectories,
commands, FSM state lanes and text, planner link costs and optional debug geometry, and under
``/diff`` the pose error between baseline and candidate and the first divergence. Records are
streamed once and sent in column chunks (``send_columns``), so a ten-minute log is never held in
memory. The content is reproducible: no wall-clock timeline, no start-time property, and a
recording id chosen by the caller, so two writes of the same input compare equal with
``rerun rrd compare``.

rerun is imported here only; import this module from the commands that need it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from pico_replay.errors import OutputError
from pico_replay.run.records import EventKind, TickRecord
from pico_replay.run.timing import StepTiming
from pico_stack.frames import DebugGeometry, LaserScan, LinkCosts
from pico_stack.geometry import Pose2, transform_points, wrap
from pico_stack.maps.model import VectorMap, WaypointGraph

__all__ = ["FirstDivergence", "link_cost_colours", "state_colour", "write_rrd"]

FloatArray = NDArray[np.float64]
Rgba = tuple[int, int, int, int]

#: Names of the two runs a diff compares; any other set of names is shown without ``/diff``.
BASELINE = "baseline"
CANDIDATE = "candidate"
#: Entity roots that a run name may not take.
RESERVED_ROOTS = frozenset({"map", "diff"})

#: Rows buffered per entity before they are sent as one chunk.
FLUSH_ROWS = 256
#: Most points in a trajectory strip (older parts are thinned to stay under it).
TRAJECTORY_MAX_POINTS = 1000
#: Ticks shown either side of the first divergence in the time panel's selection.
DIVERGENCE_WINDOW_TICKS = 20

RUN_COLOURS: Mapping[str, Rgba] = {
    BASELINE: (31, 119, 180, 255),
    CANDIDATE: (255, 127, 14, 255),
    "run": (31, 119, 180, 255),
}
#: Tableau-like palette for states and for run names without a fixed colour.
PALETTE: tuple[Rgba, ...] = (
    (78, 121, 167, 255),
    (242, 142, 43, 255),
    (225, 87, 89, 255),
    (118, 183, 178, 255),
    (89, 161, 79, 255),
    (237, 201, 72, 255),
    (176, 122, 161, 255),
    (255, 157, 167, 255),
    (156, 117, 95, 255),
    (186, 176, 172, 255),
    (31, 158, 137, 255),
    (148, 103, 189, 255),
)
WALL_COLOUR: Rgba = (60, 60, 60, 255)
CABINET_COLOUR: Rgba = (120, 120, 120, 255)
CABINET_FRONT_COLOUR: Rgba = (214, 39, 40, 255)
DOOR_COLOUR: Rgba = (140, 86, 75, 255)
START_AREA_COLOUR: Rgba = (44, 160, 44, 255)
WAYPOINT_COLOUR: Rgba = (150, 150, 150, 255)
BLOCKED_LINK_COLOUR: Rgba = (20, 20, 20, 255)
DIVERGENCE_COLOUR: Rgba = (214, 39, 40, 255)


@dataclass(frozen=True, slots=True)
class FirstDivergence:
    """The first tick at which baseline and candidate differ: ``t_s`` seconds since the time origin,
    the ``channel`` that differs (``"pose"``, ``"fsm"``, ``"links"``, ``"cmd"``, …) and the two
    values as text."""

    tick: int
    t_s: float
    channel: str
    baseline: str | None = None
    candidate: str | None = None

    @staticmethod
    def of(diff: object) -> FirstDivergence | None:
        """Read a divergence from what the diff engine hands over: ``None``; a mapping like the
        ``first_divergence`` of ``pico replay --diff --json`` (``tick``, ``t_s``, ``channel``,
        optionally ``baseline``/``candidate``); a whole diff report (its ``first_divergence``
        key or attribute); or any object with those attributes."""
        if diff is None or isinstance(diff, FirstDivergence):
            return diff
        if isinstance(diff, Mapping):
            if "tick" not in diff and "first_divergence" in diff:
                return FirstDivergence.of(diff["first_divergence"])
            fields: Mapping[str, object] = diff
        elif not hasattr(diff, "tick") and hasattr(diff, "first_divergence"):
            return FirstDivergence.of(diff.first_divergence)
        else:
            fields = {
                name: getattr(diff, name)
                for name in ("tick", "t_s", "channel", "baseline", "candidate")
                if hasattr(diff, name)
            }
        try:
            tick = fields["tick"]
            t_s = fields["t_s"]
            channel = fields["channel"]
        except KeyError as err:
            raise ValueError(f"first divergence lacks the field {err.args[0]!r}") from err
        if not isinstance(tick, int) or not isinstance(t_s, int | float):
            raise ValueError(f"first divergence has a bad tick or t_s: {tick!r}, {t_s!r}")
        return FirstDivergence(
            tick=tick,
            t_s=float(t_s),
            channel=str(channel),
            baseline=_as_text(fields.get("baseline")),
            candidate=_as_text(fields.get("candidate")),
        )

    def describe(self) -> str:
        text = f"first divergence at tick {self.tick} (t = {self.t_s:.3f} s) on {self.channel}"
        if self.baseline is not None or self.candidate is not None:
            text += f": baseline {self.baseline}, candidate {self.candidate}"
        return text


def _as_text(value: object) -> str | None:
    if value is None or isinstance(value, str):
        return value
    return json.dumps(value, sort_keys=True, default=str)


def _palette_colour(name: str) -> Rgba:
    # A stable hash (Python's str hash is salted per process).
    digest = hashlib.blake2s(name.encode("utf-8"), digest_size=4).digest()
    return PALETTE[int.from_bytes(digest, "big") % len(PALETTE)]


def state_colour(state: str) -> Rgba:
    """RGBA colour of an FSM state, the same for a name in every run and every process."""
    return _palette_colour(state)


def _run_colour(name: str) -> Rgba:
    return RUN_COLOURS.get(name) or _palette_colour(f"run:{name}")


def _shade(colour: Rgba, factor: float) -> Rgba:
    """Blend towards white (factor > 0) or black (factor < 0)."""
    r, g, b, a = colour
    target = 255 if factor > 0 else 0
    f = abs(factor)
    return (
        round(r + (target - r) * f),
        round(g + (target - g) * f),
        round(b + (target - b) * f),
        a,
    )


def link_cost_colours(costs: FloatArray, lengths_m: FloatArray) -> NDArray[np.uint8]:
    """RGBA ``(E, 4)`` per link: green at its geometric length, through yellow to red at three
    times it or more; near-black when the cost is infinite or not a number (a blocked link)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(lengths_m > 0, costs / lengths_m, costs)
    t = np.clip((np.nan_to_num(ratio, nan=3.0, posinf=3.0) - 1.0) / 2.0, 0.0, 1.0)
    # Green (44, 160, 44) -> yellow (240, 200, 40) -> red (214, 39, 40).
    lo = np.array([44.0, 160.0, 44.0])
    mid = np.array([240.0, 200.0, 40.0])
    hi = np.array([214.0, 39.0, 40.0])
    first = np.clip(t * 2.0, 0.0, 1.0)[:, None]
    second = np.clip(t * 2.0 - 1.0, 0.0, 1.0)[:, None]
    rgb = np.where(t[:, None] <= 0.5, lo + (mid - lo) * first, mid + (hi - mid) * second)
    out = np.empty((costs.shape[0], 4), dtype=np.uint8)
    out[:, :3] = np.round(rgb).astype(np.uint8)
    out[:, 3] = 255
    out[~np.isfinite(costs)] = BLOCKED_LINK_COLOUR
    return out


class _Columns:
    """Temporal rows of one entity, sent with ``send_columns`` every :data:`FLUSH_ROWS` rows.

    Each row has ``n`` instances; every field of a row holds ``n`` items (an array with ``n`` rows
    or a list of ``n`` items), and every row passes the same fields. ``style`` (radii, colours,
    series names) is logged static with the first row, so unused entities never appear."""

    __slots__ = (
        "_archetype",
        "_fields",
        "_lengths",
        "_path",
        "_rec",
        "_style",
        "_t_ns",
        "_ticks",
    )

    def __init__(
        self, rec: rr.RecordingStream, path: str, archetype: Any, style: Any = None
    ) -> None:
        self._rec = rec
        self._path = path
        self._archetype = archetype
        self._style = style
        self._ticks: list[int] = []
        self._t_ns: list[int] = []
        self._lengths: list[int] = []
        self._fields: dict[str, list[Any]] = {}

    def add(self, tick: int, t_ns: int, n: int, **fields: Any) -> None:
        if self._style is not None:
            self._rec.log(self._path, self._style, static=True)
            self._style = None
        self._ticks.append(tick)
        self._t_ns.append(t_ns)
        self._lengths.append(n)
        for name, value in fields.items():
            self._fields.setdefault(name, []).append(value)
        if len(self._ticks) >= FLUSH_ROWS:
            self.flush()

    def flush(self) -> None:
        if not self._ticks:
            return
        kwargs = {name: _concat(values) for name, values in self._fields.items()}
        columns = self._archetype.columns(**kwargs).partition(self._lengths)
        self._rec.send_columns(
            self._path,
            indexes=[
                rr.TimeColumn("tick", sequence=np.asarray(self._ticks, dtype=np.int64)),
                rr.TimeColumn("sim_time", duration=np.asarray(self._t_ns, dtype="timedelta64[ns]")),
            ],
            columns=columns,
        )
        self._ticks.clear()
        self._t_ns.clear()
        self._lengths.clear()
        self._fields.clear()


def _concat(values: list[Any]) -> Any:
    if all(isinstance(v, np.ndarray) for v in values):
        return np.concatenate(values, axis=0)
    out: list[Any] = []
    for v in values:
        out.extend(v)
    return out


class _Growing:
    """An append-only ``(N, 2)`` float array with amortised doubling."""

    __slots__ = ("_data", "_n")

    def __init__(self) -> None:
        self._data = np.empty((256, 2), dtype=np.float32)
        self._n = 0

    def append(self, x: float, y: float) -> None:
        if self._n == self._data.shape[0]:
            self._data = np.concatenate([self._data, np.empty_like(self._data)])
        self._data[self._n] = (x, y)
        self._n += 1

    def __len__(self) -> int:
        return self._n

    def decimated(self, max_points: int) -> NDArray[np.float32]:
        """The points, every ``2**k``-th (so earlier picks stay put as the path grows), plus the
        last one, at most about ``max_points`` of them."""
        n = self._n
        stride = 1
        while n > stride * max_points:
            stride *= 2
        pts = self._data[:n:stride]
        if (n - 1) % stride:
            pts = np.concatenate([pts, self._data[n - 1 : n]])
        return np.array(pts, copy=True)


def _closed(polygon: FloatArray) -> FloatArray:
    return np.concatenate([polygon, polygon[:1]], axis=0)


def _log_map(
    rec: rr.RecordingStream, vector_map: VectorMap | None, waypoints: WaypointGraph | None
) -> None:
    if vector_map is not None:
        rec.log(
            "/map/walls",
            rr.LineStrips2D(
                vector_map.wall_segments.astype(np.float32),
                colors=WALL_COLOUR,
                radii=0.02,
                draw_order=10.0,
            ),
            static=True,
        )
        if vector_map.cabinets:
            rec.log(
                "/map/cabinets",
                rr.LineStrips2D(
                    [_closed(c.polygon) for c in vector_map.cabinets],
                    colors=CABINET_COLOUR,
                    radii=0.015,
                    labels=[f"cabinet {c.index}" for c in vector_map.cabinets],
                    draw_order=11.0,
                ),
                static=True,
            )
            rec.log(
                "/map/cabinets/fronts",
                rr.LineStrips2D(
                    [c.front for c in vector_map.cabinets],
                    colors=CABINET_FRONT_COLOUR,
                    radii=0.04,
                    labels=[f"front {c.index}" for c in vector_map.cabinets],
                    draw_order=12.0,
                ),
                static=True,
            )
        if vector_map.doors:
            rec.log(
                "/map/doors",
                rr.LineStrips2D(
                    [
                        _closed(d.polygon(d.length_m if d.initially_open else 0.0))
                        for d in vector_map.doors
                    ],
                    colors=DOOR_COLOUR,
                    radii=0.02,
                    labels=[f"door {d.index}" for d in vector_map.doors],
                    draw_order=11.0,
                ),
                static=True,
            )
        if vector_map.start_areas:
            rec.log(
                "/map/start_areas",
                rr.LineStrips2D(
                    [_closed(a) for a in vector_map.start_areas],
                    colors=START_AREA_COLOUR,
                    radii=0.01,
                    draw_order=9.0,
                ),
                static=True,
            )
    if waypoints is not None and waypoints.positions.shape[0]:
        rec.log(
            "/map/waypoints",
            rr.Points2D(
                waypoints.positions,
                radii=0.05,
                colors=WAYPOINT_COLOUR,
                labels=[str(i) for i in range(waypoints.positions.shape[0])],
                show_labels=False,
                draw_order=15.0,
            ),
            static=True,
        )
        rec.log(
            "/map/waypoints/links",
            rr.LineStrips2D(
                waypoints.positions[waypoints.links].astype(np.float32),
                colors=WAYPOINT_COLOUR,
                radii=0.01,
                draw_order=14.0,
            ),
            static=True,
        )


class _RunWriter:
    """Everything under ``/<run>``: one call of :meth:`add` per tick record, :meth:`finish` at the
    end."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        name: str,
        waypoints: WaypointGraph | None,
        *,
        time_origin_ns: int,
        laser_stride: int,
        trajectory_every: int,
        include_debug: bool,
        emphasis: float,
    ) -> None:
        self.rec = rec
        self.name = name
        self.root = "/" + rr.escape_entity_path_part(name)
        self.colour = _run_colour(name)
        self.waypoints = waypoints
        self.time_origin_ns = time_origin_ns
        self.laser_stride = laser_stride
        self.trajectory_every = trajectory_every
        self.include_debug = include_debug
        # ``emphasis`` 1 draws the baseline wider and underneath, so the candidate on top of it
        # leaves both visible.
        self.last_odom: Pose2 | None = None
        self.path = _Growing()
        self.gt_path = _Growing()
        self.last_tick: int | None = None
        self.last_t_ns = 0
        self.path_logged_tick: int | None = None
        self.fsm_states: dict[str, str] = {}
        self.states_seen: dict[str, set[str]] = {}
        self.lanes: dict[str, _Columns] = {}
        self.links: LinkCosts | None = None
        self.plan: tuple[int, ...] | None = None
        self.beam_key: tuple[float, float, int] | None = None
        self.beam_dirs: FloatArray = np.zeros((0, 2))
        r, c, e = self.root, self.colour, emphasis
        gt = _shade(c, -0.45)
        points, strips = rr.Points2D.from_fields, rr.LineStrips2D.from_fields
        self.laser = _Columns(
            rec,
            f"{r}/laser",
            rr.Points2D,
            points(radii=0.012, colors=_shade(c, 0.3), draw_order=30.0 + e),
        )
        self.pose_pt = _Columns(
            rec,
            f"{r}/pose",
            rr.Points2D,
            points(radii=0.1 + 0.05 * e, colors=c, labels=name, draw_order=50.0 + e),
        )
        self.heading = _Columns(
            rec,
            f"{r}/pose/heading",
            rr.Arrows2D,
            rr.Arrows2D.from_fields(radii=0.02, colors=c, draw_order=51.0 + e),
        )
        self.traj = _Columns(
            rec,
            f"{r}/pose/path",
            rr.LineStrips2D,
            strips(radii=0.015 + 0.01 * e, colors=c, draw_order=40.0 + e),
        )
        self.gt_pt = _Columns(
            rec,
            f"{r}/ground_truth",
            rr.Points2D,
            points(radii=0.06, colors=gt, labels=f"{name} truth", draw_order=48.0 + e),
        )
        self.gt_traj = _Columns(
            rec,
            f"{r}/ground_truth/path",
            rr.LineStrips2D,
            strips(radii=0.01, colors=gt, draw_order=39.0 + e),
        )
        self.cmd = {
            axis: _Columns(
                rec,
                f"{r}/cmd/{axis}",
                rr.Scalars,
                rr.SeriesLines(colors=c, names=f"{name} {axis} ({unit})", widths=1.5),
            )
            for axis, unit in (("vx", "m/s"), ("vy", "m/s"), ("va", "rad/s"))
        }
        self.fsm_text = _Columns(rec, f"{r}/fsm", rr.TextLog)
        self.events = _Columns(rec, f"{r}/events", rr.TextLog)
        self.link_strips = _Columns(
            rec,
            f"{r}/links",
            rr.LineStrips2D,
            strips(radii=0.03 + 0.03 * e, draw_order=20.0 + e),
        )
        self.plan_strip = _Columns(
            rec,
            f"{r}/plan",
            rr.LineStrips2D,
            strips(radii=0.05 + 0.03 * e, colors=_shade(c, -0.2), draw_order=25.0 + e),
        )
        # Measured step times (/stack/timing), one series per component, made when first seen.
        self.timing: dict[str, _Columns] = {}
        self.debug = {
            "segments": _Columns(
                rec,
                f"{r}/debug/segments",
                rr.LineStrips2D,
                strips(radii=0.02, colors=(23, 190, 207, 255), draw_order=32.0),
            ),
            "gaps": _Columns(
                rec,
                f"{r}/debug/gaps",
                rr.LineStrips2D,
                strips(radii=0.02, colors=(188, 189, 34, 255), draw_order=33.0),
            ),
            "corners": _Columns(
                rec, f"{r}/debug/corners", rr.Points2D, points(radii=0.04, draw_order=34.0)
            ),
            "setpoint": _Columns(
                rec,
                f"{r}/debug/setpoint",
                rr.Points2D,
                points(radii=0.07, colors=(227, 119, 194, 255), draw_order=35.0),
            ),
            "particles": _Columns(
                rec,
                f"{r}/debug/particles",
                rr.Points2D,
                points(radii=0.01, colors=_shade(c, 0.6), draw_order=31.0),
            ),
        }

    def resolve_pose(self, record: TickRecord) -> Pose2 | None:
        """The pose the run is drawn at: the stack's estimate, else ground truth, else odometry."""
        odom = record.tick.odom
        if odom is not None:
            self.last_odom = Pose2(odom.x, odom.y, odom.a)
        est = record.trace.pose
        if est is not None:
            return Pose2(est.x, est.y, est.a)
        if record.ground_truth is not None:
            return record.ground_truth
        return self.last_odom

    def add(self, record: TickRecord) -> Pose2 | None:
        tick = record.tick.index
        t_ns = record.tick.t_ns - self.time_origin_ns
        self.last_tick, self.last_t_ns = tick, t_ns
        pose = self.resolve_pose(record)
        if pose is not None:
            self.path.append(pose.x, pose.y)
            self.pose_pt.add(tick, t_ns, 1, positions=np.array([[pose.x, pose.y]]))
            self.heading.add(
                tick,
                t_ns,
                1,
                origins=np.array([[pose.x, pose.y]]),
                vectors=np.array([[0.3 * math.cos(pose.a), 0.3 * math.sin(pose.a)]]),
            )
            if record.tick.laser is not None:
                self._laser(tick, t_ns, pose, record.tick.laser)
        gt = record.ground_truth
        if gt is not None:
            self.gt_path.append(gt.x, gt.y)
            self.gt_pt.add(tick, t_ns, 1, positions=np.array([[gt.x, gt.y]]))
        if tick % self.trajectory_every == 0:
            self._trajectories(tick, t_ns)
        self._command(tick, t_ns, record)
        self._fsm(tick, t_ns, record)
        self._links(tick, t_ns, record.trace.links)
        if record.timing is not None:
            self._timing(tick, t_ns, record.timing)
        if self.include_debug and record.trace.debug is not None and pose is not None:
            self._debug(tick, t_ns, pose, record.trace.debug)
        return pose

    def _laser(self, tick: int, t_ns: int, pose: Pose2, scan: LaserScan) -> None:
        key = (scan.angle_min, scan.angle_increment, scan.ranges.size)
        if key != self.beam_key:
            # Beam directions in the robot frame; a log keeps one scan geometry throughout.
            angles = scan.angles[:: self.laser_stride]
            self.beam_key = key
            self.beam_dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        ranges = scan.ranges[:: self.laser_stride]
        ok = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
        in_robot = self.beam_dirs[ok] * ranges[ok, None]
        points = transform_points(pose, in_robot).astype(np.float32)
        self.laser.add(tick, t_ns, points.shape[0], positions=points)

    def _trajectories(self, tick: int, t_ns: int) -> None:
        if len(self.path):
            self.traj.add(tick, t_ns, 1, strips=[self.path.decimated(TRAJECTORY_MAX_POINTS)])
        if len(self.gt_path):
            self.gt_traj.add(tick, t_ns, 1, strips=[self.gt_path.decimated(TRAJECTORY_MAX_POINTS)])
        self.path_logged_tick = tick

    def _command(self, tick: int, t_ns: int, record: TickRecord) -> None:
        cmd = record.command
        for axis, value in (("vx", cmd.vx), ("vy", cmd.vy), ("va", cmd.va)):
            self.cmd[axis].add(tick, t_ns, 1, scalars=np.array([value]))
        if cmd.speak is not None:
            self.events.add(tick, t_ns, 1, text=[f"speak: {cmd.speak}"], level=["INFO"])
        if cmd.open_door:
            self.events.add(tick, t_ns, 1, text=["open door request"], level=["INFO"])
        for event in record.events:
            level = "WARN" if event.kind in (EventKind.collision, EventKind.time_limit) else "INFO"
            text = event.kind.value + (f": {event.detail}" if event.detail else "")
            self.events.add(tick, event.t_ns - self.time_origin_ns, 1, text=[text], level=[level])

    def _timing(self, tick: int, t_ns: int, timing: StepTiming) -> None:
        """The step's wall time and each component's, in ms, and the simulated time the
        compute-time model charged for it (when it charged any)."""
        series = [("step", timing.total_ns), *timing.components]
        if timing.cost_ns:
            series.append(("charged", timing.cost_ns))
        for name, ns in series:
            column = self.timing.get(name)
            if column is None:
                column = self.timing[name] = _Columns(
                    self.rec,
                    f"{self.root}/timing/{rr.escape_entity_path_part(name)}",
                    rr.Scalars,
                    rr.SeriesLines(
                        colors=_palette_colour(f"timing:{name}"),
                        names=f"{self.name} {name} (ms)",
                        widths=1.0,
                    ),
                )
            column.add(tick, t_ns, 1, scalars=np.array([ns / 1e6]))

    def _fsm(self, tick: int, t_ns: int, record: TickRecord) -> None:
        fsm = record.trace.fsm
        if fsm is None:
            return
        previous = self.fsm_states.get(fsm.machine)
        if previous == fsm.state:
            return
        self.fsm_states[fsm.machine] = fsm.state
        self.states_seen.setdefault(fsm.machine, set()).add(fsm.state)
        text = f"{fsm.machine}: {previous or '∅'} → {fsm.state}"
        if fsm.event:
            text += f" ({fsm.event})"
        self.fsm_text.add(
            tick,
            t_ns,
            1,
            text=[text],
            level=["INFO"],
            color=np.array([state_colour(fsm.state)], dtype=np.uint8),
        )
        lane = self.lanes.get(fsm.machine)
        if lane is None:
            path = f"{self.root}/state/{rr.escape_entity_path_part(fsm.machine)}"
            lane = self.lanes[fsm.machine] = _Columns(self.rec, path, rr.StateChange)
        lane.add(tick, t_ns, 1, state=[fsm.state])

    def _links(self, tick: int, t_ns: int, links: LinkCosts | None) -> None:
        if links is None or self.waypoints is None:
            return
        previous = self.links
        if (
            previous is None
            or not np.array_equal(links.edges, previous.edges)
            or not np.array_equal(links.costs, previous.costs)
        ):
            positions = self.waypoints.positions
            n = positions.shape[0]
            valid = np.all((links.edges >= 0) & (links.edges < n), axis=1)
            edges = links.edges[valid]
            costs = links.costs[valid]
            segments = positions[edges]
            lengths = np.hypot(*(segments[:, 1] - segments[:, 0]).T)
            self.link_strips.add(
                tick,
                t_ns,
                edges.shape[0],
                strips=segments.astype(np.float32),
                colors=link_cost_colours(costs, lengths),
                labels=[f"{i}–{j}: {c:.2f}" for (i, j), c in zip(edges, costs, strict=True)],
            )
        if links.path != self.plan:
            ids = [i for i in links.path if 0 <= i < self.waypoints.positions.shape[0]]
            strips = [self.waypoints.positions[ids].astype(np.float32)] if len(ids) >= 2 else []
            self.plan_strip.add(tick, t_ns, len(strips), strips=strips)
            self.plan = links.path
        self.links = links

    def _debug(self, tick: int, t_ns: int, pose: Pose2, debug: DebugGeometry) -> None:
        d = self.debug

        def to_map(points: FloatArray) -> NDArray[np.float32]:
            return transform_points(pose, points).astype(np.float32)

        segments = to_map(debug.segments_in_robot)
        d["segments"].add(tick, t_ns, segments.shape[0], strips=segments)
        gaps = to_map(debug.gaps_in_robot)
        d["gaps"].add(tick, t_ns, gaps.shape[0], strips=gaps)
        corners = to_map(debug.corners_in_robot)
        convex = np.where(
            debug.corner_convex[:, None] > 0.5,
            np.array([[44, 160, 44, 255]], dtype=np.uint8),
            np.array([[214, 39, 40, 255]], dtype=np.uint8),
        ).astype(np.uint8)
        d["corners"].add(tick, t_ns, corners.shape[0], positions=corners, colors=convex)
        setpoint = to_map(debug.setpoint_in_robot.reshape(-1, 2))
        d["setpoint"].add(tick, t_ns, setpoint.shape[0], positions=setpoint)
        particles = debug.particles_in_map[:, :2].astype(np.float32)
        d["particles"].add(tick, t_ns, particles.shape[0], positions=particles)

    def finish(self) -> None:
        if self.last_tick is not None and self.path_logged_tick != self.last_tick:
            self._trajectories(self.last_tick, self.last_t_ns)
        buffers: list[_Columns] = [
            self.laser,
            self.pose_pt,
            self.heading,
            self.traj,
            self.gt_pt,
            self.gt_traj,
            *self.cmd.values(),
            self.fsm_text,
            self.events,
            self.link_strips,
            self.plan_strip,
            *self.debug.values(),
            *self.timing.values(),
            *self.lanes.values(),
        ]
        for buffer in buffers:
            buffer.flush()
        for machine in sorted(self.states_seen):
            states = sorted(self.states_seen[machine])
            self.rec.log(
                f"{self.root}/state/{rr.escape_entity_path_part(machine)}",
                rr.StateConfiguration(
                    values=states, colors=np.array([state_colour(s) for s in states], np.uint8)
                ),
                static=True,
            )


class _DiffWriter:
    """Everything under ``/diff``: the pose error of candidate against baseline per tick and the
    first divergence."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        divergence: FirstDivergence | None,
        *,
        compare: bool,
        time_origin_ns: int,
    ) -> None:
        self.rec = rec
        self.divergence = divergence
        self.compare = compare
        self.time_origin_ns = time_origin_ns
        self.divergence_logged = False
        self.translation = _Columns(
            rec,
            "/diff/pose_error/translation",
            rr.Scalars,
            rr.SeriesLines(colors=(214, 39, 40, 255), names="translation (m)", widths=1.5),
        )
        self.heading = _Columns(
            rec,
            "/diff/pose_error/heading",
            rr.Scalars,
            rr.SeriesLines(colors=(148, 103, 189, 255), names="heading (rad)", widths=1.5),
        )
        self.marker = _Columns(
            rec,
            "/diff/pose_error/first_divergence",
            rr.Scalars,
            rr.SeriesPoints(
                colors=DIVERGENCE_COLOUR,
                names="first divergence",
                markers="cross",
                marker_sizes=8.0,
            ),
        )
        self.text = _Columns(rec, "/diff/first_divergence", rr.TextLog)

    def add(self, tick: int, t_ns: int, poses: Mapping[str, Pose2 | None]) -> None:
        t_ns -= self.time_origin_ns
        base, cand = poses.get(BASELINE), poses.get(CANDIDATE)
        error: float | None = None
        if self.compare and base is not None and cand is not None:
            error = math.hypot(cand.x - base.x, cand.y - base.y)
            self.translation.add(tick, t_ns, 1, scalars=np.array([error]))
            self.heading.add(tick, t_ns, 1, scalars=np.array([abs(wrap(cand.a - base.a))]))
        div = self.divergence
        if div is None or self.divergence_logged or tick < div.tick:
            return
        # The first tick at or after the divergence that the runs contain.
        self._log_divergence(div, tick, t_ns, poses)
        if error is not None:
            self.marker.add(tick, t_ns, 1, scalars=np.array([error]))

    def _log_divergence(
        self, div: FirstDivergence, tick: int, t_ns: int, poses: Mapping[str, Pose2 | None]
    ) -> None:
        self.divergence_logged = True
        self.text.add(tick, t_ns, 1, text=[div.describe()], level=["WARN"])
        named = [(name, pose) for name, pose in sorted(poses.items()) if pose is not None]
        if named:
            self.rec.log(
                "/diff/first_divergence",
                rr.Points2D(
                    [[p.x, p.y] for _, p in named],
                    radii=0.2,
                    colors=DIVERGENCE_COLOUR,
                    labels=[f"{name} @ tick {div.tick}" for name, _ in named],
                    draw_order=60.0,
                ),
                static=True,
            )

    def finish(self) -> None:
        div = self.divergence
        if div is not None and not self.divergence_logged:
            # The runs end before the divergence tick: still say where it is.
            self._log_divergence(div, div.tick, round(div.t_s * 1e9), {})
        for buffer in (self.translation, self.heading, self.marker, self.text):
            buffer.flush()


def _aligned(
    runs: Mapping[str, Iterable[TickRecord]],
) -> Iterator[tuple[int, dict[str, TickRecord]]]:
    """Merge the runs by tick index (each in increasing order): ``(index, {run: record})``."""
    iterators = {name: iter(records) for name, records in runs.items()}
    heads: dict[str, TickRecord] = {}
    for name, it in iterators.items():
        first = next(it, None)
        if first is not None:
            heads[name] = first
    while heads:
        index = min(r.tick.index for r in heads.values())
        current = {name: r for name, r in heads.items() if r.tick.index == index}
        yield index, current
        for name in current:
            following = next(iterators[name], None)
            if following is None:
                del heads[name]
            else:
                heads[name] = following


def _blueprint(
    run_names: Sequence[str],
    *,
    compare: bool,
    divergence: FirstDivergence | None,
    vector_map: VectorMap | None,
) -> rrb.Blueprint:
    roots = ["/" + rr.escape_entity_path_part(name) for name in run_names]
    map_name = "Map: " + " vs ".join(run_names)
    if divergence is not None:
        map_name += f" (first divergence: tick {divergence.tick}, {divergence.channel})"
    bounds = None
    if vector_map is not None and vector_map.points.size:
        xmin, ymin, xmax, ymax = vector_map.bounds()
        margin = 0.5
        bounds = rrb.VisualBounds2D(
            x_range=[xmin - margin, xmax + margin], y_range=[ymin - margin, ymax + margin]
        )
    map_view = rrb.Spatial2DView(
        origin="/",
        contents=["/map/**", *(f"{r}/**" for r in roots), "/diff/first_divergence"],
        name=map_name,
        visual_bounds=bounds,
    )
    commands = rrb.Tabs(
        *(
            rrb.TimeSeriesView(
                origin="/", contents=[f"{r}/cmd/{axis}" for r in roots], name=f"Command {axis}"
            )
            for axis in ("vx", "vy", "va")
        ),
        # Measured wall time per step and component (/stack/timing; empty for older logs).
        rrb.TimeSeriesView(
            origin="/", contents=[f"{r}/timing/**" for r in roots], name="Step time (ms)"
        ),
        name="Commands",
    )
    side: list[rrb.Container | rrb.View] = []
    if compare:
        title = "Pose error, candidate vs baseline"
        if divergence is not None:
            title += f" (divergence at tick {divergence.tick})"
        side.append(rrb.TimeSeriesView(origin="/diff/pose_error", name=title))
    side += [
        commands,
        rrb.StateTimelineView(
            origin="/", contents=[f"{r}/state/**" for r in roots], name="FSM states"
        ),
        rrb.TextLogView(
            origin="/",
            contents=[*(f"{r}/fsm" for r in roots), *(f"{r}/events" for r in roots), "/diff/**"],
            name="FSM and events",
        ),
    ]
    if divergence is not None:
        # No rerun release up to 0.46 lets a blueprint place the time cursor; the tick timeline
        # with the ticks around the divergence selected is the closest it offers.
        time_panel = rrb.TimePanel(
            timeline="tick",
            time_selection=rrb.components.AbsoluteTimeRange(
                max(0, divergence.tick - DIVERGENCE_WINDOW_TICKS),
                divergence.tick + DIVERGENCE_WINDOW_TICKS,
            ),
        )
    else:
        time_panel = rrb.TimePanel(timeline="tick")
    return rrb.Blueprint(
        rrb.Horizontal(map_view, rrb.Vertical(*side), column_shares=[3, 2]),
        time_panel,
        collapse_panels=True,
    )


def _sink_call(target: Path, call: Callable[[], None]) -> None:
    """``call()``, a call of rerun's file sink, with its failure (a full disk, which rerun
    raises as a ``RuntimeError``) as an :class:`OutputError` naming ``target``."""
    try:
        call()
    except (RuntimeError, OSError) as err:
        raise OutputError(f"{target}: writing the recording failed: {err}") from err


def write_rrd(
    path: str | os.PathLike[str],
    *,
    vector_map: VectorMap | None,
    waypoints: WaypointGraph | None,
    runs: Mapping[str, Iterable[TickRecord]],
    diff: object = None,
    recording_id: str,
    application_id: str = "pico-replay",
    time_origin_ns: int = 0,
    laser_stride: int = 1,
    trajectory_every: int = 10,
    include_debug: bool = True,
) -> None:
    """Write ``runs`` to the rerun recording ``path`` (atomically: a temporary file then a rename).

    ``runs`` maps run names to tick records in increasing tick order, each iterated once:
    ``{"baseline": ..., "candidate": ...}`` for a replay diff (then ``/diff/pose_error`` is
    filled) or ``{"run": ...}`` for one run. ``diff`` names the first divergence, in any form
    :meth:`FirstDivergence.of` reads. ``sim_time`` is ``t_ns - time_origin_ns`` as a duration;
    pass a robot log's start time so that it starts near zero. Every ``laser_stride``-th beam is
    drawn; the trajectories so far are re-sent every ``trajectory_every`` ticks and at the last.
    Poses and laser points are in the frame of the stack's estimate (``trace.pose``; ground truth,
    then odometry when it has none).
    """
    if not runs:
        raise ValueError("write_rrd needs at least one run")
    clash = RESERVED_ROOTS.intersection(runs)
    if clash:
        raise ValueError(f"run names {sorted(clash)} are reserved for other entities")
    if laser_stride < 1 or trajectory_every < 1:
        raise ValueError(
            f"laser_stride and trajectory_every must be at least 1, got {laser_stride}, "
            f"{trajectory_every}"
        )
    divergence = FirstDivergence.of(diff)
    compare = BASELINE in runs and CANDIDATE in runs
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")

    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    rec.set_log_time_enabled(False)
    blueprint = _blueprint(
        list(runs), compare=compare, divergence=divergence, vector_map=vector_map
    )
    try:
        _sink_call(target, lambda: rec.save(tmp, default_blueprint=blueprint))
        rec.send_recording_name(
            f"{application_id}: {' vs '.join(runs)}"
            + (f", {divergence.describe()}" if divergence else "")
        )
        _log_map(rec, vector_map, waypoints)
        writers = {
            name: _RunWriter(
                rec,
                name,
                waypoints,
                time_origin_ns=time_origin_ns,
                laser_stride=laser_stride,
                trajectory_every=trajectory_every,
                include_debug=include_debug,
                emphasis=1.0 if name == BASELINE else 0.0,
            )
            for name in runs
        }
        differ = (
            _DiffWriter(rec, divergence, compare=compare, time_origin_ns=time_origin_ns)
            if compare or divergence is not None
            else None
        )
        for index, records in _aligned(runs):
            poses = {name: writers[name].add(record) for name, record in records.items()}
            if differ is not None:
                first = next(iter(records.values()))
                differ.add(index, first.tick.t_ns, poses)
        for writer in writers.values():
            writer.finish()
        if differ is not None:
            differ.finish()
        _sink_call(target, rec.flush)
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    rec.disconnect()
    try:
        os.replace(tmp, target)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"{target}: cannot write: {err.strerror or err}") from err
