"""``pico map``: validate map, waypoint-graph and scenario files and render PNG previews of them."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from numpy.typing import NDArray
from rich.markup import escape

from pico_replay.cli._common import PicoCommand, check_outputs, err_console, fail, handle_errors
from pico_replay.files import atomic_write
from pico_stack.errors import PicoError
from pico_stack.maps import MapFile, Scenario, VectorMap, WaypointGraph, read_any
from pico_stack.viz.map_plot import MAX_IMAGE_SIDE_PX, MapView

__all__ = ["app", "check_file", "summary"]

app = typer.Typer(
    name="map",
    help="Check and preview maps, waypoint graphs and scenarios.",
    no_args_is_help=True,
)


def summary(path: Path, item: MapFile) -> str:
    """One line describing a loaded file."""
    if isinstance(item, VectorMap):
        xmin, ymin, xmax, ymax = item.bounds()
        return (
            f"{path}: map {item.name!r}: {item.points.shape[0]} points, {item.walls.shape[0]} "
            f"walls, {len(item.cabinets)} cabinets, {len(item.doors)} doors, "
            f"{len(item.start_areas)} start areas, {xmax - xmin:.2f} × {ymax - ymin:.2f} m"
        )
    if isinstance(item, WaypointGraph):
        n = item.positions.shape[0]
        degrees = [len(item.neighbours(k)) for k in range(n)]
        return (
            f"{path}: waypoint graph: {n} waypoints, {item.links.shape[0]} links "
            f"(degree {min(degrees)}–{max(degrees)}), {len(item.cabinet_waypoints)} cabinets"
        )
    start = (
        "random start"
        if item.start is None
        else f"start ({item.start.x:g}, {item.start.y:g}, {item.start.a:.2f} rad)"
    )
    extra = ""
    if item.cabinet_order:
        extra = f", cabinets {list(item.cabinet_order)}"
    return (
        f"{path}: scenario {item.name!r}: {item.mission.value} on map {item.map.name!r}, "
        f"{start}{extra}, {item.odometry.value} odometry, {item.loop_hz:g} Hz, "
        f"limit {item.time_limit_s:g} s, seed {item.seed}"
    )


@app.command("list", cls=PicoCommand)
@handle_errors
def list_bundled(
    json_: Annotated[bool, typer.Option("--json", help="One JSON array on stdout.")] = False,
) -> None:
    """Name the bundled scenarios (usable wherever a scenario file is expected)."""
    import json

    from rich.markup import escape

    from pico_replay.bundled import bundled_scenarios
    from pico_replay.cli._common import out_console

    scenarios = bundled_scenarios()
    if json_:
        rows = [
            {"name": s.name, "mission": s.mission, "description": s.description}
            | {"path": str(s.path)}
            for s in scenarios
        ]
        typer.echo(json.dumps(rows, indent=2))
        return
    out = out_console()
    width = max(len(s.name) for s in scenarios)
    for s in scenarios:
        out.print(f"{escape(s.name):<{width}}  {s.mission:<8}  {escape(s.description)}")


def check_file(path: Path, stack: str | None) -> tuple[MapFile, str | None]:
    """Read ``path`` and, for a scenario, make every check ``pico record`` makes
    (:func:`pico_replay.record.prepare_run`). Returns the item and a warning, if any: a
    scenario whose mission has no stack of its own yet is valid, but ``pico record`` needs
    ``--stack`` for it, so it is checked with the escape-room stack that option would name."""
    from pico_replay.record import MissionStackError, prepare_run

    item = read_any(path)
    if not isinstance(item, Scenario):
        return item, None
    try:
        prepare_run(item, stack=stack)
    except MissionStackError as exc:
        prepare_run(item, stack="escape")
        return item, f"{exc} (checked with --stack escape)"
    return item, None


@app.command("check", cls=PicoCommand)
def check(
    files: Annotated[
        list[Path], typer.Argument(help="Map (JSON or heightmap), waypoint or scenario files.")
    ],
    stack: Annotated[
        str | None,
        typer.Option(help="Check scenarios with this stack, as `pico record --stack` would."),
    ] = None,
) -> None:
    """Validate each file and print a one-line summary; exit 2 if any file is bad.

    A scenario gets every check `pico record` makes: its start is free, its parameters and
    stack are valid."""
    bad = 0
    for path in files:
        try:
            item, warning = check_file(path, stack)
        except PicoError as exc:
            err_console.print(f"[red]error:[/] {escape(str(exc))}", markup=True, highlight=False)
            bad += 1
            continue
        if warning is not None:
            err_console.print(f"[yellow]warning:[/] {escape(warning)}", markup=True)
        typer.echo(summary(path, item))
    if bad:
        raise typer.Exit(code=2)


def _write_png(path: Path, image: NDArray[np.uint8]) -> None:
    """Encode ``image`` as PNG and write it atomically (temporary file, then rename)."""
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise fail(f"{path}: PNG encoding failed", 3)
    atomic_write(path, buf.tobytes())


@app.command("preview", cls=PicoCommand)
@handle_errors
def preview(
    files: Annotated[
        list[Path], typer.Argument(help="Map (JSON or heightmap) or scenario files to draw.")
    ],
    *,
    out_dir: Annotated[Path, typer.Option("-o", "--out", help="Folder for the PNG files.")],
    px_per_m: Annotated[
        float, typer.Option(help="Pixels per metre (before the image is fitted to --max-side).")
    ] = 80.0,
    max_side: Annotated[
        int, typer.Option(help=f"Largest image side in pixels, 16 to {MAX_IMAGE_SIDE_PX}.")
    ] = 1600,
    ids: Annotated[bool, typer.Option(help="Label waypoints with their ids.")] = True,
    force: Annotated[bool, typer.Option(help="Overwrite existing previews.")] = False,
) -> None:
    """Draw each map or scenario to OUT/<file stem>.png and print the paths written."""
    from pico_stack.viz import render_map, render_scenario

    if not (math.isfinite(px_per_m) and px_per_m > 0):
        raise fail(f"--px-per-m {px_per_m:g}: must be a finite number > 0")
    if not 16 <= max_side <= MAX_IMAGE_SIDE_PX:
        raise fail(f"--max-side {max_side}: must be between 16 and {MAX_IMAGE_SIDE_PX} pixels")
    items = [(path, read_any(path)) for path in files]
    for path, item in items:
        if isinstance(item, WaypointGraph):
            raise fail(f"{path}: a waypoint graph has no map to draw on; preview a scenario")
    targets = [out_dir / f"{path.stem}.png" for path, _ in items]
    if len(set(targets)) != len(targets):
        raise fail("two input files share a file stem; preview them into different folders")
    if out_dir.exists() and not out_dir.is_dir():
        raise fail(f"-o {out_dir}: is not a folder", 2)
    created = not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise fail(f"-o {out_dir}: cannot create the folder: {err.strerror or err}", 2) from None
    try:
        for target in targets:
            check_outputs({"-o": target}, inputs=list(files), force=force)
    except typer.Exit:
        if created:
            out_dir.rmdir()  # refused: leave nothing behind
        raise
    for (path, item), target in zip(items, targets, strict=True):
        vector_map = item.map if isinstance(item, Scenario) else item
        if isinstance(vector_map, VectorMap):
            view = MapView.fit(vector_map.bounds(), px_per_m, max_side_px=max_side)
            if view.px_per_m < px_per_m:
                err_console.print(
                    f"note: {escape(str(path))}: drawn at {view.px_per_m:.3g} px/m to fit "
                    f"--max-side {max_side} ({view.size[0]} × {view.size[1]} pixels)",
                    markup=True,
                )
        if isinstance(item, Scenario):
            image = render_scenario(item, px_per_m=px_per_m, max_side_px=max_side, show_ids=ids)
        elif isinstance(item, VectorMap):
            image = render_map(item, px_per_m=px_per_m, max_side_px=max_side, show_ids=ids)
        _write_png(target, image)
        typer.echo(str(target))
