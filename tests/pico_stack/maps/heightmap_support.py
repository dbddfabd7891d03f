"""Heightmap images drawn with OpenCV for the tests, in the course simulator's conventions
(emc_simulator@d25f16a ``src/heightmap.cpp``): 255 free, 0 wall, grey (50 < v < 205) doors."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

#: Shape (rows, cols) of :func:`hospital_image`.
HOSPITAL_SHAPE = (240, 400)


def hospital_image(*, doors: bool = True) -> NDArray[np.uint8]:
    """A 240 × 400 px (6.0 × 10.0 m) floor: a 4 px outer wall, a corridor wall with two rooms off
    it and a free-standing block. With ``doors`` two grey (127) doorways, each 40 px (1.0 m) long
    and 6 px (0.15 m) thick, close the rooms: one across a row gap, one across a column gap."""
    img = np.full(HOSPITAL_SHAPE, 255, dtype=np.uint8)
    black = 0
    cv2.rectangle(img, (10, 10), (389, 229), black, thickness=4)  # outer wall, 4 px
    cv2.rectangle(img, (150, 10), (155, 229), black, thickness=-1)  # wall between rooms, x=150
    img[100:140, 150:156] = 255  # a 40 px doorway in it
    cv2.rectangle(img, (156, 120), (389, 125), black, thickness=-1)  # corridor wall, y=120
    img[120:126, 250:290] = 255  # a 40 px doorway in it
    cv2.rectangle(img, (60, 60), (89, 79), black, thickness=-1)  # a 30 x 20 px block
    if doors:
        img[100:140, 150:156] = 127  # vertical in the image: 40 rows x 6 columns
        img[120:126, 250:290] = 127  # horizontal in the image: 6 rows x 40 columns
    return img


def write_image(path: Path, image: NDArray[np.uint8]) -> Path:
    """Write ``image`` with OpenCV; the suffix (``.pgm``, ``.png``) picks the format."""
    assert cv2.imwrite(str(path), image), path
    return path
