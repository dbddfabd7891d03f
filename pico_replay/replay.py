"""Replay a log through any version of the stack, open- or closed-loop, in lockstep.

Open-loop (the default) feeds the recorded tick schedule (``/pico/tick``: which laser and odometry
message each control tick consumed) to a stack built from a :class:`~pico_stack.stacks.StackSpec`,
as fast as the stack runs, and collects its commands and traces. The recorded inputs, ground truth
and simulator events are carried over unchanged, so a replay log is a complete log. Closed-loop
rebuilds the scenario from the log's attachments and re-simulates it with the candidate, which
answers "what would have happened" rather than "what would have been computed".

A side of a comparison is a :class:`Side`: the stack spec recorded in the log with optional
overrides (another stack, components, parameters, seed), built from the working tree or from a git
revision. A revision is checked out into a temporary ``git worktree``; its ``pico_stack`` package
is put first on ``PYTHONPATH`` of a subprocess running this tool's own ``pico replay``, which
writes the side's log; the worktree is removed afterwards. The tool (log format, simulator) is
therefore always the current one and only the robot software comes from the revision, the way
openpilot's process replay pins reference outputs to a commit and runs the current process code.

The window (``--from``/``--to``) selects which ticks are kept; the stack state before the window is
built by a warm-up that is explicit: ``full`` feeds every tick from the start of the log, ``none``
starts the stack cold at the window's first tick, ``S`` seconds feeds the ``S`` seconds before it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import deque
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pico_stack
from pico_replay.errors import LogError, PicoError
from pico_replay.log import schema
from pico_replay.log.metadata import SOURCE_INCOMPLETE, RunMetadata, Source, git_revision
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from pico_replay.run.guard import build_guarded
from pico_replay.run.lockstep import simulate
from pico_replay.run.records import Outcome, Stack, TickRecord
from pico_replay.run.timing import ComputeTime, StepTiming
from pico_replay.timing import COMPUTE_TIME_FIELD, replay_cost, timed
from pico_stack.frames import Trace
from pico_stack.maps.model import Scenario, VectorMap, WaypointGraph
from pico_stack.maps.scenario_json import scenario_from_dict
from pico_stack.maps.vector_json import parse_vector_map
from pico_stack.maps.waypoints_json import parse_waypoints
from pico_stack.stacks import StackSpec

__all__ = [
    "KnownWorld",
    "ReplayError",
    "Side",
    "SideRun",
    "TimePoint",
    "Window",
    "checkout",
    "first_difference",
    "known_world",
    "replay_ticks",
    "resolve_revision",
    "resolve_spec",
    "run_side",
]


class ReplayError(PicoError):
    """A replay cannot be set up as asked (bad window, unusable revision, not a sim log)."""


class RevisionError(ReplayError):
    """The subprocess that ran a revision's stack failed; ``exit_code`` is the one it gave."""


class UntrustedSpecError(ReplayError):
    """A log's stack spec names an import path (``module:attr``) that nobody asked to run.

    A log is data: importing what it names would run any code that comes with it (a ``.py``
    beside a golden log is importable from the working folder). Only the user's own command line
    (``--stack``, ``--component``) or an explicit ``--trust-log`` may name code to import."""


# -- window -------------------------------------------------------------------------------------

_TIME_POINT = re.compile(r"^\s*(?P<value>\d+(\.\d*)?|\.\d+)\s*(?P<unit>s|t)?\s*$")


