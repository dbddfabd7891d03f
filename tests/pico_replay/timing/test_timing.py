"""Time as an input: step timing in every log, compute-time models, ``pico profile``."""

from __future__ import annotations

import dataclasses
import itertools
import json
import re
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from pico_replay.record import load_scenario, prepare_run, record
from pico_replay.run.compute import ComputeCost, RateSchedule
from pico_replay.run.lockstep import simulate
from pico_replay.run.scripted import CommandScript
from pico_replay.run.timing import (
    ComputeTime,
    ComputeTimeError,
    ComputeTimeKind,
    StepTiming,
    TimedStack,
    parse_compute_time,
)
from pico_replay.sim import cycle_time_ns, cycles_until
from pico_replay.timing import timed
from pico_stack.errors import MapError
from pico_stack.frames import Command, Tick, Trace
from pico_stack.geometry import Pose2
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import Scenario
from tests.pico_replay.log.log_support import untimed_messages
from tests.pico_replay.run.test_lockstep import scenario

MAPS = Path(__file__).resolve().parents[3] / "maps"
FAILURE = MAPS / "escape_failure2020" / "min_line_length_20.scenario.json"


def test_compute_time_text_round_trips_and_bad_text_says_why() -> None:
    for text, model in [
        ("none", ComputeTime()),
        ("fixed:80ms", ComputeTime(ComputeTimeKind.fixed, fixed_ns=80_000_000)),
        ("fixed:0.15s", ComputeTime(ComputeTimeKind.fixed, fixed_ns=150_000_000)),
        ("measured", ComputeTime(ComputeTimeKind.measured)),
        ("measured:x2.5", ComputeTime(ComputeTimeKind.measured, factor=2.5)),
        ("recorded:a.mcap", ComputeTime(ComputeTimeKind.recorded, log="a.mcap")),
    ]:
        assert parse_compute_time(text) == model
        assert parse_compute_time(str(model)) == model
    for bad, says in [
        ("slow", "expected none"),
        ("fixed:80", "with a unit"),
        ("fixed:0.5ns", "finer than a nanosecond"),
        ("fixed:2h", "with a unit"),
        ("measured:x0", "factor must be > 0"),
        ("measured:3", "measured:xF"),
        ("recorded", "needs the log"),
        ("none:1", "no argument"),
    ]:
        with pytest.raises(ComputeTimeError, match=says):
            parse_compute_time(bad)


def test_rate_schedule_is_the_plain_grid_when_free_and_ros_rate_when_late() -> None:
    free = RateSchedule(30.0)
    assert [free.after(0) for _ in range(3)] == [33_333_333, 66_666_666, 100_000_000]
    late = RateSchedule(20.0)
    # ros::Rate: late by less than a period -> start at once and try to catch up; by more than
    # a period -> the schedule restarts at the end of the late step.
    assert late.after(70_000_000) == 70_000_000  # expected 50 ms: no sleep
    assert late.after(70_000_000) == 140_000_000  # expected 100 ms: no sleep
    assert late.after(10_000_000) == 150_000_000  # caught up: sleeps to 150 ms
    assert late.after(200_000_000) == 350_000_000  # 150 ms late: reset to 350 ms
    assert late.after(0) == 400_000_000


class _Clock:
    """A fake clock that advances a fixed step per reading."""

    def __init__(self, step_ns: int) -> None:
        self.now = 0
        self.step_ns = step_ns

    def __call__(self) -> int:
        self.now += self.step_ns
        return self.now


