"""The component registry: built-ins in a table plus third-party components from entry points.

Modelled on xarray's backend registry (``xarray.backends.plugins.list_engines``): the built-in
components are a table of import paths; plugins are entry points of the group
``pico_stack.components``, named ``KIND.NAME`` (``perception.fast = "mypkg.mod:FastPerception"``).
Entry points are read lazily, on the first lookup, once, and cached. Unlike xarray, a name that two
sources register is an error, and so is an entry point that cannot be loaded.

A reference to a component is a registered name, an import path ``module:attr`` or the object
itself. What a reference resolves to is a *factory* called ``factory(params, rng)`` with the root
:class:`~pico_stack.params.Params` and the component's own ``numpy.random.Generator``; a class
whose ``__init__`` takes those two arguments is a factory. Stacks (kind ``stack``) are factories
called with a :class:`~pico_stack.stacks.build.BuildContext`.

The built-ins are kept in this table rather than declared as entry points of this distribution,
so they resolve without package metadata (an editable checkout, a zip) and a plugin can never
shadow them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import EntryPoint, entry_points

from pico_stack.errors import RegistryError

__all__ = [
    "BUILTIN_COMPONENTS",
    "ENTRY_POINT_GROUP",
    "KINDS",
    "Registry",
    "default_registry",
    "list_components",
    "resolve_component",
]

ENTRY_POINT_GROUP = "pico_stack.components"

#: The kinds of component a stack is built from.
KINDS = ("stack", "perception", "localization", "monitor", "strategy", "control")

#: Built-in components: kind → name → import path. Names are stable (logs refer to them).
BUILTIN_COMPONENTS: Mapping[str, Mapping[str, str]] = {
    "stack": {
        "escape": "pico_stack.stacks.build:build_escape_stack",
        "hospital": "pico_stack.stacks.build:build_hospital_stack",
    },
    "perception": {
        "split_merge": "pico_stack.stacks.components:split_merge_perception",
        "split_merge_hospital": "pico_stack.stacks.components:hospital_perception",
    },
    "localization": {
        "particle_filter": "pico_stack.stacks.components:particle_filter_localization"
    },
    "monitor": {"escape": "pico_stack.stacks.components:escape_monitor"},
    "strategy": {"escape": "pico_stack.stacks.components:escape_strategy"},
    "control": {"escape": "pico_stack.stacks.components:escape_control"},
}


def import_path(path: str) -> object:
    """The object at ``module:attr`` (``attr`` may be dotted)."""
    module_name, sep, attr = path.partition(":")
    if not sep or not module_name or not attr:
        raise RegistryError(f"component {path!r}: expected a registered name or 'module:attr'")
    try:
        obj: object = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as err:
        raise RegistryError(f"component {path!r} cannot be imported: {err}") from err
    return obj


def reference_of(obj: object) -> str:
    """The ``module:qualname`` import path of ``obj`` (how a spec records an object)."""
    module = getattr(obj, "__module__", None)
    qualname = getattr(obj, "__qualname__", None)
    if not module or not qualname or "<" in qualname:
        raise RegistryError(f"component {obj!r} has no importable path")
    return f"{module}:{qualname}"


@dataclass
class Registry:
    """A component table plus entry points, discovered on first use and then cached.

    ``entry_point_source`` returns the entry points of the group; it is called at most once.
    """

    builtins: Mapping[str, Mapping[str, str]] = field(default_factory=lambda: BUILTIN_COMPONENTS)
    entry_point_source: Callable[[], Iterable[EntryPoint]] = field(
        default=lambda: entry_points(group=ENTRY_POINT_GROUP)
    )
    _plugins: dict[str, dict[str, EntryPoint]] | None = field(default=None, repr=False)
    _loaded: dict[tuple[str, str], object] = field(default_factory=dict, repr=False)

    def _discover(self) -> dict[str, dict[str, EntryPoint]]:
        if self._plugins is not None:
            return self._plugins
        found: dict[str, dict[str, EntryPoint]] = {}
        for ep in sorted(self.entry_point_source(), key=lambda e: (e.name, e.value)):
            kind, sep, name = ep.name.partition(".")
            if not sep or not name:
                raise RegistryError(
                    f"entry point {ep.name!r} = {ep.value!r} of group {ENTRY_POINT_GROUP!r}: "
                    "the name must be KIND.NAME"
                )
            if kind not in KINDS:
                raise RegistryError(
                    f"entry point {ep.name!r}: unknown component kind {kind!r} "
                    f"(one of {', '.join(KINDS)})"
                )
            if name in self.builtins.get(kind, {}):
                raise RegistryError(
                    f"entry point {ep.name!r} = {ep.value!r}: {kind} {name!r} is built in"
                )
            if name in found.setdefault(kind, {}):
                raise RegistryError(
                    f"entry point {ep.name!r}: {kind} {name!r} is registered twice "
                    f"({found[kind][name].value!r} and {ep.value!r})"
                )
            found[kind][name] = ep
        self._plugins = found
        return found

    def names(self, kind: str | None = None) -> dict[str, dict[str, str]]:
        """Registered names by kind, each with its import path, sorted."""
        kinds = KINDS if kind is None else (self._check_kind(kind),)
        plugins = self._discover()
        out: dict[str, dict[str, str]] = {}
        for k in kinds:
            table = dict(self.builtins.get(k, {}))
            table.update({n: ep.value for n, ep in plugins.get(k, {}).items()})
            out[k] = dict(sorted(table.items()))
        return out

    @staticmethod
    def _check_kind(kind: str) -> str:
        if kind not in KINDS:
            raise RegistryError(f"unknown component kind {kind!r} (one of {', '.join(KINDS)})")
        return kind

    def resolve(self, kind: str, ref: object) -> object:
        """The factory that ``ref`` (name, ``module:attr`` or object) refers to."""
        self._check_kind(kind)
        if not isinstance(ref, str):
            if not callable(ref):
                raise RegistryError(f"{kind} component {ref!r} is not callable")
            return ref
        if ":" in ref:
            return import_path(ref)
        key = (kind, ref)
        if key in self._loaded:
            return self._loaded[key]
        builtin = self.builtins.get(kind, {})
        if ref in builtin:
            obj = import_path(builtin[ref])
        else:
            ep = self._discover().get(kind, {}).get(ref)
            if ep is None:
                known = ", ".join(self.names(kind)[kind]) or "none"
                raise RegistryError(f"unknown {kind} component {ref!r} (registered: {known})")
            try:
                obj = ep.load()
            except Exception as err:  # a broken plugin can raise anything at import
                raise RegistryError(
                    f"{kind} component {ref!r} (entry point {ep.value!r}) failed to load: "
                    f"{type(err).__name__}: {err}"
                ) from err
        self._loaded[key] = obj
        return obj


@cache
def default_registry() -> Registry:
    """The process-wide registry over the installed distributions' entry points."""
    return Registry()


def list_components(kind: str | None = None) -> dict[str, dict[str, str]]:
    """Registered component names by kind (``{"perception": {"split_merge": "mod:attr"}}``)."""
    return default_registry().names(kind)


def resolve_component(kind: str, ref: object) -> object:
    """Resolve a component reference of ``kind`` with the default registry."""
    return default_registry().resolve(kind, ref)
