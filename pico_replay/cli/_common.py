"""What every command shares: the stderr console, one-line errors, exit codes and output checks.

Exit codes (DESIGN.md): 0 ok, 1 regression (a verdict), 2 usage error (a bad option, or an
output that cannot or must not be written), 3 unreadable or incomplete input, 4 a crash of our
own code or of a component. :class:`PicoGroup`, the root command, makes sure of it for every
command: a :class:`PicoError` is its one line and exit code; any other exception is a crash,
one line naming the command and the exception (the traceback with ``pico --debug``), exit 4,
never the 1 of a regression; a usage error of an option is one line, exit 2; Ctrl-C and SIGTERM
end a command with exit 130 and 143 after its clean-up ran; a closed stdout (``pico info LOG |
head -1``) ends it quietly with exit 0.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import FrameType
from typing import Annotated, Any, ParamSpec, TypeVar

import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperCommand, TyperGroup

from pico_stack.errors import PicoError

P = ParamSpec("P")
R = TypeVar("R")

#: Diagnostics and progress go to stderr; results go to stdout (:func:`out_console`).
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


class _OutConsole(Console):
    """A stdout console whose closed pipe is a ``BrokenPipeError`` for :class:`PicoGroup` to
    end quietly with exit code 0, rather than rich's own ``SystemExit(1)``, the code of a
    regression."""

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise BrokenPipeError


def out_console() -> Console:
    """The console for a command's results on stdout."""
    return _OutConsole(highlight=False, soft_wrap=True)


#: ``ctx.meta`` key of the global ``--debug`` option.
DEBUG_KEY = "pico_replay.debug"

#: Exit codes of a command ended by a signal: 128 + the signal number, as a shell reports it.
EXIT_SIGINT = 128 + signal.SIGINT
EXIT_SIGTERM = 128 + signal.SIGTERM


def _click_exception() -> type[Exception]:
    """The ``ClickException`` base class of the click that typer uses (typer has vendored click
    since 0.25 and does not export the class): the first base of ``typer.BadParameter`` by that
    name."""
    for cls in typer.BadParameter.__mro__:
        if cls.__name__ == "ClickException":
            return cls
    raise ImportError(
        "typer.BadParameter does not derive from a ClickException"
    )  # pragma: no cover


_CLICK_EXCEPTION = _click_exception()


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM, so a command's clean-up runs as on Ctrl-C."""


def one_line(text: str) -> str:
    """``text`` with its lines joined by ``"; "``: an error is one line on stderr."""
    lines = [line.strip() for line in str(text).strip().splitlines() if line.strip()]
    return "; ".join(lines) or "(no message)"


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``message`` as one line on stderr and return the ``typer.Exit`` to raise."""
    err_console.print(f"[red]error:[/] {escape(one_line(message))}", markup=True, highlight=False)
    return typer.Exit(code=code)


def _debug(ctx: Any) -> bool:
    return bool(ctx is not None and ctx.meta.get(DEBUG_KEY, False))


def crash(err: BaseException, command: str, ctx: Any) -> typer.Exit:
    """Report ``err``, an exception of our own code, as a crash of ``command`` (exit code 4)."""
    if _debug(ctx):
        traceback.print_exception(err, file=sys.stderr)
        hint = ""
    else:
        hint = " (run with --debug for the traceback)"
    return fail(f"{command} crashed: {type(err).__name__}: {one_line(str(err))}{hint}", 4)


def handle_errors(func: Callable[P, R]) -> Callable[P, R]:
    """Turn a :class:`PicoError` raised by a command into one stderr line and its exit code."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return func(*args, **kwargs)
        except PicoError as exc:
            raise fail(str(exc), exc.exit_code) from None

    return wrapper


#: What passes through the crash handlers: exits, click's own errors, signals, a closed stdout.
_NOT_A_CRASH = (typer.Exit, typer.Abort, _CLICK_EXCEPTION, BrokenPipeError)


class PicoCommand(TyperCommand):
    """A command whose exceptions are reported: a :class:`PicoError` as its line and exit code,
    anything else as a crash of this command (exit code 4, the traceback with ``--debug``)."""

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _NOT_A_CRASH:
            raise
        except PicoError as exc:
            raise fail(str(exc), exc.exit_code) from None
        except Exception as exc:
            raise crash(exc, ctx.command_path, ctx) from None


