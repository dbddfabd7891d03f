"""Damaged logs: one clear error line, or recovery of every complete chunk."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from pico_replay.errors import IncompleteLogError, LogError
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import part_path
from pico_replay.run.records import TickRecord
from tests.pico_replay.log.log_support import synthetic_records, write_log


@pytest.fixture(scope="module")
def good_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list]:  # type: ignore[type-arg]
    records = list(synthetic_records(200))
    return write_log(tmp_path_factory.mktemp("good") / "run.mcap", records), records


def _one_line(err: LogError, path: Path) -> str:
    text = str(err)
    assert "\n" not in text
    assert text.startswith(str(path))
    return text


@pytest.mark.parametrize(
    ("content", "what"),
    [
        (b"", "empty file"),
        (b"hello, this is not a log at all", "not an MCAP file"),
        (b"\x89MCAP0\r\n", "nothing recoverable"),
    ],
)
def test_unreadable_files_give_one_line(tmp_path: Path, content: bytes, what: str) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    with pytest.raises(LogError) as info:
        LogReader(path)
    assert what in _one_line(info.value, path)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="no such file"):
        LogReader(tmp_path / "nope.mcap")
    with pytest.raises(LogError, match="is a directory"):
        LogReader(tmp_path)


@pytest.mark.parametrize("fraction", [0.02, 0.1, 0.33, 0.5, 0.77, 0.9, 0.999])
def test_truncated_logs_recover_every_complete_chunk(
    tmp_path: Path,
    good_log: tuple[Path, list[TickRecord]],
    fraction: float,
) -> None:
    source, records = good_log
    data = source.read_bytes()
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(IncompleteLogError) as info:
        LogReader(path)
    assert f"{path}: incomplete: truncated after byte " in _one_line(info.value, path)
    with LogReader(path, allow_incomplete=True) as reader:
        assert reader.incomplete
        assert reader.incomplete_reason is not None
        assert f"of {len(data[: int(len(data) * fraction)])}, in a " in reader.incomplete_reason
        summary = reader.summary()
        assert summary.problem is not None
        assert "\n" not in summary.problem
        got = list(reader.ticks())
        assert summary.tick_count == len(got)
        assert got == records[: len(got)]  # a prefix of whole ticks
        assert summary.metadata is not None
        assert summary.metadata.seed == 7
        assert reader.attachments() == {"map.json": b"{}"}
    if fraction >= 0.33:
        assert len(got) > 200 * fraction - 40  # at most about two chunks lost


def test_every_cut_point_is_an_error_line_or_a_recovery(
    tmp_path: Path,
    good_log: tuple[Path, list],  # type: ignore[type-arg]
) -> None:
    source, records = good_log
    data = source.read_bytes()
    path = tmp_path / "cut.mcap"
    for cut in range(0, len(data), max(1, len(data) // 97)):
        path.write_bytes(data[:cut])
        try:
            with LogReader(path, allow_incomplete=True) as reader:
                got = list(reader.ticks())
                assert reader.incomplete  # every cut loses at least the summary
        except LogError as err:
            _one_line(err, path)
            continue
        assert got == records[: len(got)]
        with pytest.raises(LogError) as info:  # and without leave, no cut is read
            list(LogReader(path).ticks())
        _one_line(info.value, path)


def test_corrupted_chunk_is_one_line(tmp_path: Path, good_log: tuple[Path, list]) -> None:  # type: ignore[type-arg]
    from mcap.reader import make_reader

    source, _ = good_log
    data = bytearray(source.read_bytes())
    with source.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunk = summary.chunk_indexes[len(summary.chunk_indexes) // 2]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle : middle + 64] = bytes(64)
    path = tmp_path / "zeroed.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(LogError) as info, LogReader(path) as reader:
        list(reader.ticks())
    _one_line(info.value, path)


def test_a_log_without_ticks_says_which_topic_is_missing(tmp_path: Path) -> None:
    from tests.pico_replay.log.bag_support import STRING, Kind, Messages, Msg, write

    m = Messages(ros1=False)
    plan = [Msg(k * 10**8, "/topic", STRING, m.string(f"hello {k}")) for k in range(10)]
    path = write(tmp_path / "talker.mcap", Kind.mcap, m, plan)  # a ROS 2 MCAP, not a pico log
    with LogReader(path) as reader:
        assert "/topic" in reader.summary().topics
        with pytest.raises(LogError, match="has no topic /pico/tick"):
            list(reader.ticks())
        with pytest.raises(LogError, match="no 'pico_run' metadata"):
            reader.metadata()


_KILLED_WRITER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    from pico_replay.log.metadata import RunMetadata, Source
    from pico_replay.log.writer import LogWriter
    from tests.pico_replay.log.log_support import synthetic_records

    with LogWriter(Path(sys.argv[1]), metadata=RunMetadata(Source.sim, seed=5)) as writer:
        for i, record in enumerate(synthetic_records(10**6)):
            writer.write_tick(record)
            if i == 400:
                print("running", flush=True)
    """
)


def test_sigkill_mid_recording_leaves_a_recoverable_part_file(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    with subprocess.Popen(
        [sys.executable, "-c", _KILLED_WRITER, str(path)],
        stdout=subprocess.PIPE,
        cwd=Path(__file__).parents[3],
    ) as proc:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == b"running"
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not path.exists()
    part = part_path(path)
    with pytest.raises(IncompleteLogError, match="incomplete: ends after byte"):
        LogReader(part)
    with LogReader(part, allow_incomplete=True) as reader:
        assert reader.incomplete
        got = list(reader.ticks())
        assert reader.summary().metadata is not None
    assert len(got) >= 380  # everything up to about one second before the kill
    assert got == list(synthetic_records(len(got)))
