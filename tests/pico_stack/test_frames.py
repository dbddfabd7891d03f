"""The IO records keep their invariants from construction on."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pico_stack.frames import DEBUG_SHAPES, DebugGeometry, LaserScan


@pytest.mark.parametrize("name", list(DEBUG_SHAPES))
def test_debug_arrays_of_the_wrong_shape_are_refused_naming_the_field(name: str) -> None:
    trailing = DEBUG_SHAPES[name]
    good: dict[str, Any] = {name: np.zeros((3, *trailing))}
    DebugGeometry(**good)  # the documented shape
    wrong: dict[str, Any] = {name: np.zeros((3, 5))}
    with pytest.raises(ValueError, match=rf"DebugGeometry\.{name} has shape \(3, 5\)"):
        DebugGeometry(**wrong)
    scalar: dict[str, Any] = {name: np.float64(1.0)}
    with pytest.raises(ValueError, match=rf"DebugGeometry\.{name} has shape \(\)"):
        DebugGeometry(**scalar)


def test_debug_arrays_become_read_only_float64_and_contiguous() -> None:
    strided = np.arange(16.0).reshape(4, 2, 2)[::2]
    debug = DebugGeometry(segments_in_robot=strided, corners_in_robot=np.ones((2, 2), np.float32))
    for name in DEBUG_SHAPES:
        array = getattr(debug, name)
        assert array.dtype == np.float64
        assert not array.flags.writeable
        assert array.flags.c_contiguous
    assert np.array_equal(debug.segments_in_robot, strided)


def test_scan_ranges_become_read_only_float32() -> None:
    scan = LaserScan(0, -2.0, 0.004, 0.01, 10.0, np.array([1.0, 2.0]))
    assert scan.ranges.dtype == np.float32
    assert not scan.ranges.flags.writeable
