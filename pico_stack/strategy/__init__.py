"""Strategy: the monitor's guards and the finite state machines that choose what control does."""

from __future__ import annotations

from pico_stack.strategy.escape import (
    PRIORITY,
    TRANSITIONS,
    EscapeEvent,
    EscapeMemory,
    EscapeMonitor,
    EscapeState,
    EscapeStrategy,
    Guards,
    transition,
)

__all__ = [
    "PRIORITY",
    "TRANSITIONS",
    "EscapeEvent",
    "EscapeMemory",
    "EscapeMonitor",
    "EscapeState",
    "EscapeStrategy",
    "Guards",
    "transition",
]
