"""Every command against a corpus of bad input: one table of cases, one parametrised test.

The corpus is made here, once per module: a short simulated log and its tolerance file, logs
whose metadata names import paths (a module beside them that leaves a marker when imported),
a golden folder, a ROS 2 bag, a map, scenarios, a folder, damaged logs, and, when the tests run
as root and may mount, a read-only folder and a full 64 KiB tmpfs (else a read-only folder by
``chmod``, or those rows are skipped).

Each :class:`Case` is a command line (``{name}`` placeholders: :meth:`Corpus.places`), the exit
code and a fragment of stderr it must give, and how to run it: in process through
``typer.testing.CliRunner``, or as ``python -m pico_replay`` with the corpus as working folder
(the folder ``python -m`` puts on ``sys.path``) for signals, a closed stdout and the import
attack. Every case is checked for what the users were promised (HELPER_RULES, DESIGN.md): no
traceback on stderr, the documented exit code, exactly one ``error:`` line for a failure,
nothing lost (every corpus file byte-identical afterwards, no new file but those the case
names, no ``.part`` or temporary file left anywhere).

Other readers' bad input goes in as rows: a truncated log for the log reader, a broken map or
scenario for the map readers (a few such rows that already pass are here to prove the harness).
"""

from __future__ import annotations

import hashlib
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_replay.log.reader import LogReader
from pico_replay.log.writer import LogWriter
from tests.pico_replay.log.bag_support import MS, STRING, Kind, Messages, Msg
from tests.pico_replay.log.bag_support import write as bag_write
from tests.pico_replay.log.log_support import incomplete_copy, synthetic_records, write_log
from tests.pico_stack.maps.heightmap_support import hospital_image, write_image

ROOT = Path(__file__).resolve().parents[3]
MAPS = ROOT / "maps"

#: Imported only when a log's spec is obeyed: its import leaves the marker ``IMPORTED``.
EVIL_MODULE = "pico_corpus_evil"
EVIL_SOURCE = '''"""Named by crafted logs; must never be imported unless the user asks."""
from pathlib import Path

Path(__file__).with_name("IMPORTED").write_text("imported")

from pico_stack.stacks.build import build_escape_stack as stack  # noqa: E402
from pico_stack.stacks.components import split_merge_perception as perception  # noqa: E402
'''

#: Stacks and components the user names on the command line (allowed: the user asked).
TOOLS_MODULE = "pico_corpus_tools"
#: What the slow stack of :data:`TOOLS_SOURCE` creates when it starts stepping.
SLOW_STARTED = "{tmpdir}/pico-corpus-slow-{pid}"
TOOLS_SOURCE = '''"""Stacks and components for the corpus, named on the command line."""
import os
import tempfile
import time

from pico_stack.stacks.build import build_escape_stack


def boom(params, rng):
    def perceive(scan):
        return 1 / 0
    return perceive


class _Slow:
    """Steps slowly, and says it has begun: a file named after the process in the temporary
    folder (a replay computes every tick before it writes its log, so no output file shows
    that the work is under way)."""

    def __init__(self, inner):
        self.inner = inner
        self.started = False

    def step(self, tick):
        if not self.started:
            self.started = True
            marker = os.path.join(tempfile.gettempdir(), f"pico-corpus-slow-{os.getpid()}")
            open(marker, "w").close()
        time.sleep(0.05)
        return self.inner.step(tick)


def slow(ctx):
    return _Slow(build_escape_stack(ctx))


class _Broken:
    def step(self, tick):
        return None


def broken(ctx):
    return _Broken()
'''


