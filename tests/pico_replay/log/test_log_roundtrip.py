"""Writer -> reader round trips over every compression, and third-party readers on our logs."""

from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from mcap.reader import make_reader

from pico_replay.errors import LogError, OutputExistsError
from pico_replay.log import schema
from pico_replay.log.codec import encode_record
from pico_replay.log.metadata import Mission, RunMetadata, Source
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import Compression, LogWriter, part_path
from pico_replay.run.records import EventKind, Outcome, TickRecord
from tests.pico_replay.log.log_support import PERIOD_NS, runs, synthetic_records, write_log
from tests.pico_replay.log.reference_codec import reference_encode


def _bytes(record: TickRecord) -> list[tuple[str, bytes, int]]:
    return [(m.topic, bytes(m.data), m.publish_time) for m in reference_encode(record)]


@pytest.mark.parametrize("compression", list(Compression))
def test_every_tick_comes_back_equal(tmp_path: Path, compression: Compression) -> None:
    records = list(synthetic_records(300))
    path = write_log(tmp_path / "run.mcap", records, compression=compression)
    with LogReader(path) as reader:
        back = list(reader.ticks())
        summary = reader.summary()
    assert back == records
    assert summary.compression == (compression.value,)
    assert summary.tick_count == 300
    assert not summary.incomplete
    assert summary.metadata == RunMetadata(
        Source.sim, scenario="synthetic", mission=Mission.escape, seed=7
    )


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(records=runs())
def test_generated_runs_round_trip_bit_for_bit(tmp_path: Path, records: list[TickRecord]) -> None:
    path = write_log(tmp_path / "gen.mcap", records, force=True)
    with LogReader(path) as reader:
        back = list(reader.ticks())
    assert [_bytes(r) for r in back] == [_bytes(r) for r in records]


def test_time_range_selects_ticks_through_the_index(tmp_path: Path) -> None:
    records = list(synthetic_records(400))
    path = write_log(tmp_path / "run.mcap", records)
    start, end = records[100].tick.t_ns, records[250].tick.t_ns
    with LogReader(path) as reader:
        assert reader.summary().chunk_count > 10
        picked = list(reader.ticks(start_ns=start, end_ns=end))
        assert [r.tick.index for r in picked] == list(range(100, 250))
        assert picked == records[100:250]
        assert list(reader.ticks(start_ns=records[-1].tick.t_ns + 1)) == []


def test_messages_share_tick_time_and_sequence_and_follow_the_total_order(tmp_path: Path) -> None:
    records = list(synthetic_records(50))
    path = write_log(tmp_path / "run.mcap", records)
    with path.open("rb") as f:
        messages = [
            (m.log_time, c.id, m.sequence, c.topic, m.publish_time)
            for _, c, m in make_reader(f).iter_messages(log_time_order=False)
        ]
    assert messages == sorted(messages, key=lambda m: (m[0], m[1], m[2]))
    by_index = {r.tick.index: r for r in records}
    for log_time, _, sequence, topic, publish_time in messages:
        assert log_time == by_index[sequence].tick.t_ns
        if topic == schema.LASER:
            assert publish_time == by_index[sequence].tick.laser.t_ns  # type: ignore[union-attr]


def test_chunks_hold_whole_ticks_and_about_one_second(tmp_path: Path) -> None:
    records = list(synthetic_records(200))
    path = write_log(tmp_path / "run.mcap", records)
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    spans = [(c.message_start_time, c.message_end_time) for c in summary.chunk_indexes]
    for (_, end), (start, _) in itertools.pairwise(spans):
        assert end < start  # no tick split over two chunks
    assert all(end - start <= 1_000_000_000 for start, end in spans)
    assert len(spans) == pytest.approx(200 * PERIOD_NS / 1e9, abs=2)


def test_metadata_outcome_and_attachments(tmp_path: Path) -> None:
    records = list(synthetic_records(120))
    meta = RunMetadata(
        Source.sim,
        scenario="escape_basic",
        mission=Mission.escape,
        seed=42,
        stack={"stack": "escape", "params": {"a.b": "1"}, "components": {}, "seed": 42},
        git_commit="abc123",
        git_dirty=True,
        extra={"note": "x"},
    )
    outcome = Outcome(True, True, None, 2, 5.5)
    path = tmp_path / "run.mcap"
    attachments = {"map.json": b'{"points": []}', "scenario.json": b"{}"}
    with LogWriter(path, metadata=meta, attachments=attachments) as writer:
        for record in records:
            writer.write_tick(record)
        writer.close(outcome)
    with LogReader(path) as reader:
        summary = reader.summary()
        assert reader.metadata() == meta
        assert summary.outcome == outcome
        assert not summary.interrupted
        assert reader.attachments() == attachments
        assert [(a.name, a.media_type) for a in summary.attachments] == [
            ("map.json", "application/json"),
            ("scenario.json", "application/json"),
        ]
        assert reader.attachment("map.json") == attachments["map.json"]
        with pytest.raises(LogError, match=r"no attachment 'waypoints\.json'"):
            reader.attachment("waypoints.json")
        with pytest.raises(LogError, match="has no topic /nope"):
            reader.require(topics=["/nope"])
        timeline = reader.timeline()
    assert [(e.kind, e.detail) for e in timeline.events] == [(EventKind.collision, "wall 3")]
    assert [r.state for r in timeline.fsm] == ["FindWall", "FollowWall", "GoToGap"]
    assert timeline.fsm[0].from_ns == records[0].tick.t_ns
    assert timeline.fsm[-1].to_ns == records[-1].tick.t_ns


