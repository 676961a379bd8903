"""Where one job of a multirun spends its time, end to end, from cProfile.

Runs ``python -m gaitbench --multirun seed=0..N-1`` of tiny jobs (pop 4, 8 evaluations, 2-s
episodes) in this process under cProfile, into a fresh sqlite store, and prints the cumulative
seconds of each stage divided by the number of jobs (the sweep's once-only costs, such as
imports and creating the store, are printed apart). Worker processes are not profiled: their
start and their episodes are inside "run loop: evaluations".

    python benchmarks/job_profile.py [--jobs 6] [--evaluator process] [--keep prof.out]
"""

import argparse
import cProfile
import os
import pstats
import runpy
import sys
import tempfile
import time
from pathlib import Path

JOB = [
    "optimizer.pop_size=4",
    "budget.evaluations=8",
    "sim.max_seconds=2.0",
    "finish.replay=false",
]

#: (stage, [(file suffix, function)]): a stage is the cumulative seconds of those functions.
STAGES = [
    (
        "sweep start (MLflow parent run, store creation)",
        [("mlflow/sweep.py", "gaitbench_sweep_start")],
    ),
    ("sweep end (its summary, the parent run)", [("gaitbench/sweep.py", "on_multirun_end")]),
    (
        "Hydra: compose job configs (calls = compositions)",
        [("config_loader_impl.py", "load_sweep_config")],
    ),
    (
        "  of it, to validate the batch before the first job",
        [
            ("hydra/plugins/sweeper.py", "validate_batch_is_legal"),
            ("gaitbench_sweeper/__init__.py", "validate_batch_is_legal"),
        ],
    ),
    ("Hydra: run_job (job folder, .hydra/*.yaml, logging)", [("hydra/core/utils.py", "run_job")]),
    ("gaitbench run(), all of it", [("gaitbench/run.py", "run")]),
    ("  config checks and resolution", [("gaitbench/run.py", "check_config")]),
    ("  optimiser set-up (initial population, pymoo)", [("pymoo/core/algorithm.py", "setup")]),
    (
        "  MLflow run creation, tags, params, config.yaml",
        [("mlflow/tracker.py", "gaitbench_run_start")],
    ),
    ("  evaluator (pool) creation", [("evaluators.py", "__init__")]),
    ("  run loop", [("gaitbench/run.py", "_optimise")]),
    ("    evaluations (episodes in the workers)", [("evaluators.py", "evaluate")]),
    ("    per-generation MLflow metrics", [("mlflow/tracker.py", "gaitbench_generation_end")]),
    ("    per-generation evaluations.csv", [("results/artifacts.py", "gaitbench_generation_end")]),
    ("    checkpoint writes", [("gaitbench/run.py", "_write_checkpoint")]),
    ("  end stage (true value, map, figures, replay)", [("gaitbench/finish.py", "run_steps")]),
    ("  lineage file", [("gaitbench/lineage.py", "write")]),
    ("  run files at the end (best)", [("results/artifacts.py", "gaitbench_run_end")]),
    (
        "  MLflow at the end (final metrics, artifacts, status)",
        [("mlflow/tracker.py", "gaitbench_run_end")],
    ),
    ("sweep summary after a job (at most every 30 s)", [("gaitbench/sweep.py", "on_job_end")]),
]

ONCE = {
    "sweep start (MLflow parent run, store creation)",
    "sweep end (its summary, the parent run)",
}


def cumulative(stats: pstats.Stats, targets: list[tuple[str, str]]) -> tuple[float, int]:
    """Cumulative seconds and calls of the functions named by (file suffix, name)."""
    seconds, calls = 0.0, 0
    for (filename, _, name), (_, ncalls, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if any(filename.endswith(suffix) and name == function for suffix, function in targets):
            seconds += ct
            calls += ncalls
    return seconds, calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--jobs", type=int, default=6)
    parser.add_argument("--evaluator", default="process")
    parser.add_argument("--keep", help="also save the raw profile here")
    parser.add_argument("overrides", nargs="*", help="more overrides for every job")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="job-profile-"))
    os.environ["GAITBENCH_CONFIG_DIR"] = str(folder / "config")
    os.environ.pop("MLFLOW_TRACKING_URI", None)
    os.chdir(folder)
    sys.argv = [
        "gaitbench",
        "--multirun",
        f"seed=range(0,{args.jobs})",
        *JOB,
        f"evaluator={args.evaluator}",
        f"tracker.tracking_uri=sqlite:///{folder}/mlflow.db",
        f"hydra.sweep.dir={folder}/sweep",
        *args.overrides,
    ]
    profile = cProfile.Profile()
    started = time.perf_counter()
    profile.enable()
    try:
        runpy.run_module("gaitbench", run_name="__main__")
    except SystemExit as exit_:
        if exit_.code not in (0, None):
            raise
    profile.disable()
    wall = time.perf_counter() - started
    if args.keep:
        profile.dump_stats(args.keep)
    stats = pstats.Stats(profile)
    jobs = args.jobs
    print(f"{jobs} jobs, evaluator={args.evaluator}, wall {wall:.2f} s under cProfile\n")
    print("| stage | seconds per job | calls |")
    print("|---|---|---|")
    for stage, targets in STAGES:
        seconds, calls = cumulative(stats, targets)
        shown = f"{seconds:.3f} (once)" if stage in ONCE else f"{seconds / jobs:.3f}"
        print(f"| {stage} | {shown} | {calls} |")
    print(f"| whole command ÷ jobs | {wall / jobs:.3f} | |")


if __name__ == "__main__":
    main()
