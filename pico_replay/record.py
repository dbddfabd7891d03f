"""Record a closed-loop simulated run: scenario + stack spec -> one pico log.

The driver is :func:`pico_replay.run.lockstep.simulate`; this module only wraps it (the
Gymnasium-wrapper idea of STYLE.md): it builds the stack from its spec
(:func:`pico_stack.stacks.build.build_stack`), streams every :class:`TickRecord` into a
:class:`~pico_replay.log.writer.LogWriter`, and stores what is needed to replay the run on a
machine that has nothing else: the stack spec, the root seed, the stack's git revision, and the
scenario, map and waypoint graph *as simulated* (after ``map``/``start`` overrides) as JSON
attachments ``scenario.json``, ``map.json`` and ``waypoints.json``.

A component that raises ends the recording with a
:class:`~pico_replay.errors.CrashError` naming it and the tick; the run up to it stays, finished,
at ``<log>.part``.

Stopping early. ``should_stop`` is polled between ticks (the CLI sets it from SIGINT), so the log
ends on a whole tick, is closed normally, and its outcome (derived from the events so far) is
marked ``interrupted``. A ``KeyboardInterrupt`` raised inside the loop is handled the same way, on
a best-effort basis (if it lands inside a write, the last tick may be incomplete).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pico_stack
from pico_replay.bundled import resolve_scenario
from pico_replay.errors import CrashError
from pico_replay.log.metadata import Mission, RunMetadata, Source, git_revision
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.guard import build_guarded
from pico_replay.run.lockstep import simulate
from pico_replay.run.records import Outcome, Stack
from pico_replay.run.timing import (
    ComputeTime,
    ComputeTimeError,
    ComputeTimeKind,
    parse_compute_time,
)
from pico_replay.sim.world import build_world
from pico_replay.timing import COMPUTE_TIME_FIELD, compute_cost, timed
from pico_stack.errors import MapError, ParamError, PicoError, RegistryError
from pico_stack.geometry import Pose2
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import MissionKind, Scenario
from pico_stack.maps.scenario_json import scenario_to_json
from pico_stack.maps.vector_json import vector_map_to_json
from pico_stack.maps.waypoints_json import waypoints_to_json
from pico_stack.stacks.registry import Registry, default_registry
from pico_stack.stacks.spec import StackSpec

__all__ = [
    "MissionStackError",
    "PreparedRun",
    "Progress",
    "RecordError",
    "RecordResult",
    "check_duration",
    "load_scenario",
    "prepare_run",
    "record",
    "scenario_attachments",
    "scenario_compute_time",
    "stack_for",
]


class RecordError(PicoError):
    """A recording cannot start as asked (a bad duration, no stack for the mission)."""


class MissionStackError(RecordError):
    """The scenario's mission has no stack of its own and the caller named none."""


@dataclass(frozen=True, slots=True)
class Progress:
    """Where a recording is: simulated time, its planned end, wall time spent, the FSM state."""

    ticks: int
    sim_s: float
    end_s: float
    wall_s: float
    state: str | None

    @property
    def real_time_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else 0.0


@dataclass(frozen=True, slots=True)
class RecordResult:
    path: Path
    ticks: int
    outcome: Outcome | None
    end_reason: str
    interrupted: bool


def load_scenario(
    path: Path | str, *, map_path: Path | None = None, start: Pose2 | None = None
) -> Scenario:
    """Read a scenario file or bundled scenario (:func:`pico_replay.bundled.resolve_scenario`),
    optionally with another map and a fixed start pose (map frame). The scenario is validated
    against the map and start it will run with, so an override gets every check the file's own
    values get (finite, inside the map and its walls)."""
    pose = None if start is None else (start.x, start.y, start.a)
    return read_scenario(resolve_scenario(path), map_path=map_path, start=pose)


def check_duration(duration_s: float | None) -> None:
    """Refuse a recording length that is not a finite number of seconds > 0."""
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise RecordError(f"--duration {duration_s:g}: must be a finite number of seconds > 0")