@dataclass(frozen=True, slots=True)
class TimePoint:
    """A position in a log: seconds from its first tick, or a tick index."""

    seconds: float | None = None
    tick: int | None = None

    @classmethod
    def parse(cls, text: str, option: str) -> TimePoint:
        """``12.5`` or ``12.5s`` (seconds from the first tick) or ``250t`` (tick index)."""
        match = _TIME_POINT.match(text)
        if match is None:
            raise ReplayError(f"{option} {text!r}: expected seconds (12.5, 12.5s) or a tick (250t)")
        if match["unit"] == "t":
            if "." in match["value"]:
                raise ReplayError(f"{option} {text!r}: a tick index is a whole number")
            return cls(tick=int(match["value"]))
        return cls(seconds=float(match["value"]))

    def text(self) -> str:
        """This point as the option value that gives it (``250t``, ``12.5``)."""
        return f"{self.tick}t" if self.tick is not None else f"{self.seconds:g}"

    def reached(self, record: TickRecord, first_ns: int) -> bool:
        """Whether ``record`` is at or after this point."""
        if self.tick is not None:
            return record.tick.index >= self.tick
        assert self.seconds is not None
        return record.tick.t_ns - first_ns >= round(self.seconds * 1e9)


@dataclass(frozen=True, slots=True)
class Window:
    """Which ticks a replay keeps (``start`` inclusive, ``end`` exclusive) and how the stack is
    warmed up before ``start``: ``"full"`` from the log's first tick, ``"none"`` cold, or a number
    of seconds."""

    start: TimePoint | None = None
    end: TimePoint | None = None
    warmup: str = "full"

    def __post_init__(self) -> None:
        if self.warmup not in ("full", "none"):
            try:
                seconds = float(self.warmup)
                if not math.isfinite(seconds) or seconds < 0:
                    raise ValueError
            except ValueError:
                raise ReplayError(
                    f"--warmup {self.warmup!r}: expected full, none or a finite number of "
                    "seconds >= 0"
                ) from None
        start, end = self.start, self.end
        if start is not None and end is not None:
            empty = (
                start.tick is not None and end.tick is not None and end.tick <= start.tick
            ) or (
                start.seconds is not None
                and end.seconds is not None
                and end.seconds <= start.seconds
            )
            if empty:
                raise ReplayError(
                    f"--from {start.text()} --to {end.text()}: the window is empty (--to is "
                    "exclusive and must come after --from)"
                )

    def to_args(self) -> list[str]:
        """The CLI options that express this window (for a revision's subprocess)."""
        args: list[str] = []
        for option, point in (("--from", self.start), ("--to", self.end)):
            if point is not None:
                args += [option, f"{point.tick}t" if point.tick is not None else f"{point.seconds}"]
        return [*args, "--warmup", self.warmup]


# -- the stack of a side ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Side:
    """One side of a comparison: the log's recorded spec with these overrides, from the working
    tree (``rev`` None) or from git revision ``rev`` of ``repo``."""

    stack: str | None = None
    components: tuple[tuple[str, str], ...] = ()
    params: tuple[tuple[str, str], ...] = ()
    seed: int | None = None
    rev: str | None = None
    repo: Path | None = None
    trust_log: bool = False  # let the log's spec name import paths (``--trust-log``)

    @property
    def overridden(self) -> bool:
        return bool(self.stack or self.components or self.params or self.seed is not None)

    def label(self) -> str:
        parts = [f"rev {self.rev}" if self.rev else "working tree"]
        parts += [f"--stack {self.stack}"] if self.stack else []
        parts += [f"--component {k}={v}" for k, v in self.components]
        parts += [f"--set {k}={v}" for k, v in self.params]
        parts += [f"--seed {self.seed}"] if self.seed is not None else []
        return " ".join(parts)

    def to_args(self) -> list[str]:
        """The CLI options of the overrides (for a revision's subprocess)."""
        args: list[str] = []
        if self.stack:
            args += ["--stack", self.stack]
        for kind, ref in self.components:
            args += ["--component", f"{kind}={ref}"]
        for key, value in self.params:
            args += ["--set", f"{key}={value}"]
        if self.seed is not None:
            args += ["--seed", str(self.seed)]
        if self.trust_log:
            args += ["--trust-log"]
        return args


