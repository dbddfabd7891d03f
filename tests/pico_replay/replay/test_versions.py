"""Stack versions in replay: git revisions (worktree + subprocess) and entry-point components."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

import pico_stack
from pico_replay.cli import app

runner = CliRunner()


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(repo), *args], check=True, capture_output=True, text=True
    ).stdout.strip()


@pytest.fixture(scope="module")
def two_commit_repo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A repository whose HEAD~1 holds today's pico_stack and HEAD the same stack with
    ``perception.min_line_length`` defaulting to 50 instead of 20."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path_factory.mktemp("repo")
    shutil.copytree(
        Path(pico_stack.__file__).parent,
        repo / "pico_stack",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    _git(repo, "init", "-q")
    _git(repo, "config", "user.email", "ci@example.invalid")
    _git(repo, "config", "user.name", "ci")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-qm", "stack as shipped")
    params = repo / "pico_stack" / "params.py"
    text, count = re.subn(
        r"(min_line_length: int = _bounded\()20\b", r"\g<1>50", params.read_text()
    )
    assert count == 1, "the min_line_length default moved; update this test's edit"
    params.write_text(text)
    _git(repo, "commit", "-qam", "stricter lines")
    return repo


def _replay(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["replay", *args])
    return result.exit_code, result.stdout, result.stderr


def test_two_revisions_on_the_same_log(escape_log: Path, two_commit_repo: Path) -> None:
    repo = str(two_commit_repo)
    code, out, err = _replay(
        str(escape_log), "--baseline-rev", "HEAD~1", "--rev", "HEAD~1", "--repo", repo,
        "--diff", "--json",
    )  # fmt: skip
    assert code == 0, err
    assert json.loads(out)["verdict"] == "pass"
    code, out, err = _replay(
        str(escape_log), "--baseline-rev", "HEAD~1", "--rev", "HEAD", "--repo", repo,
        "--diff", "--json",
    )  # fmt: skip
    assert code == 1, err
    assert json.loads(out)["first_divergence"] is not None
    # The temporary worktrees are gone again.
    assert len(_git(two_commit_repo, "worktree", "list").splitlines()) == 1


def test_rev_alone_is_the_baseline_of_the_working_tree(
    escape_log: Path, two_commit_repo: Path
) -> None:
    code, _, err = _replay(
        str(escape_log), "--rev", "HEAD", "--repo", str(two_commit_repo), "--diff", "--json"
    )
    assert code == 1, err
    assert "baseline: rev HEAD" in err


def test_revision_log_records_the_commit(
    escape_log: Path, two_commit_repo: Path, tmp_path: Path
) -> None:
    from pico_replay.log.reader import LogReader

    out = tmp_path / "rev.mcap"
    code, _, err = _replay(str(escape_log), "--rev", "HEAD", "--repo", str(two_commit_repo),
                           "-o", str(out))  # fmt: skip
    assert code == 0, err
    head = _git(two_commit_repo, "rev-parse", "HEAD")
    with LogReader(out) as reader:
        assert reader.metadata().git_commit == head


def test_unknown_revision_is_one_line(escape_log: Path, two_commit_repo: Path) -> None:
    code, _, err = _replay(str(escape_log), "--rev", "no-such-branch", "--repo",
                           str(two_commit_repo), "--diff")  # fmt: skip
    assert code == 2
    assert "no-such-branch" in err
    assert len(err.strip().splitlines()) == 1


def test_a_crash_in_a_revisions_subprocess_keeps_its_exit_code(
    escape_log: Path, two_commit_repo: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    site = tmp_path / "site"
    site.mkdir()
    (site / "boom_lines.py").write_text("def boom(params, rng):\n    return lambda scan: 1 / 0\n")
    monkeypatch.setenv("PYTHONPATH", str(site))  # for the subprocess only (the candidate)
    code, _, err = _replay(str(escape_log), "--rev", "HEAD", "--repo", str(two_commit_repo),
                           "--component", "perception=boom_lines:boom")  # fmt: skip
    assert code == 4, err  # a crash, never the 1 of a regression nor a usage error
    assert "component perception raised at tick 0: ZeroDivisionError" in err


def _install_plugin(site: Path, target: str) -> None:
    """A distribution on ``site`` declaring perception ``strict`` in our entry-point group."""
    (site / "strict_lines.py").write_text(
        textwrap.dedent(
            """
            import dataclasses
            from pico_stack.stacks.components import split_merge_perception

            def strict(params, rng):
                perception = dataclasses.replace(params.perception, min_line_length=50)
                strict_params = dataclasses.replace(params, perception=perception)
                return split_merge_perception(strict_params, rng)
            """
        )
    )
    info = site / "strict_lines-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: strict-lines\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[pico_stack.components]\nperception.strict = {target}\n"
    )


def _run_cli(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run(
        [sys.executable, "-m", "pico_replay", *args],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip


def test_entry_point_component_replaces_perception(escape_log: Path, tmp_path: Path) -> None:
    site = tmp_path / "site"
    site.mkdir()
    _install_plugin(site, "strict_lines:strict")
    out = tmp_path / "plugin.mcap"
    done = _run_cli(site, "replay", str(escape_log), "--component", "perception=strict",
                    "--diff", "--json", "-o", str(out))  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert json.loads(done.stdout)["verdict"] == "regression"
    info = _run_cli(site, "info", str(out), "--json")
    assert json.loads(info.stdout)["stack"]["components"] == {"perception": "strict"}


def test_broken_entry_point_is_a_clear_error(escape_log: Path, tmp_path: Path) -> None:
    site = tmp_path / "site"
    site.mkdir()
    _install_plugin(site, "no_such_module:strict")
    done = _run_cli(site, "replay", str(escape_log), "--component", "perception=strict")
    assert done.returncode == 2
    assert "failed to load" in done.stderr
    assert "Traceback" not in done.stderr
