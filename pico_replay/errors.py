"""Errors of the tool side; all derive from :class:`pico_stack.errors.PicoError`."""

from __future__ import annotations

from pico_stack.errors import PicoError

__all__ = [
    "BagTopicError",
    "CrashError",
    "IncompleteLogError",
    "LogError",
    "LogWriteError",
    "OutputError",
    "OutputExistsError",
    "PicoError",
    "SimError",
]


class SimError(PicoError):
    """A scenario cannot be simulated as given (e.g. the start pose is inside a wall)."""


class LogError(PicoError):
    """A log is unreadable, truncated, or misses a required topic or attachment."""

    exit_code = 3


class IncompleteLogError(LogError):
    """A log holds less than its whole run: cut short, a killed recording's ``.part``, a summary
    that fails its checks, a missing tick, or a log written from such a log. The message is one
    line, ``LOG: incomplete: <reason>``; commands go on only with ``--allow-incomplete``."""

    exit_code = 3


class OutputError(PicoError):
    """An output cannot be written: its folder is missing or read-only, it is a folder, it is
    also an input of the command, two outputs share it, another process is writing it, or the
    disk is full. A usage error (exit code 2): nothing was written."""


class OutputExistsError(OutputError):
    """An output file exists and ``--force`` was not given."""


class BagTopicError(PicoError):
    """An import's topic options do not fit the bag: a named topic is missing or of the wrong
    type, or several topics could serve one role (a usage error: exit 2)."""


class LogWriteError(OutputError, LogError):
    """Writing a log failed (a full disk, its writer process died); its ``.part`` is removed.
    An :class:`OutputError` (exit code 2) and, for callers that handle a log's errors, a
    :class:`LogError`."""

    exit_code = 2


class CrashError(PicoError):
    """The stack under test raised while it stepped (exit code 4, never a verdict)."""

    exit_code = 4
