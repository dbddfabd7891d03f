"""The rerun view: what a user opens after ``pico view`` or ``pico replay --diff`` must show the
map, both runs, their difference and the first divergence, and read back as written."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rerun.chunk import RrdReader

from pico_replay.rerun_view import FirstDivergence, link_cost_colours, state_colour, write_rrd
from pico_replay.run.records import EventKind, SimEvent, TickRecord
from pico_stack.frames import (
    Command,
    DebugGeometry,
    FsmStatus,
    LaserScan,
    LinkCosts,
    Odometry,
    PoseEstimate,
    Tick,
    Trace,
)
from pico_stack.geometry import Pose2
from pico_stack.maps.model import Cabinet, Door, VectorMap, WaypointGraph

RERUN = Path(sys.executable).parent / "rerun"
DT_NS = 50_000_000
N_TICKS = 6
DIVERGENCE = {"tick": 3, "t_s": 0.15, "channel": "pose", "baseline": [1.0], "candidate": [1.5]}


def _map() -> VectorMap:
    return VectorMap(
        name="box",
        points=np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]),
        walls=np.array([[0, 1], [1, 2], [2, 3], [3, 0]]),
        cabinets=(Cabinet(0, np.array([[3.0, 2.0], [3.4, 2.0], [3.4, 2.4], [3.0, 2.4]])),),
        doors=(Door(0, np.array([2.0, 3.0]), 0.0, 1.0, 0.1),),
    )


def _graph() -> WaypointGraph:
    return WaypointGraph(
        positions=np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]),
        links=np.array([[0, 1], [1, 2]]),
    )


def _scan(t_ns: int) -> LaserScan:
    # Beams at -pi/2, 0, +pi/2; the last one reports no return (below range_min).
    ranges = np.array([1.0, 2.0, 0.0], dtype=np.float32)
    return LaserScan(t_ns, -math.pi / 2, math.pi / 2, 0.01, 10.0, ranges)


def _run(*, candidate: bool) -> Iterator[TickRecord]:
    """Six ticks driving along x. The candidate's estimate jumps 0.5 m in y from tick 3 on, and its
    FSM enters ``drive`` one tick later than the baseline's."""
    edges = np.array([[0, 1], [1, 2]], dtype=np.int32)
    for i in range(N_TICKS):
        t_ns = i * DT_NS
        x = 1.0 + 0.1 * i
        y = 1.0 + (0.5 if candidate and i >= 3 else 0.0)
        a = math.pi / 2 + (0.2 if candidate and i >= 3 else 0.0)
        if i < (4 if candidate else 3):
            fsm = FsmStatus("main", "explore", None)
        else:
            fsm = FsmStatus("main", "drive", "saw_door")
        # Costs change at tick 2 (link 1-2 blocked) and stay.
        costs = np.array([1.0, 1.0]) if i < 2 else np.array([1.0, math.inf])
        path = (0, 1, 2) if i < 2 else (0, 1)
        debug = DebugGeometry(setpoint_in_robot=np.array([1.0, 0.0])) if i == 1 else None
        yield TickRecord(
            tick=Tick(i, t_ns, _scan(t_ns) if i % 2 == 0 else None, Odometry(t_ns, x, 1.0, 0.0)),
            command=Command(vx=0.1 * i, vy=0.0, va=-0.05 * i, speak="hello" if i == 5 else None),
            trace=Trace(
                pose=PoseEstimate(x, y, a, frame="map"),
                fsm=fsm,
                links=LinkCosts(edges, costs, path),
                debug=debug,
            ),
            ground_truth=Pose2(x, 1.0, math.pi / 2),
            events=(SimEvent(t_ns, EventKind.collision, "wall 2"),) if i == 4 else (),
        )


def _write_diff(path: Path, **kwargs: Any) -> None:
    write_rrd(
        path,
        vector_map=_map(),
        waypoints=_graph(),
        runs={"baseline": _run(candidate=False), "candidate": _run(candidate=True)},
        diff=DIVERGENCE,
        recording_id="test-diff",
        **kwargs,
    )


