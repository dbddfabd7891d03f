"""Acceptance figures of the hospital localization (particle filter on corners).

* ``convergence_rate``: share of seeded runs on both bundled hospitals (``--runs`` per map) in
  which global localization from an unknown pose anywhere in the start area has converged after
  3 s of simulated time, with no route (PICO only turns on the spot in LOCALIZATION FAILED):
  the position confirmed (certainty under ``localization.certain_below_m``) and the estimate
  within 5 cm and 2° of the simulator's ground truth. hospital2020 keeps its scenario's unknown
  objects (a box and a person in the corridor); hospital2019 has a fixed start in its scenario,
  so a 1 × 1 m start area around it is used.
  Target: at least 0.95.
* ``tracking_p95_m`` / ``tracking_p95_heading_deg``: 95th percentile of the position and heading
  error while the stack drives a scripted route through each hospital (uncertain odometry, a
  closed door, three unknown boxes beside the route), from the first confirmed pose on.
  Targets: 0.10 m and 3°; ``tracking_max_m`` must stay under 0.5 m (no divergence), and
  ``tracking_routes_done`` says the route was completed in every hospital (per hospital:
  ``tracking_route_done``); it must be.
* ``pf_ms_per_update``: mean CPU time of one filter run (:func:`run_filter`, single-threaded
  numpy) at the default particle count, best of three passes over every fifth scan of each
  tracking run (1000-beam simulator scans) against its own map, averaged over the maps. CPU
  rather than wall time, so other processes on a shared machine do not count. Target: at most
  1.5 ms.

    python bench/localization.py [--json] [--check] [--runs 50] [--skip-timing] [--maps A,B]

``--check`` exits 1 when a target is missed, with one line on stderr per missed figure (with
``--skip-timing`` only the convergence rate has a target).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
from _common import Target, finish, note, parser

from pico_replay.run.lockstep import simulate
from pico_stack.frames import LaserScan
from pico_stack.geometry import Pose2
from pico_stack.localization.filter import run_filter
from pico_stack.localization.model import FieldOfView, observed_corners
from pico_stack.maps.files import read_scenario
from pico_stack.maps.model import OdometryMode, Scenario, StaticObject
from pico_stack.params import Params
from pico_stack.stacks import StackSpec, build_stack

ROOT = Path(__file__).resolve().parent.parent
TARGET_RATE = 0.95
TARGET_P95_M = 0.10
TARGET_P95_DEG = 3.0
TARGET_MAX_M = 0.5
TARGET_MS = 1.5
CONVERGE_S = 3.0
POS_TOL_M = 0.05
HEADING_TOL_RAD = math.radians(2.0)

#: hospital2019's scenario starts at a fixed pose; global localization uses this area round it.
START_AREA_2019 = (3.0, 0.5, 4.0, 1.5)

#: Scripted routes (map frame, m): out of the start, through doors and along corridors.
ROUTES = {
    "hospital2020": (
        (5.3, -2.6), (4.9, -2.0), (3.5, -2.0), (3.5, 0.8), (4.9, 0.8), (5.6, 0.4),
        (4.9, 0.8), (3.5, 0.8), (3.5, -1.0), (2.0, -1.0), (1.2, -1.0),
    ),
    "hospital2019": (
        (3.5, 2.5), (3.5, 5.0), (5.5, 5.2), (5.5, 4.0), (5.5, 3.0), (5.5, 5.2), (3.5, 5.2),
        (3.5, 1.6), (2.2, 1.6), (1.2, 1.2),
    ),
}  # fmt: skip
#: Three unknown boxes per hospital, beside the route: (x, y, heading, length, width).
BOXES = {
    "hospital2020": (
        (6.2, -1.3, 0.0, 0.4, 0.4), (5.9, 1.3, 0.5, 0.4, 0.3), (1.0, -1.8, 0.0, 0.4, 0.3),
    ),
    "hospital2019": (
        (4.0, 3.5, 0.3, 0.3, 0.3), (0.6, 1.5, 0.0, 0.4, 0.3), (6.0, 5.8, 0.0, 0.4, 0.3),
    ),
}  # fmt: skip
#: Where each tracking run starts (map frame): inside the start area.
TRACK_START = {"hospital2020": Pose2(5.3, -3.8, 1.2), "hospital2019": Pose2(3.5, 1.0, 1.5708)}


def _scenario(name: str) -> Scenario:
    return read_scenario(ROOT / "maps" / f"{name}.scenario.json")


def _start_params(name: str) -> dict[str, str]:
    if name == "hospital2019":
        return {"localization.sampling.start_area": ",".join(map(str, START_AREA_2019))}
    return {}


def _error(est: Pose2 | None, truth: Pose2) -> tuple[float, float]:
    if est is None:
        return math.inf, math.inf
    return math.hypot(est.x - truth.x, est.y - truth.y), abs(
        math.remainder(est.a - truth.a, 2 * math.pi)
    )


def convergence(name: str, runs: int) -> list[bool]:
    """Whether each of ``runs`` seeded global localizations on ``name`` converged in 3 s."""
    base = _scenario(name)
    if name == "hospital2019":
        x0, y0, x1, y1 = START_AREA_2019
        region = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        base = dataclasses.replace(base, start=None, start_region=region)
    certain = Params().localization.certain_below_m
    out: list[bool] = []
    for i in range(runs):
        scenario = dataclasses.replace(base, seed=1000 + i)
        stack = build_stack(
            StackSpec("hospital", params=tuple(_start_params(name).items()), seed=i),
            known_map=scenario.map,
        )
        last = None
        for rec in simulate(scenario, stack, duration_s=CONVERGE_S, stop_on_collision=False):
            last = rec
        assert last is not None
        assert last.ground_truth is not None
        loc = stack.localization
        pos, head = _error(loc.estimate, last.ground_truth)
        ok = loc.certainty_m is not None and loc.certainty_m < certain
        out.append(ok and pos < POS_TOL_M and head < HEADING_TOL_RAD)
    return out


def tracking_scenario(name: str) -> Scenario:
    """``name``'s scenario with uncertain odometry, three boxes, the tracking start and its closed
    doors (hospital2020: doors 0 and 5; hospital2019, which has no doors, a door-sized box in
    a doorway)."""
    base = _scenario(name)
    boxes = tuple(
        StaticObject(np.array([x, y]), a, length, width) for x, y, a, length, width in BOXES[name]
    )
    if not base.map.doors:  # hospital2019 has none: a door-sized box closes an opening
        boxes += (StaticObject(np.array([1.25, 4.1]), 0.0, 0.9, 0.2),)
    return dataclasses.replace(
        base,
        start=TRACK_START[name],
        start_region=None,
        static_objects=(*base.static_objects, *boxes),
        odometry=OdometryMode.uncertain,
        time_limit_s=240.0,
    )


def tracking(name: str, seed: int = 7) -> tuple[list[float], list[float], list[LaserScan], bool]:
    """Position and heading errors from the first confirmed pose on, the scans seen, and
    whether the route was completed."""
    scenario = tracking_scenario(name)
    route = ",".join(f"{x},{y}" for x, y in ROUTES[name])
    params = {**_start_params(name), "hospital.route.waypoints": route}
    stack = build_stack(
        StackSpec("hospital", params=tuple(params.items()), seed=seed), known_map=scenario.map
    )
    pos: list[float] = []
    head: list[float] = []
    scans: list[LaserScan] = []
    started = False
    for rec in simulate(scenario, stack, stop_on_collision=False):
        if rec.tick.laser is not None:
            scans.append(rec.tick.laser)
        fsm = rec.trace.fsm
        started = started or (fsm is not None and fsm.state in ("DRIVE", "DONE"))
        if started and rec.ground_truth is not None:
            p, h = _error(stack.estimate, rec.ground_truth)
            pos.append(p)
            head.append(h)
        if fsm is not None and fsm.state == "DONE":
            return pos, head, scans, True
    return pos, head, scans, False


def pf_timing(scans: list[LaserScan], name: str, repeats: int = 3) -> float:
    """Mean ms of one :func:`run_filter` at the default particle count over ``scans``, with the
    sampling region of a tracked pose (the ellipse of the default minimum size)."""
    from pico_stack.localization.filter import SamplingRegion
    from pico_stack.localization.tracker import ParticleFilterLocalization
    from pico_stack.perception.split_merge import SplitMergePerception

    params = Params()
    scenario = tracking_scenario(name)
    loc = ParticleFilterLocalization(params.localization, np.random.default_rng(0))
    grid = loc.start(scenario.map).grid
    perceive = SplitMergePerception(params.hospital.perception)
    inputs = []
    for scan in scans:
        obs = observed_corners(perceive(scan).corners, params.localization.max_corner_range_m)
        if len(obs) >= params.localization.min_corners:
            fov = FieldOfView(
                -2.0, 2.0, min(scan.range_max, params.localization.max_corner_range_m)
            )
            inputs.append((obs, fov))
    region = SamplingRegion("ellipse", Pose2(3.5, 0.0, 0.0), 0.1, 0.05, 0.0, 0.05)
    rng = np.random.default_rng(1)
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        for obs, fov in inputs:
            run_filter(region, obs, grid, fov, params.localization, rng)
        best = min(best, (time.process_time() - t0) / max(len(inputs), 1) * 1000.0)
    return best


def _p95(values: list[float]) -> float:
    return float(np.percentile(values, 95)) if values else math.inf


def main() -> int:
    cli = parser(__doc__)
    cli.add_argument("--runs", type=int, default=50, help="convergence runs per map")
    cli.add_argument("--skip-timing", action="store_true", help="no tracking or timing")
    cli.add_argument(
        "--maps", default="hospital2020,hospital2019", help="comma-separated bundled hospitals"
    )
    args = cli.parse_args()
    names = tuple(n for n in args.maps.split(",") if n)
    unknown = sorted(set(names) - set(ROUTES))
    if unknown or not names or args.runs < 1:
        what = f"unknown map {unknown[0]!r}" if unknown else "need at least one map and run"
        note(f"bench/localization.py: {what}")
        return 2
    conv: dict[str, list[bool]] = {}
    for name in names:
        conv[name] = convergence(name, args.runs)
        note(f"bench/localization.py: {name}: {sum(conv[name])} of {args.runs} runs converged")
    all_conv = [ok for name in names for ok in conv[name]]
    result: dict[str, object] = {
        "convergence_rate": round(sum(all_conv) / len(all_conv), 4),
        "convergence_by_map": {n: round(sum(v) / len(v), 4) for n, v in conv.items()},
        "convergence_runs": len(all_conv),
        "target_convergence_rate": TARGET_RATE,
    }
    targets = [Target("convergence_rate", ">=", TARGET_RATE)]
    if not args.skip_timing:
        pos: list[float] = []
        head: list[float] = []
        done = {}
        cost: list[float] = []
        for name in names:
            p, h, s, ok = tracking(name)
            pos += p
            head += h
            done[name] = ok
            cost.append(pf_timing(s[::5], name))
            note(f"bench/localization.py: {name}: tracked {len(p)} ticks, route done {ok}")
        ms = float(np.mean(cost))
        p95, p95_deg = _p95(pos), math.degrees(_p95(head))
        worst = max(pos) if pos else math.inf
        result.update(
            {
                "tracking_p95_m": round(p95, 4),
                "tracking_p95_heading_deg": round(p95_deg, 3),
                "tracking_max_m": round(worst, 4),
                "tracking_route_done": done,
                "tracking_routes_done": all(done.values()),
                "target_tracking_p95_m": TARGET_P95_M,
                "target_tracking_p95_heading_deg": TARGET_P95_DEG,
                "target_tracking_max_m": TARGET_MAX_M,
                "pf_ms_per_update": round(ms, 4),
                "pf_particles": Params().localization.particles,
                "target_pf_ms_per_update": TARGET_MS,
            }
        )
        targets += [
            Target("tracking_p95_m", "<=", TARGET_P95_M),
            Target("tracking_p95_heading_deg", "<=", TARGET_P95_DEG),
            Target("tracking_max_m", "<=", TARGET_MAX_M),
            Target("tracking_routes_done", "==", True),
            Target("pf_ms_per_update", "<=", TARGET_MS),
        ]

    def human() -> None:
        for key, value in result.items():
            print(f"{key}: {value}")

    return finish(args, result, targets, human, script=__file__)


if __name__ == "__main__":
    sys.exit(main())
