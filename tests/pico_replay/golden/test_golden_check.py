"""``pico golden check``: verdicts, first divergence, unknown specs, provenance, reports."""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.diff import Verdict
from pico_replay.golden.check import check_log
from pico_replay.golden.runners import run_checks
from pico_replay.golden.suite import Revision, discover
from pico_stack.params import apply_overrides
from pico_stack.stacks import StackSpec

from .conftest import Forge

runner = CliRunner()
MLL50 = "perception.min_line_length=50"


def invoke(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["golden", *args])
    return result.exit_code, result.stdout, result.stderr


def test_an_untouched_suite_passes_with_one_line_per_log(suite: Path) -> None:
    code, out, _ = invoke("check", str(suite))
    lines = out.splitlines()
    assert code == 0
    assert lines[0].startswith("PASS escape_narrow.mcap: ")
    assert lines[1].startswith("PASS escape_noisy.mcap: ")
    assert lines[-1] == "2 golden logs: 2 passed, 0 regressed, 0 errors"


def test_a_parameter_change_regresses_naming_log_and_first_divergence(suite: Path) -> None:
    expected = check_log(suite / "escape_noisy.mcap", [("perception.min_line_length", "50")])
    first = expected.diff.first_divergence
    assert expected.verdict is Verdict.REGRESSION
    assert first is not None

    code, out, _ = invoke("check", str(suite), "--set", MLL50)

    assert code == 1
    line = next(x for x in out.splitlines() if "escape_noisy.mcap" in x)
    assert line.startswith("REGRESSION escape_noisy.mcap: first divergence at tick ")
    assert f"tick {first.tick} (t = {first.t_s:.3f} s) in {first.channel}" in line
    assert out.splitlines()[-1].endswith("regressed, 0 errors")


def test_a_changed_default_in_the_working_tree_regresses(
    suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = StackSpec.resolved_params

    def changed_default(self: StackSpec, root: object = None) -> object:
        return apply_overrides(original(self, root), {"perception.min_line_length": "50"})  # type: ignore[arg-type]

    monkeypatch.setattr(StackSpec, "resolved_params", changed_default)
    result = check_log(suite / "escape_noisy.mcap")
    assert result.verdict is Verdict.REGRESSION
    assert result.headline().startswith("REGRESSION escape_noisy.mcap: first divergence at tick")


def test_an_unknown_component_is_an_error_naming_it(suite: Path, forge: Forge) -> None:
    log = suite / "escape_noisy.mcap"
    spec = {"stack": "escape", "components": {"perception": "gone"}, "params": {}, "seed": 3}
    forge(log, log, stack=spec)

    code, out, _ = invoke("check", str(suite))

    assert code == 3
    line = next(x for x in out.splitlines() if "escape_noisy" in x)
    assert line.startswith("ERROR escape_noisy.mcap: recorded stack spec is unknown")
    assert "'gone'" in line


@pytest.mark.parametrize(
    ("spec", "named"),
    [
        ({"stack": "hovercraft", "components": {}, "params": {}, "seed": 3}, "'hovercraft'"),
        (
            {"stack": "escape", "components": {}, "params": {"perception.gone": "1"}, "seed": 3},
            "perception.gone",
        ),
    ],
)
def test_an_unknown_stack_or_parameter_key_is_an_error(
    suite: Path, forge: Forge, spec: dict[str, object], named: str
) -> None:
    log = forge(suite / "escape_noisy.mcap", suite / "escape_noisy.mcap", stack=spec)
    result = check_log(log)
    assert result.verdict is Verdict.ERROR
    assert result.error is not None
    assert "unknown to the working tree" in result.error
    assert named in result.error


def test_missing_provenance_is_an_error(suite: Path, forge: Forge) -> None:
    log = forge(suite / "escape_noisy.mcap", suite / "escape_noisy.mcap", git_commit=None)
    result = check_log(log)
    assert result.verdict is Verdict.ERROR
    assert result.error is not None
    assert "provenance has no git commit" in result.error


def test_a_log_of_another_commit_is_noted_not_failed(suite: Path, forge: Forge) -> None:
    old = "0123456789abcdef0123456789abcdef01234567"
    forge(suite / "escape_noisy.mcap", suite / "escape_noisy.mcap", git_commit=old)

    code, out, err = invoke("check", str(suite), "--json")

    assert code == 0
    data = json.loads(out)
    noisy = next(x for x in data["logs"] if x["name"] == "escape_noisy.mcap")
    assert noisy["recorded_by_other_commit"] is True
    assert noisy["provenance"]["git_commit"] == old
    assert "escape_noisy.mcap was recorded by commit 0123456789ab" in err


def test_json_is_one_object_with_per_log_diffs_and_totals(suite: Path) -> None:
    code, out, _ = invoke("check", str(suite), "--json", "--set", MLL50)
    data = json.loads(out)
    assert code == 1
    assert data["totals"] == {"logs": 2, "pass": 0, "regression": 2, "error": 0}
    assert [x["name"] for x in data["logs"]] == ["escape_narrow.mcap", "escape_noisy.mcap"]
    diff = data["logs"][1]["diff"]
    assert diff["verdict"] == "regression"
    assert set(diff) >= {"ticks", "first_divergence", "pose", "fsm", "links", "closed_loop"}
    assert data["overrides"] == [MLL50]


def test_junit_has_a_failed_case_per_regressed_log(suite: Path, tmp_path: Path) -> None:
    report = tmp_path / "golden.xml"
    code, _, _ = invoke("check", str(suite), "--set", MLL50, "--junit", str(report))
    root = ET.fromstring(report.read_bytes())
    failed = {c.get("classname") for c in root.iter("testcase") if c.find("failure") is not None}
    assert code == 1
    assert failed == {"escape_narrow", "escape_noisy"}


def test_an_empty_folder_never_passes(tmp_path: Path) -> None:
    code, _, err = invoke("check", str(tmp_path))
    assert code == 3
    assert "no golden logs" in err


def test_a_bad_override_is_a_usage_error(suite: Path) -> None:
    code, _, err = invoke("check", str(suite), "--set", "perception.gone=1")
    assert code == 2
    assert "perception.gone" in err


def test_ray_without_ray_installed_is_one_clear_line(
    suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    code, _, err = invoke("check", str(suite), "--ray", "local")
    assert code == 2
    assert err.strip().splitlines() == [
        "error: --ray needs Ray, which is not installed: pip install 'pico-replay[ray]'"
    ]


def test_parallel_processes_give_the_serial_results(suite: Path) -> None:
    logs = discover(suite)
    working = Revision("c" * 40, False)
    params = [("perception.min_line_length", "50")]
    serial = run_checks(logs, params, jobs=1, working=working)
    parallel = run_checks(logs, params, jobs=2, working=working)
    assert parallel.to_json() == serial.to_json()
    assert [r.name for r in parallel.results] == ["escape_narrow.mcap", "escape_noisy.mcap"]


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_ray_tasks_give_the_serial_results(suite: Path) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'pico-replay[ray]')")
    logs = discover(suite)
    working = Revision("c" * 40, False)
    params = [("perception.min_line_length", "50")]
    serial = run_checks(logs, params, jobs=1, working=working)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = run_checks(logs, params, ray_address="auto", working=working)
    finally:
        ray.shutdown()
    assert on_ray.to_json() == serial.to_json()
    assert [r.verdict for r in on_ray.results] == [Verdict.REGRESSION, Verdict.REGRESSION]
