"""What a sweep costs, and what it would take on N cores: measured here, then predicted.

Runs the given sweep twice on this machine with the ``process`` evaluator, one worker and two
(Hydra's basic launcher: one job after another), each into a fresh sqlite store, and reads
back every job's episodes (``evaluations.csv``: wall seconds per episode, cached or not) and
run-loop time. From the one-worker run it prints:

- the core-seconds per evaluation by problem and engine (episodes simulated, and per evaluation
  requested, where the duplicate cache makes some free);
- a cost model: a job's loop is, generation by generation, the makespan of its measured
  episodes handed in order to ``w`` workers (as the process pool and Ray's ``ActorPool`` do),
  plus a fixed cost per generation (the loop's time outside its episodes: optimiser, logging,
  checkpoint, hand-over to the workers), plus the job's fixed cost outside the loop (from
  MLflow's run times: the span from the first job's start to the last one's end, minus the
  loops, per job), and the sweep's once-only cost (imports, the store, the parent run: the
  wall time outside that span); on
  ``N`` cores the sweep runs ``J = max(1, N // pop_size)`` jobs at once, at most its number of
  jobs (joblib launcher, or ``hydra.launcher.n_jobs`` with the ``ray`` evaluator on a
  cluster), each with ``N // J``, at most ``pop_size``
  workers, jobs taken in order by the first free slot;
- the model's time for 1 and 2 workers on this machine beside the measured one (the jobs'
  span, first start to last end, and the whole command's wall time), and its prediction for
  2, 16, 64 and 256 cores.

    python benchmarks/sweep_cost.py [-- sweep overrides]
    python benchmarks/sweep_cost.py -- sim=mujoco,drake problem=paper optimizer=ga4 seed=0,1

The default sweep is small (two engines × two problems, population 8, 16 evaluations, 5-s
episodes); give the real sweep's overrides to cost it (it is run twice).
"""

import argparse
import csv
import heapq
import sys
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from _multirun import timed_multirun

from gaitbench.results import schema

DEFAULT_SWEEP = [
    "sim=mujoco,drake",
    "problem=paper,uniform",
    "seed=0",
    "optimizer=ga4",
    "optimizer.pop_size=8",
    "budget.evaluations=16",
    "sim.max_seconds=5.0",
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


def run_sweep(overrides: list[str], workers: int, folder: Path) -> tuple[float, float, list[Job]]:
    """Run the sweep with ``workers`` process workers; (wall seconds, seconds from the first
    job's start to the last job's end, its jobs as measured)."""
    overrides = [
        *overrides,
        "evaluator=process",
        f"evaluator.workers={workers}",
        "finish.replay=false",
    ]
    wall, _, runs = timed_multirun(sys.executable, overrides, folder)
    jobs = []
    children = [run for run in runs if "mlflow.parentRunId" in run.data.tags]
    span = (max(r.info.end_time for r in children) - min(r.info.start_time for r in children)) / 1e3
    for run in children:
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
                loop_seconds=schema.canonical(run.data.metrics)[schema.RUN_SECONDS],
                generations=[by_generation[g] for g in sorted(by_generation)],
                requested=len(evaluations),
            )
        )
    return wall, span, jobs


def makespan(episodes: list[float], workers: int) -> float:
    """Episodes handed in order to the first free of ``workers``: when the last one ends."""
    free = [0.0] * workers
    for seconds in episodes:
        heapq.heappush(free, heapq.heappop(free) + seconds)
    return max(free)


def predicted_wall(
    jobs: list[Job],
    costs: tuple[float, float, float],
    cores: int,
    at_once: int | None = None,
) -> tuple[float, int, int]:
    """(the model's wall seconds, jobs at once, workers per job) on ``cores`` cores; ``costs``
    are the seconds once per sweep, per job outside its loop, and per generation in the loop
    outside the episodes."""
    once, fixed, per_generation = costs
    pop_size = max(job.pop_size for job in jobs)
    if at_once is None:  # never more slots than jobs, nor workers than a generation's tasks
        at_once = min(len(jobs), max(1, cores // pop_size))
    workers = min(pop_size, max(1, cores // at_once))
    durations = [
        fixed + sum(per_generation + makespan(g, workers) for g in job.generations) for job in jobs
    ]
    return once + makespan(durations, at_once), at_once, workers


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("overrides", nargs="*", help="the sweep's overrides (after --)")
    args = parser.parse_args()
    overrides = args.overrides or DEFAULT_SWEEP
    print(f"sweep: {' '.join(overrides)}\n")
    measured = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder:
            measured[workers] = run_sweep(overrides, workers, Path(folder))
    wall, span, jobs = measured[1]
    fixed = (span - sum(job.loop_seconds for job in jobs)) / len(jobs)
    once = wall - span
    generations = sum(len(job.generations) for job in jobs)
    episodes_seconds = sum(sum(map(sum, job.generations)) for job in jobs)
    per_generation = (sum(job.loop_seconds for job in jobs) - episodes_seconds) / generations
    costs = (once, fixed, per_generation)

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

    print(
        f"\n1-worker run: fixed cost per job outside its loop {fixed:.2f} s, "
        f"once per sweep {once:.2f} s, "
        f"per generation outside its episodes {per_generation:.3f} s\n"
    )
    print(
        "| cores | jobs at once | workers per job | jobs' span, model (s) | measured (s) "
        "| wall, model (s) | measured (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for workers in (1, 2):
        model, _, _ = predicted_wall(jobs, costs, workers, at_once=1)
        wall_here, span_here, _ = measured[workers]
        print(
            f"| {workers} (here) | 1 | {workers} | {model - once:.1f} | {span_here:.1f} "
            f"| {model:.1f} | {wall_here:.1f} |"
        )
    for cores in CORES:
        model, at_once, per_job = predicted_wall(jobs, costs, cores)
        print(f"| {cores} | {at_once} | {per_job} | {model - once:.1f} | – | {model:.1f} | – |")


if __name__ == "__main__":
    main()
