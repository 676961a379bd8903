"""The plugin authors' kit: gaitbench.api, the gaitbench.testing contracts (which the
built-ins pass and broken plugins fail, naming the rule), ``plugins --check``, ``new-plugin``
and ``--help``."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf
from pymoo.core.population import Population

from gaitbench import plugins
from gaitbench.api import Episode, GeneLayout, OptimizerConfig
from gaitbench.ask_tell import AskTellAlgorithm
from gaitbench.config import compose
from gaitbench.testing import (
    ContractError,
    InterruptAfter,
    check_fitness,
    check_gait_model,
    check_optimizer,
    check_simulator,
    stub_layout,
)

CONF = Path(__file__).parent.parent / "conf"


def options(group: str) -> list[str]:
    return sorted(path.stem for path in (CONF / group).glob("*.yaml"))


def section(group: str, option: str, *overrides: str):
    return compose([f"{group}={option}", *overrides])[group]


class TestBuiltinsKeepTheirContracts:
    @pytest.mark.parametrize("option", options("optimizer"))
    def test_optimizer(self, option):
        cfg = section("optimizer", option)
        report = check_optimizer(plugins.get("optimizer", cfg.plugin), cfg)
        assert report.evaluations == 6 * 20 - 10
        # pymoo's CMA-ES runs cma in a generator, which does not pickle: it refuses instead.
        assert (report.not_resumable is not None) == (option == "cmaes")

    @pytest.mark.parametrize("option", options("fitness"))
    def test_fitness(self, option):
        cfg = section("fitness", option)
        values = check_fitness(plugins.get("fitness", cfg.plugin), cfg)
        assert values[0] > values[3], "walking to the goal beats standing still"

    @pytest.mark.parametrize("option", options("gait"))
    def test_gait_model(self, option):
        cfg = section("gait", option)
        assert check_gait_model(plugins.get("gait_model", cfg.plugin), cfg).layout.size > 0

    def test_mujoco_simulator(self):
        cfg = section("sim", "mujoco", "sim.max_seconds=0.5")
        assert check_simulator(plugins.get("simulator", "mujoco"), cfg).sim_seconds > 0

    @pytest.mark.slow
    def test_drake_simulator(self):
        cfg = section("sim", "drake", "sim.max_seconds=0.5")
        assert check_simulator(plugins.get("simulator", "drake"), cfg).sim_seconds > 0


# --- broken plugins: each rule fails with its name ---------------------------------------------


def factory_of(algorithm_class):
    def factory(cfg, layout, initial_population, seed):
        return algorithm_class(initial_population, int(cfg.pop_size), seed)

    return factory


class RandomSearch(AskTellAlgorithm):
    """A correct optimiser; each subclass below breaks one rule."""

    def start(self, lower, upper):
        self.rng = np.random.default_rng([self.seed, 1])  # not the initial population's stream

    def propose(self, n):
        return self.rng.uniform(self.lower, self.upper, (n, self.lower.size))

    def observe(self, chromosomes, losses):
        pass


class DefaultTermination(RandomSearch):
    def __init__(self, *args):
        super().__init__(*args)
        self.termination = None


class FirstAskIsNew(RandomSearch):
    def _initialize_infill(self):
        return Population.new(X=self.propose(len(self.initial_population)))


class OneAtATime(RandomSearch):
    def propose(self, n):
        return super().propose(1)


class OutOfBounds(RandomSearch):
    def _infill(self):  # bypasses the base's clipping
        return Population.new(X=self.propose(self.pop_size) + 100.0)


class GlobalRandomState(RandomSearch):
    def start(self, lower, upper):
        self.rng = np.random.default_rng(np.random.randint(1 << 30))


class HoldsALambda(RandomSearch):
    def start(self, lower, upper):
        super().start(lower, upper)
        self.callback_of_a_library = lambda: None


class ReseedsWhenUnpickled(RandomSearch):
    def __setstate__(self, state):
        self.__dict__.update(state)
        self.rng = np.random.default_rng(12345)


class EmptiesPop(RandomSearch):
    def _advance(self, infills=None, **kwargs):
        self._observe(infills)
        self.pop = Population.empty()


CFG = OptimizerConfig(plugin="test", name="test", pop_size=4)


@pytest.mark.parametrize(
    "rule,broken",
    [
        ("no-termination", DefaultTermination),
        ("first-ask", FirstAskIsNew),
        ("ask-size", OneAtATime),
        ("ask-bounds", OutOfBounds),
        ("determinism", GlobalRandomState),
        ("pickle", HoldsALambda),
        ("resume", ReseedsWhenUnpickled),
        ("pop", EmptiesPop),
    ],
)
def test_a_broken_optimizer_is_named_by_its_rule(rule, broken):
    with pytest.raises(ContractError, match=f"rule '{rule}'"):
        check_optimizer(factory_of(broken), CFG)


def test_the_optimizer_they_break_passes():
    assert check_optimizer(factory_of(RandomSearch), CFG).not_resumable is None


@pytest.mark.parametrize(
    "rule,function",
    [
        ("returns-float", lambda episode, cfg: "far"),
        ("finite", lambda episode, cfg: float("nan")),
        ("no-side-effects", lambda episode, cfg: episode.extra.setdefault("seen", 1.0)),
        ("deterministic", lambda episode, cfg: float(np.random.random())),
    ],
)
def test_a_broken_fitness_is_named_by_its_rule(rule, function):
    with pytest.raises(ContractError, match=f"rule '{rule}'"):
        check_fitness(function, {"plugin": "broken"})


def test_a_fitness_that_cannot_handle_failed_episodes_passes():
    """The core never calls a fitness on a failed episode, so indexing the path is fine."""
    assert len(check_fitness(lambda e, cfg: float(e.base_path[-1, 1]), {"plugin": "x"})) == 7


def test_a_simulator_that_does_not_reset_is_named():
    from gaitbench.testing import StubSimulator

    class Drifting(StubSimulator):
        episodes = 0

        def run_episode(self, trajectory):
            self.episodes += 1
            episode = super().run_episode(trajectory)
            episode.interval_xy = episode.interval_xy * self.episodes
            return episode

    with pytest.raises(ContractError, match="rule 'reset'"):
        check_simulator(Drifting, {"plugin": "drifting", "max_seconds": 1.0})


def test_a_gait_model_drawing_from_the_global_state_is_named():
    from gaitbench_plugins.poly_tfs import make_gait_model

    class Global:
        def __init__(self, cfg):
            self.model = make_gait_model(cfg)
            self.layout = self.model.layout

        def reference(self):
            return self.model.reference()

        def initial_population(self, n, rng):
            return self.model.initial_population(
                n, np.random.default_rng(np.random.randint(1 << 30))
            )

        def trajectory(self, chromosome, seconds):
            return self.model.trajectory(chromosome, seconds)

    with pytest.raises(ContractError, match="rule 'initial-population'"):
        check_gait_model(Global, section("gait", "poly_tfs"))


# --- the run loop: what the contract found in the built-ins -----------------------------------


@pytest.mark.parametrize("option", ["pso", "cmaes"])
def test_a_budget_that_pop_size_does_not_divide_ends_the_run(gaitbench_stub_run, option):
    """PSO and CMA-ES raised on the last generation cut to fit the budget."""
    result = gaitbench_stub_run(
        [f"optimizer={option}", "optimizer.pop_size=6", "budget.evaluations=20"]
    )
    assert result.evaluations_requested == 20
    assert [g.evaluations_requested for g in result.generations] == [6, 12, 18, 20]


def test_cmaes_refuses_to_resume_in_one_line(gaitbench_stub_run, tmp_path):
    from gaitbench.run import ConfigError, run

    with pytest.raises(KeyboardInterrupt):
        gaitbench_stub_run(["optimizer=cmaes", "optimizer.pop_size=6"], "cut", [InterruptAfter(2)])
    with pytest.raises(ConfigError, match="resume: optimizer=cmaes cannot resume"):
        run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))


def test_a_factory_that_declares_budget_gets_the_runs_budget(gaitbench_stub_run):
    seen = []

    def factory(cfg, layout, initial_population, seed, budget):
        seen.append(budget)
        return RandomSearch(initial_population, int(cfg.pop_size), seed)

    registry = plugins.registry()
    if "kit_budget" not in registry.entries["optimizer"]:
        registry.register("optimizer", "kit_budget", factory, "tests")
    overrides = ["optimizer=random", "optimizer.plugin=kit_budget", "optimizer.pop_size=5"]
    result = gaitbench_stub_run([*overrides, "budget.evaluations=23"])
    assert seen == [23] and result.evaluations_requested == 23


# --- the public module ---------------------------------------------------------------------------


def test_api_is_light_and_the_core_imports_no_engine_nor_library():
    code = (
        "import sys, gaitbench.api, gaitbench.cli, gaitbench.testing, gaitbench.plugin_check; "
        "bad = {'pymoo', 'gaitbench_plugins', 'mlflow', 'pydrake', 'mujoco', 'nevergrad', "
        "'optuna', 'cma'} & {m.split('.')[0] for m in sys.modules}; "
        "print(sorted(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_run_records_are_importable_from_api():
    from gaitbench import api, run

    assert api.RunInfo is run.RunInfo and api.GenerationSummary is run.GenerationSummary
    assert issubclass(api.NotResumable, ValueError)
    assert (
        isinstance(stub_layout(), GeneLayout) and Episode.not_simulated("x").termination == "failed"
    )


def test_builtin_schemas_extend_the_base_configs():
    from gaitbench_plugins.genetic import BaselineConfig, GeneticConfig

    assert issubclass(GeneticConfig, OptimizerConfig) and issubclass(
        BaselineConfig, OptimizerConfig
    )
    assert OmegaConf.structured(GeneticConfig).pop_size == 20


# --- the CLI ------------------------------------------------------------------------------------


def test_help_offers_options_not_schemas(cli, tmp_path):
    out = cli(["--help"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert "_schema" not in out.stdout
    assert "optimizer: " in out.stdout and "ga4" in out.stdout


@pytest.mark.slow
def test_plugins_check_is_clean_on_this_install(cli, tmp_path):
    out = cli(["plugins", "--check"], tmp_path, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "0 problem(s), 0 warning(s)" in out.stdout
    for line in (
        "ok   optimizer=ga4",
        "ok   sim=drake",
        "ok   fitness=speed",
        "ok   gait=poly_tfs",
    ):
        assert line in out.stdout


def install(source: Path, target: Path) -> Path:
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
            str(source),
        ],
        check=True,
    )
    return target


def package(folder: Path, name: str, body: str) -> Path:
    """A one-module plugin distribution ``gaitbench-<name>``."""
    folder.mkdir(parents=True)
    (folder / "pyproject.toml").write_text(
        textwrap.dedent(f"""\
            [build-system]
            requires = ["setuptools>=68"]
            build-backend = "setuptools.build_meta"

            [project]
            name = "gaitbench-{name}"
            version = "0.0.1"

            [project.entry-points.gaitbench]
            {name} = "gaitbench_{name}"

            [tool.setuptools]
            py-modules = ["gaitbench_{name}"]
        """)
    )
    (folder / f"gaitbench_{name}.py").write_text(textwrap.dedent(body))
    return folder


TWIN = """\
    from dataclasses import dataclass, field

    from gaitbench.api import OptimizerConfig, hookimpl


    @dataclass
    class TwinConfig(OptimizerConfig):
        plugin: str = "pymoo_de"
        name: str = "twin"
        options: dict = field(default_factory=dict)


    @hookimpl
    def gaitbench_register_configs(register):
        register("optimizer", "twin", TwinConfig)


    def gaitbench_register_fitness_functions(register):  # @hookimpl forgotten
        register("never", lambda episode, cfg: 0.0)
