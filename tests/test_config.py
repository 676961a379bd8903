"""Every option of every config group composes onto its schema and instantiates its plugin."""

import inspect
from pathlib import Path

import numpy as np
import pytest

from gaitbench import plugins
from gaitbench.config import compose

CONF = Path(__file__).parent.parent / "conf"
KIND_OF_GROUP = {
    "sim": "simulator",
    "gait": "gait_model",
    "fitness": "fitness",
    "optimizer": "optimizer",
    "evaluator": "evaluator",
    "tracker": "tracker",
}
OPTIONS = [
    (group, path.stem)
    for group in [*KIND_OF_GROUP, "experiment"]
    for path in sorted((CONF / group).glob("*.yaml"))
]


def _is_algorithm(obj) -> bool:
    from pymoo.core.algorithm import Algorithm

    return isinstance(obj, Algorithm)


#: What each kind's object must provide (docs/plugins.md): the interface the run calls.
PROVIDES = {
    "sim": lambda obj: callable(getattr(obj, "run_episode", None)),
    "gait": lambda obj: obj.reference().shape == (obj.layout.size,) and callable(obj.trajectory),
    "fitness": callable,
    "optimizer": _is_algorithm,
    "evaluator": lambda obj: callable(getattr(obj, "evaluate", None)) and callable(obj.close),
    "tracker": lambda obj: callable(getattr(obj, "gaitbench_run_start", None)),
}


def instantiate(cfg, group: str):
    """Build what the option names, as the run (or a worker) would."""
    factory = plugins.get(KIND_OF_GROUP[group], cfg[group].plugin)
    if group == "fitness":
        return factory
    if group == "optimizer":
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        initial = gait.initial_population(cfg.optimizer.pop_size, np.random.default_rng(0))
        wants_sample = "sample" in inspect.signature(factory).parameters
        extra = {"sample": gait.initial_population} if wants_sample else {}
        return factory(cfg.optimizer, gait.layout, initial, 0, **extra)
    if group == "evaluator":
        evaluator = factory(cfg)
        evaluator.close()
        return evaluator
    return factory(cfg[group])


@pytest.mark.parametrize("group,option", OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_option_composes_and_instantiates(group, option):
    """`<group>=<option>` composes, passes every plugin's checks, and builds its object."""
    from gaitbench.run import check_config, evaluation_budget

    cfg = compose([f"{group}={option}"])
    check_config(cfg)
    if group == "experiment":
        budgets = {"salehi2018": 200, "speed": 200, "suite": 400}  # suite: the default problem
        assert cfg.optimizer.pop_size == 20 and evaluation_budget(cfg) == budgets[option]
        return
    built = instantiate(cfg, group)
    assert PROVIDES[group](built), f"{group}={option} built {built!r}"


def test_every_group_has_options():
    """The defaults list's groups all exist in conf/ with at least one option."""
    for group in [*KIND_OF_GROUP, "experiment"]:
        assert any((CONF / group).glob("*.yaml")), group


def test_schema_rejects_a_wrong_type():
    """Structured configs type-check overrides: a word for an integer fails at composition."""
    from hydra.errors import ConfigCompositionException
    from omegaconf.errors import ValidationError

    with pytest.raises(ConfigCompositionException, match="pop_size") as raised:
        compose(["optimizer.pop_size=abc"])
    assert isinstance(raised.value.__cause__, ValidationError)


class TestUpgradeRunConfig:
    @pytest.mark.parametrize(
        "sim,legacy",
        [
            ("drake", {"armature": 0.0, "servo_discretization": "backward_euler"}),
            ("mujoco", {"armature": 0.0}),
        ],
    )
    def test_keys_a_logged_run_predates_get_the_values_it_ran_with(self, sim, legacy):
        """A stored config without the newer sim keys gets the values those runs simulated."""
        from omegaconf import OmegaConf

        from gaitbench.config import upgraded_run_config

        stored = OmegaConf.to_container(compose([f"sim={sim}"]))
        for key in legacy:
            del stored["sim"][key]
        upgraded = upgraded_run_config(OmegaConf.create(stored))
        assert {key: upgraded.sim[key] for key in legacy} == legacy

    def test_keys_a_run_logged_are_kept(self):
        """A run that logged the keys keeps its own values."""
        from omegaconf import OmegaConf

        from gaitbench.config import upgraded_run_config

        stored = compose(["sim=drake", "sim.armature=0.002"])
        upgraded = upgraded_run_config(OmegaConf.create(OmegaConf.to_container(stored)))
        assert upgraded.sim.armature == 0.002
        assert upgraded.sim.servo_discretization == "symplectic"
