"""``pico golden``: check, update, add and measure the coverage of a suite of golden logs.

Exit codes (DESIGN.md): 0 every log passes (or the operation succeeded), 1 a log regressed,
2 usage error (bad option, refused update or output), 3 a log is unreadable or cannot be checked
(no provenance, a stack spec the working tree does not know, an import path the log names
without ``--trust-log``), 4 the stack of a log crashed.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from pico_replay.cli._common import (
    AllowIncomplete,
    PicoCommand,
    check_outputs,
    err_console,
    fail,
    handle_errors,
    key_values,
    one_line,
    warn_incomplete,
)
from pico_replay.files import atomic_write
from pico_stack.errors import PicoError

if TYPE_CHECKING:
    from pico_replay.golden.update import UpdatePlan
    from pico_replay.run.records import Outcome

__all__ = ["app"]

app = typer.Typer(
    help="Golden-log regression suite: check, update, add, coverage.",
    no_args_is_help=True,
)

DEFAULT_DIR = Path("fixtures")

SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a parameter on top of each log's recorded spec: perception."
        "min_line_length=50 (repeatable).",
    ),
]


TrustLogOption = Annotated[
    bool,
    typer.Option(
        "--trust-log",
        help="Let the logs' stack specs name import paths (module:attr) and run them. A log is "
        "data: without this only built-in and registered names are resolved.",
    ),
]


def _params(items: list[str] | None) -> tuple[tuple[str, str], ...]:
    """Parse and validate ``--set`` overrides against the working tree's parameter tree."""
    from pico_stack.params import Params, apply_overrides

    out = key_values(items, "--set")
    apply_overrides(Params(), dict(out))  # a bad key or value is a usage error, before any run
    return out


