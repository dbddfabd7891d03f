"""Command channel and the divergence horizon of an open-loop replay.

An open-loop replay feeds the recorded sensor frames to the candidate whatever it commands. Once
its command differs from the recorded one beyond tolerance, the robot would have driven elsewhere
and later frames no longer match what it would have seen: traces after that tick compare the
candidate against inputs it would never have received. Open-loop replay tools (openpilot's
process replay, ArduPilot's Replay) share this limit; we report that tick as the *divergence
horizon* so later differences are read with it in mind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_replay.diff.align import Alignment
from pico_replay.diff.records import Divergence, JsonLike
from pico_replay.diff.tolerances import Tolerances
from pico_stack.frames import Command

__all__ = ["AXES", "CommandDiff", "diff_commands"]

#: The velocity axes of a base reference, in ``Command`` field order.
AXES: tuple[str, str, str] = ("vx", "vy", "va")


@dataclass(frozen=True, slots=True)
class CommandDiff:
    """How the candidate's commands differ from the baseline's.

    ``max_abs`` the largest finite absolute difference per axis (m/s, m/s, rad/s);
    ``first_divergent_tick`` the first tick whose command differs beyond tolerance on any axis,
    in ``speak`` or in ``open_door`` (the divergence horizon). Non-finite velocities count as
    differing (``nan_count`` ticks).
    """

    compared: int
    max_abs: tuple[float, float, float]
    divergent_count: int
    first_divergent_tick: int | None
    speak_mismatches: int
    open_door_mismatches: int
    nan_count: int
    first_divergence: Divergence | None

    @property
    def regression(self) -> bool:
        return self.first_divergent_tick is not None


def _summary(command: Command) -> JsonLike:
    return {
        "vx": command.vx,
        "vy": command.vy,
        "va": command.va,
        "speak": command.speak,
        "open_door": command.open_door,
    }


def _velocities(commands: list[Command]) -> NDArray[np.float64]:
    out = np.asarray([(c.vx, c.vy, c.va) for c in commands], dtype=np.float64)
    return out.reshape(len(commands), 3)


def diff_commands(alignment: Alignment, tolerances: Tolerances) -> CommandDiff:
    """Compare the commands of the aligned ticks; see :class:`CommandDiff`."""
    base_cmds = [r.command for r in alignment.baseline]
    cand_cmds = [r.command for r in alignment.candidate]
    base = _velocities(base_cmds)
    cand = _velocities(cand_cmds)
    limits = np.array([tolerances.command_vx, tolerances.command_vy, tolerances.command_va])

    with np.errstate(invalid="ignore"):  # inf - inf is NaN and counts as differing
        delta = np.where(base == cand, 0.0, np.abs(cand - base))
    nonfinite = ~(np.isfinite(base).all(axis=1) & np.isfinite(cand).all(axis=1))
    over_axis = (delta > limits) | np.isnan(delta)
    speak = np.fromiter(
        (b.speak != c.speak for b, c in zip(base_cmds, cand_cmds, strict=True)),
        dtype=np.bool_,
        count=len(base_cmds),
    )
    door = np.fromiter(
        (b.open_door != c.open_door for b, c in zip(base_cmds, cand_cmds, strict=True)),
        dtype=np.bool_,
        count=len(base_cmds),
    )
    divergent = over_axis.any(axis=1) | speak | door | nonfinite

    finite = np.where(np.isfinite(delta), delta, 0.0)
    max_abs = finite.max(axis=0) if len(alignment) else np.zeros(3)
    first_divergence = None
    hits = np.flatnonzero(divergent)
    if hits.size:
        k = int(hits[0])
        first_divergence = Divergence(
            tick=int(alignment.ticks[k]),
            t_s=float(alignment.t_s[k]),
            channel="command",
            baseline=_summary(base_cmds[k]),
            candidate=_summary(cand_cmds[k]),
        )
    return CommandDiff(
        compared=len(alignment),
        max_abs=(float(max_abs[0]), float(max_abs[1]), float(max_abs[2])),
        divergent_count=int(divergent.sum()),
        first_divergent_tick=first_divergence.tick if first_divergence else None,
        speak_mismatches=int(speak.sum()),
        open_door_mismatches=int(door.sum()),
        nan_count=int(nonfinite.sum()),
        first_divergence=first_divergence,
    )
