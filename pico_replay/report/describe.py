"""One-line findings per channel of a diff, shared by the terminal summary and JUnit messages.

A channel with no finding passed. Lines name ticks, both values and the tolerance they exceed,
like the per-field mismatch lines of ArduPilot's ``check_replay``.
"""

from __future__ import annotations

from pico_replay.diff.commands import AXES
from pico_replay.diff.fsm import FsmRun
from pico_replay.diff.records import tick_ranges
from pico_replay.diff.verdict import DiffResult

__all__ = ["CHANNEL_TITLES", "findings", "runs_text", "ticks_text"]

#: Report channels in display order, with their titles.
CHANNEL_TITLES: dict[str, str] = {
    "ticks": "Ticks",
    "pose": "Pose",
    "fsm": "FSM",
    "links": "Links",
    "commands": "Commands",
    "closed_loop": "Closed loop",
}


def ticks_text(ticks: tuple[int, ...], limit: int = 4) -> str:
    """Tick indices as ranges, e.g. ``3, 7..9`` (at most ``limit`` ranges, then ``…``)."""
    ranges = tick_ranges(ticks)
    parts = [f"{r.first}" if r.first == r.last else f"{r.first}..{r.last}" for r in ranges]
    return ", ".join(parts[:limit]) + (", …" if len(parts) > limit else "")


def runs_text(runs: tuple[FsmRun, ...]) -> str:
    """FSM runs as ``machine/state@tick`` joined by arrows; ``-`` when there are none."""
    if not runs:
        return "-"
    return " → ".join(
        f"{'(none)' if r.machine is None else f'{r.machine}/{r.state}'}@{r.from_tick}" for r in runs
    )


def _path(path: tuple[int, ...]) -> str:
    return "[" + " ".join(map(str, path)) + "]"


def _ticks(result: DiffResult, limit: int) -> list[str]:
    lines: list[str] = []
    al = result.alignment
    if al.missing:
        lines.append(
            f"{len(al.missing)} ticks missing from the candidate: {ticks_text(al.missing)}"
        )
    if al.extra:
        lines.append(f"{len(al.extra)} extra ticks in the candidate: {ticks_text(al.extra)}")
    return lines


def _pose(result: DiffResult, limit: int) -> list[str]:
    tol = result.tolerances
    lines: list[str] = []
    p = result.pose
    if p.over_tolerance_count:
        lines.append(
            f"{p.over_tolerance_count} ticks over tolerance, first at tick "
            f"{p.first_over_tolerance_tick}: max {p.max_m:.4g} m (tolerance {tol.pose_m:g} m) "
            f"at tick {p.max_m_tick}, max heading {p.max_heading_rad:.4g} rad "
            f"(tolerance {tol.heading_rad:g} rad)"
        )
    if p.nan_count:
        lines.append(
            f"{p.nan_count} ticks with a non-finite pose, first at tick {p.first_nan_tick}"
        )
    if p.one_sided_count:
        lines.append(
            f"{p.one_sided_count} ticks with a pose on one side only, first at tick "
            f"{p.first_one_sided_tick}"
        )
    return lines


def _fsm(result: DiffResult, limit: int) -> list[str]:
    tol = result.tolerances
    lines: list[str] = []
    f = result.fsm
    lines.extend(
        f"{edit.op} at tick {edit.tick}: {runs_text(edit.baseline)} ⇒ {runs_text(edit.candidate)}"
        for edit in f.edits[:limit]
    )
    if len(f.edits) > limit:
        lines.append(f"… {len(f.edits) - limit} more edits")
    if f.max_shift_ticks > tol.fsm_shift_ticks:
        lines.append(
            f"a transition moved by {f.max_shift_ticks} ticks (tolerance {tol.fsm_shift_ticks})"
        )
    if f.event_mismatches:
        lines.append(f"{f.event_mismatches} states entered by a different event")
    return lines


def _links(result: DiffResult, limit: int) -> list[str]:
    tol = result.tolerances
    lines: list[str] = []
    lk = result.links
    if lk.over_tolerance_count:
        edge = lk.max_delta_edge
        where = f" on edge {edge[0]}-{edge[1]} at tick {lk.max_delta_tick}" if edge else ""
        lines.append(
            f"cost delta {lk.max_delta:.4g}{where} (tolerance {tol.link_cost:g}); "
            f"{lk.over_tolerance_count} edge-ticks over, first at tick "
            f"{lk.first_cost_over_tolerance_tick}"
        )
    if lk.nan_count:
        lines.append(f"{lk.nan_count} NaN link costs")
    lines.extend(
        f"edge {flip.edge[0]}-{flip.edge[1]} {flip.baseline} in the baseline but "
        f"{flip.candidate} in the candidate at ticks {flip.tick}..{flip.to_tick}"
        for flip in lk.blocked_flips[:limit]
    )
    if len(lk.blocked_flips) > limit:
        lines.append(f"… {len(lk.blocked_flips) - limit} more blocked flips")
    lines.extend(
        f"path at ticks {change.tick}..{change.to_tick}: "
        f"{_path(change.baseline)} ⇒ {_path(change.candidate)}"
        for change in lk.path_changes[:limit]
    )
    if len(lk.path_changes) > limit:
        lines.append(f"… {len(lk.path_changes) - limit} more path changes")
    lines.extend(
        f"edge sets differ at ticks {sets.tick}..{sets.to_tick}: "
        f"{len(sets.only_baseline)} only in the baseline, "
        f"{len(sets.only_candidate)} only in the candidate"
        for sets in lk.edge_set_changes[:limit]
    )
    if lk.one_sided_count:
        lines.append(
            f"{lk.one_sided_count} ticks with link costs on one side only, first at tick "
            f"{lk.first_one_sided_tick}"
        )
    return lines


def _commands(result: DiffResult, limit: int) -> list[str]:
    tol = result.tolerances
    lines: list[str] = []
    c = result.commands
    if c.first_divergent_tick is not None:
        limits = (tol.command_vx, tol.command_vy, tol.command_va)
        axes = ", ".join(
            f"|Δ{axis}| {value:.4g} (tolerance {bound:g})"
            for axis, value, bound in zip(AXES, c.max_abs, limits, strict=True)
            if value > bound
        )
        lines.append(
            f"{c.divergent_count} ticks differ from tick {c.first_divergent_tick} on "
            f"(divergence horizon)" + (f": {axes}" if axes else "")
        )
        if c.speak_mismatches:
            lines.append(f"{c.speak_mismatches} ticks speak differently")
        if c.open_door_mismatches:
            lines.append(f"{c.open_door_mismatches} ticks differ in the door request")
        if c.nan_count:
            lines.append(f"{c.nan_count} ticks with a non-finite command")
    return lines


def findings(result: DiffResult, limit: int = 5) -> dict[str, list[str]]:
    """Per channel of :data:`CHANNEL_TITLES`, the lines that explain its failure (empty when it
    passed); at most ``limit`` lines of one kind, then a count of the rest."""
    closed = list(result.closed_loop.regressions) if result.closed_loop is not None else []
    return {
        "ticks": _ticks(result, limit),
        "pose": _pose(result, limit),
        "fsm": _fsm(result, limit),
        "links": _links(result, limit),
        "commands": _commands(result, limit),
        "closed_loop": closed,
    }
