"""pytest plugin: ``pytest --pico-golden DIR`` adds one test item per golden log of ``DIR``.

Registered as the ``pytest11`` entry point ``pico_golden``, so a course repository that installs
pico-replay gets per-log pass/fail in its normal test run, next to its own tests: an item passes
when ``pico golden check`` would pass the log, fails on a regression with the one-line result and
the first divergence as its text, and fails on an error (unreadable log, unknown stack spec,
missing provenance) with the reason. Items are named ``golden::<log name>`` and take ``-k``.
An incomplete log (cut short, a missing tick) fails too, unless ``--pico-golden-allow-incomplete``:
then its item is judged on what the log holds, carries a user property ``incomplete`` (the
reason, in pytest's JUnit XML) and is listed at the end of the run.

Nothing heavy is imported until a golden item runs, so the plugin costs nothing to a test run
that does not use it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

_INCOMPLETE = pytest.StashKey[list[tuple[str, str]]]()

if TYPE_CHECKING:
    from _pytest._code.code import ExceptionInfo, TerminalRepr

__all__ = ["GoldenItem", "GoldenLogError", "GoldenSuite"]


class GoldenLogError(Exception):
    """A golden log that regressed or could not be checked; the message is the report."""


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("pico-golden", "golden-log regression suite of pico-replay")
    group.addoption(
        "--pico-golden",
        action="append",
        default=[],
        metavar="DIR",
        help="Add one test per golden log (*.mcap) in DIR (repeatable).",
    )
    group.addoption(
        "--pico-golden-allow-incomplete",
        action="store_true",
        default=False,
        help="Check incomplete golden logs (cut short, a missing tick) on what they hold "
        "instead of failing them; they are listed at the end.",
    )


class GoldenSuite(pytest.Collector):
    """The golden logs of one folder."""

    def __init__(self, *, folder: Path, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.folder = folder

    def collect(self) -> Iterator[pytest.Item]:
        from pico_replay.golden.suite import discover

        try:
            logs = discover(self.folder)
        except Exception as err:
            raise self.CollectError(f"--pico-golden {self.folder}: {err}") from err
        for log in logs:
            yield GoldenItem.from_parent(self, name=log.name, log=log)


class GoldenItem(pytest.Item):
    """One golden log, checked as ``pico golden check`` does."""

    def __init__(self, *, log: Path, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.log = log

    def runtest(self) -> None:
        from pico_replay.diff import Verdict
        from pico_replay.golden.check import check_log

        allow = bool(self.config.getoption("--pico-golden-allow-incomplete"))
        result = check_log(self.log, allow_incomplete=allow)
        if result.incomplete is not None:
            self.user_properties.append(("incomplete", result.incomplete))
            self.config.stash.setdefault(_INCOMPLETE, []).append((self.nodeid, result.incomplete))
        if result.verdict is not Verdict.PASS:
            raise GoldenLogError("\n".join([result.headline(), *result.divergence_lines()]))

    def repr_failure(
        self, excinfo: ExceptionInfo[BaseException], style: object = None
    ) -> str | TerminalRepr:
        if isinstance(excinfo.value, GoldenLogError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.log, None, f"golden log {self.log.name}"


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(
    session: pytest.Session, config: pytest.Config, items: list[pytest.Item]
) -> None:
    """Append the golden items before other plugins filter (``-k``, ``-m``) the collection."""
    folders: list[str] = config.getoption("--pico-golden")
    for text in folders:
        folder = Path(text)
        name = f"golden[{text}]"
        suite = GoldenSuite.from_parent(session, name=name, nodeid=name, folder=folder)
        report = config.hook.pytest_make_collect_report(collector=suite)
        config.hook.pytest_collectreport(report=report)  # a failed report counts as an error
        items.extend(i for i in report.result if isinstance(i, pytest.Item))


def pytest_terminal_summary(
    terminalreporter: pytest.TerminalReporter, config: pytest.Config
) -> None:
    """List the golden logs that were checked although incomplete."""
    found = config.stash.get(_INCOMPLETE, [])
    if found:
        terminalreporter.section("incomplete golden logs", yellow=True)
        for nodeid, reason in found:
            terminalreporter.line(f"{nodeid}: incomplete: {reason}")