@app.command("check", cls=PicoCommand)
@handle_errors
def check(
    directory: Annotated[
        list[Path] | None,
        typer.Argument(help="Folders of golden logs, or log files (default: fixtures/)."),
    ] = None,
    set_: SetOption = None,
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=1, help="Worker processes.")] = 1,
    ray: Annotated[
        str | None,
        typer.Option(
            "--ray",
            metavar="ADDRESS",
            help="Run the checks as Ray tasks on the cluster at ADDRESS ('local' starts one; "
            "needs the extra 'ray').",
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object on stdout.")
    ] = False,
    junit: Annotated[Path | None, typer.Option(help="Write a JUnit XML report here.")] = None,
    force: Annotated[bool, typer.Option(help="Overwrite an existing JUnit report.")] = False,
    trust_log: TrustLogOption = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Replay every golden log through the working tree's stack (open loop, the log's own
    recorded spec) and diff it against its recorded outputs under its tolerance file.

    Exit codes: 0 all pass, 1 any regression, 2 usage error, 3 any log unreadable or unknown,
    4 the stack of a log crashed.
    """
    from pico_replay.golden.check import LogResult
    from pico_replay.golden.runners import run_checks
    from pico_replay.golden.suite import discover, working_revision
    from pico_replay.report import junit_xml

    if ray is not None and jobs != 1:
        raise fail("--ray and --jobs exclude each other (Ray decides the parallelism)", 2)
    if ray is not None:
        try:
            import ray as _ray  # noqa: F401
        except ImportError:
            raise fail(
                "--ray needs Ray, which is not installed: pip install 'pico-replay[ray]'", 2
            ) from None
    from pico_replay.diff import find_tolerance_file

    params = _params(set_)
    logs = discover(list(directory or [DEFAULT_DIR]))
    tolerance_files = {t for t in map(find_tolerance_file, logs) if t is not None}
    check_outputs({"--junit": junit}, inputs=[*logs, *sorted(tolerance_files)], force=force)
    working = working_revision()

    def out(line: str) -> None:
        if as_json:
            err_console.print(escape(line))
        else:
            typer.echo(line)

    def show(result: LogResult) -> None:
        for line in [result.headline(), *result.divergence_lines()]:
            out(line)
        note = result.provenance_note(working)
        if note is not None:
            err_console.print(escape(note))
        warn_incomplete(result.path, result.incomplete)

    started = time.perf_counter()
    suite = run_checks(
        logs,
        params,
        jobs=jobs,
        ray_address=ray,
        working=working,
        on_result=show,
        trust_log=trust_log,
        allow_incomplete=allow_incomplete,
    )
    wall = time.perf_counter() - started
    if as_json:
        typer.echo(json.dumps(suite.to_json(), indent=2, allow_nan=False))
    else:
        typer.echo(suite.summary_line())
    err_console.print(
        escape(
            f"checked {len(logs)} logs in {wall:.2f} s against the working tree at "
            f"{working.label()}"
            + (f" with {' '.join('--set ' + k + '=' + v for k, v in params)}" if params else "")
        )
    )
    if junit is not None:
        data = junit_xml([(r.path.stem, r.diff) for r in suite.results], suite_name="pico-golden")
        atomic_write(junit, data)
    raise typer.Exit(suite.exit_code)


def _outcome(outcome: Outcome | None) -> str:
    if outcome is None:
        return "no outcome"
    if outcome.escaped is not None:
        head = "escaped" if outcome.escaped else "not escaped"
    elif outcome.mission_complete is not None:
        head = "complete" if outcome.mission_complete else "incomplete"
    else:
        head = "ended"
    return f"{head} at {outcome.time_s:.2f} s, {outcome.collisions} collisions"


def _describe(plan: UpdatePlan) -> list[str]:
    name = plan.log.name
    if not plan.changed:
        if plan.incomplete is not None:
            return [
                f"incomplete {name}: {plan.incomplete}; the working tree reproduces the "
                f"{plan.ticks_before} ticks it holds exactly (left as it is)"
            ]
        return [f"unchanged {name}: the working tree reproduces its references exactly"]
    lines = [f"update {name} ({'re-simulate' if plan.mode == 'closed-loop' else 're-replay'}):"]
    if plan.incomplete is not None:
        lines.append(f"  from an incomplete log: {plan.incomplete} (the new log says so)")
    if plan.first_change is not None:
        tick, where = plan.first_change
        lines.append(f"  references change from tick {tick} ({where})")
    if plan.ticks_before != plan.ticks_after:
        lines.append(f"  ticks {plan.ticks_before} -> {plan.ticks_after}")
    verdict = plan.diff.verdict.value
    first = plan.diff.first_divergence
    lines.append(
        f"  check of the old references: {verdict}"
        + (f", first divergence at tick {first.tick} in {first.channel}" if first else "")
        + "; after the update: pass"
    )
    lines.append(f"  outcome: {_outcome(plan.old_outcome)} -> {_outcome(plan.new_outcome)}")
    lines.append(f"  commit: {plan.old.revision.label()} -> {plan.new.revision.label()}")
    if plan.old.stack != plan.new.stack:
        old, new = plan.old.stack.get("params", {}), plan.new.stack.get("params", {})
        lines.append(
            f"  spec: {plan.old.stack} -> {plan.new.stack}"
            if old == new
            else f"  spec params: {old} -> {new}"
        )
    return lines


@app.command("update", cls=PicoCommand)
@handle_errors
def update(
    logs: Annotated[
        list[Path] | None,
        typer.Argument(help="Golden logs or folders to update (default: fixtures/)."),
    ] = None,
    resimulate: Annotated[
        bool,
        typer.Option(
            "--resimulate",
            help="Re-run the attached scenario closed loop (same seed, spec, duration): new "
            "inputs and outcome. Default: re-replay the recorded inputs open loop, new outputs.",
        ),
    ] = False,
    set_: SetOption = None,
    yes: Annotated[
        bool, typer.Option("--yes", "-y", help="Replace without asking (needed off a terminal).")
    ] = False,
    trust_log: TrustLogOption = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Re-record golden references deliberately with the working tree's stack: stage each new
    log, show what changes, then replace the changed ones atomically after confirmation.

    By default the recorded inputs stay and the outputs become the working tree's (openpilot's
    references are replay outputs on fixed inputs); --resimulate re-records from the scenario.
    Logs the working tree reproduces exactly are left as they are.
    """
    from pico_replay.golden.add import set_readme_row
    from pico_replay.golden.suite import discover
    from pico_replay.golden.update import apply_update, discard_update, stage_update

    params = _params(set_)
    targets = discover(list(logs or [DEFAULT_DIR]))
    plans: list[UpdatePlan] = []
    failed = 0  # the exit code of the worst failure: 3 a log that cannot be updated, 4 a crash
    try:
        for log in targets:
            try:
                plan = stage_update(
                    log,
                    resimulate=resimulate,
                    params=params,
                    trust_log=trust_log,
                    allow_incomplete=allow_incomplete,
                )
            except Exception as err:
                code = err.exit_code if isinstance(err, PicoError) else 4
                crashed = "" if isinstance(err, PicoError) else f"crashed: {type(err).__name__}: "
                err_console.print(
                    f"[red]error:[/] {escape(log.name)}: {crashed}{escape(one_line(str(err)))}",
                    markup=True,
                )
                failed = max(failed, 3 if code in (1, 2) else code)
                continue
            plans.append(plan)
            for line in _describe(plan):
                typer.echo(line)
        changed = [p for p in plans if p.changed]
        if not changed:
            typer.echo("nothing to update")
        elif not yes and not sys.stdin.isatty():
            raise fail(
                f"refusing to replace {len(changed)} golden logs without --yes "
                "(stdin is not a terminal)",
                2,
            )
        elif yes or typer.confirm(f"replace {len(changed)} golden logs?", default=False):
            for plan in changed:
                apply_update(plan)
                readme = plan.log.parent / "README.md"
                if readme.is_file() and f"| `{plan.log.name}` |" in readme.read_text("utf-8"):
                    set_readme_row(readme, plan.log)
                typer.echo(f"replaced {plan.log}")
        else:
            typer.echo("nothing replaced")
    finally:
        for plan in plans:
            discard_update(plan)
    raise typer.Exit(failed)


