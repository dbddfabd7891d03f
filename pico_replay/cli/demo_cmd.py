"""``pico demo``: the main job on bundled defaults (see :mod:`pico_replay.demo`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from pico_replay.cli._common import err_console, handle_errors, out_console


@handle_errors
def demo(
    out_dir: Annotated[Path, typer.Argument(help="Folder for the demo's files.")] = Path(
        "pico-demo"
    ),
    force: Annotated[bool, typer.Option(help="Overwrite the files of an earlier demo.")] = False,
) -> None:
    """The main job: the 2020 escape-room failure and its fix, end to end.

    Records the failure (MIN_LINE_LENGTH 50) in the simulator, replays it with the fix (20),
    diffs, re-simulates closed-loop and writes diff.json and diff.rrd."""

    from pico_replay.demo import run_demo
    from pico_replay.report import print_summary

    result = run_demo(out_dir, force=force, say=lambda text: err_console.print(escape(text)))
    console = out_console()
    console.print("\nopen-loop replay of the recorded ticks with the fix:")
    print_summary(result.open_loop, console, name=result.stuck_log.name)
    console.print("\nclosed-loop re-simulation with the fix:")
    print_summary(result.verdict, console, name=result.fixed_log.name)
    console.print(
        f"\nwrote {result.stuck_log}, {result.fixed_log}, {result.diff_json} and {result.rrd}"
        f"\nopen the recording with: rerun {result.rrd}",
        markup=False,
    )