def resolve_spec(
    recorded: Mapping[str, object] | None, side: Side, log: Path, *, overridable: bool = True
) -> StackSpec:
    """The spec of ``side``: the log's recorded spec with the side's overrides on top.

    Raises :class:`UntrustedSpecError` when the log's spec names an import path that the side
    does not override, unless ``side.trust_log``; ``overridable`` says whether the command has
    ``--stack``/``--component`` to suggest in that error."""
    if recorded is None:
        if not side.stack:
            raise ReplayError(
                f"{log}: records no stack spec (an imported robot log?); name one with --stack"
            )
        base = StackSpec(stack=side.stack)
    else:
        base = StackSpec.from_dict(recorded)
        if not side.trust_log:
            _refuse_import_paths(base, side, log, overridable)
    return StackSpec(
        stack=side.stack or base.stack,
        components=(*base.components, *side.components),
        params=(*base.params, *side.params),
        seed=base.seed if side.seed is None else side.seed,
    )


def _refuse_import_paths(recorded: StackSpec, side: Side, log: Path, overridable: bool) -> None:
    """Raise :class:`UntrustedSpecError` for the first import path of ``recorded`` (the log's
    spec) that ``side`` does not replace by a choice of the user's own."""
    named = [] if side.stack else [("stack", recorded.stack)]
    overridden = {kind for kind, _ in side.components}
    named += [(kind, ref) for kind, ref in recorded.components if kind not in overridden]
    for kind, ref in named:
        if ":" not in ref:
            continue  # a built-in or registered name: resolved through the registry only
        what, option = (
            ("the stack", f"--stack {ref}")
            if kind == "stack"
            else (f"the {kind} component", f"--component {kind}={ref}")
        )
        how = f"pass {option} or --trust-log" if overridable else "pass --trust-log to run it"
        raise UntrustedSpecError(
            f"{log}: the log names {what} {ref!r}, an import path; a log is data and is not "
            f"run: {how}"
        )


@dataclass(frozen=True, slots=True)
class KnownWorld:
    """What a log's attachments give a stack and the simulator: the map, the waypoint graph and,
    for simulated runs, the scenario."""

    vector_map: VectorMap | None = None
    waypoints: WaypointGraph | None = None
    scenario: Scenario | None = None

    @property
    def mission(self) -> tuple[int, ...]:
        return self.scenario.cabinet_order if self.scenario is not None else ()


def known_world(reader: LogReader) -> KnownWorld:
    """Rebuild the map, waypoint graph and scenario from the log's attachments (each optional)."""
    attachments = reader.attachments()
    where = str(reader.path)
    try:
        vector_map = (
            parse_vector_map(attachments["map.json"], f"{where}:map.json")
            if "map.json" in attachments
            else None
        )
        waypoints = (
            parse_waypoints(attachments["waypoints.json"], f"{where}:waypoints.json")
            if "waypoints.json" in attachments
            else None
        )
        scenario = None
        if "scenario.json" in attachments and vector_map is not None:
            data = json.loads(attachments["scenario.json"])
            scenario = scenario_from_dict(data, vector_map, waypoints, f"{where}:scenario.json")
    except json.JSONDecodeError as err:
        raise LogError(f"{where}: attachment scenario.json is not JSON: {err}") from err
    except PicoError as err:
        raise LogError(f"attachment of {err}") from err
    return KnownWorld(vector_map, waypoints, scenario)


def _build(spec: StackSpec, world: KnownWorld) -> Stack:
    """The stack of ``spec``, guarded: what it raises names the component and the tick."""
    return build_guarded(
        spec, known_map=world.vector_map, waypoints=world.waypoints, mission=world.mission
    )


# -- open loop ----------------------------------------------------------------------------------


