"""The plugin manager and the registries it fills.

Built-in plugins are found exactly like third-party ones: through the
``gaitbench`` entry-point group of installed distributions. A plugin that cannot be loaded,
implements a hook that does not exist, or registers a name or config option that another
package already has is left out and recorded in :func:`problems`, so that ``gaitbench
plugins`` still lists the rest and every other command refuses to run in one line.
"""

from __future__ import annotations

import difflib
import functools
import importlib.metadata
import importlib.resources
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pluggy

from gaitbench import __version__, hookspecs

ENTRY_POINT_GROUP = "gaitbench"
#: The package of gaitbench's own config options (``conf/`` in the checkout): the options a
#: plugin's may not shadow, and where Hydra composes from (:mod:`gaitbench.config`).
CONFIG_MODULE = "gaitbench_conf"

#: Registry kind -> the registration hook that fills it.
KINDS: dict[str, str] = {
    "simulator": "gaitbench_register_simulators",
    "gait_model": "gaitbench_register_gait_models",
    "fitness": "gaitbench_register_fitness_functions",
    "optimizer": "gaitbench_register_optimizers",
    "evaluator": "gaitbench_register_evaluators",
    "tracker": "gaitbench_register_trackers",
    "run_store": "gaitbench_register_run_stores",
    "recorder": "gaitbench_register_recorders",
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
    #: Names refused because another plugin registered them first (see :func:`build_registry`).
    problems: list[str] = field(default_factory=list)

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


#: How gaitbench's own distribution is named as a provider.
GAITBENCH = f"gaitbench {__version__}"


class PluginManager(pluggy.PluginManager):
    """pluggy's manager, plus which distribution provided each plugin and what was refused."""

    def __init__(self) -> None:
        super().__init__(ENTRY_POINT_GROUP)
        #: Plugin name -> "distribution version".
        self.providers: dict[str, str] = {}
        #: One line per plugin left out, naming it and why.
        self.problems: list[str] = []

    def load_entry_points(self) -> None:
        """Load each ``gaitbench`` entry point; one that fails is recorded, not raised."""
        seen: set[str] = set()
        for dist in importlib.metadata.distributions():
            name = dist.metadata["Name"]
            if (
                name in seen
            ):  # the same distribution again, later on sys.path: Python uses the first
                continue
            seen.add(name)
            for ep in dist.entry_points.select(group=ENTRY_POINT_GROUP):
                provider = f"{name} {dist.version}"
                try:
                    if self.has_plugin(ep.name):
                        owner = self.providers[ep.name]
                        raise ValueError(f"its entry point name {ep.name!r} is taken by {owner}")
                    self.register(ep.load(), name=ep.name)
                except Exception as error:  # noqa: BLE001 - a broken plugin must not hide the rest
                    message = str(error).splitlines()[0] if str(error) else type(error).__name__
                    self.problems.append(f"plugin {ep.name!r} of {provider} is left out: {message}")
                    continue
                self.providers[ep.name] = provider

    def drop_unknown_hooks(self) -> None:
        """Leave out every plugin that implements a hook gaitbench does not have (a typo such as
        ``gaitbench_register_optimisers``), naming the hook it probably meant."""
        specs = [name for name in dir(hookspecs) if name.startswith("gaitbench_")]
        for name in list(self.hook.__dict__):
            hook = getattr(self.hook, name)
            if name.startswith("_") or hook.has_spec():
                continue
            for impl in hook.get_hookimpls():
                if impl.optionalhook or not self.is_registered(impl.plugin):
                    continue
                guess = difflib.get_close_matches(name, specs, n=1)
                hint = f"; did you mean {guess[0]}?" if guess else ""
                provider = _provider_of(self, impl.plugin)
                self.problems.append(
                    f"plugin {impl.plugin_name!r} of {provider} is left out: "
                    f"{name} is not a gaitbench hook{hint}"
                )
                self.unregister(impl.plugin)


def _provider_of(pm: pluggy.PluginManager, plugin: object) -> str:
    name = pm.get_name(plugin)
    return getattr(pm, "providers", {}).get(name) or name or repr(plugin)


def _hookimpls(pm: pluggy.PluginManager, hook_name: str) -> list[tuple[Any, str]]:
    """A registration hook's implementations with their providers, gaitbench's own first, so
    that when a name is registered twice the built-in one is kept."""
    impls = [
        (impl, _provider_of(pm, impl.plugin))
        for impl in getattr(pm.hook, hook_name).get_hookimpls()
    ]
    return sorted(impls, key=lambda pair: pair[1] != GAITBENCH)


def make_plugin_manager(load_entry_points: bool = True) -> PluginManager:
    """A fresh plugin manager with every installed plugin loaded and checked."""
    pm = PluginManager()
    pm.add_hookspecs(hookspecs)
    if load_entry_points:
        pm.load_entry_points()
    pm.drop_unknown_hooks()
    pm.check_pending()
    return pm


def build_registry(pm: pluggy.PluginManager, strict: bool = True) -> Registry:
    """Call every registration hook, one plugin at a time so each entry knows its provider.

    A name registered twice raises :class:`PluginError`; with ``strict=False`` the first
    registration is kept and the second recorded in ``Registry.problems``.
    """
    registry = Registry()
    for kind, hook_name in KINDS.items():
        for impl, provider in _hookimpls(pm, hook_name):

            def register(name: str, obj: Any, _kind: str = kind, _provider: str = provider) -> None:
                try:
                    registry.register(_kind, name, obj, _provider)
                except PluginError as error:
                    if strict:
                        raise
                    registry.problems.append(str(error))

            impl.function(register=register)
    return registry


def _builtin_option(group: str | None, name: str) -> bool:
    """Whether gaitbench ships ``conf/<group>/<name>.yaml``, which a stored option of the same
    name would silently shadow or be shadowed by."""
    folder = importlib.resources.files(CONFIG_MODULE)
    return bool(group) and folder.joinpath(*group.split("/"), f"{name}.yaml").is_file()


def config_options(pm: pluggy.PluginManager) -> tuple[list[tuple[Any, ...]], list[str]]:
    """Every config option the plugins register, as (group, name, node, provider), and the
    refused ones: Hydra's ConfigStore would silently let a later option of the same group and
    name (or of a name that gaitbench ships as YAML) replace the first."""
    taken: dict[tuple[str | None, str], str] = {(None, "gaitbench_schema"): GAITBENCH}
    options: list[tuple[Any, ...]] = []
    problems: list[str] = []
    for impl, provider in _hookimpls(pm, "gaitbench_register_configs"):

        def register(group: str, name: str, node: Any, _provider: str = provider) -> None:
            owner = taken.get((group or None, name))
            if owner is None and _builtin_option(group, name):
                owner = f"{GAITBENCH} (conf/{group}/{name}.yaml)"
            if owner is not None and owner != _provider:
                problems.append(
                    f"config option {group}/{name} is registered twice: by {owner} and by "
                    f"{_provider}"
                )
                return
            taken[(group or None, name)] = _provider
            options.append((group, name, node, _provider))

        impl.function(register=register)
    return options, problems


def register_configs(pm: pluggy.PluginManager) -> None:
    """Store every plugin's Hydra config options in the ConfigStore (not the refused ones)."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    for group, name, node, provider in config_options(pm)[0]:
        store.store(group=group, name=name, node=node, provider=provider)


@functools.cache
def plugin_manager() -> pluggy.PluginManager:
    """The process-wide plugin manager (loaded once)."""
    return make_plugin_manager()


@functools.cache
def registry() -> Registry:
    """The process-wide registry (built once from :func:`plugin_manager`)."""
    return build_registry(plugin_manager(), strict=False)


def problems() -> list[str]:
    """One line per plugin, name or config option left out of this installation."""
    pm = plugin_manager()
    return [*pm.problems, *registry().problems, *config_options(pm)[1]]


def get(kind: str, name: str) -> Callable[..., Any]:
    """Shorthand for ``registry().get(kind, name)``."""
    return registry().get(kind, name)
