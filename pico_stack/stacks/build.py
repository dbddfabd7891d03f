"""Building a stack from a :class:`~pico_stack.stacks.spec.StackSpec`.

``build_stack`` resolves the stack factory, applies the parameter overrides and hands the factory
a :class:`BuildContext`, through which the stack asks for each of its components by kind (with its
default name). Each component gets its own random stream, ``SeedSequence(seed, spawn_key=(k,))``
with ``k`` a stable number derived from the kind, so the numbers one component draws never depend
on another component or on the order in which they are built.

Crashes. A factory that cannot be called as one (``--stack os:getcwd``) is a
:class:`~pico_stack.errors.RegistryError` saying what a factory must be; a factory that raises
while building is a :class:`~pico_stack.errors.ComponentError` naming it. With ``guard=True``
every component is wrapped so that what it raises while the stack steps becomes a
``ComponentError`` naming its kind (the driver adds the tick, which a component does not know).
"""

from __future__ import annotations

import inspect
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from pico_stack.errors import ComponentError, PicoError, RegistryError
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
    "GuardedComponent",
    "build_escape_stack",
    "build_hospital_stack",
    "build_stack",
    "component_rng",
]

#: What each kind of factory is called with, for the error that says it cannot be.
_STACK_FACTORY = "a stack factory is a callable factory(ctx: BuildContext) returning a stack"
_COMPONENT_FACTORY = "a component factory is a callable factory(params, rng)"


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
    guard: bool = False  # wrap each component in a GuardedComponent

    def component(self, kind: str, default: str) -> Any:
        """Build the component of ``kind``: the spec's choice, else ``default``."""
        self.used.add(kind)
        ref = dict(self.spec.components).get(kind, default)
        factory = self.registry.resolve(kind, ref)
        rng = component_rng(self.spec.seed, kind)
        what = f"{kind} component {ref!r}"
        call = _check_factory(factory, (self.params, rng), what, _COMPONENT_FACTORY)
        built = _call_factory(call, (self.params, rng), f"component {kind}")
        return GuardedComponent(kind, built) if self.guard and callable(built) else built


class GuardedComponent:
    """A component whose exceptions become :class:`ComponentError` s naming its kind.

    Calls go to ``inner``; so do attribute reads, so a stack may use a component's other
    methods (what those raise is not wrapped)."""

    __slots__ = ("inner", "kind")

    def __init__(self, kind: str, inner: Callable[..., Any]) -> None:
        self.kind = kind
        self.inner = inner

    def __call__(self, *args: Any) -> Any:
        try:
            return self.inner(*args)
        except ComponentError:
            raise
        except Exception as err:
            raise ComponentError(f"component {self.kind}", err) from err

    def __getattr__(self, name: str) -> Any:
        if name in GuardedComponent.__slots__:  # not set yet (a copy being made)
            raise AttributeError(name)
        return getattr(self.inner, name)


def _check_factory(
    factory: object, args: tuple[object, ...], what: str, rule: str
) -> Callable[..., Any]:
    """``factory``; raises :class:`RegistryError` unless it can be called with ``args``."""
    if not callable(factory):
        raise RegistryError(f"{what} is not callable ({rule})")
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):
        return factory  # no signature to check (some built-ins): calling it will tell
    try:
        signature.bind(*args)
    except TypeError as err:
        raise RegistryError(f"{what} is not a factory: {rule} ({err})") from None
    return factory


def _call_factory(factory: Callable[..., Any], args: tuple[object, ...], what: str) -> Any:
    """``factory(*args)``, with whatever it raises (but a user error) as a ComponentError."""
    try:
        return factory(*args)
    except PicoError:
        raise
    except Exception as err:
        raise ComponentError(what, err, building=True) from err


def build_stack(
    spec: StackSpec,
    *,
    known_map: VectorMap | None = None,
    waypoints: WaypointGraph | None = None,
    mission: Sequence[int] = (),
    registry: Registry | None = None,
    guard: bool = False,
) -> Any:
    """The stack ``spec`` describes, ready to ``step``. Raises ``ParamError`` for a bad
    override, ``RegistryError`` for an unknown, broken, unused or uncallable component and
    ``ComponentError`` for a factory that raised. ``guard`` wraps each component in a
    :class:`GuardedComponent`."""
    reg = registry if registry is not None else default_registry()
    params = spec.resolved_params()
    ctx = BuildContext(spec, params, reg, known_map, waypoints, tuple(mission), guard=guard)
    factory = reg.resolve("stack", spec.stack)
    call = _check_factory(factory, (ctx,), f"stack {spec.stack!r}", _STACK_FACTORY)
    stack = _call_factory(call, (ctx,), f"stack {spec.stack!r}")
    unused = sorted(set(dict(spec.components)) - ctx.used)
    if unused:
        raise RegistryError(f"stack {spec.stack!r} has no component kind {unused[0]!r}")
    if not callable(getattr(stack, "step", None)):
        raise RegistryError(
            f"stack {spec.stack!r} built {type(stack).__name__!r}, an object without step(tick) "
            f"({_STACK_FACTORY})"
        )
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
