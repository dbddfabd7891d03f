"""Stacks: composition of components into a ``step(tick) -> (Command, Trace)``, and the registry."""

from __future__ import annotations

from pico_stack.stacks.build import BuildContext, build_stack, component_rng
from pico_stack.stacks.escape import EscapeStack, EscapeStackState, escape_step
from pico_stack.stacks.registry import (
    ENTRY_POINT_GROUP,
    KINDS,
    Registry,
    default_registry,
    list_components,
    resolve_component,
)
from pico_stack.stacks.spec import StackSpec

__all__ = [
    "ENTRY_POINT_GROUP",
    "KINDS",
    "BuildContext",
    "EscapeStack",
    "EscapeStackState",
    "Registry",
    "StackSpec",
    "build_stack",
    "component_rng",
    "default_registry",
    "escape_step",
    "list_components",
    "resolve_component",
]
