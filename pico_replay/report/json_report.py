"""The machine-readable report of a diff: ``pico replay LOG --diff --json``.

The keys of DESIGN.md ("Machine-readable outputs") are a contract scripts and CI depend on: they
may gain siblings, never be renamed. The document is strict JSON (``allow_nan=False``): a
non-finite number becomes ``null`` and its dotted path is listed under ``"nonfinite"``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import TypeAlias

from pico_replay.diff.closed_loop import ClosedLoopDiff
from pico_replay.diff.commands import AXES, CommandDiff
from pico_replay.diff.fsm import FsmDiff, FsmEdit, FsmRun
from pico_replay.diff.links import LinkDiff
from pico_replay.diff.pose import PoseDiff
from pico_replay.diff.records import Divergence, JsonLike, tick_ranges
from pico_replay.diff.verdict import DiffResult
from pico_replay.run.records import Outcome

__all__ = ["JsonValue", "dumps", "outcome_json", "to_json"]

#: A plain JSON value as ``json.dumps`` takes it.
JsonValue: TypeAlias = "bool | int | float | str | list[JsonValue] | dict[str, JsonValue] | None"


def _divergence(d: Divergence | None) -> JsonLike:
    if d is None:
        return None
    return {
        "tick": d.tick,
        "t_s": d.t_s,
        "channel": d.channel,
        "baseline": d.baseline,
        "candidate": d.candidate,
    }


def _pose(p: PoseDiff) -> JsonLike:
    return {
        "max_m": p.max_m,
        "mean_m": p.mean_m,
        "p95_m": p.p95_m,
        "max_heading_rad": p.max_heading_rad,
        "first_over_tolerance_tick": p.first_over_tolerance_tick,
        "mean_heading_rad": p.mean_heading_rad,
        "p95_heading_rad": p.p95_heading_rad,
        "max_m_tick": p.max_m_tick,
        "compared": p.compared,
        "over_tolerance_count": p.over_tolerance_count,
        "nan_count": p.nan_count,
        "first_nan_tick": p.first_nan_tick,
        "one_sided_count": p.one_sided_count,
        "first_one_sided_tick": p.first_one_sided_tick,
    }


def _run(r: FsmRun) -> JsonLike:
    return {
        "machine": r.machine,
        "state": r.state,
        "event": r.event,
        "from_tick": r.from_tick,
        "to_tick": r.to_tick,
    }


def _edit(e: FsmEdit) -> JsonLike:
    return {
        "op": e.op,
        "tick": e.tick,
        "baseline": tuple(_run(r) for r in e.baseline),
        "candidate": tuple(_run(r) for r in e.candidate),
    }


def _fsm(f: FsmDiff) -> JsonLike:
    return {
        "first_divergent_tick": f.first_divergent_tick,
        "edits": tuple(_edit(e) for e in f.edits),
        "first_divergent": None
        if f.first_divergent is None
        else {"baseline": f.first_divergent.baseline, "candidate": f.first_divergent.candidate},
        "first_over_tolerance_tick": f.first_over_tolerance_tick,
        "max_shift_ticks": f.max_shift_ticks,
        "event_mismatches": f.event_mismatches,
        "runs": {"baseline": len(f.baseline_runs), "candidate": len(f.candidate_runs)},
        "time_in_state": tuple(
            {
                "machine": s.machine,
                "state": s.state,
                "baseline_s": s.baseline_s,
                "candidate_s": s.candidate_s,
            }
            for s in f.time_in_state
        ),
    }


def _links(lk: LinkDiff) -> JsonLike:
    return {
        "max_delta": lk.max_delta,
        "blocked_flips": tuple(
            {
                "edge": f.edge,
                "tick": f.tick,
                "to_tick": f.to_tick,
                "baseline": f.baseline,
                "candidate": f.candidate,
            }
            for f in lk.blocked_flips
        ),
        "path_changes": tuple(
            {"tick": p.tick, "to_tick": p.to_tick, "baseline": p.baseline, "candidate": p.candidate}
            for p in lk.path_changes
        ),
        "max_delta_edge": lk.max_delta_edge,
        "max_delta_tick": lk.max_delta_tick,
        "first_cost_over_tolerance_tick": lk.first_cost_over_tolerance_tick,
        "first_over_tolerance_tick": lk.first_over_tolerance_tick,
        "over_tolerance_count": lk.over_tolerance_count,
        "edge_set_changes": tuple(
            {
                "tick": c.tick,
                "to_tick": c.to_tick,
                "only_baseline": c.only_baseline,
                "only_candidate": c.only_candidate,
            }
            for c in lk.edge_set_changes
        ),
        "edges": lk.edges,
        "compared": lk.compared,
        "one_sided_count": lk.one_sided_count,
        "first_one_sided_tick": lk.first_one_sided_tick,
        "nan_count": lk.nan_count,
    }


def _commands(c: CommandDiff) -> JsonLike:
    return {
        "first_divergent_tick": c.first_divergent_tick,
        "max_abs": dict(zip(AXES, c.max_abs, strict=True)),
        "divergent_count": c.divergent_count,
        "speak_mismatches": c.speak_mismatches,
        "open_door_mismatches": c.open_door_mismatches,
        "nan_count": c.nan_count,
    }


def outcome_json(o: Outcome) -> dict[str, JsonLike]:
    """An :class:`Outcome` as in ``pico info --json``."""
    return {
        "escaped": o.escaped,
        "mission_complete": o.mission_complete,
        "cabinets_visited": o.cabinets_visited,
        "collisions": o.collisions,
        "time_s": o.time_s,
    }


def _closed_loop(c: ClosedLoopDiff | None) -> JsonLike:
    if c is None:
        return None
    return {
        "baseline": outcome_json(c.baseline),
        "candidate": outcome_json(c.candidate),
        "regressions": c.regressions,
    }


def _ranges(ticks: tuple[int, ...]) -> JsonLike:
    return tuple((r.first, r.last) for r in tick_ranges(ticks))


def _plain(value: JsonLike, path: str, nonfinite: list[str]) -> JsonValue:
    """``value`` with tuples as lists, mappings as dicts and non-finite floats as ``None``."""
    if isinstance(value, float):
        if math.isfinite(value):
            return value
        nonfinite.append(path)
        return None
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, Mapping):
        return {
            str(k): _plain(v, f"{path}.{k}" if path else str(k), nonfinite)
            for k, v in value.items()
        }
    return [_plain(v, f"{path}[{i}]", nonfinite) for i, v in enumerate(value)]


def to_json(result: DiffResult) -> dict[str, JsonValue]:
    """The JSON document of ``result`` as plain Python values (finite floats only)."""
    al = result.alignment
    document: dict[str, JsonLike] = {
        "verdict": result.verdict.value,
        "ticks": result.ticks,
        "first_divergence": _divergence(result.first_divergence),
        "pose": _pose(result.pose),
        "fsm": _fsm(result.fsm),
        "links": _links(result.links),
        "divergence_horizon_tick": result.divergence_horizon_tick,
        "closed_loop": _closed_loop(result.closed_loop),
        "exit_code": result.exit_code,
        "regressions": result.regressions,
        "judged": result.judged,
        "errors": result.errors,
        "commands": _commands(result.commands),
        "tick_alignment": {
            "baseline": al.baseline_count,
            "candidate": al.candidate_count,
            "missing": _ranges(al.missing),
            "extra": _ranges(al.extra),
        },
        "tolerances": result.tolerances.as_dict(),
        "incomplete": result.incomplete,
    }
    nonfinite: list[str] = []
    out = {key: _plain(value, key, nonfinite) for key, value in document.items()}
    out["nonfinite"] = list(nonfinite)
    return out


def dumps(result: DiffResult, *, indent: int | None = 2) -> str:
    """``result`` as a strict JSON string (keys in contract order)."""
    return json.dumps(to_json(result), indent=indent, allow_nan=False)
