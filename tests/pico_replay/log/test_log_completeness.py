"""Whether the reader read the whole log: missing ticks, summaries that fail their CRC or
disagree with their statistics, damaged messages, empty logs, and a fuzz of cut, flipped and
dropped bytes (never a silent partial read that claims to be complete)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pico_replay.errors import IncompleteLogError, LogError
from pico_replay.log import schema
from pico_replay.log.metadata import SOURCE_INCOMPLETE, RunMetadata, Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from pico_replay.run.records import TickRecord
from tests.pico_replay.log.log_support import rewrite_with_mcap_writer, synthetic_records, write_log

_RECORD = struct.Struct("<BQ")
_FOOTER = struct.Struct("<BQQQI")


@pytest.fixture(scope="module")
def records() -> list[TickRecord]:
    return list(synthetic_records(120, beams=50))


@pytest.fixture(scope="module")
def good_log(tmp_path_factory: pytest.TempPathFactory, records: list[TickRecord]) -> Path:
    # Chunks of about a quarter second, so that a small log has several.
    return write_log(
        tmp_path_factory.mktemp("good") / "run.mcap", records, flush_interval_ns=250_000_000
    )


def _one_line(err: BaseException, path: Path) -> str:
    text = str(err)
    assert "\n" not in text
    assert text.startswith(f"{path}: ")
    return text


def _summary_records(data: bytes | bytearray) -> list[tuple[int, int, int]]:
    """``(opcode, start, end)`` of each record of the summary section of ``data``."""
    _, _, start, offsets, _ = _FOOTER.unpack_from(data, len(data) - 8 - _FOOTER.size)
    out, at = [], start
    while at < offsets:
        opcode, length = _RECORD.unpack_from(data, at)
        out.append((opcode, at, at + _RECORD.size + length))
        at += _RECORD.size + length
    return out


def _with_new_summary_crc(data: bytearray) -> bytes:
    """``data`` with the footer's summary CRC recomputed over its (edited) summary."""
    footer = len(data) - 8 - _FOOTER.size
    _, _, start, _, _ = _FOOTER.unpack_from(data, footer)
    crc = zlib.crc32(bytes(data[start : footer + _FOOTER.size - 4]))
    struct.pack_into("<I", data, footer + _FOOTER.size - 4, crc)
    return bytes(data)


# -- missing ticks --------------------------------------------------------------------------------


def test_a_missing_tick_is_a_gap_not_a_shorter_run(tmp_path: Path, records: list) -> None:  # type: ignore[type-arg]
    kept = records[:5] + records[6:]
    path = write_log(tmp_path / "gap.mcap", kept)
    with LogReader(path) as reader:
        assert not reader.incomplete  # its summary is whole: the gap shows when reading
        with pytest.raises(IncompleteLogError) as info:
            list(reader.ticks())
    text = _one_line(info.value, path)
    assert "incomplete: tick 5 missing (tick 6 at log time 350000000 ns follows tick 4)" in text
    with LogReader(path, allow_incomplete=True) as reader:
        assert list(reader.ticks()) == kept
        assert reader.incomplete_reason is not None
        assert reader.incomplete_reason.startswith("tick 5 missing")
    with LogReader(path, allow_incomplete=True) as reader:  # timeline() checks the ticks too
        reader.timeline()
        assert reader.incomplete_reason is not None


def test_a_window_of_ticks_is_not_a_gap(tmp_path: Path, records: list) -> None:  # type: ignore[type-arg]
    path = write_log(tmp_path / "window.mcap", records[10:40])  # a replay of --from 10t --to 40t
    with LogReader(path) as reader:
        assert list(reader.ticks()) == records[10:40]
        assert list(reader.ticks(records[20].tick.t_ns)) == records[20:40]
        assert reader.incomplete_reason is None


# -- the summary ----------------------------------------------------------------------------------


