"""A deterministic 2D replica of the 2020 course simulator (tue-robotics/emc_simulator@d25f16a,
branch ``finalchallenge2020``) as a pure step over a frozen state.

``world = build_world(scenario)``, ``streams = SimStreams.from_seed(seed)``,
``state, out = reset(world, streams)``, then ``state, out = step(world, state, command, streams)``
once per 30 Hz cycle. The simulator imports only the stack's IO records, geometry and map records.
"""

from __future__ import annotations

from pico_replay.sim.config import NS_PER_S, SimConfig, cycle_time_ns, cycles_until
from pico_replay.sim.simulator import SimOutput, SimState, SimStreams, exact_ranges, reset, step
from pico_replay.sim.world import World, build_world

__all__ = [
    "NS_PER_S",
    "SimConfig",
    "SimOutput",
    "SimState",
    "SimStreams",
    "World",
    "build_world",
    "cycle_time_ns",
    "cycles_until",
    "exact_ranges",
    "reset",
    "step",
]
