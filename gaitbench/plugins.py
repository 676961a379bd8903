"""The plugin manager and the registries it fills.

Built-in plugins are found exactly like third-party ones: through the
``gaitbench`` entry-point group of installed distributions.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pluggy

from gaitbench import hookspecs

ENTRY_POINT_GROUP = "gaitbench"

#: Registry kind -> the registration hook that fills it.
KINDS: dict[str, str] = {
    "simulator": "gaitbench_register_simulators",
    "gait_model": "gaitbench_register_gait_models",
    "fitness": "gaitbench_register_fitness_functions",
    "optimizer": "gaitbench_register_optimizers",
    "evaluator": "gaitbench_register_evaluators",
    "tracker": "gaitbench_register_trackers",
}


class PluginError(ValueError):
    """A plugin name is unknown or registered twice."""


@dataclass(frozen=True)
class Registered:
    """One registered thing, and which distribution provided it."""

    name: str
    obj: Any
    provider: str


@dataclass
class Registry:
    """Name -> factory, per kind; filled by the registration hooks."""

    entries: dict[str, dict[str, Registered]] = field(
        default_factory=lambda: {kind: {} for kind in KINDS}
    )

    def register(self, kind: str, name: str, obj: Any, provider: str) -> None:
        table = self.entries[kind]
        if name in table:
            raise PluginError(
                f"{kind} {name!r} is registered twice: by {table[name].provider} and by {provider}"
            )
        table[name] = Registered(name, obj, provider)

    def get(self, kind: str, name: str) -> Any:
        table = self.entries[kind]
        if name not in table:
            allowed = ", ".join(sorted(table)) or "none"
            raise PluginError(f"unknown {kind} {name!r}; registered: {allowed}")
        return table[name].obj

    def names(self, kind: str) -> list[str]:
        return sorted(self.entries[kind])


def _provider_of(pm: pluggy.PluginManager, plugin: object) -> str:
    for candidate, dist in pm.list_plugin_distinfo():
        if candidate is plugin:
            return f"{dist.project_name} {dist.version}"
    return pm.get_name(plugin) or repr(plugin)


def make_plugin_manager(load_entry_points: bool = True) -> pluggy.PluginManager:
    """A fresh plugin manager with every installed plugin loaded and checked."""
    pm = pluggy.PluginManager(ENTRY_POINT_GROUP)
    pm.add_hookspecs(hookspecs)
    if load_entry_points:
        pm.load_setuptools_entrypoints(ENTRY_POINT_GROUP)
    pm.check_pending()
    return pm


def build_registry(pm: pluggy.PluginManager) -> Registry:
    """Call every registration hook, one plugin at a time so each entry knows its provider."""
    registry = Registry()
    for kind, hook_name in KINDS.items():
        hook = getattr(pm.hook, hook_name)
        for impl in hook.get_hookimpls():
            provider = _provider_of(pm, impl.plugin)

            def register(name: str, obj: Any, _kind: str = kind, _provider: str = provider) -> None:
                registry.register(_kind, name, obj, _provider)

            impl.function(register=register)
    return registry


def register_configs(pm: pluggy.PluginManager) -> None:
    """Store every plugin's Hydra config options in the ConfigStore."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    for impl in pm.hook.gaitbench_register_configs.get_hookimpls():
        provider = _provider_of(pm, impl.plugin)

        def register(group: str, name: str, node: Any, _provider: str = provider) -> None:
            store.store(group=group, name=name, node=node, provider=_provider)

        impl.function(register=register)


@functools.cache
def plugin_manager() -> pluggy.PluginManager:
    """The process-wide plugin manager (loaded once)."""
    return make_plugin_manager()


@functools.cache
def registry() -> Registry:
    """The process-wide registry (built once from :func:`plugin_manager`)."""
    return build_registry(plugin_manager())


def get(kind: str, name: str) -> Callable[..., Any]:
    """Shorthand for ``registry().get(kind, name)``."""
    return registry().get(kind, name)
