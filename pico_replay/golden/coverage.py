"""Which behaviour a golden suite exercises: FSM states and transitions, and planner links.

For every log the recorded traces are walked in tick order. A transition is a tick whose
``(machine, state)`` differs from the previous tick's, counted as ``machine/from→to`` together with
the event the stack reported for it. Planner links are counted per undirected edge ``(i, j)``:
an edge whose cost changed during a log (relative to its first cost in that log), and an edge that
lay on a planned path (consecutive waypoints of the trace's ``path``).

What *could* be covered comes from the stack itself: the escape FSM's states are
:class:`pico_stack.strategy.EscapeState` and its transitions the table
:data:`pico_stack.strategy.TRANSITIONS` (``(state, event) → next state``), under the machine name
the escape stack reports (:data:`pico_stack.stacks.escape.MACHINE`). The known planner edges are
the links of the waypoint graph attached to the logs. A machine the tables do not know is listed
with what was seen and no "not covered" list, rather than guessed.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pico_replay.log.reader import LogReader
from pico_replay.replay import known_world

__all__ = [
    "KnownMachine",
    "MachineCoverage",
    "SuiteCoverage",
    "known_machines",
    "suite_coverage",
]

Edge = tuple[int, int]


@dataclass(frozen=True, slots=True)
class KnownMachine:
    """A state machine as the stack defines it: its states, ``(from, event, to)`` rows and the
    state it starts in (a move out of it on a log's first tick is a transition too)."""

    name: str
    states: tuple[str, ...]
    transitions: tuple[tuple[str, str, str], ...]
    initial: str | None = None


def known_machines() -> dict[str, KnownMachine]:
    """The state machines of the stacks in ``pico_stack``, by machine name."""
    from pico_stack.stacks.escape import MACHINE
    from pico_stack.strategy import TRANSITIONS, EscapeMemory, EscapeState

    escape = KnownMachine(
        MACHINE,
        tuple(s.value for s in EscapeState),
        tuple((src.value, ev.value, dst.value) for (src, ev), dst in TRANSITIONS.items()),
        EscapeMemory().state.value,
    )
    return {escape.name: escape}


@dataclass(frozen=True, slots=True)
class MachineCoverage:
    """Coverage of one machine: ticks per state, count per ``(from, to, event)`` seen, and which
    known states and transitions no log reached (``None`` for a machine the stack does not
    define); ``unexpected`` are transitions seen that the table does not have."""

    machine: str
    state_ticks: Mapping[str, int]
    transitions: Mapping[tuple[str, str, str | None], int]
    uncovered_states: tuple[str, ...] | None
    uncovered_transitions: tuple[tuple[str, str, str], ...] | None
    unexpected_transitions: tuple[tuple[str, str, str | None], ...]


@dataclass(frozen=True, slots=True)
class SuiteCoverage:
    logs: tuple[str, ...]
    machines: tuple[MachineCoverage, ...]
    logs_with_links: tuple[str, ...]
    cost_changed_edges: Mapping[Edge, int]  # edge -> number of logs in which its cost changed
    path_edges: Mapping[Edge, int]  # edge -> number of ticks it was on the planned path
    known_edges: tuple[Edge, ...]
    uncovered_edges: tuple[Edge, ...]
    #: log name -> why it is incomplete, for the logs walked anyway (``allow_incomplete``)
    incomplete: Mapping[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        def edge(e: Edge) -> str:
            return f"{e[0]}-{e[1]}"

        return {
            "logs": list(self.logs),
            "fsm": [
                {
                    "machine": m.machine,
                    "states": dict(m.state_ticks),
                    "transitions": [
                        {"from": a, "to": b, "event": ev, "count": n}
                        for (a, b, ev), n in m.transitions.items()
                    ],
                    "uncovered_states": (
                        None if m.uncovered_states is None else list(m.uncovered_states)
                    ),
                    "uncovered_transitions": (
                        None
                        if m.uncovered_transitions is None
                        else [
                            {"from": a, "event": ev, "to": b}
                            for a, ev, b in m.uncovered_transitions
                        ]
                    ),
                    "unexpected_transitions": [
                        {"from": a, "to": b, "event": ev} for a, b, ev in m.unexpected_transitions
                    ],
                }
                for m in self.machines
            ],
            "links": {
                "logs_with_links": list(self.logs_with_links),
                "cost_changed_edges": {edge(e): n for e, n in self.cost_changed_edges.items()},
                "path_edges": {edge(e): n for e, n in self.path_edges.items()},
                "known_edges": len(self.known_edges),
                "uncovered_edges": [edge(e) for e in self.uncovered_edges],
            },
            "incomplete": dict(self.incomplete),
        }


@dataclass
class _Tally:
    states: Counter[tuple[str, str]]
    transitions: Counter[tuple[str, str, str, str | None]]
    cost_changed: Counter[Edge]
    on_path: Counter[Edge]
    known_edges: set[Edge]
    with_links: list[str]
    incomplete: dict[str, str]


def _walk(
    log: Path, tally: _Tally, known: Mapping[str, KnownMachine], allow_incomplete: bool
) -> None:
    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        world = known_world(reader)
        if world.waypoints is not None:
            tally.known_edges |= {(int(i), int(j)) for i, j in world.waypoints.links}
        previous: tuple[str, str] | None = None
        first_cost: dict[Edge, float] = {}
        changed: set[Edge] = set()
        has_links = False
        for record in reader.ticks():
            fsm = record.trace.fsm
            if fsm is not None:
                now = (fsm.machine, fsm.state)
                tally.states[now] += 1
                if previous is None and fsm.event is not None and now[0] in known:
                    start = known[now[0]].initial
                    if start is not None and start != now[1]:
                        tally.transitions[(now[0], start, now[1], fsm.event)] += 1
                elif previous is not None and now != previous and now[0] == previous[0]:
                    tally.transitions[(now[0], previous[1], now[1], fsm.event)] += 1
                previous = now
            links = record.trace.links
            if links is None:
                continue
            has_links = True
            for (i, j), cost in zip(links.edges.tolist(), links.costs.tolist(), strict=True):
                key = (min(i, j), max(i, j))
                if cost != first_cost.setdefault(key, cost):
                    changed.add(key)
            for a, b in zip(links.path, links.path[1:], strict=False):
                tally.on_path[(min(a, b), max(a, b))] += 1
        tally.cost_changed.update(changed)
        if has_links:
            tally.with_links.append(log.name)
        if reader.incomplete_reason is not None:
            tally.incomplete[log.name] = reader.incomplete_reason


def _machine(name: str, tally: _Tally, known: KnownMachine | None) -> MachineCoverage:
    states = {s: n for (m, s), n in sorted(tally.states.items()) if m == name}
    seen = {
        (a, b, ev): n
        for (m, a, b, ev), n in sorted(tally.transitions.items(), key=str)
        if m == name
    }
    if known is None:
        return MachineCoverage(name, states, seen, None, None, ())
    rows = set(known.transitions)
    covered_rows = {(a, ev, b) for (a, b, ev) in seen if ev is not None}
    unexpected = tuple(t for t in seen if (t[0], t[2], t[1]) not in rows)
    return MachineCoverage(
        machine=name,
        state_ticks={s: states.get(s, 0) for s in known.states}
        | {s: n for s, n in states.items() if s not in known.states},
        transitions=seen,
        uncovered_states=tuple(s for s in known.states if s not in states),
        uncovered_transitions=tuple(t for t in known.transitions if t not in covered_rows),
        unexpected_transitions=unexpected,
    )


def suite_coverage(
    logs: Sequence[Path],
    machines: Mapping[str, KnownMachine] | None = None,
    *,
    allow_incomplete: bool = False,
) -> SuiteCoverage:
    """The coverage of ``logs`` against ``machines`` (default: :func:`known_machines`).

    Raises :class:`~pico_replay.errors.IncompleteLogError` for an incomplete log unless
    ``allow_incomplete``; then :attr:`SuiteCoverage.incomplete` names it and why."""
    known = known_machines() if machines is None else dict(machines)
    tally = _Tally(Counter(), Counter(), Counter(), Counter(), set(), [], {})
    for log in logs:
        _walk(log, tally, known, allow_incomplete)
    names = sorted({m for m, _ in tally.states} | set(known))
    path_edges = dict(sorted(tally.on_path.items()))
    return SuiteCoverage(
        logs=tuple(log.name for log in logs),
        machines=tuple(_machine(n, tally, known.get(n)) for n in names),
        logs_with_links=tuple(tally.with_links),
        cost_changed_edges=dict(sorted(tally.cost_changed.items())),
        path_edges=path_edges,
        known_edges=tuple(sorted(tally.known_edges)),
        uncovered_edges=tuple(e for e in sorted(tally.known_edges) if e not in path_edges),
        incomplete=dict(sorted(tally.incomplete.items())),
    )
