"""The exception root of the project and its user-facing branches.

Every error a user can cause (a bad map, a bad parameter, a corrupt log) is a :class:`PicoError`;
the CLI catches it once and prints it as one line. Messages name the file and the field.
"""

from __future__ import annotations


class PicoError(Exception):
    """Root of all user-facing errors of pico_stack and pico_replay.

    ``exit_code`` is what the CLI exits with: 2 for a usage error (bad option, map or parameter),
    3 for unreadable or incomplete input (subclasses in pico_replay set it), 4 for a crash of a
    component (:class:`ComponentError`).
    """

    exit_code: int = 2


class MapError(PicoError):
    """A map, waypoint graph, cabinet or scenario file is invalid."""


class ParamError(PicoError):
    """A parameter override names an unknown key or has a value of the wrong type."""


class RegistryError(PicoError):
    """A component or stack name cannot be resolved."""


class ComponentError(PicoError):
    """A component or a stack raised while it was built or stepped: the code under test crashed.

    ``what`` names it (``"component perception"``, ``"stack 'escape'"``), ``error`` is what it
    raised, ``tick`` the index of the tick it was stepping when a driver knows it (see
    :meth:`at_tick`) and ``building`` whether it raised while it was being built. Exit code 4,
    never the 1 of a regression: a crash is not a verdict.
    """

    exit_code = 4

    def __init__(
        self, what: str, error: BaseException, *, tick: int | None = None, building: bool = False
    ) -> None:
        self.what = what
        self.error = error
        self.tick = tick
        self.building = building
        when = " while it was built" if building else "" if tick is None else f" at tick {tick}"
        super().__init__(f"{what} raised{when}: {type(error).__name__}: {error}")

    def at_tick(self, tick: int) -> ComponentError:
        """The same error, placed at ``tick`` (a driver knows the tick, a component does not)."""
        return ComponentError(self.what, self.error, tick=tick, building=self.building)