def replay_ticks(
    records: Iterable[TickRecord], stack: Stack, window: Window | None = None
) -> Iterator[TickRecord]:
    """Feed ``records``' ticks to ``stack`` in order; yield the ticks of ``window`` with the
    candidate's command and trace (inputs, ground truth and events carried over)."""
    win = window or Window()
    horizon_ns = None if win.warmup in ("full", "none") else round(float(win.warmup) * 1e9)
    first_ns: int | None = None
    started = win.start is None
    held: deque[TickRecord] = deque()  # the last `horizon_ns` of ticks before the window
    for record in records:
        first_ns = record.tick.t_ns if first_ns is None else first_ns
        if win.end is not None and win.end.reached(record, first_ns):
            return
        if not started:
            assert win.start is not None
            if not win.start.reached(record, first_ns):
                if win.warmup == "full":
                    stack.step(record.tick)
                elif horizon_ns is not None:
                    held.append(record)
                    while record.tick.t_ns - held[0].tick.t_ns > horizon_ns:
                        held.popleft()
                continue
            started = True
            for old in held:
                if horizon_ns is not None and record.tick.t_ns - old.tick.t_ns <= horizon_ns:
                    stack.step(old.tick)
            held.clear()
        command, trace = stack.step(record.tick)
        timing = _timing(stack, record)
        yield dataclasses.replace(record, command=command, trace=trace, timing=timing)


def _timing(stack: Stack, record: TickRecord) -> StepTiming | None:
    """The candidate's measured step, charged what the recorded tick was charged (open loop
    keeps the recorded schedule, so the log's compute-time model still describes it)."""
    timing = getattr(stack, "last_timing", None)
    if not isinstance(timing, StepTiming):
        return None
    cost = record.timing.cost_ns if record.timing is not None else 0
    return timing._replace(cost_ns=cost) if cost else timing


# -- one side, in process or from a revision ----------------------------------------------------


@dataclass(frozen=True, slots=True)
class SideRun:
    """What one side produced: its ticks, the spec it ran, its outcome (closed loop) and a label;
    ``incomplete`` says why the log it came from is incomplete (read with ``allow_incomplete``)."""

    records: list[TickRecord]
    spec: dict[str, object]
    outcome: Outcome | None
    label: str
    revision: str | None = None
    warmup_ticks: int = 0
    incomplete: str | None = None


def _replay_metadata(
    recorded: RunMetadata,
    spec: StackSpec,
    *,
    mode: str,
    log: Path,
    rev: str | None,
    incomplete: str | None = None,
) -> RunMetadata:
    commit, dirty = (rev, False) if rev else git_revision(Path(pico_stack.__file__).parent)
    extra = dict(recorded.extra)
    extra["replay_of"] = log.name
    extra["replay_mode"] = mode
    if incomplete is not None and SOURCE_INCOMPLETE not in extra:
        extra[SOURCE_INCOMPLETE] = incomplete  # (a log made from one keeps the first reason)
    if recorded.stack is not None:
        extra["recorded_stack"] = json.dumps(recorded.stack, sort_keys=True, separators=(",", ":"))
    if recorded.git_commit is not None:
        extra["recorded_git_commit"] = recorded.git_commit
    return dataclasses.replace(
        recorded,
        stack=spec.to_dict(),
        seed=spec.seed,
        git_commit=commit,
        git_dirty=dirty,
        extra=extra,
    )


