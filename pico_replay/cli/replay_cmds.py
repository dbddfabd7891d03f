"""``pico replay`` and ``pico view``: replay a log through any stack version, diff, view it."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape

from pico_replay.cli._common import (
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
    from pico_replay.run.records import Outcome, TickRecord
    from pico_replay.run.timing import ComputeTime

__all__ = ["replay", "view"]


@handle_errors
def replay(
    log: Annotated[Path, typer.Argument(help="The log to replay (.mcap).", show_default=False)],
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Write the candidate's log (inputs carried over) here."),
    ] = None,
    stack: Annotated[
        str | None, typer.Option("--stack", help="Candidate stack: registered name or module:attr.")
    ] = None,
    component: Annotated[
        list[str] | None,
        typer.Option(
            "--component", help="Replace a component: KIND=NAME or KIND=module:attr (repeatable)."
        ),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set", help="Override a parameter: perception.min_line_length=20 (repeatable)."
        ),
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Root seed of the candidate stack.")] = None,
    rev: Annotated[
        str | None,
        typer.Option(
            "--rev",
            help="A git revision. With --diff alone its stack is the baseline and the working tree "
            "the candidate (what did my uncommitted change do); with --baseline-rev, or without "
            "--diff, it is the candidate.",
        ),
    ] = None,
    baseline_rev: Annotated[
        str | None,
        typer.Option("--baseline-rev", help="Diff against the stack of this git revision."),
    ] = None,
    repo: Annotated[
        Path | None,
        typer.Option(help="Repository for --rev/--baseline-rev (default: the one of pico_stack)."),
    ] = None,
    from_: Annotated[
        str | None, typer.Option("--from", help="Start: seconds (12.5) or a tick index (250t).")
    ] = None,
    to: Annotated[str | None, typer.Option("--to", help="End (exclusive), as --from.")] = None,
    warmup: Annotated[
        str,
        typer.Option(
            help="How the stack state is built before --from: full (every earlier tick), "
            "none (cold start) or seconds."
        ),
    ] = "full",
    check: Annotated[
        bool,
        typer.Option(
            "--check", help="Self-check: the log's own stack must reproduce its traces exactly."
        ),
    ] = False,
    diff: Annotated[
        bool,
        typer.Option(
            "--diff", help="Compare with the recorded traces (or --rev/--baseline-rev's replay)."
        ),
    ] = False,
    closed_loop: Annotated[
        bool,
        typer.Option(
            "--closed-loop",
            help="Re-simulate the log's scenario with the candidate (simulated logs only) and "
            "compare outcomes.",
        ),
    ] = False,
    tolerances: Annotated[
        Path | None,
        typer.Option(help="Tolerance TOML (default: LOG.toml or tolerances.toml beside the log)."),
    ] = None,
    tolerance: Annotated[
        list[str] | None,
        typer.Option("--tolerance", help="Override one tolerance: pose_m=0.01 (repeatable)."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the diff as JSON on stdout.")
    ] = False,
    junit: Annotated[Path | None, typer.Option(help="Write a JUnit XML report here.")] = None,
    rrd: Annotated[
        Path | None, typer.Option(help="Write a rerun recording of both runs and the diff here.")
    ] = None,
    force: Annotated[bool, typer.Option(help="Overwrite existing outputs.")] = False,
    trust_log: Annotated[
        bool,
        typer.Option(
            "--trust-log",
            help="Let the log's stack spec name import paths (module:attr) and run them. A log "
            "is data: without this only built-in and registered names are resolved.",
        ),
    ] = False,
    allow_incomplete: AllowIncomplete = False,
    compute_time: Annotated[
        str | None,
        typer.Option(
            "--compute-time",
            help="With --closed-loop: simulated time a step costs (none, fixed:80ms, "
            "recorded:LOG, measured[:xF]; default: what the log's steps were charged).",
        ),
    ] = None,
    max_slowdown: Annotated[
        float | None,
        typer.Option(
            "--max-slowdown",
            min=1.0,
            help="With --diff: a regression when a component's median step time grows by "
            "more than this factor (the performance section never gates without it).",
        ),
    ] = None,
) -> None:
    """Replay LOG's ticks through a stack version, deterministically; optionally diff.

    The recorded laser and odometry ticks are fed in lockstep, as fast as the stack runs, to the
    stack the log recorded (or the one the options name).

    Exit codes: 0 no regression, 1 regression, 2 usage error, 3 unreadable or incomplete input,
    4 a crash (of a component, or of pico itself).
    """
    from pico_replay.diff import resolve_tolerances
    from pico_replay.diff.verdict import diff_runs
    from pico_replay.files import atomic_write
    from pico_replay.replay import (
        Side,
        TimePoint,
        Window,
        recorded_side,
        resolve_revision,
        run_side,
        self_check,
    )
    from pico_replay.report import junit_xml, print_summary

    check_input(log, "log")
    if check and (diff or closed_loop or rev or baseline_rev or component or set_):
        raise fail("--check replays the log's own stack: it takes no --diff or overrides", 2)
    if check and stack and not _records_no_spec(log, allow_incomplete):
        raise fail(
            "--check replays the log's own stack; --stack is for a log that records none "
            "(an imported robot log: then the stack's commands are checked against the robot's)",
            2,
        )
    if not diff:
        _diff_only(
            tolerances=tolerances,
            tolerance=tolerance,
            json=as_json,
            junit=junit,
            max_slowdown=max_slowdown,
        )
    check_outputs(
        {"-o": out, "--junit": junit, "--rrd": rrd},
        inputs=_inputs(log, tolerances),
        force=force,
        logs=["-o"],
    )
    if compute_time is not None and not closed_loop:
        raise fail("--compute-time applies to --closed-loop (open loop follows the log)", 2)
    model = _compute_time(compute_time)
    window = Window(
        TimePoint.parse(from_, "--from") if from_ else None,
        TimePoint.parse(to, "--to") if to else None,
        warmup,
    )
    overrides = {
        "stack": stack,
        "components": key_values(component, "--component"),
        "params": key_values(set_, "--set"),
        "seed": seed,
        "repo": repo,
        "trust_log": trust_log,
    }
    rev_is_baseline = rev is not None and diff and baseline_rev is None
    candidate = Side(rev=None if rev_is_baseline else rev, **overrides)  # type: ignore[arg-type]
    baseline_from = baseline_rev or (rev if rev_is_baseline else None)
    comparing = diff or check
    tol = resolve_tolerances(log, tolerances, tuple(tolerance or ())) if diff else None

    for named in (rev, baseline_rev):
        if named is not None:
            resolve_revision(named, repo)  # a bad revision fails before any work is done
    started = time.perf_counter()
    cand = run_side(
        log,
        candidate,
        closed_loop=closed_loop,
        window=window,
        out=out,
        force=force,
        allow_incomplete=allow_incomplete,
        compute_time=model,
    )
    wall = time.perf_counter() - started
    span_s = _span_s(cand.records)
    err_console.print(
        escape(
            f"replayed {len(cand.records)} ticks ({span_s:.1f} s of log) with {cand.label} in "
            f"{wall:.2f} s ({span_s / wall if wall > 0 else 0:.0f}x real time)"
            + (f"; wrote {out}" if out is not None else "")
        )
    )
    if cand.records and window.start is not None:
        warm = {"full": "every earlier tick", "none": "none, cold start"}.get(
            window.warmup, f"the {window.warmup} s before"
        )
        err_console.print(f"window starts at tick {cand.records[0].tick.index}; warm-up: {warm}")
    if cand.outcome is not None:
        err_console.print(escape(f"candidate outcome: {_outcome_text(cand.outcome)}"))

    if not comparing:
        warn_incomplete(log, cand.incomplete)
        _maybe_rrd(rrd, log, {"run": cand.records}, None, allow_incomplete)
        return

    if baseline_from is not None:
        # A log without a recorded spec (an imported one) gives both sides the --stack named.
        base_stack = stack if _records_no_spec(log, allow_incomplete) else None
        base = run_side(
            log,
            Side(stack=base_stack, rev=baseline_from, repo=repo, trust_log=trust_log),
            closed_loop=closed_loop,
            window=window,
            allow_incomplete=allow_incomplete,
            compute_time=model,
        )
    else:
        base = recorded_side(
            log,
            window,
            allow_incomplete=allow_incomplete,
            commands_only=check and stack is not None,
        )
    incomplete = cand.incomplete or base.incomplete
    warn_incomplete(log, incomplete)

    if check:
        result = self_check(base.records, cand.records)
        if result.passed:
            of = f" of an incomplete log ({incomplete})" if incomplete else ""
            typer.echo(f"self-check passed: {result.ticks} ticks{of} reproduced exactly")
            return
        if result.ticks == 0:
            raise fail(f"{log}: no ticks to check", 3)
        if result.tick is not None:
            typer.echo(
                f"self-check FAILED at tick {result.tick}: {result.where} differs "
                f"(recorded {result.recorded}, replayed {result.replayed})"
            )
        for line in result.missing:
            typer.echo(f"self-check FAILED: {line}")
        raise typer.Exit(1)

    outcomes = None
    if closed_loop:
        if base.outcome is None or cand.outcome is None:
            raise fail(f"{log}: no outcome to compare (was the run interrupted?)", 3)
        outcomes = (base.outcome, cand.outcome)
    verdict = diff_runs(
        base.records,
        cand.records,
        tol,
        closed_loop=outcomes,
        judge=("closed_loop",) if closed_loop else None,
    )
    verdict = dataclasses.replace(verdict, incomplete=incomplete)
    err_console.print(escape(f"baseline: {base.label}; candidate: {cand.label}"))
    performance = _performance(base.records, cand.records, max_slowdown)
    if as_json:
        typer.echo(_with_performance(verdict, performance))
    else:
        console = out_console()
        print_summary(verdict, console, name=log.name)
        _print_performance(performance, console)
    if junit is not None:
        atomic_write(junit, junit_xml([(log.stem, verdict)]))
    first = verdict.first_divergence
    _maybe_rrd(
        rrd,
        log,
        {"baseline": base.records, "candidate": cand.records},
        {"tick": first.tick, "t_s": first.t_s, "channel": first.channel} if first else None,
        allow_incomplete,
    )
    gated = verdict.exit_code == 0 and performance is not None and performance["regression"]
    raise typer.Exit(1 if gated else verdict.exit_code)


def _compute_time(text: str | None) -> ComputeTime | None:
    from pico_replay.timing import parse_option

    return parse_option(text) if text is not None else None


def _performance(
    base: Sequence[TickRecord], cand: Sequence[TickRecord], max_slowdown: float | None
) -> dict[str, Any] | None:
    """The performance section of a diff (``None`` when a side has no step timing)."""
    from pico_replay.profile import compare, profile

    base_profile, cand_profile = profile(base), profile(cand)
    if not base_profile.timed_ticks or not cand_profile.timed_ticks:
        if max_slowdown is not None:
            raise fail("--max-slowdown: a side has no /stack/timing to compare", 3)
        return None
    return compare(base_profile, cand_profile, max_slowdown)


def _with_performance(verdict: Any, performance: dict[str, Any] | None) -> str:
    """The diff JSON with its ``performance`` key (a measurement, outside the verdict's keys)."""
    import json

    from pico_replay.report.json_report import to_json

    doc = to_json(verdict)
    doc["performance"] = performance
    return json.dumps(doc, indent=2, allow_nan=False)


def _print_performance(performance: dict[str, Any] | None, console: Any) -> None:
    from rich.table import Table

    if performance is None:
        console.print("performance: no step timing on one side")
        return
    table = Table(title="performance (median step time, ms; spread = p95 / p50)")
    for column in ("component", "baseline", "candidate", "ratio", "spread b / c"):
        table.add_column(column, justify="left" if column == "component" else "right")
    for name, row in performance["components"].items():
        ratio = "-" if row["ratio"] is None else f"{row['ratio']:.2f}x"
        spreads = "/".join(
            "-" if v is None else f"{v:.2f}"
            for v in (row["baseline_spread"], row["candidate_spread"])
        )
        table.add_row(
            name, f"{row['baseline_p50_ms']:.3f}", f"{row['candidate_p50_ms']:.3f}", ratio, spreads
        )
    console.print(table)
    if performance["regression"]:
        slower = ", ".join(performance["slower"])
        limit = performance["max_slowdown"]
        console.print(escape(f"slower than --max-slowdown {limit:g}: {slower}"))


def _diff_only(**given: object) -> None:
    """Refuse options that only a diff reads, given without ``--diff`` (they would be ignored)."""
    for name, value in given.items():
        if value:
            option = "--" + name.replace("_", "-")
            raise fail(f"{option} applies to a diff only: add --diff", 2)


def _inputs(log: Path, tolerances: Path | None) -> list[Path]:
    """The files a replay reads: the log and its tolerance file (given or found beside it)."""
    from pico_replay.diff import find_tolerance_file

    found = tolerances or find_tolerance_file(log)
    return [log, *([found] if found is not None else [])]


def _records_no_spec(log: Path, allow_incomplete: bool) -> bool:
    from pico_replay.log.reader import LogReader

    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        return reader.metadata().stack is None


def _span_s(records: Sequence[TickRecord]) -> float:
    if len(records) < 2:
        return 0.0
    return (records[-1].tick.t_ns - records[0].tick.t_ns) / 1e9


def _outcome_text(outcome: Outcome) -> str:
    from pico_replay.report import outcome_json

    data = outcome_json(outcome)
    return ", ".join(f"{k} {v}" for k, v in data.items() if v is not None)


def _maybe_rrd(
    rrd: Path | None,
    log: Path,
    runs: dict[str, list[TickRecord]],
    diff: object,
    allow_incomplete: bool,
) -> None:
    if rrd is None:
        return
    from pico_replay.log.reader import LogReader
    from pico_replay.replay import known_world
    from pico_replay.rerun_view import write_rrd

    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        world = known_world(reader)
        origin = reader.summary().start_ns or 0
    write_rrd(
        rrd,
        vector_map=world.vector_map,
        waypoints=world.waypoints,
        runs=runs,
        diff=diff,
        recording_id=f"pico-{log.stem}",
        time_origin_ns=origin,
    )
    where = ""
    if isinstance(diff, dict) and diff.get("tick") is not None:
        # rerun blueprints cannot place the time cursor; the time panel selects around it.
        where = f" (opens with the ticks around the first divergence, {diff['tick']}, selected)"
    err_console.print(escape(f"wrote {rrd}{where}; open it with: rerun {rrd}"))


@handle_errors
def view(
    log: Annotated[Path, typer.Argument(help="The log to view (.mcap).", show_default=False)],
    out: Annotated[Path, typer.Option("--out", "-o", help="The rerun recording to write (.rrd).")],
    force: Annotated[bool, typer.Option(help="Overwrite an existing output.")] = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Write LOG as a rerun recording to browse frame by frame.

    Map, laser in the estimated pose, trajectories, FSM lanes, commands and link costs; open it
    with `rerun OUT`."""
    from pico_replay.log.reader import LogReader
    from pico_replay.replay import known_world
    from pico_replay.rerun_view import write_rrd

    check_input(log, "log")
    check_outputs({"-o": out}, inputs=[log], force=force)
    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        world = known_world(reader)
        write_rrd(
            out,
            vector_map=world.vector_map,
            waypoints=world.waypoints,
            runs={"run": reader.ticks()},
            recording_id=f"pico-{log.stem}",
            time_origin_ns=reader.summary().start_ns or 0,
        )
        warn_incomplete(log, reader.incomplete_reason)
    typer.echo(str(out))
