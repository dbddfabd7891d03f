"""``pico map``: validate map, waypoint-graph and scenario files and render PNG previews of them."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from numpy.typing import NDArray

from pico_replay.cli._common import PicoCommand, check_outputs, err_console, fail, handle_errors
from pico_replay.files import atomic_write
from pico_stack.errors import PicoError
from pico_stack.maps import MapFile, Scenario, VectorMap, WaypointGraph, read_any

__all__ = ["app", "summary"]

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


@app.command("check", cls=PicoCommand)
def check(
    files: Annotated[
        list[Path], typer.Argument(help="Map (JSON or heightmap), waypoint or scenario files.")
    ],
) -> None:
    """Validate each file and print a one-line summary; exit 2 if any file is bad."""
    bad = 0
    for path in files:
        try:
            item = read_any(path)
        except PicoError as exc:
            err_console.print(f"[red]error:[/] {exc}", markup=True, highlight=False)
            bad += 1
            continue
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
    px_per_m: Annotated[float, typer.Option(help="Pixels per metre (before size capping).")] = 80.0,
    max_side: Annotated[int, typer.Option(help="Largest image side in pixels.")] = 1600,
    ids: Annotated[bool, typer.Option(help="Label waypoints with their ids.")] = True,
    force: Annotated[bool, typer.Option(help="Overwrite existing previews.")] = False,
) -> None:
    """Draw each map or scenario to OUT/<file stem>.png and print the paths written."""
    from pico_stack.viz import render_map, render_scenario

    if px_per_m <= 0 or max_side < 16:
        raise fail("--px-per-m must be > 0 and --max-side at least 16")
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
    for (_, item), target in zip(items, targets, strict=True):
        if isinstance(item, Scenario):
            image = render_scenario(item, px_per_m=px_per_m, max_side_px=max_side, show_ids=ids)
        elif isinstance(item, VectorMap):
            image = render_map(item, px_per_m=px_per_m, max_side_px=max_side, show_ids=ids)
        _write_png(target, image)
        typer.echo(str(target))
