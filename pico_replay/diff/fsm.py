"""FSM channel: state sequences as runs, their edit script, timing shifts and time in each state.

Each side's per-tick ``(machine, state)`` is run-length encoded. The two run sequences are aligned
with Myers' O(ND) difference algorithm (E. W. Myers, "An O(ND) difference algorithm and its
variations", Algorithmica 1986; the algorithm behind ``diff`` and ``git diff``) after stripping
their common prefix and suffix; adjacent deletions and insertions are grouped into hunks and a
hunk with both becomes a ``replace``, as in a unified diff. A transition that moved to another
place shows as a ``delete`` and an ``insert``. When the edit distance exceeds ``max_edits`` the
differing middle is reported as one ``replace`` rather than spending quadratic time on it.

Runs the alignment matches are compared for timing (how many ticks their start moved, allowed up
to ``fsm_shift_ticks``) and for the event that started them. ``first_divergent_tick`` is the raw
first tick whose status (machine, state, event) differs at all.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from pico_replay.diff.align import Alignment
from pico_replay.diff.records import Divergence, JsonLike
from pico_replay.diff.tolerances import Tolerances
from pico_stack.frames import FsmStatus

__all__ = [
    "FsmDiff",
    "FsmEdit",
    "FsmRun",
    "StateTime",
    "diff_fsm",
    "fsm_runs",
    "myers_matches",
]

#: Edit distance (inserted + deleted runs) above which the middle is reported as one replace.
DEFAULT_MAX_EDITS = 1000

Label = tuple[str, str] | None


@dataclass(frozen=True, slots=True)
class FsmRun:
    """A maximal stretch of ticks ``from_tick..to_tick`` in one ``(machine, state)``; both are
    ``None`` when the stack reported no FSM status. ``event`` moved it into the state."""

    machine: str | None
    state: str | None
    event: str | None
    from_tick: int
    to_tick: int

    @property
    def label(self) -> Label:
        if self.machine is None or self.state is None:
            return None
        return (self.machine, self.state)


@dataclass(frozen=True, slots=True)
class FsmEdit:
    """One hunk of the edit script turning the baseline's runs into the candidate's.

    ``op`` is ``"insert"``, ``"delete"`` or ``"replace"``; ``tick`` where it takes effect (the
    first affected run start of either side).
    """

    op: str
    tick: int
    baseline: tuple[FsmRun, ...]
    candidate: tuple[FsmRun, ...]


@dataclass(frozen=True, slots=True)
class StateTime:
    """Seconds spent in one ``(machine, state)`` on each side."""

    machine: str
    state: str
    baseline_s: float
    candidate_s: float


@dataclass(frozen=True, slots=True)
class FsmDiff:
    """FSM comparison of the aligned ticks; see the module docstring.

    ``max_shift_ticks`` is the largest start-tick difference of matched runs; ``event_mismatches``
    counts matched runs entered by different events. ``first_over_tolerance_tick`` is the first
    tick of an edit, of a shift over tolerance or of an event mismatch; ``first_divergence``
    the statuses at that tick, ``first_divergent`` those at ``first_divergent_tick``.
    """

    baseline_runs: tuple[FsmRun, ...]
    candidate_runs: tuple[FsmRun, ...]
    first_divergent_tick: int | None
    first_divergent: Divergence | None
    edits: tuple[FsmEdit, ...]
    max_shift_ticks: int
    event_mismatches: int
    first_over_tolerance_tick: int | None
    time_in_state: tuple[StateTime, ...]
    first_divergence: Divergence | None

    @property
    def regression(self) -> bool:
        return self.first_over_tolerance_tick is not None


def _status_summary(status: FsmStatus | None) -> JsonLike:
    if status is None:
        return None
    return {"machine": status.machine, "state": status.state, "event": status.event}


def fsm_runs(ticks: Sequence[int], statuses: Sequence[FsmStatus | None]) -> tuple[FsmRun, ...]:
    """Run-length encode per-tick statuses over ``(machine, state)``."""
    runs: list[FsmRun] = []
    label: Label = None
    start = 0
    for k, status in enumerate(statuses):
        current: Label = None if status is None else (status.machine, status.state)
        if k == 0 or current != label:
            if k > 0:
                runs.append(_run(label, statuses[start], ticks[start], ticks[k - 1]))
            label, start = current, k
    if statuses:
        runs.append(_run(label, statuses[start], ticks[start], ticks[len(statuses) - 1]))
    return tuple(runs)


def _run(label: Label, first: FsmStatus | None, from_tick: int, to_tick: int) -> FsmRun:
    if label is None or first is None:
        return FsmRun(None, None, None, from_tick, to_tick)
    return FsmRun(label[0], label[1], first.event, from_tick, to_tick)


def myers_matches(
    a: Sequence[Hashable], b: Sequence[Hashable], max_edits: int = DEFAULT_MAX_EDITS
) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)`` with ``a[i] == b[j]`` of a shortest edit script (insertions and
    deletions only), ascending. The common prefix and suffix always match; when the middle needs
    more than ``max_edits`` edits, none of it does."""
    n, m = len(a), len(b)
    lo = 0
    while lo < n and lo < m and a[lo] == b[lo]:
        lo += 1
    hi = 0
    while hi < n - lo and hi < m - lo and a[n - 1 - hi] == b[m - 1 - hi]:
        hi += 1
    prefix = [(i, i) for i in range(lo)]
    suffix = [(n - hi + s, m - hi + s) for s in range(hi)]
    middle = _myers(a[lo : n - hi], b[lo : m - hi], max_edits)
    return prefix + [(i + lo, j + lo) for i, j in middle] + suffix


