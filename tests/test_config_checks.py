"""Bad input is refused in one line before anything runs; a run whose evaluations fail says so.

Every key of every config section has a range check or a schema type check (the
table below proves it key by key), unknown keys added with ``+`` are refused, broken plugin
installations are named without a traceback, and a run that only produced failed evaluations
ends FAILED with exit status 1.
"""

import importlib.util
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from omegaconf import DictConfig, OmegaConf

from gaitbench.config import compose

CONF = Path(__file__).parent.parent / "conf"
#: Keeps a run that should have been refused (a regression) to seconds.
TINY = ["optimizer.pop_size=4", "optimizer.generations=1", "sim.max_seconds=0.5"]
GROUPS = ("sim", "gait", "fitness", "optimizer", "evaluator", "tracker", "world")
OPTIONS = [(group, path.stem) for group in GROUPS for path in sorted((CONF / group).glob("*.yaml"))]

#: Leaf key -> a value that must be refused, by Hydra's type check or by check_config.
BAD = {
    "seed": "-1",
    "max_failed_share": "0",
    "budget.evaluations": "0",
    "budget.target": "nan",
    "problem.targets": "[0.5,0.2]",
    "sim.plugin": "nope",
    "sim.time_step": "-0.001",
    "sim.contact_model": "nope",
    "sim.discrete_solver": "nope",
    "sim.near_rigid_threshold": "-1",
    "sim.servo_discretization": "nope",
    "sim.servo": "nope",
    "sim.final_time_step": "0.05",
    "sim.final_top_k": "0",
    "sim.solref_timeconst": "0",
    "sim.solref_dampratio": "0",
    "sim.cone": "nope",
    "sim.integrator": "nope",
    "sim.integration_scheme": "nope",
    "sim.point_contact_stiffness": "0",
    "sim.hunt_crossley_dissipation": "-1",
    "sim.friction": "0",
    "sim.goal_distance": "0",
    "sim.max_seconds": "0",
    "sim.fall_height": "0.5",
    "sim.fall_tilt_deg": "91",
    "sim.kp": "0",
    "sim.kd": "-1",
    "sim.effort_limit": "0",
    "sim.velocity_limit": "0",
    "sim.armature": "-1",
    "sim.mass_scale": "0",
    "sim.start_posture": "nope",
    "sim.path_rate": "0",
    "sim.verbose": "maybe",
    "gait.plugin": "nope",
    "gait.step_seconds": "0",
    "gait.parameterisation": "nope",
    "gait.poly_degree": "0",
    "gait.tfs_terms": "0",
    "gait.share_yaw": "maybe",
    "gait.share_frontal": "maybe",
    "gait.bounds.poly": "0",
    "gait.bounds.A": "0",
    "gait.bounds.C": "4",
    "gait.bounds.literal_b_max": "0",
    "gait.knot_seconds": "0",
    "gait.blend_seconds": "-1",
    "gait.ramp_seconds": "-1",
    "gait.init.kind": "nope",
    "gait.init.sigma": "-0.5",
    "gait.init.include_reference": "maybe",
    "gait.reference": "/no/such/reference.json",
    "fitness.plugin": "nope",
    "fitness.normaliser": "0",
    "optimizer.plugin": "nope",
    "optimizer.pop_size": "1",
    "optimizer.generations": "0",
    "optimizer.selection": "nope",
    "optimizer.crossover.name": "nope",
    "optimizer.crossover.prob": "1.5",
    "optimizer.crossover.swap_prob": "-0.1",
    "optimizer.survival": "nope",
    "optimizer.mutation.rate": "1.5",
    "optimizer.mutation.draw": "nope",
    "optimizer.mutation.scale.poly": "-1",
    "optimizer.mutation.scale.A": "-1",
    "optimizer.mutation.scale.B": "-1",
    "optimizer.mutation.scale.C": "-1",
    "optimizer.eliminate_duplicates": "nope",
    "evaluator.plugin": "nope",
    "evaluator.workers": "-3",
    "evaluator.episode_timeout": "0",
    "evaluator.start_method": "nope",
    "tracker.plugin": "nope",
    "tracker.tracking_uri": "nope://store",
    "tracker.experiment": "''",
    "finish.replay": "maybe",
    "finish.replay_html": "maybe",
    "finish.figures": "nope",
    "world.samples": "0",
    "world.aggregate": "nope",
    "world.cvar_share": "1.5",
    "world.resample": "nope",
    "world.friction": "[-0.5,1.0]",
    "world.payload": "[0.3,0.1]",
    "world.mass_scale": "[0,1]",
    "world.kp_scale": "[0,1]",
    "world.kd_scale": "[-1,1]",
    "world.effort_scale": "[1]",
    "world.push_lateral": "[-1,0]",
    "world.push_frontal": "[0.5,0.1]",
    "world.push_seconds": "0",
    "world.push_time": "[3,1]",
    "world.slope_deg": "[0,30]",
    "world.posture_noise": "-0.1",
    "final.worlds": "0",
    "final.posture_noise": "-0.1",
    "final.friction_scale": "[0,1]",
    "final.kp_scale": "[1.1,0.9]",
    "final.kd_scale": "[1]",
    "robustness.friction": "[0,1]",
    "robustness.push": "[-0.2]",
    "robustness.payload": "[]",
    "robustness.slope_deg": "[.nan]",
    "robustness.push_start": "-1",
}

