"""Checked access to a parsed JSON document, so every reader reports one line that names the file
and the field (``maps/x.json: walls[3][1]: point index 57 out of range (56 points)``).

The readers validate here, at the edge, and build records that the rest of the stack trusts.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray

from pico_stack.errors import MapError
from pico_stack.geometry import polygon_self_intersection

__all__ = ["MAX_COORDINATE_M", "Doc", "dump_json", "field", "read_bytes"]

FloatArray = NDArray[np.float64]

#: Every coordinate and length of a map, waypoint graph or scenario is below this in magnitude
#: (metres). A course map spans tens of metres; the bound keeps geometry and drawing finite.
MAX_COORDINATE_M = 1e6

#: A JSON integer literal longer than this is refused while decoding (Python itself refuses to
#: convert more than 4300 digits, with an error that names no file).
_MAX_INTEGER_DIGITS = 100

PathLike = str | os.PathLike[str]


def read_bytes(path: PathLike) -> bytes:
    """Read the file ``path``, as a :class:`MapError` naming it when that fails."""
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise MapError(f"{os.fspath(path)}: no such file") from None
    except IsADirectoryError:
        raise MapError(f"{os.fspath(path)}: is a folder, not a file") from None
    except OSError as err:
        raise MapError(f"{os.fspath(path)}: cannot read: {err.strerror or err}") from err


def field(parent: str, key: str | int) -> str:
    """The path of ``key`` below ``parent``: ``walls[3]``, ``points[2].x``, ``moving_objects``.
    A key that is not plain printable text is quoted as JSON (``door_open["\\n"]``), so a
    message stays one line."""
    if isinstance(key, int):
        return f"{parent}[{key}]"
    if len(key) > 60:
        return f'{parent}[{json.dumps(key[:40])[:-1]}…"]'
    if not key or not key.isprintable() or key != key.strip():
        return f"{parent}[{json.dumps(key)}]"
    return f"{parent}.{key}" if parent else key


class Doc:
    """One JSON document being read: its ``source`` name and checked getters that raise
    :class:`MapError` as ``"{source}: {field}: {message}"``."""

    __slots__ = ("source",)

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, message: str) -> NoReturn:
        raise MapError(
            f"{self.source}: {where}: {message}" if where else f"{self.source}: {message}"
        )

    # -- whole documents -------------------------------------------------------------------

    def parse(self, data: str | bytes) -> dict[str, object]:
        """Decode JSON text into its top-level object."""
        if isinstance(data, bytes):
            try:
                text = data.decode("utf-8-sig")
            except UnicodeDecodeError as err:
                self.fail("", f"not UTF-8 text (byte {err.start})")
        else:
            text = data
        try:
            value = json.loads(text, parse_int=self._parse_int)
        except json.JSONDecodeError as err:
            self.fail("", f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}")
        except RecursionError:
            self.fail("", "invalid JSON: nested too deeply")
        return self.obj(value, "")

    def _parse_int(self, digits: str) -> int:
        if len(digits.lstrip("-")) > _MAX_INTEGER_DIGITS:
            self.fail(
                "",
                f"invalid JSON: an integer of {len(digits.lstrip('-'))} digits "
                f"(at most {_MAX_INTEGER_DIGITS})",
            )
        return int(digits)

    # -- typed values ------------------------------------------------------------------------

    def obj(self, value: object, where: str) -> dict[str, object]:
        if not isinstance(value, dict):
            self.fail(where, f"expected an object, got {_kind(value)}")
        return value

    def array(self, value: object, where: str) -> list[object]:
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {_kind(value)}")
        return value

    def number(self, value: object, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(where, f"expected a number, got {_kind(value)}")
        try:
            out = float(value)
        except OverflowError:
            self.fail(where, "must be finite, got an integer too large for a number")
        if not math.isfinite(out):
            self.fail(where, f"must be finite, got {value!r}")
        return out

    def coordinate(self, value: object, where: str) -> float:
        """A map coordinate in metres, ``|value| < MAX_COORDINATE_M``."""
        out = self.number(value, where)
        if not abs(out) < MAX_COORDINATE_M:
            self.fail(where, f"must be within ±{MAX_COORDINATE_M:g} m, got {out:g}")
        return out

    def length(self, value: object, where: str) -> float:
        """A size in metres: ``0 < value < MAX_COORDINATE_M``."""
        out = self.positive(value, where)
        if not out < MAX_COORDINATE_M:
            self.fail(where, f"must be below {MAX_COORDINATE_M:g} m, got {out:g}")
        return out

    def within(self, value: object, where: str, lo: float, hi: float, unit: str) -> float:
        """A number in ``[lo, hi]`` (``unit`` for the message, e.g. ``"Hz"``)."""
        out = self.number(value, where)
        if not lo <= out <= hi:
            self.fail(where, f"must be between {lo:g} and {hi:g} {unit}, got {out:g}")
        return out

    def positive(self, value: object, where: str) -> float:
        out = self.number(value, where)
        if out <= 0:
            self.fail(where, f"must be > 0, got {out:g}")
        return out

    def non_negative(self, value: object, where: str) -> float:
        out = self.number(value, where)
        if out < 0:
            self.fail(where, f"must be >= 0, got {out:g}")
        return out

    def integer(self, value: object, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            self.fail(where, f"expected an integer, got {_kind(value)}")
        return value

    def index(self, value: object, where: str, count: int, what: str) -> int:
        """An index into a list of ``count`` ``what`` (e.g. ``"points"``)."""
        i = self.integer(value, where)
        if not 0 <= i < count:
            self.fail(where, f"{_singular(what)} index {i} out of range ({count} {what})")
        return i

    def boolean(self, value: object, where: str) -> bool:
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {_kind(value)}")
        return value

    def string(self, value: object, where: str) -> str:
        if not isinstance(value, str):
            self.fail(where, f"expected a string, got {_kind(value)}")
        return value

    def choice(self, value: object, where: str, choices: Iterable[str]) -> str:
        options = tuple(choices)
        text = self.string(value, where)
        if text not in options:
            self.fail(where, f"unknown value {text!r} (expected one of {', '.join(options)})")
        return text

    def point(self, value: object, where: str) -> FloatArray:
        """``[x, y]`` in metres."""
        items = self.array(value, where)
        if len(items) != 2:
            self.fail(where, f"expected [x, y], got a list of {len(items)}")
        return np.array([self.coordinate(v, field(where, k)) for k, v in enumerate(items)])

    def pose(self, value: object, where: str) -> tuple[float, float, float]:
        """``[x, y, theta]`` in metres and radians (the 2020 simulator's ``init_pose`` form)."""
        items = self.array(value, where)
        if len(items) != 3:
            self.fail(where, f"expected [x, y, theta], got a list of {len(items)}")
        x = self.coordinate(items[0], field(where, 0))
        y = self.coordinate(items[1], field(where, 1))
        return x, y, self.number(items[2], field(where, 2))

    # -- keys ----------------------------------------------------------------------------------

    def require(self, d: Mapping[str, object], key: str, where: str) -> object:
        if key not in d:
            self.fail(field(where, key), "missing")
        return d[key]

    def only(self, d: Mapping[str, object], where: str, known: Iterable[str]) -> None:
        """Reject keys outside ``known`` (keys starting with ``_`` are comments and allowed)."""
        allowed = set(known)
        for key in d:
            if key not in allowed and not key.startswith("_"):
                self.fail(field(where, key), f"unknown key (known: {', '.join(sorted(allowed))})")

    # -- geometry ------------------------------------------------------------------------------

    def simple_polygon(self, polygon: FloatArray, where: str) -> None:
        """Fail unless ``polygon (K, 2)`` has ``K >= 3`` distinct corners, a non-zero area and no
        two non-adjacent edges that touch."""
        k = polygon.shape[0]
        if k < 3:
            self.fail(where, f"polygon needs at least 3 corners, got {k}")
        a = polygon
        b = np.roll(polygon, -1, axis=0)
        if np.any(np.hypot(*(b - a).T) <= 1e-9):
            self.fail(where, "polygon has a zero-length edge")
        crossing = polygon_self_intersection(polygon, eps=1e-9)
        if crossing is not None:
            i, j = crossing
            self.fail(where, f"polygon is self-intersecting (edges {i} and {j} meet)")
        area = 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
        if abs(area) <= 1e-9:
            self.fail(where, "polygon has zero area")


def dump_json(d: dict[str, object]) -> str:
    """JSON with one line per list item at the top level: readable and diff-friendly."""
    lines = ["{"]
    keys = list(d)
    for n, key in enumerate(keys):
        value = d[key]
        comma = "," if n < len(keys) - 1 else ""
        if isinstance(value, list) and value:
            lines.append(f"  {json.dumps(key)}: [")
            lines.extend(
                f"    {json.dumps(item)}{',' if m < len(value) - 1 else ''}"
                for m, item in enumerate(value)
            )
            lines.append(f"  ]{comma}")
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _kind(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}" if len(value) <= 20 else "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _singular(what: str) -> str:
    irregular = {"waypoints": "waypoint", "points": "point", "doors": "door", "cabinets": "cabinet"}
    return irregular.get(what, what.removesuffix("s"))
