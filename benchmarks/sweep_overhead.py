"""What a sweep's job costs outside its run loop, per evaluator, for one or more code versions.

For each ``--python`` (a virtual environment's interpreter, e.g. one holding an older commit of
gaitbench, so that two versions are measured side by side in one sitting) and each evaluator,
runs two multiruns of tiny jobs (``--small`` and ``--large`` jobs: pop 4, 8 evaluations, 2-s
episodes, no figures) into a fresh sqlite store, and prints:

- the wall time of each multirun command and the sum of its jobs' run-loop times (the
  ``run_wall_seconds`` each job logs);
- the per-job overhead: the growth of (wall - loops) from the small to the large sweep, divided
  by the extra jobs, which leaves out what a sweep pays once (imports, the store's creation).

    python benchmarks/sweep_overhead.py [--python .venv/bin/python /tmp/old/.venv/bin/python]
                                        [--evaluators process serial ray] [--small 2 --large 6]
"""

import argparse
import sys
import tempfile
from pathlib import Path

from _multirun import timed_multirun

from gaitbench.results import schema

JOB = [
    "optimizer.pop_size=4",
    "budget.evaluations=8",
    "sim.max_seconds=2.0",
    "finish.replay=false",
]


def sweep(python: str, evaluator: str, jobs: int, folder: Path) -> tuple[float, float]:
    """(wall seconds of the multirun command, sum of its jobs' run-loop seconds)."""
    seeds = ",".join(str(seed) for seed in range(jobs))
    overrides = [f"seed={seeds}", *JOB, f"evaluator={evaluator}"]
    wall, _, runs = timed_multirun(python, overrides, folder)
    loops = sum(schema.canonical(r.data.metrics).get(schema.RUN_SECONDS, 0.0) for r in runs)
    return wall, loops


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--python", nargs="+", default=[sys.executable])
    parser.add_argument("--evaluators", nargs="+", default=["process", "serial", "ray"])
    parser.add_argument("--small", type=int, default=2)
    parser.add_argument("--large", type=int, default=6)
    args = parser.parse_args()
    print("| python | evaluator | jobs | wall (s) | run loops (s) | wall - loops (s) |")
    print("|---|---|---|---|---|---|")
    overheads = {}
    for evaluator in args.evaluators:
        for python in args.python:  # versions alternate, so they see the same machine phase
            rest = {}
            for jobs in (args.small, args.large):
                with tempfile.TemporaryDirectory() as folder:
                    wall, loops = sweep(python, evaluator, jobs, Path(folder))
                rest[jobs] = wall - loops
                print(
                    f"| {python} | {evaluator} | {jobs} | {wall:.1f} | {loops:.1f} | "
                    f"{wall - loops:.1f} |"
                )
            overheads[(python, evaluator)] = (rest[args.large] - rest[args.small]) / (
                args.large - args.small
            )
    print("\n| python | evaluator | per-job overhead (s) |")
    print("|---|---|---|")
    for (python, evaluator), seconds in overheads.items():
        print(f"| {python} | {evaluator} | {seconds:.2f} |")


if __name__ == "__main__":
    main()
