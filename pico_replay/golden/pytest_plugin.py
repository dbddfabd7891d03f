"""pytest plugin: ``pytest --pico-golden DIR`` adds one test item per golden log of ``DIR``.

Registered as the ``pytest11`` entry point ``pico_golden``, so a course repository that installs
pico-replay gets per-log pass/fail in its normal test run, next to its own tests: an item passes
when ``pico golden check`` would pass the log, fails on a regression with the one-line result and
the first divergence as its text, and fails on an error (unreadable log, unknown stack spec,
missing provenance) with the reason. Items are named ``golden::<log name>`` and take ``-k``.
An incomplete log (cut short, a missing tick) fails too, unless ``--pico-golden-allow-incomplete``:
then its item is judged on what the log holds, carries a user property ``incomplete`` (the
reason, in pytest's JUnit XML) and is listed at the end of the run.

A log is data: a log whose stack spec names an import path (``module:attr``) fails with the
reason instead of importing it (``python -m pytest`` has the working folder on ``sys.path``, so a
``.py`` beside a golden log would run), unless ``--pico-golden-trust-log`` is given.

Nothing heavy is imported until a golden item runs, so the plugin costs nothing to a test run
that does not use it.

The golden items join a run only when their folder is part of what the run selects: always for
a ``--pico-golden DIR`` typed on the command line; for one that comes from the configuration
(``addopts``) when no test paths are named (``python -m pytest``), and otherwise only as far as
the named paths reach: the folder, a folder above it or one of its logs (``pytest
fixtures/escape_basic.mcap`` runs that log). So ``pytest tests/x.py::test_y`` runs that one test
and no golden log.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

_INCOMPLETE = pytest.StashKey[list[tuple[str, str]]]()

if TYPE_CHECKING:
    from _pytest._code.code import ExceptionInfo, TerminalRepr

__all__ = ["GoldenItem", "GoldenLogError", "GoldenLogFile", "GoldenSuite"]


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
        "--pico-golden-trust-log",
        action="store_true",
        default=False,
        help="Let the golden logs' stack specs name import paths (module:attr) and run them.",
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

    def __init__(
        self, *, folder: Path, collected: frozenset[Path] = frozenset(), **kwargs: object
    ) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.folder = folder
        self.collected = collected  # resolved logs that the run already holds as items

    def collect(self) -> Iterator[pytest.Item]:
        from pico_replay.golden.suite import discover

        try:
            logs = discover(self.folder)
        except Exception as err:
            raise self.CollectError(f"--pico-golden {self.folder}: {err}") from err
        for log in logs:
            if log.resolve() not in self.collected:
                yield GoldenItem.from_parent(self, name=log.name, log=log)


class GoldenLogFile(pytest.File):
    """A golden log reached by the paths the run names (``pytest fixtures/x.mcap``)."""

    def collect(self) -> Iterator[pytest.Item]:
        yield GoldenItem.from_parent(self, name=self.path.name, log=self.path)


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> GoldenLogFile | None:
    """A log directly inside a ``--pico-golden`` folder is a test file of one golden item."""
    if file_path.suffix != ".mcap" or file_path.name.startswith("."):
        return None
    folders = {Path(text).resolve() for text in parent.config.getoption("--pico-golden")}
    if file_path.resolve().parent not in folders:
        return None
    return GoldenLogFile.from_parent(parent, path=file_path)


class GoldenItem(pytest.Item):
    """One golden log, checked as ``pico golden check`` does."""

    def __init__(self, *, log: Path, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.log = log

    def runtest(self) -> None:
        from pico_replay.diff import Verdict
        from pico_replay.golden.check import check_log

        trust = bool(self.config.getoption("--pico-golden-trust-log"))
        allow = bool(self.config.getoption("--pico-golden-allow-incomplete"))
        result = check_log(self.log, trust_log=trust, allow_incomplete=allow)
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
    """Append the golden items of the selected folders, except the logs the named paths already
    reached, before other plugins filter (``-k``, ``-m``) the collection."""
    folders: list[str] = config.getoption("--pico-golden")
    typed = {Path(text).resolve() for text in _typed_folders(config.invocation_params.args)}
    paths_named = config.args_source is pytest.Config.ArgsSource.ARGS
    held = {i.log.resolve() for i in items if isinstance(i, GoldenItem)}
    done: set[Path] = set()
    for text in folders:
        folder = Path(text)
        resolved = folder.resolve()
        if resolved in done or (paths_named and resolved not in typed):
            continue  # given twice, or from addopts with paths named (pytest_collect_file)
        done.add(resolved)
        name = f"golden[{text}]"
        suite = GoldenSuite.from_parent(
            session, name=name, nodeid=name, folder=folder, collected=frozenset(held)
        )
        report = config.hook.pytest_make_collect_report(collector=suite)
        config.hook.pytest_collectreport(report=report)  # a failed report counts as an error
        added = [i for i in report.result if isinstance(i, GoldenItem)]
        held.update(i.log.resolve() for i in added)
        items.extend(added)


def _typed_folders(argv: Sequence[str]) -> set[str]:
    """The ``--pico-golden`` values typed on the command line (not those of ``addopts``)."""
    out: set[str] = set()
    for k, arg in enumerate(argv):
        if arg == "--pico-golden" and k + 1 < len(argv):
            out.add(argv[k + 1])
        elif arg.startswith("--pico-golden="):
            out.add(arg.partition("=")[2])
    return out


def pytest_terminal_summary(
    terminalreporter: pytest.TerminalReporter, config: pytest.Config
) -> None:
    """List the golden logs that were checked although incomplete."""
    found = config.stash.get(_INCOMPLETE, [])
    if found:
        terminalreporter.section("incomplete golden logs", yellow=True)
        for nodeid, reason in found:
            terminalreporter.line(f"{nodeid}: incomplete: {reason}")
