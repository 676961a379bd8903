"""The import graph of gaitbench, its plugins and the library plugins in extras/ has no cycle.

The graph is grimp's (the library under ``lint-imports``), so it holds every import a module
makes: at module level, inside functions (the lazy imports that keep pydrake, mlflow and pymoo
out of start-up) and under ``if TYPE_CHECKING:``. A cycle is a missing layer: a shared record
or constant that belongs lower, or a package ``__init__`` that defines a schema its submodules
import while it imports them (docs/architecture.md, "Layers").
"""

from __future__ import annotations

import ast
import pkgutil
import tomllib
from pathlib import Path

import grimp
import pytest

import gaitbench
import gaitbench.analysis
import gaitbench.results

ROOT = Path(__file__).parents[1]
#: Where the core, the plugins and the library plugins live in the checkout.
SOURCES = (
    "gaitbench",
    "plugins",
    "extras/gaitbench-cma/gaitbench_cma",
    "extras/gaitbench-nevergrad/gaitbench_nevergrad",
    "extras/gaitbench-optuna/gaitbench_optuna",
)
#: Every top-level package whose modules must not import each other in a circle.
PACKAGES = (
    "gaitbench",
    "gaitbench_plugins",
    "gaitbench_cma",
    "gaitbench_nevergrad",
    "gaitbench_optuna",
)


def cycles(graph: grimp.ImportGraph, packages: tuple[str, ...]) -> list[list[str]]:
    """Each group of modules of ``packages`` that reach each other by imports (a strongly
    connected component of two or more, by Tarjan's algorithm), as one cycle through them."""
    modules = sorted(m for m in graph.modules if m.split(".")[0] in packages)
    inside = set(modules)
    edges = {m: sorted(graph.find_modules_directly_imported_by(m) & inside) for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for imported in edges[module]:
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in on_stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                found.append(cycle_through(graph, sorted(component)))

    for module in modules:
        if module not in index:
            visit(module)
    return found


def cycle_through(graph: grimp.ImportGraph, component: list[str]) -> list[str]:
    """One cycle within ``component``: its first module, the shortest chain to a module that
    imports it back, and that module's import."""
    start = component[0]
    back = sorted(m for m in graph.find_modules_that_directly_import(start) if m in component)
    chains = [graph.find_shortest_chain(importer=start, imported=m) or () for m in back]
    chain = min((c for c in chains if c), key=len)
    return [*chain, start]


def describe(graph: grimp.ImportGraph, cycle: list[str]) -> str:
    """``a -> b -> a``, with the line of each import."""
    steps = []
    for importer, imported in zip(cycle, cycle[1:], strict=False):
        details = graph.get_import_details(importer=importer, imported=imported)
        where = f" (line {details[0]['line_number']})" if details else ""
        steps.append(f"{importer} imports {imported}{where}")
    return " -> ".join(cycle) + ": " + "; ".join(steps)


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph(*PACKAGES, cache_dir=None)


class TestNoImportCycles:
    def test_no_module_imports_itself_through_others(self, graph):
        """No module of the core, the plugins or extras/ reaches itself by imports."""
        found = [describe(graph, cycle) for cycle in cycles(graph, PACKAGES)]
        assert not found, "import cycles:\n" + "\n".join(found)

    def test_the_graph_holds_lazy_imports(self, graph):
        """An import inside a function is in the graph: the Drake plugin module imports its
        simulator (pydrake) only in its factory."""
        assert graph.direct_import_exists(
            importer="gaitbench_plugins.drake", imported="gaitbench_plugins.drake.simulator"
        )

    def test_a_cycle_is_found_and_named(self):
        """A three-module cycle, one of its imports lazy, is reported with each import's line."""
        graph = grimp.ImportGraph()
        for module in ("pkg", "pkg.a", "pkg.b", "pkg.c", "pkg.leaf"):
            graph.add_module(module)
        graph.add_import(importer="pkg.a", imported="pkg.b", line_number=3, line_contents="")
        graph.add_import(importer="pkg.b", imported="pkg.c", line_number=4, line_contents="")
        graph.add_import(importer="pkg.c", imported="pkg.a", line_number=40, line_contents="")
        graph.add_import(importer="pkg.a", imported="pkg.leaf", line_number=5, line_contents="")
        (cycle,) = cycles(graph, ("pkg",))
        assert cycle == ["pkg.a", "pkg.b", "pkg.c", "pkg.a"]
        assert describe(graph, cycle).endswith("pkg.c imports pkg.a (line 40)")


def placed_modules(contract: str) -> set[str]:
    """The modules a layers contract of pyproject.toml places, by the names it gives them."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (layers,) = [
        c["layers"] for c in config["tool"]["importlinter"]["contracts"] if c["name"] == contract
    ]
    return {name.strip() for layer in layers for name in layer.split("|")}


class TestTheCoresLayers:
    def test_every_core_module_has_a_layer(self):
        """A module added to gaitbench/ must take its place in the layers contract
        (pyproject.toml), or ``lint-imports`` would never check its imports."""
        placed = placed_modules("The core's layers")
        modules = {f"gaitbench.{m.name}" for m in pkgutil.iter_modules(gaitbench.__path__)}
        modules.remove("gaitbench.results")  # a package whose modules have layers of their own
        modules |= {
            f"gaitbench.results.{m.name}" for m in pkgutil.iter_modules(gaitbench.results.__path__)
        }
        assert sorted(modules - placed) == []

    def test_every_report_module_has_a_layer(self):
        """A module added to gaitbench/analysis/ takes its place in the report's layers."""
        modules = {m.name for m in pkgutil.iter_modules(gaitbench.analysis.__path__)}
        assert sorted(modules - placed_modules("The report's layers")) == []


def private_imports() -> set[tuple[str, str, str]]:
    """Every ``from <our module> import _name``: (importing file, module, name)."""
    ours = (
        "gaitbench",
        "gaitbench_plugins",
        "gaitbench_cma",
        "gaitbench_nevergrad",
        "gaitbench_optuna",
    )
    found = set()
    for source in SOURCES:
        for path in sorted((ROOT / source).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if not isinstance(node, ast.ImportFrom):
                    continue
                module = "." * node.level + (node.module or "")
                if not (node.level or module.split(".")[0] in ours):
                    continue
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        found.add((path.relative_to(ROOT).as_posix(), module, alias.name))
    return found


class TestNoPrivateImports:
    def test_no_module_imports_another_ones_private_name(self):
        """A name shared between modules is public, or it lives with its one user."""
        assert sorted(private_imports()) == []
