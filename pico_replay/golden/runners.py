"""Run the checks of a golden suite: in this process, in worker processes, or as Ray tasks.

Every runner returns the results in the order of the logs given (the suite sorts them by name), so
``--jobs N`` and ``--ray`` give exactly what ``--jobs 1`` gives: each check is a pure function of
the log, its tolerance file, the overrides and the working tree.

Worker processes come from a ``forkserver`` context where the platform has one, else ``spawn``:
never ``fork``, which would copy whatever state (threads, open logs) the caller holds.

Ray tasks (optional extra ``ray``) run on an existing cluster, or on a local instance for the
address ``local``. Each task gets the log and its tolerance file as bytes and checks a private copy,
so the cluster's nodes need this package installed but not the suite's folder; paths in messages
are mapped back to the caller's.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from itertools import repeat
from pathlib import Path
from typing import Any

from pico_replay.diff import Verdict, find_tolerance_file
from pico_replay.golden.check import LogResult, check_log
from pico_replay.golden.suite import GoldenError, Revision, working_revision

__all__ = ["SuiteResult", "run_checks"]

#: Exit code of a suite: any error beats any regression (DESIGN.md exit codes).
_ORDER = (Verdict.ERROR, Verdict.REGRESSION, Verdict.PASS)


@dataclass(frozen=True, slots=True)
class SuiteResult:
    """The results of a suite, ordered by log name, and the working tree they were checked on."""

    results: tuple[LogResult, ...]
    working: Revision
    params: tuple[tuple[str, str], ...] = ()

    @property
    def verdict(self) -> Verdict:
        found = {r.verdict for r in self.results}
        return next((v for v in _ORDER if v in found), Verdict.ERROR)

    @property
    def exit_code(self) -> int:
        """4 if the stack of any log crashed, else 3 any error, 1 any regression, 0 all pass."""
        if any(r.crashed for r in self.results):
            return 4
        return {Verdict.PASS: 0, Verdict.REGRESSION: 1, Verdict.ERROR: 3}[self.verdict]

    def totals(self) -> dict[str, int]:
        counts = {v.value: 0 for v in (Verdict.PASS, Verdict.REGRESSION, Verdict.ERROR)}
        for r in self.results:
            counts[r.verdict.value] += 1
        return {"logs": len(self.results), **counts}

    def summary_line(self) -> str:
        t = self.totals()
        return (
            f"{t['logs']} golden logs: {t['pass']} passed, {t['regression']} regressed, "
            f"{t['error']} errors"
        )

    def to_json(self) -> dict[str, Any]:
        """One JSON object: per-log results (``report.to_json`` under ``diff``) and totals."""
        return {
            "verdict": self.verdict.value,
            "exit_code": self.exit_code,
            "totals": self.totals(),
            "working_tree": {"git_commit": self.working.commit, "git_dirty": self.working.dirty},
            "overrides": [f"{k}={v}" for k, v in self.params],
            "logs": [r.to_json(self.working) for r in self.results],
        }


def _process_context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _check(
    log: Path, params: tuple[tuple[str, str], ...], trust_log: bool, allow_incomplete: bool
) -> LogResult:
    return check_log(log, params, trust_log, allow_incomplete=allow_incomplete)


def _in_processes(
    logs: Sequence[Path],
    params: tuple[tuple[str, str], ...],
    jobs: int,
    trust_log: bool,
    allow_incomplete: bool,
) -> Iterator[LogResult]:
    workers = min(jobs, len(logs))
    with ProcessPoolExecutor(max_workers=workers, mp_context=_process_context()) as pool:
        yield from pool.map(
            _check, logs, repeat(params), repeat(trust_log), repeat(allow_incomplete)
        )


def check_log_data(
    name: str,
    data: bytes,
    tolerance: tuple[str, bytes] | None,
    params: tuple[tuple[str, str], ...],
    trust_log: bool = False,
    allow_incomplete: bool = False,
) -> LogResult:
    """Check a golden log given as bytes (with its tolerance file's name and bytes), in a private
    temporary folder: what a Ray task runs."""
    with tempfile.TemporaryDirectory(prefix="pico-golden-") as tmp:
        log = Path(tmp) / name
        log.write_bytes(data)
        if tolerance is not None:
            (Path(tmp) / tolerance[0]).write_bytes(tolerance[1])
        return check_log(log, params, trust_log, allow_incomplete=allow_incomplete)


def _relocate(result: LogResult, original: Path) -> LogResult:
    """``result`` of a private copy, with the copy's folder in messages mapped to ``original``'s."""
    folder = str(result.path.parent)

    def fix(text: str) -> str:
        return text.replace(folder, str(original.parent))

    diff = dataclasses.replace(
        result.diff,
        errors=tuple(fix(e) for e in result.diff.errors),
        incomplete=fix(result.diff.incomplete) if result.diff.incomplete is not None else None,
    )
    error = fix(result.error) if result.error is not None else None
    return dataclasses.replace(result, path=original, diff=diff, error=error)


def _on_ray(
    logs: Sequence[Path],
    params: tuple[tuple[str, str], ...],
    address: str,
    trust_log: bool,
    allow_incomplete: bool,
) -> Iterator[LogResult]:
    try:
        import ray
    except ImportError:
        raise GoldenError(
            "--ray needs Ray, which is not installed: pip install 'pico-replay[ray]'"
        ) from None
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(check_log_data)
        refs = []
        for log in logs:
            tol = find_tolerance_file(log)
            shipped = (tol.name, tol.read_bytes()) if tol is not None else None
            refs.append(
                task.remote(
                    log.name, log.read_bytes(), shipped, params, trust_log, allow_incomplete
                )
            )
        for log, ref in zip(logs, refs, strict=True):
            yield _relocate(ray.get(ref), log)
    finally:
        if started:
            ray.shutdown()


def run_checks(
    logs: Sequence[Path],
    params: Iterable[tuple[str, str]] = (),
    *,
    jobs: int = 1,
    ray_address: str | None = None,
    working: Revision | None = None,
    on_result: Callable[[LogResult], None] | None = None,
    trust_log: bool = False,
    allow_incomplete: bool = False,
) -> SuiteResult:
    """Check every log of ``logs`` (with parameter overrides ``params``) and collect the results
    in the order given; ``on_result`` sees each result as soon as it (and every earlier one) is
    ready. ``jobs`` > 1 uses that many worker processes; ``ray_address`` runs Ray tasks instead.
    ``trust_log`` lets the logs' specs name import paths (see :func:`check_log`).
    An incomplete log is an error unless ``allow_incomplete``."""
    if jobs < 1:
        raise GoldenError(f"--jobs {jobs}: expected at least 1")
    overrides = tuple(params)
    if ray_address is not None:
        stream: Iterable[LogResult] = _on_ray(
            logs, overrides, ray_address, trust_log, allow_incomplete
        )
    elif jobs > 1 and len(logs) > 1:
        stream = _in_processes(logs, overrides, jobs, trust_log, allow_incomplete)
    else:
        stream = (_check(log, overrides, trust_log, allow_incomplete) for log in logs)
    results: list[LogResult] = []
    for result in stream:
        results.append(result)
        if on_result is not None:
            on_result(result)
    return SuiteResult(tuple(results), working or working_revision(), overrides)
