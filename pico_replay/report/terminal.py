"""The terminal summary of a diff: the verdict and the first divergence first, then one compact
table per channel that has something to say.

It leads with what a reader acts on, as openpilot's process replay leads its report with the
failed processes: did it pass, and if not, where (tick, time, channel) and with which two
values. Rendering goes to a
``rich`` console the caller passes in, so the CLI decides between stdout and stderr.
"""

from __future__ import annotations

import json

from rich.console import Console
from rich.table import Table
from rich.text import Text

from pico_replay.diff.records import Divergence, JsonLike
from pico_replay.diff.verdict import DiffResult, Verdict
from pico_replay.report.describe import CHANNEL_TITLES, findings, runs_text
from pico_replay.report.json_report import outcome_json

__all__ = ["print_summary"]

_STYLE = {Verdict.PASS: "bold green", Verdict.REGRESSION: "bold red", Verdict.ERROR: "bold magenta"}


def _value(value: JsonLike) -> str:
    """A compact one-line rendering of a divergence value."""
    return json.dumps(value, separators=(", ", "="), default=str).replace('"', "")


def _headline(result: DiffResult, name: str | None) -> Text:
    text = Text(result.verdict.value.upper(), style=_STYLE[result.verdict])
    if name:
        text.append(f"  {name}")
    d = result.first_divergence
    if result.verdict is Verdict.ERROR:
        text.append(f"  input unusable, nothing compared ({len(result.errors)} problems)")
    elif d is not None:
        text.append(f"  first divergence at tick {d.tick} (t = {d.t_s:.3f} s) in {d.channel}")
    else:
        text.append(f"  {result.ticks} ticks, no divergence")
    return text


def _divergence_lines(d: Divergence) -> Text:
    text = Text()
    text.append("  baseline:  ", style="dim")
    text.append(_value(d.baseline))
    text.append("\n  candidate: ", style="dim")
    text.append(_value(d.candidate))
    return text


def _first_tick(result: DiffResult, channel: str) -> int | None:
    return {
        "ticks": result.alignment.first_unmatched.tick
        if result.alignment.first_unmatched
        else None,
        "pose": result.pose.first_over_tolerance_tick,
        "fsm": result.fsm.first_over_tolerance_tick,
        "links": result.links.first_over_tolerance_tick,
        "commands": result.commands.first_divergent_tick,
        "closed_loop": None,
    }[channel]


def _overview(result: DiffResult, found: dict[str, list[str]]) -> Table:
    table = Table(title="Channels", title_justify="left", show_edge=False, pad_edge=False)
    table.add_column("channel")
    table.add_column("status")
    table.add_column("first tick", justify="right")
    table.add_column("summary", overflow="fold")
    p, lk, c = result.pose, result.links, result.commands
    same = {
        "ticks": f"{result.ticks} aligned",
        "pose": f"max {p.max_m:.4g} m, heading {p.max_heading_rad:.4g} rad over {p.compared}",
        "fsm": f"{len(result.fsm.baseline_runs)} runs, same sequence",
        "links": f"{lk.edges} edges, max delta {lk.max_delta:.4g}",
        "commands": "max |Δ| " + ", ".join(f"{v:.3g}" for v in c.max_abs),
        "closed_loop": "same or better outcome",
    }
    for channel, title in CHANNEL_TITLES.items():
        if channel == "closed_loop" and result.closed_loop is None:
            continue
        lines = found[channel]
        if channel in result.regressions:
            status = Text("FAIL", style="red")
        elif channel not in result.judged:
            # Reported, not judged (a closed-loop comparison judges the outcome only): say
            # whether it differs, never "ok" beside a difference.
            status = Text("differs" if lines else "same", style="yellow" if lines else "")
        else:
            status = Text("ok", style="green")
        first = _first_tick(result, channel)
        table.add_row(
            title,
            status,
            "" if first is None else str(first),
            lines[0] if lines else same[channel],
        )
    return table


def _pose_table(result: DiffResult) -> Table:
    p, tol = result.pose, result.tolerances
    table = Table(title="Pose error", title_justify="left", show_edge=False, pad_edge=False)
    for column in ("", "max", "mean", "p95", "tolerance"):
        table.add_column(column, justify="right" if column else "left")
    table.add_row(
        "translation [m]", f"{p.max_m:.4g}", f"{p.mean_m:.4g}", f"{p.p95_m:.4g}", f"{tol.pose_m:g}"
    )
    table.add_row(
        "heading [rad]",
        f"{p.max_heading_rad:.4g}",
        f"{p.mean_heading_rad:.4g}",
        f"{p.p95_heading_rad:.4g}",
        f"{tol.heading_rad:g}",
    )
    return table