def stack_for(
    scenario: Scenario, stack: str | None = None, registry: Registry | None = None
) -> str:
    """The stack a recording of ``scenario`` runs: ``stack`` when given, else the scenario's
    own, else the stack named after its mission. The escape room's is the built-in ``escape``;
    another mission's is used once a stack of that name is registered (looked up by name, so a
    plugin or a later built-in works without a change here). Until then it is an error, so a
    hospital run never silently drives the escape-room stack."""
    if stack is not None:
        return stack
    if scenario.stack is not None:
        return scenario.stack
    mission = scenario.mission.value
    if scenario.mission is MissionKind.escape:
        return "escape"
    reg = registry if registry is not None else default_registry()
    if mission in reg.names("stack")["stack"]:
        return mission
    raise MissionStackError(
        f"{scenario.source or scenario.name}: mission {mission!r} has no stack of its own yet; "
        "pass --stack escape to run the escape-room stack there"
    )


@dataclass(frozen=True, slots=True)
class PreparedRun:
    """A scenario that passed every check a recording makes, with the stack to run on it."""

    spec: StackSpec
    stack: Stack


def prepare_run(
    scenario: Scenario,
    *,
    stack: str | None = None,
    components: Mapping[str, str] | None = None,
    params: Sequence[tuple[str, str]] = (),
    seed: int | None = None,
    registry: Registry | None = None,
) -> PreparedRun:
    """Every check ``pico record`` makes before it simulates (``pico map check`` makes the
    same): the simulator can build the world (a free start pose, or one it can draw), a stack is
    chosen for the mission (:func:`stack_for`), and the stack builds with the parameters.
    Raises a ``PicoError`` subclass naming what is wrong."""
    build_world(scenario)
    _check_scenario_stack(scenario, registry)
    spec = StackSpec(
        stack=stack_for(scenario, stack, registry),
        components=tuple(sorted((components or {}).items())),
        params=(*scenario.params, *params),
        seed=scenario.seed if seed is None else seed,
    )
    robot_stack = build_guarded(
        spec,
        known_map=scenario.map,
        waypoints=scenario.waypoints,
        mission=scenario.cabinet_order,
        registry=registry,
    )
    return PreparedRun(spec, robot_stack)


def scenario_attachments(scenario: Scenario) -> dict[str, bytes]:
    """The JSON attachments that let a log rebuild ``scenario`` on its own. Its compute-time
    model is left out: the one a run used is in the log's metadata (``compute_time``), and the
    scenario stays readable by the ``pico_stack`` of older revisions (``pico replay --rev``)."""
    if getattr(scenario, "compute_time", None) is not None:
        scenario = dataclasses.replace(scenario, compute_time=None)
    out = {
        "scenario.json": scenario_to_json(scenario, "map.json", "waypoints.json").encode(),
        "map.json": vector_map_to_json(scenario.map).encode(),
    }
    if scenario.waypoints is not None:
        out["waypoints.json"] = waypoints_to_json(scenario.waypoints, "map.json").encode()
    return out


def _mission(kind: MissionKind) -> Mission | None:
    try:
        return Mission(kind.value)
    except ValueError:
        return None


def _check_scenario_stack(scenario: Scenario, registry: Registry | None) -> None:
    """The scenario's own ``stack``, ``params`` and ``compute_time`` are valid; errors name the
    scenario file."""
    label = scenario.source or scenario.name
    try:
        StackSpec(params=scenario.params).resolved_params()
    except ParamError as err:
        raise MapError(f"{label}: params: {err}") from err
    scenario_compute_time(scenario)
    if scenario.stack is not None:
        try:
            (registry if registry is not None else default_registry()).resolve(
                "stack", scenario.stack
            )
        except RegistryError as err:
            raise MapError(f"{label}: stack: {err}") from err


