"""The benchmarks' shared command line: ``--json`` prints one object, ``--check`` fails on a
missed target with a line naming it."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest
from _common import Target, finish, parser, results

ROOT = Path(__file__).resolve().parents[2]


def _args(*argv: str) -> argparse.Namespace:
    return parser("A benchmark.\n\nMore.").parse_args(list(argv))


FIGURES: dict[str, object] = {"speedup": 1.2, "diff_s": 0.5, "identical": True, "note": "x"}
TARGETS = [
    Target("speedup", ">=", 1.7),
    Target("diff_s", "<=", 2.0),
    Target("identical", "==", True),
]


def test_targets_compare_as_declared() -> None:
    assert Target("a", ">=", 1.7).met(1.7)
    assert not Target("a", ">=", 1.7).met(1.69)
    assert Target("a", "<=", 2.0).met(2.0)
    assert not Target("a", "<=", 2.0).met(2.01)
    assert Target("a", "==", True).met(True)
    assert not Target("a", "==", True).met(False)
    # a figure that is missing, None, NaN or not a number never meets a numeric target
    for bad in (None, float("nan"), "fast", True, [1.0]):
        assert not Target("a", ">=", 0.0).met(bad)


def test_missed_target_fails_only_under_check(capsys: pytest.CaptureFixture[str]) -> None:
    printed: list[str] = []
    code = finish(_args(), FIGURES, TARGETS, lambda: printed.append("human"), script="x.py")
    assert code == 0
    assert printed == ["human"]
    assert capsys.readouterr().err == ""

    code = finish(_args("--check"), FIGURES, TARGETS, lambda: None, script="bench/golden.py")
    assert code == 1
    err = capsys.readouterr().err.splitlines()
    assert err == ["bench/golden.py: speedup = 1.2 misses its target >= 1.7"]


def test_check_passes_when_every_target_is_met(capsys: pytest.CaptureFixture[str]) -> None:
    figures = {**FIGURES, "speedup": 1.9}
    assert finish(_args("--check"), figures, TARGETS, lambda: None, script="x.py") == 0
    assert capsys.readouterr().err == ""


def test_json_is_one_object_of_figures_and_targets(capsys: pytest.CaptureFixture[str]) -> None:
    def human() -> None:
        raise AssertionError("no human lines with --json")

    code = finish(_args("--json", "--check"), FIGURES, TARGETS, human, script="x.py")
    assert code == 1
    out = capsys.readouterr().out
    obj = json.loads(out)  # exactly one JSON document: json.loads refuses trailing data
    assert out.count("\n") == 1
    assert {k: obj[k] for k in FIGURES} == FIGURES
    assert obj["missed"] == ["speedup"]
    assert obj["targets"]["speedup"] == {"op": ">=", "target": 1.7, "value": 1.2, "met": False}
    assert obj["targets"]["identical"]["met"] is True


def test_results_name_a_missing_figure() -> None:
    obj, lines = results({}, [Target("speedup", ">=", 1.7)])
    assert obj["missed"] == ["speedup"]
    assert lines == ["speedup = None misses its target >= 1.7"]


def test_a_benchmark_script_reports_through_the_shared_module() -> None:
    # the shortest benchmark run: one simulated second of bench/sim.py
    proc = subprocess.run(
        [sys.executable, "bench/sim.py", "--seconds", "1", "--json", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    obj = json.loads(proc.stdout)
    assert set(obj["targets"]) == {"real_time_factor"}
    missed = obj["missed"]
    assert proc.returncode == (1 if missed else 0), proc.stderr
    for name in missed:
        assert f"bench/sim.py: {name} = " in proc.stderr


#: The shortest run of each benchmark, the figures that have targets, and figure keys scripts
#: read from its ``--json`` (never renamed).
SHORT_RUNS = [
    (
        ["bench/maps.py", "--repeats", "1"],
        {"polygon_test_ms_per_1000_corners", "map_read_ms_1000_corner_start_area"},
        {"target_ms", "target_read_ms", "corners"},
    ),
    (
        ["bench/timing.py", "--blocks", "1", "--seconds", "0.5"],
        {"overhead"},
        {"untimed_ms_per_tick", "timed_ms_per_tick", "best_overhead", "ticks", "blocks"},
    ),
    (
        ["bench/planning.py", "--repeats", "1", "--seconds", "3"],
        {"planner_ms_per_iteration", "potential_field_ms_per_step"},
        {"plan_ms", "plans", "planner_budget_ratio", "wall_planner_ms_per_iteration"},
    ),
    (
        ["bench/localization.py", "--runs", "1", "--skip-timing", "--maps", "hospital2020"],
        {"convergence_rate"},
        {"convergence_by_map", "convergence_runs", "target_convergence_rate"},
    ),
]


@pytest.mark.parametrize(
    ("argv", "targeted", "kept"), SHORT_RUNS, ids=[Path(run[0][0]).stem for run in SHORT_RUNS]
)
def test_each_benchmark_reports_through_the_shared_module(
    argv: list[str], targeted: set[str], kept: set[str]
) -> None:
    proc = subprocess.run(
        [sys.executable, *argv, "--json", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    obj = json.loads(proc.stdout)  # one JSON object and nothing else on stdout
    assert set(obj["targets"]) == targeted
    assert kept | targeted <= set(obj)
    missed = obj["missed"]
    assert missed == [name for name in obj["targets"] if not obj["targets"][name]["met"]]
    assert proc.returncode == (1 if missed else 0), proc.stderr
    script = argv[0]
    for name in missed:
        assert f"{script}: {name} = " in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if " misses its target " in line]
    assert len(lines) == len(missed)
