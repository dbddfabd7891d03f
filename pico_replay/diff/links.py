"""Links channel: the planner's per-edge link costs, blocked links and the planned path.

Costs of both sides are stacked into ``(ticks, edges)`` arrays over the union of all edges (NaN
where an edge is absent), so every metric is one vectorized pass. A link counts as *blocked* when
its cost is at least ``blocked_cost``: the group 6 (2020) planner breaks a link through a closed
door or an obstacle by raising its cost severely over 10–20 iterations, and a soft reset restores
links below that level. Differences are reported as stretches of ticks (start, end, both values)
rather than per tick, so a difference that lasts a long time reads as one finding.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.diff.align import Alignment
from pico_replay.diff.records import Divergence, JsonLike
from pico_replay.diff.tolerances import Tolerances
from pico_stack.frames import LinkCosts

__all__ = [
    "BlockedFlip",
    "EdgeSetChange",
    "LinkDiff",
    "PathChange",
    "diff_links",
]

Edge = tuple[int, int]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class BlockedFlip:
    """Ticks ``tick..to_tick`` over which ``edge`` is blocked on one side and open on the other;
    ``baseline``/``candidate`` are ``"blocked"`` or ``"open"``."""

    edge: Edge
    tick: int
    to_tick: int
    baseline: str
    candidate: str


@dataclass(frozen=True, slots=True)
class PathChange:
    """Ticks ``tick..to_tick`` over which the planned paths (waypoint ids) differ, unchanged."""

    tick: int
    to_tick: int
    baseline: tuple[int, ...]
    candidate: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class EdgeSetChange:
    """Ticks ``tick..to_tick`` over which the sides report different edge sets."""

    tick: int
    to_tick: int
    only_baseline: tuple[Edge, ...]
    only_candidate: tuple[Edge, ...]


@dataclass(frozen=True, slots=True)
class LinkDiff:
    """Link comparison of the aligned ticks.

    ``max_delta`` the largest absolute cost difference of an edge both sides have (``inf`` when
    one side's cost is infinite and the other's is not; equal infinite costs differ by zero), at
    ``max_delta_tick`` on ``max_delta_edge``. NaN costs (``nan_count`` cells) always exceed the
    tolerance. ``one_sided_count`` ticks have link costs on one side only.
    """

    edges: int
    compared: int
    max_delta: float
    max_delta_edge: Edge | None
    max_delta_tick: int | None
    over_tolerance_count: int
    first_cost_over_tolerance_tick: int | None
    blocked_flips: tuple[BlockedFlip, ...]
    path_changes: tuple[PathChange, ...]
    edge_set_changes: tuple[EdgeSetChange, ...]
    one_sided_count: int
    first_one_sided_tick: int | None
    nan_count: int
    first_over_tolerance_tick: int | None
    first_divergence: Divergence | None
    errors: tuple[str, ...]

    @property
    def regression(self) -> bool:
        return self.first_over_tolerance_tick is not None


def _edge_key(links: LinkCosts) -> bytes:
    return links.edges.tobytes()


def _stack(
    side: str,
    links: Sequence[LinkCosts | None],
    *,
    ticks: list[int],
    by_key: dict[bytes, NDArray[np.intp]],
    n_edges: int,
    errors: list[str],
) -> tuple[FloatArray, BoolArray]:
    """``(N, E)`` costs in the columns ``by_key`` gives each edge list (NaN where a tick lacks
    an edge or links) and where an edge is present (a NaN cost can be present).

    Ticks sharing an edge list (the usual case: a static graph) are filled in one assignment.
    """
    out = np.full((len(links), n_edges), np.nan)
    present = np.zeros(out.shape, dtype=np.bool_)
    groups: dict[bytes, tuple[list[int], list[FloatArray]]] = {}
    for k, item in enumerate(links):
        if item is None:
            continue
        if item.costs.shape != (item.edges.shape[0],):
            errors.append(
                f"{side}: tick {ticks[k]} has {item.edges.shape[0]} link edges "
                f"but {item.costs.size} costs"
            )
            continue
        rows, costs = groups.setdefault(_edge_key(item), ([], []))
        rows.append(k)
        costs.append(item.costs)
    for key, (rows, costs) in groups.items():
        index = (np.asarray(rows)[:, None], by_key[key][None, :])
        out[index] = np.stack(costs)
        present[index] = True
    return out, present


def _columns(
    links: Sequence[LinkCosts | None],
) -> tuple[dict[bytes, NDArray[np.intp]], list[Edge]]:
    """Union of all edges, sorted, and each distinct edge list's column indices."""
    distinct: dict[bytes, LinkCosts] = {}
    for item in links:
        if item is not None:
            distinct.setdefault(_edge_key(item), item)
    edge_list = sorted(
        {(int(i), int(j)) for item in distinct.values() for i, j in item.edges.tolist()}
    )
    columns = {edge: c for c, edge in enumerate(edge_list)}
    by_key = {
        key: np.asarray([columns[(int(i), int(j))] for i, j in item.edges.tolist()], dtype=np.intp)
        for key, item in distinct.items()
    }
    return by_key, edge_list


