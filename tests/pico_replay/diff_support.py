"""Builders of small runs with known differences for the diff tests."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest

from pico_replay.run.records import TickRecord
from pico_stack.frames import Command, FsmStatus, LinkCosts, PoseEstimate, Tick, Trace

PERIOD_NS = 50_000_000
EDGES = ((0, 1), (1, 2), (2, 3))
COSTS = (1.0, 2.0, 3.0)

MakeRun = Callable[..., list[TickRecord]]


def _status(value: Any) -> FsmStatus | None:
    if value is None:
        return None
    if isinstance(value, tuple):
        return FsmStatus("escape", value[0], value[1])
    return FsmStatus("escape", value)


def make_run(
    n: int = 10,
    *,
    poses: Sequence[tuple[float, float, float] | None] | None = None,
    states: Sequence[Any] | None = None,
    costs: Sequence[Sequence[float] | None] | None = None,
    paths: Sequence[tuple[int, ...]] | None = None,
    edges: Sequence[tuple[int, int]] | Sequence[Sequence[tuple[int, int]]] = EDGES,
    commands: Sequence[Command] | None = None,
    first_index: int = 0,
) -> list[TickRecord]:
    """``n`` ticks at 20 Hz. Per-tick sequences override the defaults: pose ``(0.1 k, 0, 0)``,
    state ``"DRIVE"`` (a string, a ``(state, event)`` pair or ``None``), link costs ``COSTS`` on
    ``EDGES`` with path ``(0, 1, 2)`` (``None`` costs: no links), command ``vx = 0.5``."""
    per_tick_edges = isinstance(edges[0][0], tuple | list) if edges else False
    records = []
    for k in range(n):
        pose = poses[k] if poses is not None else (0.1 * k, 0.0, 0.0)
        tick_costs = costs[k] if costs is not None else COSTS
        tick_edges = edges[k] if per_tick_edges else edges
        links = (
            None
            if tick_costs is None
            else LinkCosts(
                np.asarray(tick_edges, dtype=np.int32),
                np.asarray(tick_costs, dtype=np.float64),
                paths[k] if paths is not None else (0, 1, 2),
            )
        )
        index = first_index + k
        records.append(
            TickRecord(
                tick=Tick(index, index * PERIOD_NS, None, None),
                command=commands[k] if commands is not None else Command(vx=0.5),
                trace=Trace(
                    pose=None if pose is None else PoseEstimate(*pose),
                    fsm=_status(states[k] if states is not None else "DRIVE"),
                    links=links,
                ),
            )
        )
    return records


@pytest.fixture(scope="session")
def run() -> MakeRun:
    """The :func:`make_run` builder."""
    return make_run
