"""Factories of the built-in components, ``factory(params, rng) -> component``, as registered in
:data:`pico_stack.stacks.registry.BUILTIN_COMPONENTS`. None of the escape components draws random
numbers; they accept their generator to keep one signature for every component. The particle
filter draws all its numbers from its own."""

from __future__ import annotations

import numpy as np

from pico_stack.control.motion import EscapeControl
from pico_stack.localization.tracker import ParticleFilterLocalization
from pico_stack.params import Params
from pico_stack.perception.split_merge import SplitMergePerception
from pico_stack.strategy.escape import EscapeMonitor, EscapeStrategy

__all__ = [
    "escape_control",
    "escape_monitor",
    "escape_strategy",
    "hospital_perception",
    "particle_filter_localization",
    "split_merge_perception",
]


def split_merge_perception(params: Params, rng: np.random.Generator) -> SplitMergePerception:
    return SplitMergePerception(params.perception)


def hospital_perception(params: Params, rng: np.random.Generator) -> SplitMergePerception:
    """Split-and-merge with the hospital's own parameters (``hospital.perception``)."""
    return SplitMergePerception(params.hospital.perception)


def escape_monitor(params: Params, rng: np.random.Generator) -> EscapeMonitor:
    return EscapeMonitor(params.monitor, params.control.follow_wall)


def escape_strategy(params: Params, rng: np.random.Generator) -> EscapeStrategy:
    return EscapeStrategy(params)


def escape_control(params: Params, rng: np.random.Generator) -> EscapeControl:
    return EscapeControl(params.control)


def particle_filter_localization(
    params: Params, rng: np.random.Generator
) -> ParticleFilterLocalization:
    return ParticleFilterLocalization(params.localization, rng)