def _status(blocked: bool) -> str:
    return "blocked" if blocked else "open"


def _stretches(
    code: NDArray[np.int64],
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Maximal runs of equal non-zero values down each column of ``code (N, E)``: their columns,
    first rows and last rows, ordered by first row then column."""
    padded = np.vstack(
        [np.zeros((1, code.shape[1]), code.dtype), code, np.zeros((1, code.shape[1]), code.dtype)]
    )
    change = padded[1:] != padded[:-1]
    starts = change[:-1] & (code != 0)
    ends = change[1:] & (code != 0)
    s_col, s_row = np.nonzero(starts.T)
    _, e_row = np.nonzero(ends.T)
    order = np.lexsort((s_col, s_row))
    return s_col[order], s_row[order], e_row[order]


def _row_runs(keys: list[object | None]) -> list[tuple[int, int]]:
    """Maximal runs ``(first_row, last_row)`` of equal, non-``None`` keys."""
    runs: list[tuple[int, int]] = []
    for k, key in enumerate(keys):
        if key is None:
            continue
        if runs and runs[-1][1] == k - 1 and keys[k - 1] == key:
            runs[-1] = (runs[-1][0], k)
        else:
            runs.append((k, k))
    return runs


def _first_row(mask: BoolArray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def diff_links(alignment: Alignment, tolerances: Tolerances) -> LinkDiff:
    """Compare ``trace.links`` of the aligned ticks; see :class:`LinkDiff`."""
    ticks = alignment.ticks.tolist()
    base_links = [r.trace.links for r in alignment.baseline]
    cand_links = [r.trace.links for r in alignment.candidate]
    by_key, edge_list = _columns(base_links + cand_links)
    errors: list[str] = []
    base, base_edge = _stack(
        "baseline", base_links, ticks=ticks, by_key=by_key, n_edges=len(edge_list), errors=errors
    )
    cand, cand_edge = _stack(
        "candidate", cand_links, ticks=ticks, by_key=by_key, n_edges=len(edge_list), errors=errors
    )
    n = len(ticks)

    base_has = np.fromiter((x is not None for x in base_links), dtype=np.bool_, count=n)
    cand_has = np.fromiter((x is not None for x in cand_links), dtype=np.bool_, count=n)
    one_sided = base_has ^ cand_has
    both = base_has & cand_has

    compared = base_edge & cand_edge & both[:, None]

    with np.errstate(invalid="ignore"):  # inf - inf; equal costs (inf too) differ by zero
        delta = np.where(base == cand, 0.0, np.abs(cand - base))
    delta = np.where(compared, delta, 0.0)
    nan_cells = np.isnan(delta)
    over = (delta > tolerances.link_cost) | nan_cells
    ranked = np.where(nan_cells, -1.0, delta)
    max_delta = 0.0
    max_edge: Edge | None = None
    max_tick: int | None = None
    if compared.any():
        flat = int(np.argmax(ranked))
        row, col = divmod(flat, max(len(edge_list), 1))
        max_delta = max(float(ranked[row, col]), 0.0)
        max_edge, max_tick = edge_list[col], ticks[row]

    with np.errstate(invalid="ignore"):
        base_blocked = base >= tolerances.blocked_cost
        cand_blocked = cand >= tolerances.blocked_cost
    flip = compared & (base_blocked != cand_blocked)
    code = np.where(flip, 1 + base_blocked.astype(np.int64), 0)
    cols, firsts, lasts = _stretches(code)
    flips = tuple(
        BlockedFlip(
            edge=edge_list[c],
            tick=ticks[f],
            to_tick=ticks[last],
            baseline=_status(bool(base_blocked[f, c])),
            candidate=_status(bool(cand_blocked[f, c])),
        )
        for c, f, last in zip(cols.tolist(), firsts.tolist(), lasts.tolist(), strict=True)
    )

    path_keys: list[object | None] = [
        (b.path, c.path) if b is not None and c is not None and b.path != c.path else None
        for b, c in zip(base_links, cand_links, strict=True)
    ]
    path_changes = tuple(
        PathChange(ticks[f], ticks[last], base_links[f].path, cand_links[f].path)  # type: ignore[union-attr]
        for f, last in _row_runs(path_keys)
    )
    path_rows = np.asarray([key is not None for key in path_keys], dtype=np.bool_).reshape(n)

    only_base = base_edge & ~cand_edge & both[:, None]
    only_cand = cand_edge & ~base_edge & both[:, None]
    set_rows: BoolArray = np.asarray(only_base.any(axis=1) | only_cand.any(axis=1))
    set_keys: list[object | None] = [
        (tuple(np.flatnonzero(only_base[k]).tolist()), tuple(np.flatnonzero(only_cand[k]).tolist()))
        if set_rows[k]
        else None
        for k in range(n)
    ]
    edge_set_changes = tuple(
        EdgeSetChange(
            ticks[f],
            ticks[last],
            tuple(edge_list[c] for c in np.flatnonzero(only_base[f]).tolist()),
            tuple(edge_list[c] for c in np.flatnonzero(only_cand[f]).tolist()),
        )
        for f, last in _row_runs(set_keys)
    )

    cost_rows = over.any(axis=1)
    flip_rows = flip.any(axis=1)
    failed: BoolArray = np.asarray(cost_rows | flip_rows | path_rows | set_rows | one_sided)
    first = _first_row(failed)
    first_divergence = None
    if first is not None:
        first_divergence = Divergence(
            tick=ticks[first],
            t_s=float(alignment.t_s[first]),
            channel="links",
            **_summaries(
                base_links[first],
                cand_links[first],
                masks=(over[first], flip[first]),
                costs=(base[first], cand[first]),
                edge_list=edge_list,
                blocked_cost=tolerances.blocked_cost,
            ),
        )
    cost_first = _first_row(np.asarray(cost_rows))
    one_first = _first_row(one_sided)
    return LinkDiff(
        edges=len(edge_list),
        compared=int(both.sum()),
        max_delta=max_delta,
        max_delta_edge=max_edge,
        max_delta_tick=max_tick,
        over_tolerance_count=int(over.sum()),
        first_cost_over_tolerance_tick=None if cost_first is None else ticks[cost_first],
        blocked_flips=flips,
        path_changes=path_changes,
        edge_set_changes=edge_set_changes,
        one_sided_count=int(one_sided.sum()),
        first_one_sided_tick=None if one_first is None else ticks[one_first],
        nan_count=int(nan_cells.sum()),
        first_over_tolerance_tick=None if first is None else ticks[first],
        first_divergence=first_divergence,
        errors=tuple(errors),
    )


def _summaries(
    b_links: LinkCosts | None,
    c_links: LinkCosts | None,
    *,
    masks: tuple[BoolArray, BoolArray],
    costs: tuple[FloatArray, FloatArray],
    edge_list: list[Edge],
    blocked_cost: float,
) -> dict[str, JsonLike]:
    """Both sides' values at the first failing tick, for the reason that failed first
    (``masks`` (E,) of costs over tolerance and of blocked flips, ``costs`` (E,) per side):
    a cost over tolerance (the worst edge), a blocked flip, a path change, an edge set change or
    links on one side only."""
    if b_links is None or c_links is None:
        return {
            "baseline": None if b_links is None else {"edges": int(b_links.edges.shape[0])},
            "candidate": None if c_links is None else {"edges": int(c_links.edges.shape[0])},
        }
    base, cand = costs
    for mask in masks:
        if mask.any():
            cols = np.flatnonzero(mask)
            with np.errstate(invalid="ignore"):
                worst = np.abs(cand[cols] - base[cols])
            c = int(cols[int(np.argmax(np.where(np.isnan(worst), np.inf, worst)))])
            return {
                side: {
                    "edge": edge_list[c],
                    "cost": float(values[c]),
                    "blocked": bool(values[c] >= blocked_cost),
                }
                for side, values in (("baseline", base), ("candidate", cand))
            }
    if b_links.path != c_links.path:
        return {"baseline": {"path": b_links.path}, "candidate": {"path": c_links.path}}
    return {
        "baseline": {"edges": tuple(map(tuple, b_links.edges.tolist()))},
        "candidate": {"edges": tuple(map(tuple, c_links.edges.tolist()))},
    }
