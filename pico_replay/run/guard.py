"""A stack whose crashes name themselves: what a step raises becomes one error naming the tick.

A wrapper around the driver's stack (STYLE.md: cross-cutting work wraps, it does not intrude).
Components built with ``build_stack(..., guard=True)`` raise a
:class:`~pico_stack.errors.ComponentError` naming their kind; :class:`GuardedStack` adds the
tick the stack was stepping, and names the stack itself when the exception came from its own
code. The CLI turns the error into one line and exit code 4 ("component perception raised at
tick 57: ...").

The ``pico_stack`` of an older git revision (``pico replay --rev``, run in a subprocess with this
tool) may have neither ``ComponentError`` nor ``guard``: both are looked up, not imported, so
such a revision still runs; its crashes then name the stack rather than the component.
"""

from __future__ import annotations

import inspect
from typing import Any

from pico_replay.errors import CrashError
from pico_replay.run.records import Stack
from pico_stack import errors as stack_errors
from pico_stack.frames import Command, Tick, Trace
from pico_stack.stacks import StackSpec, build_stack

__all__ = ["GuardedStack", "build_guarded"]

#: The component error of the pico_stack imported (an empty tuple matches no exception).
_COMPONENT_ERROR: Any = getattr(stack_errors, "ComponentError", ())


class GuardedStack:
    """``stack`` with every exception of :meth:`step` raised as an error (exit code 4) that
    names the component (or ``what``, the stack) and the tick's index."""

    __slots__ = ("inner", "what")

    def __init__(self, stack: Stack, what: str) -> None:
        self.inner = stack
        self.what = what

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        try:
            return self.inner.step(tick)
        except _COMPONENT_ERROR as err:
            raise err.at_tick(tick.index) from err.error
        except Exception as err:
            raise CrashError(
                f"{self.what} raised at tick {tick.index}: {type(err).__name__}: {err}"
            ) from err


def build_guarded(spec: StackSpec, **world: Any) -> GuardedStack:
    """``build_stack(spec, **world)`` with guarded components, in a :class:`GuardedStack`."""
    if "guard" in inspect.signature(build_stack).parameters:
        world["guard"] = True
    return GuardedStack(build_stack(spec, **world), f"stack {spec.stack!r}")
