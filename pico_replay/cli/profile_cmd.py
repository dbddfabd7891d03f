"""``pico profile``: where a run's time went, from the log's ``/stack/timing``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from pico_replay.cli._common import fail, handle_errors, out_console

if TYPE_CHECKING:
    from pico_replay.profile import Profile

__all__ = ["profile"]


@handle_errors
def profile(
    log: Annotated[Path, typer.Argument(help="The log to profile (.mcap).", show_default=False)],
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    slowest: Annotated[
        int, typer.Option(min=0, max=1000, help="How many of the slowest ticks to list.")
    ] = 10,
) -> None:
    """Per-component step times (p50/p95/max ms), the achieved loop rate over time, the ticks
    over the loop period's budget and the slowest ticks (tick, time, FSM state).

    Exit codes: 0 ok, 2 usage error, 3 unreadable log or one without /stack/timing."""
    from pico_replay.log import schema
    from pico_replay.log.reader import LogReader
    from pico_replay.profile import profile as build_profile
    from pico_replay.replay import known_world

    if not log.is_file():
        raise fail(f"{log}: no such file", 3)
    with LogReader(log) as reader:
        if schema.TIMING not in reader.summary().topics:
            raise fail(f"{log}: has no {schema.TIMING} topic (recorded before step timing?)", 3)
        world = known_world(reader)
        loop_hz = world.scenario.loop_hz if world.scenario is not None else None
        result = build_profile(reader.ticks(), loop_hz, slowest)
    if as_json:
        typer.echo(json.dumps(result.to_json(), sort_keys=True))
        return
    _render(result, log, out_console())


def _render(result: Profile, log: Path, console: Console) -> None:
    table = Table(title=f"{log.name}: step time per component ({result.timed_ticks} ticks)")
    for column in ("component", "p50 ms", "p95 ms", "max ms"):
        table.add_column(column, justify="left" if column == "component" else "right")
    for c in result.components:
        table.add_row(c.name, f"{c.p50_ms:.3f}", f"{c.p95_ms:.3f}", f"{c.max_ms:.3f}")
    console.print(table)
    rate = "n/a" if result.rate_hz is None else f"{result.rate_hz:.2f} Hz"
    budget = "unknown" if result.budget_ms is None else f"{result.budget_ms:.1f} ms"
    console.print(escape(f"achieved loop rate: {rate}; budget per tick: {budget}"))
    console.print(escape(f"ticks over budget: {result.over_budget} of {result.timed_ticks}"))
    per_second = " ".join(str(n) for _, n in result.rate_over_time)
    console.print(escape(f"ticks per second of the run: {per_second}"))
    if result.slowest:
        slow = Table(title="slowest ticks")
        for column in ("tick", "t s", "state", "ms"):
            slow.add_column(column, justify="right" if column != "state" else "left")
        for s in result.slowest:
            slow.add_row(str(s.tick), f"{s.t_s:.2f}", s.state or "-", f"{s.ms:.3f}")
        console.print(slow)
