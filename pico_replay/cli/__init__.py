"""The ``pico`` command line. Commands are thin: parse, call one library function, render.

Heavy imports (cv2, rerun, mcap) happen inside the commands so ``pico --help`` stays instant.
Every command is a :class:`~pico_replay.cli._common.PicoCommand` under the
:class:`~pico_replay.cli._common.PicoGroup` root, which map every way a command ends onto the
exit codes 0/1/2/3/4 (see :mod:`pico_replay.cli._common`).
"""

from __future__ import annotations

import typer

from pico_replay import __version__
from pico_replay.cli._common import DEBUG_KEY, PicoCommand, PicoGroup

app = typer.Typer(
    cls=PicoGroup,
    name="pico",
    help="Record, replay, diff and regression-test runs of the PICO robot stack.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"pico-replay {__version__}")
        raise typer.Exit


@app.callback()
def main(
    ctx: typer.Context,
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
    debug: bool = typer.Option(
        False, "--debug", help="On a crash (exit code 4), print the traceback as well."
    ),
) -> None:
    """Record, replay, diff and regression-test runs of the PICO robot stack."""
    ctx.meta[DEBUG_KEY] = debug
    _check_dependencies()


def _check_dependencies() -> None:
    """One line and exit 2 when a dependency is outside the tested range (see
    :mod:`pico_replay.compat`); a warning only with PICO_ALLOW_UNTESTED=1."""
    import os

    from pico_replay.cli._common import err_console, fail
    from pico_replay.compat import ALLOW_UNTESTED_ENV, outside_range

    problems = outside_range()
    if not problems:
        return
    if os.environ.get(ALLOW_UNTESTED_ENV, "") not in ("", "0"):
        for line in problems:
            err_console.print(f"warning: {line}; going on ({ALLOW_UNTESTED_ENV} is set)")
        return
    for line in problems[:-1]:
        fail(line)
    raise fail(
        f"{problems[-1]}; install the tested versions (pip install -c constraints.txt ...) "
        f"or set {ALLOW_UNTESTED_ENV}=1 to try anyway"
    )


from pico_replay.cli import maps as _maps  # noqa: E402 - registered after the app exists

app.add_typer(_maps.app, name="map")

from pico_replay.cli import log_cmds as _log_cmds  # noqa: E402 - registered after the app exists

app.command("record", cls=PicoCommand)(_log_cmds.record)
app.command("info", cls=PicoCommand)(_log_cmds.info)
app.command("import", cls=PicoCommand)(_log_cmds.import_command)

from pico_replay.cli import replay_cmds as _replay_cmds  # noqa: E402 - registered after the app

app.command("replay", cls=PicoCommand)(_replay_cmds.replay)
app.command("view", cls=PicoCommand)(_replay_cmds.view)

from pico_replay.cli import demo_cmd as _demo_cmd  # noqa: E402 - registered after the app

app.command("demo", cls=PicoCommand)(_demo_cmd.demo)

from pico_replay.cli import golden_cmds as _golden_cmds  # noqa: E402 - registered after the app

app.add_typer(_golden_cmds.app, name="golden")

from pico_replay.cli import plot_cmd as _plot_cmd  # noqa: E402 - registered after the app

app.command("plot", cls=PicoCommand)(_plot_cmd.plot)

from pico_replay.cli import profile_cmd as _profile_cmd  # noqa: E402 - registered after the app

app.command("profile", cls=PicoCommand)(_profile_cmd.profile)
