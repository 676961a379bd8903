"""optimizer=optuna_tpe / optuna_cmaes: the kit's contract, resume in memory, refusal in a DB."""

import pytest
from gaitbench_optuna import OptunaCmaesConfig, OptunaConfig, make_optuna

from gaitbench.testing import InterruptAfter, check_optimizer


@pytest.mark.parametrize("config", [OptunaConfig, OptunaCmaesConfig], ids=["tpe", "cmaes"])
def test_passes_the_optimizer_contract(config):
    report = check_optimizer(make_optuna, config(pop_size=6))
    assert report.not_resumable is None
    assert report.best_fitness > report.initial_best_fitness


def test_a_study_in_a_database_is_refused_by_the_contract_as_not_resumable(tmp_path):
    report = check_optimizer(
        make_optuna, OptunaConfig(pop_size=4, storage=f"sqlite:///{tmp_path}/o.db")
    )
    assert "cannot resume" in report.not_resumable


@pytest.mark.parametrize("option", ["optuna_tpe", "optuna_cmaes"])
def test_resumes_bit_identically_in_the_run_loop(gaitbench_stub_run, tmp_path, option):
    from gaitbench.config import compose
    from gaitbench.run import run

    overrides = [f"optimizer={option}", "optimizer.pop_size=6", "budget.evaluations=40"]
    whole = gaitbench_stub_run(overrides, "whole")
    with pytest.raises(KeyboardInterrupt):
        gaitbench_stub_run(overrides, "cut", [InterruptAfter(3)])
    resumed = run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))
    assert [e.fitness for e in resumed.evaluations] == [e.fitness for e in whole.evaluations]


def test_resume_of_a_study_in_a_database_is_refused_in_one_line(gaitbench_stub_run, tmp_path):
    from gaitbench.config import compose
    from gaitbench.run import ConfigError, run

    overrides = [
        "optimizer=optuna_tpe",
        "optimizer.pop_size=4",
        "budget.evaluations=20",
        f"optimizer.storage=sqlite:///{tmp_path}/optuna.db",
    ]
    with pytest.raises(KeyboardInterrupt):
        gaitbench_stub_run(overrides, "cut", [InterruptAfter(2)])
    with pytest.raises(ConfigError, match="resume: .*optimizer.storage=.*cannot resume"):
        run(compose([f"resume={tmp_path / 'cut' / 'run'}"]))


def test_cmaes_starts_at_generation_ones_mean_with_its_spread():
    """The first asks are generation 1 (added as trials); Optuna's CMA-ES, which learns only
    from the trials it asked, starts at their mean with their spread as sigma0."""
    import numpy as np

    from gaitbench import plugins
    from gaitbench.ask_tell import initial_distribution
    from gaitbench.config import compose
    from gaitbench.run import build_optimizer

    cfg = compose(["problem=paper", "optimizer=optuna_cmaes", "optimizer.pop_size=6"])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    algorithm, initial = build_optimizer(cfg, gait)
    pop = algorithm.ask()
    assert np.array_equal(pop.get("X"), initial)
    pop.set("F", np.arange(6.0)[:, None])
    algorithm.tell(infills=pop)
    mean, sigma = initial_distribution(initial, gait.layout.lower, gait.layout.upper)
    sampler = algorithm.study.sampler
    assert list(sampler._x0.values()) == list(mean) and sampler._sigma0 == sigma
    assert len(algorithm.study.trials) == 6