def test_timed_stack_times_each_component_with_the_injected_clock(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from pico_stack.stacks import StackSpec, build_stack

    def forbidden(*_: object) -> float:
        raise AssertionError("pico_stack read the wall clock")

    for name in ("time", "monotonic", "perf_counter", "perf_counter_ns", "time_ns"):
        monkeypatch.setattr(time, name, forbidden)
    stack = build_stack(StackSpec())
    wrapped = TimedStack(stack, _Clock(1_000))
    wrapped.step(Tick(0, 0, None, None))  # no scan: perception is not called
    timing = wrapped.last_timing
    assert timing is not None
    assert [name for name, _ in timing.components] == [
        "perception",
        "world_model",
        "monitor",
        "strategy",
        "control",
    ]
    # one reading at the start and one after each called component (1 us apart each): every
    # called component gets the time since the previous reading, the step spans them all
    assert dict(timing.components) == {
        "perception": 0,
        "world_model": 1_000,
        "monitor": 1_000,
        "strategy": 1_000,
        "control": 1_000,
    }
    assert timing.total_ns == 5_000
    assert wrapped.fsm_state is stack.fsm_state  # attributes read through
    assert stack.perception is not wrapped.stack.perception  # the original is left alone


def test_a_stack_without_timed_components_is_timed_as_a_whole() -> None:
    script = CommandScript([Command(vx=0.1)])  # (not a dataclass, names no components)
    wrapped = TimedStack(script, _Clock(7))
    assert wrapped.step(Tick(0, 0, None, None)) == (Command(vx=0.1), Trace())
    assert wrapped.last_timing == StepTiming(7)
    assert wrapped.ticks == script.ticks  # the same stack, stepped through the wrapper


class SleepyStack:
    """A stack whose every step sleeps ``sleep_s`` of wall time (a slow computer)."""

    def __init__(self, sleep_s: float) -> None:
        self.sleep_s = sleep_s

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        time.sleep(self.sleep_s)
        return Command(vx=0.3), Trace()


def test_measured_model_charges_the_real_step_time_times_the_factor() -> None:
    stack = timed(SleepyStack(0.03))
    model = parse_compute_time("measured:x2")
    records = list(simulate(scenario(), stack, duration_s=3.0, compute=ComputeCost(model)))
    costs = [r.timing.cost_ns for r in records if r.timing is not None]
    assert len(costs) == len(records)
    for r in records:
        assert r.timing is not None
        assert r.timing.cost_ns == round(r.timing.total_ns * 2)
        assert 0.03e9 <= r.timing.total_ns < 0.03e9 + 20e6  # what the stack slept, and a bit
    # each step costs ~60 ms > the 50 ms period: the next tick starts when the step ends
    gaps = [b.tick.t_ns - a.tick.t_ns for a, b in itertools.pairwise(records)]
    assert gaps == costs[:-1]
    rate = (len(records) - 1) / ((records[-1].tick.t_ns - records[0].tick.t_ns) / 1e9)
    mean_cost_s = sum(costs[:-1]) / len(costs[:-1]) / 1e9
    assert rate == pytest.approx(1 / mean_cost_s, rel=1e-6)
    assert 1 / (0.06 + 0.04) < rate <= 1 / 0.06


def test_fixed_and_recorded_runs_are_byte_identical_on_every_other_topic(tmp_path: Path) -> None:
    sc = load_scenario(FAILURE)
    fixed = ComputeTime(ComputeTimeKind.fixed, fixed_ns=120_000_000)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    for out in (a, b):
        record(sc, out, duration_s=4.0, compute_time=fixed)
    assert untimed_messages(a) == untimed_messages(b)
    # recorded: a run that costs what the fixed run's steps cost is that run again
    again = ComputeTime(ComputeTimeKind.recorded, log=str(a))
    c, d = tmp_path / "c.mcap", tmp_path / "d.mcap"
    for out in (c, d):
        record(sc, out, duration_s=4.0, compute_time=again)
    assert untimed_messages(c) == untimed_messages(d) == untimed_messages(a)
    with LogReader(c) as reader:
        assert reader.metadata().extra["compute_time"] == f"recorded:{a}"
        assert [r.timing.cost_ns for r in reader.ticks() if r.timing] == [120_000_000] * 34


def test_escape_failure_at_150_ms_a_step_runs_at_one_over_150_ms_and_acts_late() -> None:
    sc = load_scenario(FAILURE)
    cost = ComputeCost(parse_compute_time("fixed:150ms"))
    slow = list(simulate(sc, timed(_stack(sc)), duration_s=20.0, compute=cost))
    span_s = (slow[-1].tick.t_ns - slow[0].tick.t_ns) / 1e9
    assert abs(len(slow) - (span_s / 0.15 + 1)) <= 1
    assert all(b.tick.t_ns - a.tick.t_ns == 150_000_000 for a, b in itertools.pairwise(slow))
    # the first command that moves the robot: the ground truth stays put until the first
    # cycle after the step ends (150 ms later), then moves
    first = next(i for i, r in enumerate(slow) if r.command != Command())
    start = slow[first].ground_truth
    assert slow[first + 1].ground_truth == start  # 150 ms later: not yet moved
    assert slow[first + 2].ground_truth != start
    applied = cycles_until(slow[first].tick.t_ns + 150_000_000) + 1
    assert cycle_time_ns(applied) > slow[first].tick.t_ns + 150_000_000
    free = list(simulate(sc, timed(_stack(sc)), duration_s=1.0))
    assert free[1].ground_truth != free[0].ground_truth  # without the model: the next cycle


def _stack(sc: Scenario) -> object:
    return prepare_run(sc).stack


def test_a_command_lands_at_the_first_cycle_after_the_step_ends() -> None:
    script = timed(CommandScript([Command(vx=0.3)]))
    cost = ComputeCost(parse_compute_time("fixed:150ms"))
    records = list(simulate(scenario(), script, duration_s=0.6, compute=cost))
    assert [r.tick.t_ns for r in records] == [0, 150_000_000, 300_000_000, 450_000_000]
    assert records[1].ground_truth == Pose2()  # cycles 1..4 (<= 150 ms) held the old twist
    # cycle 5 (166.7 ms) is the first with the command; by 300 ms cycles 5..9 have moved
    moved = records[2].ground_truth
    assert moved is not None
    assert moved.x == pytest.approx(5 * 0.3 / 30)


def test_scenario_compute_time_is_validated_and_used(tmp_path: Path) -> None:
    data = json.loads(FAILURE.read_text())
    data["map"] = str((FAILURE.parent / data["map"]).resolve())
    runner = CliRunner()
    for value, says in [
        ("fast", "compute_time: 'fast': expected none"),
        (120, "compute_time: expected a string"),
        ("fixed:1h", "compute_time: 'fixed:1h': expected fixed:DURATION with a unit"),
        ("recorded:x.mcap", "compute_time: 'recorded:x.mcap': a scenario cannot name a log"),
    ]:
        bad = tmp_path / "bad.scenario.json"
        bad.write_text(json.dumps({**data, "compute_time": value}))
        with pytest.raises(MapError, match=f"^{re.escape(str(bad))}: {re.escape(says)}"):
            prepare_run(read_scenario(bad))  # every check pico record and pico map check make
        res = runner.invoke(app, ["record", str(bad), "-o", str(tmp_path / "x.mcap")])
        assert res.exit_code == 2
        assert len(res.output.strip().splitlines()) == 1
        assert says in res.output
        assert not (tmp_path / "x.mcap").exists()
    good = tmp_path / "slow.scenario.json"
    good.write_text(json.dumps({**data, "compute_time": "fixed:120ms"}))
    sc = read_scenario(good)
    assert sc.compute_time == "fixed:120ms"
    out = record(sc, tmp_path / "slow.mcap", duration_s=1.0)
    with LogReader(out.path) as reader:
        assert reader.metadata().extra["compute_time"] == "fixed:120ms"
        ticks = list(reader.ticks())
        # the attached scenario leaves the model to the metadata (older pico_stacks read it)
        assert "compute_time" not in json.loads(reader.attachment("scenario.json"))
    assert [r.tick.t_ns for r in ticks] == [k * 120_000_000 for k in range(9)]
    # an explicit model wins over the scenario's
    out = record(sc, tmp_path / "free.mcap", duration_s=1.0, compute_time=ComputeTime())
    with LogReader(out.path) as reader:
        assert reader.summary().tick_count == 20


def test_profile_and_diff_performance_cli(tmp_path: Path) -> None:
    runner = CliRunner()
    log = tmp_path / "run.mcap"
    sc = load_scenario(FAILURE)
    record(sc, log, duration_s=3.0, compute_time=parse_compute_time("fixed:80ms"))
    res = runner.invoke(app, ["profile", str(log), "--json", "--slowest", "2"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert set(doc["components"]) == {
        "perception",
        "world_model",
        "monitor",
        "strategy",
        "control",
        "total",
    }
    assert doc["rate_hz"] == pytest.approx(12.5)
    assert doc["over_budget"] == doc["ticks"] == 38
    assert [s["ms"] for s in doc["slowest"]] == [80.0, 80.0]
    assert doc["slowest"][0]["state"] is not None
    text = runner.invoke(app, ["profile", str(log)])
    assert text.exit_code == 0
    assert "world_model" in text.stdout
    missing = runner.invoke(app, ["profile", str(tmp_path / "nope.mcap")])
    assert missing.exit_code == 3
    untimed = tmp_path / "untimed.mcap"  # a log written before step timing existed
    with LogReader(log) as reader, LogWriter(untimed, metadata=reader.metadata()) as writer:
        for r in reader.ticks():
            writer.write_tick(dataclasses.replace(r, timing=None))
    old = runner.invoke(app, ["profile", str(untimed)])
    assert old.exit_code == 3
    assert "has no /stack/timing topic" in old.output
    no_gate = runner.invoke(app, ["replay", str(untimed), "--diff", "--max-slowdown", "2"])
    assert no_gate.exit_code == 3  # nothing to gate on is not a pass
    assert runner.invoke(app, ["replay", str(untimed), "--diff"]).exit_code == 0
    res = runner.invoke(app, ["replay", str(log), "--diff", "--json"])
    assert res.exit_code == 0, res.output
    perf = json.loads(res.stdout)["performance"]
    assert perf["regression"] is False
    assert "total" in perf["components"]
    # a candidate that cannot possibly be 1000x slower never gates; a tiny bound does not apply
    gate = runner.invoke(app, ["replay", str(log), "--diff", "--max-slowdown", "1000"])
    assert gate.exit_code == 0, gate.output
    usage = runner.invoke(app, ["replay", str(log), "--max-slowdown", "2"])
    assert usage.exit_code == 2
    bad = runner.invoke(
        app, ["record", str(FAILURE), "-o", str(tmp_path / "x.mcap"), "--compute-time", "fixed:2"]
    )
    assert bad.exit_code == 2
    assert "--compute-time 'fixed:2'" in bad.output


def test_step_timing_is_not_part_of_the_self_check(tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    record(load_scenario(FAILURE), log, duration_s=2.0)
    with LogReader(log) as reader:
        assert all(isinstance(r.timing, StepTiming) for r in reader.ticks())
    res = CliRunner().invoke(app, ["replay", str(log), "--check"])
    assert res.exit_code == 0, res.output


def test_max_slowdown_gates_a_candidate_slower_than_its_baseline(tmp_path: Path) -> None:
    """A baseline whose recorded steps were 1000x faster than any replay can be: the candidate
    is a regression with --max-slowdown, and only with it."""
    log = tmp_path / "run.mcap"
    record(load_scenario(FAILURE), log, duration_s=2.0)
    fast = tmp_path / "fast.mcap"
    with LogReader(log) as reader:
        meta, attachments = reader.metadata(), reader.attachments()
        with LogWriter(fast, metadata=meta, attachments=attachments) as writer:
            for r in reader.ticks():
                assert r.timing is not None
                quick = r.timing._replace(
                    total_ns=r.timing.total_ns // 1000,
                    component_ns=tuple(ns // 1000 for ns in r.timing.component_ns),
                )
                writer.write_tick(dataclasses.replace(r, timing=quick))
    runner = CliRunner()
    plain = runner.invoke(app, ["replay", str(fast), "--diff", "--json"])
    assert plain.exit_code == 0, plain.output
    perf = json.loads(plain.stdout)["performance"]
    assert perf["components"]["total"]["ratio"] > 100
    gated = runner.invoke(app, ["replay", str(fast), "--diff", "--json", "--max-slowdown", "2"])
    assert gated.exit_code == 1, gated.output
    doc = json.loads(gated.stdout)
    assert doc["verdict"] == "pass"  # the behaviour is the same: only the time regressed
    assert "total" in doc["performance"]["slower"]
