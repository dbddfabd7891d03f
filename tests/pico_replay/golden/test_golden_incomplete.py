"""Incomplete golden logs: ``golden check|update|coverage`` and the pytest plugin refuse them
(exit 3, ``LOG: incomplete: <reason>``) unless asked to go on, and then say so everywhere."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from typer.testing import CliRunner

from pico_replay.cli import app
from tests.pico_replay.log.log_support import incomplete_copy

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[3]


def invoke(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["golden", *args])
    return result.exit_code, result.stdout, result.stderr


def _cut(suite: Path) -> Path:
    """Cut the suite's escape_narrow.mcap short in place (as a copy that replaced it)."""
    log = suite / "escape_narrow.mcap"
    cut = incomplete_copy(log, suite.parent, "truncated")
    cut.replace(log)
    return log


def test_check_of_a_cut_golden_log_is_an_error_not_a_pass(suite: Path) -> None:
    log = _cut(suite)
    code, out, _ = invoke("check", str(suite))
    assert code == 3
    assert f"ERROR escape_narrow.mcap: {log}: incomplete: truncated after byte " in out
    assert "PASS escape_noisy.mcap" in out


def test_allowed_check_says_so_in_its_lines_json_and_junit(suite: Path, tmp_path: Path) -> None:
    log = _cut(suite)
    junit = tmp_path / "golden.xml"
    code, out, err = invoke(
        "check", str(suite), "--allow-incomplete", "--json", "--junit", str(junit)
    )
    assert code == 0, out + err
    data = json.loads(out)
    by_name = {entry["name"]: entry for entry in data["logs"]}
    reason = by_name["escape_narrow.mcap"]["incomplete"]
    assert reason.startswith("truncated after byte ")
    assert by_name["escape_narrow.mcap"]["diff"]["incomplete"] == reason
    assert by_name["escape_noisy.mcap"]["incomplete"] is None
    assert "PASS escape_narrow.mcap: " in err
    assert f"(from an incomplete log: {reason})" in err
    assert f"warning: {log}: incomplete: {reason}" in err
    root = ET.parse(junit).getroot()
    flagged = {
        case.get("classname")
        for case in root.iter("testcase")
        if case.find("properties/property[@name='incomplete']") is not None
    }
    assert flagged == {"escape_narrow"}


def test_check_in_processes_carries_the_reason(suite: Path) -> None:
    _cut(suite)
    code, out, _ = invoke("check", str(suite), "--allow-incomplete", "--jobs", "2")
    assert code == 0, out
    assert "(from an incomplete log: truncated after byte " in out


def test_update_of_a_cut_golden_log_is_not_unchanged(suite: Path) -> None:
    log = _cut(suite)
    before = log.read_bytes()
    code, out, err = invoke("update", str(log), "--yes")
    assert code == 3
    assert "unchanged" not in out
    assert f"{log}: incomplete: truncated after byte " in err
    code, out, err = invoke("update", str(log), "--yes", "--allow-incomplete")
    assert code == 0, out + err
    assert out.startswith("incomplete escape_narrow.mcap: truncated after byte ")
    assert "left as it is" in out
    assert log.read_bytes() == before


def test_coverage_of_a_cut_golden_log(suite: Path) -> None:
    log = _cut(suite)
    code, _, err = invoke("coverage", str(suite), "--json")
    assert code == 3
    assert f"{log}: incomplete: truncated after byte " in err
    code, out, err = invoke("coverage", str(suite), "--json", "--allow-incomplete")
    assert code == 0, err
    data = json.loads(out)
    assert list(data["incomplete"]) == ["escape_narrow.mcap"]
    assert data["incomplete"]["escape_narrow.mcap"].startswith("truncated after byte ")
    assert "warning: escape_narrow.mcap: incomplete: truncated after byte " in err


def _pytest(folder: Path, cwd: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *extra]
    args += ["--pico-golden", str(folder), str(cwd)]
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, check=False)


def test_pytest_plugin_fails_a_cut_golden_log_unless_allowed(suite: Path, tmp_path: Path) -> None:
    _cut(suite)
    project = tmp_path / "project"
    project.mkdir()
    done = _pytest(suite, project)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "1 failed, 1 passed" in done.stdout
    assert "incomplete: truncated after byte " in done.stdout
    junit = tmp_path / "pytest.xml"
    done = _pytest(suite, project, "--pico-golden-allow-incomplete", f"--junitxml={junit}")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 passed" in done.stdout
    assert "incomplete golden logs" in done.stdout
    assert "escape_narrow.mcap: incomplete: truncated after byte " in done.stdout
    props = [
        p.get("value", "")
        for p in ET.parse(junit).getroot().iter("property")
        if p.get("name") == "incomplete"
    ]
    assert len(props) == 1
    assert props[0].startswith("truncated after byte ")
