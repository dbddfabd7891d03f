"""Incomplete logs through the commands that read them: ``replay`` in every mode, ``view``,
``plot`` and ``info`` exit 3 with ``LOG: incomplete: <reason>``, and with ``--allow-incomplete``
every output says it comes from an incomplete log."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.errors import IncompleteLogError
from pico_replay.log.metadata import SOURCE_INCOMPLETE, RunMetadata, Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from tests.pico_replay.log.log_support import (
    INCOMPLETE_KINDS,
    incomplete_copy,
    rewrite_with_mcap_writer,
)

runner = CliRunner()


def _cli(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def _says_incomplete(stderr: str, log: Path) -> None:
    """One error line ``LOG: incomplete: <reason>`` and no traceback."""
    assert f"{log}: incomplete: " in stderr
    assert "Traceback" not in stderr
    line = next(line for line in stderr.splitlines() if "incomplete:" in line)
    assert line.startswith("error: ")


@pytest.mark.parametrize("kind", INCOMPLETE_KINDS)
def test_check_of_an_incomplete_log_is_exit_3_not_a_pass(
    escape_log: Path, tmp_path: Path, kind: str
) -> None:
    log = incomplete_copy(escape_log, tmp_path, kind)
    code, out, err = _cli("replay", str(log), "--check")
    assert code == 3, out + err
    _says_incomplete(err, log)
    assert "passed" not in out


@pytest.mark.parametrize("kind", ["truncated", "gap", "index"])
def test_diff_of_an_incomplete_log_is_exit_3_not_a_verdict(
    escape_log: Path, tmp_path: Path, kind: str
) -> None:
    log = incomplete_copy(escape_log, tmp_path, kind)
    code, out, err = _cli("replay", str(log), "--diff", "--json")
    assert code == 3, out + err
    _says_incomplete(err, log)
    assert out == ""


def test_gap_and_index_damage_are_named(escape_log: Path, tmp_path: Path) -> None:
    (tmp_path / "gap").mkdir()
    gap = incomplete_copy(escape_log, tmp_path / "gap", "gap")
    _, _, err = _cli("replay", str(gap), "--check")
    assert "incomplete: tick 20 missing (tick 21 at log time " in err
    index = incomplete_copy(escape_log, tmp_path, "index")
    _, _, err = _cli("replay", str(index), "--check")
    assert "incomplete: its summary section (bytes " in err
    assert "fails its CRC check" in err


@pytest.mark.parametrize("kind", ["truncated", "part"])
def test_replay_out_of_an_incomplete_log_writes_nothing(
    escape_log: Path, tmp_path: Path, kind: str
) -> None:
    log = incomplete_copy(escape_log, tmp_path, kind)
    out = tmp_path / "out.mcap"
    code, _, err = _cli("replay", str(log), "-o", str(out))
    assert code == 3
    _says_incomplete(err, log)
    assert not out.exists()


def test_allowed_check_passes_on_what_the_log_holds_and_says_so(
    escape_log: Path, tmp_path: Path
) -> None:
    log = incomplete_copy(escape_log, tmp_path, "truncated")
    code, out, err = _cli("replay", str(log), "--check", "--allow-incomplete")
    assert code == 0, out + err
    assert "ticks of an incomplete log (truncated after byte " in out
    assert f"warning: {log}: incomplete: truncated after byte " in err


def test_allowed_diff_json_and_junit_carry_the_reason(escape_log: Path, tmp_path: Path) -> None:
    log = incomplete_copy(escape_log, tmp_path, "truncated")
    junit = tmp_path / "report.xml"
    code, out, err = _cli(
        "replay", str(log), "--diff", "--json", "--allow-incomplete", "--junit", str(junit)
    )
    assert code == 0, out + err
    data = json.loads(out)
    assert data["verdict"] == "pass"
    assert data["incomplete"].startswith("truncated after byte ")
    assert f"{log}: incomplete: " in err
    cases = ET.parse(junit).getroot().iter("testcase")
    for case in cases:
        found = case.find("properties/property[@name='incomplete']")
        assert found is not None
        assert found.get("value") == data["incomplete"]
        assert "from an incomplete log" in (case.findtext("system-err") or "")


def test_a_complete_log_has_no_incomplete_key_value(escape_log: Path) -> None:
    code, out, _ = _cli("replay", str(escape_log), "--diff", "--json")
    assert code == 0
    assert json.loads(out)["incomplete"] is None


def test_allowed_out_log_says_it_came_from_an_incomplete_log(
    escape_log: Path, tmp_path: Path
) -> None:
    log = incomplete_copy(escape_log, tmp_path, "gap")
    out = tmp_path / "out.mcap"
    code, _, err = _cli("replay", str(log), "-o", str(out), "--allow-incomplete")
    assert code == 0, err
    assert "incomplete: tick 20 missing" in err
    with LogReader(out, allow_incomplete=True) as reader:
        reason = reader.metadata().extra[SOURCE_INCOMPLETE]
        assert reason.startswith("tick 20 missing")
        assert len(list(reader.ticks())) == 159
    with pytest.raises(IncompleteLogError, match="made from an incomplete log"):
        LogReader(out)
    code, _, err = _cli("info", str(out))  # and it is not a complete-looking log to others
    assert code == 3
    assert f"{out}: incomplete: made from an incomplete log (tick 20 missing" in err
    code, _, err = _cli("replay", str(out), "--check")
    assert code == 3
    _says_incomplete(err, out)


def test_view_and_plot_of_an_incomplete_log(escape_log: Path, tmp_path: Path) -> None:
    log = incomplete_copy(escape_log, tmp_path, "truncated")
    rrd, png = tmp_path / "view.rrd", tmp_path / "tick.png"
    code, _, err = _cli("view", str(log), "-o", str(rrd))
    assert code == 3
    _says_incomplete(err, log)
    assert not rrd.exists()
    code, _, err = _cli("plot", str(log), "--tick", "5", "-o", str(png))
    assert code == 3
    _says_incomplete(err, log)
    assert not png.exists()
    code, _, err = _cli("view", str(log), "-o", str(rrd), "--allow-incomplete")
    assert code == 0, err
    assert f"warning: {log}: incomplete: " in err
    code, _, err = _cli("plot", str(log), "--tick", "5", "-o", str(png), "--allow-incomplete")
    assert code == 0, err
    assert f"warning: {log}: incomplete: " in err
    assert png.read_bytes().startswith(b"\x89PNG")


def test_view_finds_a_missing_tick_while_reading(escape_log: Path, tmp_path: Path) -> None:
    log = incomplete_copy(escape_log, tmp_path, "gap")
    rrd = tmp_path / "view.rrd"
    code, _, err = _cli("view", str(log), "-o", str(rrd))
    assert code == 3
    assert f"{log}: incomplete: tick 20 missing" in err
    assert not rrd.exists()


def test_info_of_an_incomplete_log(escape_log: Path, tmp_path: Path) -> None:
    log = incomplete_copy(escape_log, tmp_path, "gap")
    code, out, err = _cli("info", str(log), "--json")
    assert code == 3
    data = json.loads(out)
    assert data["incomplete"] is True
    assert data["incomplete_reason"].startswith("tick 20 missing")
    assert err.startswith(f"{log}: incomplete: tick 20 missing")
    code, _, err = _cli("info", str(log), "--allow-incomplete")
    assert code == 0
    assert f"warning: {log}: incomplete: tick 20 missing" in err


def test_a_log_without_ticks_is_said_to_have_none(tmp_path: Path) -> None:
    log = tmp_path / "empty.mcap"
    spec = {"stack": "escape", "components": {}, "params": {}, "seed": 1}
    with LogWriter(log, metadata=RunMetadata(Source.sim, seed=1, stack=spec)):
        pass
    code, _, err = _cli("info", str(log))
    assert code == 0
    assert "has no ticks" in err
    assert "not a pico log" not in err
    code, _, err = _cli("replay", str(log), "--check")
    assert code == 3
    assert f"{log}: has no ticks" in err


def test_random_bytes_in_a_tick_message_are_one_line_and_exit_3(
    escape_log: Path, tmp_path: Path
) -> None:
    noise = np.random.default_rng(5).integers(0, 256, 120, dtype=np.uint8).tobytes()
    log = rewrite_with_mcap_writer(tmp_path / "noise.mcap", escape_log, noise)
    code, _, err = _cli("replay", str(log), "--check")
    assert code == 3
    assert "Traceback" not in err
    assert err.count("\n") == 1
    assert f"{log}: undecodable /pico/tick message at log time " in err
