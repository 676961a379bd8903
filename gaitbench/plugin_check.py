"""``python -m gaitbench plugins --check``: every installed plugin, what it provides, and whether
it keeps its contract.

It lists each distribution's plugins with the names and config options they register, names
every clash (a name or an option two packages register, see :func:`gaitbench.plugins.problems`),
warns about functions named ``gaitbench_*`` that lack ``@hookimpl`` (pluggy silently ignores
them), and runs the :mod:`gaitbench.testing` contract of every option of the ``sim``, ``gait``,
``fitness`` and ``optimizer`` groups, quickly (short episodes, a few generations on the stub).
Exit status 2 if anything is broken; warnings alone do not fail.
"""

from __future__ import annotations

import importlib.resources
import inspect
import time
from collections import defaultdict
from typing import Any

from gaitbench import plugins
from gaitbench.config import SCHEMA_SUFFIX

#: Config group -> registry kind, for the groups whose options have a contract check.
CHECKED_GROUPS = {
    "sim": "simulator",
    "gait": "gait_model",
    "fitness": "fitness",
    "optimizer": "optimizer",
}
#: Overrides that keep a contract run short.
QUICK = {"sim": ["sim.max_seconds=0.5"]}


def unmarked_hooks(pm: Any, registry: plugins.Registry) -> list[str]:
    """Functions and tracker methods named ``gaitbench_*`` without ``@hookimpl``."""
    found = []
    owners: list[tuple[str, Any]] = [(pm.get_name(p), p) for p in pm.get_plugins()]
    owners += [
        (f"tracker {name}", entry.obj)
        for name, entry in registry.entries["tracker"].items()
        if inspect.isclass(entry.obj)
    ]
    for owner, obj in owners:
        for attribute in dir(obj):
            value = getattr(obj, attribute, None)
            if (
                attribute.startswith("gaitbench_")
                and callable(value)
                and not hasattr(value, "gaitbench_impl")
            ):
                where = getattr(obj, "__name__", owner)
                found.append(
                    f"{where}.{attribute} ({owner}) is named like a hook but has no @hookimpl: "
                    "pluggy ignores it (decorate it, or rename it)"
                )
    return found


def group_options(group: str) -> list[str]:
    """The options of a config group as Hydra sees them (YAML and ConfigStore), less schemas."""
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from gaitbench.config import CONFIG_MODULE, register_schemas

    register_schemas()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        options = GlobalHydra.instance().config_loader().get_group_options(group)
    return sorted(o for o in options if not o.endswith(SCHEMA_SUFFIX))


def run_contracts(registry: plugins.Registry) -> tuple[list[str], list[str], set[tuple[str, str]]]:
    """(lines, failures, (kind, plugin) pairs that an option exercised)."""
    from gaitbench.config import compose
    from gaitbench.testing import CHECKS, ContractError

    lines, failures, covered = [], [], set()
    for group, kind in CHECKED_GROUPS.items():
        for option in group_options(group):
            started = time.perf_counter()
            try:
                section = compose([f"{group}={option}", *QUICK.get(group, [])])[group]
                name = section.plugin
                entry = registry.entries[kind].get(name)
                if entry is None:
                    raise ContractError(kind, "registered", f"{group}.plugin={name!r} is not one")
                covered.add((kind, name))
                CHECKS[kind](entry.obj, section)
            except Exception as error:  # noqa: BLE001 - every broken option is reported
                message = str(error).splitlines()[0] if str(error) else type(error).__name__
                failures.append(f"{group}={option}: {message}")
                lines.append(f"  FAIL {group}={option}: {message}")
                continue
            seconds = time.perf_counter() - started
            where = f"{kind} {name}, {entry.provider}, {seconds:.1f} s"
            lines.append(f"  ok   {group}={option} ({where})")
    return lines, failures, covered


def main() -> int:
    """Print the report; return the exit status."""
    from gaitbench.config import CONFIG_MODULE

    pm = plugins.plugin_manager()
    registry = plugins.registry()
    options, _ = plugins.config_options(pm)
    by_provider: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for kind, table in registry.entries.items():
        for name, entry in sorted(table.items()):
            by_provider[entry.provider][kind].append(name)
    for group, name, node, provider in options:
        label = "schemas" if name.endswith(SCHEMA_SUFFIX) else "options"
        by_provider[provider][label].append(f"{group}={name} ({getattr(node, '__name__', 'dict')})")
    conf = importlib.resources.files(CONFIG_MODULE)
    for folder in sorted(conf.iterdir(), key=lambda f: f.name):
        if folder.is_dir() and not folder.name.startswith("_"):
            names = sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".yaml"))
            yaml = [f"{folder.name}={n} (YAML)" for n in names]
            by_provider[plugins.GAITBENCH]["options"] += yaml
    entry_points: dict[str, list[str]] = defaultdict(list)
    for plugin_name, provider in pm.providers.items():
        entry_points[provider].append(plugin_name)

    print("Installed plugins, by distribution:")
    for provider in sorted(by_provider, key=lambda p: (p != plugins.GAITBENCH, p)):
        print(f"\n{provider} (entry points: {', '.join(sorted(entry_points[provider])) or '-'})")
        for label, names in by_provider[provider].items():
            print(f"  {label}: {', '.join(names)}")

    problems = plugins.problems()
    warnings = unmarked_hooks(pm, registry)
    print("\nContracts (gaitbench.testing), one per option:")
    lines, failures, covered = run_contracts(registry)
    print("\n".join(lines))
    for kind in CHECKED_GROUPS.values():
        for name, entry in sorted(registry.entries[kind].items()):
            if (kind, name) not in covered and entry.provider != "gaitbench.testing":
                warnings.append(f"{kind} {name!r} of {entry.provider} has no config option")
    for title, found in (("Problems", problems), ("Contract failures", failures)):
        if found:
            print(f"\n{title}:")
            print("\n".join(f"  {line}" for line in found))
    if warnings:
        print("\nWarnings:")
        print("\n".join(f"  {line}" for line in warnings))
    broken = len(problems) + len(failures)
    print(f"\nplugins --check: {broken} problem(s), {len(warnings)} warning(s)")
    return 2 if broken else 0
