"""Where the opt-in ``shared_data`` test group finds the course data: ``../shared`` beside the
clone (as CI lays it out). Tests of the group skip, with the reason, when it is not there; the
data is read in place and never copied into the repository."""

from __future__ import annotations

from pathlib import Path

import pytest

#: The repository root (this file is ``tests/shared_data.py``).
ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


def shared(sub: str, group: str) -> Path:
    """``../shared/<sub>``, or skip the calling test: ``group`` says which data it needs."""
    path = SHARED / sub
    if not path.is_dir():
        pytest.skip(
            f"../shared/{sub} not found: the {group} group needs the course data beside the clone"
        )
    return path
