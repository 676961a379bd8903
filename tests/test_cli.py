"""The real CLI end to end: composition, user errors, and what lands in MLflow."""

import importlib.metadata
import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from gaitbench import versions
from gaitbench.analysis.stats import confidence_interval
from gaitbench.results import schema


class TestComposition:
    def test_help_lists_the_groups(self, cli_here, tmp_path):
        """`--help` shows every plugin group."""
        out = cli_here(["--help"], tmp_path)
        assert out.returncode == 0, out.stderr
        for group in ("sim", "gait", "optimizer", "fitness", "tracker", "evaluator", "experiment"):
            assert f"{group}:" in out.stdout

    def test_help_lists_the_sub_commands_one_line_each(self, cli_here, tmp_path):
        """`--help` names every sub-command with its line, in the order the CLI keeps them."""
        from gaitbench.cli import COMMANDS, SUBCOMMANDS

        out = cli_here(["--help"], tmp_path)
        assert out.returncode == 0, out.stderr
        assert set(SUBCOMMANDS) | {"plugins", "new-plugin"} == set(COMMANDS)
        listed = [line.split()[0] for line in out.stdout.splitlines() if line.split()[:1]]
        assert [name for name in listed if name in COMMANDS] == list(COMMANDS)
        for name, summary in COMMANDS.items():
            assert any(
                line.startswith(name) and line.endswith(summary) for line in out.stdout.splitlines()
            ), name

    def test_help_imports_no_heavy_module(self, tmp_path):
        """`--help` loads every plugin but no engine, tracker, optimiser library or command."""
        code = (
            "import atexit, sys\n"
            "heavy = {'pymoo', 'mlflow', 'pydrake', 'mujoco', 'matplotlib', 'scipy', 'ray', "
            "'pandas', 'cma', 'nevergrad', 'optuna'}\n"
            "atexit.register(lambda: print(sorted(heavy & {m.split('.')[0] for m in sys.modules}"
            " | {m for m in sys.modules if m.startswith(('gaitbench.commands.', "
            "'gaitbench.analysis'))})))\n"
            "sys.argv = ['gaitbench', '--help']\n"
            "from gaitbench.cli import main\n"
            "main()\n"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        assert out.stdout.splitlines()[-1] == "[]"

    def test_cfg_job_prints_the_composed_config(self, cli_here, tmp_path):
        """`--cfg job` prints the defaults: Drake, poly_tfs, GA-4, Eq. 3 forward-signed."""
        out = cli_here(["--cfg", "job"], tmp_path)
        assert out.returncode == 0, out.stderr
        for text in (
            "plugin: drake",
            "plugin: poly_tfs",
            "name: ga4",
            "plugin: salehi2018_forward",
        ):
            assert text in out.stdout

    def test_unknown_option_lists_the_valid_ones(self, cli_here, tmp_path):
        """`optimizer=ga9` fails and names the options that exist."""
        out = cli_here(["optimizer=ga9"], tmp_path)
        assert out.returncode != 0
        assert "ga9" in out.stderr and "ga4" in out.stderr
        assert "Traceback" not in out.stderr

    @pytest.mark.parametrize(
        "args",
        [
            ["plugins", "--nonsense"],
            ["plugins", "--check", "--nonsense"],
            ["report", "sweep-id", "--nonsense"],
        ],
        ids=" ".join,
    )
    def test_unknown_flag_of_a_subcommand_is_one_line(self, cli_here, tmp_path, args):
        """Exit 2 with one line naming the flag and where the usage is; nothing runs."""
        out = cli_here(args, tmp_path)
        assert out.returncode == 2
        assert out.stdout == ""
        command = f"python -m gaitbench {args[0]}"
        assert out.stderr.splitlines() == [
            f"{command}: error: unrecognized arguments: --nonsense (see {command} --help)"
        ]

    def test_wrong_type_names_the_key(self, cli_here, tmp_path):
        """`optimizer.pop_size=abc` fails Hydra's type check, naming the key."""
        out = cli_here(["optimizer.pop_size=abc"], tmp_path)
        assert out.returncode != 0
        assert "pop_size" in out.stderr
        assert "Traceback" not in out.stderr


@pytest.mark.slow
class TestRunLogsToMlflow:
    def test_single_run_is_tracked(self, cli, quick, tmp_path, store):
        """One job: one FINISHED run with params, tags, per-generation metrics and artifacts."""
        out = cli(
            [
                "optimizer=ga4",
                *quick,
                f"tracker.tracking_uri={store}",
                f"output_dir={tmp_path}/out",
            ],
            tmp_path,
        )
        assert out.returncode == 0, out.stderr[-3000:]
        client = MlflowClient(store)
        experiment = client.get_experiment_by_name("gaitbench")
        (run,) = client.search_runs([experiment.experiment_id])
        assert run.info.status == "FINISHED"
        assert run.data.params["optimizer.pop_size"] == "4"
        assert run.data.params["sim.plugin"] == "drake"
        assert run.data.tags["optimizer"] == "ga4"
        assert run.data.tags["seed"] == "0"
        recorded = versions.from_tags(run.data.tags)
        assert recorded["python"] == platform.python_version()
        for name in ("numpy", "scipy", "pymoo", "drake", "mujoco"):
            assert recorded[name] == importlib.metadata.version(name)
        checkout = Path(versions.__file__).parent
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=checkout, capture_output=True, text=True, check=True
        ).stdout.strip()
        assert recorded["gaitbench.commit"] == run.data.tags["git.commit"] == commit
        assert recorded["gaitbench.dirty"] in ("true", "false")
        history = client.get_metric_history(run.info.run_id, schema.BEST)
        assert [m.step for m in history] == [1, 2]
        assert (
            client.get_metric_history(run.info.run_id, schema.metric_name("evaluations"))[-1].value
            == 8
        )
        artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
        assert {
            "config.yaml",
            "evaluations.csv",
            "best_chromosome.json",
            "convergence.png",
        } <= artifacts
        best = json.loads((tmp_path / "out" / "best_chromosome.json").read_text())
        assert best["fitness"] == pytest.approx(run.data.metrics[schema.FINAL_BEST])
        assert len(best["genes"]) == 87

    def test_multirun_nests_every_job_under_one_parent(self, cli, quick, tmp_path, store):
        """A tiny protocol (2 optimisers x 2 seeds): one parent, four children, and a report
        whose Table 3 equals Eq. 4 recomputed from the children's MLflow metrics."""
        out = cli(
            [
                "--multirun",
                "optimizer=ga1,ga4",
                "seed=0,1",
                *quick,
                f"tracker.tracking_uri={store}",
                f"hydra.sweep.dir={tmp_path}/sweep",
            ],
            tmp_path,
            timeout=600,
        )
        assert out.returncode == 0, out.stderr[-3000:]
        client = MlflowClient(store)
        experiment = client.get_experiment_by_name("gaitbench").experiment_id
        runs = client.search_runs([experiment])
        parents = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
        children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
        assert len(parents) == 1 and len(children) == 4
        assert {c.data.tags["mlflow.parentRunId"] for c in children} == {parents[0].info.run_id}
        assert {(c.data.tags["optimizer"], c.data.tags["seed"]) for c in children} == {
            ("ga1", "0"),
            ("ga1", "1"),
            ("ga4", "0"),
            ("ga4", "1"),
        }
        assert all(r.info.status == "FINISHED" for r in runs)
        for child in children:  # a sweep's jobs leave their pictures to the report (figures=)
            artifacts = {a.path for a in client.list_artifacts(child.info.run_id)}
            assert "best_chromosome.json" in artifacts
            assert not {"convergence.png", "best_step.png", "replay"} & artifacts

        parent = parents[0].info.run_id
        report = cli(
            ["report", parent, "--tracking-uri", store, "--out", str(tmp_path / "report")],
            tmp_path,
        )
        assert report.returncode == 0, report.stderr[-3000:]
        text = (tmp_path / "report" / "report.md").read_text()
        section = text.split("## Table 3")[1].split("\n## ")[0]
        table3 = {
            cells[0]: cells
            for line in section.splitlines()
            if line.startswith(("| ga", "| **ga"))  # the best row is bold
            for cells in [[c.strip().strip("*") for c in line.strip("|").split("|")]]
        }
        for optimizer in ("ga1", "ga4"):
            runs = [c for c in children if c.data.tags["optimizer"] == optimizer]
            # ranked by the true value, with the value as optimised in the last column
            mean, half_width = confidence_interval(
                [c.data.metrics[schema.TRUE_FITNESS] for c in runs]
            )
            row = table3[optimizer]
            assert row[1:4] == ["4", "2", "2"]  # chromosomes, generations, repetitions
            assert float(row[4]) == pytest.approx(mean, abs=1e-4)
            assert float(row[5]) == pytest.approx(half_width, abs=1e-4)
            as_optimised = np.mean([c.data.metrics[schema.FINAL_BEST] for c in runs])
            assert float(row[-1]) == pytest.approx(as_optimised, abs=1e-4)
        logged = {a.path for a in client.list_artifacts(parent, "report")}
        assert "report/report.md" in logged and "report/report.html" in logged