def _myers(a: Sequence[Hashable], b: Sequence[Hashable], max_edits: int) -> list[tuple[int, int]]:
    n, m = len(a), len(b)
    if n == 0 or m == 0:
        return []
    v: dict[int, int] = {1: 0}
    trace: list[dict[int, int]] = []
    for d in range(min(n + m, max_edits) + 1):
        trace.append(dict(v))
        for k in range(-d, d + 1, 2):
            # Step down (an insertion) from diagonal k + 1 or right (a deletion) from k - 1.
            x = v[k + 1] if k == -d or (k != d and v[k - 1] < v[k + 1]) else v[k - 1] + 1
            y = x - k
            while x < n and y < m and a[x] == b[y]:
                x += 1
                y += 1
            v[k] = x
            if x >= n and y >= m:
                return _backtrack(trace, n, m)
    return []


def _backtrack(trace: list[dict[int, int]], n: int, m: int) -> list[tuple[int, int]]:
    matches: list[tuple[int, int]] = []
    x, y = n, m
    for d in range(len(trace) - 1, 0, -1):
        v = trace[d]
        k = x - y
        prev_k = k + 1 if k == -d or (k != d and v[k - 1] < v[k + 1]) else k - 1
        prev_x = v[prev_k]
        prev_y = prev_x - prev_k
        while x > prev_x and y > prev_y:
            x -= 1
            y -= 1
            matches.append((x, y))
        x, y = prev_x, prev_y
    while x > 0 and y > 0:
        x -= 1
        y -= 1
        matches.append((x, y))
    matches.reverse()
    return matches


def _edits(
    base: tuple[FsmRun, ...], cand: tuple[FsmRun, ...], matches: list[tuple[int, int]]
) -> list[FsmEdit]:
    edits: list[FsmEdit] = []
    i = j = 0
    for mi, mj in [*matches, (len(base), len(cand))]:
        deleted, inserted = base[i:mi], cand[j:mj]
        if deleted or inserted:
            op = "replace" if deleted and inserted else "delete" if deleted else "insert"
            tick = min(r.from_tick for r in deleted + inserted)
            edits.append(FsmEdit(op, tick, deleted, inserted))
        i, j = mi + 1, mj + 1
    return edits


