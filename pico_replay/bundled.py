"""The maps, scenarios and waypoint graphs that ship with pico-replay.

They live in the repository's top-level ``maps/`` folder and are installed as the package data of
``pico_replay.maps`` (``pyproject.toml`` maps that package to the folder), so a plain
``pip install`` carries them and :mod:`importlib.resources` finds them in a clone and in an
installed wheel alike. A bundled scenario is named by its path below ``maps/`` without the
``.scenario.json`` suffix: ``escape_basic``, ``hospital2020``,
``escape_failure2020/min_line_length_50``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from pico_replay.errors import PicoError

__all__ = [
    "SCENARIO_SUFFIX",
    "BundledScenario",
    "ScenarioNotFoundError",
    "bundled_root",
    "bundled_scenario",
    "bundled_scenarios",
    "resolve_scenario",
]

SCENARIO_SUFFIX = ".scenario.json"
_PACKAGE = "pico_replay.maps"


class ScenarioNotFoundError(PicoError):
    """A scenario argument is neither a file nor a bundled scenario (unreadable input: 3)."""

    exit_code = 3


@dataclass(frozen=True, slots=True)
class BundledScenario:
    """One bundled scenario: its ``name`` (see the module docstring), file, mission and the
    description it gives of itself."""

    name: str
    path: Path
    mission: str
    description: str


def bundled_root() -> Path:
    """The folder that holds the bundled maps (a real folder: scenarios name their maps by
    relative path, so they must be read from a file system, not from inside an archive)."""
    try:
        root = resources.files(_PACKAGE)
    except ModuleNotFoundError as err:
        raise PicoError(
            f"the bundled maps ({_PACKAGE}) are not installed; reinstall pico-replay"
        ) from err
    # A folder in site-packages for a wheel, the clone's maps/ folder for an editable install.
    if not isinstance(root, Path) or not root.is_dir():
        raise PicoError(f"{root}: the bundled maps are not on a file system")
    return root


def bundled_scenarios() -> list[BundledScenario]:
    """Every bundled scenario, sorted by name."""
    root = bundled_root()
    out: list[BundledScenario] = []
    for path in sorted(root.rglob(f"*{SCENARIO_SUFFIX}")):
        name = path.relative_to(root).as_posix().removesuffix(SCENARIO_SUFFIX)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:  # pragma: no cover - a broken install
            raise PicoError(f"{path}: bundled scenario unreadable: {err}") from err
        out.append(
            BundledScenario(
                name=name,
                path=path,
                mission=str(data.get("mission", "")),
                description=str(data.get("description", "")),
            )
        )
    return out


def bundled_scenario(name: str) -> Path:
    """The file of the bundled scenario ``name``; a :class:`PicoError` naming the choices when
    there is none."""
    for scenario in bundled_scenarios():
        if scenario.name == name.removesuffix(SCENARIO_SUFFIX):
            return scenario.path
    names = ", ".join(s.name for s in bundled_scenarios())
    raise ScenarioNotFoundError(
        f"{name}: no such file, and no bundled scenario of that name ({names})"
    )


def resolve_scenario(argument: str | Path) -> Path:
    """A scenario argument as a file: an existing path as it is, else a bundled scenario name."""
    path = Path(argument)
    if path.exists():
        return path
    text = str(argument)
    if text.endswith(SCENARIO_SUFFIX) and ("/" in text or "\\" in text):
        # A path that does not exist: say so, rather than look it up among the bundled names.
        raise ScenarioNotFoundError(f"{path}: no such file")
    return bundled_scenario(text)