class Rrd:
    """The recording store of an .rrd, indexed by entity."""

    def __init__(self, path: Path) -> None:
        self.chunks = list(RrdReader(path).stream().to_chunks())

    @property
    def entities(self) -> set[str]:
        return {c.entity_path for c in self.chunks}

    def timelines(self) -> set[str]:
        names: set[str] = set()
        for c in self.chunks:
            names.update(c.to_record_batch().schema.names)
        return names

    def rows(self, entity: str, column: str, index: str = "tick") -> list[tuple[int, Any]]:
        out: list[tuple[int, Any]] = []
        for c in self.chunks:
            if c.entity_path != entity or c.is_static:
                continue
            rb = c.to_record_batch()
            if column not in rb.schema.names:
                continue
            times = rb.column(index)
            if str(times.type).startswith("duration"):
                times = times.cast("int64")
            out += zip(times.to_pylist(), rb.column(column).to_pylist(), strict=True)
        return sorted(out, key=lambda row: row[0])

    def static(self, entity: str, column: str) -> Any:
        for c in self.chunks:
            rb = c.to_record_batch()
            if c.entity_path == entity and c.is_static and column in rb.schema.names:
                return rb.column(column).to_pylist()[0]
        raise KeyError(f"{entity}:{column}")


def _packed(rgba: tuple[int, int, int, int]) -> int:
    r, g, b, a = rgba
    return (r << 24) | (g << 16) | (b << 8) | a


def _cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "CI": "true"}
    return subprocess.run(
        [str(RERUN), *map(str, args)], capture_output=True, text=True, env=env, check=False
    )


@pytest.fixture(scope="module")
def diff_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "diff.rrd"
    _write_diff(path)
    return path


@pytest.fixture(scope="module")
def rrd(diff_rrd: Path) -> Rrd:
    return Rrd(diff_rrd)


def test_map_is_static(rrd: Rrd) -> None:
    walls = rrd.static("/map/walls", "LineStrips2D:strips")
    assert len(walls) == 4
    assert walls[0] == [[0.0, 0.0], [4.0, 0.0]]
    assert len(rrd.static("/map/cabinets", "LineStrips2D:strips")) == 1
    fronts = rrd.static("/map/cabinets/fronts", "LineStrips2D:strips")
    np.testing.assert_allclose(fronts, [[[3.0, 2.0], [3.4, 2.0]]], atol=1e-6)
    door = rrd.static("/map/doors", "LineStrips2D:strips")[0]
    assert len(door) == 5  # a closed box
    assert rrd.static("/map/waypoints", "Points2D:positions") == [[1, 1], [2, 1], [2, 2]]
    assert len(rrd.static("/map/waypoints/links", "LineStrips2D:strips")) == 2
    assert not rrd.rows("/map/walls", "LineStrips2D:strips")


def test_laser_is_drawn_in_the_map_frame_at_the_estimate(rrd: Rrd) -> None:
    rows = rrd.rows("/baseline/laser", "Points2D:positions")
    assert [tick for tick, _ in rows] == [0, 2, 4]
    tick0 = np.array(rows[0][1])
    # Pose (1, 1, pi/2): the beam at -pi/2 (robot right) lands at +x, the one at 0 ahead at +y;
    # the no-return beam is dropped.
    np.testing.assert_allclose(tick0, [[2.0, 1.0], [1.0, 3.0]], atol=1e-6)
    cand4 = np.array(rrd.rows("/candidate/laser", "Points2D:positions")[2][1])
    c, s = math.cos(math.pi / 2 + 0.2), math.sin(math.pi / 2 + 0.2)
    np.testing.assert_allclose(cand4[1], [1.4 + 2 * c, 1.5 + 2 * s], atol=1e-6)


def test_trajectories(rrd: Rrd) -> None:
    poses = rrd.rows("/candidate/pose", "Points2D:positions")
    assert len(poses) == N_TICKS
    np.testing.assert_allclose(poses[3][1], [[1.3, 1.5]], atol=1e-6)
    path = rrd.rows("/baseline/pose/path", "LineStrips2D:strips")
    # Throttled: the first tick, then the last one so the path ends where the run ends.
    assert [tick for tick, _ in path] == [0, N_TICKS - 1]
    assert len(path[-1][1][0]) == N_TICKS
    truth = rrd.rows("/baseline/ground_truth/path", "LineStrips2D:strips")
    np.testing.assert_allclose(truth[-1][1][0][-1], [1.5, 1.0], atol=1e-6)
    assert len(rrd.rows("/baseline/pose/heading", "Arrows2D:vectors")) == N_TICKS


def test_fsm_text_and_lanes(rrd: Rrd) -> None:
    texts = rrd.rows("/baseline/fsm", "TextLog:text")
    assert texts == [(0, ["main: ∅ → explore"]), (3, ["main: explore → drive (saw_door)"])]
    assert [t for t, _ in rrd.rows("/candidate/fsm", "TextLog:text")] == [0, 4]
    lanes = rrd.rows("/candidate/state/main", "StateChange:state")
    assert lanes == [(0, ["explore"]), (4, ["drive"])]
    config = {
        run: dict(
            zip(
                rrd.static(f"/{run}/state/main", "StateConfiguration:values"),
                rrd.static(f"/{run}/state/main", "StateConfiguration:colors"),
                strict=True,
            )
        )
        for run in ("baseline", "candidate")
    }
    assert config["baseline"] == config["candidate"]
    assert config["baseline"]["drive"] == _packed(state_colour("drive"))
    colours = [c[0] for _, c in rrd.rows("/baseline/fsm", "TextLog:color")]
    assert colours == [_packed(state_colour("explore")), _packed(state_colour("drive"))]


