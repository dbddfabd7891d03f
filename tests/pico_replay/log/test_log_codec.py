"""The packed CDR codec against the obvious rosbags path (tests/pico_replay/log/reference_codec)."""

from __future__ import annotations

import dataclasses
import pickle
import struct

import numpy as np
import pytest
from hypothesis import given, settings

from pico_replay.log import codec, schema
from pico_replay.log.codec import decode_group, encode_record
from pico_replay.run.records import TickRecord
from tests.pico_replay.log.log_support import synthetic_records, tick_records
from tests.pico_replay.log.reference_codec import reference_encode


def _bytes(messages: list[codec.EncodedMessage]) -> list[tuple[str, bytes, int]]:
    return [(m.topic, bytes(m.data), m.publish_time) for m in messages]


@settings(max_examples=300, deadline=None)
@given(tick_records(index=5, t_ns=123_456_789))
def test_packed_encoder_matches_rosbags_byte_for_byte(record: TickRecord) -> None:
    assert _bytes(encode_record(record)) == _bytes(reference_encode(record))


@settings(max_examples=300, deadline=None)
@given(tick_records(index=5, t_ns=-987_654_321))
def test_decode_rebuilds_the_record_bit_for_bit(record: TickRecord) -> None:
    messages = encode_record(record)
    back = decode_group([(m.topic, m.data) for m in messages])
    assert _bytes(encode_record(back)) == _bytes(messages)
    assert back.tick.index == record.tick.index
    assert back.tick.t_ns == record.tick.t_ns
    if record.tick.laser is not None:
        assert back.tick.laser is not None
        assert back.tick.laser.ranges.tobytes() == record.tick.laser.ranges.tobytes()
        assert back.tick.laser.ranges.dtype == np.float32
        assert not back.tick.laser.ranges.flags.writeable
    assert back.command == record.command
    assert back.trace.fsm == record.trace.fsm
    assert back.trace.pose == record.trace.pose
    assert back.ground_truth == record.ground_truth
    assert back.events == record.events


def test_synthetic_records_round_trip_with_equality() -> None:
    for record in synthetic_records(60):
        back = decode_group([(m.topic, m.data) for m in encode_record(record)])
        assert back == record


def test_every_topic_is_decodable_by_rosbags_as_its_declared_type() -> None:
    store = schema.typestore()
    seen = set()
    for record in synthetic_records(200):
        for message in encode_record(record):
            msg = store.deserialize_cdr(message.data, schema.TOPIC_TYPES[message.topic])
            seen.add(message.topic)
            if message.topic == schema.LASER:
                assert msg.header.frame_id == schema.LASER_FRAME
                n = msg.ranges.size
                assert msg.angle_max == pytest.approx(msg.angle_min + (n - 1) * msg.angle_increment)
            if message.topic == schema.ODOM:
                assert msg.header.frame_id == schema.ODOM_FRAME
                yaw = codec.yaw_from_quaternion(msg.pose.pose.orientation)
                assert yaw == pytest.approx(record.tick.odom.a, abs=1e-12)  # type: ignore[union-attr]
    assert seen == set(schema.TOPIC_TYPES)


def _strided(array: np.ndarray) -> np.ndarray:
    """A read-only view of ``array``'s values that is not C-contiguous (frames keeps those)."""
    view = np.repeat(array, 2, axis=0)[::2]
    view.flags.writeable = False
    assert not view.flags.c_contiguous or view.size <= 1
    return view


def test_arrays_of_other_layouts_are_written_as_their_values() -> None:
    """Strided views and unpickled dtypes take the slow paths of the packer: same bytes."""
    record = next(synthetic_records(1))
    laser, debug = record.tick.laser, record.trace.debug
    assert laser is not None
    assert debug is not None
    scans = {
        "strided ranges": dataclasses.replace(laser, ranges=_strided(laser.ranges)),
        "unpickled ranges": pickle.loads(pickle.dumps(laser)),
    }
    geometries = {
        "strided segments": dataclasses.replace(
            debug, segments_in_robot=_strided(debug.segments_in_robot)
        ),
        "unpickled geometry": pickle.loads(pickle.dumps(debug)),
    }
    changed = [
        dataclasses.replace(record, tick=dataclasses.replace(record.tick, laser=scan))
        for scan in scans.values()
    ]
    changed += [
        dataclasses.replace(record, trace=dataclasses.replace(record.trace, debug=geometry))
        for geometry in geometries.values()
    ]
    expected = _bytes(reference_encode(record))  # (rosbags itself refuses strided arrays)
    for name, variant in zip([*scans, *geometries], changed, strict=True):
        assert _bytes(encode_record(variant)) == expected, name


def test_big_endian_cdr_falls_back_to_rosbags() -> None:
    store = schema.typestore()
    record = next(synthetic_records(1))
    laser_le = encode_record(record)[1]
    assert laser_le.topic == schema.LASER
    msg = store.deserialize_cdr(laser_le.data, "sensor_msgs/msg/LaserScan")
    # rosbags writes big endian when asked; our decoder must read it too.
    big = bytes(store.serialize_cdr(msg, "sensor_msgs/msg/LaserScan", little_endian=False))
    assert big[:2] == b"\x00\x00"
    ranges = codec._decode_ranges(big)
    assert ranges.tobytes() == record.tick.laser.ranges.tobytes()  # type: ignore[union-attr]


def test_fsm_and_debug_decoders_read_big_endian_and_refuse_truncated_messages() -> None:
    store = schema.typestore()
    record = next(synthetic_records(1))
    messages = {m.topic: bytes(m.data) for m in encode_record(record)}
    for topic in (schema.FSM, schema.DEBUG):
        msg = store.deserialize_cdr(messages[topic], schema.TOPIC_TYPES[topic])
        big = bytes(store.serialize_cdr(msg, schema.TOPIC_TYPES[topic], little_endian=False))
        group = [(t, big if t == topic else data) for t, data in messages.items()]
        assert decode_group(group) == record, topic
        for cut in (len(messages[topic]) - 1, 13):
            short = [(t, data[:cut] if t == topic else data) for t, data in messages.items()]
            with pytest.raises((ValueError, struct.error)):
                decode_group(short)


def test_inconsistent_groups_name_the_tick_and_topic() -> None:
    from pico_replay.errors import LogError

    record = next(synthetic_records(1))
    messages = [(m.topic, m.data) for m in encode_record(record)]
    with pytest.raises(LogError, match="/pico/laser message missing"):
        decode_group([m for m in messages if m[0] != schema.LASER])
    with pytest.raises(LogError, match="no /pico/tick"):
        decode_group(messages[1:])
    with pytest.raises(LogError, match="two /pico/cmd_vel"):
        decode_group([*messages, next(m for m in messages if m[0] == schema.CMD_VEL)])