def test_a_damaged_chunk_index_fails_the_summary_crc(
    tmp_path: Path,
    good_log: Path,
    records: list,  # type: ignore[type-arg]
) -> None:
    data = bytearray(good_log.read_bytes())
    chunk_index = next(r for r in _summary_records(data) if r[0] == 0x08)
    data[chunk_index[1] + _RECORD.size + 8] ^= 0x40  # its message end time
    path = tmp_path / "index.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(IncompleteLogError) as info:
        LogReader(path)
    assert "incomplete: its summary section (bytes " in _one_line(info.value, path)
    assert "fails its CRC check" in str(info.value)
    with LogReader(path, allow_incomplete=True) as reader:  # the data section is whole
        assert list(reader.ticks()) == records
        assert reader.summary().tick_count == len(records)


def test_statistics_that_disagree_with_themselves(tmp_path: Path, good_log: Path) -> None:
    data = bytearray(good_log.read_bytes())
    stats = next(r for r in _summary_records(data) if r[0] == 0x0B)
    count = struct.unpack_from("<Q", data, stats[1] + _RECORD.size)[0]
    struct.pack_into("<Q", data, stats[1] + _RECORD.size, count + 1)
    path = tmp_path / "stats.mcap"
    path.write_bytes(_with_new_summary_crc(data))
    with pytest.raises(IncompleteLogError, match=f"its statistics count {count + 1} messages"):
        LogReader(path)


def test_statistics_that_count_messages_the_chunk_indexes_do_not_hold(
    tmp_path: Path, good_log: Path
) -> None:
    data = bytearray(good_log.read_bytes())
    stats = next(r for r in _summary_records(data) if r[0] == 0x0B)
    body = stats[1] + _RECORD.size
    count = struct.unpack_from("<Q", data, body)[0]
    struct.pack_into("<Q", data, body, count + 1)
    # The first channel count (after the fixed fields and the map's byte length) goes up too.
    first = body + struct.calcsize("<QHIIIIQQI")
    channel, n = struct.unpack_from("<HQ", data, first)
    struct.pack_into("<HQ", data, first, channel, n + 1)
    path = tmp_path / "counts.mcap"
    path.write_bytes(_with_new_summary_crc(data))
    with pytest.raises(IncompleteLogError) as info:
        LogReader(path)
    text = _one_line(info.value, path)
    assert (
        f"its statistics count {n + 1} messages on channel {channel}, its chunk indexes {n}" in text
    )


def test_an_attachment_that_fails_its_crc_is_an_error(tmp_path: Path, good_log: Path) -> None:
    data = bytearray(good_log.read_bytes())
    at = data.index(b"map.json")
    data[at + len("map.json") + 4 + len("application/json") + 8] ^= 0x01  # the "{" of "{}"
    path = tmp_path / "attachment.mcap"
    path.write_bytes(bytes(data))
    with LogReader(path) as reader, pytest.raises(LogError) as info:
        reader.attachments()
    assert "attachment 'map.json' fails its CRC check" in _one_line(info.value, path)


# -- what a log says about itself -----------------------------------------------------------------


def test_a_log_written_from_an_incomplete_log_is_incomplete(tmp_path: Path, records: list) -> None:  # type: ignore[type-arg]
    meta = RunMetadata(Source.sim, seed=1, extra={SOURCE_INCOMPLETE: "tick 5 missing"})
    path = write_log(tmp_path / "derived.mcap", records[:3], metadata=meta)
    with pytest.raises(IncompleteLogError, match=r"made from an incomplete log \(tick 5 missing"):
        LogReader(path)
    with LogReader(path, allow_incomplete=True) as reader:
        assert list(reader.ticks()) == records[:3]


