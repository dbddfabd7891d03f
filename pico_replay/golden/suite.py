"""A golden suite: a folder of reference logs, each with its tolerance file, and their provenance.

A golden log is a pico log whose recorded commands and traces are the reference outputs of the
stack on the log's recorded inputs. Its provenance (``pico_run`` metadata) says which stack spec
(stack, components, parameters, seed) produced those outputs and at which git commit (+ dirty
flag). A log without that provenance cannot be a reference: there is no way to tell what it should
be compared with, so it is an error rather than a guess.

Discovery: every ``*.mcap`` directly in the folder, by name; hidden files (a staged update, see
:mod:`pico_replay.golden.update`) and unfinished ``.part`` files are not logs of the suite.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pico_stack
from pico_replay.errors import LogError, PicoError
from pico_replay.log.metadata import RunMetadata, git_revision

__all__ = [
    "GoldenError",
    "Provenance",
    "Revision",
    "discover",
    "provenance",
    "working_revision",
]


class GoldenError(PicoError):
    """A golden-suite operation cannot be done as asked (no such folder, a refused update)."""


@dataclass(frozen=True, slots=True)
class Revision:
    """A git commit of the stack and whether its work tree had uncommitted changes."""

    commit: str | None
    dirty: bool | None

    def label(self) -> str:
        if self.commit is None:
            return "no git commit"
        return self.commit[:12] + (" (dirty)" if self.dirty else "")


@dataclass(frozen=True, slots=True)
class Provenance:
    """Who produced a golden log's reference outputs: the stack spec, its seed and revision."""

    stack: dict[str, Any]
    seed: int
    revision: Revision
    scenario: str | None
    replay_mode: str | None  # None: recorded by `pico record`; else how `golden update` made it

    def to_json(self) -> dict[str, Any]:
        return {
            "stack": self.stack,
            "seed": self.seed,
            "git_commit": self.revision.commit,
            "git_dirty": self.revision.dirty,
            "scenario": self.scenario,
            "replay_mode": self.replay_mode,
        }


def provenance(metadata: RunMetadata, log: Path) -> Provenance:
    """The provenance of a golden log; raises :class:`LogError` naming what is missing."""
    missing = [
        name
        for name, value in (
            ("stack spec", metadata.stack),
            ("seed", metadata.seed),
            ("git commit", metadata.git_commit),
        )
        if value is None
    ]
    if missing:
        raise LogError(
            f"{log}: not a golden log, its provenance has no {' and no '.join(missing)} "
            "(re-record it with `pico golden add`)"
        )
    assert metadata.stack is not None
    assert metadata.seed is not None
    return Provenance(
        stack=dict(metadata.stack),
        seed=metadata.seed,
        revision=Revision(metadata.git_commit, metadata.git_dirty),
        scenario=metadata.scenario,
        replay_mode=metadata.extra.get("replay_mode"),
    )


def working_revision() -> Revision:
    """The git revision of the ``pico_stack`` the working tree imports."""
    commit, dirty = git_revision(Path(pico_stack.__file__).parent)
    return Revision(commit, dirty)


def discover(paths: Path | list[Path]) -> list[Path]:
    """The golden logs of a folder (or the given log files), sorted by file name.

    Raises :class:`LogError` when a path does not exist or the folder holds no log: an empty
    suite must not pass.
    """
    items = [paths] if isinstance(paths, Path) else list(paths)
    logs: list[Path] = []
    for item in items:
        if item.is_dir():
            found = [p for p in item.glob("*.mcap") if p.is_file() and not p.name.startswith(".")]
            if not found:
                raise LogError(f"{item}: no golden logs (*.mcap) in this folder")
            logs += found
        elif item.is_file():
            logs.append(item)
        else:
            raise LogError(f"{item}: no such file or folder")
    names = [p.name for p in logs]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise GoldenError(f"two golden logs are named {duplicates[0]!r}; names must be unique")
    return sorted(logs, key=lambda p: p.name)
