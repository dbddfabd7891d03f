"""Tolerances: defaults, TOML files, overrides, lookup next to a log, one-line errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from pico_replay.diff import (
    ToleranceError,
    Tolerances,
    find_tolerance_file,
    load_tolerances,
    resolve_tolerances,
    with_overrides,
)
from pico_stack.errors import PicoError


def test_defaults_demand_exact_equality() -> None:
    tol = Tolerances()
    assert tol.as_dict() == {
        "pose_m": 0.0,
        "heading_rad": 0.0,
        "link_cost": 0.0,
        "blocked_cost": 100.0,
        "command_vx": 0.0,
        "command_vy": 0.0,
        "command_va": 0.0,
        "fsm_shift_ticks": 0,
        "closed_loop_time_s": 0.0,
    }


def test_load_toml_keeps_unset_keys(tmp_path: Path) -> None:
    path = tmp_path / "escape.toml"
    path.write_text("pose_m = 0.05\nheading_rad = 1\nfsm_shift_ticks = 2\nlink_cost = inf\n")
    tol = load_tolerances(path)
    assert tol.pose_m == 0.05
    assert tol.heading_rad == 1.0
    assert isinstance(tol.heading_rad, float)
    assert tol.fsm_shift_ticks == 2
    assert tol.link_cost == math.inf
    assert tol.blocked_cost == 100.0


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("pose_mm = 0.1\n", ["unknown tolerance key 'pose_mm'"]),
        ('pose_m = "0.1"\n', ["'pose_m'", "must be a number"]),
        ("pose_m = true\n", ["'pose_m'", "must be a number"]),
        ("pose_m = -0.1\n", ["'pose_m'", ">= 0"]),
        ("pose_m = nan\n", ["'pose_m'", ">= 0"]),
        ("fsm_shift_ticks = 1.5\n", ["'fsm_shift_ticks'", "integer"]),
        ("blocked_cost = 0\n", ["'blocked_cost'", "> 0"]),
        ("[pose]\nm = 1\n", ["unknown tolerance key 'pose'"]),
        ("pose_m = \n", ["not valid TOML"]),
    ],
)
def test_bad_files_give_one_line_naming_file_and_key(
    tmp_path: Path, text: str, words: list[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ToleranceError) as info:
        load_tolerances(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    for word in words:
        assert word in message
    assert isinstance(info.value, PicoError)
    assert info.value.exit_code == 2


def test_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(ToleranceError, match=r"nope\.toml: cannot read"):
        load_tolerances(tmp_path / "nope.toml")


def test_overrides_apply_on_top() -> None:
    tol = with_overrides(Tolerances(pose_m=0.1), ["heading_rad=0.02", "fsm_shift_ticks = 3"])
    assert (tol.pose_m, tol.heading_rad, tol.fsm_shift_ticks) == (0.1, 0.02, 3)
    assert with_overrides(tol, []) == tol
    assert with_overrides(tol, ["command_va=inf"]).command_va == math.inf


@pytest.mark.parametrize(
    ("item", "words"),
    [
        ("pose_m", ["expected key=value"]),
        ("=1", ["expected key=value"]),
        ("pose_m=abc", ["'abc' is not a number"]),
        ("speed=1", ["unknown tolerance key 'speed'"]),
        ("fsm_shift_ticks=0.5", ["'fsm_shift_ticks'", "integer"]),
        ("pose_m=-1", ["'pose_m'", ">= 0"]),
    ],
)
def test_bad_overrides_name_the_option_and_key(item: str, words: list[str]) -> None:
    with pytest.raises(ToleranceError) as info:
        with_overrides(Tolerances(), ["pose_m=1", item], source="--tol")
    message = str(info.value)
    assert message.startswith(f"--tol {item!r}")
    for word in words:
        assert word in message


def test_find_tolerance_file_prefers_the_logs_own_file(tmp_path: Path) -> None:
    log = tmp_path / "escape_01.mcap"
    assert find_tolerance_file(log) is None
    (tmp_path / "tolerances.toml").write_text("pose_m = 0.2\n")
    assert find_tolerance_file(log) == tmp_path / "tolerances.toml"
    (tmp_path / "escape_01.toml").write_text("pose_m = 0.1\n")
    assert find_tolerance_file(log) == tmp_path / "escape_01.toml"
    assert find_tolerance_file(tmp_path / "other.mcap") == tmp_path / "tolerances.toml"


def test_resolve_order_explicit_file_then_found_file_then_overrides(tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    (tmp_path / "run.toml").write_text("pose_m = 0.1\nheading_rad = 0.3\n")
    explicit = tmp_path / "strict.toml"
    explicit.write_text("pose_m = 0.0\n")
    assert resolve_tolerances(log).pose_m == 0.1
    assert resolve_tolerances(log, explicit).pose_m == 0.0
    assert resolve_tolerances(log, explicit).heading_rad == 0.0
    assert resolve_tolerances(log, overrides=["pose_m=0.5"]).pose_m == 0.5
    assert resolve_tolerances(None) == Tolerances()
