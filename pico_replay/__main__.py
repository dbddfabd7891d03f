"""``python -m pico_replay`` runs the ``pico`` command line (used for a revision's subprocess)."""

from __future__ import annotations

from pico_replay.cli import app

if __name__ == "__main__":
    app(prog_name="pico")
