"""A dependency outside the declared range is one line and exit 2 before any command runs."""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay import compat
from pico_replay.cli import app
from pico_replay.compat import DependencyRange, declared_ranges, outside_range, parse_requirement

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("rerun-sdk<0.47,>=0.45", DependencyRange("rerun-sdk", "0.45", "0.47")),
        ("numpy >= 1.26, < 3", DependencyRange("numpy", "1.26", "3")),
        ("Typer_Slim>=0.12", DependencyRange("typer-slim", "0.12", None)),
        ("rich", DependencyRange("rich", None, None)),
        ('pytest<10,>=8; extra == "dev"', None),
        ("foo~=1.2", None),
    ],
)
def test_requirements_parse_to_ranges(text: str, expected: DependencyRange | None) -> None:
    assert parse_requirement(text) == expected


def test_a_range_admits_its_bounds_and_says_what_was_tested() -> None:
    rerun = DependencyRange("rerun-sdk", "0.45", "0.47")
    assert rerun.admits("0.45.0")
    assert rerun.admits("0.46.1")
    assert not rerun.admits("0.47.0")
    assert not rerun.admits("0.44.9")
    assert not rerun.admits("0.47.0rc1")
    assert rerun.tested() == "0.45–0.46"
    assert DependencyRange("numpy", "1.26", "3").tested() == "1.26 up to below 3"
    assert DependencyRange("x", "1", None).tested() == "1 or newer"


def test_the_installed_ranges_are_those_of_pyproject() -> None:
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    expected = {r.name for r in map(parse_requirement, declared) if r is not None}
    assert {r.name for r in declared_ranges()} == expected
    assert all(r.lower is not None and r.upper is not None for r in declared_ranges())
    assert outside_range() == []


def _fake_rerun(monkeypatch: pytest.MonkeyPatch, version: str) -> None:
    real = metadata.version

    def version_of(name: str) -> str:
        return version if name == "rerun-sdk" else real(name)

    monkeypatch.setattr(metadata, "version", version_of)


def test_an_untested_release_is_one_line_and_exit_2(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_rerun(monkeypatch, "0.47.0")
    monkeypatch.delenv(compat.ALLOW_UNTESTED_ENV, raising=False)
    result = runner.invoke(app, ["map", "list"])
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(
        "error: rerun-sdk 0.47.0 is not supported by this version of pico-replay (tested 0.45–0.46)"
    )
    assert "Traceback" not in result.output


def test_the_environment_variable_lets_a_command_go_on(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_rerun(monkeypatch, "0.47.0")
    monkeypatch.setenv(compat.ALLOW_UNTESTED_ENV, "1")
    result = runner.invoke(app, ["map", "list"])
    assert result.exit_code == 0
    assert "warning: rerun-sdk 0.47.0 is not supported" in result.stderr
    assert "escape_basic" in result.stdout
