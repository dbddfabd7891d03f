"""The component registry, the stack spec and building stacks from it."""

from __future__ import annotations

import json
from importlib.metadata import EntryPoint

import numpy as np
import pytest

from pico_stack.errors import ComponentError, ParamError, RegistryError
from pico_stack.frames import LaserScan
from pico_stack.params import Params
from pico_stack.perception import Features, SplitMergePerception
from pico_stack.stacks import (
    ENTRY_POINT_GROUP,
    EscapeStack,
    Registry,
    StackSpec,
    build_stack,
    component_rng,
    list_components,
    resolve_component,
)
from pico_stack.stacks.components import split_merge_perception


class CountingPerception:
    """A replacement perception: a factory(params, rng) whose instances see no walls."""

    calls = 0

    def __init__(self, params: Params, rng: np.random.Generator) -> None:
        self.params = params
        self.draw = float(rng.uniform())

    def __call__(self, scan: LaserScan) -> Features:
        CountingPerception.calls += 1
        return Features()


def _ep(name: str, value: str) -> EntryPoint:
    return EntryPoint(name, value, ENTRY_POINT_GROUP)


def test_builtins_are_registered_under_stable_names() -> None:
    names = list_components()
    assert names["stack"]["escape"] == "pico_stack.stacks.build:build_escape_stack"
    assert "split_merge" in names["perception"]
    assert names["stack"]["hospital"] == "pico_stack.stacks.build:build_hospital_stack"
    assert "particle_filter" in names["localization"]
    assert set(names) == {"stack", "perception", "localization", "monitor", "strategy", "control"}
    assert resolve_component("perception", "split_merge") is split_merge_perception


def test_resolve_accepts_name_import_path_and_object() -> None:
    reg = Registry(entry_point_source=list)
    path = "tests.pico_stack.stacks.test_registry:CountingPerception"
    assert reg.resolve("perception", path) is CountingPerception
    assert reg.resolve("perception", CountingPerception) is CountingPerception
    with pytest.raises(RegistryError, match="unknown perception component 'nope'"):
        reg.resolve("perception", "nope")
    with pytest.raises(RegistryError, match="cannot be imported"):
        reg.resolve("perception", "no.such.module:X")
    with pytest.raises(RegistryError, match="unknown component kind"):
        reg.resolve("planner2", "x")


def test_entry_points_are_discovered_once_and_cached() -> None:
    calls = []

    def source() -> list[EntryPoint]:
        calls.append(1)
        return [
            _ep("perception.counting", "tests.pico_stack.stacks.test_registry:CountingPerception")
        ]

    reg = Registry(entry_point_source=source)
    assert calls == []  # lazily: nothing read at construction
    assert reg.resolve("perception", "counting") is CountingPerception
    assert reg.resolve("perception", "counting") is CountingPerception
    assert "counting" in reg.names("perception")["perception"]
    assert calls == [1]


@pytest.mark.parametrize(
    ("eps", "message"),
    [
        ([_ep("perception.split_merge", "a:b")], "is built in"),
        ([_ep("perception.x", "a:b"), _ep("perception.x", "c:d")], "registered twice"),
        ([_ep("nodot", "a:b")], "KIND.NAME"),
        ([_ep("gripper.x", "a:b")], "unknown component kind 'gripper'"),
    ],
)
def test_bad_entry_points_are_errors(eps: list[EntryPoint], message: str) -> None:
    reg = Registry(entry_point_source=lambda: eps)
    with pytest.raises(RegistryError, match=message):
        reg.names()


def test_broken_plugin_is_a_clear_error() -> None:
    reg = Registry(entry_point_source=lambda: [_ep("perception.broken", "no_such_pkg_x:Thing")])
    with pytest.raises(
        RegistryError,
        match=r"perception component 'broken' \(entry point "
        r"'no_such_pkg_x:Thing'\) failed to load",
    ):
        reg.resolve("perception", "broken")


def test_spec_round_trip_and_stable_order() -> None:
    spec = StackSpec.create(
        components={"perception": CountingPerception, "control": "escape"},
        params={"perception.min_line_length": 50, "control.follow_wall.side": "left"},
        seed=7,
    )
    d = spec.to_dict()
    assert list(d) == ["stack", "components", "params", "seed"]
    assert list(d["components"]) == ["control", "perception"]
    assert d["components"]["perception"] == (
        "tests.pico_stack.stacks.test_registry:CountingPerception"
    )
    assert list(d["params"]) == ["control.follow_wall.side", "perception.min_line_length"]
    assert StackSpec.from_dict(json.loads(json.dumps(d))) == spec
    assert spec.resolved_params().perception.min_line_length == 50
    with pytest.raises(RegistryError, match="unknown field"):
        StackSpec.from_dict({"stak": "escape"})
    with pytest.raises(ParamError):
        StackSpec(seed=-1)


