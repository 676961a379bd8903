"""The plugin system: hook contract, registries, and discovery of a real third-party package."""

import inspect
import subprocess
import sys
from pathlib import Path

import pluggy
import pytest

from gaitbench import hookspecs
from gaitbench.hookspecs import hookimpl
from gaitbench.plugins import KINDS, PluginError, build_registry, make_plugin_manager

HOOKS = [
    (name, function)
    for name, function in inspect.getmembers(hookspecs, inspect.isfunction)
    if hasattr(function, "gaitbench_spec")
]
FIXTURE = Path(__file__).parent / "fixtures" / "gaitbench-example-plugin"


class TestHookspecs:
    @pytest.mark.parametrize("name,function", HOOKS, ids=[name for name, _ in HOOKS])
    def test_hook_is_prefixed_documented_and_annotated(self, name, function):
        """Every hook is named gaitbench_*, has a docstring, and annotates its parameters."""
        assert name.startswith("gaitbench_")
        assert function.__doc__ and len(function.__doc__.strip()) > 20
        signature = inspect.signature(function)
        for parameter in signature.parameters.values():
            assert parameter.annotation is not inspect.Parameter.empty
            if name.startswith("gaitbench_register_"):
                assert parameter.name == "register"

    def test_every_registry_kind_has_a_registration_hook(self):
        """Each kind of plugin is filled by its own registration hook."""
        names = {name for name, _ in HOOKS}
        assert set(KINDS.values()) <= names


class TestRegistry:
    def test_builtins_register_through_entry_points(self):
        """The built-in plugins are found in the gaitbench entry-point group like any other."""
        registry = build_registry(make_plugin_manager())
        assert "salehi2018_forward" in registry.names("fitness")
        assert "mlflow" in registry.names("tracker")
        assert {"serial", "process"} <= set(registry.names("evaluator"))
        provider = registry.entries["fitness"]["salehi2018_forward"].provider
        assert provider.startswith("gaitbench ")

    def test_duplicate_name_is_rejected_loudly(self):
        """Two plugins registering the same name is an error naming both."""

        class First:
            @hookimpl
            def gaitbench_register_fitness_functions(self, register):
                register("twin", lambda episode, cfg: 0.0)

        class Second:
            @hookimpl
            def gaitbench_register_fitness_functions(self, register):
                register("twin", lambda episode, cfg: 1.0)

        pm = make_plugin_manager(load_entry_points=False)
        pm.register(First(), name="first")
        pm.register(Second(), name="second")
        with pytest.raises(PluginError, match="registered twice"):
            build_registry(pm)

    def test_misspelled_hook_fails_check_pending(self):
        """A hookimpl with no matching hookspec is caught by check_pending()."""

        class Typo:
            @hookimpl
            def gaitbench_register_optimisers(self, register):  # British spelling: not a hook
                pass

        pm = make_plugin_manager(load_entry_points=False)
        pm.register(Typo())
        with pytest.raises(pluggy.PluginValidationError):
            pm.check_pending()

    def test_unknown_name_lists_the_registered_ones(self):
        """Asking for an unregistered name says which names exist."""
        registry = build_registry(make_plugin_manager())
        with pytest.raises(PluginError, match="salehi2018_forward"):
            registry.get("fitness", "no_such_fitness")


@pytest.fixture(scope="module")
def third_party_site(tmp_path_factory) -> Path:
    """The example plugin really installed (pip, no dependencies) into its own site dir."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(FIXTURE),
        ],
        check=True,
    )
    return target


@pytest.mark.slow
# One worker: two pip installs of the same source tree at once race on its in-tree build.
@pytest.mark.xdist_group("third_party_site")
class TestThirdPartyPlugin:
    def test_listed_with_its_distribution(self, cli, third_party_site, tmp_path):
        """`gaitbench plugins` lists the fitness function of the installed package and its name."""
        out = cli(["plugins"], tmp_path, env={"PYTHONPATH": str(third_party_site)})
        assert out.returncode == 0, out.stderr
        assert "straight_distance" in out.stdout
        assert "gaitbench-example-plugin" in out.stdout

    def test_its_config_option_composes(self, cli, third_party_site, tmp_path):
        """`fitness=straight_distance` composes once the package is installed."""
        out = cli(
            ["fitness=straight_distance", "--cfg", "job"],
            tmp_path,
            env={"PYTHONPATH": str(third_party_site)},
        )
        assert out.returncode == 0, out.stderr
        assert "drift_weight: 2.0" in out.stdout