def _fsm_tables(result: DiffResult, max_rows: int) -> list[Table]:
    f = result.fsm
    tables: list[Table] = []
    if f.edits:
        edits = Table(title="FSM edits", title_justify="left", show_edge=False, pad_edge=False)
        for column in ("op", "tick", "baseline", "candidate"):
            edits.add_column(column, overflow="fold")
        for e in f.edits[:max_rows]:
            edits.add_row(e.op, str(e.tick), runs_text(e.baseline), runs_text(e.candidate))
        _more(edits, len(f.edits) - max_rows, 4)
        tables.append(edits)
    changed = [s for s in f.time_in_state if s.baseline_s != s.candidate_s]
    if changed:
        times = Table(
            title="Time in state [s]", title_justify="left", show_edge=False, pad_edge=False
        )
        for column in ("state", "baseline", "candidate", "Δ"):
            times.add_column(column, justify="left" if column == "state" else "right")
        for s in changed[:max_rows]:
            times.add_row(
                f"{s.machine}/{s.state}",
                f"{s.baseline_s:.2f}",
                f"{s.candidate_s:.2f}",
                f"{s.candidate_s - s.baseline_s:+.2f}",
            )
        _more(times, len(changed) - max_rows, 4)
        tables.append(times)
    return tables


def _links_tables(result: DiffResult, max_rows: int) -> list[Table]:
    lk = result.links
    tables: list[Table] = []
    if lk.blocked_flips:
        flips = Table(title="Blocked links", title_justify="left", show_edge=False, pad_edge=False)
        for column in ("edge", "ticks", "baseline", "candidate"):
            flips.add_column(column)
        for f in lk.blocked_flips[:max_rows]:
            flips.add_row(
                f"{f.edge[0]}-{f.edge[1]}", f"{f.tick}..{f.to_tick}", f.baseline, f.candidate
            )
        _more(flips, len(lk.blocked_flips) - max_rows, 4)
        tables.append(flips)
    if lk.path_changes:
        paths = Table(title="Planned path", title_justify="left", show_edge=False, pad_edge=False)
        for column in ("ticks", "baseline", "candidate"):
            paths.add_column(column, overflow="fold")
        for pc in lk.path_changes[:max_rows]:
            paths.add_row(
                f"{pc.tick}..{pc.to_tick}",
                " ".join(map(str, pc.baseline)),
                " ".join(map(str, pc.candidate)),
            )
        _more(paths, len(lk.path_changes) - max_rows, 3)
        tables.append(paths)
    return tables


def _closed_loop_table(result: DiffResult) -> Table | None:
    loop = result.closed_loop
    if loop is None:
        return None
    table = Table(title="Closed loop", title_justify="left", show_edge=False, pad_edge=False)
    for column in ("", "baseline", "candidate"):
        table.add_column(column)
    base, cand = outcome_json(loop.baseline), outcome_json(loop.candidate)
    for key in base:
        table.add_row(key, _value(base[key]), _value(cand[key]))
    return table


def _more(table: Table, hidden: int, columns: int) -> None:
    if hidden > 0:
        table.add_row(f"… {hidden} more", *([""] * (columns - 1)))


def print_summary(
    result: DiffResult, console: Console, *, name: str | None = None, max_rows: int = 8
) -> None:
    """Print ``result`` to ``console``: first line the verdict (and ``name``, e.g. the log),
    then the first divergence's two values and a table per channel (``max_rows`` rows each)."""
    console.print(_headline(result, name), soft_wrap=True)
    if result.first_divergence is not None and result.verdict is not Verdict.ERROR:
        console.print(_divergence_lines(result.first_divergence), soft_wrap=True)
    if result.verdict is Verdict.ERROR:
        for error in result.errors:
            console.print(Text(f"  {error}"), soft_wrap=True)
        return
    found = findings(result, limit=max_rows)
    console.print()
    console.print(_overview(result, found))
    for lines in (found["ticks"][1:], found["pose"][1:]):
        for line in lines:
            console.print(f"  {line}", soft_wrap=True)
    tables: list[Table] = []
    if result.pose.compared:
        tables.append(_pose_table(result))
    tables += _fsm_tables(result, max_rows) + _links_tables(result, max_rows)
    closed = _closed_loop_table(result)
    if closed is not None:
        tables.append(closed)
    for table in tables:
        console.print()
        console.print(table)
