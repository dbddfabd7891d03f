"""Acceptance of the hospital localization, through ``bench/localization.py``: global localization
from anywhere in the start area of both bundled hospitals converges within 3 s in at least 95 % of
50 seeded runs per map (certainty under its threshold, error under 5 cm and 2° against the
simulator's ground truth). Slow: about a hundred simulated runs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[3] / "bench" / "localization.py"


@pytest.mark.slow
def test_global_localization_converges_in_three_seconds() -> None:
    done = subprocess.run(
        [sys.executable, str(BENCH), "--json", "--runs", "50", "--skip-timing"],
        capture_output=True,
        text=True,
        check=False,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr
    figures = json.loads(done.stdout)
    assert figures["convergence_runs"] == 100
    assert figures["convergence_rate"] >= 0.95, figures
