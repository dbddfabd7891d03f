"""A short simulated log shared by the replay tests (recorded once per test session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pico_replay.record import load_scenario, record

MAPS = Path(__file__).resolve().parents[3] / "maps"


@pytest.fixture(scope="session")
def escape_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """8 s of the escape_basic scenario with the default stack (160 ticks at 20 Hz)."""
    out = tmp_path_factory.mktemp("replay") / "escape_basic.mcap"
    record(load_scenario(MAPS / "escape_basic.scenario.json"), out, duration_s=8.0)
    return out