def test_pose_error_and_commands(rrd: Rrd) -> None:
    translation = [v[0] for _, v in rrd.rows("/diff/pose_error/translation", "Scalars:scalars")]
    np.testing.assert_allclose(translation, [0, 0, 0, 0.5, 0.5, 0.5], atol=1e-12)
    heading = [v[0] for _, v in rrd.rows("/diff/pose_error/heading", "Scalars:scalars")]
    np.testing.assert_allclose(heading, [0, 0, 0, 0.2, 0.2, 0.2], atol=1e-12)
    vx = rrd.rows("/baseline/cmd/vx", "Scalars:scalars")
    np.testing.assert_allclose([v[0] for _, v in vx], [0.1 * i for i in range(N_TICKS)])
    va = rrd.rows("/candidate/cmd/va", "Scalars:scalars")
    np.testing.assert_allclose(va[-1][1], [-0.25])
    assert rrd.static("/baseline/cmd/vx", "SeriesLines:names") == ["baseline vx (m/s)"]


def test_links_and_plan_on_change(rrd: Rrd) -> None:
    strips = rrd.rows("/baseline/links", "LineStrips2D:strips")
    assert [tick for tick, _ in strips] == [0, 2]
    assert strips[1][1] == [[[1, 1], [2, 1]], [[2, 1], [2, 2]]]
    colours = rrd.rows("/baseline/links", "LineStrips2D:colors")[1][1]
    expected = link_cost_colours(np.array([1.0, math.inf]), np.array([1.0, 1.0]))
    assert colours == [_packed(tuple(int(v) for v in row)) for row in expected]  # type: ignore[arg-type]
    plan = rrd.rows("/baseline/plan", "LineStrips2D:strips")
    assert plan == [(0, [[[1, 1], [2, 1], [2, 2]]]), (2, [[[1, 1], [2, 1]]])]


def test_first_divergence(rrd: Rrd) -> None:
    assert rrd.rows("/diff/first_divergence", "TextLog:level") == [(3, ["WARN"])]
    (tick, text), *_ = rrd.rows("/diff/first_divergence", "TextLog:text")
    assert tick == 3
    assert "tick 3" in text[0]
    assert "pose" in text[0]
    marker = np.array(rrd.static("/diff/first_divergence", "Points2D:positions"))
    np.testing.assert_allclose(marker, [[1.3, 1.0], [1.3, 1.5]], atol=1e-6)  # baseline, candidate
    on_plot = rrd.rows("/diff/pose_error/first_divergence", "Scalars:scalars")
    assert on_plot == [(3, [pytest.approx(0.5)])]


def test_events_and_debug_geometry(rrd: Rrd) -> None:
    events = rrd.rows("/baseline/events", "TextLog:text")
    assert events == [(4, ["collision: wall 2"]), (5, ["speak: hello"])]
    assert rrd.rows("/baseline/events", "TextLog:level")[0] == (4, ["WARN"])
    setpoint = rrd.rows("/baseline/debug/setpoint", "Points2D:positions")
    # (1, 0) ahead of the robot at (1.1, 1, pi/2) is (1.1, 2) in the map.
    np.testing.assert_allclose(setpoint[0][1], [[1.1, 2.0]], atol=1e-6)


def test_timelines_are_tick_and_sim_time_only(rrd: Rrd) -> None:
    names = rrd.timelines()
    assert "log_time" not in names
    assert {"tick", "sim_time"} <= names
    times = rrd.rows("/baseline/cmd/vx", "Scalars:scalars", index="sim_time")
    assert [t for t, _ in times] == [i * DT_NS for i in range(N_TICKS)]
    # No wall-clock start time among the recording properties either.
    properties = [c for c in rrd.chunks if c.entity_path == "/__properties"]
    assert all(
        "RecordingInfo:start_time" not in c.to_record_batch().schema.names for c in properties
    )