def _quiet_stdout() -> None:
    """After a broken pipe: send what is left for stdout nowhere, so that neither the final
    flush nor the interpreter's shutdown reports the pipe again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass  # no real stdout (a test runner's capture): nothing to silence


def _flush_stdout() -> None:
    if sys.stdout is not None:
        sys.stdout.flush()


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise Terminated


class PicoGroup(TyperGroup):
    """The root command: every way a command can end maps onto the documented exit codes."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        standalone = kwargs.pop("standalone_mode", True)
        kwargs["standalone_mode"] = False  # errors come back here, to be reported as one line
        if not standalone:
            return super().main(*args, **kwargs)
        try:
            code = super().main(*args, **kwargs)
        except _CLICK_EXCEPTION as err:
            if type(err).__name__ == "NoArgsIsHelpError":
                err.show()  # type: ignore[attr-defined]
            else:
                _usage_error(err)
            sys.exit(getattr(err, "exit_code", 2))
        except typer.Abort:
            fail("interrupted", EXIT_SIGINT)
            sys.exit(EXIT_SIGINT)
        sys.exit(code if isinstance(code, int) else 0)

    def invoke(self, ctx: Any) -> Any:
        previous = _set_sigterm(_on_sigterm)
        try:
            try:
                return super().invoke(ctx)
            finally:
                _flush_stdout()
        except BrokenPipeError:
            _quiet_stdout()
            raise typer.Exit(0) from None
        except Terminated:
            raise fail("terminated (SIGTERM)", EXIT_SIGTERM) from None
        except KeyboardInterrupt:
            raise fail("interrupted", EXIT_SIGINT) from None
        except _NOT_A_CRASH:
            raise
        except PicoError as exc:
            raise fail(str(exc), exc.exit_code) from None
        except Exception as exc:
            name = ctx.command_path + (
                f" {ctx.invoked_subcommand}" if ctx.invoked_subcommand else ""
            )
            raise crash(exc, name, ctx) from None
        finally:
            _set_sigterm(previous)


def _set_sigterm(handler: Any) -> Any:
    """Install ``handler`` for SIGTERM; returns the previous one (``None`` off the main thread)."""
    if handler is None:
        return None
    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (a test runner's worker): leave signals alone
        return None


def _usage_error(err: Exception) -> None:
    """A click usage error as one line: the message and where to find help."""
    ctx = getattr(err, "ctx", None)
    message = err.format_message() if hasattr(err, "format_message") else str(err)
    where = f"{ctx.command_path}: " if ctx is not None else ""
    helps = f" (see {ctx.command_path} --help)" if ctx is not None else ""
    fail(f"{where}{message}{helps}", getattr(err, "exit_code", 2))


def key_values(items: list[str] | None, option: str) -> tuple[tuple[str, str], ...]:
    """Parse repeated ``KEY=VALUE`` options (``--set``, ``--component``) in the order given."""
    out: list[tuple[str, str]] = []
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise fail(f"{option} {item!r}: expected KEY=VALUE", 2)
        out.append((key.strip(), value.strip()))
    return tuple(out)


# -- inputs and outputs -------------------------------------------------------------------------


def check_input(path: Path, what: str = "file") -> None:
    """Exit 3 with one line unless ``path`` is a readable file (``what`` names it)."""
    if not path.exists():
        raise fail(f"{path}: no such file", 3)
    if path.is_dir():
        raise fail(f"{path}: is a folder, not a {what}", 3)
    try:
        with path.open("rb"):
            pass
    except OSError as err:
        raise fail(f"{path}: cannot read: {err.strerror or err}", 3) from None


def _same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` name one file: the same resolved path, or (both existing) the
    same inode, so a hard link or a symbolic link is caught too."""
    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(
    outputs: Mapping[str, Path | None],
    *,
    inputs: Iterable[Path] = (),
    force: bool = False,
    logs: Iterable[str] = (),
) -> None:
    """Refuse, before any work is done, outputs that cannot or must not be written (exit 2).

    ``outputs`` maps each option (``"-o"``, ``"--junit"``) to its path, if given; ``logs`` names
    the options whose output is a log written through ``<name>.part``. Always refused, ``force``
    or not: an output that is one of ``inputs`` (or whose ``.part`` is), two outputs on one
    path, an output that is a folder, whose folder does not exist, is not a folder or is not
    writable. Refused without ``force``: an output that exists already."""
    from pico_replay.log.writer import part_path

    given = [(option, path) for option, path in outputs.items() if path is not None]
    sources = [p for p in inputs if p is not None]
    log_options = set(logs)
    for i, (option, path) in enumerate(given):
        written = [path, part_path(path)] if option in log_options else [path]
        for target in written:
            for source in sources:
                if _same_file(target, source):
                    raise fail(
                        f"{option} {path}: is also an input of this command ({source}); an "
                        "output never replaces an input, not even with --force",
                        2,
                    )
        for other_option, other in given[:i]:
            if _same_file(path, other):
                raise fail(f"{other_option} and {option} both name {path}: give each its own", 2)
        _check_target(option, path, force)


def _check_target(option: str, path: Path, force: bool) -> None:
    folder = path.parent
    if path.is_dir():
        raise fail(f"{option} {path}: is a folder; name a file in it", 2)
    if not folder.exists():
        raise fail(f"{option} {path}: no such folder {folder}", 2)
    if not folder.is_dir():
        raise fail(f"{option} {path}: {folder} is not a folder", 2)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise fail(f"{option} {path}: cannot write into {folder} (read-only)", 2)
    if path.exists() and not force:
        raise fail(f"{path}: exists already (use --force to overwrite)", 2)
