"""The exception root of the project and its user-facing branches.

Every error a user can cause (a bad map, a bad parameter, a corrupt log) is a :class:`PicoError`;
the CLI catches it once and prints it as one line. Messages name the file and the field.
"""

from __future__ import annotations


class PicoError(Exception):
    """Root of all user-facing errors of pico_stack and pico_replay.

    ``exit_code`` is what the CLI exits with: 2 for a usage error (bad option, map or parameter),
    3 for unreadable or incomplete input (subclasses in pico_replay set it).
    """

    exit_code: int = 2


class MapError(PicoError):
    """A map, waypoint graph, cabinet or scenario file is invalid."""


class ParamError(PicoError):
    """A parameter override names an unknown key or has a value of the wrong type."""


class RegistryError(PicoError):
    """A component or stack name cannot be resolved."""
