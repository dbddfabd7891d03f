"""A small golden suite recorded once per session, and a way to forge a log's provenance."""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from pico_replay.golden.add import add_golden
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter

MAPS = Path(__file__).resolve().parents[3] / "maps"

#: (scenario, seconds): two short runs whose first divergence under min_line_length=50 is early.
SUITE = (("escape_noisy", 6.0), ("escape_narrow", 5.0))


@pytest.fixture(scope="session")
def recorded_suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("golden-suite")
    for name, seconds in SUITE:
        add_golden(MAPS / f"{name}.scenario.json", folder, duration_s=seconds)
    return folder


@pytest.fixture
def suite(recorded_suite: Path, tmp_path: Path) -> Path:
    """A private copy of the recorded suite (tests may change it)."""
    folder = tmp_path / "golden"
    shutil.copytree(recorded_suite, folder)
    return folder


Forge = Callable[..., Path]


@pytest.fixture
def forge() -> Forge:
    """``forge(src, dst, **metadata_changes)``: copy a log with its run metadata changed."""

    def rewrite(src: Path, dst: Path, **changes: Any) -> Path:
        with LogReader(src) as reader:
            metadata = dataclasses.replace(reader.metadata(), **changes)
            attachments = reader.attachments()
            records = list(reader.ticks())
            outcome = reader.summary().outcome
        with LogWriter(dst, metadata=metadata, attachments=attachments, force=True) as writer:
            for record in records:
                writer.write_tick(record)
            writer.close(outcome)
        return dst

    return rewrite