def test_blueprint_selects_the_divergence(diff_rrd: Path) -> None:
    reader = RrdReader(diff_rrd)
    (recording,) = reader.recordings()
    assert (recording.application_id, recording.recording_id) == ("pico-replay", "test-diff")
    (blueprint,) = reader.blueprints()
    panel: dict[str, Any] = {}
    names: list[str] = []
    for chunk in reader.stream(store=blueprint).to_chunks():
        rb = chunk.to_record_batch()
        for column in rb.schema.names:
            if column.startswith("TimePanelBlueprint:"):
                panel[column] = rb.column(column).to_pylist()[0]
            if column == "ViewBlueprint:display_name":
                names += [n for row in rb.column(column).to_pylist() for n in row]
    assert panel["TimePanelBlueprint:timeline"] == ["tick"]
    (selection,) = panel["TimePanelBlueprint:time_selection"]
    assert selection["min"] <= DIVERGENCE["tick"] <= selection["max"]
    assert any("tick 3" in name for name in names)
    assert {"FSM states", "FSM and events", "Command vx"} <= set(names)


def test_rerun_verifies_the_file(diff_rrd: Path) -> None:
    result = _cli("rrd", "verify", diff_rrd)
    assert result.returncode == 0, result.stderr


def test_same_input_gives_the_same_recording(diff_rrd: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.rrd"
    _write_diff(again)
    assert _cli("rrd", "compare", diff_rrd, again).returncode == 0
    other = tmp_path / "other.rrd"
    _write_diff(other, laser_stride=2)
    assert _cli("rrd", "compare", diff_rrd, other).returncode != 0


def test_single_run(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    write_rrd(
        path,
        vector_map=None,
        waypoints=None,
        runs={"run": _run(candidate=False)},
        recording_id="single",
    )
    rrd = Rrd(path)
    assert not any(e.startswith(("/diff", "/map", "/baseline")) for e in rrd.entities)
    assert len(rrd.rows("/run/laser", "Points2D:positions")) == 3
    assert "/run/links" not in rrd.entities  # no graph to draw the links on
    assert [t for t, _ in rrd.rows("/run/fsm", "TextLog:text")] == [0, 3]


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    def broken() -> Iterator[TickRecord]:
        yield from _run(candidate=False)
        raise RuntimeError("log truncated")

    path = tmp_path / "out.rrd"
    with pytest.raises(RuntimeError, match="truncated"):
        write_rrd(path, vector_map=None, waypoints=None, runs={"run": broken()}, recording_id="x")
    assert list(tmp_path.iterdir()) == []


def test_rejects_reserved_run_names(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="reserved"):
        write_rrd(
            tmp_path / "x.rrd", vector_map=None, waypoints=None, runs={"map": []}, recording_id="x"
        )


class _Report:
    """Shaped like the diff engine's summary: an attribute holding the divergence."""

    def __init__(self, first: object) -> None:
        self.first_divergence = first


class _FirstDivergence:
    tick = 7
    t_s = 0.35
    channel = "fsm"
    baseline = "explore"
    candidate = "drive"


@pytest.mark.parametrize(
    "diff",
    [
        {"tick": 7, "t_s": 0.35, "channel": "fsm", "baseline": "explore", "candidate": "drive"},
        {
            "verdict": "regression",
            "first_divergence": {
                "tick": 7,
                "t_s": 0.35,
                "channel": "fsm",
                "baseline": "explore",
                "candidate": "drive",
            },
        },
        _FirstDivergence(),
        _Report(_FirstDivergence()),
    ],
)
def test_divergence_forms(diff: object) -> None:
    assert FirstDivergence.of(diff) == FirstDivergence(7, 0.35, "fsm", "explore", "drive")


def test_divergence_absent_or_malformed() -> None:
    assert FirstDivergence.of(None) is None
    assert FirstDivergence.of({"verdict": "pass", "first_divergence": None}) is None
    structured = FirstDivergence.of({"tick": 1, "t_s": 0.0, "channel": "x", "baseline": [1, 2]})
    assert structured is not None
    assert structured.baseline == "[1, 2]"
    with pytest.raises(ValueError, match="channel"):
        FirstDivergence.of({"tick": 1, "t_s": 0.0})


def test_link_cost_colours() -> None:
    colours = link_cost_colours(np.array([2.0, 6.0, 4.0, math.inf]), np.array([2.0, 2.0, 2.0, 1.0]))
    assert tuple(colours[0]) == (44, 160, 44, 255)  # at its length: green
    assert tuple(colours[1]) == (214, 39, 40, 255)  # three times: red
    assert tuple(colours[2]) == (240, 200, 40, 255)  # twice: yellow
    assert tuple(colours[3]) == (20, 20, 20, 255)  # blocked


def test_state_colour_is_stable() -> None:
    script = "from pico_replay.rerun_view import state_colour; print(state_colour('explore'))"
    child = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONHASHSEED": "123"},
    )
    assert child.stdout.strip() == str(state_colour("explore"))
