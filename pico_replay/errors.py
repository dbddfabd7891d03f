"""Errors of the tool side; all derive from :class:`pico_stack.errors.PicoError`."""

from __future__ import annotations

from pico_stack.errors import PicoError

__all__ = ["IncompleteLogError", "LogError", "OutputExistsError", "PicoError", "SimError"]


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


class OutputExistsError(PicoError):
    """An output file exists and ``--force`` was not given."""
