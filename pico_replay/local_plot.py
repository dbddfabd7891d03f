"""The local world of one logged tick as the stack's perception sees it (``plotLocalWorld``).

For the tick asked for, the newest scan at or before it is run through the perception component
of the log's stack spec (with any parameter overrides), and the result is drawn with
:func:`pico_stack.viz.local_world.plot_local_world`, with the control target the log recorded for
that tick. Perception works on one scan at a time, so no replay of earlier ticks is needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from pico_replay.errors import CrashError, LogError, PicoError
from pico_replay.log.reader import LogReader
from pico_replay.replay import ReplayError, Side, resolve_spec
from pico_replay.run.records import TickRecord
from pico_stack.perception.features import Features
from pico_stack.stacks import component_rng, default_registry
from pico_stack.world_model.model import WorldModel, update_world_model

__all__ = ["LocalWorldImage", "local_world_image", "local_world_png"]


class LocalWorldImage(NamedTuple):
    """The PNG of a tick and, if the log is incomplete (drawn anyway, by request), why."""

    png: bytes
    incomplete: str | None


def _tick_with_scan(reader: LogReader, tick: int) -> TickRecord:
    found: TickRecord | None = None
    for record in reader.ticks():
        if record.tick.index > tick:
            break
        if record.tick.laser is not None:
            found = record
        if record.tick.index == tick:
            if found is None:
                raise LogError(f"{reader.path}: no laser scan at or before tick {tick}")
            return found if found is record else _with_trace(found, record)
    last = "" if found is None else f" (last tick {found.tick.index})"
    raise ReplayError(f"{reader.path}: has no tick {tick}{last}")


def _with_trace(scan: TickRecord, at: TickRecord) -> TickRecord:
    # The scan of an earlier tick, drawn with the target of the tick asked for.
    from dataclasses import replace

    return replace(scan, trace=at.trace)


def local_world_png(
    log: Path,
    tick: int,
    *,
    params: Sequence[tuple[str, str]] = (),
    size_px: int = 600,
    trust_log: bool = False,
) -> bytes:
    """PNG bytes of the local world at ``tick`` of ``log`` (robot frame, robot facing up).

    The log's perception is resolved as a replay resolves it: an import path only with
    ``trust_log`` (:func:`~pico_replay.replay.resolve_spec`)."""
    return local_world_image(log, tick, params=params, size_px=size_px, trust_log=trust_log).png


def local_world_image(
    log: Path,
    tick: int,
    *,
    params: Sequence[tuple[str, str]] = (),
    size_px: int = 600,
    stack: str | None = None,
    trust_log: bool = False,
    allow_incomplete: bool = False,
) -> LocalWorldImage:
    """The local world at ``tick`` of ``log``, as :func:`local_world_png`; an incomplete log
    raises :class:`~pico_replay.errors.IncompleteLogError` unless ``allow_incomplete``."""
    from pico_stack.viz.local_world import plot_local_world

    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        side = Side(stack=stack, params=tuple(params), trust_log=trust_log)
        spec = resolve_spec(reader.metadata().stack, side, log, overridable=False)
        record = _tick_with_scan(reader, tick)
        incomplete = reader.incomplete_reason
    perception = default_registry().resolve(
        "perception", dict(spec.components).get("perception", "split_merge")
    )
    assert record.tick.laser is not None
    try:
        perceive = perception(spec.resolved_params(), component_rng(spec.seed, "perception"))  # type: ignore[operator]
        features: Features = perceive(record.tick.laser)
    except PicoError:
        raise
    except Exception as err:  # the component under test is arbitrary code
        raise CrashError(
            f"component perception raised at tick {record.tick.index}: {type(err).__name__}: {err}"
        ) from err
    world: WorldModel = update_world_model(WorldModel(), record.tick, features)
    debug = record.trace.debug
    target = None
    if debug is not None and debug.setpoint_in_robot.size == 2:
        target = (float(debug.setpoint_in_robot[0]), float(debug.setpoint_in_robot[1]))
    image = plot_local_world(
        world, setpoint=target, size_px=size_px, px_per_m=size_px / 10, png=True
    )
    assert isinstance(image, bytes)
    return LocalWorldImage(image, incomplete)