@dataclass(frozen=True)
class Case:
    """One row of the table.

    ``argv``: the command line after ``pico``, with ``{place}`` holders. ``code``: the exit code.
    ``stderr``: a fragment stderr must hold. ``run``: ``"runner"`` (CliRunner), ``"process"``
    (``python -m pico_replay`` in the corpus folder), ``"signal"`` (a process sent ``signum``
    once ``wait_for`` exists) or ``"pipe"`` (a process whose stdout is closed at once).
    ``unchanged``: files the case makes (``files``) that must stay byte-identical; the corpus is
    always checked. ``absent``: paths that must not exist afterwards. ``creates``: the new files
    the case may leave in ``{out}``. ``needs``: corpus parts without which the row is skipped
    (``"ro"``, ``"full"``). ``one_line``: a failure gives exactly one ``error:`` line (off for
    commands that warn instead). ``traceback``: a traceback is asked for (``--debug``).
    ``stdout``: a fragment stdout must hold, ``""`` for an empty stdout.
    """

    id: str
    argv: str
    code: int
    stderr: str = ""
    run: str = "runner"
    signum: int | None = None
    wait_for: str | None = None
    files: tuple[tuple[str, str], ...] = ()
    unchanged: tuple[str, ...] = ()
    absent: tuple[str, ...] = ()
    creates: tuple[str, ...] = ()
    needs: tuple[str, ...] = ()
    one_line: bool = True
    traceback: bool = False
    stdout: str | None = None


