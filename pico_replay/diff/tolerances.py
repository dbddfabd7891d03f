"""Tolerances of a diff: how far a candidate may drift from its baseline before it regresses.

The defaults demand exactly zero difference: replaying a log through the stack that recorded it must
reproduce it bit for bit (the self-check ArduPilot's ``check_replay`` makes: replay must produce
identical EKF outputs, its accuracy threshold defaults to zero). A golden log that is compared
against a *changed* stack ships a tolerance file next to it.

File format: a TOML table of top-level keys, all optional::

    pose_m = 0.05            # translation error, metres
    heading_rad = 0.02       # wrapped heading error, rad
    link_cost = 0.5          # absolute link cost delta, metres-equivalent
    blocked_cost = 100.0     # a link whose cost is >= this counts as blocked (a broken link)
    command_vx = 0.01        # |delta vx|, m/s
    command_vy = 0.01        # |delta vy|, m/s
    command_va = 0.02        # |delta va|, rad/s
    fsm_shift_ticks = 0      # how many ticks an FSM transition may move (same sequence of states)
    closed_loop_time_s = 0.0 # how much longer a closed-loop run may take

Lookup (:func:`find_tolerance_file`): for a log ``dir/name.mcap``, the first existing file of
``dir/name.toml`` and ``dir/tolerances.toml``; otherwise the defaults.

Overrides are ``key=value`` strings (e.g. from a CLI option) applied on top of the file. Numbers
may be ``inf`` (never regress on that key); negative numbers and NaN are rejected.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from pico_stack.errors import ParamError

__all__ = [
    "ToleranceError",
    "Tolerances",
    "find_tolerance_file",
    "load_tolerances",
    "resolve_tolerances",
    "with_overrides",
]

#: File name looked up in a log's folder when no ``<log stem>.toml`` exists.
SHARED_FILE_NAME = "tolerances.toml"


class ToleranceError(ParamError):
    """A tolerance file or override names an unknown key or has a value of the wrong type."""


@dataclass(frozen=True, slots=True)
class Tolerances:
    """Per-channel tolerances; a difference counts when it is strictly greater than its tolerance.

    ``blocked_cost`` is a threshold, not a difference: a link cost at or above it (including
    ``inf``) means the planner considers the link broken.
    """

    pose_m: float = 0.0
    heading_rad: float = 0.0
    link_cost: float = 0.0
    blocked_cost: float = 100.0
    command_vx: float = 0.0
    command_vy: float = 0.0
    command_va: float = 0.0
    fsm_shift_ticks: int = 0
    closed_loop_time_s: float = 0.0

    def as_dict(self) -> dict[str, float | int]:
        """The tolerances as a plain mapping of key to value, in declaration order."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


_KINDS: dict[str, type] = {
    "pose_m": float,
    "heading_rad": float,
    "link_cost": float,
    "blocked_cost": float,
    "command_vx": float,
    "command_vy": float,
    "command_va": float,
    "fsm_shift_ticks": int,
    "closed_loop_time_s": float,
}


def _check(source: str, key: str, value: object) -> float | int:
    """Validate one key/value pair; ``source`` names the file or option in the message."""
    if key not in _KINDS:
        known = ", ".join(_KINDS)
        raise ToleranceError(f"{source}: unknown tolerance key {key!r} (known: {known})")
    kind = _KINDS[key]
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ToleranceError(f"{source}: tolerance {key!r} must be an integer, got {value!r}")
        if value < 0:
            raise ToleranceError(f"{source}: tolerance {key!r} must be >= 0, got {value}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ToleranceError(f"{source}: tolerance {key!r} must be a number, got {value!r}")
    number = float(value)
    if math.isnan(number) or number < 0.0:
        raise ToleranceError(f"{source}: tolerance {key!r} must be >= 0, got {value!r}")
    if key == "blocked_cost" and number == 0.0:
        raise ToleranceError(f"{source}: tolerance 'blocked_cost' must be > 0, got {value!r}")
    return number


def _apply(base: Tolerances, source: str, values: Mapping[str, object]) -> Tolerances:
    checked = {key: _check(source, key, value) for key, value in values.items()}
    return dataclasses.replace(base, **checked)  # type: ignore[arg-type]


def load_tolerances(path: Path, base: Tolerances | None = None) -> Tolerances:
    """Read a tolerance TOML file; keys it omits keep their value from ``base`` (or the default).

    Raises :class:`ToleranceError` naming the file (and the key) when the file cannot be read,
    is not TOML, or has an unknown key or a value of the wrong type.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ToleranceError(f"{path}: cannot read tolerance file: {reason}") from err
    try:
        values = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ToleranceError(f"{path}: not valid TOML: {err}") from err
    return _apply(base or Tolerances(), str(path), values)


def _parse_number(text: str) -> int | float | None:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return None


def with_overrides(
    base: Tolerances, overrides: Sequence[str], source: str = "--tolerance"
) -> Tolerances:
    """Apply ``key=value`` overrides (``value`` a number, ``inf`` allowed) on top of ``base``.

    ``source`` names the option in error messages. An integer key rejects ``1.5``; a float key
    accepts ``1``.
    """
    checked: dict[str, float | int] = {}
    for item in overrides:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ToleranceError(f"{source} {item!r}: expected key=value")
        number = _parse_number(raw.strip())
        if number is None:
            raise ToleranceError(f"{source} {item!r}: {raw.strip()!r} is not a number")
        checked[key] = _check(f"{source} {item!r}", key, number)
    return dataclasses.replace(base, **checked)  # type: ignore[arg-type]


def find_tolerance_file(log_path: Path) -> Path | None:
    """The tolerance file that belongs to ``log_path``: ``<folder>/<log stem>.toml`` if it
    exists, else ``<folder>/tolerances.toml`` if that exists, else ``None``."""
    own = log_path.with_suffix(".toml")
    if own != log_path and own.is_file():
        return own
    shared = log_path.parent / SHARED_FILE_NAME
    if shared.is_file():
        return shared
    return None


def resolve_tolerances(
    log_path: Path | None = None,
    tolerance_file: Path | None = None,
    overrides: Sequence[str] = (),
) -> Tolerances:
    """Tolerances for a diff: an explicit ``tolerance_file``, else the file found next to
    ``log_path``, else the defaults; then ``overrides`` on top."""
    path = tolerance_file
    if path is None and log_path is not None:
        path = find_tolerance_file(log_path)
    base = load_tolerances(path) if path is not None else Tolerances()
    return with_overrides(base, overrides)
