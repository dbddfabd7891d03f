"""Time as an input: per-component step timing and the compute-time models of a run.

The group 6 wiki (Mobile Robot Control 2020) reports that "the code was not always able to run at
the desired 20 Hz, sometimes it could not even reach 10 Hz", that a held base reference then drove
PICO into walls, and that a too low refresh rate made link weights, added per iteration, grow too
slowly to break a link before the robot drove to a waypoint behind a wall (the second failure of
the final challenge). They found the bottlenecks "by adding clock statements in between
functions". Two things here make that reproducible:

* :class:`TimedStack` wraps a stack (the Gymnasium-wrapper idea of STYLE.md: timing wraps, it
  does not intrude) and measures each component with an *injected* clock (integer ns), read
  once at the start of a step and once after each component; the lockstep driver never reads
  the wall clock itself (:mod:`pico_replay.timing` injects ``time.perf_counter_ns``). A stack
  names its timed components in the class attribute ``timed_components`` (dataclass fields
  holding callables); a stack without it (another stack, or a git revision of ``pico_stack``
  from before timing) is timed as a whole.
* :class:`ComputeTime` is the model of how much simulated time a step costs, chosen per run:
  ``none`` (free, the default), ``fixed:80ms``, ``recorded:LOG`` (what each tick cost in another
  log), ``measured[:xF]`` (the measured wall time of each step, times ``F``). The lockstep driver
  of ``pico_replay`` charges it, the way ``emc::Rate`` (``ros::Rate``) lets a slow iteration start
  the next one late.

All of it is on the tool side, so that ``pico replay --rev`` still runs the ``pico_stack`` of a
revision that predates it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from enum import StrEnum
from typing import Any, Final, NamedTuple

from pico_replay.errors import PicoError
from pico_stack.frames import Command, Tick, Trace

__all__ = [
    "MAX_FACTOR",
    "MAX_FIXED_NS",
    "Clock",
    "ComputeTime",
    "ComputeTimeError",
    "ComputeTimeKind",
    "StepTiming",
    "TimedStack",
    "parse_compute_time",
]

#: A clock: integer nanoseconds from an arbitrary origin (``time.perf_counter_ns``).
Clock = Callable[[], int]

#: The longest fixed step cost a run may ask for (a minute per tick).
MAX_FIXED_NS: Final = 60_000_000_000
#: The largest slowdown factor of ``measured:xF``.
MAX_FACTOR: Final = 1000.0


class ComputeTimeError(PicoError):
    """A compute-time model is written wrongly (a usage error)."""


class StepTiming(NamedTuple):
    """What one stack step took: ``total_ns`` wall time of the whole step, ``component_ns``
    the wall time of each timed component ``names[k]`` this tick, in the stack's order (0 for
    one that was not called), and ``cost_ns`` the simulated time the driver charged for the
    step under the run's compute-time model (0 under ``none``).

    A named tuple rather than a frozen dataclass, with names and times side by side rather
    than as pairs: one is built every tick, inside the time budget of bench/timing.py."""

    total_ns: int
    names: tuple[str, ...] = ()
    component_ns: tuple[int, ...] = ()
    cost_ns: int = 0

    @property
    def components(self) -> tuple[tuple[str, int], ...]:
        """``(name, ns)`` per component."""
        return tuple(zip(self.names, self.component_ns, strict=True))


class ComputeTimeKind(StrEnum):
    none = "none"  # a step costs no simulated time (the lockstep of old)
    fixed = "fixed"  # every step costs fixed_ns
    recorded = "recorded"  # each tick costs what it cost in another log
    measured = "measured"  # each tick costs its measured wall time times factor


_FIXED: Final = re.compile(r"^(?P<value>\d+(\.\d*)?|\.\d+)(?P<unit>ns|us|ms|s)$", re.ASCII)
_FACTOR: Final = re.compile(r"^x(?P<value>\d+(\.\d*)?|\.\d+)$", re.ASCII)
_UNIT_NS: Final = {"ns": 1, "us": 1_000, "ms": 1_000_000, "s": 1_000_000_000}


@dataclass(frozen=True, slots=True)
class ComputeTime:
    """A compute-time model; ``str()`` gives the text :func:`parse_compute_time` reads back."""

    kind: ComputeTimeKind = ComputeTimeKind.none
    fixed_ns: int = 0
    factor: float = 1.0
    log: str | None = None

    def __str__(self) -> str:
        if self.kind is ComputeTimeKind.fixed:
            return f"fixed:{_duration_text(self.fixed_ns)}"
        if self.kind is ComputeTimeKind.measured:
            return "measured" if self.factor == 1.0 else f"measured:x{self.factor!r}"
        if self.kind is ComputeTimeKind.recorded:
            return f"recorded:{self.log}"
        return "none"

    @property
    def deterministic(self) -> bool:
        """Whether the costs are known before the run (all but ``measured``)."""
        return self.kind is not ComputeTimeKind.measured


def _duration_text(ns: int) -> str:
    for unit in ("s", "ms", "us"):
        if ns % _UNIT_NS[unit] == 0 and ns:
            return f"{ns // _UNIT_NS[unit]}{unit}"
    return f"{ns}ns"


def parse_compute_time(text: str) -> ComputeTime:
    """Read ``none``, ``fixed:DURATION`` (``80ms``, ``0.15s``, ``500us``, ``1000ns``),
    ``recorded:LOG`` or ``measured`` / ``measured:xF``. Raises :class:`ComputeTimeError` with
    a message that says what is wrong (the caller adds where it came from)."""
    kind_text, sep, arg = text.strip().partition(":")
    try:
        kind = ComputeTimeKind(kind_text)
    except ValueError:
        raise ComputeTimeError(
            f"{text!r}: expected none, fixed:DURATION (e.g. fixed:80ms), recorded:LOG "
            "or measured[:xF]"
        ) from None
    if kind is ComputeTimeKind.none:
        if sep:
            raise ComputeTimeError(f"{text!r}: none takes no argument")
        return ComputeTime()
    if kind is ComputeTimeKind.fixed:
        return ComputeTime(kind, fixed_ns=_parse_fixed(text, arg))
    if kind is ComputeTimeKind.recorded:
        if not arg:
            raise ComputeTimeError(f"{text!r}: recorded needs the log to take the times from")
        return ComputeTime(kind, log=arg)
    if not sep:
        return ComputeTime(kind)
    match = _FACTOR.match(arg)
    if match is None:
        raise ComputeTimeError(f"{text!r}: expected measured:xF with a factor F such as x2.5")
    factor = float(match["value"])
    if not (0.0 < factor <= MAX_FACTOR and math.isfinite(factor)):
        raise ComputeTimeError(f"{text!r}: the factor must be > 0 and at most {MAX_FACTOR:g}")
    return ComputeTime(kind, factor=factor)


def _parse_fixed(text: str, arg: str) -> int:
    match = _FIXED.match(arg)
    if match is None:
        raise ComputeTimeError(
            f"{text!r}: expected fixed:DURATION with a unit, e.g. fixed:80ms or fixed:0.15s"
        )
    try:
        ns = Decimal(match["value"]) * _UNIT_NS[match["unit"]]
    except InvalidOperation as err:  # pragma: no cover - the pattern admits only decimals
        raise ComputeTimeError(f"{text!r}: not a number") from err
    if ns != ns.to_integral_value():
        raise ComputeTimeError(f"{text!r}: finer than a nanosecond")
    if ns > MAX_FIXED_NS:
        raise ComputeTimeError(f"{text!r}: at most {MAX_FIXED_NS // 1_000_000_000} s per step")
    return int(ns)


def _timed_component(
    inner: Callable[..., Any], slot: int, clock: Clock, times: list[int], mark: list[int]
) -> Callable[..., Any]:
    """``inner``, adding to ``times[slot]`` the time from ``mark[0]`` (the previous timing
    point) to the end of each call, which becomes the next timing point.

    One clock reading per component, "between functions" as the wiki's clock statements were:
    half the readings of timing each call from its own start, which matters at ~1 ms a step. The
    few lines of glue between two components count for the one after them; whatever follows
    the last one is only in the total. A closure, as it is cheaper to call than an object."""

    def timed(*args: Any) -> Any:
        result = inner(*args)
        now = clock()
        times[slot] += now - mark[0]
        mark[0] = now
        return result

    return timed


_new_timing: Final = tuple.__new__


class TimedStack:
    """``stack`` with every step and every component of ``timed_components`` timed by ``clock``.

    It steps like the stack (``step(tick) -> (Command, Trace)``); :attr:`last_timing` is the
    :class:`StepTiming` of the last step. The wrapped stack is a copy
    (``dataclasses.replace``) whose components are timing proxies, so ``stack`` itself is left
    as it was; other attributes are read through from the copy."""

    def __init__(self, stack: Any, clock: Clock) -> None:
        # A guarded stack (pico_replay.run.guard) is timed inside its guard, so its components
        # are still seen, and still named when they raise.
        from pico_replay.run.guard import GuardedStack  # guard imports the run records

        guard = stack if isinstance(stack, GuardedStack) else None
        if guard is not None:
            stack = guard.inner
        names: tuple[str, ...] = tuple(getattr(stack, "timed_components", ()))
        if names and not dataclasses.is_dataclass(stack):
            names = ()  # components can only be swapped in a dataclass stack
        self._clock = clock
        self._times = [0] * len(names)
        self._zero = [0] * len(names)
        self._mark = [0]
        self.names = names
        if names:
            proxies = {
                name: _timed_component(getattr(stack, name), slot, clock, self._times, self._mark)
                for slot, name in enumerate(names)
            }
            stack = dataclasses.replace(stack, **proxies)
        self.stack: Any = stack if guard is None else GuardedStack(stack, guard.what)
        self.last_timing: StepTiming | None = None

    def step(self, tick: Tick) -> tuple[Command, Trace]:
        times = self._times
        if times:
            times[:] = self._zero
        clock = self._clock
        start = self._mark[0] = clock()
        command, trace = self.stack.step(tick)
        total = clock() - start
        # (tuple.__new__ skips the Python-level __new__ a named tuple has: this runs every tick)
        self.last_timing = _new_timing(StepTiming, (total, self.names, tuple(times), 0))
        return command, trace

    def __getattr__(self, name: str) -> Any:
        if name == "stack":  # not set yet (a half-built or unpickled wrapper)
            raise AttributeError(name)
        return getattr(self.stack, name)
