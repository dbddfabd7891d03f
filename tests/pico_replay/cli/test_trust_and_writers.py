"""What the bad-input table cannot say in one row: that --trust-log and the user's own
--stack do run a log's code, the pytest plugin's refusal, and one writer per log."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.errors import OutputError, OutputExistsError
from pico_replay.log.metadata import RunMetadata, Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter, part_path
from pico_replay.record import load_scenario, record
from tests.pico_replay.cli.test_bad_input_corpus import EVIL_MODULE, EVIL_SOURCE, _relabel, _spec
from tests.pico_replay.log.log_support import synthetic_records

ROOT = Path(__file__).resolve().parents[3]
MAPS = ROOT / "maps"


@pytest.fixture(scope="module")
def plain_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plain") / "run.mcap"
    record(load_scenario(MAPS / "escape_basic.scenario.json"), out, seed=2, duration_s=1.5)
    return out


def _folder_with_evil_log(tmp: Path, plain_log: Path) -> Path:
    (tmp / f"{EVIL_MODULE}.py").write_text(EVIL_SOURCE)
    (tmp / "golden").mkdir()
    _relabel(plain_log, tmp / "golden" / "evil.mcap", _spec(f"{EVIL_MODULE}:stack"))
    return tmp / "golden" / "evil.mcap"


def _pico(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pico_replay", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
    )


def test_trust_log_and_the_users_own_stack_do_run_the_import_path(
    tmp_path: Path, plain_log: Path
) -> None:
    log = _folder_with_evil_log(tmp_path, plain_log)
    marker = tmp_path / "IMPORTED"
    done = _pico(tmp_path, "replay", str(log), "--check")
    assert done.returncode == 2
    assert not marker.exists()
    done = _pico(tmp_path, "replay", str(log), "--check", "--trust-log")
    assert done.returncode == 0, done.stderr
    assert "self-check passed" in done.stdout
    assert marker.exists()
    marker.unlink()
    done = _pico(tmp_path, "replay", str(log), "--diff", "--stack", f"{EVIL_MODULE}:stack")
    assert done.returncode == 0, done.stderr
    assert marker.exists()


def test_the_pytest_plugin_does_not_import_what_a_golden_log_names(
    tmp_path: Path, plain_log: Path
) -> None:
    _folder_with_evil_log(tmp_path, plain_log)
    marker = tmp_path / "IMPORTED"
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--pico-golden"]
    done = subprocess.run(
        [*args, "golden"], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert done.returncode == 1, done.stdout
    assert "a log is data and is not run: pass --trust-log" in done.stdout
    assert not marker.exists()
    done = subprocess.run(
        [*args, "golden", "--pico-golden-trust-log"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout
    assert marker.exists()


def test_a_second_writer_of_a_log_fails_cleanly(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    records = list(synthetic_records(5))
    meta = RunMetadata(Source.sim)
    with LogWriter(path, metadata=meta) as first:
        with pytest.raises(OutputExistsError, match="exists already"):
            LogWriter(path, metadata=meta)
        with pytest.raises(OutputError, match=f"another process is writing {path}.part"):
            LogWriter(path, metadata=meta, force=True)
        for r in records:
            first.write_tick(r)
    with LogReader(path) as reader:
        assert list(reader.ticks()) == records
    # A .part nobody holds (a killed recording's) is taken over with --force.
    part_path(path).write_bytes(b"left by a killed recording")
    with LogWriter(path, metadata=meta, force=True) as writer:
        writer.write_tick(records[0])
    assert not part_path(path).exists()
    with LogReader(path) as reader:
        assert reader.summary().tick_count == 1


def test_two_records_to_one_output(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    long_run = tmp_path / "long.scenario.json"
    text = (MAPS / "escape_basic.scenario.json").read_text()
    long_run.write_text(text.replace('"escape_basic.json"', f'"{MAPS / "escape_basic.json"}"'))
    cmd = [sys.executable, "-m", "pico_replay", "record", str(long_run), "-o", str(out)]
    with subprocess.Popen(
        [*cmd, "--seed", "5"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as first:
        deadline = time.monotonic() + 60
        while not part_path(out).exists() and time.monotonic() < deadline:
            assert first.poll() is None, "the first recording ended too soon"
            time.sleep(0.01)
        second = CliRunner().invoke(
            app, ["record", str(long_run), "-o", str(out), "--force", "--duration", "1"]
        )
        assert second.exit_code == 2
        assert f"another process is writing {out}.part" in second.stderr
        assert "Traceback" not in second.output
        os.kill(first.pid, signal.SIGINT)
        _, err = first.communicate(timeout=60)
    assert first.returncode == 130, err
    with LogReader(out) as reader:  # the first run's, whole
        assert not reader.incomplete
        assert reader.metadata().seed == 5
    assert not part_path(out).exists()
