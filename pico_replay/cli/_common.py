"""What every command shares: the stderr console, one-line errors and exit codes."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, ParamSpec, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from pico_stack.errors import PicoError

P = ParamSpec("P")
R = TypeVar("R")

#: Diagnostics and progress go to stderr; results go to stdout.
err_console = Console(stderr=True, highlight=False, soft_wrap=True)

#: ``--allow-incomplete`` of every command that reads a log: without it an incomplete log (cut
#: short, a killed recording's .part, a missing tick) is an error, exit code 3.
AllowIncomplete = Annotated[
    bool,
    typer.Option(
        "--allow-incomplete",
        help="Go on with an incomplete log (cut short, a killed recording's .part, a missing "
        "tick); the outputs then say they come from one.",
    ),
]


def warn_incomplete(log: Path | str, reason: str | None) -> None:
    """The stderr line of an output made from an incomplete log (nothing if ``reason`` is None)."""
    if reason is not None:
        err_console.print(
            f"[yellow]warning:[/] {escape(str(log))}: incomplete: {escape(reason)}; "
            "what follows covers only what it holds",
            markup=True,
            highlight=False,
        )


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``message`` as one line on stderr and return the ``typer.Exit`` to raise."""
    err_console.print(f"[red]error:[/] {escape(message)}", markup=True, highlight=False)
    return typer.Exit(code=code)


def handle_errors(func: Callable[P, R]) -> Callable[P, R]:
    """Turn a :class:`PicoError` raised by a command into one stderr line and its exit code."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return func(*args, **kwargs)
        except PicoError as exc:
            raise fail(str(exc), exc.exit_code) from None

    return wrapper


def key_values(items: list[str] | None, option: str) -> tuple[tuple[str, str], ...]:
    """Parse repeated ``KEY=VALUE`` options (``--set``, ``--component``) in the order given."""
    out: list[tuple[str, str]] = []
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise fail(f"{option} {item!r}: expected KEY=VALUE", 2)
        out.append((key.strip(), value.strip()))
    return tuple(out)


def check_output(path: Path, force: bool) -> None:
    """Refuse to overwrite ``path`` unless ``force``."""
    if path.exists() and not force:
        raise fail(f"{path}: exists already (use --force to overwrite)", 2)