def test_build_stack_with_a_replaced_component() -> None:
    spec = StackSpec(
        components=(("perception", "tests.pico_stack.stacks.test_registry:CountingPerception"),)
    )
    stack = build_stack(spec)
    assert isinstance(stack, EscapeStack)
    assert isinstance(stack.perception, CountingPerception)
    default = build_stack(StackSpec())
    assert isinstance(default.perception, SplitMergePerception)


def test_build_stack_errors() -> None:
    with pytest.raises(ParamError, match=r"unknown parameter 'perception\.nope'"):
        build_stack(StackSpec(params=(("perception.nope", "1"),)))
    with pytest.raises(RegistryError, match="has no component kind 'monitor2'"):
        build_stack(StackSpec(components=(("monitor2", "escape"),)))
    with pytest.raises(RegistryError, match="unknown stack component 'hospital9'"):
        build_stack(StackSpec("hospital9"))


def test_component_streams_are_independent_and_seeded() -> None:
    a = component_rng(3, "perception").uniform(size=3)
    assert np.array_equal(a, component_rng(3, "perception").uniform(size=3))
    assert not np.array_equal(a, component_rng(3, "control").uniform(size=3))
    assert not np.array_equal(a, component_rng(4, "perception").uniform(size=3))
    s1 = build_stack(
        StackSpec(
            components=(
                ("perception", "tests.pico_stack.stacks.test_registry:CountingPerception"),
            ),
            seed=5,
        )
    )
    s2 = build_stack(
        StackSpec(
            components=(
                ("perception", "tests.pico_stack.stacks.test_registry:CountingPerception"),
            ),
            seed=5,
        )
    )
    assert s1.perception.draw == s2.perception.draw


def failing_perception(params: Params, rng: np.random.Generator) -> object:
    """A component factory whose component raises on its first scan."""

    def perceive(scan: LaserScan) -> Features:
        raise ZeroDivisionError("no walls to divide by")

    return perceive


def failing_factory(params: Params, rng: np.random.Generator) -> object:
    raise KeyError("missing calibration")


def test_a_callable_that_is_no_factory_says_what_a_factory_is() -> None:
    with pytest.raises(RegistryError, match=r"stack 'os:getcwd' is not a factory: a stack factory"):
        build_stack(StackSpec("os:getcwd"))
    with pytest.raises(RegistryError, match="is not callable"):
        build_stack(StackSpec("os:sep"))
    with pytest.raises(RegistryError, match=r"perception component 'os:getcwd' is not a factory"):
        build_stack(StackSpec(components=(("perception", "os:getcwd"),)))


def test_a_factory_that_raises_is_a_component_error() -> None:
    ref = "tests.pico_stack.stacks.test_registry:failing_factory"
    with pytest.raises(ComponentError, match="component perception raised while it was built: "):
        build_stack(StackSpec(components=(("perception", ref),)))
    assert ComponentError.exit_code == 4


def test_guarded_components_name_themselves_and_unguarded_ones_stay_as_built() -> None:
    ref = "tests.pico_stack.stacks.test_registry:failing_perception"
    spec = StackSpec(components=(("perception", ref),))
    scan = LaserScan(0, -2.0, 0.004, 0.01, 10.0, np.full(1000, 2.0, dtype=np.float32))
    guarded = build_stack(spec, guard=True)
    with pytest.raises(ComponentError) as caught:
        guarded.perception(scan)
    assert str(caught.value) == (
        "component perception raised: ZeroDivisionError: no walls to divide by"
    )
    assert str(caught.value.at_tick(57)).startswith("component perception raised at tick 57: ")
    with pytest.raises(ZeroDivisionError):
        build_stack(spec).perception(scan)
    counting = "tests.pico_stack.stacks.test_registry:CountingPerception"
    wrapped = build_stack(StackSpec(components=(("perception", counting),)), guard=True)
    assert isinstance(wrapped.perception.draw, float)  # attributes reach the component
