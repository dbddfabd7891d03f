"""The shared vocabulary of the diff engine: JSON-able summaries, divergences and tick ranges.

Every channel (pose, FSM, links, commands) reports where it first left its tolerance as a
:class:`Divergence` with both values, so a reader sees the cause before its consequences
(openpilot's process replay likewise reports the differing fields of a message with their reference
and new values). Sequences are tuples so the records stay frozen.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "CHANNELS",
    "Divergence",
    "JsonLike",
    "TickRange",
    "tick_ranges",
]

#: A value the JSON report can write: tuples become arrays, mappings objects. Non-finite floats
#: are allowed here and become ``null`` (with a flag) only when written.
JsonLike: TypeAlias = (
    "bool | int | float | str | tuple[JsonLike, ...] | Mapping[str, JsonLike] | None"
)

#: Channels in the order ties at the same tick are broken: the tick alignment first, then the
#: stack's internal traces, then its outputs (a command usually diverges because a trace did).
CHANNELS: tuple[str, ...] = ("ticks", "pose", "fsm", "links", "command")


@dataclass(frozen=True, slots=True)
class Divergence:
    """Where one channel first differs beyond tolerance: tick index, seconds since the first
    baseline tick, the channel, and JSON-able summaries of the baseline and candidate values."""

    tick: int
    t_s: float
    channel: str
    baseline: JsonLike
    candidate: JsonLike


@dataclass(frozen=True, slots=True)
class TickRange:
    """An inclusive range of tick indices, ``first..last``."""

    first: int
    last: int


def tick_ranges(ticks: Sequence[int] | NDArray[np.int64]) -> tuple[TickRange, ...]:
    """Collapse ascending tick indices into inclusive ranges of consecutive indices."""
    arr = np.asarray(ticks, dtype=np.int64)
    if arr.size == 0:
        return ()
    breaks = np.flatnonzero(np.diff(arr) != 1)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [arr.size - 1]))
    return tuple(TickRange(int(arr[s]), int(arr[e])) for s, e in zip(starts, ends, strict=True))
