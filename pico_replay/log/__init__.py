"""The pico log: one self-contained ROS 2 MCAP file per run (DESIGN.md, "The log").

``schema`` names the topics and types (our ``pico_msgs`` are ``.msg`` files next to it),
``codec`` turns run records into CDR messages and back, ``writer`` / ``reader`` write and read
logs (crash-safe, streaming), ``importer`` turns ROS bags into logs and ``info`` summarizes one.
"""

from __future__ import annotations

from pico_replay.log.metadata import Mission, RunMetadata, Source
from pico_replay.log.reader import LogReader, LogSummary, Timeline
from pico_replay.log.writer import Compression, LogWriter

__all__ = [
    "Compression",
    "LogReader",
    "LogSummary",
    "LogWriter",
    "Mission",
    "RunMetadata",
    "Source",
    "Timeline",
]
