"""The compute-time model the lockstep driver charges each stack step, and its loop schedule.

:class:`ComputeCost` turns a :class:`~pico_replay.run.timing.ComputeTime` (and, for ``recorded``,
the per-tick costs read from a log) into the simulated time of one step. :class:`RateSchedule` is
``emc::Rate`` as the 2020 ``emc_system`` implements it: a wrapper of ``ros::Rate``, whose
``sleep()`` (roscpp ``rate.cpp``) computes ``expected_end = start + period``; when the iteration
ended before it, it sleeps until then; when it ended later it does not sleep, and only when it is
more than a whole period late does it reset ``start`` to now (otherwise the next iteration tries to
catch up). With a free step this is the plain grid ``floor(j * 1e9 / loop_hz)``, computed exactly
with the period as a fraction, so a run under ``none`` is the same as before this model existed.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from pico_replay.errors import LogError, PicoError
from pico_replay.run.timing import ComputeTime, ComputeTimeKind, StepTiming
from pico_replay.sim.config import NS_PER_S

__all__ = ["ComputeCost", "RateSchedule"]

_FREE = ComputeTime()


@dataclass(frozen=True, slots=True)
class ComputeCost:
    """The cost of each step under ``model``; ``recorded_ns`` are the per-tick costs of a
    ``recorded`` model (tick ``j`` costs ``recorded_ns[j]``, the last one again past the end)."""

    model: ComputeTime = _FREE
    recorded_ns: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.model.kind is ComputeTimeKind.recorded and not self.recorded_ns:
            raise LogError(f"--compute-time {self.model}: that log has no /stack/timing ticks")

    @property
    def free(self) -> bool:
        return self.model.kind is ComputeTimeKind.none

    def cost_ns(self, index: int, timing: StepTiming | None) -> int:
        """Simulated ns tick ``index`` costs; ``timing`` is its measurement (for ``measured``)."""
        kind = self.model.kind
        if kind is ComputeTimeKind.none:
            return 0
        if kind is ComputeTimeKind.fixed:
            return self.model.fixed_ns
        if kind is ComputeTimeKind.recorded:
            return self.recorded_ns[min(index, len(self.recorded_ns) - 1)]
        if timing is None:
            raise PicoError("--compute-time measured: the stack is not timed (no measurement)")
        return round(timing.total_ns * self.model.factor)


class RateSchedule:
    """When control ticks start: ``ros::Rate`` at ``loop_hz`` around steps of given costs."""

    def __init__(self, loop_hz: float) -> None:
        rate = Fraction(loop_hz).limit_denominator(1_000_000)
        self._period = NS_PER_S / rate
        self._start = Fraction(0)
        self.t_ns = 0

    def after(self, cost_ns: int) -> int:
        """The start of the next tick after the current one (at :attr:`t_ns`) took ``cost_ns``;
        becomes the current one."""
        period = self._period
        actual_end = self.t_ns + cost_ns
        # (ros::Rate's branch for a clock that went backwards cannot happen here: ticks start
        # at floor(start) or later, and simulated time only moves forward)
        expected_end = self._start + period
        self._start = expected_end
        if expected_end > actual_end:  # rate.sleep() sleeps until expected_end
            self.t_ns = int(expected_end)
        else:  # late: no sleep; more than a whole period late resets the schedule
            if actual_end > expected_end + period:
                self._start = Fraction(actual_end)
            self.t_ns = actual_end
        return self.t_ns
