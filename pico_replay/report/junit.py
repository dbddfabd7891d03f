"""JUnit XML of one or many diffs, for CI systems that show test results (GitLab, Jenkins, GitHub
reporters).

One ``<testsuite>`` (inside ``<testsuites>``, the layout pytest writes) holds a ``<testcase>`` per
log and channel: ``classname`` is the log's name, ``name`` the channel (ticks, pose, fsm, links,
commands, closed_loop). A regressed channel carries ``<failure message=...>`` with the findings as
its text; when a log's input is unusable every channel carries ``<error>`` (no data never passes);
a closed-loop case without a closed-loop run is ``<skipped>``. A log that was incomplete (compared
anyway, by the user's choice) gives each of its cases a ``<property name="incomplete">`` with the
reason and a ``<system-err>`` line saying so. Built with ``xml.etree``, so the document is always
well-formed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from pico_replay.diff.verdict import DiffResult, Verdict
from pico_replay.report.describe import CHANNEL_TITLES, findings

__all__ = ["junit_xml"]


def _testcase(
    suite: ET.Element, log: str, channel: str, result: DiffResult, lines: list[str]
) -> str:
    """Append one testcase; return its outcome (``passed``, ``failure``, ``error``, ``skipped``)."""
    case = ET.SubElement(suite, "testcase", {"classname": log, "name": channel, "time": "0"})
    if result.incomplete is not None:
        properties = ET.SubElement(case, "properties")
        ET.SubElement(properties, "property", {"name": "incomplete", "value": result.incomplete})
    if result.verdict is Verdict.ERROR:
        error = ET.SubElement(case, "error", {"message": "; ".join(result.errors), "type": "error"})
        error.text = "\n".join(result.errors)
        return "error"
    if channel == "closed_loop" and result.closed_loop is None:
        ET.SubElement(case, "skipped", {"message": "no closed-loop run"})
        return "skipped"
    if channel in result.regressions:
        lines = lines or [f"{channel} regressed"]
        failure = ET.SubElement(case, "failure", {"message": lines[0], "type": "regression"})
        failure.text = "\n".join(lines)
        return "failure"
    return "passed"


def junit_xml(results: Sequence[tuple[str, DiffResult]], suite_name: str = "pico-replay") -> bytes:
    """One JUnit testsuite over ``(log name, result)`` pairs, as UTF-8 XML bytes."""
    root = ET.Element("testsuites")
    suite = ET.SubElement(root, "testsuite", {"name": suite_name})
    counts = {"passed": 0, "failure": 0, "error": 0, "skipped": 0}
    for log, result in results:
        found = findings(result, limit=20)
        for channel in CHANNEL_TITLES:
            counts[_testcase(suite, log, channel, result, found[channel])] += 1
            if result.incomplete is not None:  # (system-err comes last in a testcase)
                err = ET.SubElement(suite[-1], "system-err")
                err.text = f"{log}: from an incomplete log: {result.incomplete}"
    totals = {
        "tests": str(sum(counts.values())),
        "failures": str(counts["failure"]),
        "errors": str(counts["error"]),
        "skipped": str(counts["skipped"]),
        "time": "0",
    }
    for element in (root, suite):
        for key, value in totals.items():
            element.set(key, value)
    ET.indent(root)
    xml: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return xml
