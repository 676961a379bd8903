"""Evaluations per second for one generation of 20: serial, process, ray; and framework overhead.

Prints, per evaluator: wall time of one generation (the reference walk's population,
15-s episodes), evaluations/s, speed-up and parallel efficiency (speed-up / workers);
then the overhead of a whole short run: wall time minus the time inside episodes
(divided by the workers), as a fraction of the wall time.

    python benchmarks/evaluators.py [--workers 2] [--pop 20]
"""

import argparse
import time

import numpy as np

from gaitbench import plugins
from gaitbench.config import compose
from gaitbench.run import run


def generation_time(overrides: list[str], chromosomes: np.ndarray) -> float:
    cfg = compose(overrides)
    evaluator = plugins.get("evaluator", cfg.evaluator.plugin)(cfg)
    try:
        evaluator.evaluate(chromosomes[:2])  # warm up: workers build their diagrams
        start = time.perf_counter()
        evaluator.evaluate(chromosomes)
        return time.perf_counter() - start
    finally:
        evaluator.close()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--pop", type=int, default=20)
    args = parser.parse_args()

    cfg = compose([])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    population = gait.initial_population(args.pop, np.random.default_rng(0))

    serial = generation_time(["evaluator=serial"], population)
    print(f"serial : {serial:6.2f} s per generation of {args.pop}, {args.pop / serial:5.2f} eval/s")
    for name in ("process", "ray"):
        seconds = generation_time(
            [f"evaluator={name}", f"evaluator.workers={args.workers}"], population
        )
        speedup = serial / seconds
        print(
            f"{name:7s}: {seconds:6.2f} s per generation, {args.pop / seconds:5.2f} eval/s, "
            f"speed-up {speedup:.2f}, efficiency {speedup / args.workers:.2f} "
            f"({args.workers} workers)"
        )

    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cfg = compose(
            [
                "optimizer=ga4",
                "optimizer.generations=3",
                f"optimizer.pop_size={args.pop}",
                "evaluator=serial",
                f"tracker.tracking_uri=sqlite:///{tmp}/mlflow.db",
                f"output_dir={tmp}/out",
            ]
        )
        result = run(cfg)
    overhead = 1 - result.episode_wall_seconds / result.wall_seconds
    print(
        f"framework overhead (serial run, {result.evaluations_requested} evaluations, "
        f"{result.episodes_simulated} simulated): wall {result.wall_seconds:.2f} s, "
        f"in episodes {result.episode_wall_seconds:.2f} s, overhead {100 * overhead:.1f} %"
    )


if __name__ == "__main__":
    main()
