"""The end stage (gaitbench.finish): its steps in order, what each adds to the run's result and
sends, a step switched off adds nothing, and a failing step fails the run only when what it
measures is part of the result. On the stub simulator: nothing is simulated for real."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf, open_dict

from gaitbench import finish
from gaitbench.config import MOVED_KEYS, compose, move_keys, moved_overrides
from gaitbench.hookspecs import hookimpl
from gaitbench.results import schema
from gaitbench.run import run
from gaitbench.testing import stub_config

QUICK = ["optimizer.pop_size=4", "optimizer.generations=2"]


class Ended:
    """Records the status and result ``gaitbench_run_end`` saw."""

    @hookimpl
    def gaitbench_run_end(self, run, status, result) -> None:
        self.status, self.result, self.files = status, result, dict(run.files)


def artifacts_of(cfg) -> set[str]:
    client = MlflowClient(cfg.tracker.tracking_uri)
    (logged,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    return {f.path for f in client.list_artifacts(logged.info.run_id)}


def test_the_steps_run_in_order_and_only_when_wanted():
    """``run_steps`` runs the wanted steps in the order given, skipping the others; the
    built-in order is the true value, the robustness map, the figures, the replay."""
    made = []

    def step(name, wanted=True):
        return finish.Step(name, lambda cfg: wanted, lambda ending: made.append(name), True)

    run_info = SimpleNamespace(cfg=OmegaConf.create({}))
    steps = (step("a"), step("b", wanted=False), step("c"), step("d"))
    finish.run_steps(run_info, None, None, list, steps)
    assert made == ["a", "c", "d"]
    assert [s.name for s in finish.STEPS] == ["true_value", "robustness_map", "figures", "replay"]


def test_a_failing_picture_step_is_one_line_and_the_others_go_on(capsys):
    """A step that is not required and raises is named in ``failed`` with one line on
    stderr, and the next step still runs; a required step's error goes on up."""

    def fails(ending):
        raise OSError("disk full\nsecond line")

    def adds(ending):
        ending.finish.metrics["x"] = 1.0

    run_info = SimpleNamespace(cfg=OmegaConf.create({}))
    steps = (
        finish.Step("pictures", lambda cfg: True, fails, required=False),
        finish.Step("after", lambda cfg: True, adds, required=True),
    )
    done = finish.run_steps(run_info, None, None, list, steps)
    assert done.failed == {"pictures": "OSError: disk full"}
    assert done.metrics == {"x": 1.0}
    assert capsys.readouterr().err == "gaitbench: pictures not logged: OSError: disk full\n"
    required = (finish.Step("measure", lambda cfg: True, fails, required=True),)
    with pytest.raises(OSError, match="disk full"):
        finish.run_steps(run_info, None, None, list, required)


def test_a_single_run_sends_its_figures(tmp_path):
    """A single run's figures step writes convergence.png and best_step.png into the result's
    ``finish``; the run's files list them and the tracker sends them. The stub has no true
    value (no ``sim.final_time_step``), no recorder (no replay), and the map is off: no
    metrics."""
    cfg = stub_config(tmp_path, QUICK)
    ended = Ended()
    result = run(cfg, extra_plugins=[ended])
    out = tmp_path / "run"
    assert result.finish.files == {out / schema.CONVERGENCE: "", out / schema.BEST_STEP: ""}
    assert result.finish.metrics == {} and result.finish.true_value is None
    assert result.finish.failed == {}
    assert ended.status == "FINISHED" and set(result.finish.files) <= set(ended.files)
    assert {schema.CONVERGENCE, schema.BEST_STEP} <= artifacts_of(cfg)


def test_figures_never_draws_nothing(tmp_path):
    """``finish.figures=never``: the step does not run, so no picture is written or sent."""
    cfg = stub_config(tmp_path, [*QUICK, "finish.figures=never"])
    result = run(cfg)
    assert result.finish.files == {} and not (tmp_path / "run" / schema.CONVERGENCE).exists()
    assert schema.CONVERGENCE not in artifacts_of(cfg)


def test_a_failing_figure_leaves_the_run_finished(tmp_path, monkeypatch, capsys):
    """Pictures never fail a finished run: the figures step's error is one line, the run is
    FINISHED with its other files sent and the step named in ``finish.failed``."""

    def broken(*args, **kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr(finish, "plot_convergence", broken)
    cfg = stub_config(tmp_path, QUICK)
    ended = Ended()
    result = run(cfg, extra_plugins=[ended])
    assert ended.status == "FINISHED"
    assert result.finish.failed == {"figures": "RuntimeError: no display"}
    assert "gaitbench: figures not logged: RuntimeError: no display" in capsys.readouterr().err
    assert schema.EVALUATIONS in artifacts_of(cfg)


def test_a_failing_true_value_fails_the_run(tmp_path, monkeypatch):
    """The true value is part of the result: its error ends the run FAILED, never FINISHED
    without it."""

    def broken(*args, **kwargs):
        raise RuntimeError("engine gone")

    monkeypatch.setattr(finish, "true_values", broken)
    cfg = stub_config(tmp_path, QUICK)
    with open_dict(cfg.sim):
        cfg.sim.final_time_step = 0.001
    ended = Ended()
    with pytest.raises(RuntimeError, match="engine gone"):
        run(cfg, extra_plugins=[ended])
    assert ended.status == "FAILED"


def test_the_moved_keys_still_work_under_their_new_names(capsys):
    """A command published before the ``finish`` section (``tracker.log_replay=false``) runs as
    it did: the override is renamed with a note; a logged config's keys are moved on read."""
    overrides, notes = moved_overrides(
        ["seed=1", "tracker.log_replay=false", "+tracker.figures=never", "robustness.at_end=true"]
    )
    assert overrides == [
        "seed=1",
        "finish.replay=false",
        "finish.figures=never",
        "finish.robustness_map=true",
    ]
    assert notes == [
        "tracker.log_replay is now finish.replay",
        "tracker.figures is now finish.figures",
        "robustness.at_end is now finish.robustness_map",
    ]
    assert compose(["tracker.log_replay=false"]).finish.replay is False
    logged = OmegaConf.create(
        {"tracker": {"plugin": "mlflow", "log_replay": False, "figures": "never"}}
    )
    move_keys(logged)
    assert OmegaConf.to_container(logged) == {
        "tracker": {"plugin": "mlflow"},
        "finish": {"replay": False, "figures": "never"},
    }
    assert set(MOVED_KEYS.values()) <= {f"finish.{key}" for key in compose().finish}