def scenario_compute_time(scenario: Scenario) -> ComputeTime | None:
    """The compute-time model ``scenario`` asks for (``None``: none named); a bad one is a
    :class:`MapError` naming the file and the field. ``recorded`` is refused: a scenario cannot
    name the log to take the times from."""
    text = getattr(scenario, "compute_time", None)  # (a pico_stack from before the field)
    if text is None:
        return None
    label = scenario.source or scenario.name
    try:
        model = parse_compute_time(text)
    except ComputeTimeError as err:
        raise MapError(f"{label}: compute_time: {err}") from err
    if model.kind is ComputeTimeKind.recorded:
        raise MapError(
            f"{label}: compute_time: {text!r}: a scenario cannot name a log; "
            f"use pico record --compute-time {text}"
        )
    return model


def record(
    scenario: Scenario,
    out: Path,
    *,
    stack: str | None = None,
    components: Mapping[str, str] | None = None,
    params: Sequence[tuple[str, str]] = (),
    seed: int | None = None,
    duration_s: float | None = None,
    force: bool = False,
    compression: Compression = Compression.zstd,
    progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    prepared: PreparedRun | None = None,
    compute_time: ComputeTime | None = None,
) -> RecordResult:
    """Simulate ``scenario`` with the stack the arguments describe and log the run to ``out``.

    ``stack`` defaults as :func:`stack_for` says; ``params`` are ``(dotted key, value)``
    overrides applied after the scenario's own; ``seed`` defaults to the scenario's. A caller
    that has already run :func:`prepare_run` with these arguments passes its result as
    ``prepared``. ``compute_time`` is the compute-time model (default: the scenario's, else
    ``none``); it is stored in the log's metadata, and every step's measured time and charged
    cost go to ``/stack/timing``. Raises ``PicoError`` subclasses for a bad duration, spec,
    scenario, compute-time log or an existing output.
    """
    check_duration(duration_s)
    model = compute_time or scenario_compute_time(scenario) or ComputeTime()
    cost = compute_cost(model)
    if prepared is None:
        prepared = prepare_run(
            scenario, stack=stack, components=components, params=params, seed=seed
        )
    spec = prepared.spec
    robot_stack = timed(prepared.stack)
    root_seed = spec.seed
    commit, dirty = git_revision(Path(pico_stack.__file__).parent)
    metadata = RunMetadata(
        source=Source.sim,
        scenario=scenario.name,
        mission=_mission(scenario.mission),
        seed=root_seed,
        stack=spec.to_dict(),
        git_commit=commit,
        git_dirty=dirty,
        # A re-simulation of this run (closed-loop replay) ends where the recording did.
        extra={
            **({"duration_s": repr(float(duration_s))} if duration_s is not None else {}),
            COMPUTE_TIME_FIELD: str(model),
        },
    )
    end_s = scenario.time_limit_s if duration_s is None else min(duration_s, scenario.time_limit_s)
    run = simulate(scenario, robot_stack, seed=root_seed, duration_s=duration_s, compute=cost)
    started = time.perf_counter()
    interrupted = False
    with LogWriter(
        out,
        metadata=metadata,
        attachments=scenario_attachments(scenario),
        force=force,
        compression=compression,
    ) as writer:
        try:
            for tick_record in run:
                writer.write_tick(tick_record)
                if progress is not None:
                    fsm = tick_record.trace.fsm
                    progress(
                        Progress(
                            ticks=writer.tick_count,
                            sim_s=tick_record.tick.t_ns / 1e9,
                            end_s=end_s,
                            wall_s=time.perf_counter() - started,
                            state=fsm.state if fsm is not None else None,
                        )
                    )
                if should_stop is not None and should_stop():
                    interrupted = True
                    break
        except KeyboardInterrupt:
            interrupted = True
        except PicoError as err:
            if err.exit_code != 4:
                raise
            # The writer finishes the run so far at its .part (see LogWriter), for inspection.
            raise CrashError(f"{err}; the run up to it is kept in {writer.part}") from err
        # Interrupted: the writer derives a best-effort outcome from the events so far.
        path = writer.close(None if interrupted else run.outcome, interrupted=interrupted)
    return RecordResult(
        path=path,
        ticks=writer.tick_count,
        outcome=writer.outcome,
        end_reason="interrupted" if interrupted else (run.end_reason or "unknown"),
        interrupted=interrupted,
    )
