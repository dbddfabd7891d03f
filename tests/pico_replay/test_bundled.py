"""The bundled maps are package data: found through importlib.resources, named by ``pico map list``,
usable by name wherever a scenario file is expected, and all listed in the wheel's packages."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.bundled import bundled_root, bundled_scenario, bundled_scenarios, resolve_scenario
from pico_replay.cli import app
from pico_replay.record import load_scenario
from pico_stack.errors import PicoError

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


def test_the_bundled_folder_is_the_clones_maps_folder() -> None:
    assert bundled_root().resolve() == (ROOT / "maps").resolve()


def test_every_scenario_file_of_maps_is_bundled_under_its_relative_name() -> None:
    on_disk = sorted(
        p.relative_to(ROOT / "maps").as_posix().removesuffix(".scenario.json")
        for p in (ROOT / "maps").rglob("*.scenario.json")
    )
    names = [s.name for s in bundled_scenarios()]
    assert names == on_disk
    assert "escape_failure2020/min_line_length_50" in names
    assert {s.mission for s in bundled_scenarios()} == {"escape", "hospital"}


def test_a_name_resolves_to_its_file_and_loads() -> None:
    path = bundled_scenario("escape_basic")
    assert path.name == "escape_basic.scenario.json"
    assert load_scenario("escape_basic").name == "escape_basic"
    assert bundled_scenario("escape_basic.scenario.json") == path


def test_an_existing_path_wins_over_a_bundled_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    own = tmp_path / "escape_basic"
    own.write_text("{}")
    monkeypatch.chdir(tmp_path)
    assert resolve_scenario("escape_basic") == Path("escape_basic")


def test_an_unknown_name_names_the_choices() -> None:
    with pytest.raises(PicoError, match=r"no bundled scenario of that name.*escape_basic"):
        resolve_scenario("no_such_room")
    with pytest.raises(PicoError, match=r"^maps/x\.scenario\.json: no such file$"):
        resolve_scenario("maps/x.scenario.json")


def test_map_list_prints_every_bundled_scenario(tmp_path: Path) -> None:
    result = runner.invoke(app, ["map", "list", "--json"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert [r["name"] for r in rows] == [s.name for s in bundled_scenarios()]
    assert all(Path(r["path"]).is_file() for r in rows)
    text = runner.invoke(app, ["map", "list"])
    assert text.exit_code == 0
    assert len(text.stdout.splitlines()) == len(rows)
    assert "hospital2020" in text.stdout


def test_record_takes_a_bundled_name_from_any_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["record", "escape_basic", "-o", "run.mcap", "--duration", "0.5"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "run.mcap").stat().st_size > 0
    missing = runner.invoke(app, ["record", "no_such_room", "-o", "x.mcap"])
    assert missing.exit_code == 3
    assert "no bundled scenario of that name" in missing.stderr
    assert not (tmp_path / "x.mcap").exists()


def test_pyproject_lists_every_package_folder_and_maps_the_bundled_one() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = sorted(
        ".".join(p.parent.relative_to(ROOT).parts)
        for top in ("pico_stack", "pico_replay")
        for p in (ROOT / top).rglob("__init__.py")
    )
    listed = sorted(config["packages"])
    assert listed == sorted([*folders, "pico_replay.maps"])
    assert config["package-dir"] == {"pico_replay.maps": "maps"}
