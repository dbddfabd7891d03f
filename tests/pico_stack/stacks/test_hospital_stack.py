"""The hospital stack: perception + particle-filter localization each tick, the FSM around it and
the scripted route, closed loop against the simulator."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pico_replay.run.lockstep import simulate
from pico_stack.errors import RegistryError
from pico_stack.frames import LaserScan, Odometry, Tick
from pico_stack.geometry import Pose2
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import OdometryMode
from pico_stack.stacks import StackSpec, build_stack

MAPS = Path(__file__).resolve().parents[3] / "maps"


def _error(est: Pose2 | None, truth: Pose2) -> tuple[float, float]:
    assert est is not None
    return math.hypot(est.x - truth.x, est.y - truth.y), abs(
        math.remainder(est.a - truth.a, 2 * math.pi)
    )


def test_the_hospital_stack_needs_a_map() -> None:
    with pytest.raises(RegistryError, match="needs a known map"):
        build_stack(StackSpec("hospital"))


def test_it_localizes_from_the_start_area_and_reports_particles() -> None:
    scenario = dataclasses.replace(read_scenario(MAPS / "hospital2020.scenario.json"), seed=3)
    stack = build_stack(StackSpec("hospital", seed=3), known_map=scenario.map)
    records = list(simulate(scenario, stack, duration_s=3.0))
    last = records[-1]
    assert last.ground_truth is not None
    pos, head = _error(stack.estimate, last.ground_truth)
    assert pos < 0.05
    assert head < math.radians(2.0)
    trace = last.trace
    assert trace.fsm is not None
    assert trace.fsm.machine == "hospital"
    assert trace.fsm.state == "DONE"  # no route: done once confirmed
    assert trace.pose is not None
    assert trace.pose.frame == "map"
    assert trace.debug is not None
    assert trace.debug.particles_in_map.shape == (600, 3)
    assert trace.debug.corners_in_robot.shape[0] >= 3
    loc = stack.localization
    assert loc.certainty_m is not None
    assert loc.certainty_m < 0.05
    assert loc.region.kind == "ellipse"
    assert loc.region.minor_m < 0.2
    assert all(r.command.vx == r.command.vy == 0.0 for r in records)


def test_it_drives_a_scripted_route_on_its_estimate() -> None:
    scenario = dataclasses.replace(
        read_scenario(MAPS / "hospital2020.scenario.json"),
        start=Pose2(5.3, -3.8, 1.2),
        odometry=OdometryMode.uncertain,
    )
    route = "5.3,-3.0,4.9,-2.4"
    stack = build_stack(
        StackSpec("hospital", params=(("hospital.route.waypoints", route),), seed=1),
        known_map=scenario.map,
    )
    errors = []
    states = []
    for rec in simulate(scenario, stack, duration_s=20.0):
        assert rec.trace.fsm is not None
        states.append(rec.trace.fsm.state)
        if rec.trace.fsm.state != "LOCALIZATION" and rec.ground_truth is not None:
            errors.append(_error(stack.estimate, rec.ground_truth)[0])
        if rec.trace.fsm.state == "DONE":
            break
    assert states[-1] == "DONE"
    assert "DRIVE" in states
    assert rec.ground_truth is not None
    assert math.hypot(rec.ground_truth.x - 4.9, rec.ground_truth.y + 2.4) < 0.2
    assert max(errors) < 0.1


def test_it_turns_on_the_spot_while_it_sees_too_few_corners() -> None:
    scenario = read_scenario(MAPS / "hospital2020.scenario.json")
    stack = build_stack(StackSpec("hospital"), known_map=scenario.map)
    nothing = LaserScan(0, -2.0, 4.0 / 999, 0.01, 10.0, np.zeros(1000, dtype=np.float32))
    command, trace = stack.step(Tick(0, 0, nothing, Odometry(0, 0.0, 0.0, 0.0)))
    assert trace.fsm is not None
    assert trace.fsm.state == "LOCALIZATION_FAILED"
    assert trace.fsm.event == "too_few_corners"
    assert command.va == pytest.approx(1.2)
    assert trace.pose is None
