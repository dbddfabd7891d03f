"""``pico plot``: the local world of a logged tick, with perception overrides."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from typer.testing import CliRunner

from pico_replay.cli import app

FAILURE_LOG = Path(__file__).resolve().parents[2] / "fixtures" / "escape_failure2020_mll50.mcap"
runner = CliRunner()


def _plot(tmp_path: Path, name: str, *args: str) -> np.ndarray:
    out = tmp_path / name
    result = runner.invoke(app, ["plot", str(FAILURE_LOG), "-o", str(out), *args])
    assert result.exit_code == 0, result.stderr
    image = cv2.imread(str(out))
    assert image is not None
    return image


def test_the_threshold_decides_whether_the_rear_wall_is_a_wall(tmp_path: Path) -> None:
    # Tick 6 of the 2020 failure: with 50 the part of the bottom wall towards the exit is only
    # points; with 20 it is a wall line (white), which is what lets the robot keep turning.
    strict = _plot(tmp_path, "50.png", "--tick", "6", "--size", "400")
    loose = _plot(tmp_path, "20.png", "--tick", "6", "--size", "400",
                  "--set", "perception.min_line_length=20")  # fmt: skip
    assert strict.shape == loose.shape == (400, 400, 3)
    white = np.all(loose == 255, axis=2).sum(), np.all(strict == 255, axis=2).sum()
    assert white[0] > white[1]


def test_a_tick_past_the_end_is_one_line(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["plot", str(FAILURE_LOG), "--tick", "999999", "-o", str(tmp_path / "x.png")]
    )
    assert result.exit_code == 2
    assert "no tick 999999" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()
