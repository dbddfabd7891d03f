"""Drivers that advance a run tick by tick: the lockstep simulator loop and replay."""

from __future__ import annotations

from pico_replay.run.records import EventKind, Outcome, SimEvent, Stack, TickRecord

__all__ = ["EventKind", "Outcome", "SimEvent", "Stack", "TickRecord"]
