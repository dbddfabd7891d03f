"""Synthetic tick records and hypothesis strategies shared by the log tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from pico_replay.log.metadata import Mission, RunMetadata, Source
from pico_replay.log.writer import Compression, LogWriter
from pico_replay.run.records import EventKind, SimEvent, TickRecord
from pico_replay.run.timing import StepTiming
from pico_stack.frames import (
    Command,
    DebugGeometry,
    FsmStatus,
    LaserScan,
    LinkCosts,
    Odometry,
    PoseEstimate,
    Tick,
    Trace,
)
from pico_stack.geometry import Pose2

PERIOD_NS = 50_000_000  # 20 Hz
STATES = ("FindWall", "FollowWall", "GoToGap")


def synthetic_records(n: int, seed: int = 0, *, beams: int = 1000) -> Iterator[TickRecord]:
    """``n`` ticks at 20 Hz with scans of a 30 Hz sensor (so some ticks get none), every trace
    field set, an event now and then; noisy values so nothing compresses unrealistically well."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        t = (i + 1) * PERIOD_NS
        laser = None
        if i % 3 != 2:
            ranges = (rng.uniform(0.2, 9.0, beams) + rng.uniform(-0.01, 0.01, beams)).astype(
                np.float32
            )
            laser = LaserScan(t - 7_000_000, -2.0, 4.0 / 999.0, 0.01, 10.0, ranges)
        odom = Odometry(
            t - 3_000_000, float(rng.normal()), float(rng.normal()), float(rng.uniform(-3, 3))
        )
        state = STATES[(i // 40) % len(STATES)]
        event = "wall_found" if i % 40 == 0 else None
        trace = Trace(
            pose=PoseEstimate(
                float(rng.normal()),
                float(rng.normal()),
                float(rng.uniform(-3, 3)),
                0.05,
                0.01,
                "map",
            ),
            fsm=FsmStatus("escape", state, event),
            links=LinkCosts(np.array([[0, 1], [1, 2], [0, 2]]), rng.uniform(1, 5, 3), (0, 1, 2)),
            debug=DebugGeometry(
                segments_in_robot=rng.normal(size=(4, 2, 2)),
                corners_in_robot=rng.normal(size=(2, 2)),
                corner_convex=np.array([1.0, 0.0]),
                setpoint_in_robot=rng.normal(size=2),
            ),
        )
        events: tuple[SimEvent, ...] = ()
        if i % 97 == 50:
            events = (SimEvent(t - 10_000_000, EventKind.collision, "wall 3"),)
        command = Command(
            float(rng.uniform(-0.5, 0.5)),
            0.0,
            float(rng.uniform(-1.2, 1.2)),
            "cabinet 0" if i % 150 == 149 else None,
            i % 200 == 199,
        )
        parts = (int(rng.integers(0, 10**6)) if laser else 0, 900)
        total = int(rng.integers(10**6, 10**8))
        timing = StepTiming(total, ("perception", "control"), parts, 50_000_000 * (i % 2))
        yield TickRecord(
            Tick(i, t, laser, odom), command, trace, Pose2(1.0, 2.0, 0.3), events, timing
        )


def write_log(
    path: Path,
    records: list[TickRecord],
    *,
    compression: Compression = Compression.zstd,
    metadata: RunMetadata | None = None,
    attachments: dict[str, bytes] | None = None,
    **kwargs: object,
) -> Path:
    meta = metadata or RunMetadata(Source.sim, scenario="synthetic", mission=Mission.escape, seed=7)
    with LogWriter(
        path,
        metadata=meta,
        attachments=attachments if attachments is not None else {"map.json": b"{}"},
        compression=compression,
        **kwargs,  # type: ignore[arg-type]
    ) as writer:
        for record in records:
            writer.write_tick(record)
    return path


def rewrite_with_mcap_writer(path: Path, source: Path, tick_data: bytes | None) -> Path:
    """``source``'s first four ticks rewritten with mcap's own writer; the /pico/tick message of
    tick 2 replaced by ``tick_data`` (kept if ``None``)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    from pico_replay.log import schema

    with source.open("rb") as f:
        reader = make_reader(f)
        messages = [
            (s, c, m) for s, c, m in reader.iter_messages(log_time_order=True) if m.sequence < 4
        ]
        meta = next(iter(reader.iter_metadata()))
    with path.open("wb") as out:
        writer = Writer(out)
        writer.start(profile="ros2", library="test")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        writer.add_metadata(meta.name, meta.metadata)
        for s, c, m in messages:
            assert s is not None
            if s.id not in schemas:
                schemas[s.id] = writer.register_schema(s.name, s.encoding, s.data)
            if c.id not in channels:
                channels[c.id] = writer.register_channel(
                    c.topic, c.message_encoding, schemas[s.id], c.metadata
                )
            data = m.data
            if tick_data is not None and c.topic == schema.TICK and m.sequence == 2:
                data = tick_data
            writer.add_message(channels[c.id], m.log_time, data, m.publish_time, m.sequence)
        writer.finish()  # type: ignore[no-untyped-call]  # mcap is untyped
    return path


#: The ways a log can be incomplete that :func:`incomplete_copy` makes.
INCOMPLETE_KINDS = ("truncated", "part", "gap", "index")


def incomplete_copy(source: Path, folder: Path, kind: str) -> Path:
    """A copy of the log ``source`` in ``folder`` that is incomplete in the way ``kind`` says:
    cut at 60 % (``truncated``), the same as a killed recording's ``.part`` (``part``), without
    tick 20 (``gap``), or with one byte of its chunk index changed (``index``)."""
    import struct

    from pico_replay.log.reader import LogReader
    from pico_replay.log.writer import part_path

    data = source.read_bytes()
    if kind in ("truncated", "part"):
        target = folder / source.name
        target = part_path(target) if kind == "part" else target
        target.write_bytes(data[: len(data) * 6 // 10])
        return target
    target = folder / source.name
    if kind == "gap":
        with LogReader(source) as reader:
            metadata, attachments = reader.metadata(), reader.attachments()
            records = [r for r in reader.ticks() if r.tick.index != 20]
            outcome = reader.summary().outcome
        with LogWriter(target, metadata=metadata, attachments=attachments, force=True) as writer:
            for record in records:
                writer.write_tick(record)
            writer.close(outcome)
        return target
    assert kind == "index", kind
    out = bytearray(data)
    footer = len(out) - 8 - 29
    _, _, start, offsets, _ = struct.unpack_from("<BQQQI", out, footer)
    at = start
    while at < offsets:  # the first chunk index record of the summary
        opcode, length = struct.unpack_from("<BQ", out, at)
        if opcode == 0x08:
            out[at + 9 + 8] ^= 0x10  # its chunk's message end time
            break
        at += 9 + length
    target.write_bytes(bytes(out))
    return target


# -- hypothesis strategies -------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64, min_value=-1e6, max_value=1e6)
any_float = st.floats(width=64)
# sigma**2 must neither underflow nor overflow for sqrt(sigma**2) == sigma.
sigmas = st.just(0.0) | st.floats(min_value=1e-100, max_value=1e100)
text = st.text(st.characters(exclude_categories=["Cs"], exclude_characters="\x00"), max_size=12)
time_ns = st.integers(min_value=-(2**60), max_value=2**60)  # int32 seconds


@st.composite
def lasers(draw: st.DrawFn) -> LaserScan:
    n = draw(st.integers(0, 40))
    ranges = draw(
        st.lists(st.floats(width=32), min_size=n, max_size=n).map(
            lambda v: np.array(v, dtype=np.float32)
        )
    )
    return LaserScan(draw(time_ns), draw(finite), draw(finite), draw(finite), draw(finite), ranges)


def arrays(shape_tail: tuple[int, ...]) -> st.SearchStrategy[np.ndarray]:
    size = int(np.prod(shape_tail)) if shape_tail else 1
    return st.integers(0, 5).flatmap(
        lambda n: st.lists(any_float, min_size=n * size, max_size=n * size).map(
            lambda v: np.array(v, dtype=np.float64).reshape((n, *shape_tail))
        )
    )


debug_geometry = st.builds(
    DebugGeometry,
    segments_in_robot=arrays((2, 2)),
    corners_in_robot=arrays((2,)),
    corner_convex=arrays(()),
    gaps_in_robot=arrays((2, 2)),
    setpoint_in_robot=st.sampled_from([0, 2]).flatmap(
        lambda n: st.lists(finite, min_size=n, max_size=n).map(np.array)
    ),
    particles_in_map=arrays((3,)),
)


@st.composite
def link_costs(draw: st.DrawFn) -> LinkCosts:
    n = draw(st.integers(0, 6))
    edges = draw(st.lists(st.integers(-(2**31), 2**31 - 1), min_size=2 * n, max_size=2 * n))
    costs = draw(st.lists(any_float, min_size=n, max_size=n))
    path = draw(st.lists(st.integers(-(2**31), 2**31 - 1), max_size=5))
    return LinkCosts(np.array(edges, dtype=np.int32).reshape(-1, 2), np.array(costs), tuple(path))


traces = st.builds(
    Trace,
    pose=st.none() | st.builds(PoseEstimate, finite, finite, finite, sigmas, sigmas, text),
    fsm=st.none() | st.builds(FsmStatus, text, text, st.none() | text),
    links=st.none() | link_costs(),
    debug=st.none() | debug_geometry,
)
commands = st.builds(Command, finite, finite, finite, st.none() | text, st.booleans())
events = st.lists(
    st.builds(SimEvent, time_ns, st.sampled_from(list(EventKind)), text), max_size=3
).map(tuple)

int64 = st.integers(-(2**63), 2**63 - 1)
timings = st.none() | st.lists(st.tuples(text, int64), max_size=7).flatmap(
    lambda parts: st.builds(
        StepTiming,
        int64,
        st.just(tuple(name for name, _ in parts)),
        st.just(tuple(ns for _, ns in parts)),
        int64,
    )
)


@st.composite
def tick_records(draw: st.DrawFn, index: int = 0, t_ns: int = 0) -> TickRecord:
    odom = draw(st.none() | st.builds(Odometry, time_ns, finite, finite, finite))
    tick = Tick(index, t_ns, draw(st.none() | lasers()), odom)
    ground_truth = draw(st.none() | st.builds(Pose2, finite, finite, finite))
    return TickRecord(tick, draw(commands), draw(traces), ground_truth, draw(events), draw(timings))


@st.composite
def runs(draw: st.DrawFn) -> list[TickRecord]:
    n = draw(st.integers(1, 6))
    steps = draw(st.lists(st.integers(1, 10**9), min_size=n, max_size=n))
    start = draw(st.integers(-1, 2**40))
    out = []
    t = start
    for i, step in enumerate(steps):
        t += step
        out.append(draw(tick_records(index=i, t_ns=t)))  # indices are contiguous
    return out


def untimed_messages(log: Path) -> list[tuple[str, int, int, bytes]]:
    """Every message of ``log`` but the measured /stack/timing: (topic, log time, sequence,
    bytes), in file order."""
    from mcap.reader import make_reader

    with log.open("rb") as f:
        return [
            (channel.topic, m.log_time, m.sequence, bytes(m.data))
            for _, channel, m in make_reader(f).iter_messages(log_time_order=False)
            if channel.topic != "/stack/timing"
        ]
