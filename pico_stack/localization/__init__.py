"""Localization of the hospital stack: a Monte Carlo particle filter on convex and concave
corners (group 6, Mobile Robot Control 2020 wiki, "Perception"), as model (the feature-based sensor
model), algorithm (sampling, resampling) and summaries (estimate, spread, certainty)."""

from __future__ import annotations

from pico_stack.localization.filter import (
    Certainty,
    PfResult,
    SamplingRegion,
    certainty,
    mean_pose,
    next_region,
    normalise,
    resample,
    run_filter,
    sample_particles,
    spread,
)
from pico_stack.localization.model import (
    CornerGrid,
    FieldOfView,
    Observed,
    build_grid,
    corner_weights,
    match_term,
    observed_corners,
)
from pico_stack.localization.tracker import (
    Candidate,
    LocalizationState,
    ParticleFilterLocalization,
    initial_region,
)

__all__ = [
    "Candidate",
    "Certainty",
    "CornerGrid",
    "FieldOfView",
    "LocalizationState",
    "Observed",
    "ParticleFilterLocalization",
    "PfResult",
    "SamplingRegion",
    "build_grid",
    "certainty",
    "corner_weights",
    "initial_region",
    "match_term",
    "mean_pose",
    "next_region",
    "normalise",
    "observed_corners",
    "resample",
    "run_filter",
    "sample_particles",
    "spread",
]
