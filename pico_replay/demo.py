"""The main job on bundled defaults: the post-challenge story of the 2020 escape room.

Group 6's robot looped in FollowWall during the 2020 escape-room challenge; lowering
``MIN_LINE_LENGTH`` from 50 to 20 points was the fix (Mobile Robot Control 2020, group 6 wiki).
The demo records that run in the simulator with 50, replays its recorded laser and odometry ticks
through the stack with 20 and diffs the two (the first tick where the decisions part), re-simulates
the scenario with 20 (closed loop: the robot now escapes), and writes the diff as JSON and both
runs as a rerun recording.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pico_replay.bundled import bundled_scenario
from pico_replay.diff import diff_runs
from pico_replay.diff.verdict import DiffResult
from pico_replay.errors import OutputError, PicoError
from pico_replay.files import atomic_write
from pico_replay.log.reader import LogReader
from pico_replay.record import load_scenario, record
from pico_replay.replay import Side, known_world, recorded_side, run_side
from pico_replay.report import dumps
from pico_replay.run.records import Outcome

__all__ = ["STORY_SCENARIO", "DemoResult", "run_demo"]

#: The parameter the 2020 story is about, and its value on the day and after the fix.
STORY_KEY = "perception.min_line_length"
STUCK, FIXED = "50", "20"
#: The bundled scenario of the 2020 failure (see maps/escape_failure2020/README.md).
STORY_SCENARIO = "escape_failure2020/min_line_length_50"


@dataclass(frozen=True, slots=True)
class DemoResult:
    """Where the demo wrote its files and what it found."""

    stuck_log: Path
    fixed_log: Path
    diff_json: Path
    rrd: Path
    recorded: Outcome | None
    closed_loop: Outcome | None
    open_loop: DiffResult
    verdict: DiffResult


def run_demo(
    out_dir: Path, *, force: bool = False, say: Callable[[str], None] = print
) -> DemoResult:
    """Run the demo into ``out_dir`` (created); ``say`` receives one line per step."""
    from pico_replay.rerun_view import write_rrd

    scenario_path = bundled_scenario(STORY_SCENARIO)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: is not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{out_dir}: cannot create the folder: {err.strerror or err}") from err
    stuck_log, fixed_log = out_dir / "stuck.mcap", out_dir / "fixed.mcap"
    diff_json, rrd = out_dir / "diff.json", out_dir / "diff.rrd"
    if not force:
        for path in (stuck_log, fixed_log, diff_json, rrd):
            if path.exists():
                raise PicoError(f"{path}: exists already (use --force to overwrite)")

    scenario = load_scenario(scenario_path)
    say(f"1/4 recording {scenario.name} ({STORY_KEY}={STUCK}) in the simulator ...")
    rec = record(scenario, stuck_log, params=[(STORY_KEY, STUCK)], force=force)
    say(f"    {stuck_log}: {rec.ticks} ticks, {_outcome(rec.outcome)}")

    fix = Side(params=((STORY_KEY, FIXED),))
    say(f"2/4 replaying its ticks open-loop with {STORY_KEY}={FIXED} and diffing ...")
    baseline = recorded_side(stuck_log)
    candidate = run_side(stuck_log, fix)
    open_loop = diff_runs(baseline.records, candidate.records)
    first = open_loop.first_divergence
    if first is not None:
        say(
            f"    first divergence at tick {first.tick} (t = {first.t_s:.2f} s) in {first.channel}:"
            f" recorded {_value(first.baseline)} -> replayed {_value(first.candidate)}"
        )

    say(f"3/4 re-simulating the scenario with {STORY_KEY}={FIXED} (closed loop) ...")
    fixed = run_side(stuck_log, fix, closed_loop=True, out=fixed_log, force=force)
    outcomes = None
    if baseline.outcome is not None and fixed.outcome is not None:
        outcomes = (baseline.outcome, fixed.outcome)
    verdict = diff_runs(
        baseline.records, fixed.records, closed_loop=outcomes, judge=("closed_loop",)
    )
    say(f"    {fixed_log}: {_outcome(fixed.outcome)}")
    atomic_write(diff_json, dumps(verdict) + "\n")

    say(f"4/4 writing {rrd} (recorded run = baseline, replay with {FIXED} = candidate) ...")
    with LogReader(stuck_log) as reader:
        world = known_world(reader)
        origin = reader.summary().start_ns or 0
    write_rrd(
        rrd,
        vector_map=world.vector_map,
        waypoints=world.waypoints,
        runs={"baseline": baseline.records, "candidate": candidate.records},
        diff={"tick": first.tick, "t_s": first.t_s, "channel": first.channel} if first else None,
        recording_id="pico-demo",
        time_origin_ns=origin,
    )
    return DemoResult(
        stuck_log, fixed_log, diff_json, rrd, rec.outcome, fixed.outcome, open_loop, verdict
    )


def _value(value: object) -> str:
    """A diverging value as a person reads it: a command as ``vx 0, vy 0, va +1.2``."""
    if isinstance(value, dict) and {"vx", "vy", "va"} <= value.keys():
        return ", ".join(f"{axis} {value[axis]:+.3g}" for axis in ("vx", "vy", "va"))
    return str(value)


def _outcome(outcome: Outcome | None) -> str:
    if outcome is None:
        return "no outcome"
    verb = "escaped" if outcome.escaped else "did not escape"
    return f"{verb} after {outcome.time_s:.1f} s simulated, {outcome.collisions} collision(s)"