@app.command("add", cls=PicoCommand)
@handle_errors
def add(
    scenario: Annotated[
        Path,
        typer.Argument(
            help="Scenario JSON to record, or a bundled scenario's name (pico map list).",
            show_default=False,
        ),
    ],
    directory: Annotated[Path, typer.Argument(help="The suite's folder.")] = DEFAULT_DIR,
    duration: Annotated[
        float | None, typer.Option(help="Stop after this many simulated seconds (> 0).")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Root seed (default: the scenario's).")] = None,
    stack: Annotated[
        str | None, typer.Option(help="Stack name or module:attr (default: the mission's).")
    ] = None,
    set_: SetOption = None,
    name: Annotated[
        str | None, typer.Option(help="File stem of the log (default: the scenario's name).")
    ] = None,
    force: Annotated[bool, typer.Option(help="Re-record an existing golden log.")] = False,
) -> None:
    """Record SCENARIO as a new golden log.

    Closed loop with the working tree's stack, into DIRECTORY, with a default tolerance file
    NAME.toml and its line in DIRECTORY/README.md."""
    from pico_replay.golden.add import add_golden
    from pico_replay.record import check_duration

    check_duration(duration)
    result = add_golden(
        scenario,
        directory,
        name=name,
        duration_s=duration,
        seed=seed,
        params=_params(set_),
        force=force,
        stack=stack,
    )
    size_kb = result.log.stat().st_size / 1024
    typer.echo(f"added {result.log} ({result.ticks} ticks, {size_kb:.0f} KiB): {result.covers}")
    err_console.print(escape(f"tolerances {result.tolerances}; README line in {result.readme}"))


@app.command("coverage", cls=PicoCommand)
@handle_errors
def coverage(
    directory: Annotated[
        list[Path] | None,
        typer.Argument(help="Folders of golden logs, or log files (default: fixtures/)."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object on stdout.")
    ] = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """What the golden logs exercise: FSM states, transitions and planner links.

    Also lists the known states and transitions that no log reaches."""
    from pico_replay.golden.coverage import suite_coverage
    from pico_replay.golden.suite import discover

    report = suite_coverage(
        discover(list(directory or [DEFAULT_DIR])), allow_incomplete=allow_incomplete
    )
    for name, reason in report.incomplete.items():
        warn_incomplete(name, reason)
    if as_json:
        typer.echo(json.dumps(report.to_json(), indent=2))
        return
    typer.echo(f"{len(report.logs)} golden logs")
    for m in report.machines:
        typer.echo(f"FSM {m.machine}:")
        for state, ticks in m.state_ticks.items():
            typer.echo(f"  state {state:<14} {ticks:>7} ticks" + ("" if ticks else "  NOT COVERED"))
        for (src, dst, event), count in m.transitions.items():
            typer.echo(f"  {m.machine}/{src}→{dst} ({event or 'no event'}) ×{count}")
        if m.uncovered_transitions is None:
            typer.echo("  (machine unknown to pico_stack: no list of what is not covered)")
        else:
            for src, event, dst in m.uncovered_transitions:
                typer.echo(f"  NOT COVERED {m.machine}/{src}→{dst} ({event})")
        for src, dst, event in m.unexpected_transitions:
            typer.echo(f"  NOT IN THE TABLE {m.machine}/{src}→{dst} ({event or 'no event'})")
    if not report.logs_with_links:
        typer.echo("planner links: no log records link costs (the escape stack has no planner)")
        return
    typer.echo(f"planner links in {len(report.logs_with_links)} logs:")
    typer.echo(f"  edges whose cost changed: {len(report.cost_changed_edges)}")
    typer.echo(f"  edges on a planned path: {len(report.path_edges)} of {len(report.known_edges)}")
    if report.uncovered_edges:
        shown = ", ".join(f"{i}-{j}" for i, j in report.uncovered_edges[:40])
        more = len(report.uncovered_edges) - 40
        typer.echo(f"  NOT ON ANY PATH: {shown}" + (f" … (+{more})" if more > 0 else ""))
