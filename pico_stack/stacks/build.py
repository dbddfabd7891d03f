"""Building a stack from a :class:`~pico_stack.stacks.spec.StackSpec`.

``build_stack`` resolves the stack factory, applies the parameter overrides and hands the factory
a :class:`BuildContext`, through which the stack asks for each of its components by kind (with its
default name). Each component gets its own random stream, ``SeedSequence(seed, spawn_key=(k,))``
with ``k`` a stable number derived from the kind, so the numbers one component draws never depend
on another component or on the order in which they are built.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from pico_stack.errors import RegistryError
from pico_stack.maps.model import VectorMap, WaypointGraph
from pico_stack.params import Params
from pico_stack.stacks.escape import (
    ControlComponent,
    EscapeStack,
    MonitorComponent,
    PerceptionComponent,
    StrategyComponent,
)
from pico_stack.stacks.hospital import (
    HospitalStack,
    HospitalState,
    LocalizationComponent,
)
from pico_stack.stacks.hospital import PerceptionComponent as HospitalPerception
from pico_stack.stacks.registry import Registry, default_registry
from pico_stack.stacks.spec import StackSpec

__all__ = [
    "BuildContext",
    "build_escape_stack",
    "build_hospital_stack",
    "build_stack",
    "component_rng",
]


def component_rng(seed: int, kind: str) -> np.random.Generator:
    """The generator of component ``kind`` under root ``seed`` (stable across versions)."""
    key = zlib.crc32(kind.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key,)))


@dataclass
class BuildContext:
    """What a stack factory gets: the spec, the resolved parameters, the known world (hospital)
    and :meth:`component` to build each of its parts."""

    spec: StackSpec
    params: Params
    registry: Registry
    known_map: VectorMap | None = None
    waypoints: WaypointGraph | None = None
    mission: tuple[int, ...] = ()
    used: set[str] = field(default_factory=set)

    def component(self, kind: str, default: str) -> Any:
        """Build the component of ``kind``: the spec's choice, else ``default``."""
        self.used.add(kind)
        ref = dict(self.spec.components).get(kind, default)
        factory = self.registry.resolve(kind, ref)
        if not callable(factory):
            raise RegistryError(f"{kind} component {ref!r} is not callable")
        try:
            return factory(self.params, component_rng(self.spec.seed, kind))
        except RegistryError:
            raise
        except TypeError as err:
            raise RegistryError(
                f"{kind} component {ref!r} must be a factory(params, rng): {err}"
            ) from err


def build_stack(
    spec: StackSpec,
    *,
    known_map: VectorMap | None = None,
    waypoints: WaypointGraph | None = None,
    mission: Sequence[int] = (),
    registry: Registry | None = None,
) -> Any:
    """The stack ``spec`` describes, ready to ``step``. Raises ``ParamError`` for a bad
    override and ``RegistryError`` for an unknown, broken or unused component."""
    reg = registry if registry is not None else default_registry()
    params = spec.resolved_params()
    ctx = BuildContext(spec, params, reg, known_map, waypoints, tuple(mission))
    factory = reg.resolve("stack", spec.stack)
    if not callable(factory):
        raise RegistryError(f"stack {spec.stack!r} is not callable")
    stack = factory(ctx)
    unused = sorted(set(dict(spec.components)) - ctx.used)
    if unused:
        raise RegistryError(f"stack {spec.stack!r} has no component kind {unused[0]!r}")
    if not callable(getattr(stack, "step", None)):
        raise RegistryError(f"stack {spec.stack!r} built an object without step(tick)")
    return stack


def build_escape_stack(ctx: BuildContext) -> EscapeStack:
    """The ``escape`` stack factory."""
    return EscapeStack(
        perception=cast(PerceptionComponent, ctx.component("perception", "split_merge")),
        monitor=cast(MonitorComponent, ctx.component("monitor", "escape")),
        strategy=cast(StrategyComponent, ctx.component("strategy", "escape")),
        control=cast(ControlComponent, ctx.component("control", "escape")),
    )


def build_hospital_stack(ctx: BuildContext) -> HospitalStack:
    """The ``hospital`` stack factory; it needs the known map."""
    if ctx.known_map is None:
        raise RegistryError("stack 'hospital' needs a known map (the scenario's vector map)")
    perception = cast(HospitalPerception, ctx.component("perception", "split_merge_hospital"))
    localizer = ctx.component("localization", "particle_filter")
    start = getattr(localizer, "start", None)
    if not callable(start):
        raise RegistryError("localization component has no start(map) method")
    initial = HospitalState(start(ctx.known_map))
    return HospitalStack(ctx.params, perception, cast(LocalizationComponent, localizer), initial)
