"""Reports of a diff: the terminal summary, the JSON document of DESIGN.md and JUnit XML."""

from __future__ import annotations

from pico_replay.report.describe import findings
from pico_replay.report.json_report import dumps, outcome_json, to_json
from pico_replay.report.junit import junit_xml
from pico_replay.report.terminal import print_summary

__all__ = ["dumps", "findings", "junit_xml", "outcome_json", "print_summary", "to_json"]