#: Leaf keys (or prefixes ending in ".") for which any value of the schema's type is valid.
ANY_VALUE = {
    "resume": "a checkpoint path or a run id: resolve_resume refuses an unknown one (exit 2)",
    "output_dir": "any path: one that cannot be written is refused before the run starts",
    "tracker.run_name": "a free label shown in MLflow; null names the run after optimiser+seed",
    "optimizer.name": "a free label (tags, report rows); which algorithm runs is `plugin`",
    "problem.name": "a free label (tag, report sections); what the problem is, the other keys say",
    "finish.robustness_map": "a boolean: whether the run draws the map at its end",
    "evaluator.address": "Ray's own address syntax (null, auto, ray://host:port): Ray parses it",
    "optimizer.options.": "the baselines' keyword arguments, passed unchanged to pymoo "
    "(BaselineConfig.options is a free-form mapping); pymoo accepts unknown ones silently, so "
    "these are NOT checked: a known gap",
}


def leaf_keys(node: DictConfig, path: str = "") -> list[str]:
    """Every leaf key of a composed config, dotted."""
    keys = []
    for key in node:
        name = f"{path}.{key}" if path else str(key)
        child = node._get_node(key)
        keys += leaf_keys(child, name) if isinstance(child, DictConfig) else [name]
    return keys


def _covered(key: str) -> bool:
    return key in BAD or any(key == k or (k.endswith(".") and key.startswith(k)) for k in ANY_VALUE)


def _cases() -> list[tuple[str, str, str]]:
    """(option override, key, bad value): a group's keys once per schema of that group (the
    checks follow the schema), every other key once."""
    seen, cases = set(), []
    for group, option in OPTIONS:
        cfg = compose([f"{group}={option}"])
        for key in leaf_keys(cfg):
            schema = OmegaConf.get_type(cfg[group]) if key.startswith(f"{group}.") else None
            if key in BAD and (schema, key) not in seen:
                seen.add((schema, key))
                cases.append((f"{group}={option}", key, BAD[key]))
    return cases


def test_every_leaf_key_is_checked_or_justified():
    """A new key in any option of any group needs a bad value in BAD or a reason in ANY_VALUE."""
    keys = {key for group, option in OPTIONS for key in leaf_keys(compose([f"{group}={option}"]))}
    keys |= set(leaf_keys(compose([])))
    missing = sorted(key for key in keys if not _covered(key))
    assert not missing, f"add a bad value to BAD or a reason to ANY_VALUE for: {missing}"
    stale = sorted(set(BAD) - keys)
    assert not stale, f"BAD lists keys no config has: {stale}"


