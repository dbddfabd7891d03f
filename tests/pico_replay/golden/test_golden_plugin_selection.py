"""The pytest plugin adds its golden items only when the run selects their folder."""

from __future__ import annotations

from importlib.metadata import entry_points

import pytest

INI = """[pytest]
addopts = -p no:cacheprovider --pico-golden golden
testpaths = tests
"""

TESTS = """
def test_one():
    assert 1 + 1 == 2


def test_two():
    assert "golden".startswith("gold")
"""


pytest_plugins = ["pytester"]


@pytest.fixture
def project(pytester: pytest.Pytester) -> pytest.Pytester:
    """A course repository: two tests, and a golden folder named in its addopts. Collecting
    does not open a log, so the two logs are placeholders."""
    pytester.makeini(INI)
    (pytester.path / "tests").mkdir()
    (pytester.path / "tests" / "test_a.py").write_text(TESTS)
    (pytester.path / "golden").mkdir()
    for name in ("escape_narrow", "escape_noisy"):
        (pytester.path / "golden" / f"{name}.mcap").write_bytes(b"not opened while collecting")
    return pytester


def _collected(project: pytest.Pytester, *args: str) -> list[str]:
    loaded = any(ep.name == "pico_golden" for ep in entry_points(group="pytest11"))
    plugin = [] if loaded else ["-p", "pico_replay.golden.pytest_plugin"]
    done = project.runpytest_inprocess("--collect-only", "-q", *plugin, *args)
    assert done.ret == 0, done.stdout.str() + done.stderr.str()
    return sorted(line for line in done.stdout.lines if "::" in line)


GOLDEN = ["golden[golden]::escape_narrow.mcap", "golden[golden]::escape_noisy.mcap"]
TESTS_IDS = ["tests/test_a.py::test_one", "tests/test_a.py::test_two"]


def test_no_paths_named_runs_the_tests_and_the_golden_logs(project: pytest.Pytester) -> None:
    assert _collected(project) == sorted([*GOLDEN, *TESTS_IDS])


def test_one_test_named_runs_that_test_only(project: pytest.Pytester) -> None:
    assert _collected(project, "tests/test_a.py::test_one") == ["tests/test_a.py::test_one"]


def test_the_golden_folder_or_one_log_named_runs_those_logs(project: pytest.Pytester) -> None:
    assert _collected(project, "golden/escape_noisy.mcap") == [
        "golden/escape_noisy.mcap::escape_noisy.mcap"
    ]
    assert _collected(project, "golden") == [
        "golden/escape_narrow.mcap::escape_narrow.mcap",
        "golden/escape_noisy.mcap::escape_noisy.mcap",
    ]


def test_a_golden_folder_typed_on_the_command_line_always_runs(project: pytest.Pytester) -> None:
    # the same folder as in addopts, given again: every log once
    typed = _collected(project, "tests/test_a.py::test_two", "--pico-golden", "golden")
    assert typed == sorted([*GOLDEN, "tests/test_a.py::test_two"])
    # a log named and its folder typed: the named one is not collected twice
    both = _collected(project, "golden/escape_noisy.mcap", "--pico-golden=golden/")
    assert both == [
        "golden/escape_noisy.mcap::escape_noisy.mcap",
        "golden[golden]::escape_narrow.mcap",
    ]
