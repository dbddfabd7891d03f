"""Bad scenario inputs to ``pico record``, ``pico map check``, ``pico map preview`` and ``pico
golden add``: one clear stderr line and exit 2, never a traceback, a hang or a log that later
commands reject; and ``map check`` refuses what ``record`` refuses."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.record import MissionStackError, stack_for
from pico_stack.maps import read_scenario
from pico_stack.stacks.registry import BUILTIN_COMPONENTS, Registry

ROOT = Path(__file__).parents[3]
MAPS = ROOT / "maps"
ESCAPE = MAPS / "escape_basic.scenario.json"
HOSPITAL = MAPS / "hospital2019.scenario.json"
runner = CliRunner()

NO_STACK = (
    "mission 'hospital' has no stack of its own yet; pass --stack escape to run the "
    "escape-room stack there"
)


def write(path: Path, doc: dict[str, Any]) -> Path:
    path.write_text(json.dumps(doc))
    return path


def escape_copy(tmp_path: Path, **changes: Any) -> Path:
    """The bundled escape_basic scenario and map in ``tmp_path``, with scenario ``changes``
    (``map_changes`` edits the map)."""
    room = json.loads((MAPS / "escape_basic.json").read_text())
    room.update(changes.pop("map_changes", {}))
    room = {k: v for k, v in room.items() if v is not None}
    write(tmp_path / "escape_basic.json", room)
    doc = json.loads(ESCAPE.read_text())
    doc.update(changes)
    return write(tmp_path / "room.scenario.json", doc)


def one_error_line(result: Any) -> str:
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    return str(lines[0])


@pytest.mark.parametrize(
    ("start", "text"),
    [
        ("nan,nan,nan", "--start[0]: must be finite, got nan"),
        ("inf,1,0", "--start[0]: must be finite, got inf"),
        ("1,1,inf", "--start[2]: must be finite, got inf"),
        ("20,1,0", "--start: (20, 1) lies outside the map"),
        ("7,1,0", "--start: (7, 1) lies outside the walls of map 'escape_basic'"),
    ],
)
def test_record_checks_the_start_option_like_a_start(tmp_path: Path, start: str, text: str) -> None:
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["record", str(ESCAPE), "-o", str(out), "--start", start])
    assert result.exit_code == 2
    assert one_error_line(result).startswith(f"error: {ESCAPE}: {text}")
    assert not out.exists()


def test_record_start_option_on_a_scenario_without_start(tmp_path: Path) -> None:
    scenario = escape_copy(tmp_path, map_changes={"start_area": None})
    out = tmp_path / "run.mcap"
    refused = runner.invoke(app, ["record", str(scenario), "-o", str(out), "--duration", "0.2"])
    assert refused.exit_code == 2
    assert "start: missing" in one_error_line(refused)
    result = runner.invoke(
        app,
        ["record", str(scenario), "-o", str(out), "--duration", "0.2", "--start", "2.5,3,0"],
    )
    assert result.exit_code == 0, result.output
    info = runner.invoke(app, ["info", str(out), "--json"])
    assert info.exit_code == 0, info.output


@pytest.mark.parametrize("duration", ["0", "-1", "nan", "inf"])
def test_record_and_golden_add_refuse_a_duration_that_is_not_positive(
    tmp_path: Path, duration: str
) -> None:
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["record", str(ESCAPE), "-o", str(out), f"--duration={duration}"])
    assert result.exit_code == 2
    assert one_error_line(result) == (
        f"error: --duration {float(duration):g}: must be a finite number of seconds > 0"
    )
    assert not out.exists()
    suite = tmp_path / "suite"
    result = runner.invoke(
        app, ["golden", "add", str(ESCAPE), str(suite), f"--duration={duration}"]
    )
    assert result.exit_code == 2
    assert "must be a finite number of seconds > 0" in one_error_line(result)
    assert not suite.exists(), "nothing is written"


def _without_hospital() -> Registry:
    """The built-in registry as it was before a hospital stack existed."""
    stacks = {k: v for k, v in BUILTIN_COMPONENTS["stack"].items() if k != "hospital"}
    return Registry(builtins={**BUILTIN_COMPONENTS, "stack": stacks}, entry_point_source=list)


def test_a_hospital_scenario_records_with_the_hospital_stack(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["record", str(HOSPITAL), "-o", str(out), "--duration", "0.2"])
    assert result.exit_code == 0, result.output
    info = runner.invoke(app, ["info", str(out), "--json"])
    assert json.loads(info.stdout)["stack"]["stack"] == "hospital"
    escape = tmp_path / "escape.mcap"
    result = runner.invoke(
        app,
        ["record", str(HOSPITAL), "-o", str(escape), "--duration", "0.2", "--stack", "escape"],
    )
    assert result.exit_code == 0, result.output
    info = runner.invoke(app, ["info", str(escape), "--json"])
    assert json.loads(info.stdout)["stack"]["stack"] == "escape"


def test_a_mission_without_a_stack_is_refused_not_run_with_another(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("pico_replay.record.default_registry", _without_hospital)
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["record", str(HOSPITAL), "-o", str(out), "--duration", "0.2"])
    assert result.exit_code == 2
    assert one_error_line(result) == f"error: {HOSPITAL}: {NO_STACK}"
    assert not out.exists()
    suite = tmp_path / "suite"
    refused = runner.invoke(app, ["golden", "add", str(HOSPITAL), str(suite), "--duration", "0.2"])
    assert refused.exit_code == 2
    assert one_error_line(refused) == f"error: {HOSPITAL}: {NO_STACK}"
    assert not suite.exists(), "nothing is written"
    added = runner.invoke(
        app,
        ["golden", "add", str(HOSPITAL), str(suite), "--duration", "0.2", "--stack", "escape"],
    )
    assert added.exit_code == 0, added.output
    assert (suite / "hospital2019.mcap").is_file()
    checked = runner.invoke(app, ["map", "check", str(HOSPITAL)])
    assert checked.exit_code == 0, checked.output
    assert checked.stderr.splitlines() == [
        f"warning: {HOSPITAL}: {NO_STACK} (checked with --stack escape)"
    ]


def test_a_registered_mission_stack_is_used_by_name() -> None:
    scenario = read_scenario(HOSPITAL)
    empty = _without_hospital()
    with pytest.raises(MissionStackError, match="has no stack of its own yet"):
        stack_for(scenario, registry=empty)
    assert stack_for(scenario, "escape", registry=empty) == "escape"
    assert stack_for(scenario) == "hospital"
    assert stack_for(read_scenario(ESCAPE), registry=empty) == "escape"


def test_map_check_of_a_hospital_scenario_uses_its_stack() -> None:
    result = runner.invoke(app, ["map", "check", str(HOSPITAL)])
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    quiet = runner.invoke(app, ["map", "check", str(HOSPITAL), "--stack", "escape"])
    assert quiet.exit_code == 0
    assert quiet.stderr == ""


@pytest.mark.parametrize(
    ("changes", "text"),
    [
        ({"params": {"perception.no_such_key": "1"}}, "params: unknown parameter"),
        ({"params": {"perception.dgap": "nan"}}, "params: parameter perception.dgap: 'nan' must"),
        ({"stack": "no_such_stack"}, "stack: unknown stack component 'no_such_stack'"),
        ({"start": [0.05, 3.0, 0.0]}, "start pose (0.050, 3.000, 0.000) is in collision"),
    ],
)
def test_map_check_refuses_what_record_refuses(
    tmp_path: Path, changes: dict[str, Any], text: str
) -> None:
    scenario = escape_copy(tmp_path, **changes)
    checked = runner.invoke(app, ["map", "check", str(scenario)])
    assert checked.exit_code == 2
    assert one_error_line(checked).startswith(f"error: {scenario}: ")
    assert text in one_error_line(checked)
    recorded = runner.invoke(
        app, ["record", str(scenario), "-o", str(tmp_path / "r.mcap"), "--duration", "0.2"]
    )
    assert recorded.exit_code == 2
    assert text in one_error_line(recorded)


def test_map_check_prints_brackets_in_messages(tmp_path: Path) -> None:
    scenario = escape_copy(tmp_path, start=[1, 2])
    result = runner.invoke(app, ["map", "check", str(scenario)])
    assert result.exit_code == 2
    assert one_error_line(result) == (
        f"error: {scenario}: start: expected [x, y, theta], got a list of 2"
    )


def test_map_check_of_a_folder(tmp_path: Path) -> None:
    folder = tmp_path / "room.json"
    folder.mkdir()
    result = runner.invoke(app, ["map", "check", str(folder)])
    assert result.exit_code == 2
    assert one_error_line(result) == f"error: {folder}: is a folder, not a file"


@pytest.mark.parametrize(
    ("option", "text"),
    [
        ("--px-per-m=nan", "--px-per-m nan: must be a finite number > 0"),
        ("--px-per-m=inf", "--px-per-m inf: must be a finite number > 0"),
        ("--px-per-m=-3", "--px-per-m -3: must be a finite number > 0"),
        ("--max-side=100000", "--max-side 100000: must be between 16 and 8192 pixels"),
    ],
)
def test_preview_refuses_unbounded_images(tmp_path: Path, option: str, text: str) -> None:
    out = tmp_path / "p"
    result = runner.invoke(app, ["map", "preview", str(ESCAPE), "-o", str(out), option])
    assert result.exit_code == 2
    assert one_error_line(result) == f"error: {text}"
    assert not out.exists()


def test_preview_of_a_huge_scale_or_a_tiny_one_or_a_far_map_is_quick(tmp_path: Path) -> None:
    import cv2

    far = tmp_path / "far.json"
    pts = [(-9.9e5, -9.9e5), (9.9e5, -9.9e5), (9.9e5, 9.9e5), (-9.9e5, 9.9e5)]
    write(
        far,
        {
            "points": [{"x": x, "y": y} for x, y in pts],
            "walls": [[k, (k + 1) % 4] for k in range(4)],
        },
    )
    runs = [
        (ESCAPE, "--px-per-m=1e300", "huge"),
        (ESCAPE, "--px-per-m=1e-9", "tiny"),
        (far, "--px-per-m=80", "far"),
    ]
    for path, option, name in runs:
        out = tmp_path / name
        result = runner.invoke(app, ["map", "preview", str(path), "-o", str(out), option])
        assert result.exit_code == 0, result.output
        image = cv2.imread(str(out / f"{path.stem}.png"))
        assert image is not None
        assert 16 <= max(image.shape[:2]) <= 1600
    assert "drawn at" in result.stderr, "a scaled-down preview says so"
