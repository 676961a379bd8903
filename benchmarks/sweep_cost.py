"""What a sweep costs, and what it would take on N cores: measured here, then predicted.

Runs the given sweep twice on this machine with the ``process`` evaluator, one worker and two
(Hydra's basic launcher: one job after another), each into a fresh sqlite store, and reads
back every job's episodes (``evaluations.csv``: wall seconds per episode, cached or not) and
run-loop time. From the one-worker run it prints:

- the core-seconds per evaluation by problem and engine (episodes simulated, and per evaluation
  requested, where the duplicate cache makes some free);
- a cost model: a job's loop is, generation by generation, the makespan of its measured
  episodes handed in order to ``w`` workers (as the process pool and Ray's ``ActorPool`` do),
  plus the job's fixed cost outside the loop (measured: wall minus the loops, per job); on
  ``N`` cores the sweep runs ``J = max(1, N // pop_size)`` jobs at once (joblib launcher, or
  ``hydra.launcher.n_jobs`` with the ``ray`` evaluator on a cluster), each with ``N // J``
  workers, jobs taken in order by the first free slot;
- the model's wall time for 1 and 2 workers on this machine beside the measured ones, and its
  prediction for 2, 16, 64 and 256 cores.

    python benchmarks/sweep_cost.py [-- sweep overrides]
    python benchmarks/sweep_cost.py -- sim=mujoco,drake problem=paper optimizer=ga4 seed=0,1

The default sweep is small (two engines × two seeds, population 8, 16 evaluations, 3-s
episodes); give the real sweep's overrides to cost it (it is run twice).
"""

import argparse
import csv
import heapq
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

DEFAULT_SWEEP = [
    "sim=mujoco,drake",
    "seed=0,1",
    "optimizer=ga4",
    "optimizer.pop_size=8",
    "budget.evaluations=16",
    "sim.max_seconds=3.0",
]
CORES = (2, 16, 64, 256)


@dataclass
class Job:
    problem: str
    engine: str
    pop_size: int
    loop_seconds: float
    #: Per generation: the wall seconds of each episode simulated (cached ones cost nothing).
    generations: list[list[float]]
    requested: int


def run_sweep(overrides: list[str], workers: int, folder: Path) -> tuple[float, list[Job]]:
    """Run the sweep with ``workers`` process workers; (wall seconds, its jobs as measured)."""
    from mlflow.tracking import MlflowClient

    store = f"sqlite:///{folder}/mlflow.db"
    args = [
        sys.executable,
        "-m",
        "gaitbench",
        "--multirun",
        *overrides,
        "evaluator=process",
        f"evaluator.workers={workers}",
        "tracker.log_replay=false",
        f"tracker.tracking_uri={store}",
        f"hydra.sweep.dir={folder}/sweep",
    ]
    env = {**os.environ, "GAITBENCH_CONFIG_DIR": str(folder / "config")}
    env.pop("MLFLOW_TRACKING_URI", None)
    started = time.perf_counter()
    done = subprocess.run(args, cwd=folder, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{done.stderr[-2000:]}")
    client = MlflowClient(store)
    runs = client.search_runs([client.get_experiment_by_name("gaitbench").experiment_id])
    jobs = []
    for run in runs:
        if "mlflow.parentRunId" not in run.data.tags:
            continue
        folder_of_run = Path(run.data.tags["gaitbench.output_dir"])
        with (folder_of_run / "evaluations.csv").open() as rows:
            evaluations = list(csv.DictReader(rows))
        by_generation: dict[int, list[float]] = defaultdict(list)
        for row in evaluations:
            if row["cached"] != "True":
                by_generation[int(row["generation"])].append(float(row["wall_seconds"]))
        jobs.append(
            Job(
                problem=run.data.tags["problem"],
                engine=run.data.tags["sim"],
                pop_size=int(run.data.params["optimizer.pop_size"]),
                loop_seconds=run.data.metrics["run_wall_seconds"],
                generations=[by_generation[g] for g in sorted(by_generation)],
                requested=len(evaluations),
            )
        )
    return wall, jobs


def makespan(episodes: list[float], workers: int) -> float:
    """Episodes handed in order to the first free of ``workers``: when the last one ends."""
    free = [0.0] * workers
    for seconds in episodes:
        heapq.heappush(free, heapq.heappop(free) + seconds)
    return max(free)


def predicted_wall(jobs: list[Job], fixed: float, cores: int) -> tuple[float, int, int]:
    """(the model's wall seconds, jobs at once, workers per job) on ``cores`` cores."""
    pop = max(job.pop_size for job in jobs)
    at_once = max(1, cores // pop)
    workers = max(1, cores // at_once)
    durations = [fixed + sum(makespan(g, workers) for g in job.generations) for job in jobs]
    return makespan(durations, at_once), at_once, workers


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("overrides", nargs="*", help="the sweep's overrides (after --)")
    args = parser.parse_args()
    overrides = args.overrides or DEFAULT_SWEEP
    print(f"sweep: {' '.join(overrides)}\n")
    measured = {}
    runs = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder:
            measured[workers], runs[workers] = run_sweep(overrides, workers, Path(folder))
    jobs = runs[1]
    fixed = (measured[1] - sum(job.loop_seconds for job in jobs)) / len(jobs)

    print("| problem | engine | episodes | core-s per episode | core-s per evaluation |")
    print("|---|---|---|---|---|")
    groups: dict[tuple[str, str], list[Job]] = defaultdict(list)
    for job in jobs:
        groups[(job.problem, job.engine)].append(job)
    for (problem, engine), members in sorted(groups.items()):
        seconds = sum(sum(map(sum, job.generations)) for job in members)
        episodes = sum(sum(map(len, job.generations)) for job in members)
        requested = sum(job.requested for job in members)
        print(
            f"| {problem} | {engine} | {episodes} | {seconds / episodes:.3f} | "
            f"{seconds / requested:.3f} |"
        )

    print(f"\nfixed cost per job outside its loop (1-worker run): {fixed:.2f} s\n")
    print("| cores | jobs at once | workers per job | wall, model (s) | wall, measured (s) |")
    print("|---|---|---|---|---|")
    for workers in (1, 2):
        durations = [fixed + sum(makespan(g, workers) for g in job.generations) for job in jobs]
        print(
            f"| {workers} (here) | 1 | {workers} | {sum(durations):.1f} | {measured[workers]:.1f} |"
        )
    for cores in CORES:
        wall, at_once, per_job = predicted_wall(jobs, fixed, cores)
        print(f"| {cores} | {at_once} | {per_job} | {wall:.1f} | – |")


if __name__ == "__main__":
    main()
