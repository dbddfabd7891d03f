"""FSM channel: runs, edit scripts, first divergence, timing shifts and time in state."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pico_replay.diff import FsmDiff, Tolerances, align, diff_fsm
from pico_replay.diff.fsm import myers_matches
from pico_replay.run.records import TickRecord

MakeRun = Callable[..., list[TickRecord]]


def _states(spec: str) -> list[str]:
    """``"AAB"`` -> per-tick states ``["A", "A", "B"]``."""
    return list(spec)


def _diff(run: MakeRun, base: str, cand: str, **tol: int) -> FsmDiff:
    assert len(base) == len(cand)
    b = run(len(base), states=_states(base))
    c = run(len(cand), states=_states(cand))
    return diff_fsm(align(b, c), Tolerances(**tol))


def _ops(d: FsmDiff) -> list[tuple[str, int, list[str], list[str]]]:
    return [
        (e.op, e.tick, [r.state or "" for r in e.baseline], [r.state or "" for r in e.candidate])
        for e in d.edits
    ]


def test_identical_sequences_have_no_edits(run: MakeRun) -> None:
    d = _diff(run, "AAABBBCCC", "AAABBBCCC")
    assert d.edits == ()
    assert d.first_divergent_tick is None
    assert d.first_divergence is None
    assert not d.regression
    assert [(r.state, r.from_tick, r.to_tick) for r in d.baseline_runs] == [
        ("A", 0, 2),
        ("B", 3, 5),
        ("C", 6, 8),
    ]


def test_inserted_state(run: MakeRun) -> None:
    d = _diff(run, "AAAACCCC", "AAABBCCC")
    assert _ops(d) == [("insert", 3, [], ["B"])]
    assert d.first_divergent_tick == 3
    assert d.regression


def test_removed_state(run: MakeRun) -> None:
    d = _diff(run, "AAABBCCC", "AAAAACCC")
    assert _ops(d) == [("delete", 3, ["B"], [])]


def test_replaced_state(run: MakeRun) -> None:
    d = _diff(run, "AAABBCCC", "AAADDCCC")
    assert _ops(d) == [("replace", 3, ["B"], ["D"])]


def test_reordered_transitions_show_as_delete_and_insert(run: MakeRun) -> None:
    d = _diff(run, "AABBCCDD", "AACCBBDD")
    ops = _ops(d)
    assert sorted(op for op, *_ in ops) == ["delete", "insert"]
    moved = {state for _, _, base, cand in ops for state in base + cand}
    assert len(moved) == 1
    assert moved <= {"B", "C"}
    assert d.first_divergent_tick == 2


def test_first_divergence_reports_both_states_and_events(run: MakeRun) -> None:
    base = run(4, states=["A", "A", ("B", "wall_seen"), "B"])
    cand = run(4, states=["A", "A", ("C", "gap_seen"), "C"])
    d = diff_fsm(align(base, cand), Tolerances())
    assert d.first_divergent_tick == 2
    assert d.first_divergence is not None
    assert d.first_divergence.tick == 2
    assert d.first_divergence.t_s == pytest.approx(0.1)
    assert d.first_divergence.baseline == {"machine": "escape", "state": "B", "event": "wall_seen"}
    assert d.first_divergence.candidate == {"machine": "escape", "state": "C", "event": "gap_seen"}


def test_shifted_transition_within_tolerance_passes(run: MakeRun) -> None:
    exact = _diff(run, "AAAABBBB", "AAAAABBB")
    assert exact.edits == ()
    assert exact.max_shift_ticks == 1
    assert exact.regression
    assert exact.first_over_tolerance_tick == 4
    assert exact.first_divergent_tick == 4

    slack = _diff(run, "AAAABBBB", "AAAAABBB", fsm_shift_ticks=1)
    assert not slack.regression
    assert slack.first_divergent_tick == 4  # still reported, but within tolerance
    assert _diff(run, "AAAABBBB", "AAAAAABB", fsm_shift_ticks=1).regression


def test_different_entry_event_is_a_regression(run: MakeRun) -> None:
    base = run(4, states=["A", "A", ("B", "wall_seen"), "B"])
    cand = run(4, states=["A", "A", ("B", "timeout"), "B"])
    d = diff_fsm(align(base, cand), Tolerances())
    assert d.edits == ()
    assert d.event_mismatches == 1
    assert d.first_over_tolerance_tick == 2


def test_missing_status_on_one_side_is_an_edit(run: MakeRun) -> None:
    base = run(4, states=["A", "A", "A", "A"])
    cand = run(4, states=["A", None, None, "A"])
    d = diff_fsm(align(base, cand), Tolerances())
    assert [(e.op, e.tick) for e in d.edits] == [("insert", 1)]
    assert d.edits[0].candidate[0].state is None
    assert d.first_divergence is not None
    assert d.first_divergence.candidate is None


def test_time_in_each_state(run: MakeRun) -> None:
    d = _diff(run, "AAAABBCC", "AABBBBCC")
    times = {s.state: (s.baseline_s, s.candidate_s) for s in d.time_in_state}
    assert times["A"] == pytest.approx((0.20, 0.10))
    assert times["B"] == pytest.approx((0.10, 0.20))
    # The last tick lasts the median period, so the totals cover 8 ticks of 50 ms.
    assert times["C"] == pytest.approx((0.10, 0.10))
    assert sum(b for b, _ in times.values()) == pytest.approx(0.4)


def _lcs_length(a: list[int], b: list[int]) -> int:
    """Slow, obvious longest common subsequence length (dynamic programming)."""
    table = [[0] * (len(b) + 1) for _ in range(len(a) + 1)]
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            table[i + 1][j + 1] = (
                table[i][j] + 1 if x == y else max(table[i][j + 1], table[i + 1][j])
            )
    return table[len(a)][len(b)]


_seq = st.lists(st.integers(0, 3), max_size=25)


@given(_seq, _seq)
def test_myers_finds_a_longest_common_subsequence(a: list[int], b: list[int]) -> None:
    matches = myers_matches(a, b)
    assert len(matches) == _lcs_length(a, b)
    assert all(a[i] == b[j] for i, j in matches)
    assert all(i1 < i2 and j1 < j2 for (i1, j1), (i2, j2) in itertools.pairwise(matches))


def test_myers_gives_up_beyond_max_edits() -> None:
    a, b = [1, 2, 3, 4, 5], [1, 6, 7, 8, 5]
    assert myers_matches(a, b, max_edits=2) == [(0, 0), (4, 4)]
    assert myers_matches([1, 2, 1], [2, 1, 2], max_edits=0) == []


@given(st.text("ABC", min_size=1, max_size=20), st.text("ABC", min_size=1, max_size=20))
def test_edit_distance_is_symmetric(run: MakeRun, x: str, y: str) -> None:
    n = min(len(x), len(y))
    forward = _diff(run, x[:n], y[:n])
    backward = _diff(run, y[:n], x[:n])
    removed = sum(len(e.baseline) for e in forward.edits)
    added = sum(len(e.candidate) for e in forward.edits)
    assert removed == sum(len(e.candidate) for e in backward.edits)
    assert added == sum(len(e.baseline) for e in backward.edits)
    assert forward.first_divergent_tick == backward.first_divergent_tick
    assert forward.regression == backward.regression
