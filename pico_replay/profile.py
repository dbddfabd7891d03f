"""Where a run's time went: per-component step times, the achieved loop rate, slow ticks.

Built from the ``/stack/timing`` of a log (one :class:`pico_replay.run.timing.StepTiming` per tick),
the way group 6 found their bottlenecks "by adding clock statements in between functions" (Mobile
Robot Control 2020 wiki). The *budget* of a tick is the loop period of the scenario (``1 /
loop_hz``); a tick is over budget when the time it took does (its charged cost under a compute-time
model, else its measured wall time). The achieved rate over time is the number of ticks that started
in each whole second of the run. :func:`compare` sets a candidate's component times against a
baseline's (medians, their ratio and the spread of both as p95/p50) for ``pico replay --diff``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pico_replay.run.records import TickRecord

__all__ = ["TOTAL", "ComponentStats", "Profile", "SlowTick", "compare", "profile"]

#: The name of the whole step among the components of a profile.
TOTAL = "total"

_NS_PER_MS = 1e6


@dataclass(frozen=True, slots=True)
class ComponentStats:
    """Step times of one component over the timed ticks, in ms."""

    name: str
    p50_ms: float
    p95_ms: float
    max_ms: float
    mean_ms: float

    def to_json(self) -> dict[str, Any]:
        return {"p50_ms": self.p50_ms, "p95_ms": self.p95_ms, "max_ms": self.max_ms}


@dataclass(frozen=True, slots=True)
class SlowTick:
    tick: int
    t_s: float
    state: str | None
    ms: float


@dataclass(frozen=True, slots=True)
class Profile:
    """The profile of one run; ``components`` ends with :data:`TOTAL`."""

    ticks: int
    timed_ticks: int
    budget_ms: float | None
    components: tuple[ComponentStats, ...]
    rate_hz: float | None
    rate_over_time: tuple[tuple[int, int], ...]  # (second from the start, ticks started in it)
    over_budget: int
    slowest: tuple[SlowTick, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "timed_ticks": self.timed_ticks,
            "budget_ms": self.budget_ms,
            "components": {c.name: c.to_json() for c in self.components},
            "rate_hz": self.rate_hz,
            "rate_over_time": [{"second": s, "ticks": n} for s, n in self.rate_over_time],
            "over_budget": self.over_budget,
            "slowest": [
                {"tick": s.tick, "t_s": s.t_s, "state": s.state, "ms": s.ms} for s in self.slowest
            ],
        }


def _stats(name: str, values_ns: Sequence[int]) -> ComponentStats:
    ms = np.asarray(values_ns, dtype=np.float64) / _NS_PER_MS
    p50, p95 = np.percentile(ms, [50, 95])
    return ComponentStats(name, float(p50), float(p95), float(ms.max()), float(ms.mean()))


def _spent_ns(record: TickRecord) -> int:
    """What a tick took against its budget: its charged cost, else its measured time."""
    timing = record.timing
    assert timing is not None
    return timing.cost_ns if timing.cost_ns else timing.total_ns


def profile(
    records: Iterable[TickRecord], loop_hz: float | None = None, slowest: int = 10
) -> Profile:
    """The profile of ``records``; ``loop_hz`` sets the budget (none when unknown)."""
    all_records = list(records)
    timed = [r for r in all_records if r.timing is not None]
    per: dict[str, list[int]] = {}
    totals: list[int] = []
    for record in timed:
        assert record.timing is not None
        for name, ns in record.timing.components:
            per.setdefault(name, []).append(ns)
        totals.append(record.timing.total_ns)
    components = [_stats(name, values) for name, values in per.items()]
    if totals:
        components.append(_stats(TOTAL, totals))
    budget_ns = None if loop_hz is None else 1e9 / loop_hz
    over = 0 if budget_ns is None else sum(1 for r in timed if _spent_ns(r) > budget_ns)
    by_time = sorted(timed, key=lambda r: (-_spent_ns(r), r.tick.index))[:slowest]
    return Profile(
        ticks=len(all_records),
        timed_ticks=len(timed),
        budget_ms=None if budget_ns is None else budget_ns / _NS_PER_MS,
        components=tuple(components),
        rate_hz=_rate(all_records),
        rate_over_time=_rate_over_time(all_records),
        over_budget=over,
        slowest=tuple(
            SlowTick(
                r.tick.index,
                r.tick.t_ns / 1e9,
                r.trace.fsm.state if r.trace.fsm is not None else None,
                _spent_ns(r) / _NS_PER_MS,
            )
            for r in by_time
        ),
    )


def _rate(records: Sequence[TickRecord]) -> float | None:
    """Ticks per second over the run: intervals over the span from first to last tick."""
    if len(records) < 2:
        return None
    span_ns = records[-1].tick.t_ns - records[0].tick.t_ns
    return (len(records) - 1) * 1e9 / span_ns if span_ns > 0 else None


def _rate_over_time(records: Sequence[TickRecord]) -> tuple[tuple[int, int], ...]:
    if not records:
        return ()
    start = records[0].tick.t_ns
    counts: dict[int, int] = {}
    for record in records:
        second = (record.tick.t_ns - start) // 1_000_000_000
        counts[second] = counts.get(second, 0) + 1
    last = max(counts)
    return tuple((s, counts.get(s, 0)) for s in range(last + 1))


def compare(base: Profile, cand: Profile, max_slowdown: float | None = None) -> dict[str, Any]:
    """Candidate against baseline per component: medians, ``ratio`` = candidate p50 over
    baseline p50, and each side's spread (p95 / p50). ``slower`` lists the components whose
    ratio exceeds ``max_slowdown`` (empty without one); ``regression`` says whether any does."""
    base_by = {c.name: c for c in base.components}
    rows: dict[str, Any] = {}
    slower: list[str] = []
    for c in cand.components:
        b = base_by.get(c.name)
        if b is None:
            continue
        ratio = c.p50_ms / b.p50_ms if b.p50_ms > 0 else (math.inf if c.p50_ms > 0 else 1.0)
        rows[c.name] = {
            "baseline_p50_ms": b.p50_ms,
            "candidate_p50_ms": c.p50_ms,
            "ratio": ratio if math.isfinite(ratio) else None,
            "baseline_spread": b.p95_ms / b.p50_ms if b.p50_ms > 0 else None,
            "candidate_spread": c.p95_ms / c.p50_ms if c.p50_ms > 0 else None,
        }
        if max_slowdown is not None and ratio > max_slowdown:
            slower.append(c.name)
    return {
        "components": rows,
        "max_slowdown": max_slowdown,
        "slower": slower,
        "regression": bool(slower),
    }
