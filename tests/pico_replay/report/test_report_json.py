"""The JSON document of ``pico replay --diff --json``: the DESIGN.md keys, strict JSON."""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import pytest

from pico_replay.diff import DiffResult, diff_runs
from pico_replay.report.json_report import dumps, to_json
from pico_replay.run.records import Outcome, TickRecord
from pico_stack.frames import Command

MakeRun = Callable[..., list[TickRecord]]

#: The keys DESIGN.md ("Machine-readable outputs") promises; more may be added, none renamed.
TOP = [
    "verdict",
    "ticks",
    "first_divergence",
    "pose",
    "fsm",
    "links",
    "divergence_horizon_tick",
    "closed_loop",
]
DIVERGENCE = {"tick", "t_s", "channel", "baseline", "candidate"}
POSE = {"max_m", "mean_m", "p95_m", "max_heading_rad", "first_over_tolerance_tick"}
FSM = {"first_divergent_tick", "edits"}
LINKS = {"max_delta", "blocked_flips", "path_changes"}
OUTCOME = {"escaped", "mission_complete", "cabinets_visited", "collisions", "time_s"}


def _regressed(run: MakeRun) -> DiffResult:
    base = run(10)
    cand = run(
        9,
        poses=[(0.1 * k, 0.0, math.nan if k == 5 else 0.0) for k in range(9)],
        states=["DRIVE"] * 3 + ["TURN"] * 2 + ["DRIVE"] * 4,
        costs=[(1.0, math.inf if k >= 4 else 2.0, 3.0) for k in range(9)],
        paths=[(0, 1, 2)] * 6 + [(0, 2)] * 3,
        commands=[Command(vx=0.5 if k < 7 else 0.2) for k in range(9)],
    )
    return diff_runs(
        base,
        cand,
        closed_loop=(
            Outcome(True, None, None, 0, 30.0),
            Outcome(False, None, None, 1, math.inf),
        ),
    )


def test_keys_of_a_pass_are_those_of_design(run: MakeRun) -> None:
    records = run(5)
    doc = to_json(diff_runs(records, records))
    assert list(doc)[: len(TOP)] == TOP
    assert doc["verdict"] == "pass"
    assert doc["ticks"] == 5
    assert doc["first_divergence"] is None
    assert doc["divergence_horizon_tick"] is None
    assert doc["closed_loop"] is None
    pose, fsm, links = doc["pose"], doc["fsm"], doc["links"]
    assert isinstance(pose, dict)
    assert isinstance(fsm, dict)
    assert isinstance(links, dict)
    assert pose.keys() >= POSE
    assert fsm.keys() >= FSM
    assert links.keys() >= LINKS
    assert [pose[k] for k in ("max_m", "mean_m", "p95_m", "max_heading_rad")] == [0.0] * 4
    assert pose["first_over_tolerance_tick"] is None
    assert (fsm["first_divergent_tick"], fsm["edits"]) == (None, [])
    assert (links["max_delta"], links["blocked_flips"], links["path_changes"]) == (0.0, [], [])
    assert doc["nonfinite"] == []


def test_keys_of_a_regression_with_closed_loop(run: MakeRun) -> None:
    doc = json.loads(dumps(_regressed(run)))
    assert list(doc)[: len(TOP)] == TOP
    assert doc["verdict"] == "regression"
    assert doc["exit_code"] == 1
    assert set(doc["first_divergence"]) == DIVERGENCE
    assert doc["first_divergence"]["channel"] == "fsm"
    assert doc["first_divergence"]["tick"] == 3
    assert set(doc["closed_loop"]) >= {"baseline", "candidate"}
    assert set(doc["closed_loop"]["baseline"]) == OUTCOME
    assert set(doc["closed_loop"]["candidate"]) == OUTCOME
    edit = doc["fsm"]["edits"][0]
    assert {"op", "baseline", "candidate", "tick"} <= set(edit)
    assert edit["op"] in {"insert", "delete", "replace"}
    flip = doc["links"]["blocked_flips"][0]
    assert {"edge", "tick", "baseline", "candidate"} <= set(flip)
    assert flip == {
        "edge": [1, 2],
        "tick": 4,
        "to_tick": 8,
        "baseline": "open",
        "candidate": "blocked",
    }
    assert doc["links"]["path_changes"] == [
        {"tick": 6, "to_tick": 8, "baseline": [0, 1, 2], "candidate": [0, 2]}
    ]
    assert doc["divergence_horizon_tick"] == 7
    assert doc["tick_alignment"]["missing"] == [[9, 9]]
    assert doc["regressions"] == ["ticks", "pose", "fsm", "links", "commands", "closed_loop"]


def test_non_finite_numbers_become_null_with_a_flag(run: MakeRun) -> None:
    result = _regressed(run)
    assert result.links.max_delta == math.inf
    text = dumps(result)  # allow_nan=False inside: raises on NaN or inf
    doc = json.loads(text)
    assert doc["links"]["max_delta"] is None
    assert doc["closed_loop"]["candidate"]["time_s"] is None
    assert "links.max_delta" in doc["nonfinite"]
    assert "closed_loop.candidate.time_s" in doc["nonfinite"]
    assert doc["pose"]["nan_count"] == 1
    json.dumps(to_json(result), allow_nan=False)


def test_error_document(run: MakeRun) -> None:
    doc = to_json(diff_runs([], run(3)))
    assert doc["verdict"] == "error"
    assert doc["exit_code"] == 3
    assert doc["errors"] == ["baseline: no ticks"]
    assert list(doc)[: len(TOP)] == TOP


@pytest.mark.parametrize("indent", [None, 2])
def test_dumps_is_valid_json(run: MakeRun, indent: int | None) -> None:
    text = dumps(_regressed(run), indent=indent)
    assert json.loads(text)["ticks"] == 9