def run_in_process(
    log: Path,
    side: Side,
    *,
    closed_loop: bool = False,
    window: Window | None = None,
    out: Path | None = None,
    force: bool = False,
    allow_incomplete: bool = False,
    compute_time: ComputeTime | None = None,
) -> SideRun:
    """Run ``side`` (working tree) on ``log``; write its log to ``out`` when given.

    An incomplete log raises :class:`~pico_replay.errors.IncompleteLogError` unless
    ``allow_incomplete``; then the log written says it was made from an incomplete log. A
    closed-loop run charges ``compute_time`` per step, by default what the log's own steps were
    charged (:func:`pico_replay.timing.replay_cost`)."""
    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        metadata = reader.metadata()
        spec = resolve_spec(metadata.stack, side, log)
        world = known_world(reader)
        stack: Stack = timed(_build(spec, world))
        if closed_loop:
            cost = replay_cost(log, metadata, compute_time)
            metadata = dataclasses.replace(
                metadata, extra={**metadata.extra, COMPUTE_TIME_FIELD: str(cost.model)}
            )
            if metadata.source is not Source.sim or world.scenario is None:
                raise ReplayError(
                    f"{log}: --closed-loop needs a simulated log with its scenario attached"
                )
            if window is not None and (window.start is not None or window.end is not None):
                raise ReplayError("--from/--to apply to open-loop replay only")
            sim = simulate(
                world.scenario,
                stack,
                seed=spec.seed,
                duration_s=_recorded_duration(metadata),
                compute=cost,
            )
            records_iter: Iterator[TickRecord] = iter(sim)
        else:
            sim = None
            records_iter = replay_ticks(reader.ticks(), stack, window)
        mode = "closed-loop" if closed_loop else "open-loop"
        # Every tick is read before the log is written, so that its metadata can say whether the
        # log it comes from turned out to be incomplete (a missing tick shows only when read).
        records = list(records_iter)
        incomplete = reader.incomplete_reason
        outcome = sim.outcome if sim is not None else None
        if out is not None:
            meta = _replay_metadata(
                metadata, spec, mode=mode, log=log, rev=side.rev, incomplete=incomplete
            )
            with LogWriter(
                out, metadata=meta, attachments=reader.attachments(), force=force
            ) as writer:
                try:
                    for record in records:
                        writer.write_tick(record)
                    # Open loop: the inputs, and so the run that happened, are the recorded ones.
                    writer.close(sim.outcome if sim is not None else reader.summary().outcome)
                except BaseException:
                    writer.discard()  # a replay is derived data: a failed one leaves nothing
                    raise
                outcome = writer.outcome if sim is not None else None
    return SideRun(records, spec.to_dict(), outcome, side.label(), side.rev, incomplete=incomplete)


def _recorded_duration(metadata: RunMetadata) -> float | None:
    """The ``--duration`` a simulated log was recorded with (re-simulations end at it too)."""
    text = metadata.extra.get("duration_s")
    return float(text) if text else None


def repository_of_stack() -> Path:
    """The git work tree that holds the imported ``pico_stack`` (for ``--rev``)."""
    here = Path(pico_stack.__file__).resolve().parent
    try:
        top = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--show-toplevel"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError) as err:
        raise ReplayError(
            f"{here}: pico_stack is not inside a git repository; give --repo for --rev"
        ) from err
    return Path(top)


def _git(root: Path, *args: str) -> str:
    try:
        return subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, check=True
        ).stdout.strip()
    except FileNotFoundError as err:
        raise ReplayError("--rev needs git on PATH") from err
    except subprocess.CalledProcessError as err:
        last = (err.stderr or err.stdout or "").strip().splitlines()
        raise ReplayError(
            f"{root}: git {' '.join(args[:2])}: {last[-1] if last else 'failed'}"
        ) from err


def resolve_revision(rev: str, repo: Path | None = None) -> str:
    """The commit id ``rev`` names in ``repo`` (default: the repository of ``pico_stack``)."""
    root = repo or repository_of_stack()
    if not root.is_dir():
        raise ReplayError(f"--repo {root}: no such folder")
    try:
        _git(root, "rev-parse", "--git-dir")
    except ReplayError:
        raise ReplayError(f"--repo {root}: not a git repository") from None
    try:
        return _git(root, "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}")
    except ReplayError:
        raise ReplayError(f"{root}: no such revision {rev!r}") from None


@contextlib.contextmanager
def checkout(rev: str, repo: Path | None = None) -> Iterator[tuple[Path, str]]:
    """Check ``rev`` out into a temporary worktree; yield ``(PYTHONPATH entry, commit)``.

    The entry is a folder holding only a ``pico_stack`` link into the worktree, so the
    subprocess imports the revision's robot software and this tool's own ``pico_replay``.
    """
    root = repo or repository_of_stack()
    commit = resolve_revision(rev, root)

    def git(*args: str) -> str:
        return _git(root, *args)

    tmp = Path(tempfile.mkdtemp(prefix="pico-rev-"))
    tree = tmp / "tree"
    try:
        git("worktree", "add", "--detach", str(tree), commit)
        if not (tree / "pico_stack" / "__init__.py").is_file():
            raise ReplayError(f"revision {rev} ({commit[:10]}) has no pico_stack package")
        shim = tmp / "path"
        shim.mkdir()
        (shim / "pico_stack").symlink_to(tree / "pico_stack", target_is_directory=True)
        yield shim, commit
    finally:
        with contextlib.suppress(ReplayError):
            git("worktree", "remove", "--force", str(tree))
        shutil.rmtree(tmp, ignore_errors=True)
        with contextlib.suppress(ReplayError):
            git("worktree", "prune")