def _rows() -> list[Case]:
    log = "{corpus}/run.mcap"
    scenario = "{corpus}/scenario.json"
    talker = "{corpus}/talker.mcap"
    evil = "{corpus}/evil_stack.mcap"
    marker = "{corpus}/IMPORTED"
    trust = "pass --stack pico_corpus_evil:stack or --trust-log"
    also_input = "is also an input of this command"
    nospace = "No space left on device"
    return [
        # -- a log is data: import paths in its metadata are not obeyed -----------------------
        Case("replay-log-stack", f"replay {evil}", 2, trust, absent=(marker,)),
        Case("replay-check-log-stack", f"replay {evil} --check", 2, trust, absent=(marker,)),
        Case("replay-diff-log-stack", f"replay {evil} --diff", 2, trust, absent=(marker,)),
        Case("replay-closed-log-stack", f"replay {evil} --closed-loop", 2, trust),
        Case(
            "replay-log-component",
            "replay {corpus}/evil_component.mcap --diff",
            2,
            "the log names the perception component 'pico_corpus_evil:perception', an import "
            "path; a log is data and is not run: pass --component "
            "perception=pico_corpus_evil:perception or --trust-log",
            absent=(marker,),
        ),
        Case(
            "plot-log-stack",
            f"plot {evil} --tick 3 -o {{out}}/p.png",
            2,
            "a log is data and is not run: pass --trust-log",
            absent=(marker,),
        ),
        Case(
            "golden-check-log-stack",
            "golden check {corpus}/evil_golden",
            3,
            stdout="a log is data and is not run: pass --trust-log",  # the suite's report
            absent=(marker,),
            one_line=False,
        ),
        Case(
            "golden-update-log-stack",
            "golden update {corpus}/evil_golden --yes",
            3,
            "a log is data and is not run",
            absent=(marker,),
        ),
        Case(
            "replay-log-stack-cwd-on-path",  # python -m puts the corpus folder on sys.path
            f"replay {evil} --check",
            2,
            trust,
            run="process",
            absent=(marker,),
        ),
        # -- an output never replaces an input; two outputs never share a path ------------------
        Case("replay-o-is-input", f"replay {log} -o {log} --force", 2, also_input),
        Case(
            "replay-part-is-input",
            "replay {corpus}/cut.mcap.part -o {corpus}/cut.mcap --force",
            2,
            also_input,
        ),
        Case(
            "replay-junit-is-tolerances",
            f"replay {log} --diff --junit {{corpus}}/run.toml --force",
            2,
            also_input,
        ),
        Case("view-o-is-input", f"view {log} -o {log} --force", 2, also_input),
        Case("plot-o-is-input", f"plot {log} --tick 3 -o {log} --force", 2, also_input),
        Case("import-o-is-input", f"import {talker} -o {talker} --force", 2, also_input),
        Case("record-o-is-input", f"record {scenario} -o {scenario} --force", 2, also_input),
        Case(
            "preview-onto-input",
            "map preview {corpus}/heightmap.png -o {corpus} --force",
            2,
            also_input,
        ),
        Case(
            "golden-junit-is-golden-log",
            "golden check {corpus}/golden --junit {corpus}/golden/g.mcap",
            2,
            also_input,
        ),
        Case(
            "golden-junit-is-golden-log-force",
            "golden check {corpus}/golden --junit {corpus}/golden/g.mcap --force",
            2,
            also_input,
        ),
        Case(
            "golden-junit-is-tolerances",
            "golden check {corpus}/golden --junit {corpus}/golden/g.toml --force",
            2,
            also_input,
        ),
        Case(
            "golden-junit-exists",
            "golden check {corpus}/golden --junit {out}/report.xml",
            2,
            "exists already",
            files=(("{out}/report.xml", "<old report/>"),),
            unchanged=("{out}/report.xml",),
        ),
        Case(
            "replay-o-and-rrd-share",
            f"replay {log} -o {{out}}/x --rrd {{out}}/x --force",
            2,
            "-o and --rrd both name",
        ),
        Case(
            "replay-junit-and-rrd-share",
            f"replay {log} --diff --junit {{out}}/x.xml --rrd {{out}}/x.xml",
            2,
            "--junit and --rrd both name",
            stdout="",
        ),
        Case(
            "replay-o-and-junit-share",
            f"replay {log} --diff -o {{out}}/x.mcap --junit {{out}}/x.mcap",
            2,
            "-o and --junit both name",
        ),
        # -- outputs into missing, read-only folders or onto folders: refused before any work --
        Case("record-o-missing", f"record {scenario} -o {{missing}}/x.mcap", 2, "no such folder"),
        Case("record-o-ro", f"record {scenario} -o {{ro}}/x.mcap", 2, "read-only", needs=("ro",)),
        Case("record-o-folder", f"record {scenario} -o {{corpus}}/folder", 2, "is a folder"),
        Case("import-o-missing", f"import {talker} -o {{missing}}/x.mcap", 2, "no such folder"),
        Case("import-o-ro", f"import {talker} -o {{ro}}/x.mcap", 2, "read-only", needs=("ro",)),
        Case("import-o-folder", f"import {talker} -o {{corpus}}/folder", 2, "is a folder"),
        Case("replay-o-ro", f"replay {log} -o {{ro}}/x.mcap", 2, "read-only", needs=("ro",)),
        Case("replay-o-missing", f"replay {log} -o {{missing}}/x.mcap", 2, "no such folder"),
        Case(
            "replay-junit-missing",
            f"replay {log} --diff --junit {{missing}}/j.xml",
            2,
            "no such folder",
            stdout="",  # refused before the verdict was printed
        ),
        Case(
            "replay-junit-folder",
            f"replay {log} --diff --junit {{corpus}}/folder",
            2,
            "is a folder",
            stdout="",
        ),
        Case(
            "replay-rrd-ro",
            f"replay {log} --diff --rrd {{ro}}/x.rrd",
            2,
            "read-only",
            needs=("ro",),
            stdout="",
        ),
        Case("view-o-missing", f"view {log} -o {{missing}}/x.rrd", 2, "no such folder"),
        Case("view-o-ro", f"view {log} -o {{ro}}/x.rrd", 2, "read-only", needs=("ro",)),
        Case("view-o-folder", f"view {log} -o {{corpus}}/folder", 2, "is a folder"),
        Case("plot-o-missing", f"plot {log} --tick 3 -o {{missing}}/p.png", 2, "no such folder"),
        Case("plot-o-ro", f"plot {log} --tick 3 -o {{ro}}/p.png", 2, "read-only", needs=("ro",)),
        Case(
            "golden-junit-ro",
            "golden check {corpus}/golden --junit {ro}/j.xml",
            2,
            "read-only",
            needs=("ro",),
            stdout="",
        ),
        Case(
            "preview-o-ro",
            "map preview {corpus}/map.json -o {ro}",
            2,
            "read-only",
            needs=("ro",),
        ),
        # -- a full disk: one line, nothing half-written left --------------------------------
        Case("view-full", f"view {log} -o {{full}}/x.rrd", 2, nospace, needs=("full",)),
        Case(
            "replay-junit-full",
            f"replay {log} --diff --junit {{full}}/j.xml",
            2,
            nospace,
            needs=("full",),
        ),
        Case("replay-rrd-full", f"replay {log} --rrd {{full}}/x.rrd", 2, nospace, needs=("full",)),
        Case("replay-o-full", f"replay {log} -o {{full}}/x.mcap", 2, nospace, needs=("full",)),
        Case(
            "record-full",
            f"record {scenario} -o {{full}}/x.mcap --duration 2",
            2,
            nospace,
            needs=("full",),
        ),
        Case(
            "preview-full", "map preview {corpus}/map.json -o {full}", 2, nospace, needs=("full",)
        ),
        # -- exit codes ----------------------------------------------------------------------
        Case("replay-window-empty", f"replay {log} --from 10 --to 5", 2, "the window is empty"),
        Case("replay-window-empty-ticks", f"replay {log} --from 9t --to 9t", 2, "window is empty"),
        Case("replay-missing-log", "replay {out}/nothing.mcap", 3, "nothing.mcap: no such file"),
        Case("replay-log-is-folder", "replay {corpus}/folder", 3, "is a folder, not a log"),
        Case("info-missing-log", "info {out}/nothing.mcap", 3, "no such file"),
        Case("view-missing-log", "view {out}/nothing.mcap -o {out}/x.rrd", 3, "no such file"),
        Case("plot-missing-log", "plot {out}/nothing.mcap --tick 1 -o {out}/p.png", 3, "no such"),
        Case(
            "replay-our-crash",
            f"replay {log} --stack pico_corpus_tools:broken",
            4,
            "pico replay crashed: TypeError: ",
        ),
        Case(
            "replay-our-crash-hint",
            f"replay {log} --stack pico_corpus_tools:broken",
            4,
            "(run with --debug for the traceback)",
        ),
        Case(
            "replay-our-crash-debug",
            f"--debug replay {log} --stack pico_corpus_tools:broken",
            4,
            "Traceback (most recent call last)",
            traceback=True,
        ),
        Case(
            "replay-component-raises",
            f"replay {log} --diff --component perception=pico_corpus_tools:boom",
            4,
            "component perception raised at tick 0: ZeroDivisionError: division by zero",
            stdout="",
        ),
        Case(
            "replay-o-component-raises",
            f"replay {log} -o {{out}}/x.mcap --component perception=pico_corpus_tools:boom",
            4,
            "component perception raised at tick 0",
        ),
        Case(
            "record-component-raises",
            f"record {scenario} -o {{out}}/x.mcap --component perception=pico_corpus_tools:boom",
            4,
            "component perception raised at tick 0: ZeroDivisionError",
            creates=("{out}/x.mcap.part",),  # the run up to the crash, kept for inspection
        ),
        Case(
            "golden-check-component-raises",
            "golden check {corpus}/boom_golden --trust-log",
            4,
            stdout="component perception raised at tick 0",
            one_line=False,
        ),
        Case("info-broken-pipe", f"info {log}", 0, run="pipe"),
        Case("map-list-broken-pipe", "map list", 0, run="pipe"),
        Case("info-json-broken-pipe", f"info {log} --json", 0, run="pipe"),
        # -- signals: SIGTERM is handled as SIGINT --------------------------------------------
        Case(
            "record-sigterm",
            "record {corpus}/long.scenario.json -o {out}/x.mcap",
            143,
            "interrupted: ",
            run="signal",
            signum=signal.SIGTERM,
            wait_for="{out}/x.mcap.part",
            creates=("{out}/x.mcap",),  # finished and valid up to the last tick
            one_line=False,
        ),
        Case(
            "replay-o-sigterm",
            f"replay {log} --stack pico_corpus_tools:slow -o {{out}}/x.mcap",
            143,
            "terminated",
            run="signal",
            signum=signal.SIGTERM,
            wait_for=SLOW_STARTED,
        ),
        Case(
            "replay-o-sigint",
            f"replay {log} --stack pico_corpus_tools:slow -o {{out}}/x.mcap",
            130,
            "interrupted",
            run="signal",
            signum=signal.SIGINT,
            wait_for=SLOW_STARTED,
        ),
        # -- hostile option values -----------------------------------------------------------
        Case("replay-stack-not-factory", f"replay {log} --stack os:getcwd", 2, "not a factory"),
        Case("replay-stack-not-callable", f"replay {log} --stack os:sep", 2, "is not callable"),
        Case("replay-warmup-nan", f"replay {log} --from 1 --warmup nan", 2, "--warmup 'nan'"),
        Case("replay-warmup-inf", f"replay {log} --from 1 --warmup inf", 2, "--warmup 'inf'"),
        Case("replay-warmup-negative", f"replay {log} --from 1 --warmup -1", 2, "--warmup"),
        Case("record-duration-inf", f"record {scenario} -o {{out}}/x.mcap --duration inf", 2),
        Case("record-duration-nan", f"record {scenario} -o {{out}}/x.mcap --duration nan", 2),
        Case("record-duration-negative", f"record {scenario} -o {{out}}/x.mcap --duration -1", 2),
        Case("golden-add-duration-inf", f"golden add {scenario} {{out}} --duration inf", 2),
        Case(
            "replay-tolerance-without-diff",
            f"replay {log} --tolerance pose_m=1",
            2,
            "--tolerance applies to a diff only",
        ),
        Case("replay-json-without-diff", f"replay {log} --json", 2, "--json applies to a diff"),
        Case(
            "replay-junit-without-diff",
            f"replay {log} --junit {{out}}/j.xml",
            2,
            "--junit applies to a diff",
        ),
        Case("replay-bad-from", f"replay {log} --from soon", 2, "--from 'soon'"),  # worked before
        Case("record-bad-set", f"record {scenario} -o {{out}}/x.mcap --set nonsense", 2, "KEY="),
        Case("replay-unknown-option", f"replay {log} --bogus", 2, "--bogus"),  # click words vary
        # -- the log reader's and the map readers' bad input (rows of their own, later) -------
        Case(
            "info-truncated",
            "info {corpus}/truncated.mcap",
            3,
            "recovered",
            one_line=False,  # a warning, and what was recovered on stdout
        ),
        Case("info-empty-file", "info {corpus}/empty.mcap", 3, "empty file"),
        Case("replay-not-a-log", "replay {corpus}/notalog.mcap", 3, "notalog.mcap"),
        Case("map-check-bad-json", "map check {corpus}/bad_map.json", 2, "bad_map.json"),
        Case("replay-check-truncated", "replay {corpus}/truncated.mcap --check", 3, "incomplete"),
        Case("replay-diff-part", "replay {corpus}/cut.mcap.part --diff", 3, "incomplete"),
        Case("info-gap", "info {corpus}/gap/run.mcap", 3, "tick 20 missing", one_line=False),
        Case("info-index-flipped", "info {corpus}/index/run.mcap", 3, "CRC", one_line=False),
        Case("profile-truncated", "profile {corpus}/truncated.mcap", 3, "incomplete"),
        Case("profile-missing", "profile {corpus}/nope.mcap", 3, "no such file"),
        Case("golden-coverage-missing", "golden coverage {corpus}/nope", 3, "no such file"),
        Case("demo-out-is-a-file", "demo {corpus}/map.json", 2, "is not a folder"),
        Case("demo-out-read-only", "demo {ro}/demo", 2, "cannot create", needs=("ro",)),
        Case("map-check-huge-number", "map check {corpus}/huge.json", 2, "must be finite"),
        Case("map-check-superscript-key", "map check {corpus}/superscript.json", 2, "door"),
        Case(
            "record-5000-digits",
            "record {corpus}/digits.scenario.json -o {out}/x.mcap",
            2,
            "digits.scenario.json",
        ),
        Case(
            "record-bad-scenario",
            "record {corpus}/bad.scenario.json -o {out}/x.mcap",
            2,
            "bad.scenario.json",
        ),
        # -- and what works keeps working (the harness accepts a good run) --------------------
        Case("replay-check-ok", f"replay {log} --check", 0, stdout="self-check passed"),
        Case(
            "replay-log-stack-overridden",  # the user chose the stack: the log's is not needed
            f"replay {evil} --stack escape --diff",
            0,
            stdout="PASS",
            absent=(marker,),
        ),
    ]


