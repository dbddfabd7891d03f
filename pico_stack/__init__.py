"""The PICO robot software stack: pure, deterministic components behind the IO boundary.

Nothing in this package performs I/O, reads the wall clock, the environment or a global RNG.
"""

from __future__ import annotations

__all__ = ["__version__"]

__version__ = "0.1.0"
