"""Errors of the tool side; all derive from :class:`pico_stack.errors.PicoError`."""

from __future__ import annotations

from pico_stack.errors import PicoError

__all__ = ["BagTopicError", "LogError", "OutputExistsError", "PicoError", "SimError"]


class SimError(PicoError):
    """A scenario cannot be simulated as given (e.g. the start pose is inside a wall)."""


class LogError(PicoError):
    """A log is unreadable, truncated, or misses a required topic or attachment."""

    exit_code = 3


class OutputExistsError(PicoError):
    """An output file exists and ``--force`` was not given."""


class BagTopicError(PicoError):
    """An import's topic options do not fit the bag: a named topic is missing or of the wrong
    type, or several topics could serve one role (a usage error: exit 2)."""