def run_from_revision(
    log: Path,
    side: Side,
    *,
    closed_loop: bool = False,
    window: Window | None = None,
    out: Path | None = None,
    force: bool = False,
    allow_incomplete: bool = False,
    compute_time: ComputeTime | None = None,
) -> SideRun:
    """Run ``side`` with the stack of revision ``side.rev`` in a subprocess; read its log back."""
    assert side.rev is not None
    with checkout(side.rev, side.repo) as (shim, commit), tempfile.TemporaryDirectory() as tmp:
        target = out if out is not None else Path(tmp) / "side.mcap"
        # -P: no current directory on sys.path, so the revision's pico_stack comes first.
        args = [sys.executable, "-P", "-m", "pico_replay", "replay", str(log.resolve())]
        args += ["-o", str(target.resolve())]
        args += side.to_args() + (window or Window()).to_args()
        args += ["--closed-loop"] if closed_loop else []
        args += ["--allow-incomplete"] if allow_incomplete else []
        args += ["--compute-time", str(compute_time)] if compute_time is not None else []
        args += ["--force"] if force or out is None else []
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(shim), *filter(None, [env.get("PYTHONPATH")])])
        done = subprocess.run(args, capture_output=True, text=True, env=env, check=False)
        if done.returncode != 0:
            lines = (done.stderr or done.stdout).strip().splitlines()
            error = RevisionError(
                f"the stack of revision {side.rev} ({commit[:10]}) failed: "
                f"{lines[-1].removeprefix('error: ') if lines else f'exit code {done.returncode}'}"
            )
            # Its own exit code when it is one of ours (2 usage, 3 input, 4 crash); else a crash.
            error.exit_code = done.returncode if done.returncode in (2, 3, 4) else 4
            raise error
        with LogReader(target, allow_incomplete=allow_incomplete) as reader:
            records = list(reader.ticks())
            meta = reader.metadata()
            outcome = reader.summary().outcome if closed_loop else None
            incomplete = meta.extra.get(SOURCE_INCOMPLETE) or reader.incomplete_reason
    return SideRun(
        records, dict(meta.stack or {}), outcome, side.label(), commit, incomplete=incomplete
    )


def run_side(
    log: Path,
    side: Side,
    *,
    closed_loop: bool = False,
    window: Window | None = None,
    out: Path | None = None,
    force: bool = False,
    allow_incomplete: bool = False,
    compute_time: ComputeTime | None = None,
) -> SideRun:
    """Run one side on ``log``: in process for the working tree, in a subprocess for a revision.

    An incomplete log raises :class:`~pico_replay.errors.IncompleteLogError` unless
    ``allow_incomplete``; then :attr:`SideRun.incomplete` says why it is incomplete.
    ``compute_time`` overrides the compute-time model of a closed-loop run."""
    runner = run_from_revision if side.rev else run_in_process
    return runner(
        log,
        side,
        closed_loop=closed_loop,
        window=window,
        out=out,
        force=force,
        allow_incomplete=allow_incomplete,
        compute_time=compute_time,
    )


