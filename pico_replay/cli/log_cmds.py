"""``pico record``, ``pico info`` and ``pico import``: make logs and say what is in them.

Exit codes (DESIGN.md): 0 success, 2 usage error, 3 unreadable or incomplete input. ``pico
record`` interrupted by Ctrl-C finishes the log (it is complete and valid up to the last tick,
its outcome marked interrupted) and exits 130, the shell's code for SIGINT, so scripts can tell
a cut-short run from a finished one; a second Ctrl-C aborts at once and leaves ``<log>.part``.
``pico info`` on an incomplete log (a killed recording's .part, a file cut short, a missing tick)
prints what it recovered, says why it is incomplete on stderr and exits 3, or 0 with
``--allow-incomplete``.
"""

from __future__ import annotations

import json
import signal
import sys
from enum import StrEnum
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Annotated, Any

import typer

from pico_replay.cli._common import (
    AllowIncomplete,
    check_output,
    err_console,
    fail,
    handle_errors,
    key_values,
    warn_incomplete,
)

if TYPE_CHECKING:
    from pico_replay.log.info import LogInfo

__all__ = ["import_command", "info", "record"]


class CompressionChoice(StrEnum):
    none = "none"
    lz4 = "lz4"
    zstd = "zstd"


def _start(value: str | None) -> Any:
    if value is None:
        return None
    from pico_stack.geometry import Pose2

    try:
        x, y, a = (float(v) for v in value.split(","))
    except ValueError:
        raise fail(f"--start {value!r}: expected x,y,a (metres, metres, radians)", 2) from None
    return Pose2(x, y, a)


@handle_errors
def record(
    *,
    scenario: Annotated[Path, typer.Argument(help="Scenario JSON file.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Log file to write (.mcap).")],
    seed: Annotated[int | None, typer.Option(help="Root seed (default: the scenario's).")] = None,
    stack: Annotated[str | None, typer.Option(help="Stack name or module:attr.")] = None,
    component: Annotated[
        list[str] | None,
        typer.Option("--component", help="Component override KIND=NAME (repeatable)."),
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Parameter override key=value (repeatable).")
    ] = None,
    duration: Annotated[
        float | None, typer.Option(min=0.0, help="Stop after this many simulated seconds.")
    ] = None,
    map_: Annotated[Path | None, typer.Option("--map", help="Use this map instead.")] = None,
    start: Annotated[
        str | None, typer.Option(help="Start pose x,y,a in the map frame (m, m, rad).")
    ] = None,
    compression: Annotated[CompressionChoice, typer.Option()] = CompressionChoice.zstd,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing log.")] = False,
) -> None:
    """Simulate a scenario in closed loop with a stack and record the run to an MCAP log."""
    from rich.progress import BarColumn, Progress, TextColumn

    from pico_replay.log.writer import Compression
    from pico_replay.record import Progress as RunProgress
    from pico_replay.record import load_scenario
    from pico_replay.record import record as record_run

    check_output(out, force)
    components = dict(key_values(component, "--component"))
    params = key_values(set_, "--set")
    loaded = load_scenario(scenario, map_path=map_, start=_start(start))

    stop_requested = False

    def on_sigint(signum: int, frame: FrameType | None) -> None:
        nonlocal stop_requested
        if stop_requested:
            raise KeyboardInterrupt
        stop_requested = True
        err_console.print("stopping after this tick (Ctrl-C again to abort)…")

    bar = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s sim"),
        TextColumn("{task.fields[rtf]}"),
        TextColumn("{task.fields[state]}"),
        console=err_console,
        transient=True,
    )
    task = bar.add_task(
        loaded.name, total=max(duration or loaded.time_limit_s, 1e-9), rtf="", state=""
    )

    def on_progress(p: RunProgress) -> None:
        if p.ticks % 10 == 0:
            bar.update(
                task,
                completed=p.sim_s,
                rtf=f"×{p.real_time_factor:.1f} real time",
                state=p.state or "",
            )

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        with bar:
            result = record_run(
                loaded,
                out,
                stack=stack,
                components=components,
                params=params,
                seed=seed,
                duration_s=duration,
                force=force,
                compression=Compression(compression.value),
                progress=on_progress,
                should_stop=lambda: stop_requested,
            )
    finally:
        signal.signal(signal.SIGINT, previous)
    o = result.outcome
    summary = (
        f"escaped={o.escaped} collisions={o.collisions} time={o.time_s:.2f} s"
        if o is not None
        else "no outcome"
    )
    typer.echo(f"{result.path}: {result.ticks} ticks, {result.end_reason}, {summary}")
    if result.interrupted:
        err_console.print(f"interrupted: {result.path} is finished and valid up to the last tick")
        raise typer.Exit(code=130)


