"""``pico record``, ``pico info`` and ``pico import``: make logs and say what is in them.

Exit codes (DESIGN.md): 0 success, 2 usage error, 3 unreadable or incomplete input, 4 a crash
(a component that raised, named with its tick: the run so far stays at ``<log>.part``). ``pico
record`` interrupted by Ctrl-C finishes the log (it is complete and valid up to the last tick,
its outcome marked interrupted) and exits 130, the shell's code for SIGINT, so scripts can tell
a cut-short run from a finished one; SIGTERM does the same and exits 143. A second signal aborts
at once and leaves ``<log>.part``.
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
from rich.markup import escape

from pico_replay.cli._common import (
    EXIT_SIGINT,
    EXIT_SIGTERM,
    AllowIncomplete,
    check_input,
    check_outputs,
    err_console,
    fail,
    handle_errors,
    key_values,
    out_console,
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
    scenario: Annotated[
        Path,
        typer.Argument(
            help="Scenario JSON file, or the name of a bundled scenario (pico map list)."
        ),
    ],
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
        float | None, typer.Option(help="Stop after this many simulated seconds (> 0).")
    ] = None,
    map_: Annotated[Path | None, typer.Option("--map", help="Use this map instead.")] = None,
    start: Annotated[
        str | None, typer.Option(help="Start pose x,y,a in the map frame (m, m, rad).")
    ] = None,
    compression: Annotated[CompressionChoice, typer.Option()] = CompressionChoice.zstd,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing log.")] = False,
    compute_time: Annotated[
        str | None,
        typer.Option(
            "--compute-time",
            help="Simulated time a stack step costs: none, fixed:80ms, recorded:LOG or "
            "measured[:xF] (default: the scenario's, else none).",
        ),
    ] = None,
) -> None:
    """Simulate a scenario in closed loop with a stack and record the run to an MCAP log."""
    from rich.progress import BarColumn, Progress, TextColumn

    from pico_replay.bundled import resolve_scenario
    from pico_replay.log.writer import Compression
    from pico_replay.record import Progress as RunProgress
    from pico_replay.record import check_duration, load_scenario, prepare_run
    from pico_replay.record import record as record_run
    from pico_replay.timing import parse_option

    check_duration(duration)
    scenario = resolve_scenario(scenario)
    check_input(scenario, "scenario")
    if map_ is not None:
        check_input(map_, "map")
    check_outputs(
        {"-o": out}, inputs=[scenario, *([map_] if map_ else [])], force=force, logs=["-o"]
    )
    model = parse_option(compute_time) if compute_time is not None else None
    components = dict(key_values(component, "--component"))
    params = key_values(set_, "--set")
    loaded = load_scenario(scenario, map_path=map_, start=_start(start))
    # Every check before the progress bar starts, so a refusal is one line on stderr.
    prepared = prepare_run(loaded, stack=stack, components=components, params=params, seed=seed)

    stop_requested: int | None = None  # the signal that asked to stop

    def on_signal(signum: int, frame: FrameType | None) -> None:
        nonlocal stop_requested
        if stop_requested is not None:
            raise KeyboardInterrupt
        stop_requested = signum
        name = "Ctrl-C" if signum == signal.SIGINT else "SIGTERM"
        err_console.print(f"{name}: stopping after this tick (again to abort)…")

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
        escape(loaded.name), total=max(duration or loaded.time_limit_s, 1e-9), rtf="", state=""
    )

    def on_progress(p: RunProgress) -> None:
        if p.ticks % 10 == 0:
            bar.update(
                task,
                completed=p.sim_s,
                rtf=f"×{p.real_time_factor:.1f} real time",
                state=escape(p.state or ""),
            )

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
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
                should_stop=lambda: stop_requested is not None,
                prepared=prepared,
                compute_time=model,
            )
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    o = result.outcome
    summary = (
        f"escaped={o.escaped} collisions={o.collisions} time={o.time_s:.2f} s"
        if o is not None
        else "no outcome"
    )
    typer.echo(f"{result.path}: {result.ticks} ticks, {result.end_reason}, {summary}")
    if result.interrupted:
        err_console.print(
            f"interrupted: {escape(str(result.path))} is finished and valid up to the last tick"
        )
        raise typer.Exit(code=EXIT_SIGTERM if stop_requested == signal.SIGTERM else EXIT_SIGINT)


def _fmt(value: object) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def _render(log: LogInfo) -> None:
    from rich.table import Table

    data = log.to_json()
    out = out_console()
    meta = log.summary.metadata
    out.print(f"[bold]{escape(str(data['path']))}[/]")
    out.print(f"  duration   {data['duration_s']:.3f} s, {data['ticks']} ticks")
    out.print(
        f"  source     {_fmt(data['source'])}   scenario {_fmt(data['scenario'])}", markup=False
    )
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
        out.print(f"  attached   {', '.join(data['attachments'])}", markup=False)
    topics = Table(title=None, box=None, pad_edge=False)
    for column in ("topic", "type", "count", "rate Hz"):
        topics.add_column(column, justify="right" if column in ("count", "rate Hz") else "left")
    for topic, t in data["topics"].items():
        rate = t["rate_hz"]
        topics.add_row(
            escape(topic),
            escape(t["type"]),
            str(t["count"]),
            "—" if rate is None else f"{rate:.2f}",
        )
    out.print(topics)
    o = data["outcome"]
    cabinets = o["cabinets_visited"]
    derived = " (derived from events)" if data["outcome_derived"] else ""
    if data["interrupted"]:
        derived += " (run interrupted)"
    out.print(
        f"  outcome    escaped {_fmt(o['escaped'])}, mission complete "
        f"{_fmt(o['mission_complete'])}, cabinets {_fmt(cabinets)}, collisions "
        f"{_fmt(o['collisions'])}, time {_fmt(o['time_s'])} s{derived}",
        markup=False,
    )
    if data["fsm"]:
        timeline = Table(box=None, pad_edge=False)
        for column in ("machine", "state", "from s", "to s"):
            timeline.add_column(column, justify="right" if column.endswith(" s") else "left")
        for run in data["fsm"]:
            timeline.add_row(
                escape(run["machine"]),
                escape(run["state"]),
                f"{run['from_s']:.2f}",
                f"{run['to_s']:.2f}",
            )
        out.print(timeline)


def _refuse_bag(path: Path) -> None:
    """Exit 3 with one line suggesting ``pico import`` if ``path`` is a ROS bag, not a log."""
    from pico_replay.errors import LogError
    from pico_replay.log.bag_source import BagKind, bag_kind

    try:
        kind = bag_kind(path)
    except LogError:
        return  # not a bag either: the log reader says what is wrong with it
    what = {BagKind.ros1: "a ROS 1 bag", BagKind.ros2: "a ROS 2 bag directory"}.get(kind)
    if kind is BagKind.sqlite3:
        what = "a rosbag2 sqlite3 file"
    if what is not None:
        raise fail(
            f"{path}: {what}, not a pico log: convert it with `pico import {path} -o run.mcap`", 3
        )


@handle_errors
def info(
    log: Annotated[Path, typer.Argument(help="Log file (.mcap, or a .mcap.part left by a crash).")],
    json_: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Show a log's topics, run metadata, mission outcome and FSM timeline."""
    from pico_replay.log.info import log_info

    _refuse_bag(log)
    check_input(log, "log")
    result = log_info(log)
    if json_:
        sys.stdout.write(json.dumps(result.to_json(), sort_keys=False) + "\n")
    else:
        _render(result)
    summary = result.summary
    if not result.is_pico_log:
        err_console.print(
            f"warning: {log}: not a pico log (no /pico/tick); convert it with "
            f"`pico import {log} -o run.mcap`",
            markup=False,
        )
    elif summary.tick_count == 0:
        err_console.print(f"warning: {log}: has no ticks", markup=False)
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
    bag: Annotated[
        Path,
        typer.Argument(help="ROS 1 .bag, ROS 2 bag directory (sqlite3 or MCAP) or .mcap file."),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Log file to write (.mcap).")],
    laser_topic: Annotated[
        str | None,
        typer.Option(help="LaserScan topic (default: the bag's one LaserScan topic, or /scan)."),
    ] = None,
    odom_topic: Annotated[
        str | None,
        typer.Option(
            help="Odometry or tf topic (default: the bag's one Odometry topic, or /odom; "
            "without one, odom -> base_link/base_footprint on /tf)."
        ),
    ] = None,
    cmd_topic: Annotated[
        str | None,
        typer.Option(
            help="Twist or TwistStamped topic (default: the bag's one such topic, or /cmd_vel)."
        ),
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option(
            min=0.1,
            max=1000.0,
            help="Tick rate in Hz (default: one tick per scan); scans replaced by a newer one "
            "between two ticks are dropped (and counted).",
        ),
    ] = None,
    map_: Annotated[Path | None, typer.Option("--map", help="Map JSON to attach.")] = None,
    compression: Annotated[CompressionChoice, typer.Option()] = CompressionChoice.zstd,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing log.")] = False,
) -> None:
    """Import a recorded ROS bag as a pico log, the tick schedule rebuilt from arrival order.

    The kind of bag is told by what is on disk (a folder with metadata.yaml is a ROS 2 bag,
    whatever its name). Topics are chosen by type; without odometry or commands the ticks have
    none (no odometry) or zero commands, with a warning.

    Scans keep their stamp, angle_min, angle_increment, range_min, range_max and every range as
    recorded (inf, NaN or 0 for no return). What changes: angle_max becomes angle_min + (N - 1)
    x angle_increment, intensities are not kept, and the first scan's frame_id,
    time_increment, scan_time and recorded angle_max go to the log's metadata (pico info shows
    them), with the odometry's frame ids.
    """
    from pico_replay.log.importer import import_bag
    from pico_replay.log.writer import Compression

    if not bag.exists():
        raise fail(f"{bag}: no such file or folder", 3)
    inputs = [bag, *([map_] if map_ else [])]
    check_outputs({"-o": out}, inputs=inputs, force=force, logs=["-o"])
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
        err_console.print(f"[yellow]warning:[/] {escape(f'{bag}: {warning}')}", markup=True)
    for note in result.notes:
        err_console.print(f"note: {bag}: {note}", markup=False)
    read = result.read
    topics = ", ".join(f"{role} {topic or 'none'}" for role, topic in result.topics.items())
    typer.echo(
        f"{result.path}: {result.ticks} ticks written with {result.scans} scans, "
        f"{result.odometry} odometry and {result.commands} commands (read {read['laser']} "
        f"scans, {read['odom']} odometry and {read['cmd']} command messages; {topics})"
    )