def recorded_side(
    log: Path,
    window: Window | None = None,
    *,
    allow_incomplete: bool = False,
    commands_only: bool = False,
) -> SideRun:
    """The log's own recorded ticks as a side (the default baseline), within ``window``.

    A log without stack outputs (an imported robot log) is refused, unless ``commands_only``:
    then its recorded commands are what a replay is held to (``--check --stack``)."""
    win = window or Window()
    with LogReader(log, allow_incomplete=allow_incomplete) as reader:
        metadata = reader.metadata()
        reader.require(topics=[schema.TICK])
        stack_outputs = any(topic.startswith("/stack/") for topic in reader.summary().topics)
        if not stack_outputs and not commands_only:
            raise LogError(
                f"{log}: records no stack outputs to compare with (an imported robot log?); "
                "compare two versions instead, e.g. --baseline-rev HEAD"
            )
        records: list[TickRecord] = []
        first_ns: int | None = None
        for record in reader.ticks():
            first_ns = record.tick.t_ns if first_ns is None else first_ns
            if win.end is not None and win.end.reached(record, first_ns):
                break
            if win.start is None or win.start.reached(record, first_ns):
                records.append(record)
        outcome = reader.summary().outcome
        incomplete = reader.incomplete_reason
    return SideRun(records, dict(metadata.stack or {}), outcome, "recorded", incomplete=incomplete)


# -- self-check ---------------------------------------------------------------------------------


def first_difference(a: object, b: object, path: str = "") -> str | None:
    """The dotted path of the first field where ``a`` and ``b`` differ, or ``None`` if equal.

    Floats compare by bit pattern (so ``-0.0 != 0.0`` and NaN equals the same NaN): a self-check
    asks for identical output, not close output."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return path or "<record>"
        for f in dataclasses.fields(a):
            found = first_difference(getattr(a, f.name), getattr(b, f.name), _join(path, f.name))
            if found is not None:
                return found
        return None
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a_arr, b_arr = np.asarray(a), np.asarray(b)
        same = (
            a_arr.shape == b_arr.shape
            and a_arr.dtype == b_arr.dtype
            and a_arr.tobytes() == b_arr.tobytes()
        )
        return None if same else path
    if isinstance(a, float) and isinstance(b, float):
        return None if np.float64(a).tobytes() == np.float64(b).tobytes() else path
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        if len(a) != len(b):
            return path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = first_difference(x, y, f"{path}[{i}]")
            if found is not None:
                return found
        return None
    return None if a == b else path


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


@dataclass(frozen=True, slots=True)
class CheckResult:
    """Outcome of ``--check``: ``ticks`` compared; the first differing tick and the dotted path
    ``where`` of its first differing field, if any; ``missing`` says when tick counts differ."""

    ticks: int
    tick: int | None = None
    where: str | None = None
    recorded: str = ""
    replayed: str = ""
    missing: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return self.tick is None and not self.missing and self.ticks > 0


def self_check(recorded: Sequence[TickRecord], replayed: Sequence[TickRecord]) -> CheckResult:
    """Compare a log's recorded commands and traces with a replay of its own spec, exactly.

    A log that recorded no trace at all (an imported robot run: only its commands) is compared
    on its commands alone, so ``--check --stack S`` asks whether ``S`` reproduces what the robot
    sent."""
    missing: tuple[str, ...] = ()
    if len(recorded) != len(replayed):
        missing = (f"recorded {len(recorded)} ticks, replay produced {len(replayed)}",)
    empty = Trace()
    fields: tuple[str, ...] = ("command", "trace")
    if all(record.trace == empty for record in recorded):
        fields = ("command",)
    for old, new in zip(recorded, replayed, strict=False):
        for name in fields:
            where = first_difference(getattr(old, name), getattr(new, name), name)
            if where is not None:
                return CheckResult(
                    len(recorded),
                    old.tick.index,
                    where,
                    _value_at(old, where),
                    _value_at(new, where),
                    missing,
                )
    return CheckResult(len(recorded), missing=missing)


def _value_at(record: TickRecord, path: str) -> str:
    value: object = record
    for part in re.split(r"\.|(?=\[)", path):
        if not part:
            continue
        index = part.startswith("[")
        value = value[int(part[1:-1])] if index else getattr(value, part, None)  # type: ignore[index]
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
