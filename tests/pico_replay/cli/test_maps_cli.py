"""``pico map check`` and ``pico map preview`` through the Typer test runner."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
from typer.testing import CliRunner

from pico_replay.cli import app
from tests.pico_stack.maps.heightmap_support import hospital_image, write_image

MAPS = Path(__file__).resolve().parents[3] / "maps"
runner = CliRunner()


def test_check_prints_one_summary_line_per_file(tmp_path: Path) -> None:
    files = [
        MAPS / "hospital2020.json",
        MAPS / "hospital2020.waypoints.json",
        MAPS / "hospital2020.scenario.json",
        write_image(tmp_path / "floor.pgm", hospital_image()),
    ]
    result = runner.invoke(app, ["map", "check", *map(str, files)])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert len(lines) == 4
    assert lines[0].startswith(f"{files[0]}: map 'hospital2020': ")
    assert "7 cabinets, 8 doors" in lines[0]
    assert "89 waypoints" in lines[1]
    assert "hospital on map 'hospital2020'" in lines[2]
    assert "[0, 3, 5]" in lines[2]
    assert lines[3].startswith(f"{files[3]}: map 'floor': ")
    assert "2 doors" in lines[3]
    # The hospital scenario is checked with the hospital stack: nothing to warn about.
    assert result.stderr == ""


def test_check_of_a_bad_file_is_one_stderr_line_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"points": [{"x": 0, "y": 0}, {"x": 1, "y": 0}], "walls": [[0, 5]]}))
    good = MAPS / "escape_basic.json"
    result = runner.invoke(app, ["map", "check", str(bad), str(good)])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"error: {bad}: walls[0][1]: point index 5 out of range (2 points)"
    ]
    assert "Traceback" not in result.output
    assert result.stdout.startswith(f"{good}: map 'escape_basic'")


def test_check_of_a_missing_file(tmp_path: Path) -> None:
    result = runner.invoke(app, ["map", "check", str(tmp_path / "none.json")])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {tmp_path / 'none.json'}: no such file"


def test_preview_writes_pngs_and_refuses_to_overwrite(tmp_path: Path) -> None:
    files = [MAPS / "escape_noisy.scenario.json", MAPS / "hospital2019.json"]
    out = tmp_path / "previews"
    result = runner.invoke(app, ["map", "preview", *map(str, files), "-o", str(out)])
    assert result.exit_code == 0, result.output
    written = [Path(line) for line in result.stdout.splitlines()]
    assert written == [out / "escape_noisy.scenario.png", out / "hospital2019.png"]
    for path in written:
        image = cv2.imread(str(path))
        assert image is not None
        assert image.shape[2] == 3
    again = runner.invoke(app, ["map", "preview", str(files[0]), "-o", str(out)])
    assert again.exit_code == 2
    assert len(again.stderr.splitlines()) == 1
    assert "exists already" in again.stderr
    forced = runner.invoke(app, ["map", "preview", str(files[0]), "-o", str(out), "--force"])
    assert forced.exit_code == 0


def test_preview_of_a_bad_or_mapless_file_fails_cleanly(tmp_path: Path) -> None:
    out = tmp_path / "p"
    graph = MAPS / "hospital2020.waypoints.json"
    result = runner.invoke(app, ["map", "preview", str(graph), "-o", str(out)])
    assert result.exit_code == 2
    assert "waypoint graph has no map" in result.stderr
    assert not out.exists(), "nothing is written when an input is unusable"
    bad = tmp_path / "bad.scenario.json"
    bad.write_text(json.dumps({"map": "missing.json", "mission": "escape"}))
    result = runner.invoke(app, ["map", "preview", str(bad), "-o", str(out)])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"error: {bad}: map: no such file {tmp_path}/missing.json"
    ]
    assert "Traceback" not in result.output


def test_shipped_previews_exist_and_are_small() -> None:
    previews = sorted((MAPS / "previews").glob("*.png"))
    scenarios = sorted(MAPS.glob("*.scenario.json"))
    assert [p.name for p in previews] == [s.name.removesuffix(".json") + ".png" for s in scenarios]
    assert all(p.stat().st_size < 300_000 for p in previews)
