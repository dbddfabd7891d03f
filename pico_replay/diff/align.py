"""Alignment of a baseline and a candidate run by control-tick index.

Like openpilot's process replay, which compares the messages a process produced when replayed with
those of the reference log, every channel diff works on the ticks both runs contain. Ticks only one
side has are findings of their own (a replay that stops early or runs long has regressed), and a run
with no ticks, duplicated tick indices or no tick in common is incomplete input: no data never
passes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.diff.records import Divergence
from pico_replay.run.records import TickRecord

__all__ = ["Alignment", "align"]

_NS_PER_S = 1e9


@dataclass(frozen=True, slots=True, eq=False)
class Alignment:
    """The ticks two runs share, in ascending index order, and those only one of them has.

    ``ticks`` (N,) tick indices; ``t_s`` (N,) seconds since the first baseline tick (the first
    candidate tick when the baseline is empty); ``baseline[k]`` and ``candidate[k]`` are the
    records of tick ``ticks[k]``. ``missing`` are indices only the baseline has, ``extra`` those
    only the candidate has. ``errors`` say why the input is unusable (then nothing is compared).
    """

    ticks: NDArray[np.int64]
    t_s: NDArray[np.float64]
    baseline: tuple[TickRecord, ...]
    candidate: tuple[TickRecord, ...]
    missing: tuple[int, ...]
    extra: tuple[int, ...]
    baseline_count: int
    candidate_count: int
    errors: tuple[str, ...]
    first_unmatched: Divergence | None

    def __len__(self) -> int:
        return int(self.ticks.size)


def _by_index(side: str, records: Sequence[TickRecord]) -> tuple[dict[int, TickRecord], list[str]]:
    out: dict[int, TickRecord] = {}
    duplicates: dict[int, int] = {}
    for record in records:
        index = record.tick.index
        if index in out:
            duplicates[index] = duplicates.get(index, 1) + 1
        out[index] = record
    errors = [
        f"{side}: tick {index} appears {count} times" for index, count in sorted(duplicates.items())
    ]
    return out, errors


def _readonly(array: NDArray[np.generic]) -> None:
    array.flags.writeable = False


def align(baseline: Sequence[TickRecord], candidate: Sequence[TickRecord]) -> Alignment:
    """Pair the records of both runs by ``tick.index``; see :class:`Alignment`."""
    base, errors = _by_index("baseline", baseline)
    cand, cand_errors = _by_index("candidate", candidate)
    errors += cand_errors
    if not base:
        errors.append("baseline: no ticks")
    if not cand:
        errors.append("candidate: no ticks")
    common = sorted(base.keys() & cand.keys())
    if base and cand and not common:
        errors.append("baseline and candidate have no tick index in common")
    missing = tuple(sorted(base.keys() - cand.keys()))
    extra = tuple(sorted(cand.keys() - base.keys()))

    origin = base or cand
    t0_ns = origin[min(origin)].tick.t_ns if origin else 0

    def t_s_of(index: int) -> float:
        record = base.get(index) or cand[index]
        return (record.tick.t_ns - t0_ns) / _NS_PER_S

    if errors:
        common = []
    ticks = np.asarray(common, dtype=np.int64)
    t_s = np.asarray([t_s_of(i) for i in common], dtype=np.float64)
    _readonly(ticks)
    _readonly(t_s)

    first_unmatched: Divergence | None = None
    unmatched = list(missing[:1] + extra[:1])
    if unmatched and not errors:
        index = min(unmatched)
        present = {"tick": index, "t_ns": (base.get(index) or cand[index]).tick.t_ns}
        first_unmatched = Divergence(
            tick=index,
            t_s=t_s_of(index),
            channel="ticks",
            baseline=present if index in base else None,
            candidate=present if index in cand else None,
        )
    return Alignment(
        ticks=ticks,
        t_s=t_s,
        baseline=tuple(base[i] for i in common),
        candidate=tuple(cand[i] for i in common),
        missing=missing,
        extra=extra,
        baseline_count=len(base),
        candidate_count=len(cand),
        errors=tuple(errors),
        first_unmatched=first_unmatched,
    )
