"""The documents the code cites: DESIGN.md exists with the sections cited, and the README's
replay table lists every option of ``pico replay``."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import typer

from pico_replay.cli import app

ROOT = Path(__file__).resolve().parents[1]


def _headings(text: str) -> set[str]:
    return {m.group(1).strip().lower() for m in re.finditer(r"^#+ (.+)$", text, re.MULTILINE)}


def _citing_files() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder in ("pico_stack", "pico_replay", "tests", "bench"):
        files += sorted((ROOT / folder).rglob("*.py"))
    return files


def test_every_design_citation_names_a_section_of_design_md() -> None:
    design = ROOT / "DESIGN.md"
    assert design.is_file(), "DESIGN.md is cited by the code and must ship with it"
    headings = _headings(design.read_text(encoding="utf-8"))
    cited: dict[str, list[str]] = {}
    for path in _citing_files():
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"DESIGN\.md[, ]*\(?\"([^\"\n]+)\"", text):
            cited.setdefault(m.group(1).lower(), []).append(str(path.relative_to(ROOT)))
        for m in re.finditer(r"DESIGN\.md (exit codes)", text, re.IGNORECASE):
            cited.setdefault(m.group(1).lower(), []).append(str(path.relative_to(ROOT)))
    assert cited, "the code cites DESIGN.md sections"
    missing = {
        section: where
        for section, where in cited.items()
        if not any(h.startswith(section) for h in headings)
    }
    assert not missing, f"cited sections missing from DESIGN.md: {missing}"


def _readme_section(title: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def test_the_readme_replay_table_lists_every_option() -> None:
    group: Any = typer.main.get_command(app)
    replay = group.commands["replay"]
    options = {
        name
        for param in replay.params
        if param.param_type_name == "option"
        for name in param.opts
        if name.startswith("--") and name != "--help"
    }
    assert {"--repo", "--rev", "--set", "--seed"} <= options
    table = _readme_section("Replay in detail")
    listed = set(re.findall(r"`(--?[a-z][a-z-]*)", table))
    assert options - listed == set(), f"options missing from the README table: {options - listed}"