"""


@pytest.mark.slow
def test_plugins_check_names_both_packages_of_a_clash_and_an_unmarked_hook(cli, tmp_path):
    sites = [
        install(package(tmp_path / f"src-{n}", n, TWIN), tmp_path / f"site-{n}") for n in ("a", "b")
    ]
    env = {"PYTHONPATH": ":".join(str(site) for site in sites)}
    out = cli(["plugins", "--check"], tmp_path, env=env, timeout=600)
    assert out.returncode == 2, out.stdout[-3000:] + out.stderr[-3000:]
    assert (
        "config option optimizer/twin is registered twice: by gaitbench-a 0.0.1 and by "
        "gaitbench-b 0.0.1" in out.stdout
    )
    assert "gaitbench_a.gaitbench_register_fitness_functions (a) is named like a hook" in out.stdout
    assert "ok   optimizer=twin" in out.stdout


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["optimizer", "fitness", "simulator", "gait_model"])
def test_new_plugin_installs_lists_and_passes_its_own_tests(cli, tmp_path, kind):
    name = f"my_{kind}"
    out = cli(["new-plugin", name, "--kind", kind, "--dir", str(tmp_path)], tmp_path)
    assert out.returncode == 0, out.stderr
    source = tmp_path / f"gaitbench-{name}"
    site = install(source, tmp_path / "site")
    env = {"PYTHONPATH": str(site)}
    listing = cli(["plugins"], tmp_path, env=env)
    assert listing.returncode == 0, listing.stderr
    assert name in listing.stdout and f"gaitbench-{name}" in listing.stdout
    tests = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", str(source)]
        + [str(source / "tests")],
        cwd=tmp_path,
        env={**os.environ, **env},
        capture_output=True,
        text=True,
    )
    assert tests.returncode == 0, tests.stdout[-3000:]
    assert "1 passed" in tests.stdout
    typed = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--follow-imports=silent"]
        + ["--ignore-missing-imports", str(source / f"gaitbench_{name}")],
        cwd=tmp_path,
        env={**os.environ, "MYPYPATH": str(Path(__file__).parent.parent)},
        capture_output=True,
        text=True,
    )
    assert typed.returncode == 0, typed.stdout[-3000:]
    group = {"simulator": "sim", "gait_model": "gait"}.get(kind, kind)
    # The problem presets set the paper's gait model's initial distribution (gait.init).
    unset = ["~problem", "budget.evaluations=40"] if kind == "gait_model" else []
    composed = cli([f"{group}={name}", *unset, "--cfg", "job"], tmp_path, env=env)
    assert composed.returncode == 0, composed.stderr
    assert f"plugin: {name}" in composed.stdout


def test_new_plugin_refuses_a_bad_name(cli, tmp_path):
    out = cli(["new-plugin", "My-Plugin", "--kind", "fitness", "--dir", str(tmp_path)], tmp_path)
    assert out.returncode == 2 and "lower-case" in out.stderr
