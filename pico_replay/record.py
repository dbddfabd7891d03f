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
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pico_stack
from pico_replay.errors import CrashError, PicoError
from pico_replay.log.metadata import Mission, RunMetadata, Source, git_revision
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.guard import build_guarded
from pico_replay.run.lockstep import simulate
from pico_replay.run.records import Outcome
from pico_stack.geometry import Pose2
from pico_stack.maps.files import read_map, read_scenario
from pico_stack.maps.model import MissionKind, Scenario
from pico_stack.maps.scenario_json import scenario_to_json
from pico_stack.maps.vector_json import vector_map_to_json
from pico_stack.maps.waypoints_json import waypoints_to_json
from pico_stack.stacks.spec import StackSpec

__all__ = ["Progress", "RecordResult", "load_scenario", "record", "scenario_attachments"]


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
    path: Path, *, map_path: Path | None = None, start: Pose2 | None = None
) -> Scenario:
    """Read a scenario file, optionally with another map and a fixed start pose (map frame)."""
    scenario = read_scenario(path)
    if map_path is not None:
        scenario = dataclasses.replace(scenario, map=read_map(map_path))
    if start is not None:
        scenario = dataclasses.replace(scenario, start=start)
    return scenario


def scenario_attachments(scenario: Scenario) -> dict[str, bytes]:
    """The JSON attachments that let a log rebuild ``scenario`` on its own."""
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
) -> RecordResult:
    """Simulate ``scenario`` with the stack the arguments describe and log the run to ``out``.

    ``stack`` defaults to the scenario's stack, else ``"escape"``; ``params`` are ``(dotted key,
    value)`` overrides applied after the scenario's own; ``seed`` defaults to the scenario's.
    Raises ``PicoError`` subclasses for bad specs, scenarios or an existing output.
    """
    root_seed = scenario.seed if seed is None else seed
    spec = StackSpec(
        stack=stack or scenario.stack or "escape",
        components=tuple(sorted((components or {}).items())),
        params=(*scenario.params, *params),
        seed=root_seed,
    )
    robot_stack = build_guarded(
        spec,
        known_map=scenario.map,
        waypoints=scenario.waypoints,
        mission=scenario.cabinet_order,
    )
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
        extra={"duration_s": repr(float(duration_s))} if duration_s is not None else {},
    )
    end_s = scenario.time_limit_s if duration_s is None else min(duration_s, scenario.time_limit_s)
    run = simulate(scenario, robot_stack, seed=root_seed, duration_s=duration_s)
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
