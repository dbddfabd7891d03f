"""Refuse dependency versions outside the ranges pico-replay declares (and was tested with).

Several dependencies change their API between minor releases (rerun-sdk does in every one), so a
version outside the declared range is reported as one line before a command runs, rather than as
a traceback in the middle of it. The ranges are read from the installed distribution's own
metadata, so they are exactly those of ``pyproject.toml``. ``PICO_ALLOW_UNTESTED=1`` turns the
refusal into a warning, for trying a newer release on purpose.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import metadata

__all__ = [
    "ALLOW_UNTESTED_ENV",
    "DependencyRange",
    "declared_ranges",
    "outside_range",
    "parse_requirement",
]

#: Environment variable that lets a command go on with an untested dependency version.
ALLOW_UNTESTED_ENV = "PICO_ALLOW_UNTESTED"
DISTRIBUTION = "pico-replay"

_NAME = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[[^\]]*\])?\s*(.*)$")
_SPEC = re.compile(r"^\s*(>=|<)\s*([0-9][0-9.]*)\s*$")
_RELEASE = re.compile(r"^(\d+(?:\.\d+)*)")


def _release(version: str) -> tuple[int, ...]:
    """The release numbers of a version string (``0.46.1rc2`` -> ``(0, 46, 1)``)."""
    match = _RELEASE.match(version.strip())
    return tuple(int(part) for part in match.group(1).split(".")) if match else ()


def _cmp(a: tuple[int, ...], b: tuple[int, ...]) -> int:
    n = max(len(a), len(b))
    pa, pb = a + (0,) * (n - len(a)), b + (0,) * (n - len(b))
    return (pa > pb) - (pa < pb)


@dataclass(frozen=True, slots=True)
class DependencyRange:
    """``name >= lower, < upper`` (either bound may be missing), as declared."""

    name: str
    lower: str | None
    upper: str | None

    def admits(self, version: str) -> bool:
        release = _release(version)
        if self.lower is not None and _cmp(release, _release(self.lower)) < 0:
            return False
        return not (self.upper is not None and _cmp(release, _release(self.upper)) >= 0)

    def tested(self) -> str:
        """The range in words: ``0.41–0.46`` for ``>=0.41,<0.47``."""
        upper = None
        if self.upper is not None:
            parts = _release(self.upper)
            if len(parts) >= 2 and parts[-1] > 0:
                upper = ".".join(map(str, (*parts[:-1], parts[-1] - 1)))
            else:
                upper = f"below {self.upper}"
        if self.lower and upper:
            sep = "–" if not upper.startswith("below") else " up to "
            return f"{self.lower}{sep}{upper}"
        if self.lower:
            return f"{self.lower} or newer"
        return upper or "any"


def parse_requirement(text: str) -> DependencyRange | None:
    """The range of one ``Requires-Dist`` entry; ``None`` for an extra's entry or a form this
    check does not judge (any specifier but ``>=`` and ``<``)."""
    requirement, _, marker = text.partition(";")
    if "extra" in marker:
        return None
    match = _NAME.match(requirement)
    if match is None:
        return None
    name, rest = match.group(1), match.group(2).strip().strip("()")
    lower = upper = None
    for spec in filter(None, (s.strip() for s in rest.split(","))):
        parsed = _SPEC.match(spec)
        if parsed is None:
            return None
        op, version = parsed.groups()
        if op == ">=":
            lower = version
        else:
            upper = version
    return DependencyRange(name=name.lower().replace("_", "-"), lower=lower, upper=upper)


def declared_ranges() -> list[DependencyRange]:
    """The run-time dependency ranges of the installed pico-replay (empty when it is not
    installed, e.g. run from a bare checkout)."""
    try:
        requires = metadata.requires(DISTRIBUTION) or []
    except metadata.PackageNotFoundError:
        return []
    return [r for r in map(parse_requirement, requires) if r is not None]


def outside_range() -> list[str]:
    """One line per installed run-time dependency whose version is outside its declared range
    (or that is missing)."""
    problems: list[str] = []
    for declared in declared_ranges():
        try:
            version = metadata.version(declared.name)
        except metadata.PackageNotFoundError:
            problems.append(f"{declared.name} is not installed (pico-replay needs it)")
            continue
        if not declared.admits(version):
            problems.append(
                f"{declared.name} {version} is not supported by this version of pico-replay "
                f"(tested {declared.tested()})"
            )
    return problems
