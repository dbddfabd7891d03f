"""A recorded hospital run (particle filter on corners, its own random stream) replays to the
same traces, and to byte-identical logs in two processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pico_replay.log.reader import LogReader
from pico_replay.record import load_scenario, record
from pico_replay.replay import Side, recorded_side, run_side, self_check
from tests.pico_replay.log.log_support import untimed_messages

MAPS = Path(__file__).resolve().parents[3] / "maps"


@pytest.fixture(scope="module")
def hospital_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 s of the hospital2020 scenario with the hospital stack (uncertain odometry)."""
    out = tmp_path_factory.mktemp("hospital") / "hospital2020.mcap"
    record(
        load_scenario(MAPS / "hospital2020.scenario.json"), out, stack="hospital", duration_s=2.0
    )
    return out


def test_replay_reproduces_the_recorded_particles_and_poses(hospital_log: Path) -> None:
    recorded = recorded_side(hospital_log)
    replayed = run_side(hospital_log, Side())
    assert len(recorded.records) == len(replayed.records) == 40
    assert self_check(recorded.records, replayed.records).passed
    last = replayed.records[-1].trace
    assert last.pose is not None
    assert last.pose.frame == "map"
    assert last.debug is not None
    assert last.debug.particles_in_map.shape[0] > 0
    for old, new in zip(recorded.records, replayed.records, strict=True):
        assert old.trace.debug == new.trace.debug


def test_hospital_replay_is_byte_identical_across_processes(
    hospital_log: Path, tmp_path: Path
) -> None:
    outs = [tmp_path / "a.mcap", tmp_path / "b.mcap"]
    for k, out in enumerate(outs):
        subprocess.run(
            [sys.executable, "-m", "pico_replay", "replay", str(hospital_log), "-o", str(out)],
            check=True,
            capture_output=True,
            env={**os.environ, "PYTHONHASHSEED": str(k + 3)},
        )
    # Byte-identical except /stack/timing, the measured wall time of each step.
    assert untimed_messages(outs[0]) == untimed_messages(outs[1])
    with LogReader(outs[0]) as reader, LogReader(outs[1]) as other:
        assert reader.metadata() == other.metadata()
        assert reader.attachments() == other.attachments()
