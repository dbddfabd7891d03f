"""Shared paths of the shipped map files."""

from __future__ import annotations

from pathlib import Path

import pytest

MAPS_DIR = Path(__file__).resolve().parents[3] / "maps"


@pytest.fixture
def maps_dir() -> Path:
    return MAPS_DIR
