"""pico-replay: simulator, log format, record, replay, diff, golden suite, viewers and the CLI."""

from __future__ import annotations

from pico_stack import __version__

__all__ = ["__version__"]
