"""The stack spec: which stack, which component for each kind, which parameter overrides and
which root seed. It is what a log stores to rebuild the stack of a run (JSON-able, stable order)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pico_stack.errors import ParamError, RegistryError
from pico_stack.params import Params, apply_overrides
from pico_stack.stacks.registry import reference_of

__all__ = ["StackSpec"]


def _ref(value: object) -> str:
    return value if isinstance(value, str) else reference_of(value)


@dataclass(frozen=True, slots=True)
class StackSpec:
    """``stack``: a registered stack name (or import path). ``components``: ``(kind, ref)`` pairs
    overriding the stack's defaults; a ref is a registered name or ``module:attr`` (an object
    passed in is recorded as its import path). ``params``: ``(dotted key, string value)``
    overrides. ``seed``: the root seed from which each component gets its own stream. Pairs are
    kept sorted by key, the last value of a repeated key winning, so equal specs compare equal."""

    stack: str = "escape"
    components: tuple[tuple[str, str], ...] = ()
    params: tuple[tuple[str, str], ...] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ParamError(f"stack spec seed: {self.seed!r} is not a non-negative int")
        comps = {str(k): _ref(v) for k, v in self.components}
        params = {str(k): str(v) for k, v in self.params}
        object.__setattr__(self, "components", tuple(sorted(comps.items())))
        object.__setattr__(self, "params", tuple(sorted(params.items())))

    @classmethod
    def create(
        cls,
        stack: str = "escape",
        *,
        components: Mapping[str, object] | None = None,
        params: Mapping[str, object] | None = None,
        seed: int = 0,
    ) -> StackSpec:
        """Build a spec from mappings (values are turned into strings / import paths)."""
        return cls(
            stack,
            tuple((k, _ref(v)) for k, v in (components or {}).items()),
            tuple((k, v if isinstance(v, str) else _to_text(v)) for k, v in (params or {}).items()),
            seed,
        )

    def resolved_params(self, root: Params | None = None) -> Params:
        """The parameter tree with this spec's overrides applied (validated)."""
        return apply_overrides(root if root is not None else Params(), dict(self.params))

    def to_dict(self) -> dict[str, Any]:
        return {
            "stack": self.stack,
            "components": dict(self.components),
            "params": dict(self.params),
            "seed": self.seed,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StackSpec:
        if not isinstance(data, Mapping):
            raise RegistryError("stack spec: expected an object")
        unknown = sorted(set(data) - {"stack", "components", "params", "seed"})
        if unknown:
            raise RegistryError(f"stack spec: unknown field {unknown[0]!r}")
        stack = data.get("stack", "escape")
        comps = data.get("components", {})
        params = data.get("params", {})
        seed = data.get("seed", 0)
        if not isinstance(stack, str):
            raise RegistryError(f"stack spec field 'stack': {stack!r} is not a string")
        if not isinstance(comps, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in comps.items()
        ):
            raise RegistryError("stack spec field 'components': expected {kind: name}")
        if not isinstance(params, Mapping) or not all(isinstance(k, str) for k in params):
            raise ParamError("stack spec field 'params': expected {key: value}")
        return cls(
            stack,
            tuple(comps.items()),
            tuple((k, v if isinstance(v, str) else _to_text(v)) for k, v in params.items()),
            seed,
        )


def _to_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return ",".join(_to_text(v) for v in value)
    return str(value)
