"""Diff and report tests share the run builder of diff_support."""

from __future__ import annotations

from tests.pico_replay.diff_support import run

__all__ = ["run"]