def test_a_log_without_ticks_says_so(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    with LogWriter(path, metadata=RunMetadata(Source.sim, seed=1)):
        pass
    with LogReader(path) as reader:
        assert not reader.incomplete
        with pytest.raises(LogError) as info:
            list(reader.ticks())
    assert "has no ticks" in _one_line(info.value, path)


def test_a_foreign_mcap_of_a_pico_log_reads(tmp_path: Path, good_log: Path, records: list) -> None:  # type: ignore[type-arg]
    path = rewrite_with_mcap_writer(tmp_path / "foreign.mcap", good_log, None)
    with LogReader(path) as reader:
        assert list(reader.ticks()) == records[:4]


@pytest.mark.parametrize("size", [0, 3, 60, 200])
def test_random_bytes_in_a_tick_message_are_one_line(
    tmp_path: Path, good_log: Path, size: int
) -> None:
    noise = np.random.default_rng(size).integers(0, 256, size, dtype=np.uint8).tobytes()
    path = rewrite_with_mcap_writer(tmp_path / "noise.mcap", good_log, noise)
    with LogReader(path) as reader, pytest.raises(LogError) as info:
        list(reader.ticks())
    text = _one_line(info.value, path)
    assert f"undecodable {schema.TICK} message at log time 150000000 ns" in text


# -- fuzz -----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, list[TickRecord], dict]:  # type: ignore[type-arg]
    records = list(synthetic_records(12, beams=8))
    path = write_log(
        tmp_path_factory.mktemp("tiny") / "tiny.mcap", records, flush_interval_ns=100_000_000
    )
    with LogReader(path) as reader:
        attachments = reader.attachments()
    return path.read_bytes(), records, attachments


def _chunk_spans(data: bytes) -> list[tuple[int, int]]:
    """``(start, end)`` of each chunk record of ``data`` with the message indexes after it."""
    spans, at = [], 8
    while at < len(data) - 8:
        opcode, length = _RECORD.unpack_from(data, at)
        end = at + _RECORD.size + length
        if opcode == 0x06:
            spans.append([at, end])
        elif opcode == 0x07 and spans and spans[-1][1] == at:
            spans[-1][1] = end
        at = end
    return [(a, b) for a, b in spans]


def _damaged(data: bytes, kind: str, at: int, flips: list[tuple[int, int]]) -> bytes:
    """``data`` cut at ``at``, with bytes XORed at ``flips``, or without one of its chunks."""
    if kind == "cut":
        return data[: at % len(data)]
    if kind == "flip":
        out = bytearray(data)
        for position, mask in flips:
            out[position % len(data)] ^= mask
        return bytes(out)
    spans = _chunk_spans(data)
    start, end = spans[at % len(spans)]
    return data[:start] + data[end:]


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    kind=st.sampled_from(["cut", "flip", "drop"]),
    at=st.integers(0, 2**32),
    flips=st.lists(st.tuples(st.integers(0, 2**32), st.integers(1, 255)), min_size=1, max_size=3),
)
def test_damaged_logs_read_whole_or_say_they_did_not(
    tmp_path: Path,
    tiny: tuple[bytes, list, dict],  # type: ignore[type-arg]
    kind: str,
    at: int,
    flips: list[tuple[int, int]],
) -> None:
    original, records, attachments = tiny
    damaged = _damaged(original, kind, at, flips)
    path = tmp_path / "fuzz.mcap"
    path.write_bytes(damaged)
    # Strict: either the whole, identical log, or a LogError (incomplete or unreadable).
    try:
        with LogReader(path) as reader:
            got = list(reader.ticks())
            assert got == records
            assert reader.attachments() == attachments
            assert reader.incomplete_reason is None
    except LogError as err:
        _one_line(err, path)
    # Leave to go on: whatever is read is true, and incomplete unless it is all of it.
    try:
        with LogReader(path, allow_incomplete=True) as reader:
            got = list(reader.ticks())
            reason = reader.incomplete_reason
    except LogError as err:
        _one_line(err, path)
        return
    if reason is None:
        assert got == records
    else:
        assert "\n" not in reason
        assert all(record in records for record in got)
