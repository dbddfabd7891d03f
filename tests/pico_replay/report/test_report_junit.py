"""JUnit XML: one testsuite, a testcase per log and channel, failures and errors counted."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable

from pico_replay.diff import diff_runs
from pico_replay.report.junit import junit_xml
from pico_replay.run.records import Outcome, TickRecord
from pico_stack.frames import Command

MakeRun = Callable[..., list[TickRecord]]
CHANNELS = ["ticks", "pose", "fsm", "links", "commands", "closed_loop"]


def _parse(data: bytes) -> ET.Element:
    assert data.startswith(b"<?xml")
    return ET.fromstring(data)


def test_passing_log(run: MakeRun) -> None:
    records = run(5)
    root = _parse(junit_xml([("escape_01", diff_runs(records, records))]))
    suites = root.findall("testsuite")
    assert len(suites) == 1
    suite = suites[0]
    cases = suite.findall("testcase")
    assert [c.get("name") for c in cases] == CHANNELS
    assert {c.get("classname") for c in cases} == {"escape_01"}
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("6", "0", "0")
    assert suite.get("skipped") == "1"
    closed = cases[-1]
    assert closed.find("skipped") is not None


def test_regressions_are_failures_with_messages(run: MakeRun) -> None:
    base = run(6)
    cand = run(6, commands=[Command(vx=0.5)] * 3 + [Command(vx=0.1)] * 3)
    result = diff_runs(
        base,
        cand,
        closed_loop=(Outcome(True, None, None, 0, 10.0), Outcome(True, None, None, 2, 10.0)),
    )
    suite = _parse(junit_xml([("escape_02", result)])).find("testsuite")
    assert suite is not None
    assert (suite.get("failures"), suite.get("errors"), suite.get("skipped")) == ("2", "0", "0")
    failed = {
        case.get("name"): case.find("failure")
        for case in suite.findall("testcase")
        if case.find("failure") is not None
    }
    assert set(failed) == {"commands", "closed_loop"}
    commands = failed["commands"]
    assert commands is not None
    assert "tick 3" in (commands.get("message") or "")
    assert "collisions" in (failed["closed_loop"].get("message") or "")  # type: ignore[union-attr]


def test_errors_and_aggregation_over_many_logs(run: MakeRun) -> None:
    records = run(4)
    results = [
        ("good", diff_runs(records, records)),
        ("empty <&> log", diff_runs([], records)),
        ("short", diff_runs(records, records[:2])),
    ]
    root = _parse(junit_xml(results, suite_name="golden"))
    suite = root.find("testsuite")
    assert suite is not None
    assert suite.get("name") == "golden"
    assert suite.get("tests") == str(3 * len(CHANNELS))
    assert suite.get("errors") == str(len(CHANNELS))
    assert suite.get("failures") == "1"
    assert root.get("tests") == suite.get("tests")
    errored = [c for c in suite.findall("testcase") if c.find("error") is not None]
    assert {c.get("classname") for c in errored} == {"empty <&> log"}
    error = errored[0].find("error")
    assert error is not None
    assert "baseline: no ticks" in (error.get("message") or "")
    short = [c for c in suite.findall("testcase") if c.find("failure") is not None]
    assert [(c.get("classname"), c.get("name")) for c in short] == [("short", "ticks")]
