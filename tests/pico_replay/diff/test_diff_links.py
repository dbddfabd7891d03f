"""Links channel: cost deltas, blocked flips, path changes and edge sets with known answers."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pico_replay.diff import LinkDiff, Tolerances, align, diff_links
from pico_replay.run.records import TickRecord

MakeRun = Callable[..., list[TickRecord]]
BASE = (1.0, 2.0, 3.0)


def _diff(base: list[TickRecord], cand: list[TickRecord], **tol: Any) -> LinkDiff:
    return diff_links(align(base, cand), Tolerances(**tol))


def test_identical_links_pass(run: MakeRun) -> None:
    records = run(5)
    d = _diff(records, records)
    assert d.max_delta == 0.0
    assert d.edges == 3
    assert (d.blocked_flips, d.path_changes, d.edge_set_changes) == ((), (), ())
    assert d.first_divergence is None
    assert not d.regression


def test_max_delta_names_edge_and_tick(run: MakeRun) -> None:
    costs = [BASE] * 6
    cand_costs = [BASE, BASE, (1.0, 2.5, 3.0), (1.0, 2.0, 4.25), BASE, BASE]
    d = _diff(run(6, costs=costs), run(6, costs=cand_costs))
    assert d.max_delta == pytest.approx(1.25)
    assert d.max_delta_edge == (2, 3)
    assert d.max_delta_tick == 3
    assert d.first_cost_over_tolerance_tick == 2
    assert d.over_tolerance_count == 2
    assert d.first_divergence is not None
    assert d.first_divergence.tick == 2
    assert d.first_divergence.baseline == {"edge": (1, 2), "cost": 2.0, "blocked": False}
    assert d.first_divergence.candidate == {"edge": (1, 2), "cost": 2.5, "blocked": False}
    assert not _diff(run(6, costs=costs), run(6, costs=cand_costs), link_cost=1.5).regression


def test_blocked_flips_are_stretches_per_edge(run: MakeRun) -> None:
    blocked = (1.0, 500.0, 3.0)
    base = run(8, costs=[BASE, BASE, BASE, blocked, blocked, blocked, blocked, BASE])
    cand = run(8, costs=[BASE, blocked, blocked, blocked, BASE, BASE, blocked, blocked])
    d = _diff(base, cand, link_cost=math.inf)
    got = [(f.edge, f.tick, f.to_tick, f.baseline, f.candidate) for f in d.blocked_flips]
    assert got == [
        ((1, 2), 1, 2, "open", "blocked"),
        ((1, 2), 4, 5, "blocked", "open"),
        ((1, 2), 7, 7, "open", "blocked"),
    ]
    assert d.regression
    assert d.first_over_tolerance_tick == 1


def test_blocked_threshold_is_inclusive_and_configurable(run: MakeRun) -> None:
    base = run(2, costs=[BASE, BASE])
    cand = run(2, costs=[BASE, (1.0, 2.0, 100.0)])
    assert [f.tick for f in _diff(base, cand, link_cost=math.inf).blocked_flips] == [1]
    assert _diff(base, cand, link_cost=math.inf, blocked_cost=150.0).blocked_flips == ()


def test_equal_infinite_costs_do_not_differ(run: MakeRun) -> None:
    broken = (1.0, math.inf, 3.0)
    d = _diff(run(3, costs=[broken] * 3), run(3, costs=[broken] * 3))
    assert d.max_delta == 0.0
    assert not d.regression


def test_infinite_against_finite_cost_is_an_infinite_delta(run: MakeRun) -> None:
    d = _diff(run(2, costs=[BASE, BASE]), run(2, costs=[BASE, (1.0, math.inf, 3.0)]))
    assert d.max_delta == math.inf
    assert d.max_delta_edge == (1, 2)
    assert [(f.tick, f.candidate) for f in d.blocked_flips] == [(1, "blocked")]


def test_nan_costs_are_counted_and_fail(run: MakeRun) -> None:
    d = _diff(run(3), run(3, costs=[BASE, (1.0, math.nan, 3.0), BASE]), link_cost=math.inf)
    assert d.nan_count == 1
    assert d.first_over_tolerance_tick == 1
    assert math.isfinite(d.max_delta)


def test_path_changes_are_runs(run: MakeRun) -> None:
    same = (0, 1, 2)
    other = (0, 2)
    base = run(7, paths=[same] * 7)
    cand = run(7, paths=[same, other, other, other, same, (0, 3), same])
    d = _diff(base, cand)
    assert [(p.tick, p.to_tick, p.baseline, p.candidate) for p in d.path_changes] == [
        (1, 3, same, other),
        (5, 5, same, (0, 3)),
    ]
    assert d.first_divergence is not None
    assert d.first_divergence.baseline == {"path": same}


def test_different_edge_sets_are_reported(run: MakeRun) -> None:
    base = run(3, edges=[((0, 1), (1, 2), (2, 3))] * 3)
    cand_edges = [((0, 1), (1, 2), (2, 3)), ((0, 1), (1, 2), (3, 4)), ((0, 1), (1, 2), (3, 4))]
    cand = run(3, edges=cand_edges)
    d = _diff(base, cand)
    assert d.edges == 4
    assert [(c.tick, c.to_tick, c.only_baseline, c.only_candidate) for c in d.edge_set_changes] == [
        (1, 2, ((2, 3),), ((3, 4),))
    ]
    assert d.regression
    assert d.max_delta == 0.0


def test_edge_order_does_not_matter(run: MakeRun) -> None:
    base = run(2)
    cand = run(2, edges=((2, 3), (0, 1), (1, 2)), costs=[(3.0, 1.0, 2.0)] * 2)
    assert not _diff(base, cand).regression


def test_links_on_one_side_only(run: MakeRun) -> None:
    d = _diff(run(4), run(4, costs=[BASE, None, None, BASE]))
    assert d.one_sided_count == 2
    assert d.first_one_sided_tick == 1
    assert d.first_divergence is not None
    assert d.first_divergence.candidate is None


def test_costs_and_edges_of_different_length_are_an_error(run: MakeRun) -> None:
    d = _diff(run(2), run(2, costs=[BASE, (1.0, 2.0)]))
    assert d.errors == ("candidate: tick 1 has 3 link edges but 2 costs",)


def _reference_max_delta(base: list[TickRecord], cand: list[TickRecord]) -> float:
    """Slow, obvious max |cost delta| over edges both sides have, matched by (i, j)."""
    best = 0.0
    for b, c in zip(base, cand, strict=True):
        lb, lc = b.trace.links, c.trace.links
        assert lb is not None
        assert lc is not None
        cb = {tuple(e): x for e, x in zip(lb.edges.tolist(), lb.costs.tolist(), strict=True)}
        cc = {tuple(e): x for e, x in zip(lc.edges.tolist(), lc.costs.tolist(), strict=True)}
        for edge in cb.keys() & cc.keys():
            best = max(best, abs(cb[edge] - cc[edge]))
    return best


_costs = st.lists(st.floats(0.0, 1e3), min_size=3, max_size=3)


@given(st.lists(st.tuples(_costs, _costs), min_size=1, max_size=20))
def test_vectorized_delta_agrees_with_reference_and_is_symmetric(
    run: MakeRun, ticks: list[tuple[list[float], list[float]]]
) -> None:
    base = run(len(ticks), costs=[b for b, _ in ticks])
    cand = run(len(ticks), costs=[c for _, c in ticks])
    forward, backward = _diff(base, cand), _diff(cand, base)
    assert forward.max_delta == pytest.approx(_reference_max_delta(base, cand))
    assert forward.max_delta == backward.max_delta
    assert [(f.edge, f.tick, f.to_tick) for f in forward.blocked_flips] == [
        (f.edge, f.tick, f.to_tick) for f in backward.blocked_flips
    ]
    assert np.all([f.baseline != f.candidate for f in forward.blocked_flips])
