"""``pico plot``: the local world of one tick of a log, as a PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from pico_replay.cli._common import (
    AllowIncomplete,
    check_input,
    check_outputs,
    handle_errors,
    key_values,
    warn_incomplete,
)


@handle_errors
def plot(
    log: Annotated[Path, typer.Argument(help="The log (.mcap).", show_default=False)],
    tick: Annotated[int, typer.Option(min=0, help="The tick to draw.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The PNG to write.")],
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Perception parameter override key=value (repeatable)."),
    ] = None,
    size: Annotated[int, typer.Option(min=100, max=4000, help="Image side in pixels.")] = 600,
    stack: Annotated[
        str | None,
        typer.Option(
            help="Stack whose perception to draw with, for a log that records none (an imported "
            "robot log): a registered name or module:attr."
        ),
    ] = None,
    force: Annotated[bool, typer.Option(help="Overwrite an existing image.")] = False,
    trust_log: Annotated[
        bool,
        typer.Option(
            "--trust-log", help="Let the log's stack spec name an import path and run it."
        ),
    ] = False,
    allow_incomplete: AllowIncomplete = False,
) -> None:
    """Draw the local world of one tick as a PNG (plotLocalWorld).

    The scan, the walls and exit walls perception found, convex and concave corners, gaps with
    their set-points, the control target of that tick and PICO's safe space, robot-centred
    (robot facing up)."""
    from pico_replay.files import atomic_write
    from pico_replay.local_plot import local_world_image

    check_input(log, "log")
    check_outputs({"-o": out}, inputs=[log], force=force)
    image = local_world_image(
        log,
        tick,
        params=key_values(set_, "--set"),
        size_px=size,
        stack=stack,
        trust_log=trust_log,
        allow_incomplete=allow_incomplete,
    )
    warn_incomplete(log, image.incomplete)
    atomic_write(out, image.png)
    typer.echo(str(out))