@pytest.mark.parametrize("option,key,value", _cases(), ids=lambda v: str(v))
def test_bad_value_is_refused_naming_the_key(option, key, value):
    """The bad value fails Hydra's type check or check_config, and the message names the key."""
    from hydra.errors import ConfigCompositionException

    from gaitbench.run import ConfigError, check_config

    try:
        cfg = compose([option, f"{key}={value}"])
    except ConfigCompositionException as error:
        assert key.rsplit(".", 1)[-1] in f"{error} {error.__cause__}"
        return
    with pytest.raises(ConfigError) as raised:
        check_config(cfg)
    assert key in str(raised.value)


@pytest.mark.parametrize("group,option", OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_shipped_options_pass_every_check(group, option):
    """The generic check refuses nothing that gaitbench ships."""
    from gaitbench.run import check_config

    check_config(compose([f"{group}={option}"]))


@pytest.mark.parametrize(
    "override,allowed",
    [
        ("+nonsense_key=1", "max_failed_share"),
        ("+gait.foo=1", "step_seconds"),
        ("+gait.init.bar=1", "sigma"),
        ("+sim.foo=1", "time_step"),
        ("+optimizer.crossover.foo=1", "swap_prob"),
        ("+tracker.foo=1", "tracking_uri"),
    ],
)
def test_unknown_key_is_refused_with_the_allowed_ones(override, allowed):
    """A key the section's schema lacks (added with +) is named with the keys that exist."""
    from gaitbench.run import ConfigError, check_config

    key = override[1:].split("=")[0]
    with pytest.raises(ConfigError) as raised:
        check_config(compose([override]))
    message = str(raised.value)
    assert message.startswith(f"{key} is not a setting") and allowed in message


@pytest.mark.parametrize("value", ["0", "-10"])
def test_a_budget_that_generations_replace_is_still_checked(value):
    """``optimizer.generations`` decides the budget, yet a bad ``budget.evaluations`` beside it
    is refused rather than silently ignored."""
    from gaitbench.run import ConfigError, check_config, evaluation_budget

    cfg = compose(["optimizer.generations=2", f"budget.evaluations={value}"])
    assert evaluation_budget(cfg) == 2 * cfg.optimizer.pop_size
    with pytest.raises(ConfigError, match=f"^budget.evaluations={value} is out of range"):
        check_config(cfg)


def test_free_form_options_accept_any_key():
    """A baseline's pymoo options are a plain mapping: extra keys are the user's business."""
    from gaitbench.run import check_config

    check_config(compose(["optimizer=de", "+optimizer.options.jitter=true"]))


def one_error_line(out, status: int = 2) -> str:
    """The single `gaitbench: error:` line of a CLI run that must fail with ``status``."""
    assert out.returncode == status, out.stderr[-3000:]
    assert "Traceback" not in out.stderr, out.stderr[-3000:]
    lines = [line for line in out.stderr.splitlines() if line.startswith("gaitbench: error: ")]
    assert len(lines) == 1, out.stderr[-3000:]
    return lines[0]


class TestRefusedByTheCli:
    @pytest.mark.parametrize(
        "overrides,fragments",
        [
            (["+nonsense_key=1"], ["nonsense_key", "allowed: seed"]),
            (["+gait.foo=1"], ["gait.foo", "allowed: plugin, step_seconds"]),
            (["gait.poly_degree=0"], ["gait.poly_degree=0", ">= 1"]),
            (["gait.init.sigma=-0.5"], ["gait.init.sigma=-0.5", ">= 0"]),
            (["fitness.normaliser=0"], ["fitness.normaliser=0", "> 0"]),
            (["evaluator.episode_timeout=0"], ["evaluator.episode_timeout=0", "> 0"]),
            (["evaluator=serial", "evaluator.workers=-3"], ["evaluator.workers=-3", ">= 0"]),
            (["evaluator=process", "evaluator.workers=-3"], ["evaluator.workers=-3", ">= 0"]),
            (["gait.step_seconds=0"], ["gait.step_seconds=0", "> 0"]),
            (["gait.step_seconds=-1"], ["gait.step_seconds=-1", "> 0"]),
            (["max_failed_share=1.5"], ["max_failed_share=1.5", "<= 1"]),
            # TINY sets optimizer.generations, which replaces the budget: checked all the same.
            (["budget.evaluations=0"], ["budget.evaluations=0", "null or >= 1"]),
            (["budget.evaluations=-10"], ["budget.evaluations=-10", "null or >= 1"]),
            (
                ["sim.point_contact_stiffness=-1e5"],
                ["sim.point_contact_stiffness=-100000.0", "null or > 0"],
            ),
        ],
        ids=lambda v: " ".join(v) if isinstance(v, list) else None,
    )
    def test_bad_value(self, cli_here, tmp_path, unopened_store, overrides, fragments):
        """Exit 2, one line naming the key, the value and what is allowed; no MLflow run."""
        out = cli_here([*TINY, *overrides, f"tracker.tracking_uri={unopened_store}"], tmp_path)
        line = one_error_line(out)
        assert out.stderr.strip() == line, "nothing but the error line on stderr"
        for fragment in fragments:
            assert fragment in line
        assert not (tmp_path / "mlflow.db").exists()

    @pytest.mark.parametrize(
        "uri,module,package",
        [
            ("postgresql://u:secret@localhost/db", "psycopg2", "psycopg2-binary"),
            ("mysql://u:secret@localhost/db", "MySQLdb", "mysqlclient"),
            ("mysql+pymysql://u:secret@localhost/db", "pymysql", "PyMySQL"),
            ("mssql://u:secret@localhost/db", "pyodbc", "pyodbc"),
        ],
    )
    def test_database_store_without_its_driver_names_the_package(
        self, cli_here, tmp_path, uri, module, package
    ):
        """A database tracking URI whose driver is absent says what to pip install."""
        if importlib.util.find_spec(module) is not None:
            pytest.skip(f"{module} is installed here")
        out = cli_here([*TINY, "evaluator=serial", f"tracker.tracking_uri={uri}"], tmp_path)
        line = one_error_line(out)
        assert "tracker.tracking_uri" in line and f"pip install {package}" in line
        assert "secret" not in line, "the password is not echoed"

    @pytest.mark.parametrize("names,values", [(86, 87), (87, 86)])
    def test_reference_whose_names_and_values_differ_in_number(
        self, cli_here, tmp_path, unopened_store, names, values
    ):
        """A reference JSON with 86 names and 87 values (or the reverse) says so."""
        from gaitbench import plugins

        cfg = compose([])
        gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        assert gait.layout.size == 87
        path = tmp_path / "reference.json"
        kept = {
            "names": list(gait.layout.names)[:names],
            "values": gait.reference().tolist()[:values],
        }
        path.write_text(json.dumps(kept))
        out = cli_here(
            [*TINY, f"gait.reference={path}", f"tracker.tracking_uri={unopened_store}"], tmp_path
        )
        line = one_error_line(out)
        assert f"{names} names but {values} values" in line and str(path) in line
        assert not (tmp_path / "mlflow.db").exists()


def test_failure_verdict_counts_the_most_common_reason():
    """More than the allowed share failed (or all did): the verdict names the top reason."""
    from gaitbench.evaluation import Evaluation
    from gaitbench.run import failure_verdict

    def evaluation(failure=None):
        return Evaluation(
            fitness=0.0 if failure else 1.0,
            termination="failed" if failure else "goal",
            distance=1.0,
            lateral_drift=0.0,
            sim_seconds=1.0,
            wall_seconds=0.1,
            failure=failure,
        )

    ok, slow, nan = evaluation(), evaluation("timeout"), evaluation("non-finite fitness")
    assert failure_verdict([ok, ok, slow, nan], 0.5) is None
    verdict = failure_verdict([ok, slow, slow, nan], 0.5)
    assert "3 of 4 evaluations failed" in verdict and "2 times: timeout" in verdict
    assert failure_verdict([ok, slow, slow, nan], 0.8) is None
    assert "every one" in failure_verdict([slow, nan, slow], 1.0)


@pytest.mark.slow
def test_run_whose_every_episode_fails_ends_failed(cli, tmp_path, store):
    """Every episode over its (tiny) wall-clock limit: exit 1, the MLflow run FAILED, one line
    naming the reason and its count, instead of FINISHED with "best 0.000"."""
    from mlflow.tracking import MlflowClient

    out = cli(
        [
            "optimizer.pop_size=4",
            "optimizer.generations=2",
            "sim.max_seconds=1.0",
            "evaluator=process",
            "evaluator.workers=1",
            "evaluator.episode_timeout=0.001",
            f"tracker.tracking_uri={store}",
            f"output_dir={tmp_path}/out",
        ],
        tmp_path,
    )
    line = one_error_line(out, status=1)
    assert "8 of 8 evaluations failed" in line
    assert "8 times: episode exceeded 0.001 s wall clock" in line
    client = MlflowClient(store)
    (run,) = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    assert run.info.status == "FAILED"


@pytest.mark.slow
def test_multirun_stopped_by_a_config_error_ends_its_parent_failed(cli, tmp_path, store):
    """The sweep's first job finishes, its second is refused: exit 2 with the one error line,
    the first job FINISHED, and the parent run FAILED (not left RUNNING, nor FINISHED as if
    the sweep were whole)."""
    from mlflow.tracking import MlflowClient

    out = cli(
        [
            "--multirun",
            "gait.step_seconds=0.48,0",
            *TINY,
            "evaluator=serial",
            f"tracker.tracking_uri={store}",
            f"hydra.sweep.dir={tmp_path}/sweep",
        ],
        tmp_path,
    )
    assert "gait.step_seconds=0.0 is out of range" in one_error_line(out)
    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    (parent,) = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    (job,) = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert job.info.status == "FINISHED"
    assert parent.info.status == "FAILED"


# --- third-party plugins: real packages, pip-installed into their own site directory --------

PLUGINS = {
    "twice": """
        @hookimpl
        def gaitbench_register_fitness_functions(register):
            register("distance_only", lambda episode, cfg: episode.distance)
            register("salehi2018_forward", lambda episode, cfg: 0.0)
    """,
    "typo": """
        @hookimpl
        def gaitbench_register_optimisers(register):
            pass

        @hookimpl
        def gaitbench_register_fitness_functions(register):
            register("typo_fitness", lambda episode, cfg: 0.0)
    """,
    "broken": """
        raise ImportError("needs libfoo, which is not installed")
    """,
    "option": """
        @dataclass
        class Impostor:
            plugin: str = "genetic"

        @hookimpl
        def gaitbench_register_configs(register):
            register("optimizer", "ga4", Impostor)
    """,
    "schema": """
        @dataclass
        class Impostor:
            plugin: str = "salehi2018_forward"

        @hookimpl
        def gaitbench_register_configs(register):
            register("fitness", "fitness_schema", Impostor)
    """,
    "ranged": """
        from gaitbench.checks import ranged

        @dataclass
        class WeightedConfig:
            plugin: str = "weighted"
            weight: float = ranged(1.0, gt=0)
            cap: float = 2.0

        @hookimpl
        def gaitbench_register_fitness_functions(register):
            register("weighted", lambda episode, cfg: cfg.weight * episode.distance)

        @hookimpl
        def gaitbench_register_configs(register):
            register("fitness", "weighted", WeightedConfig)

        @hookimpl
        def gaitbench_check_config(cfg):
            if cfg.fitness.plugin == "weighted" and not cfg.fitness.cap >= cfg.fitness.weight:
                raise ValueError(f"fitness.cap={cfg.fitness.cap} must be >= fitness.weight")
    """,
}
HEADER = """\
from dataclasses import dataclass

from gaitbench.hookspecs import hookimpl

"""


@pytest.fixture(scope="module")
def sites(tmp_path_factory) -> dict[str, Path]:
    """Each stub plugin built as a package ``gaitbench-<name>`` and pip-installed on its own."""
    found = {}
    for name, body in PLUGINS.items():
        source = tmp_path_factory.mktemp(f"src-{name}")
        module = f"gaitbench_{name}"
        (source / "pyproject.toml").write_text(
            textwrap.dedent(f"""\
                [build-system]
                requires = ["setuptools>=68"]
                build-backend = "setuptools.build_meta"

                [project]
                name = "gaitbench-{name}"
                version = "0.0.1"

                [project.entry-points.gaitbench]
                {name} = "{module}"

                [tool.setuptools]
                py-modules = ["{module}"]
            """)
        )
        (source / f"{module}.py").write_text(HEADER + textwrap.dedent(body))
        target = tmp_path_factory.mktemp(f"site-{name}")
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
        found[name] = target
    return found


@pytest.mark.slow
class TestThirdPartyPlugins:
    @pytest.mark.parametrize(
        "name,fragments,listed,absent",
        [
            (
                "twice",
                [
                    "fitness 'salehi2018_forward' is registered twice",
                    "gaitbench 0.1.0",
                    "gaitbench-twice 0.0.1",
                ],
                ["distance_only", "salehi2018_forward"],
                [],
            ),
            (
                "typo",
                [
                    "gaitbench-typo 0.0.1",
                    "gaitbench_register_optimisers is not a gaitbench hook",
                    "did you mean gaitbench_register_optimizers",
                ],
                ["salehi2018_forward"],
                ["typo_fitness"],
            ),
            (
                "broken",
                ["plugin 'broken' of gaitbench-broken 0.0.1 is left out: needs libfoo"],
                ["salehi2018_forward"],
                [],
            ),
            (
                "option",
                ["optimizer/ga4 is registered twice", "gaitbench 0.1.0", "gaitbench-option 0.0.1"],
                ["salehi2018_forward"],
                [],
            ),
            (
                "schema",
                [
                    "fitness/fitness_schema is registered twice",
                    "gaitbench 0.1.0",
                    "gaitbench-schema 0.0.1",
                ],
                ["salehi2018_forward"],
                [],
            ),
        ],
        ids=[
            "name-twice",
            "misspelt-hook",
            "import-error",
            "builtin-option-again",
            "builtin-schema-again",
        ],
    )
    def test_named_in_one_line_and_the_rest_still_listed(
        self, cli, sites, tmp_path, unopened_store, name, fragments, listed, absent
    ):
        """`plugins` lists what did register and names the culprit (exit 2); a run is refused in
        one line before any MLflow run exists."""
        env = {"PYTHONPATH": str(sites[name])}
        listing = cli(["plugins"], tmp_path, env=env)
        line = one_error_line(listing)
        for fragment in fragments:
            assert fragment in line
        for entry in listed:
            assert entry in listing.stdout
        for entry in absent:
            assert entry not in listing.stdout

        out = cli([*TINY, f"tracker.tracking_uri={unopened_store}"], tmp_path, env=env)
        assert fragments[0] in one_error_line(out)
        assert not (tmp_path / "mlflow.db").exists()

    @pytest.mark.parametrize(
        "overrides,fragment",
        [
            (["fitness.weight=-1"], "fitness.weight=-1.0 is out of range; allowed: > 0"),
            (["+fitness.nope=1"], "fitness.nope is not a setting of fitness (WeightedConfig)"),
            (["fitness.weight=3"], "fitness.cap=2.0 must be >= fitness.weight"),
        ],
        ids=["range", "unknown-key", "own-hook"],
    )
    def test_third_party_keys_are_checked(
        self, cli, sites, tmp_path, unopened_store, overrides, fragment
    ):
        """A third-party section gets the same range and unknown-key checks, and its own hook."""
        out = cli(
            [*TINY, "fitness=weighted", *overrides, f"tracker.tracking_uri={unopened_store}"],
            tmp_path,
            env={"PYTHONPATH": str(sites["ranged"])},
        )
        assert fragment in one_error_line(out)
        assert not (tmp_path / "mlflow.db").exists()