def _durations_s(alignment: Alignment, side: str) -> list[float]:
    """Seconds each aligned tick lasts on one side: until the next tick; the last tick lasts the
    median tick period (zero for a single tick)."""
    records = alignment.baseline if side == "baseline" else alignment.candidate
    t_ns = np.asarray([r.tick.t_ns for r in records], dtype=np.int64)
    if t_ns.size < 2:
        return [0.0] * int(t_ns.size)
    dt_s = np.diff(t_ns) / 1e9
    return [*dt_s.tolist(), float(np.median(dt_s))]


def _time_in_state(
    alignment: Alignment,
    base_status: list[FsmStatus | None],
    cand_status: list[FsmStatus | None],
) -> tuple[StateTime, ...]:
    totals: dict[tuple[str, str], list[float]] = {}
    for slot, statuses, side in ((0, base_status, "baseline"), (1, cand_status, "candidate")):
        for status, dt in zip(statuses, _durations_s(alignment, side), strict=True):
            if status is not None:
                totals.setdefault((status.machine, status.state), [0.0, 0.0])[slot] += dt
    return tuple(StateTime(m, s, b, c) for (m, s), (b, c) in sorted(totals.items()))


def _divergence(
    alignment: Alignment,
    k: int | None,
    base_status: list[FsmStatus | None],
    cand_status: list[FsmStatus | None],
) -> Divergence | None:
    if k is None:
        return None
    return Divergence(
        tick=int(alignment.ticks[k]),
        t_s=float(alignment.t_s[k]),
        channel="fsm",
        baseline=_status_summary(base_status[k]),
        candidate=_status_summary(cand_status[k]),
    )


def diff_fsm(
    alignment: Alignment, tolerances: Tolerances, max_edits: int = DEFAULT_MAX_EDITS
) -> FsmDiff:
    """Compare ``trace.fsm`` of the aligned ticks; see :class:`FsmDiff`."""
    ticks = alignment.ticks.tolist()
    base_status = [r.trace.fsm for r in alignment.baseline]
    cand_status = [r.trace.fsm for r in alignment.candidate]
    base_runs = fsm_runs(ticks, base_status)
    cand_runs = fsm_runs(ticks, cand_status)

    first_k = next(
        (k for k, (b, c) in enumerate(zip(base_status, cand_status, strict=True)) if b != c), None
    )
    ids: dict[Label, int] = {}
    a = [ids.setdefault(r.label, len(ids)) for r in base_runs]
    b = [ids.setdefault(r.label, len(ids)) for r in cand_runs]
    matches = myers_matches(a, b, max_edits)
    edits = _edits(base_runs, cand_runs, matches)

    bad_ticks = [e.tick for e in edits]
    max_shift = 0
    event_mismatches = 0
    for i, j in matches:
        rb, rc = base_runs[i], cand_runs[j]
        shift = abs(rb.from_tick - rc.from_tick)
        max_shift = max(max_shift, shift)
        if shift > tolerances.fsm_shift_ticks:
            bad_ticks.append(min(rb.from_tick, rc.from_tick))
        if rb.event != rc.event:
            event_mismatches += 1
            bad_ticks.append(min(rb.from_tick, rc.from_tick))
    first_over = min(bad_ticks) if bad_ticks else None
    over_k = None if first_over is None else int(np.searchsorted(alignment.ticks, first_over))
    return FsmDiff(
        baseline_runs=base_runs,
        candidate_runs=cand_runs,
        first_divergent_tick=None if first_k is None else ticks[first_k],
        first_divergent=_divergence(alignment, first_k, base_status, cand_status),
        edits=tuple(edits),
        max_shift_ticks=max_shift,
        event_mismatches=event_mismatches,
        first_over_tolerance_tick=first_over,
        time_in_state=_time_in_state(alignment, base_status, cand_status),
        first_divergence=_divergence(alignment, over_k, base_status, cand_status),
    )
