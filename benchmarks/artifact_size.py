"""What a run stores: artifact bytes per run, per file, for a small real sweep.

Runs ``python -m gaitbench --multirun optimizer=ga2,ga4 seed=0,1`` with a tiny budget (real
Drake, a fresh sqlite MLflow store in a temporary folder), then reads every child run's
artifact folder and prints the mean bytes per file, the total per run, the store's sqlite
file, the job durations (MLflow start to end), and what a 420-run suite would write.

Then the replay's pieces, each timed (median of ``--repeats``) and sized, for the reference
gait's default episode (a walk to the goal): the re-simulation logging states (which the
pictures need), the Meshcat page on top of it, the filmstrip, the torso path and the joints.

    python benchmarks/artifact_size.py [--overrides finish.replay_html=true ...] [--only sweep]
    python benchmarks/artifact_size.py --only sweep --sweep optimizer=ga4 \
        --budget optimizer.pop_size=20 optimizer.generations=10   # one job at the paper's budget
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

SWEEP = ["optimizer=ga2,ga4", "seed=0,1"]
BUDGET = ["optimizer.pop_size=4", "optimizer.generations=2", "evaluator=serial"]
SUITE_RUNS = 420


def sweep(folder: Path, jobs: list[str], budget: list[str], overrides: list[str]) -> str:
    """Run the sweep in ``folder``; return its tracking URI."""
    store = f"sqlite:///{folder}/mlflow.db"
    args = [
        "--multirun",
        *jobs,
        *budget,
        f"tracker.tracking_uri={store}",
        f"hydra.sweep.dir={folder}/multirun",
        *overrides,
    ]
    print("python -m gaitbench " + " ".join(args), flush=True)
    subprocess.run([sys.executable, "-m", "gaitbench", *args], cwd=folder, check=True)
    return store


def measure(store: str) -> None:
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=store)
    experiment = client.get_experiment_by_name("gaitbench")
    runs = [
        run
        for run in client.search_runs([experiment.experiment_id])
        if "mlflow.parentRunId" in run.data.tags
    ]
    sizes: dict[str, list[int]] = defaultdict(list)
    for run in runs:
        root = Path(run.info.artifact_uri.removeprefix("file://"))
        for path in root.rglob("*"):
            if path.is_file():
                sizes[str(path.relative_to(root))].append(path.stat().st_size)
    per_run = sum(sum(values) for values in sizes.values()) / len(runs)
    print(f"\n{len(runs)} runs; artifact bytes per run (mean over the runs that have the file):")
    for name, values in sorted(sizes.items(), key=lambda item: -sum(item[1])):
        share = sum(values) / len(runs) / per_run
        print(f"  {name:28s} {statistics.mean(values):>11,.0f}  {share:6.1%}  ({len(values)} runs)")
    print(f"  {'total per run':28s} {per_run:>11,.0f}")
    database = Path(store.removeprefix("sqlite:///")).stat().st_size
    print(f"  {'mlflow.db (whole sweep)':28s} {database:>11,.0f}")
    durations = sorted((run.info.end_time - run.info.start_time) / 1000 for run in runs)
    print(
        f"job duration (MLflow start to end): median {statistics.median(durations):.1f} s "
        f"({', '.join(f'{d:.1f}' for d in durations)})"
    )
    print(
        f"a {SUITE_RUNS}-run suite: {per_run * SUITE_RUNS / 1e6:,.0f} MB of artifacts "
        f"(at this budget; evaluations.csv and checkpoint.pkl grow with it)"
    )


def _timed(repeats: int, work) -> tuple[float, object]:
    """Median seconds of ``work()`` over ``repeats`` calls, and its last result."""
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = work()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def pieces(folder: Path, repeats: int) -> None:
    from gaitbench import replay
    from gaitbench.config import compose
    from gaitbench.evaluation import EvaluationPipeline

    cfg = compose([])
    chromosome = EvaluationPipeline(cfg).gait.reference()
    page = folder / "replay.html"
    states, (evaluation, frames, gait) = _timed(
        repeats, lambda: replay.record(cfg, chromosome, None)
    )
    with_page, _ = _timed(repeats, lambda: replay.record(cfg, chromosome, page))
    goal = float(cfg.sim.goal_distance)
    timed = {
        "re-simulation, states logged": (states, None),
        "replay.html (Meshcat, on top)": (with_page - states, page),
        "filmstrip.png": _timed(
            repeats, lambda: replay.plot_filmstrip(frames, folder / "filmstrip.png", "t")
        ),
        "torso_path.png": _timed(
            repeats, lambda: replay.plot_torso_path(frames, goal, folder / "torso.png", "t")
        ),
        "joints.png (= best_step.png)": _timed(
            repeats, lambda: gait.plot_step(chromosome, folder / "joints.png")
        ),
    }
    print(
        f"\nreplay pieces, reference gait ({evaluation.termination} at "
        f"{evaluation.sim_seconds:.2f} s simulated), median of {repeats}:"
    )
    for name, (seconds, path) in timed.items():
        size = f"{path.stat().st_size:>11,}" if path else f"{'':>11}"
        print(f"  {name:32s} {seconds:6.2f} s {size} bytes")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", nargs="*", default=SWEEP, help="the jobs (Hydra sweep)")
    parser.add_argument("--budget", nargs="*", default=BUDGET, help="budget overrides")
    parser.add_argument(
        "--overrides", nargs="*", default=[], help="more Hydra overrides for every job"
    )
    parser.add_argument("--only", choices=("sweep", "pieces"), help="measure one part")
    parser.add_argument("--repeats", type=int, default=3, help="timings of each replay piece")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.only != "pieces":
            measure(sweep(Path(tmp), args.sweep, args.budget, args.overrides))
        if args.only != "sweep":
            pieces(Path(tmp), args.repeats)


if __name__ == "__main__":
    main()