ROWS = _rows()


@dataclass
class Corpus:
    """The corpus folder and the optional parts (``ro``, ``full``) that could be made."""

    folder: Path
    ro: Path | None
    full: Path | None

    def places(self, out: Path) -> dict[str, str]:
        return {
            "corpus": str(self.folder),
            "out": str(out),
            "missing": str(out / "no" / "such" / "folder"),
            "ro": str(self.ro),
            "full": str(self.full),
        }


def _can_mount() -> bool:
    return (
        sys.platform.startswith("linux") and os.geteuid() == 0 and shutil.which("mount") is not None
    )


def _mount_tmpfs(path: Path, options: str) -> bool:
    path.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
        capture_output=True,
        check=False,
    )
    return done.returncode == 0


def _fill(folder: Path) -> None:
    """Fill the file system of ``folder`` to the last byte."""
    with (folder / "filler").open("wb", buffering=0) as f:
        block = b"\0" * 4096
        try:
            while True:
                f.write(block)
        except OSError:
            pass
        for size in (512, 64, 1):
            try:
                while True:
                    f.write(block[:size])
            except OSError:
                pass


def _relabel(source: Path, target: Path, stack: dict[str, object]) -> None:
    """A copy of the log ``source`` whose recorded stack spec is ``stack``."""
    with LogReader(source) as reader:
        meta = replace(reader.metadata(), stack=stack)
        attachments = reader.attachments()
        with LogWriter(target, metadata=meta, attachments=attachments) as writer:
            for record in reader.ticks():
                writer.write_tick(record)
            writer.close(reader.summary().outcome)


