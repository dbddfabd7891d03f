"""The course's own maps and heightmaps (opt-in group ``shared_data``): the files of
``../shared/maps_found`` (its README names their sources) read by our readers, and our 2019
hospital holds the same figures as the course file it was made from. Skips when the data is not
beside the clone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pico_replay.cli import app
from pico_stack.maps import read_heightmap, read_map
from pico_stack.maps.heightmap import HEIGHTMAP_RESOLUTION_M as RES
from tests.shared_data import ROOT, shared

pytestmark = pytest.mark.shared_data


@pytest.fixture(scope="module")
def found() -> Path:
    return shared("maps_found", "course-map")


def test_our_2019_hospital_has_the_figures_of_the_course_file(found: Path) -> None:
    course = read_map(found / "winsmen_emc2019" / "finalmap.json")
    ours = read_map(ROOT / "maps" / "hospital2019.json")
    assert np.array_equal(ours.points, course.points)
    assert np.array_equal(ours.walls, course.walls)
    assert len(ours.cabinets) == len(course.cabinets) == 4
    for a, b in zip(ours.cabinets, course.cabinets, strict=True):
        assert np.array_equal(a.polygon, b.polygon)
    assert (ROOT / "maps" / "hospital2019.json").read_bytes() != (
        found / "winsmen_emc2019" / "finalmap.json"
    ).read_bytes()


def test_the_course_example_map_reads(found: Path) -> None:
    m = read_map(found / "emc_examples" / "map.json")
    assert (m.points.shape[0], m.walls.shape[0], len(m.cabinets)) == (20, 12, 2)


def test_the_2022_heightmap_has_four_grey_doors(found: Path) -> None:
    m = read_heightmap(found / "emc_simulator_2022" / "heightmap.pgm")
    assert len(m.doors) == 4
    for door in m.doors:
        assert door.slide_sign == -1  # its doors are grey 127
        assert 0.9 <= door.length_m <= 1.5
        assert 0.15 <= door.thickness_m <= 0.2
    _inside(m.bounds(), (569, 1100))


@pytest.mark.parametrize(
    ("name", "shape"),
    [
        ("winsmen_emc2019/hosp.png", (384, 481)),
        ("winsmen_emc2019/hospobst1.png", (384, 481)),
        ("emc_simulator_finalchallenge2020/heightmap.pgm", (339, 336)),
        ("emc_simulator_finalchallenge2021/hospital_2021.png", (569, 576)),
    ],
)
def test_the_course_heightmaps_load_inside_their_image(
    found: Path, name: str, shape: tuple[int, int]
) -> None:
    m = read_heightmap(found / name)
    assert m.doors == ()
    assert m.walls.shape[0] > 10
    _inside(m.bounds(), shape)
    lengths = np.hypot(*(m.wall_segments[:, 1] - m.wall_segments[:, 0]).T)
    assert lengths.min() > 0


def _inside(bounds: tuple[float, float, float, float], shape: tuple[int, int]) -> None:
    rows, cols = shape
    xmin, ymin, xmax, ymax = bounds
    assert -rows * RES / 2 <= xmin < xmax <= rows * RES / 2
    assert -cols * RES / 2 <= ymin < ymax <= cols * RES / 2


def test_map_check_reads_every_course_map(found: Path) -> None:
    files = sorted(
        p for p in found.rglob("*") if p.suffix in (".png", ".pgm") or p.name.endswith("map.json")
    )
    assert len(files) == 7
    result = CliRunner().invoke(app, ["map", "check", *map(str, files)])
    assert result.exit_code == 0, result.output
    assert len(result.stdout.splitlines()) == len(files)