def test_outcome_is_derived_from_events_when_not_given(tmp_path: Path) -> None:
    records = list(synthetic_records(120))
    path = write_log(tmp_path / "run.mcap", records)
    with LogReader(path) as reader:
        outcome = reader.summary().outcome
    span_s = (records[-1].tick.t_ns - records[0].tick.t_ns) / 1e9
    assert outcome == Outcome(False, False, None, 1, span_s)


def test_refuses_existing_output_and_part_without_force(tmp_path: Path) -> None:
    path = write_log(tmp_path / "run.mcap", list(synthetic_records(3)))
    meta = RunMetadata(Source.sim)
    with pytest.raises(OutputExistsError, match="exists already"):
        LogWriter(path, metadata=meta)
    part_path(tmp_path / "b.mcap").write_bytes(b"")
    with pytest.raises(OutputExistsError, match=r"b\.mcap\.part"):
        LogWriter(tmp_path / "b.mcap", metadata=meta)
    write_log(path, list(synthetic_records(5)), force=True)
    with LogReader(path) as reader:
        assert reader.summary().tick_count == 5


def test_log_appears_only_when_closed_and_a_failed_run_stays_at_part(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    records = list(synthetic_records(30))

    def crash() -> None:
        with LogWriter(path, metadata=RunMetadata(Source.sim)) as writer:
            for record in records[:20]:
                writer.write_tick(record)
            assert not path.exists()
            assert part_path(path).exists()
            raise RuntimeError("stack crashed")

    with pytest.raises(RuntimeError, match="stack crashed"):
        crash()
    assert not path.exists()
    with LogReader(part_path(path)) as reader:  # finished properly, so complete
        assert not reader.incomplete
        assert list(reader.ticks()) == records[:20]
        assert reader.summary().interrupted


def test_ticks_must_move_forward(tmp_path: Path) -> None:
    records = list(synthetic_records(3))
    with LogWriter(tmp_path / "x.mcap", metadata=RunMetadata(Source.sim)) as writer:
        writer.write_tick(records[1])
        with pytest.raises(ValueError, match="does not follow"):
            writer.write_tick(records[0])
        later_index = dataclasses.replace(records[0].tick, index=records[2].tick.index)
        with pytest.raises(ValueError, match=r"at \d+ ns is not after"):
            writer.write_tick(dataclasses.replace(records[0], tick=later_index))
        writer.write_tick(records[2])
    with LogReader(tmp_path / "x.mcap") as reader:
        assert list(reader.ticks()) == records[1:]


@pytest.mark.parametrize(
    ("index", "t_ns", "message"),
    [(0, -5, "MCAP times are unsigned"), (-1, 0, "ticks are numbered from 0")],
)
def test_a_first_tick_outside_mcap_ranges_is_refused(
    tmp_path: Path, index: int, t_ns: int, message: str
) -> None:
    record = next(synthetic_records(1))
    bad = dataclasses.replace(record, tick=dataclasses.replace(record.tick, index=index, t_ns=t_ns))
    with LogWriter(tmp_path / "x.mcap", metadata=RunMetadata(Source.sim)) as writer:
        with pytest.raises(ValueError, match=message):
            writer.write_tick(bad)
        writer.write_tick(record)


def test_rosbags_anyreader_reads_our_log_including_our_types(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    records = list(synthetic_records(60))
    path = write_log(tmp_path / "run.mcap", records)
    expected = {(m.topic, bytes(m.data)) for r in records for m in encode_record(r)}
    # A plain Humble store: our pico_msgs types must come from the schemas in the file.
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        got = set()
        for connection, _, raw in reader.messages():
            msg: Any = reader.deserialize(raw, connection.msgtype)
            got.add((connection.topic, bytes(raw)))
            if connection.topic == schema.TICK:
                assert msg.index == records[msg.index].tick.index
            if connection.topic == schema.FSM:
                assert msg.machine == "escape"
            if connection.topic == schema.TIMING:
                assert list(msg.components) == ["perception", "control"]
        assert {c.topic: c.msgtype for c in reader.connections} == {
            t: schema.TOPIC_TYPES[t] for t in {t for t, _ in expected}
        }
    assert got == expected


def test_mcap_ros2_decoder_reads_our_log(tmp_path: Path) -> None:
    from mcap_ros2.decoder import DecoderFactory

    records = list(synthetic_records(30))
    path = write_log(tmp_path / "run.mcap", records)
    counts: dict[str, int] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema_record, channel, _, msg in reader.iter_decoded_messages():
            assert schema_record is not None
            assert schema_record.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            assert channel.metadata == {"offered_qos_profiles": ""}
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == schema.TICK:
                assert msg.index == records[msg.index].tick.index
            if channel.topic == schema.DEBUG:
                assert len(msg.segments_in_robot) == 16
            if channel.topic == schema.LINKS:
                assert list(msg.path) == [0, 1, 2]
            if channel.topic == schema.TIMING:
                assert list(msg.components) == ["perception", "control"]
                assert msg.component_ns[1] == 900
    assert counts[schema.TICK] == 30
    assert counts[schema.TIMING] == 30
    assert counts[schema.LASER] == 20


def test_embedded_schemas_are_the_documented_msg_files(tmp_path: Path) -> None:
    path = write_log(tmp_path / "run.mcap", list(synthetic_records(3)))
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    tick_schema = next(s for s in summary.schemas.values() if s.name == "pico_msgs/msg/Tick")
    text = tick_schema.data.decode()
    assert text.startswith("# One control-loop iteration")
    assert "MSG: builtin_interfaces/Time" in text
    assert json.dumps(sorted(s.name for s in summary.schemas.values()))