def _spec(stack: str = "escape", **components: str) -> dict[str, object]:
    return {"stack": stack, "components": components, "params": {}, "seed": 1}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Corpus]:
    from pico_replay.record import load_scenario, record

    folder = tmp_path_factory.mktemp("corpus")
    (folder / f"{EVIL_MODULE}.py").write_text(EVIL_SOURCE)
    (folder / f"{TOOLS_MODULE}.py").write_text(TOOLS_SOURCE)
    log = folder / "run.mcap"
    record(load_scenario(MAPS / "escape_basic.scenario.json"), log, seed=1, duration_s=2.0)
    (folder / "run.toml").write_text("pose_m = 1e-6\n")
    _relabel(log, folder / "evil_stack.mcap", _spec(f"{EVIL_MODULE}:stack"))
    _relabel(log, folder / "evil_component.mcap", _spec(perception=f"{EVIL_MODULE}:perception"))
    for name, spec in (
        ("evil_golden", _spec(f"{EVIL_MODULE}:stack")),
        ("boom_golden", _spec(perception=f"{TOOLS_MODULE}:boom")),
    ):
        (folder / name).mkdir()
        _relabel(log, folder / name / f"{name}.mcap", spec)
    (folder / "golden").mkdir()
    shutil.copy(log, folder / "golden" / "g.mcap")
    (folder / "golden" / "g.toml").write_text("pose_m = 1e-6\n")
    (folder / "folder").mkdir()
    shutil.copy(MAPS / "escape_basic.json", folder / "map.json")
    shutil.copy(MAPS / "escape_basic.json", folder / "escape_basic.json")
    shutil.copy(MAPS / "escape_basic.scenario.json", folder / "scenario.json")
    write_image(folder / "heightmap.png", hospital_image())
    # A bare MCAP of a talker (std_msgs/String on /chatter): a bag, but no robot run.
    talk = Messages(ros1=False)
    bag_write(
        folder / "talker.mcap",
        Kind.mcap,
        talk,
        [Msg(k * 100 * MS, "/chatter", STRING, talk.string(f"hello {k}")) for k in range(1, 4)],
    )
    long_run = json.loads(
        (MAPS / "escape_failure2020" / "min_line_length_50.scenario.json").read_text()
    )
    long_run["map"] = str((MAPS / "escape_failure2020" / long_run["map"]).resolve())
    long_run["time_limit_s"] = 3600
    (folder / "long.scenario.json").write_text(json.dumps(long_run))
    data = write_log(folder / "whole.mcap", list(synthetic_records(200))).read_bytes()
    (folder / "whole.mcap").unlink()
    (folder / "truncated.mcap").write_bytes(data[: len(data) * 2 // 3])
    (folder / "cut.mcap.part").write_bytes(data[: len(data) // 2])
    (folder / "empty.mcap").write_bytes(b"")
    (folder / "notalog.mcap").write_bytes(b"this is not a log\n")
    (folder / "bad_map.json").write_text("{ not json")
    (folder / "bad.scenario.json").write_text('{"name": "bad", "map": 3}')
    # The log reader's bad input: a tick missing, a byte of the chunk index changed.
    (folder / "source").mkdir()
    whole = write_log(folder / "source" / "run.mcap", list(synthetic_records(60)))
    for kind in ("gap", "index"):
        (folder / kind).mkdir()
        incomplete_copy(whole, folder / kind, kind)
    shutil.rmtree(folder / "source")
    # The map readers' hostile JSON: numbers beyond a float, keys int() takes oddly.
    room = json.loads((MAPS / "escape_basic.json").read_text())
    huge = json.loads(json.dumps(room))
    huge["points"][0]["x"] = "HUGE"
    (folder / "huge.json").write_text(json.dumps(huge).replace('"HUGE"', "1e400"))
    room["door_states"] = {"²": True}
    (folder / "superscript.json").write_text(json.dumps(room))
    long_int = json.loads((MAPS / "escape_basic.scenario.json").read_text())
    long_int["map"] = str((MAPS / long_int["map"]).resolve())
    (folder / "digits.scenario.json").write_text(
        json.dumps(long_int).replace('"seed": 1', '"seed": ' + "9" * 5000)
    )

    mounted: list[Path] = []
    ro: Path | None = None
    full: Path | None = None
    if _can_mount():
        if _mount_tmpfs(folder / "ro", "ro,size=64k"):
            ro = folder / "ro"
            mounted.append(ro)
        if _mount_tmpfs(folder / "full", "size=64k"):
            full = folder / "full"
            mounted.append(full)
            _fill(full)
    elif os.geteuid() != 0:
        ro = folder / "ro"
        ro.mkdir()
        ro.chmod(0o555)
    try:
        yield Corpus(folder, ro, full)
    finally:
        for path in mounted:
            subprocess.run(["umount", str(path)], check=False)
        if ro is not None and ro not in mounted:
            ro.chmod(0o755)


def _snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) and the SHA-256 of its bytes."""
    out: dict[str, str] = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@dataclass(frozen=True)
class Ran:
    code: int
    stdout: str
    stderr: str


def _run_in_process(argv: list[str], corpus: Corpus, monkeypatch: pytest.MonkeyPatch) -> Ran:
    monkeypatch.syspath_prepend(str(corpus.folder))  # as `python -m` has the working folder
    monkeypatch.chdir(corpus.folder)
    before = set(sys.modules)
    try:
        result = CliRunner().invoke(app, argv)
    finally:
        for name in set(sys.modules) - before:
            if name in (EVIL_MODULE, TOOLS_MODULE):
                del sys.modules[name]
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"an exception escaped the command: {result.exception!r}")
    return Ran(result.exit_code, result.stdout, result.stderr)


def _process(argv: list[str], corpus: Corpus, **kwargs: object) -> subprocess.Popen[str]:
    return subprocess.Popen(  # type: ignore[call-overload, no-any-return]
        [sys.executable, "-m", "pico_replay", *argv],
        cwd=corpus.folder,
        text=True,
        stderr=subprocess.PIPE,
        **kwargs,
    )


def _run_process(case: Case, argv: list[str], corpus: Corpus, places: dict[str, str]) -> Ran:
    if case.run == "pipe":
        proc = _process(argv, corpus, stdout=subprocess.PIPE)
        assert proc.stdout is not None
        proc.stdout.close()  # the reader went away (`| head -1` that has its line)
        _, err = proc.communicate(timeout=120)
        return Ran(proc.returncode, "", err)
    proc = _process(argv, corpus, stdout=subprocess.PIPE)
    if case.run == "signal":
        assert case.wait_for is not None
        assert case.signum is not None
        trigger = Path(case.wait_for.format(**places, tmpdir=tempfile.gettempdir(), pid=proc.pid))
        deadline = time.monotonic() + 120
        while not trigger.exists() and time.monotonic() < deadline:
            assert proc.poll() is None, "the command ended before it could be signalled"
            time.sleep(0.01)
        time.sleep(0.3)  # well into the work
        proc.send_signal(case.signum)
        if case.wait_for == SLOW_STARTED:
            trigger.unlink(missing_ok=True)
    out, err = proc.communicate(timeout=120)
    return Ran(proc.returncode, out, err)


@pytest.mark.parametrize("case", ROWS, ids=[case.id for case in ROWS])
def test_bad_input(
    case: Case, corpus: Corpus, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for need in case.needs:
        if getattr(corpus, need) is None:
            pytest.skip(f"no {need} folder here (needs root and tmpfs, or a non-root user)")
    out = tmp_path / "out"
    out.mkdir()
    places = corpus.places(out)
    for name, text in case.files:
        Path(name.format(**places)).write_text(text)
    kept = {name: Path(name.format(**places)).read_bytes() for name in case.unchanged}
    before = _snapshot(corpus.folder)
    argv = shlex.split(case.argv.format(**places))

    if case.run == "runner":
        ran = _run_in_process(argv, corpus, monkeypatch)
    else:
        ran = _run_process(case, argv, corpus, places)

    where = f"pico {case.argv}\nstdout:\n{ran.stdout}\nstderr:\n{ran.stderr}"
    assert ran.code == case.code, where
    assert case.stderr in ran.stderr, where
    if not case.traceback:
        assert "Traceback" not in ran.stderr, where
    assert "Exception ignored" not in ran.stderr, where
    errors = [line for line in ran.stderr.splitlines() if line.startswith("error:")]
    if case.code in (2, 3, 4) and case.one_line:
        assert len(errors) == 1, where
    if case.code == 0:
        assert errors == [], where
    if case.stdout is not None:
        assert (case.stdout in ran.stdout) if case.stdout else ran.stdout == "", where
    # Nothing lost: the corpus as it was, no new files but the case's, nothing half-written.
    assert _snapshot(corpus.folder) == before, where
    for name, data in kept.items():
        assert Path(name.format(**places)).read_bytes() == data, f"{name} changed\n{where}"
    for name in case.absent:
        assert not Path(name.format(**places)).exists(), f"{name} exists\n{where}"
    allowed = {str(Path(name.format(**places))) for name in (*case.creates, *case.unchanged)}
    left = {str(p) for p in out.rglob("*") if p.is_file()}
    assert left <= allowed, f"left behind: {sorted(left - allowed)}\n{where}"