def _fmt(value: object) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def _render(log: LogInfo) -> None:
    from rich.console import Console
    from rich.table import Table

    data = log.to_json()
    out = Console(highlight=False, soft_wrap=True)
    meta = log.summary.metadata
    out.print(f"[bold]{data['path']}[/]")
    out.print(f"  duration   {data['duration_s']:.3f} s, {data['ticks']} ticks")
    out.print(f"  source     {_fmt(data['source'])}   scenario {_fmt(data['scenario'])}")
    commit = data["git_commit"]
    if commit is not None and data["git_dirty"]:
        commit = f"{commit} (dirty)"
    out.print(f"  seed       {_fmt(data['seed'])}   commit {_fmt(commit)}")
    if data["stack"] is not None:
        stack = json.dumps(data["stack"], sort_keys=True)
        out.print(f"  stack      {stack}", markup=False)
    if meta is not None and meta.extra:
        for key, value in meta.extra.items():
            out.print(f"  {key:<10} {value}", markup=False)
    if data["attachments"]:
        out.print(f"  attached   {', '.join(data['attachments'])}")
    topics = Table(title=None, box=None, pad_edge=False)
    for column in ("topic", "type", "count", "rate Hz"):
        topics.add_column(column, justify="right" if column in ("count", "rate Hz") else "left")
    for topic, t in data["topics"].items():
        rate = t["rate_hz"]
        topics.add_row(topic, t["type"], str(t["count"]), "—" if rate is None else f"{rate:.2f}")
    out.print(topics)
    o = data["outcome"]
    cabinets = o["cabinets_visited"]
    derived = " (derived from events)" if data["outcome_derived"] else ""
    if data["interrupted"]:
        derived += " (run interrupted)"
    out.print(
        f"  outcome    escaped {_fmt(o['escaped'])}, mission complete "
        f"{_fmt(o['mission_complete'])}, cabinets {_fmt(cabinets)}, collisions "
        f"{_fmt(o['collisions'])}, time {_fmt(o['time_s'])} s{derived}"
    )
    if data["fsm"]:
        timeline = Table(box=None, pad_edge=False)
        for column in ("machine", "state", "from s", "to s"):
            timeline.add_column(column, justify="right" if column.endswith(" s") else "left")
        for run in data["fsm"]:
            timeline.add_row(
                run["machine"], run["state"], f"{run['from_s']:.2f}", f"{run['to_s']:.2f}"
            )
        out.print(timeline)


@handle_errors
def info(
    log: Annotated[Path, typer.Argument(help="Log file (.mcap, or a .mcap.part left by a crash).")],
    json_: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Show a log's topics, run metadata, mission outcome and FSM timeline."""
    from pico_replay.log.info import log_info

    result = log_info(log)
    if json_:
        sys.stdout.write(json.dumps(result.to_json(), sort_keys=False) + "\n")
    else:
        _render(result)
    summary = result.summary
    if not result.is_pico_log:
        err_console.print(f"warning: {log}: not a pico log (no /pico/tick); try `pico import`")
    elif summary.tick_count == 0:
        err_console.print(f"warning: {log}: has no ticks")
    if summary.incomplete:
        if not allow_incomplete:
            err_console.print(
                f"{log}: incomplete: {summary.problem}; recovered {summary.tick_count} ticks",
                markup=False,
            )
            raise typer.Exit(code=3)
        warn_incomplete(log, summary.problem)


@handle_errors
def import_command(
    *,
    bag: Annotated[Path, typer.Argument(help="ROS 1 .bag, ROS 2 bag directory or .mcap file.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Log file to write (.mcap).")],
    laser_topic: Annotated[str, typer.Option(help="LaserScan topic.")] = "/pico/laser",
    odom_topic: Annotated[str, typer.Option(help="Odometry topic.")] = "/pico/odom",
    cmd_topic: Annotated[str, typer.Option(help="Twist or TwistStamped topic.")] = "/pico/cmd_vel",
    rate: Annotated[
        float | None,
        typer.Option(min=0.1, max=1000.0, help="Tick rate in Hz (default: one tick per scan)."),
    ] = None,
    map_: Annotated[Path | None, typer.Option("--map", help="Map JSON to attach.")] = None,
    compression: Annotated[CompressionChoice, typer.Option()] = CompressionChoice.zstd,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing log.")] = False,
) -> None:
    """Import a recorded ROS bag as a pico log (tick schedule rebuilt from arrival order)."""
    from pico_replay.log.importer import import_bag
    from pico_replay.log.writer import Compression

    check_output(out, force)
    map_json: bytes | None = None
    if map_ is not None:
        from pico_stack.maps.files import read_map
        from pico_stack.maps.vector_json import vector_map_to_json

        map_json = vector_map_to_json(read_map(map_)).encode()
    result = import_bag(
        bag,
        out,
        laser_topic=laser_topic,
        odom_topic=odom_topic,
        cmd_topic=cmd_topic,
        rate_hz=rate,
        map_json=map_json,
        force=force,
        compression=Compression(compression.value),
    )
    for warning in result.warnings:
        err_console.print(f"[yellow]warning:[/] {bag}: {warning}")
    typer.echo(
        f"{result.path}: {result.ticks} ticks from {result.scans} scans, "
        f"{result.odometry} odometry and {result.commands} command messages"
    )
